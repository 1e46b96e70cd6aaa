//! `hexfeat._native`: the thin PyO3 layer over `hexfeat-core`.
//!
//! Wrappers take NumPy views, hand slices to the core, map core errors onto the
//! Python exceptions of `hexfeat.errors`, and release the GIL for heavy work.
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod any_model;
mod args;
mod boosting;
mod channel_blocks;
mod channel_stream;
mod contact;
mod errors;
mod features;
mod kinematics;
mod leveling;
mod logistic;
mod model_common;
mod models;
mod per_gait;
mod period;
mod streaming;
mod svm;
mod window_rule;

use pyo3::prelude::*;

#[pymodule]
mod _native {
    #[pymodule_export]
    use super::any_model::{load_model_py, model_from_json_py, model_with_extras_py};
    #[pymodule_export]
    use super::boosting::PyGradientBoostedTrees;
    #[pymodule_export]
    use super::channel_blocks::{
        feature_set_segments_py, gravity_aligned_py, grid_points_py, phase_bin_block_py,
        resample_sensors_py, spectrum_block_py,
    };
    #[pymodule_export]
    use super::channel_stream::PyFeatureSetSpec;
    #[pymodule_export]
    use super::contact::PyContactDetector;
    #[pymodule_export]
    use super::features::{
        gait_phase_py, pchip_py, recording_features_py, window_error_py, window_features_py,
        PyFeatureConfig,
    };
    #[pymodule_export]
    use super::kinematics::{level_body_batch_py, PyHexapod};
    #[pymodule_export]
    use super::leveling::{level_body_fast_py, level_body_py};
    #[pymodule_export]
    use super::logistic::PyLogisticRegression;
    #[pymodule_export]
    use super::models::{PyGaussianNaiveBayes, PyKernelOvoSvm};
    #[pymodule_export]
    use super::per_gait::{check_gait_py, PyPerGaitModel};
    #[pymodule_export]
    use super::period::{
        period_feature_names_py, period_features_batch_py, period_features_fast_py,
        period_features_py,
    };
    #[pymodule_export]
    use super::streaming::PyChannelStream;
    #[pymodule_export]
    use super::svm::PyLinearOvoSvm;
    #[pymodule_export]
    use super::window_rule::{feature_set_windows_py, resolve_channels_py, rule_windows_py};

    use pyo3::prelude::*;

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        m.add("__version__", env!("CARGO_PKG_VERSION"))?;
        // The core's bound on windows, shared by the Python paths' hop rules.
        m.add("MAX_WINDOWS", hexfeat_core::window::MAX_WINDOWS)?;
        m.add(
            "MAX_BUFFERED_ROWS",
            hexfeat_core::streaming::MAX_BUFFERED_ROWS,
        )
    }
}
