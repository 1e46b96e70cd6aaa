//! The features: Best et al.'s servo-error window features (docs/math.md §1: PCHIP, the
//! window grid and extractor, gait phase, phase-bin statistics, the windowed spectrum,
//! the layout, every window of a recording), Hoffmann et al.'s period features (§3), the
//! multi-channel resampling and window rule, and feature sets over any channel.

pub mod channel_blocks;
pub mod channel_pattern;
pub mod config;
pub mod featureset;
pub mod featureset_batch;
pub mod featureset_desc;
pub mod gravity;
pub mod invariant;
pub mod layout;
pub mod pchip;
pub mod period;
pub(crate) mod period_kernels;
pub mod phase;
pub mod phase_stats;
pub mod recording;
pub mod resample;
pub mod servo_log;
pub mod spectrum;
pub mod vibration;
pub mod window;
pub mod window_rule;
