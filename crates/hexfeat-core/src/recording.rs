//! All windows of a recording, computed in parallel.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::servo_log::ServoLog;
use crate::window::{window_starts, WindowExtractor, WindowScratch};

/// What to do with a window whose gait phase cannot be determined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PhaseErrors {
    /// Fail the whole call with the earliest such window's error.
    #[default]
    Raise,
    /// Leave such windows out (robot standing still, a stumble).
    Skip,
}

/// Feature rows of a recording: `features` is row-major `(starts.len(), n_features)`.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingFeatures {
    pub features: Vec<f64>,
    pub starts: Vec<f64>,
    pub n_features: usize,
}

fn is_phase_error(e: &Error) -> bool {
    matches!(e, Error::NoGaitCycle { .. } | Error::EmptyPhaseBin { .. })
}

impl WindowExtractor {
    /// Start times of the windows of `log` with hop `hop` seconds.
    pub fn starts(&self, log: &ServoLog, hop: f64) -> Result<Vec<f64>> {
        let (first, last) = log.common_span();
        window_starts(first, last, self.config().window_s(), hop)
    }

    /// Every window of `log`, `hop` seconds apart, in parallel over rayon's pool.
    pub fn recording(
        &self,
        log: &ServoLog,
        hop: f64,
        phase_errors: PhaseErrors,
    ) -> Result<RecordingFeatures> {
        let starts = self.starts(log, hop)?;
        self.check_log(log)?;
        let prepared = self.prepare(log);
        let f = self.n_features();
        let mut features = vec![0.0; starts.len() * f];
        let results: Vec<Result<()>> = features
            .par_chunks_mut(f)
            .zip(starts.par_iter())
            .map_init(WindowScratch::default, |scratch, (row, &t0)| {
                self.window_with(log, t0, scratch, row, Some(&prepared))
            })
            .collect();
        let mut keep = Vec::with_capacity(starts.len());
        for r in results {
            match r {
                Ok(()) => keep.push(true),
                Err(e) if phase_errors == PhaseErrors::Skip && is_phase_error(&e) => {
                    keep.push(false)
                }
                Err(e) => return Err(e),
            }
        }
        if keep.iter().all(|&k| k) {
            return Ok(RecordingFeatures {
                features,
                starts,
                n_features: f,
            });
        }
        let mut kept_rows = Vec::with_capacity(features.len());
        let mut kept_starts = Vec::new();
        for ((row, &t0), &k) in features.chunks_exact(f).zip(&starts).zip(&keep) {
            if k {
                kept_rows.extend_from_slice(row);
                kept_starts.push(t0);
            }
        }
        Ok(RecordingFeatures {
            features: kept_rows,
            starts: kept_starts,
            n_features: f,
        })
    }
}
