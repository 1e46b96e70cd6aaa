//! The payloads of the model files of one predictor each (the kernel SVM, naive Bayes,
//! logistic regression, boosted trees; the linear SVM's, of the same macro, is in
//! [`crate::model::model_file`]), and what every payload holds besides its predictor
//! ([`Description`]).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::features::config::FeatureConfig;
use crate::model::boosting::TreePayload;
use crate::model::classifier::Label;
use crate::model::extras::{CalibrationPayload, NoveltyPayload};
use crate::model::kernel_svm::Kernel;

/// A predictor's payload struct: the fields every such file holds (`classes`, `config`,
/// `feature_names`, `feature_set`, `scaler`), the predictor's own, then the extras
/// (`calibration`, `novelty`) and `metadata` — in this order, the order of the file's
/// keys. A macro rather than `#[serde(flatten)]` of a common struct: serde does not
/// support `deny_unknown_fields` with `flatten` (an unknown key would pass, or be named
/// without the expected ones, serde-rs/serde#1957), and the errors that name a file's
/// fields come from it.
macro_rules! predictor_payload {
    ($(#[$doc:meta])* $name:ident { $($field:ident: $ty:ty),* $(,)? }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, PartialEq, ::serde::Serialize, ::serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        pub(crate) struct $name {
            pub(crate) classes: Vec<$crate::model::classifier::Label>,
            pub(crate) config: Option<$crate::features::config::FeatureConfig>,
            pub(crate) feature_names: Vec<String>,
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub(crate) feature_set: Option<::serde_json::Value>,
            pub(crate) scaler: Option<$crate::model::classifier::Scaler>,
            $(pub(crate) $field: $ty,)*
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub(crate) calibration: Option<$crate::model::extras::CalibrationPayload>,
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub(crate) novelty: Option<$crate::model::extras::NoveltyPayload>,
            pub(crate) metadata: ::std::collections::BTreeMap<String, String>,
        }
    };
}

pub(crate) use predictor_payload;

predictor_payload!(
    /// `"hexfeat-kernel-ovo-svm"`.
    KernelPayload {
        kernel: Kernel,
        n_support: Vec<usize>,
        support_vectors: Vec<Vec<f64>>,
        dual_coef: Vec<Vec<f64>>,
        intercept: Vec<f64>,
    }
);

predictor_payload!(
    /// `"hexfeat-gaussian-nb"`.
    NaiveBayesPayload {
        theta: Vec<Vec<f64>>,
        var: Vec<Vec<f64>>,
        class_prior: Vec<f64>,
    }
);

predictor_payload!(
    /// `"hexfeat-logistic-regression"`.
    LogisticPayload {
        coef: Vec<Vec<f64>>,
        intercept: Vec<f64>,
    }
);

predictor_payload!(
    /// `"hexfeat-gradient-boosting"`.
    BoostingPayload {
        baseline: Vec<f64>,
        trees: Vec<TreePayload>,
    }
);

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
