//! Every exported classifier, and the one interface they share.
//!
//! Layers, bottom up (no module uses one above it):
//! - [`classifier`]: class labels, the scaler, the one-vs-one pairs, the vote and the
//!   label rule, and the [`Classifier`](classifier::Classifier) trait;
//! - `validate`: the checks every model's constructor shares;
//! - [`svm`] (linear one-vs-one SVM), [`kernel_svm`] (kernel SVM),
//!   [`naive_bayes`] (Gaussian naive Bayes), [`logistic`] (logistic regression),
//!   [`boosting`] (gradient-boosted trees): the predictors;
//! - `fields`: reading a model file's JSON objects field by field (errors name the field);
//! - `svm_top_label`: the top-label calibration map of an SVM's vote;
//! - [`calibration`]: the calibration maps of a model's scores a model file may carry;
//! - [`extras`]: a calibration map and a novelty score a model file may carry;
//! - [`model_file`]: the linear SVM's file and the shared envelope (`docs/model-format.md`);
//! - [`per_gait`]: one classifier per gait, rows routed by their gait code;
//! - `payloads`: the files' payloads of the predictors but the linear SVM's;
//! - [`any_model`]: any model file, any predictor ([`any_model::SavedModel`]).

pub mod any_model;
pub mod boosting;
pub mod calibration;
pub mod classifier;
pub mod extras;
mod fields;
pub mod kernel_svm;
pub mod logistic;
pub mod model_file;
pub mod naive_bayes;
pub(crate) mod payloads;
pub mod per_gait;
pub mod svm;
mod svm_top_label;
mod validate;
