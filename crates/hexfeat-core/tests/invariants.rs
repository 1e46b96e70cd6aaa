//! Property tests of invariants that hold whatever the data (proptest).

use hexfeat_core::layout::Layout;
use hexfeat_core::pchip::pchip;
use hexfeat_core::{FeatureConfig, PhaseErrors, ServoLog, WindowExtractor};
use proptest::prelude::*;

/// Strictly increasing knots from positive gaps.
fn knots(gaps: &[f64]) -> Vec<f64> {
    let mut x = Vec::with_capacity(gaps.len() + 1);
    let mut acc = 0.0;
    x.push(acc);
    for g in gaps {
        acc += g;
        x.push(acc);
    }
    x
}

/// A walking-like log: a tripod goal per servo plus a lagged, noisy actual.
fn log(seconds: f64, lag: f64, noise: &[f64], jitter: &[f64]) -> ServoLog {
    let n = (seconds * 20.0) as usize;
    let s = 6;
    let w = 2.0 * std::f64::consts::PI / 0.9;
    let mut t = Vec::with_capacity(n);
    let mut goal = Vec::with_capacity(n * s);
    let mut actual = Vec::with_capacity(n * s);
    for i in 0..n {
        let ti = i as f64 * 0.05 + jitter[i % jitter.len()];
        t.push(ti);
        for j in 0..s {
            let ph = if j % 2 == 0 {
                0.0
            } else {
                std::f64::consts::PI
            };
            goal.push((512.0 + 100.0 * (w * ti + ph).cos()).round());
            let a = 512.0 + 100.0 * (w * (ti - lag) + ph).cos() + noise[(i * s + j) % noise.len()];
            actual.push(a.round());
        }
    }
    ServoLog::from_row_major(&t, &[n], &goal, &[n, s], &actual, &[n, s]).expect("valid log")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn pchip_of_monotone_data_is_monotone_and_bounded(
        gaps in prop::collection::vec(0.01f64..2.0, 2..30),
        steps in prop::collection::vec(0.0f64..5.0, 30),
    ) {
        let x = knots(&gaps);
        let mut y = vec![0.0];
        for k in 0..gaps.len() {
            let last = y[k];
            y.push(last + steps[k]);
        }
        let end = x[x.len() - 1];
        let xq: Vec<f64> = (0..=400).map(|k| (end * k as f64 / 400.0).min(end)).collect();
        let v = pchip(&x, &y, &xq).expect("valid input");
        for w in v.windows(2) {
            prop_assert!(w[1] >= w[0] - 1e-9 * (1.0 + w[0].abs()));
        }
        let top = y[y.len() - 1];
        prop_assert!(v.iter().all(|&q| (-1e-9..=top + 1e-9 * (1.0 + top)).contains(&q)));
    }

    #[test]
    fn pchip_hits_every_knot(
        gaps in prop::collection::vec(0.01f64..2.0, 1..30),
        y in prop::collection::vec(-1e3f64..1e3, 31),
    ) {
        let x = knots(&gaps);
        let y = &y[..x.len()];
        let v = pchip(&x, y, &x).expect("valid input");
        for (a, b) in v.iter().zip(y) {
            prop_assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()));
        }
    }

    #[test]
    fn window_statistics_are_ordered_and_recording_rows_equal_windows(
        lag in 0.0f64..0.08,
        noise in prop::collection::vec(-4.0f64..4.0, 97),
        jitter in prop::collection::vec(0.0f64..0.02, 13),
    ) {
        let ex = WindowExtractor::new(FeatureConfig::default()).expect("config");
        let log = log(12.0, lag, &noise, &jitter);
        let rec = ex.recording(&log, 0.9, PhaseErrors::Raise).expect("windows");
        let layout = Layout::new(ex.config());
        let f = ex.n_features();
        prop_assert!(!rec.starts.is_empty());
        for (row, &t0) in rec.features.chunks_exact(f).zip(&rec.starts) {
            // the parallel path with shared pieces equals the one-window path exactly
            let one = ex.window(&log, t0).expect("window");
            prop_assert_eq!(row, &one[..]);
            for s in 0..6 {
                for b in 0..16 {
                    let at = |j| row[layout.phase(s, b, j)];
                    let (lo, hi, mean, median, std) = (at(0), at(1), at(2), at(3), at(4));
                    prop_assert!(lo <= median && median <= hi);
                    prop_assert!(lo - 1e-9 <= mean && mean <= hi + 1e-9);
                    prop_assert!(std >= 0.0);
                }
                prop_assert!(row[layout.energy(s)] >= 0.0);
                let spread = row[layout.shape(s, 1)];
                prop_assert!(spread >= 0.0);
                // kurtosis (not excess) is at least skewness^2 + 1 when there is spread
                if spread > 0.0 {
                    let (sk, ku) = (row[layout.shape(s, 2)], row[layout.shape(s, 3)]);
                    prop_assert!(ku + 1e-9 >= sk * sk + 1.0);
                }
            }
        }
    }
}
