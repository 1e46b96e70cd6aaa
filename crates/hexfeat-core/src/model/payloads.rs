//! The payloads of the model files of one predictor each (the kernel SVM, naive Bayes,
//! logistic regression, boosted trees; the linear SVM's is in [`crate::model::model_file`]),
//! and what every payload holds besides its predictor ([`Description`]).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::features::config::FeatureConfig;
use crate::model::boosting::TreePayload;
use crate::model::classifier::{Label, Scaler};
use crate::model::extras::{CalibrationPayload, NoveltyPayload};
use crate::model::kernel_svm::Kernel;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct KernelPayload {
    pub(crate) classes: Vec<Label>,
    pub(crate) config: Option<FeatureConfig>,
    pub(crate) feature_names: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) feature_set: Option<serde_json::Value>,
    pub(crate) scaler: Option<Scaler>,
    pub(crate) kernel: Kernel,
    pub(crate) n_support: Vec<usize>,
    pub(crate) support_vectors: Vec<Vec<f64>>,
    pub(crate) dual_coef: Vec<Vec<f64>>,
    pub(crate) intercept: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) calibration: Option<CalibrationPayload>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) novelty: Option<NoveltyPayload>,
    pub(crate) metadata: BTreeMap<String, String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct NaiveBayesPayload {
    pub(crate) classes: Vec<Label>,
    pub(crate) config: Option<FeatureConfig>,
    pub(crate) feature_names: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) feature_set: Option<serde_json::Value>,
    pub(crate) scaler: Option<Scaler>,
    pub(crate) theta: Vec<Vec<f64>>,
    pub(crate) var: Vec<Vec<f64>>,
    pub(crate) class_prior: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) calibration: Option<CalibrationPayload>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) novelty: Option<NoveltyPayload>,
    pub(crate) metadata: BTreeMap<String, String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct LogisticPayload {
    pub(crate) classes: Vec<Label>,
    pub(crate) config: Option<FeatureConfig>,
    pub(crate) feature_names: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) feature_set: Option<serde_json::Value>,
    pub(crate) scaler: Option<Scaler>,
    pub(crate) coef: Vec<Vec<f64>>,
    pub(crate) intercept: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) calibration: Option<CalibrationPayload>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) novelty: Option<NoveltyPayload>,
    pub(crate) metadata: BTreeMap<String, String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct BoostingPayload {
    pub(crate) classes: Vec<Label>,
    pub(crate) config: Option<FeatureConfig>,
    pub(crate) feature_names: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) feature_set: Option<serde_json::Value>,
    pub(crate) scaler: Option<Scaler>,
    pub(crate) baseline: Vec<f64>,
    pub(crate) trees: Vec<TreePayload>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) calibration: Option<CalibrationPayload>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) novelty: Option<NoveltyPayload>,
    pub(crate) metadata: BTreeMap<String, String>,
}

/// What every format's file holds besides its predictor.
pub(crate) struct Description {
    pub(crate) config: Option<FeatureConfig>,
    pub(crate) feature_names: Vec<String>,
    pub(crate) feature_set: Option<serde_json::Value>,
    pub(crate) calibration: Option<CalibrationPayload>,
    pub(crate) novelty: Option<NoveltyPayload>,
    pub(crate) metadata: BTreeMap<String, String>,
}

/// The [`Description`] fields of a payload `$m` (moved out).
macro_rules! description {
    ($m:ident) => {
        $crate::model::payloads::Description {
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

pub(crate) use description;
pub(crate) use payload;

/// A per-gait model's file: the description of the features besides the gait column
/// (each gait's model has the same), the gait column, and each gait's route.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PerGaitPayload {
    pub(crate) classes: Vec<Label>,
    pub(crate) config: Option<FeatureConfig>,
    pub(crate) feature_names: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) feature_set: Option<serde_json::Value>,
    pub(crate) gait_column: usize,
    pub(crate) gaits: Vec<GaitPayload>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) pooled: Option<RoutePayload>,
    pub(crate) metadata: BTreeMap<String, String>,
}

/// One gait of a per-gait file: its code and either a model file (any other format,
/// the whole document) or the one class it is answered with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct GaitPayload {
    pub(crate) gait: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) model: Option<serde_json::Value>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) constant: Option<Label>,
}

/// The route of gait codes no gait has: a model file or one class.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RoutePayload {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) model: Option<serde_json::Value>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) constant: Option<Label>,
}
