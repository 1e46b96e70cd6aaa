//! Any exported classifier, and the file of any of them.
//!
//! [`AnyModel`] is the linear SVM, the kernel SVM, the Gaussian naive Bayes, the
//! logistic regression or the gradient-boosted trees behind one [`Classifier`]
//! ([`AnyModel::classifier`], the one per-format dispatch); [`SavedModel`] is one of
//! them with the description of its features (config, names, feature set, metadata) and its extras
//! (calibration, novelty score), read from and written to the model file of its format
//! (`docs/model-format.md`): `"hexfeat-linear-ovo-svm"` exactly as [`ModelFile`] writes
//! it, `"hexfeat-kernel-ovo-svm"`, `"hexfeat-gaussian-nb"`,
//! `"hexfeat-logistic-regression"`, `"hexfeat-gradient-boosting"`. Every format's file
//! is read through one `assemble` (the predictor, then its extras checked against it).

use std::collections::BTreeMap;
use std::fs::File;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::features::config::FeatureConfig;
use crate::model::boosting::{GradientBoosting, TreePayload};
use crate::model::classifier::{Classifier, Label, Scaler};
use crate::model::extras::{CalibrationPayload, ModelExtras, NoveltyPayload};
use crate::model::kernel_svm::{Kernel, KernelOvoSvm};
use crate::model::logistic::LogisticRegression;
use crate::model::model_file::{
    check_description, file_format, format_error, load_file, read_bytes, read_document,
    write_document, write_file, ModelFile, BOOSTING_FORMAT, DEFAULT_MAX_BYTES, FORMAT,
    KERNEL_FORMAT, LOGISTIC_FORMAT, NAIVE_BAYES_FORMAT,
};
use crate::model::naive_bayes::{first_max, GaussianNaiveBayes};
use crate::model::svm::LinearOvoSvm;

/// One of the exported classifiers.
#[derive(Debug, Clone, PartialEq)]
pub enum AnyModel {
    Linear(LinearOvoSvm),
    Kernel(KernelOvoSvm),
    NaiveBayes(GaussianNaiveBayes),
    Logistic(LogisticRegression),
    Boosting(GradientBoosting),
}

impl AnyModel {
    /// The `format` string of the model's file.
    pub fn format(&self) -> &'static str {
        match self {
            AnyModel::Linear(_) => FORMAT,
            AnyModel::Kernel(_) => KERNEL_FORMAT,
            AnyModel::NaiveBayes(_) => NAIVE_BAYES_FORMAT,
            AnyModel::Logistic(_) => LOGISTIC_FORMAT,
            AnyModel::Boosting(_) => BOOSTING_FORMAT,
        }
    }

    /// The predictor as the one trait object: every per-format dispatch goes
    /// through here.
    pub fn classifier(&self) -> &dyn Classifier {
        match self {
            AnyModel::Linear(m) => m,
            AnyModel::Kernel(m) => m,
            AnyModel::NaiveBayes(m) => m,
            AnyModel::Logistic(m) => m,
            AnyModel::Boosting(m) => m,
        }
    }
}

/// [`Classifier`] for a model whose scores are its probabilities (`predict_proba`)
/// and whose prediction is scikit-learn's own rule (naive Bayes: the first maximum of
/// the joint log likelihood; logistic regression and boosted trees: from the decisions;
/// the maximum probability is the same class except where rounding ties two of them).
macro_rules! proba_classifier {
    ($($model:ty),+) => {$(
        impl Classifier for $model {
            fn classes(&self) -> &[Label] {
                <$model>::classes(self)
            }
            fn n_features(&self) -> usize {
                <$model>::n_features(self)
            }
            fn n_scores(&self) -> usize {
                self.classes().len()
            }
            fn scores(&self, x: &[f64]) -> Result<Vec<f64>> {
                self.predict_proba(x)
            }
            fn choose(&self, scores: &[f64]) -> usize {
                first_max(scores)
            }
            fn scores_are_proba(&self) -> bool {
                true
            }
            fn class_of(&self, x: &[f64], _scores: &[f64]) -> Result<usize> {
                <$model>::predict_indices(self, x)?
                    .first()
                    .copied()
                    .ok_or_else(|| Error::model("X", "no row to predict"))
            }
            fn predict_indices(&self, x: &[f64]) -> Result<Vec<usize>> {
                <$model>::predict_indices(self, x)
            }
        }
    )+};
}

proba_classifier!(GaussianNaiveBayes, LogisticRegression, GradientBoosting);

impl Classifier for AnyModel {
    fn classes(&self) -> &[Label] {
        self.classifier().classes()
    }
    fn n_features(&self) -> usize {
        self.classifier().n_features()
    }
    fn n_scores(&self) -> usize {
        self.classifier().n_scores()
    }
    fn scores(&self, x: &[f64]) -> Result<Vec<f64>> {
        self.classifier().scores(x)
    }
    fn choose(&self, scores: &[f64]) -> usize {
        self.classifier().choose(scores)
    }
    fn scores_are_proba(&self) -> bool {
        self.classifier().scores_are_proba()
    }
    fn class_of(&self, x: &[f64], scores: &[f64]) -> Result<usize> {
        self.classifier().class_of(x, scores)
    }
    fn predict_indices(&self, x: &[f64]) -> Result<Vec<usize>> {
        self.classifier().predict_indices(x)
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct KernelPayload {
    classes: Vec<Label>,
    config: Option<FeatureConfig>,
    feature_names: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    feature_set: Option<serde_json::Value>,
    scaler: Option<Scaler>,
    kernel: Kernel,
    n_support: Vec<usize>,
    support_vectors: Vec<Vec<f64>>,
    dual_coef: Vec<Vec<f64>>,
    intercept: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    calibration: Option<CalibrationPayload>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    novelty: Option<NoveltyPayload>,
    metadata: BTreeMap<String, String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct NaiveBayesPayload {
    classes: Vec<Label>,
    config: Option<FeatureConfig>,
    feature_names: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    feature_set: Option<serde_json::Value>,
    scaler: Option<Scaler>,
    theta: Vec<Vec<f64>>,
    var: Vec<Vec<f64>>,
    class_prior: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    calibration: Option<CalibrationPayload>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    novelty: Option<NoveltyPayload>,
    metadata: BTreeMap<String, String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct LogisticPayload {
    classes: Vec<Label>,
    config: Option<FeatureConfig>,
    feature_names: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    feature_set: Option<serde_json::Value>,
    scaler: Option<Scaler>,
    coef: Vec<Vec<f64>>,
    intercept: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    calibration: Option<CalibrationPayload>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    novelty: Option<NoveltyPayload>,
    metadata: BTreeMap<String, String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct BoostingPayload {
    classes: Vec<Label>,
    config: Option<FeatureConfig>,
    feature_names: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    feature_set: Option<serde_json::Value>,
    scaler: Option<Scaler>,
    baseline: Vec<f64>,
    trees: Vec<TreePayload>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    calibration: Option<CalibrationPayload>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    novelty: Option<NoveltyPayload>,
    metadata: BTreeMap<String, String>,
}

/// What every format's file holds besides its predictor.
struct Description {
    config: Option<FeatureConfig>,
    feature_names: Vec<String>,
    feature_set: Option<serde_json::Value>,
    calibration: Option<CalibrationPayload>,
    novelty: Option<NoveltyPayload>,
    metadata: BTreeMap<String, String>,
}

/// The [`Description`] fields of a payload `$m` (moved out).
macro_rules! description {
    ($m:ident) => {
        Description {
            config: $m.config,
            feature_names: $m.feature_names,
            feature_set: $m.feature_set,
            calibration: $m.calibration,
            novelty: $m.novelty,
            metadata: $m.metadata,
        }
    };
}

/// A payload of `$kind` with the description of `$d` and the predictor's own fields.
macro_rules! payload {
    ($kind:ident, $d:expr, $model:expr, { $($field:ident: $value:expr),* $(,)? }) => {{
        let (calibration, novelty) = $d.extras.payloads();
        $kind {
            classes: $model.classes().to_vec(),
            config: $d.config.clone(),
            feature_names: $d.feature_names.clone(),
            feature_set: $d.feature_set.clone(),
            scaler: $model.scaler().cloned(),
            $($field: $value,)*
            calibration,
            novelty,
            metadata: $d.metadata.clone(),
        }
    }};
}

/// The saved model of a file's predictor (built by `model`) and description: the
/// extras checked against the predictor, every error a format error of `path`.
fn assemble(path: &str, model: Result<AnyModel>, d: Description) -> Result<SavedModel> {
    let bad = |e: Error| format_error(path, e.to_string());
    let model = model.map_err(bad)?;
    let extras = ModelExtras::from_payloads(d.calibration, d.novelty, model.classifier());
    SavedModel::new(model, d.config, d.feature_names, d.feature_set, d.metadata)
        .and_then(|s| s.with_extras(extras?))
        .map_err(bad)
}

fn rows(flat: &[f64], width: usize) -> Vec<Vec<f64>> {
    flat.chunks_exact(width.max(1))
        .map(<[f64]>::to_vec)
        .collect()
}

/// Rows of equal `width` joined, or an error naming `field`.
fn join(field: &str, rows: Vec<Vec<f64>>, width: usize, path: &str) -> Result<Vec<f64>> {
    if let Some(i) = rows.iter().position(|r| r.len() != width) {
        return Err(format_error(
            path,
            format!(
                "{field}: row {i} has {} values, expected {width} (one per {})",
                rows[i].len(),
                if field == "dual_coef" {
                    "support vector"
                } else {
                    "feature name"
                }
            ),
        ));
    }
    Ok(rows.concat())
}

/// A classifier with what its features mean: the unit of a model file.
#[derive(Debug, Clone, PartialEq)]
pub struct SavedModel {
    pub model: AnyModel,
    /// The servo-feature configuration the model was trained on, if any.
    pub config: Option<FeatureConfig>,
    pub feature_names: Vec<String>,
    /// The JSON description of the feature set the model expects, if any (opaque here;
    /// the Python layer reads `FeatureSet.to_dict()` from it).
    pub feature_set: Option<serde_json::Value>,
    /// The calibration map and novelty score, if any (checked against `model`).
    pub extras: ModelExtras,
    pub metadata: BTreeMap<String, String>,
}

impl From<ModelFile> for SavedModel {
    fn from(m: ModelFile) -> Self {
        SavedModel {
            model: AnyModel::Linear(m.svm),
            config: m.config,
            feature_names: m.feature_names,
            feature_set: m.feature_set,
            extras: m.extras,
            metadata: m.metadata,
        }
    }
}

impl SavedModel {
    /// Bundle a classifier with its feature description, checking that they agree.
    pub fn new(
        model: AnyModel,
        config: Option<FeatureConfig>,
        feature_names: Vec<String>,
        feature_set: Option<serde_json::Value>,
        metadata: BTreeMap<String, String>,
    ) -> Result<Self> {
        check_description(
            model.n_features(),
            config.as_ref(),
            &feature_names,
            feature_set.as_ref(),
        )?;
        Ok(SavedModel {
            model,
            config,
            feature_names,
            feature_set,
            extras: ModelExtras::default(),
            metadata,
        })
    }

    /// The same model carrying `extras`, checked against the predictor.
    pub fn with_extras(mut self, extras: ModelExtras) -> Result<Self> {
        extras.check(&self.model)?;
        self.extras = extras;
        Ok(self)
    }

    /// Probabilities `(n_rows, C)` of row-major `x`
    /// ([`crate::model::extras::predict_proba`]).
    pub fn predict_proba(&self, x: &[f64]) -> Result<Vec<f64>> {
        crate::model::extras::predict_proba(&self.model, &self.extras, x)
    }

    /// Novelty scores `(n_rows,)` of row-major `x`.
    pub fn novelty_score(&self, x: &[f64]) -> Result<Vec<f64>> {
        crate::model::extras::novelty_score(&self.extras, x)
    }

    /// The file's text (pretty-printed JSON).
    pub fn to_json(&self) -> Result<String> {
        let d = self;
        match &self.model {
            AnyModel::Linear(svm) => ModelFile::new(
                svm.clone(),
                d.config.clone(),
                d.feature_names.clone(),
                d.metadata.clone(),
            )?
            .with_feature_set(d.feature_set.clone())?
            .with_extras(d.extras.clone())?
            .to_json(),
            AnyModel::Kernel(m) => {
                let p = payload!(KernelPayload, d, m, {
                    kernel: m.kernel().clone(),
                    n_support: m.n_support().to_vec(),
                    support_vectors: rows(m.support_vectors(), m.n_features()),
                    dual_coef: rows(m.dual_coef(), m.n_sv()),
                    intercept: m.intercept().to_vec(),
                });
                write_document(KERNEL_FORMAT, &p)
            }
            AnyModel::NaiveBayes(m) => {
                let p = payload!(NaiveBayesPayload, d, m, {
                    theta: rows(m.theta(), m.n_features()),
                    var: rows(m.var(), m.n_features()),
                    class_prior: m.class_prior().to_vec(),
                });
                write_document(NAIVE_BAYES_FORMAT, &p)
            }
            AnyModel::Logistic(m) => {
                let p = payload!(LogisticPayload, d, m, {
                    coef: rows(m.coef(), m.n_features()),
                    intercept: m.intercept().to_vec(),
                });
                write_document(LOGISTIC_FORMAT, &p)
            }
            AnyModel::Boosting(m) => {
                let p = payload!(BoostingPayload, d, m, {
                    baseline: m.baseline().to_vec(),
                    trees: m.trees().iter().map(TreePayload::of).collect(),
                });
                write_document(BOOSTING_FORMAT, &p)
            }
        }
    }

    /// Parse a file's text; `path` only labels error messages.
    pub fn from_json(text: &str, path: &str) -> Result<Self> {
        Self::from_slice(text.as_bytes(), path)
    }

    /// Parse a model file of any format (UTF-8 JSON, a byte-order mark skipped).
    pub fn from_slice(bytes: &[u8], path: &str) -> Result<Self> {
        match file_format(bytes, path)? {
            KERNEL_FORMAT => {
                let m: KernelPayload = read_document(bytes, path)?;
                let f = m.feature_names.len();
                let n_sv = m.support_vectors.len();
                let sv = join("support_vectors", m.support_vectors, f, path)?;
                let dc = join("dual_coef", m.dual_coef, n_sv, path)?;
                let svm = KernelOvoSvm::new(
                    m.classes,
                    f,
                    m.kernel,
                    sv,
                    m.n_support,
                    dc,
                    m.intercept,
                    m.scaler,
                );
                assemble(path, svm.map(AnyModel::Kernel), description!(m))
            }
            NAIVE_BAYES_FORMAT => {
                let m: NaiveBayesPayload = read_document(bytes, path)?;
                let f = m.feature_names.len();
                let theta = join("theta", m.theta, f, path)?;
                let var = join("var", m.var, f, path)?;
                let nb = GaussianNaiveBayes::new(m.classes, f, theta, var, m.class_prior, m.scaler);
                assemble(path, nb.map(AnyModel::NaiveBayes), description!(m))
            }
            LOGISTIC_FORMAT => {
                let m: LogisticPayload = read_document(bytes, path)?;
                let f = m.feature_names.len();
                let coef = join("coef", m.coef, f, path)?;
                let lr = LogisticRegression::new(m.classes, f, coef, m.intercept, m.scaler);
                assemble(path, lr.map(AnyModel::Logistic), description!(m))
            }
            BOOSTING_FORMAT => {
                let m: BoostingPayload = read_document(bytes, path)?;
                let f = m.feature_names.len();
                let trees: Result<Vec<_>> = m
                    .trees
                    .into_iter()
                    .enumerate()
                    .map(|(i, t)| t.tree(f, &format!("trees[{i}]")))
                    .collect();
                let gb = trees
                    .and_then(|t| GradientBoosting::new(m.classes, f, m.baseline, t, m.scaler));
                assemble(path, gb.map(AnyModel::Boosting), description!(m))
            }
            _ => Ok(ModelFile::from_checked_slice(bytes, path)?.into()),
        }
    }

    /// Write the file.
    pub fn save(&self, path: &Path) -> Result<()> {
        write_file(path, &self.to_json()?)
    }

    /// Read a model file of any format, of at most [`DEFAULT_MAX_BYTES`].
    pub fn load(path: &Path) -> Result<Self> {
        load_file(path, DEFAULT_MAX_BYTES, Self::from_slice)
    }

    /// Read an open model file of at most `max_bytes` bytes (a larger one is refused
    /// unread); `path` labels error messages.
    pub fn read(file: File, path: &str, max_bytes: u64) -> Result<Self> {
        let bytes = read_bytes(file, path, max_bytes)?;
        Self::from_slice(&bytes, path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kernel() -> SavedModel {
        let svm = KernelOvoSvm::new(
            vec![Label::Int(1), Label::Int(2), Label::Int(5)],
            2,
            Kernel::Rbf { gamma: 0.3 },
            vec![0.1, 1.0 / 3.0, -2.5e-300, 7.0, 1e300, -0.0, 0.5, 0.25],
            vec![1, 2, 1],
            vec![0.5, -0.25, 1.5, 2.0, 0.1, 0.2, -0.3, 0.4],
            vec![0.5, -1.25, std::f64::consts::PI],
            Some(Scaler {
                mean: vec![1.0, 2.0],
                scale: vec![0.5, 3.0],
            }),
        )
        .unwrap();
        let fs = serde_json::json!({"format": "hexfeat.featureset", "names": ["a", "b"]});
        SavedModel::new(
            AnyModel::Kernel(svm),
            None,
            vec!["a".into(), "b".into()],
            Some(fs),
            BTreeMap::new(),
        )
        .unwrap()
    }

    fn bayes() -> SavedModel {
        let nb = GaussianNaiveBayes::new(
            vec![Label::Str("x".into()), Label::Str("y".into())],
            2,
            vec![0.1, 0.2, 1e-300, 3.0],
            vec![1.0 / 7.0, 2.0, 3.0, 4.0],
            vec![0.3, 0.7],
            None,
        )
        .unwrap();
        SavedModel::new(
            AnyModel::NaiveBayes(nb),
            None,
            vec!["f0".into(), "f1".into()],
            None,
            BTreeMap::from([("k".to_string(), "v".to_string())]),
        )
        .unwrap()
    }

    fn boosting() -> SavedModel {
        use crate::model::boosting::{Tree, TreeArrays};
        let tree = |v: f64| {
            Tree::new(
                TreeArrays {
                    feature: vec![1, 0, 0],
                    threshold: vec![f64::INFINITY, 0.0, 0.0],
                    missing_left: vec![false, false, false],
                    left: vec![1, 0, 0],
                    right: vec![2, 0, 0],
                    value: vec![0.0, v, -v / 3.0],
                    is_leaf: vec![false, true, true],
                },
                2,
                "t",
            )
            .unwrap()
        };
        let gb = GradientBoosting::new(
            vec![Label::Int(0), Label::Int(1), Label::Int(2)],
            2,
            vec![0.1, -0.2, 1.0 / 3.0],
            vec![
                tree(0.1),
                tree(0.2),
                tree(-0.7),
                tree(1e-300),
                tree(0.5),
                tree(2.0),
            ],
            None,
        )
        .unwrap();
        SavedModel::new(
            AnyModel::Boosting(gb),
            None,
            vec!["a".into(), "b".into()],
            None,
            BTreeMap::new(),
        )
        .unwrap()
    }

    #[test]
    fn boosting_files_carry_infinite_thresholds() {
        let m = boosting();
        let text = m.to_json().unwrap();
        assert!(text.contains("\"inf\""), "{text}");
        let back = SavedModel::from_json(&text, "mem").unwrap();
        assert_eq!(back, m);
        let x = [0.0, f64::NAN, 1.0, 5.0];
        assert_eq!(back.predict_proba(&x).unwrap(), m.model.scores(&x).unwrap());
        let bad = text.replacen("\"inf\"", "\"huge\"", 1);
        let e = SavedModel::from_json(&bad, "f").unwrap_err();
        assert!(e.to_string().contains("threshold"), "{e}");
    }

    #[test]
    fn every_format_round_trips_exactly() {
        for m in [kernel(), bayes(), boosting()] {
            let text = m.to_json().unwrap();
            assert_eq!(SavedModel::from_json(&text, "mem").unwrap(), m);
        }
        let lin = LinearOvoSvm::new(
            vec![Label::Int(0), Label::Int(1)],
            1,
            vec![0.5],
            vec![0.1],
            None,
        )
        .unwrap();
        let mf = ModelFile::new(lin, None, vec!["x".into()], BTreeMap::new()).unwrap();
        let text = mf.to_json().unwrap();
        assert!(
            !text.contains("feature_set"),
            "v1 files are written as before"
        );
        let any = SavedModel::from_json(&text, "mem").unwrap();
        assert_eq!(any.to_json().unwrap(), text);
        assert!(matches!(any.model, AnyModel::Linear(_)));
    }

    #[test]
    fn edited_and_inconsistent_files_are_errors() {
        let text = kernel().to_json().unwrap();
        let e = SavedModel::from_json(&text.replacen("0.3", "0.4", 1), "f").unwrap_err();
        assert!(e.to_string().contains("checksum"), "{e}");
        let e = SavedModel::from_json(&text[..text.len() - 10], "f").unwrap_err();
        assert!(e.to_string().contains("truncated"), "{e}");
        let e = ModelFile::from_json(&text, "f").unwrap_err();
        assert!(e.to_string().contains("load_model"), "{e}");
        let other = text.replacen(KERNEL_FORMAT, "hexfeat-forest", 1);
        let e = SavedModel::from_json(&other, "f").unwrap_err();
        assert!(e.to_string().contains("\"hexfeat-forest\""), "{e}");
        let e = SavedModel::new(
            bayes().model,
            None,
            vec!["f0".into()],
            None,
            BTreeMap::new(),
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("feature_names"), "{e}");
        let e = SavedModel::new(
            bayes().model,
            None,
            vec!["f0".into(), "f1".into()],
            Some(serde_json::json!([1])),
            BTreeMap::new(),
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("feature_set"), "{e}");
    }

    #[test]
    fn extras_round_trip_and_hostile_extras_name_the_field() {
        let cal = r#"{"method": "logistic", "coef": [[1.5, -0.5, 0.0], [0.25, 2.0, 0.0], [0.0, 1.0, 0.5]], "intercept": [0.1, 0.2, 0.3]}"#;
        let nov = r#"{"method": "loglik", "mean": [1.0, 2.0], "scale": [0.5, 3.0], "theta": [[0.0, 1.0], [1.0, 0.0]], "var": [[1.0, 2.0], [0.5, 1.0]], "class_prior": [0.4, 0.6], "threshold": 3.25}"#;
        let m = kernel();
        let extras = ModelExtras::from_json(Some(cal), Some(nov), &m.model).unwrap();
        let m = m.with_extras(extras).unwrap();
        let text = m.to_json().unwrap();
        let back = SavedModel::from_json(&text, "mem").unwrap();
        assert_eq!(back, m);
        let x = [0.5, 1.5, -1.0, 2.0];
        let p = back.predict_proba(&x).unwrap();
        assert!(p
            .chunks(3)
            .all(|r| (r.iter().sum::<f64>() - 1.0).abs() < 1e-15));
        assert_eq!(back.novelty_score(&x).unwrap().len(), 2);
        // a calibration of the wrong width, a negative variance: errors naming the field
        let wide = cal.replace("[1.5, -0.5, 0.0]", "[1.5, -0.5, 0.0, 1.0]");
        let e = ModelExtras::from_json(Some(&wide), None, &m.model).unwrap_err();
        assert!(e.to_string().starts_with("calibration.coef"), "{e}");
        let neg = nov.replace("[0.5, 1.0]", "[0.5, -1.0]");
        let e = ModelExtras::from_json(None, Some(&neg), &m.model).unwrap_err();
        assert!(e.to_string().starts_with("novelty.var"), "{e}");
        // no calibration: an SVM has no probabilities; naive Bayes has its own
        assert!(kernel().predict_proba(&x).is_err());
        assert_eq!(
            bayes().predict_proba(&x).unwrap(),
            bayes().model.scores(&x).unwrap()
        );
    }

    #[test]
    fn any_model_predicts_through_the_trait() {
        let m = bayes().model;
        let x = [0.0, 0.0, 5.0, 5.0];
        let AnyModel::NaiveBayes(nb) = &m else {
            unreachable!()
        };
        assert_eq!(
            Classifier::predict_indices(&m, &x).unwrap(),
            nb.predict_indices(&x).unwrap()
        );
        assert_eq!(m.scores(&x).unwrap(), nb.predict_proba(&x).unwrap());
        assert_eq!(m.n_scores(), 2);
    }
}
