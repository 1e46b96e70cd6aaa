//! Any exported classifier, and the file of any of them.
//!
//! [`AnyModel`] is the linear SVM, the kernel SVM, the Gaussian naive Bayes, the
//! logistic regression, the gradient-boosted trees or the per-gait model (one saved
//! model of another format per gait) behind one [`Classifier`]
//! ([`AnyModel::classifier`], the one per-format dispatch); [`SavedModel`] is one of
//! them with the description of its features (config, names, feature set, metadata) and its extras
//! (calibration, novelty score), read from and written to the model file of its format
//! (`docs/model-format.md`): `"hexfeat-linear-ovo-svm"` exactly as [`ModelFile`] writes
//! it, `"hexfeat-kernel-ovo-svm"`, `"hexfeat-gaussian-nb"`,
//! `"hexfeat-logistic-regression"`, `"hexfeat-gradient-boosting"`, `"hexfeat-per-gait"`.
//! Every format's file is read through one `assemble` (the predictor, then its extras
//! checked against it); a per-gait file's models are each read as a file of their own.

use std::collections::BTreeMap;
use std::fs::File;
use std::path::Path;

use crate::error::{Error, Result};
use crate::features::config::FeatureConfig;
use crate::model::boosting::{GradientBoosting, TreePayload};
use crate::model::classifier::{Classifier, Label};
use crate::model::extras::ModelExtras;
use crate::model::kernel_svm::KernelOvoSvm;
use crate::model::logistic::LogisticRegression;
use crate::model::model_file::{
    check_description, file_format, format_error, load_file, read_bytes, read_document,
    write_document, write_file, ModelFile, BOOSTING_FORMAT, DEFAULT_MAX_BYTES, FORMAT,
    KERNEL_FORMAT, LOGISTIC_FORMAT, NAIVE_BAYES_FORMAT, PER_GAIT_FORMAT,
};
use crate::model::naive_bayes::{first_max, GaussianNaiveBayes};
use crate::model::payloads::{
    description, payload, BoostingPayload, Description, GaitPayload, KernelPayload,
    LogisticPayload, NaiveBayesPayload, PerGaitPayload, RoutePayload,
};
use crate::model::per_gait::{check_no_gait, GaitModel, PerGait, Route};
use crate::model::svm::LinearOvoSvm;

/// One of the exported classifiers.
#[derive(Debug, Clone, PartialEq)]
pub enum AnyModel {
    Linear(LinearOvoSvm),
    Kernel(KernelOvoSvm),
    NaiveBayes(GaussianNaiveBayes),
    Logistic(LogisticRegression),
    Boosting(GradientBoosting),
    /// One saved model (of another format) or one class per gait code.
    PerGait(PerGait<SavedModel>),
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
            AnyModel::PerGait(_) => PER_GAIT_FORMAT,
        }
    }

    /// The gait rule of every front end ([`crate::model::per_gait::PerGait::check_gait`],
    /// [`crate::model::per_gait::check_no_gait`]): a per-gait model needs the code of
    /// the gait a recording is walked in, any other model takes none. Returns the code.
    pub fn check_gait(&self, gait: Option<f64>) -> Result<Option<f64>> {
        match self {
            AnyModel::PerGait(pg) => pg.check_gait(gait).map(Some),
            other => {
                let name = format!("a {:?} model", other.format());
                check_no_gait(gait, Some(&name)).map(|()| None)
            }
        }
    }

    /// The classifier of a recording walked in gait `gait` (checked by
    /// [`AnyModel::check_gait`]): the model itself, or a per-gait model's model for that
    /// one gait (rows of the features alone, the gait code inserted).
    pub fn for_gait(self, gait: Option<f64>) -> Result<Box<dyn Classifier>> {
        let code = self.check_gait(gait)?;
        match (self, code) {
            (AnyModel::PerGait(pg), Some(code)) => Ok(Box::new(pg.in_gait(code)?)),
            (other, _) => Ok(Box::new(other)),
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
            AnyModel::PerGait(m) => m,
        }
    }

    /// The features the description names: every column but a per-gait model's gait
    /// column.
    pub fn described_features(&self) -> usize {
        match self {
            AnyModel::PerGait(m) => m.n_gait_features(),
            other => other.n_features(),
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

/// A gait's model of a per-gait file: `model` (the whole document of another
/// format, read as a file of its own) or `constant`, exactly one; errors name `field`.
fn read_route(
    field: &str,
    model: Option<serde_json::Value>,
    constant: Option<Label>,
) -> Result<Route<SavedModel>> {
    match (model, constant) {
        (Some(doc), None) => {
            let inner = serde_json::to_vec(&doc)
                .map_err(|e| e.to_string())
                .and_then(|bytes| {
                    SavedModel::from_slice(&bytes, field).map_err(|e| match e {
                        Error::ModelFormat { reason, .. } => reason,
                        other => other.to_string(),
                    })
                })
                .map_err(|reason| Error::model(&format!("{field}.model"), reason))?;
            if matches!(inner.model, AnyModel::PerGait(_)) {
                return Err(Error::model(
                    &format!("{field}.model"),
                    "a per-gait model cannot hold another per-gait model",
                ));
            }
            Ok(Route::Model(inner))
        }
        (None, Some(c)) => Ok(Route::Constant(c)),
        (Some(_), Some(_)) => Err(Error::model(
            field,
            "give a \"model\" or a \"constant\" (the one class of a gait), not both",
        )),
        (None, None) => Err(Error::model(
            field,
            "expected a \"model\" (a model file of another format) or a \"constant\" (the one class of a gait)",
        )),
    }
}

/// The first difference between gait model `field`'s description and the per-gait
/// model's, as an error naming the field.
fn check_same_description(
    field: &str,
    inner: &SavedModel,
    config: Option<&FeatureConfig>,
    names: &[String],
    feature_set: Option<&serde_json::Value>,
) -> Result<()> {
    if inner.feature_names != names {
        let i = (0..names.len().max(inner.feature_names.len()))
            .find(|&i| inner.feature_names.get(i) != names.get(i))
            .unwrap_or(0);
        return Err(Error::model(
            &format!("{field}.feature_names"),
            format!(
                "feature {i} is {:?}, the per-gait model's is {:?} (every gait's model names the same features)",
                inner.feature_names.get(i),
                names.get(i)
            ),
        ));
    }
    if inner.config.as_ref() != config {
        return Err(Error::model(
            &format!("{field}.config"),
            "differs from the per-gait model's config",
        ));
    }
    if inner.feature_set.as_ref() != feature_set {
        return Err(Error::model(
            &format!("{field}.feature_set"),
            "differs from the per-gait model's feature_set",
        ));
    }
    Ok(())
}

/// A per-gait model's file payload.
fn per_gait_payload(d: &SavedModel, m: &PerGait<SavedModel>) -> Result<PerGaitPayload> {
    let doc = |inner: &SavedModel| -> Result<serde_json::Value> {
        serde_json::from_str(&inner.to_json()?).map_err(|e| format_error("", e.to_string()))
    };
    let route = |r: &Route<SavedModel>| -> Result<(Option<serde_json::Value>, Option<Label>)> {
        Ok(match r {
            Route::Model(inner) => (Some(doc(inner)?), None),
            Route::Constant(c) => (None, Some(c.clone())),
        })
    };
    let mut gaits = Vec::new();
    for (gait, r) in m.gaits() {
        let (model, constant) = route(r)?;
        gaits.push(GaitPayload {
            gait,
            model,
            constant,
        });
    }
    let pooled = match m.pooled() {
        Some(r) => {
            let (model, constant) = route(r)?;
            Some(RoutePayload { model, constant })
        }
        None => None,
    };
    Ok(PerGaitPayload {
        classes: m.classes().to_vec(),
        config: d.config.clone(),
        feature_names: d.feature_names.clone(),
        feature_set: d.feature_set.clone(),
        gait_column: m.gait_column(),
        gaits,
        pooled,
        metadata: d.metadata.clone(),
    })
}

/// The saved model of a per-gait file's payload (its classes checked against the
/// union of its gaits').
fn read_per_gait(m: PerGaitPayload) -> Result<SavedModel> {
    let mut gaits = Vec::with_capacity(m.gaits.len());
    for (i, g) in m.gaits.into_iter().enumerate() {
        gaits.push((
            g.gait,
            read_route(&format!("gaits[{i}]"), g.model, g.constant)?,
        ));
    }
    let pooled = m
        .pooled
        .map(|p| read_route("pooled", p.model, p.constant))
        .transpose()?;
    let saved = SavedModel::per_gait(
        m.gait_column,
        gaits,
        pooled,
        m.config,
        m.feature_names,
        m.feature_set,
        m.metadata,
    )?;
    if saved.model.classes() != m.classes.as_slice() {
        return Err(Error::model(
            "classes",
            format!(
                "the file lists {:?}, its gaits' models and constants give {:?}",
                m.classes,
                saved.model.classes()
            ),
        ));
    }
    Ok(saved)
}

impl Classifier for SavedModel {
    fn classes(&self) -> &[Label] {
        self.model.classes()
    }
    fn n_features(&self) -> usize {
        self.model.n_features()
    }
    fn n_scores(&self) -> usize {
        self.model.n_scores()
    }
    fn scores(&self, x: &[f64]) -> Result<Vec<f64>> {
        self.model.scores(x)
    }
    fn choose(&self, scores: &[f64]) -> usize {
        self.model.choose(scores)
    }
    fn scores_are_proba(&self) -> bool {
        self.model.scores_are_proba()
    }
    fn class_of(&self, x: &[f64], scores: &[f64]) -> Result<usize> {
        self.model.class_of(x, scores)
    }
    fn predict_indices(&self, x: &[f64]) -> Result<Vec<usize>> {
        self.model.predict_indices(x)
    }
}

/// A gait's model gives the probabilities of [`SavedModel::predict_proba`]: its own or
/// its calibration map's.
impl GaitModel for SavedModel {
    fn has_probabilities(&self) -> bool {
        self.extras.calibration.is_some() || self.model.scores_are_proba()
    }
    fn probabilities(&self, x: &[f64]) -> Result<Vec<f64>> {
        self.predict_proba(x)
    }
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
            model.described_features(),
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

    /// A per-gait model: rows of the described features with the gait code inserted at
    /// `gait_column`, each routed to its gait's model (which must all describe their
    /// features as `config`, `feature_names`, `feature_set` do) or constant, codes no
    /// gait has to `pooled` (none: an error). Errors name the field (`gaits[i].model`,
    /// `gaits[i].gait`, `gait_column`, ...).
    #[allow(clippy::too_many_arguments)]
    pub fn per_gait(
        gait_column: usize,
        gaits: Vec<(f64, Route<SavedModel>)>,
        pooled: Option<Route<SavedModel>>,
        config: Option<FeatureConfig>,
        feature_names: Vec<String>,
        feature_set: Option<serde_json::Value>,
        metadata: BTreeMap<String, String>,
    ) -> Result<Self> {
        let fields = gaits
            .iter()
            .enumerate()
            .map(|(i, (_, r))| (format!("gaits[{i}].model"), r))
            .chain(pooled.as_ref().map(|r| ("pooled.model".to_string(), r)));
        for (field, r) in fields {
            if let Route::Model(inner) = r {
                if matches!(inner.model, AnyModel::PerGait(_)) {
                    return Err(Error::model(
                        &field,
                        "a per-gait model cannot hold another per-gait model",
                    ));
                }
                check_same_description(
                    &field,
                    inner,
                    config.as_ref(),
                    &feature_names,
                    feature_set.as_ref(),
                )?;
            }
        }
        let model = PerGait::new(gait_column, feature_names.len(), gaits, pooled)?;
        SavedModel::new(
            AnyModel::PerGait(model),
            config,
            feature_names,
            feature_set,
            metadata,
        )
    }

    /// The same model carrying `extras`, checked against the predictor (a per-gait
    /// model carries none of its own: each gait's model carries its own).
    pub fn with_extras(mut self, extras: ModelExtras) -> Result<Self> {
        if matches!(self.model, AnyModel::PerGait(_)) && extras != ModelExtras::default() {
            let field = if extras.calibration.is_some() {
                "calibration"
            } else {
                "novelty"
            };
            return Err(Error::model(
                field,
                "a per-gait model carries no calibration map or novelty score of its own; give each gait's model its own",
            ));
        }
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
            AnyModel::PerGait(m) => write_document(PER_GAIT_FORMAT, &per_gait_payload(d, m)?),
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
            PER_GAIT_FORMAT => {
                let m: PerGaitPayload = read_document(bytes, path)?;
                read_per_gait(m).map_err(|e| format_error(path, e.to_string()))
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
mod tests;
