//! A feature set over many windows of one recording on the grid, in parallel: the batch
//! of `FeatureSet.transform` in the core (each window [`FeatureSetSpec::window_into`],
//! so bit for bit the window's features however the windows are split over threads).

use std::cell::RefCell;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::features::featureset::{FeatureScratch, FeatureSetSpec};
use crate::features::period::{Segment, MAX_BATCH_VALUES};

thread_local! {
    /// The buffers of [`feature_set_segments`] on this thread, kept from call to call.
    static FEATURES: RefCell<FeatureScratch> = RefCell::new(FeatureScratch::default());
}

/// `run` with this thread's feature buffers (a fresh set if they are in use further up
/// the stack): the FFT plans and buffers are made once per thread, not per rayon job.
pub(crate) fn with_feature_scratch<R>(run: impl FnOnce(&mut FeatureScratch) -> R) -> R {
    FEATURES.with(|cell| match cell.try_borrow_mut() {
        Ok(mut scratch) => run(&mut scratch),
        Err(_) => run(&mut FeatureScratch::default()),
    })
}

/// The feature vectors of the windows `segments` of a recording on the grid, `x`
/// row-major `(n_total, spec.n_channels())`: row-major `(segments.len(),
/// spec.n_features())`, row `i` [`FeatureSetSpec::window_into`] of the rows
/// `segments[i].start ..+ length`, the windows in parallel (rayon) with one scratch per
/// thread. Errors: a segment outside `x` or an output beyond [`MAX_BATCH_VALUES`]
/// (`Shape`), else the error of the first window (in order) that fails.
pub fn feature_set_segments(
    spec: &FeatureSetSpec,
    x: &[f64],
    segments: &[Segment],
) -> Result<Vec<f64>> {
    let c = spec.n_channels();
    if c == 0 || !x.len().is_multiple_of(c) {
        return Err(Error::shape(
            "x",
            format!("a row-major (n, {c}) array"),
            format!("{} values", x.len()),
        ));
    }
    let n_total = x.len() / c;
    let width = spec.n_features();
    let Some(size) = segments
        .len()
        .checked_mul(width)
        .filter(|&v| v <= MAX_BATCH_VALUES)
    else {
        return Err(Error::shape(
            "starts",
            format!("at most {MAX_BATCH_VALUES} output values (windows × features)"),
            format!("{} windows × {width} features", segments.len()),
        ));
    };
    for (i, s) in segments.iter().enumerate() {
        if s.length == 0 || s.start.checked_add(s.length).is_none_or(|e| e > n_total) {
            return Err(Error::shape(
                &format!("starts[{i}]"),
                format!("a window of 1 or more rows inside the {n_total} rows of x"),
                format!("start {} + length {}", s.start, s.length),
            ));
        }
    }
    let mut out = vec![0.0; size];
    if size == 0 {
        return Ok(out);
    }
    let failed = out
        .par_chunks_mut(width)
        .zip(segments.par_iter())
        .enumerate()
        .filter_map(|(i, (row, s))| {
            let window = &x[s.start * c..(s.start + s.length) * c];
            with_feature_scratch(|scratch| spec.window_into(window, scratch, row))
                .err()
                .map(|e| (i, e))
        })
        .min_by_key(|(i, _)| *i);
    match failed {
        None => Ok(out),
        Some((_, e)) => Err(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::featureset::Block;

    #[test]
    fn feature_set_segments_are_its_windows() {
        let (n, c) = (300, 3);
        let x: Vec<f64> = (0..n * c)
            .map(|i| ((i / c) as f64 * 0.13 + (i % c) as f64).sin() + 0.01 * (i % 7) as f64)
            .collect();
        let spec = FeatureSetSpec::new(
            vec![
                Block::PeriodStats {
                    channels: vec![2, 0],
                },
                Block::Spectrum {
                    channels: vec![1],
                    n_bins: 4,
                },
            ],
            c,
            50.0,
        )
        .unwrap();
        let segs = [(0, 40), (33, 60), (240, 60), (5, 12)]
            .map(|(start, length)| Segment { start, length });
        let got = feature_set_segments(&spec, &x, &segs).unwrap();
        assert_eq!(got.len(), segs.len() * spec.n_features());
        for (row, s) in got.chunks_exact(spec.n_features()).zip(&segs) {
            let one = spec
                .window(&x[s.start * c..(s.start + s.length) * c])
                .unwrap();
            assert_eq!(row, &one[..]);
        }
        assert!(feature_set_segments(&spec, &x, &[]).unwrap().is_empty());
        let outside = [Segment {
            start: 290,
            length: 20,
        }];
        assert!(matches!(
            feature_set_segments(&spec, &x, &outside),
            Err(Error::Shape { .. })
        ));
        // the first failing window's error: too few samples for the period features
        let short = [
            Segment {
                start: 0,
                length: 40,
            },
            Segment {
                start: 0,
                length: 5,
            },
        ];
        assert!(feature_set_segments(&spec, &x, &short).is_err());
    }
}
