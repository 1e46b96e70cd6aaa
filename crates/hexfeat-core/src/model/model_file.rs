//! The versioned, human-readable model file: a JSON document.
//!
//! ```text
//! {
//!   "format": "hexfeat-linear-ovo-svm",
//!   "version": 1,
//!   "checksum": "fnv1a64:<16 hex digits of the compact JSON of "model">",
//!   "model": {
//!     "classes": ["concrete", "grass", ...] | [0, 1, ...],
//!     "config": { "n_servos": 6, "fs": 100.0, ... } | null,
//!     "feature_names": ["s0.phase00.min", ...],
//!     "feature_set": { ... },            (optional; absent when the model has none)
//!     "scaler": { "mean": [...], "scale": [...] } | null,
//!     "pairs": [[0, 1], [0, 2], ...],
//!     "coef": [[...n_features...], ...n_pairs...],
//!     "intercept": [...n_pairs...],
//!     "metadata": { "free": "text" }
//!   }
//! }
//! ```
//! The kernel SVM (`"hexfeat-kernel-ovo-svm"`) and the Gaussian naive Bayes
//! (`"hexfeat-gaussian-nb"`) files share the envelope and the description fields;
//! [`crate::model::any_model::SavedModel`] reads any of the three
//! (`docs/model-format.md`
//! documents every field).
//!
//! Numbers are written with the shortest representation that reads back to the same
//! `f64`, so a saved model predicts bit for bit as the one in memory. The checksum is
//! computed over the model re-serialized compactly, so re-indenting the file is fine
//! but changing a number, a name or a label is detected. It is an integrity check
//! against accidents (truncation, a stray edit), not a signature: a file edited with a
//! recomputed checksum is accepted, by design.
//!
//! Reading is bounded: a file larger than a cap ([`DEFAULT_MAX_BYTES`] unless raised
//! with [`ModelFile::load_limited`]) is refused from its size before it is read, a file
//! whose first byte is not `{` is refused from its first bytes, and the document is
//! parsed straight into typed values (a few times less memory than the text, not the
//! ~20 times of a generic JSON tree). A UTF-8 byte-order mark is skipped.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{Read, Write};
use std::path::Path;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::features::config::FeatureConfig;
use crate::features::layout::Layout;
use crate::model::extras::ModelExtras;
use crate::model::payloads::predictor_payload;
use crate::model::svm::LinearOvoSvm;

/// The `format` string of a linear SVM model file.
pub const FORMAT: &str = "hexfeat-linear-ovo-svm";
/// The `format` string of a kernel SVM model file.
pub const KERNEL_FORMAT: &str = "hexfeat-kernel-ovo-svm";
/// The `format` string of a Gaussian naive Bayes model file.
pub const NAIVE_BAYES_FORMAT: &str = "hexfeat-gaussian-nb";
/// The `format` string of a logistic regression model file.
pub const LOGISTIC_FORMAT: &str = "hexfeat-logistic-regression";
/// The `format` string of a gradient-boosted trees model file.
pub const BOOSTING_FORMAT: &str = "hexfeat-gradient-boosting";
/// The `format` string of a per-gait model file (one model of another format per gait).
pub const PER_GAIT_FORMAT: &str = "hexfeat-per-gait";
/// Every format this build reads.
pub const FORMATS: [&str; 6] = [
    FORMAT,
    KERNEL_FORMAT,
    NAIVE_BAYES_FORMAT,
    LOGISTIC_FORMAT,
    BOOSTING_FORMAT,
    PER_GAIT_FORMAT,
];
/// The file version this build writes and reads (for every format).
pub const VERSION: u64 = 1;
/// The largest file [`ModelFile::load`] reads: 256 MiB, hundreds of times a realistic
/// model (660 features and 45 class pairs make about 0.6 MB).
pub const DEFAULT_MAX_BYTES: u64 = 256 * 1024 * 1024;
/// The UTF-8 byte-order mark some editors put first; it is skipped.
const BOM: &[u8] = b"\xEF\xBB\xBF";
/// Bytes read before the rest, so that a file that is not JSON is refused early.
const HEAD_BYTES: u64 = 4096;

predictor_payload!(
    /// `"hexfeat-linear-ovo-svm"` (the fields every predictor's file holds, and its own).
    Payload {
        pairs: Vec<[usize; 2]>,
        coef: Vec<Vec<f64>>,
        intercept: Vec<f64>,
    }
);

/// The two fields read first, to name a wrong format or version before the rest is
/// parsed (the other fields are skipped without being stored).
#[derive(Deserialize)]
struct Header {
    format: Option<serde_json::Value>,
    version: Option<serde_json::Value>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Document<P> {
    format: String,
    version: u64,
    checksum: String,
    model: P,
}

/// A predictor together with what its features mean.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelFile {
    pub svm: LinearOvoSvm,
    /// The feature configuration the model was trained on (None for other feature sets).
    pub config: Option<FeatureConfig>,
    pub feature_names: Vec<String>,
    /// The description of the feature set the model expects (a JSON object the
    /// Python layer interprets, e.g. `FeatureSet.to_dict()`), if any.
    pub feature_set: Option<serde_json::Value>,
    /// The calibration map and novelty score the file carries, if any.
    pub extras: ModelExtras,
    pub metadata: BTreeMap<String, String>,
}

/// The 64-bit FNV-1a hash, fed as a writer so the payload is hashed as it is
/// serialized, with no copy of the text.
struct Fnv1a64(u64);

impl Write for Fnv1a64 {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        for &b in buf {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn checksum<P: Serialize>(payload: &P) -> Result<String> {
    let mut h = Fnv1a64(0xcbf2_9ce4_8422_2325);
    serde_json::to_writer(&mut h, payload).map_err(|e| Error::ModelFormat {
        path: String::new(),
        reason: e.to_string(),
    })?;
    Ok(format!("fnv1a64:{:016x}", h.0))
}

/// `n` bytes, with MiB for a reader.
fn size(n: u64) -> String {
    format!("{n} bytes ({:.1} MiB)", n as f64 / (1024.0 * 1024.0))
}

/// Why `bytes` (BOM removed) cannot be a model file from its first non-blank byte;
/// `None` when it starts as a JSON object or is blank so far.
fn first_byte_problem(bytes: &[u8]) -> Option<String> {
    match bytes.iter().find(|b| !b.is_ascii_whitespace()) {
        Some(b'{') | None => None,
        Some(b) => Some(format!(
            "starts with byte 0x{b:02x}, not '{{': not a JSON model file"
        )),
    }
}

fn io_error(path: &str, e: &std::io::Error) -> Error {
    Error::Io {
        path: path.to_owned(),
        reason: e.to_string(),
    }
}

/// Write a model file's `text` to `path`.
pub(crate) fn write_file(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|e| io_error(&path.display().to_string(), &e))
}

/// Open `path` and parse its at most `max_bytes` bytes with `parse` (given the bytes
/// and the path as the label of error messages).
pub(crate) fn load_file<T>(
    path: &Path,
    max_bytes: u64,
    parse: impl FnOnce(&[u8], &str) -> Result<T>,
) -> Result<T> {
    let label = path.display().to_string();
    let file = File::open(path).map_err(|e| io_error(&label, &e))?;
    let bytes = read_bytes(file, &label, max_bytes)?;
    parse(&bytes, &label)
}

/// A model-format error for `path`.
pub(crate) fn format_error(path: &str, reason: impl Into<String>) -> Error {
    Error::ModelFormat {
        path: path.to_owned(),
        reason: reason.into(),
    }
}

/// The description check shared by every model: the config (if any) gives the model's
/// width and its layout's names, there is one name per feature, and the feature set
/// (if any) is a JSON object.
pub(crate) fn check_description(
    n_features: usize,
    config: Option<&FeatureConfig>,
    feature_names: &[String],
    feature_set: Option<&serde_json::Value>,
) -> Result<()> {
    if let Some(c) = config {
        c.validate()?;
        if c.n_features() != n_features {
            return Err(Error::model(
                "config",
                format!(
                    "the config gives {} features but the model has {n_features}; pass the FeatureConfig the features were made with",
                    c.n_features(),
                ),
            ));
        }
    }
    if feature_names.len() != n_features {
        return Err(Error::model(
            "feature_names",
            format!(
                "{} names for a model of {n_features} features",
                feature_names.len(),
            ),
        ));
    }
    if let Some(c) = config {
        let expected = Layout::new(c).names();
        if let Some(i) = (0..expected.len()).find(|&i| expected[i] != feature_names[i]) {
            return Err(Error::model(
                "feature_names",
                format!(
                    "name {i} is {:?} but the config's layout has {:?} there",
                    feature_names[i], expected[i]
                ),
            ));
        }
    }
    if let Some(v) = feature_set {
        if !v.is_object() {
            return Err(Error::model(
                "feature_set",
                "must be a JSON object (e.g. FeatureSet.to_dict())",
            ));
        }
    }
    Ok(())
}

/// The text of a document of `format` holding `payload` (pretty-printed JSON).
pub(crate) fn write_document<P: Serialize>(format: &str, payload: &P) -> Result<String> {
    let doc = Document {
        format: format.to_owned(),
        version: VERSION,
        checksum: checksum(payload)?,
        model: payload,
    };
    serde_json::to_string_pretty(&doc).map_err(|e| format_error("", e.to_string()))
}

/// The `format` of a file's bytes (BOM skipped): one of [`FORMATS`], in a file of
/// version [`VERSION`]; anything else is an error naming what was found.
pub fn file_format(bytes: &[u8], path: &str) -> Result<&'static str> {
    let bad = |reason: String| format_error(path, reason);
    let bytes = bytes.strip_prefix(BOM).unwrap_or(bytes);
    if let Some(reason) = first_byte_problem(bytes) {
        return Err(bad(reason));
    }
    let header: Header = serde_json::from_slice(bytes).map_err(|e| {
        if e.is_eof() {
            bad(format!("the file ends early (truncated?): {e}"))
        } else {
            bad(format!("not valid JSON: {e}"))
        }
    })?;
    let known = FORMATS.join(", ");
    let format = match header.format.as_ref().map(|v| v.as_str()) {
        Some(Some(f)) => match FORMATS.iter().find(|k| **k == f) {
            Some(k) => *k,
            None => {
                return Err(bad(format!(
                    "format is {f:?}, not one of the model formats ({known})"
                )))
            }
        },
        Some(None) | None => {
            return Err(bad(format!(
                "no \"format\" field: not a hexfeat model file ({known})"
            )))
        }
    };
    match header.version.as_ref().and_then(|v| v.as_u64()) {
        Some(VERSION) => Ok(format),
        Some(other) => Err(bad(format!(
            "file version {other} is not supported; this hexfeat reads version {VERSION}"
        ))),
        None => Err(bad("no integer \"version\" field".into())),
    }
}

/// The payload of a document whose header [`file_format`] accepted, its checksum checked.
pub(crate) fn read_document<P: DeserializeOwned + Serialize>(
    bytes: &[u8],
    path: &str,
) -> Result<P> {
    let bad = |reason: String| format_error(path, reason);
    let bytes = bytes.strip_prefix(BOM).unwrap_or(bytes);
    let doc: Document<P> =
        serde_json::from_slice(bytes).map_err(|e| bad(format!("malformed: {e}")))?;
    let expected = checksum(&doc.model)?;
    if doc.checksum != expected {
        return Err(bad(format!(
            "checksum mismatch (file says {}, content gives {expected}): the file was edited or damaged",
            doc.checksum
        )));
    }
    Ok(doc.model)
}

/// The bytes of an open file of at most `max_bytes` bytes; `path` labels error
/// messages. The size is checked before reading, and the first bytes before the rest.
pub fn read_bytes(mut file: File, path: &str, max_bytes: u64) -> Result<Vec<u8>> {
    let bad = |reason: String| format_error(path, reason);
    let too_big = |n: u64| {
        bad(format!(
            "{} is over the limit of {}; raise max_bytes to read a larger model",
            size(n),
            size(max_bytes)
        ))
    };
    let len = file.metadata().map_err(|e| io_error(path, &e))?.len();
    if len > max_bytes {
        return Err(too_big(len));
    }
    let mut bytes = Vec::new();
    let capacity = usize::try_from(len.saturating_add(1)).unwrap_or(usize::MAX);
    bytes
        .try_reserve_exact(capacity)
        .map_err(|_| bad(format!("cannot allocate {} to read it", size(len))))?;
    (&mut file)
        .take(HEAD_BYTES.min(max_bytes))
        .read_to_end(&mut bytes)
        .map_err(|e| io_error(path, &e))?;
    if let Some(reason) = first_byte_problem(bytes.strip_prefix(BOM).unwrap_or(&bytes)) {
        return Err(bad(reason));
    }
    // One byte more than allowed tells a file that grew since its size was read.
    let rest = max_bytes
        .saturating_add(1)
        .saturating_sub(bytes.len() as u64);
    file.take(rest)
        .read_to_end(&mut bytes)
        .map_err(|e| io_error(path, &e))?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_big(bytes.len() as u64));
    }
    Ok(bytes)
}

impl ModelFile {
    /// Bundle a predictor with its feature description, checking that they agree.
    pub fn new(
        svm: LinearOvoSvm,
        config: Option<FeatureConfig>,
        feature_names: Vec<String>,
        metadata: BTreeMap<String, String>,
    ) -> Result<Self> {
        check_description(svm.n_features(), config.as_ref(), &feature_names, None)?;
        Ok(ModelFile {
            svm,
            config,
            feature_names,
            feature_set: None,
            extras: ModelExtras::default(),
            metadata,
        })
    }

    /// The same model carrying `extras`, checked against the predictor.
    pub fn with_extras(mut self, extras: ModelExtras) -> Result<Self> {
        extras.check(&self.svm)?;
        self.extras = extras;
        Ok(self)
    }

    /// The same model describing its feature set (a JSON object), or none.
    pub fn with_feature_set(mut self, feature_set: Option<serde_json::Value>) -> Result<Self> {
        check_description(
            self.svm.n_features(),
            self.config.as_ref(),
            &self.feature_names,
            feature_set.as_ref(),
        )?;
        self.feature_set = feature_set;
        Ok(self)
    }

    fn payload(&self) -> Payload {
        let f = self.svm.n_features();
        let (calibration, novelty) = self.extras.payloads();
        Payload {
            classes: self.svm.classes().to_vec(),
            config: self.config.clone(),
            feature_names: self.feature_names.clone(),
            feature_set: self.feature_set.clone(),
            scaler: self.svm.scaler().cloned(),
            pairs: self.svm.pairs().iter().map(|&(i, j)| [i, j]).collect(),
            coef: self
                .svm
                .coef()
                .chunks_exact(f)
                .map(<[f64]>::to_vec)
                .collect(),
            intercept: self.svm.intercept().to_vec(),
            calibration,
            novelty,
            metadata: self.metadata.clone(),
        }
    }

    /// The file's text (pretty-printed JSON).
    pub fn to_json(&self) -> Result<String> {
        write_document(FORMAT, &self.payload())
    }

    /// Parse a file's text; `path` only labels error messages.
    pub fn from_json(text: &str, path: &str) -> Result<Self> {
        Self::from_slice(text.as_bytes(), path)
    }

    /// Parse a file's bytes (UTF-8 JSON, an initial byte-order mark skipped); `path`
    /// only labels error messages.
    pub fn from_slice(bytes: &[u8], path: &str) -> Result<Self> {
        let format = file_format(bytes, path)?;
        if format != FORMAT {
            return Err(format_error(
                path,
                format!(
                    "format is {format:?}, expected {FORMAT:?} (hexfeat.load_model reads any model file)"
                ),
            ));
        }
        Self::from_checked_slice(bytes, path)
    }

    /// Parse the bytes of a file whose header [`file_format`] found to be [`FORMAT`].
    pub(crate) fn from_checked_slice(bytes: &[u8], path: &str) -> Result<Self> {
        let bad = |reason: String| format_error(path, reason);
        let m: Payload = read_document(bytes, path)?;
        let f = m.feature_names.len();
        if m.coef.iter().any(|row| row.len() != f) {
            return Err(bad(format!(
                "every coef row must have {f} weights, one per feature name"
            )));
        }
        let pairs: Vec<(usize, usize)> = m.pairs.iter().map(|p| (p[0], p[1])).collect();
        let svm = LinearOvoSvm::new(m.classes, f, m.coef.concat(), m.intercept, m.scaler)
            .map_err(|e| bad(e.to_string()))?;
        if pairs != svm.pairs() {
            return Err(bad(
                "pairs are not the lexicographic one-vs-one pairs of the classes".into(),
            ));
        }
        let extras = ModelExtras::from_payloads(m.calibration, m.novelty, &svm)
            .map_err(|e| bad(e.to_string()))?;
        ModelFile::new(svm, m.config, m.feature_names, m.metadata)
            .and_then(|mf| mf.with_feature_set(m.feature_set))
            .and_then(|mf| mf.with_extras(extras))
            .map_err(|e| bad(e.to_string()))
    }

    /// Write the file.
    pub fn save(&self, path: &Path) -> Result<()> {
        write_file(path, &self.to_json()?)
    }

    /// Read a file of at most [`DEFAULT_MAX_BYTES`].
    pub fn load(path: &Path) -> Result<Self> {
        Self::load_limited(path, DEFAULT_MAX_BYTES)
    }

    /// Read a file of at most `max_bytes` bytes (a larger one is refused unread).
    pub fn load_limited(path: &Path, max_bytes: u64) -> Result<Self> {
        load_file(path, max_bytes, Self::from_slice)
    }

    /// Read an open file of at most `max_bytes` bytes; `path` labels error messages.
    ///
    /// The size is checked before reading, and the first bytes before the rest.
    pub fn read(file: File, path: &str, max_bytes: u64) -> Result<Self> {
        let bytes = read_bytes(file, path, max_bytes)?;
        Self::from_slice(&bytes, path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::classifier::{Label, Scaler};

    fn small() -> ModelFile {
        let svm = LinearOvoSvm::new(
            vec![
                Label::Str("a".into()),
                Label::Str("b".into()),
                Label::Str("c".into()),
            ],
            2,
            vec![0.1, 1.0 / 3.0, -2.5e-300, 7.0, 1e300, -0.0],
            vec![0.5, -1.25, std::f64::consts::PI],
            Some(Scaler {
                mean: vec![1.0, 2.0],
                scale: vec![0.5, 3.0],
            }),
        )
        .unwrap();
        ModelFile::new(svm, None, vec!["x0".into(), "x1".into()], BTreeMap::new()).unwrap()
    }

    #[test]
    fn many_awkward_floats_round_trip() {
        let f = 500;
        let coef: Vec<f64> = (0..f as u64)
            .map(|i| {
                f64::from_bits(0x3FF0_0000_0000_0000 ^ i.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 12)
                    - 1.3
            })
            .collect();
        let svm = LinearOvoSvm::new(vec![Label::Int(0), Label::Int(1)], f, coef, vec![0.1], None)
            .unwrap();
        let names = (0..f).map(|i| format!("x{i}")).collect();
        let m = ModelFile::new(svm, None, names, BTreeMap::new()).unwrap();
        let back = ModelFile::from_json(&m.to_json().unwrap(), "mem").unwrap();
        assert_eq!(back, m);
    }

    #[test]
    fn round_trip_is_exact() {
        let m = small();
        let text = m.to_json().unwrap();
        let back = ModelFile::from_json(&text, "mem").unwrap();
        assert_eq!(back, m);
    }

    #[test]
    fn truncated_edited_and_versioned_files_are_errors() {
        let text = small().to_json().unwrap();
        let e = ModelFile::from_json(&text[..text.len() / 2], "f").unwrap_err();
        assert!(e.to_string().contains("truncated"), "{e}");
        let edited = text.replacen("0.5", "0.6", 1);
        let e = ModelFile::from_json(&edited, "f").unwrap_err();
        assert!(e.to_string().contains("checksum"), "{e}");
        let v2 = text.replacen("\"version\": 1", "\"version\": 2", 1);
        let e = ModelFile::from_json(&v2, "f").unwrap_err();
        assert!(e.to_string().contains("version 2"), "{e}");
        let e = ModelFile::from_json("{\"a\": 1}", "f").unwrap_err();
        assert!(e.to_string().contains("format"), "{e}");
    }

    #[test]
    fn config_and_names_must_agree() {
        let c = FeatureConfig::default();
        let names = Layout::new(&c).names();
        let svm = LinearOvoSvm::new(
            vec![Label::Int(0), Label::Int(1)],
            660,
            vec![0.0; 660],
            vec![0.0],
            None,
        )
        .unwrap();
        assert!(
            ModelFile::new(svm.clone(), Some(c.clone()), names.clone(), BTreeMap::new()).is_ok()
        );
        let mut swapped = names;
        swapped.swap(0, 1);
        assert!(ModelFile::new(svm, Some(c), swapped, BTreeMap::new()).is_err());
    }

    #[test]
    fn a_byte_order_mark_is_skipped_and_non_json_refused_at_its_first_byte() {
        let m = small();
        let text = format!("\u{feff}{}", m.to_json().unwrap());
        assert_eq!(ModelFile::from_json(&text, "bom").unwrap(), m);
        let e = ModelFile::from_slice(b"  \x00\x00", "f").unwrap_err();
        assert!(e.to_string().contains("byte 0x00"), "{e}");
        let e = ModelFile::from_slice(b"[1, 2]", "f").unwrap_err();
        assert!(e.to_string().contains("not a JSON model file"), "{e}");
        assert!(ModelFile::from_slice(b"  ", "f").is_err());
    }

    #[test]
    fn files_over_the_cap_are_refused_by_size() {
        let dir = std::env::temp_dir().join(format!("hexfeat-model-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("m.json");
        let text = small().to_json().unwrap();
        std::fs::write(&path, &text).unwrap();
        assert_eq!(ModelFile::load(&path).unwrap(), small());
        let cap = text.len() as u64 - 1;
        let e = ModelFile::load_limited(&path, cap).unwrap_err();
        let want = format!("{} bytes (", text.len());
        assert!(e.to_string().contains(&want), "{e}");
        assert!(
            e.to_string().contains(&format!("limit of {cap} bytes")),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
