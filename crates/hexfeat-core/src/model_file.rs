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
//!     "scaler": { "mean": [...], "scale": [...] } | null,
//!     "pairs": [[0, 1], [0, 2], ...],
//!     "coef": [[...n_features...], ...n_pairs...],
//!     "intercept": [...n_pairs...],
//!     "metadata": { "free": "text" }
//!   }
//! }
//! ```
//! Numbers are written with the shortest representation that reads back to the same
//! `f64`, so a saved model predicts bit for bit as the one in memory. The checksum is
//! computed over the model re-serialized compactly, so re-indenting the file is fine
//! but changing a number, a name or a label is detected. It guards against accidents,
//! not against someone who recomputes it.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::config::FeatureConfig;
use crate::error::{Error, Result};
use crate::layout::Layout;
use crate::svm::{Label, LinearOvoSvm, Scaler};

/// The `format` string of a model file.
pub const FORMAT: &str = "hexfeat-linear-ovo-svm";
/// The file version this build writes and reads.
pub const VERSION: u64 = 1;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Payload {
    classes: Vec<Label>,
    config: Option<FeatureConfig>,
    feature_names: Vec<String>,
    scaler: Option<Scaler>,
    pairs: Vec<[usize; 2]>,
    coef: Vec<Vec<f64>>,
    intercept: Vec<f64>,
    metadata: BTreeMap<String, String>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Document {
    format: String,
    version: u64,
    checksum: String,
    model: Payload,
}

/// A predictor together with what its features mean.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelFile {
    pub svm: LinearOvoSvm,
    /// The feature configuration the model was trained on (None for other feature sets).
    pub config: Option<FeatureConfig>,
    pub feature_names: Vec<String>,
    pub metadata: BTreeMap<String, String>,
}

fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

fn checksum(payload: &Payload) -> Result<String> {
    let compact = serde_json::to_string(payload).map_err(|e| Error::ModelFormat {
        path: String::new(),
        reason: e.to_string(),
    })?;
    Ok(format!("fnv1a64:{:016x}", fnv1a64(compact.as_bytes())))
}

impl ModelFile {
    /// Bundle a predictor with its feature description, checking that they agree.
    pub fn new(
        svm: LinearOvoSvm,
        config: Option<FeatureConfig>,
        feature_names: Vec<String>,
        metadata: BTreeMap<String, String>,
    ) -> Result<Self> {
        if feature_names.len() != svm.n_features() {
            return Err(Error::model(
                "feature_names",
                format!(
                    "{} names for a model of {} features",
                    feature_names.len(),
                    svm.n_features()
                ),
            ));
        }
        if let Some(c) = &config {
            c.validate()?;
            if c.n_features() != svm.n_features() {
                return Err(Error::model(
                    "config",
                    format!(
                        "the config gives {} features but the model has {}",
                        c.n_features(),
                        svm.n_features()
                    ),
                ));
            }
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
        Ok(ModelFile {
            svm,
            config,
            feature_names,
            metadata,
        })
    }

    fn payload(&self) -> Payload {
        let f = self.svm.n_features();
        Payload {
            classes: self.svm.classes().to_vec(),
            config: self.config.clone(),
            feature_names: self.feature_names.clone(),
            scaler: self.svm.scaler().cloned(),
            pairs: self.svm.pairs().iter().map(|&(i, j)| [i, j]).collect(),
            coef: self
                .svm
                .coef()
                .chunks_exact(f)
                .map(<[f64]>::to_vec)
                .collect(),
            intercept: self.svm.intercept().to_vec(),
            metadata: self.metadata.clone(),
        }
    }

    /// The file's text (pretty-printed JSON).
    pub fn to_json(&self) -> Result<String> {
        let model = self.payload();
        let doc = Document {
            format: FORMAT.into(),
            version: VERSION,
            checksum: checksum(&model)?,
            model,
        };
        serde_json::to_string_pretty(&doc).map_err(|e| Error::ModelFormat {
            path: String::new(),
            reason: e.to_string(),
        })
    }

    /// Parse a file's text; `path` only labels error messages.
    pub fn from_json(text: &str, path: &str) -> Result<Self> {
        let bad = |reason: String| Error::ModelFormat {
            path: path.to_owned(),
            reason,
        };
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| {
            if e.is_eof() {
                bad(format!("the file ends early (truncated?): {e}"))
            } else {
                bad(format!("not valid JSON: {e}"))
            }
        })?;
        match value.get("format").and_then(|v| v.as_str()) {
            Some(FORMAT) => {}
            Some(other) => return Err(bad(format!("format is {other:?}, expected {FORMAT:?}"))),
            None => return Err(bad(format!("no \"format\" field: not a {FORMAT} file"))),
        }
        match value.get("version").and_then(|v| v.as_u64()) {
            Some(VERSION) => {}
            Some(other) => {
                return Err(bad(format!(
                    "file version {other} is not supported; this hexfeat reads version {VERSION}"
                )))
            }
            None => return Err(bad("no integer \"version\" field".into())),
        }
        let doc: Document =
            serde_json::from_value(value).map_err(|e| bad(format!("malformed: {e}")))?;
        let expected = checksum(&doc.model)?;
        if doc.checksum != expected {
            return Err(bad(format!(
                "checksum mismatch (file says {}, content gives {expected}): the file was edited or damaged",
                doc.checksum
            )));
        }
        let m = doc.model;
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
        ModelFile::new(svm, m.config, m.feature_names, m.metadata).map_err(|e| bad(e.to_string()))
    }

    /// Write the file.
    pub fn save(&self, path: &std::path::Path) -> Result<()> {
        let text = self.to_json()?;
        std::fs::write(path, text).map_err(|e| Error::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })
    }

    /// Read a file.
    pub fn load(path: &std::path::Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::from_json(&text, &path.display().to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
