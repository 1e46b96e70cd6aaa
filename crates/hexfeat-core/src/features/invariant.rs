//! The period-feature blocks that transfer between runs (docs/math.md §5,
//! `hexfeat.features.invariant`), over one window of the grid:
//!
//! - `Demeaned`: the 19 period features of `x − x̄` (`x̄` the window mean of each
//!   channel) without `mean` and `integral` ([`DEMEANED_FEATURES`], 17 per channel):
//!   an offset of a channel cancels;
//! - `SpeedNormalised`: the scale features of the period features of `x`
//!   ([`SPEED_SCALED_FEATURES`], 8 per channel) divided by `v̄ + floor_mps`, `v̄` the
//!   window's mean of `|v|` over every sample of the speed channels.
//!
//! (The third, `GravityAligned`, derives its channels in [`crate::features::gravity`].)
//! The window mean and `v̄` are sums from the first row to the last, divided by the
//! count; NumPy sums pairwise, so the two agree to rounding, not bit for bit.

use crate::error::{check_finite, Error, Result};
use crate::features::period::{PeriodScratch, N_PERIOD_FEATURES, PERIOD_FEATURE_NAMES};

/// The period features `Demeaned` keeps, as indices into [`PERIOD_FEATURE_NAMES`]:
/// every one but `mean` (2) and `integral` (11), which are about zero.
pub const DEMEANED_FEATURES: [usize; 17] =
    [0, 1, 3, 4, 5, 6, 7, 8, 9, 10, 12, 13, 14, 15, 16, 17, 18];

/// The period features that scale with a signal's amplitude and not its offset (`std`,
/// the differences, the spectral peaks' amplitudes), as indices into
/// [`PERIOD_FEATURE_NAMES`]: what `SpeedNormalised` divides by the speed.
pub const SPEED_SCALED_FEATURES: [usize; 8] = [6, 7, 8, 9, 10, 14, 16, 18];

/// The name suffix of feature `j` of [`DEMEANED_FEATURES`] or [`SPEED_SCALED_FEATURES`].
pub fn feature_name(j: usize) -> &'static str {
    PERIOD_FEATURE_NAMES[j]
}

/// Each column of the row-major `x` (`n_channels` wide) minus its mean over the rows,
/// in place (the mean summed from the first row to the last).
pub fn demean(x: &mut [f64], n_channels: usize) {
    if n_channels == 0 || x.is_empty() {
        return;
    }
    let n = (x.len() / n_channels) as f64;
    let mut mean = vec![0.0; n_channels];
    for row in x.chunks_exact(n_channels) {
        for (m, v) in mean.iter_mut().zip(row) {
            *m += v;
        }
    }
    for m in &mut mean {
        *m /= n;
    }
    for row in x.chunks_exact_mut(n_channels) {
        for (v, m) in row.iter_mut().zip(&mean) {
            *v -= m;
        }
    }
}

/// `v̄`: the mean of `|x[k, j]|` over every row `k` of the row-major window `x`
/// (`n_channels` wide) and every column `j` of `speed`. Errors: a non-finite speed
/// sample, an empty window.
pub fn mean_abs_speed(x: &[f64], n_channels: usize, speed: &[usize]) -> Result<f64> {
    if speed.is_empty() || n_channels == 0 || x.len() < n_channels {
        return Err(Error::shape(
            "speed",
            "one or more speed channels over a non-empty window",
            format!("{} channels, {} values", speed.len(), x.len()),
        ));
    }
    let mut sum = 0.0;
    for (k, row) in x.chunks_exact(n_channels).enumerate() {
        for &j in speed {
            let v = row[j];
            if !v.is_finite() {
                return Err(Error::NonFinite {
                    arg: format!("x[:, {j}] (speed)"),
                    index: k,
                    value: v,
                });
            }
            sum += v.abs();
        }
    }
    Ok(sum / ((x.len() / n_channels) * speed.len()) as f64)
}

/// The `Demeaned` block of the `k` channels `picked` (row-major, `n × k`, the window's
/// channels already picked; demeaned in place) sampled at `fs` Hz into `out` (`17 k`
/// values, channel after channel), `full` a buffer for the 19 period features.
pub fn demeaned_into(
    picked: &mut [f64],
    k: usize,
    fs: f64,
    period: &mut PeriodScratch,
    full: &mut Vec<f64>,
    out: &mut [f64],
) -> Result<()> {
    check_finite("x", picked)?;
    demean(picked, k);
    full.clear();
    full.resize(k * N_PERIOD_FEATURES, 0.0);
    period.period(picked, k, fs, full)?;
    select(full, &DEMEANED_FEATURES, 1.0, out);
    Ok(())
}

/// The `SpeedNormalised` block of the `k` channels `picked` (row-major, `n × k`) into
/// `out` (`8 k` values, channel after channel): the scale features of their period
/// features over `scale`, the window's `v̄ + floor_mps` ([`mean_abs_speed`]).
pub fn speed_normalised_into(
    picked: &[f64],
    k: usize,
    fs: f64,
    scale: f64,
    period: &mut PeriodScratch,
    full: &mut Vec<f64>,
    out: &mut [f64],
) -> Result<()> {
    full.clear();
    full.resize(k * N_PERIOD_FEATURES, 0.0);
    period.period(picked, k, fs, full)?;
    select(full, &SPEED_SCALED_FEATURES, scale, out);
    if let Some(j) = out.iter().position(|v| !v.is_finite()) {
        return Err(Error::NonFiniteOutput {
            arg: "SpeedNormalised".into(),
            what: format!(
                "feature {} of channel {}",
                feature_name(SPEED_SCALED_FEATURES[j % SPEED_SCALED_FEATURES.len()]),
                j / SPEED_SCALED_FEATURES.len()
            ),
            value: out[j],
            cause: format!("divided by v̄ + floor_mps = {scale}"),
        });
    }
    Ok(())
}

/// The features `keep` of each channel's 19 in `full`, each divided by `by`, into `out`.
fn select(full: &[f64], keep: &[usize], by: f64, out: &mut [f64]) {
    for (src, dst) in full
        .chunks_exact(N_PERIOD_FEATURES)
        .zip(out.chunks_exact_mut(keep.len()))
    {
        for (d, &j) in dst.iter_mut().zip(keep) {
            *d = if by == 1.0 { src[j] } else { src[j] / by };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::period::period_features;

    #[test]
    fn the_kept_features_are_the_named_ones() {
        let names: Vec<&str> = DEMEANED_FEATURES.iter().map(|&j| feature_name(j)).collect();
        assert!(!names.contains(&"mean") && !names.contains(&"integral"));
        assert_eq!(names.len(), N_PERIOD_FEATURES - 2);
        let scaled: Vec<&str> = SPEED_SCALED_FEATURES
            .iter()
            .map(|&j| feature_name(j))
            .collect();
        assert_eq!(
            scaled,
            [
                "std",
                "diff1_max",
                "diff2_max",
                "diff1_mean",
                "diff2_mean",
                "peak1_amp",
                "peak2_amp",
                "peak3_amp"
            ]
        );
    }

    #[test]
    fn demeaned_is_the_period_features_of_the_centred_signal() {
        // x = 3 + sin: the centred signal by hand is sin minus its mean
        let n = 64;
        let s: Vec<f64> = (0..n).map(|k| (0.3 * k as f64).sin()).collect();
        let sbar = s.iter().sum::<f64>() / n as f64;
        let mut x: Vec<f64> = s.iter().map(|v| 3.0 + v).collect();
        let centred: Vec<f64> = s.iter().map(|v| v - sbar).collect();
        let want = period_features(&centred, 1, 50.0).unwrap();
        let mut out = vec![0.0; 17];
        let (mut p, mut full) = (PeriodScratch::new(), Vec::new());
        demeaned_into(&mut x, 1, 50.0, &mut p, &mut full, &mut out).unwrap();
        for (i, &j) in DEMEANED_FEATURES.iter().enumerate() {
            let tol = 1e-12 * (1.0 + want[j].abs());
            assert!((out[i] - want[j]).abs() < tol, "{}", feature_name(j));
        }
        let mut nan = vec![1.0, f64::NAN, 2.0, 3.0, 4.0, 5.0, 6.0];
        assert!(matches!(
            demeaned_into(&mut nan, 1, 50.0, &mut p, &mut full, &mut out),
            Err(Error::NonFinite { .. })
        ));
    }

    #[test]
    fn speed_normalised_divides_by_the_mean_absolute_speed() {
        // rows [x, v1, v2]: v̄ = mean(|v1|, |v2|) over the rows, by hand 0.5
        let n = 40;
        let mut x = Vec::new();
        for k in 0..n {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            x.extend([(0.7 * k as f64).cos(), 0.4 * sign, 0.6]);
        }
        let v = mean_abs_speed(&x, 3, &[1, 2]).unwrap();
        assert!((v - 0.5).abs() < 1e-15, "{v}");
        let col: Vec<f64> = x.iter().step_by(3).copied().collect();
        let want = period_features(&col, 1, 20.0).unwrap();
        let (mut p, mut full, mut out) = (PeriodScratch::new(), Vec::new(), vec![0.0; 8]);
        speed_normalised_into(&col, 1, 20.0, v + 0.05, &mut p, &mut full, &mut out).unwrap();
        for (i, &j) in SPEED_SCALED_FEATURES.iter().enumerate() {
            assert_eq!(out[i], want[j] / 0.55, "{}", feature_name(j));
        }
        x[3 * 7 + 2] = f64::INFINITY;
        assert!(matches!(
            mean_abs_speed(&x, 3, &[1, 2]),
            Err(Error::NonFinite { index: 7, .. })
        ));
        assert!(mean_abs_speed(&x, 3, &[]).is_err());
        assert!(mean_abs_speed(&[], 3, &[1]).is_err());
    }

    #[test]
    fn the_feature_set_blocks_are_their_kernels() {
        use crate::features::featureset::{Block, FeatureSetSpec};
        // rows [a, b, v]: Demeaned over (b, a), SpeedNormalised of a with speed v
        let (n, c) = (60, 3);
        let x: Vec<f64> = (0..n)
            .flat_map(|k| {
                let t = k as f64 / 30.0;
                [
                    5.0 + (7.0 * t).sin(),
                    -2.0 + (3.0 * t).cos() + 0.1 * t,
                    -0.4 - 0.1 * t,
                ]
            })
            .collect();
        let spec = FeatureSetSpec::new(
            vec![
                Block::Demeaned {
                    channels: vec![1, 0],
                },
                Block::SpeedNormalised {
                    channels: vec![0],
                    speed: vec![2],
                    floor_mps: 0.1,
                },
            ],
            c,
            30.0,
        )
        .unwrap();
        assert_eq!(spec.n_features(), 2 * 17 + 8);
        let got = spec.window(&x).unwrap();
        for (ch, at) in [(1, 0), (0, 17)] {
            let col: Vec<f64> = x.iter().skip(ch).step_by(c).copied().collect();
            let mean = col.iter().sum::<f64>() / n as f64;
            let centred: Vec<f64> = col.iter().map(|v| v - mean).collect();
            let want = period_features(&centred, 1, 30.0).unwrap();
            for (i, &j) in DEMEANED_FEATURES.iter().enumerate() {
                assert_eq!(got[at + i], want[j], "channel {ch}: {}", feature_name(j));
            }
        }
        let a: Vec<f64> = x.iter().step_by(c).copied().collect();
        let vbar = x.iter().skip(2).step_by(c).map(|v| v.abs()).sum::<f64>() / n as f64;
        let want = period_features(&a, 1, 30.0).unwrap();
        for (i, &j) in SPEED_SCALED_FEATURES.iter().enumerate() {
            let w = want[j] / (vbar + 0.1);
            assert!(
                (got[34 + i] - w).abs() <= 1e-15 * w.abs(),
                "{}",
                feature_name(j)
            );
        }
        let sn = |speed: Vec<usize>, floor_mps: f64| {
            FeatureSetSpec::new(
                vec![Block::SpeedNormalised {
                    channels: vec![0],
                    speed,
                    floor_mps,
                }],
                c,
                30.0,
            )
        };
        assert!(matches!(sn(vec![], 0.1), Err(Error::Shape { .. })));
        assert!(matches!(sn(vec![3], 0.1), Err(Error::Shape { .. })));
        for bad in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            let e = sn(vec![2], bad).unwrap_err();
            assert!(e.to_string().contains("blocks[0].floor_mps"), "{e}");
        }
        let demeaned = FeatureSetSpec::new(vec![Block::Demeaned { channels: vec![0] }], c, 30.0);
        assert!(demeaned.unwrap().check_window(5).is_err());
        let mut nan = x.clone();
        nan[3 * 4 + 2] = f64::NAN;
        assert!(matches!(
            spec.window(&nan),
            Err(Error::NonFinite { index: 4, .. })
        ));
    }
}
