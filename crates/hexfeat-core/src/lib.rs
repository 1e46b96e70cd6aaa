//! # hexfeat-core
//!
//! Terrain features from the servos of a legged robot, in pure Rust (no Python):
//! the servo-error window features of Best et al. 2013 (`window`, built from `pchip`,
//! `phase`, `phase_stats`, `spectrum`, `layout`), and the linear one-vs-one SVM
//! predictor (`svm`) with its versioned model file (`model_file`).
//!
//! The numbers are defined by the project's feature spec (`docs/math.md`); every stage
//! lives in a file named for it. Errors are values of [`Error`]; no data path panics.
//!
//! ## Limits
//!
//! Every allocation derived from a user's number is bounded before it is made, so bad
//! sizes are errors, never an abort of the process:
//!
//! | bound | value | error |
//! |---|---|---|
//! | servos, phase bins ([`config`]) | 1 ..= 100 000 each | `Config` |
//! | grid points per window `N` | 3 ..= 10^7 ([`config::MAX_GRID`]) | `Config` |
//! | features per window `S (5B + K + 5)` | <= 10^7 ([`config::MAX_FEATURES`]) | `Config` |
//! | grid values per window `N S` | <= 10^8 ([`config::MAX_GRID_VALUES`]) | `Config` |
//! | windows per call | <= 5 * 10^7 ([`window::MAX_WINDOWS`]) | `Config` on `hop` |
//! | output values per call (windows x features) | <= 2 * 10^9, 16 GB ([`recording::MAX_OUTPUT_VALUES`]) | `Config` on `hop` |
//!
//! Within the bounds, an output the machine cannot hold is [`Error::OutOfMemory`]. Each
//! stage runs in O(n log n) of its input (large phase bins are sorted, the spacing rule
//! of the gait minima queries an ordered set). Window grids are built relative to the
//! window start, on the timestamps' exact offsets to the whole second of the first
//! sample ([`window::window_origin`]): timestamps near the Unix epoch give the features
//! of the same times shifted by whole seconds, bit for bit. Finite input whose result
//! overflows double precision (errors near 1e155 square to infinity) is
//! [`Error::NonFiniteOutput`], naming the output.
//!
//! ```
//! use hexfeat_core::{FeatureConfig, Label, LinearOvoSvm, ModelFile, ServoLog, WindowExtractor};
//!
//! // 20 s of six servos at 20 Hz: timestamps (n,), goal and actual (n, 6), row-major.
//! let n = 400;
//! let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.05).collect();
//! let goal: Vec<f64> = t
//!     .iter()
//!     .flat_map(|&ti| (0..6).map(move |s| 512.0 + 100.0 * (7.0 * ti + s as f64).cos()))
//!     .collect();
//! let actual: Vec<f64> = goal.iter().map(|g| g + 3.0).collect();
//! let log = ServoLog::from_row_major(&t, &[n], &goal, &[n, 6], &actual, &[n, 6])?;
//!
//! let extractor = WindowExtractor::new(FeatureConfig::default())?;
//! let x = extractor.window(&log, 1.0)?; // one window: 660 features
//! assert_eq!(x.len(), 660);
//!
//! // A model as `LinearOvoSvm.save` writes it; here a trivial one built in place.
//! let svm = LinearOvoSvm::new(
//!     vec![Label::Str("grass".into()), Label::Str("rocks".into())],
//!     660,
//!     vec![0.0; 660],
//!     vec![1.0],
//!     None,
//! )?;
//! let names = extractor.layout().names();
//! let file = ModelFile::new(svm, Some(FeatureConfig::default()), names, Default::default())?;
//! let model = ModelFile::from_json(&file.to_json()?, "terrain.json")?; // or ModelFile::load(path)
//! assert_eq!(model.svm.predict(&x)?, vec![Label::Str("rocks".into())]);
//! # Ok::<(), hexfeat_core::Error>(())
//! ```

pub mod error;
pub mod features;
pub mod io;
pub mod model;
pub mod robot;
pub mod streaming;

// The stage modules under their earlier paths (`hexfeat_core::pchip`, ...), for users of
// the crate; inside it, paths name the folders.
pub use features::{
    channel_blocks, config, featureset, featureset_batch, layout, pchip, period, phase,
    phase_stats, recording, resample, servo_log, spectrum, window, window_rule,
};
pub use robot::{contact, kinematics, leveling, leveling_batch};

pub use error::{Error, Result};
pub use features::channel_blocks::{phase_bin_block, spectrum_block};
pub use features::config::FeatureConfig;
pub use features::featureset::{Block, ExternalBlock, FeatureScratch, FeatureSetSpec};
pub use features::featureset_batch::feature_set_segments;
pub use features::featureset_desc::{ExtractorDesc, FeatureSetDesc};
pub use features::layout::Layout;
pub use features::period::{
    channel_period_features, period_feature_names, period_features, period_features_batch,
    PeriodScratch, Segment, N_PERIOD_FEATURES, PERIOD_FEATURE_NAMES,
};
pub use features::recording::{PhaseErrors, RecordingFeatures};
pub use features::servo_log::ServoLog;
pub use features::window::{WindowExtractor, WindowScratch};
pub use features::window_rule::{feature_set_windows, WindowRule};
pub use io::{ChannelRecording, Sensor};
pub use model::any_model::{AnyModel, SavedModel};
pub use model::boosting::{GradientBoosting, Tree, TreeArrays};
pub use model::classifier::Classifier;
pub use model::classifier::{Label, Scaler};
pub use model::extras::{Calibration, ModelExtras, Novelty};
pub use model::kernel_svm::{Kernel, KernelOvoSvm};
pub use model::logistic::LogisticRegression;
pub use model::model_file::ModelFile;
pub use model::naive_bayes::GaussianNaiveBayes;
pub use model::svm::LinearOvoSvm;
pub use robot::contact::{ContactConfig, ContactDetector, ContactOutcome, MAX_CONTACT_SERVOS};
pub use robot::kinematics::{Hexapod, LegGeometry};
pub use robot::leveling::{level_body, BodyLevel};
pub use robot::leveling_batch::{level_body_batch, BodyLevelBatch};
pub use streaming::{
    Outcome, SkipReason, Smoothing, StreamOptions, StreamingClassifier, WindowResult,
};
