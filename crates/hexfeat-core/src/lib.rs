//! # hexfeat-core
//!
//! Terrain features from the servos of a legged robot, in pure Rust (no Python):
//! the servo-error window features of Best et al. 2013 (`window`, built from `pchip`,
//! `phase`, `phase_stats`, `spectrum`, `layout`), and the linear one-vs-one SVM
//! predictor (`svm`) with its versioned model file (`model_file`).
//!
//! The numbers are defined by the project's feature spec; every stage lives in a file
//! named for it. Errors are values of [`Error`]; no data path panics.
//!
//! ```
//! use hexfeat_core::{FeatureConfig, ServoLog, WindowExtractor};
//! let cfg = FeatureConfig::default();
//! let ex = WindowExtractor::new(cfg).unwrap();
//! assert_eq!(ex.n_features(), 660);
//! ```

pub mod config;
pub mod error;
pub mod layout;
pub mod leveling;
pub mod model_file;
pub mod pchip;
pub mod phase;
pub mod phase_stats;
pub mod recording;
pub mod servo_log;
pub mod spectrum;
pub mod svm;
pub mod window;

pub use config::FeatureConfig;
pub use error::{Error, Result};
pub use layout::Layout;
pub use leveling::{level_body, BodyLevel};
pub use model_file::ModelFile;
pub use recording::{PhaseErrors, RecordingFeatures};
pub use servo_log::ServoLog;
pub use svm::{Label, LinearOvoSvm, Scaler};
pub use window::{WindowExtractor, WindowScratch};
