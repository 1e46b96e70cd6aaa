//! All windows of a recording, computed in parallel.

use rayon::prelude::*;

use crate::error::{try_zeroed, Error, Result};
use crate::features::servo_log::ServoLog;
use crate::features::window::{
    window_count, window_offset, window_origin, window_starts, WindowExtractor, WindowScratch,
};

/// Most values (windows x features) one call returns: 2e9 doubles, 16 GB.
pub const MAX_OUTPUT_VALUES: usize = 2_000_000_000;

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
    ///
    /// The feature matrix is bounded before anything is allocated: more than
    /// [`MAX_OUTPUT_VALUES`] values (windows x features) is a `Config` error on `hop`;
    /// a matrix within the bound that the machine cannot hold is `OutOfMemory`.
    pub fn recording(
        &self,
        log: &ServoLog,
        hop: f64,
        phase_errors: PhaseErrors,
    ) -> Result<RecordingFeatures> {
        let (first, last) = log.common_span();
        let window_s = self.config().window_s();
        let count = window_count(first, last, window_s, hop)?;
        self.check_log(log)?;
        let f = self.n_features();
        let values = count as u128 * f as u128;
        if values > MAX_OUTPUT_VALUES as u128 {
            return Err(Error::config(
                "hop",
                hop,
                format!(
                    "{count} windows of {f} features are {values} values ({} GB); at most {MAX_OUTPUT_VALUES} values are produced per call: use a longer hop or split the recording",
                    values * 8 / 1_000_000_000
                ),
            ));
        }
        let mut starts = Vec::new();
        starts
            .try_reserve_exact(count)
            .map_err(|_| Error::OutOfMemory {
                arg: "hop".into(),
                what: format!("the start times of {count} windows"),
                bytes: count as u128 * 8,
            })?;
        starts.extend((0..count).map(|m| first + m as f64 * hop));
        let mut features = try_zeroed("hop", "the feature matrix", count * f)?;
        let mut keep = Vec::new();
        keep.try_reserve_exact(count)
            .map_err(|_| Error::OutOfMemory {
                arg: "hop".into(),
                what: format!("the flags of {count} windows"),
                bytes: count as u128,
            })?;
        keep.resize(count, true);
        let prepared = self.prepare(log);
        let (t_ref, frac) = window_origin(first);
        let skip = phase_errors == PhaseErrors::Skip;
        // Only the earliest failing window's error is kept: no per-window result list.
        let first_error = features
            .par_chunks_mut(f)
            .zip(keep.par_iter_mut())
            .enumerate()
            .map_init(
                WindowScratch::default,
                |scratch, (m, (row, kept))| match self.window_with(
                    log,
                    (t_ref, window_offset(frac, m, hop)),
                    scratch,
                    row,
                    Some(&prepared),
                ) {
                    Ok(()) => None,
                    Err(e) if skip && is_phase_error(&e) => {
                        *kept = false;
                        None
                    }
                    Err(e) => Some((m, e)),
                },
            )
            .filter_map(|failed| failed)
            .min_by_key(|(m, _)| *m);
        if let Some((_, e)) = first_error {
            return Err(e);
        }
        if keep.iter().all(|&k| k) {
            return Ok(RecordingFeatures {
                features,
                starts,
                n_features: f,
            });
        }
        compact_kept(&mut features, &mut starts, &keep, f);
        Ok(RecordingFeatures {
            features,
            starts,
            n_features: f,
        })
    }
}

/// Keep the rows `m` of `features` (`f` wide) and `starts` whose `keep[m]` holds, in
/// order, in place: the one compaction of the windows a phase error left out
/// (`recording_features` and the window rule's `feature_set_windows`).
pub(crate) fn compact_kept(
    features: &mut Vec<f64>,
    starts: &mut Vec<f64>,
    keep: &[bool],
    f: usize,
) {
    let mut n_kept = 0;
    for (m, &k) in keep.iter().enumerate() {
        if k {
            if n_kept != m {
                features.copy_within(m * f..(m + 1) * f, n_kept * f);
                starts[n_kept] = starts[m];
            }
            n_kept += 1;
        }
    }
    features.truncate(n_kept * f);
    starts.truncate(n_kept);
}
