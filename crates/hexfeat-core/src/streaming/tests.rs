//! Tests of the servo face of the stream engine (`streaming/servo.rs`).

use super::*;
use crate::error::{Error, Result};
use crate::features::servo_log::ServoLog;
use crate::features::window::{WindowExtractor, WindowScratch};

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}
use crate::features::config::FeatureConfig;
use crate::features::recording::PhaseErrors;
use crate::model::svm::{Label, LinearOvoSvm};

const S: usize = 6;

/// A walking-like log: `n` rows at ~`rate` Hz with jitter, row-major goal/actual.
fn log_rows(n: usize, rate: f64, per_servo: bool) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let tw = if per_servo { S } else { 1 };
    let mut t = Vec::new();
    let (mut g, mut a) = (Vec::new(), Vec::new());
    for i in 0..n {
        for j in 0..tw {
            let jitter = 0.2 * (((i * 7 + j * 3) % 5) as f64 - 2.0) / 5.0;
            t.push(100.0 + (i as f64 + jitter) / rate);
        }
        let ti = t[i * tw];
        for s in 0..S {
            let ph = 2.0 * std::f64::consts::PI * (ti / 0.9 + 0.5 * (s % 2) as f64);
            let goal = 512.0 + 90.0 * ph.cos() + 4.0 * (2.0 * ph + 0.7).cos();
            g.push(goal.round());
            a.push((goal + 6.0 * ph.sin() + ((i * 13 + s * 5) % 7) as f64 - 3.0).round());
        }
    }
    (t, g, a)
}

fn model() -> LinearOvoSvm {
    let f = FeatureConfig::default();
    let n_f = WindowExtractor::new(f).unwrap().n_features();
    let coef: Vec<f64> = (0..3 * n_f)
        .map(|i| (((i * 7919) % 1000) as f64 - 500.0) / 5e4)
        .collect();
    let classes = ["a", "b", "c"].map(|s| Label::Str(s.into())).to_vec();
    LinearOvoSvm::new(classes, n_f, coef, vec![0.1, -0.2, 0.3], None).unwrap()
}

fn stream(hop: f64, smoothing: Option<Smoothing>) -> StreamingClassifier {
    StreamingClassifier::new(
        Box::new(model()),
        WindowExtractor::new(FeatureConfig::default()).unwrap(),
        StreamOptions {
            hop,
            max_gap: None,
            smoothing,
            keep_features: true,
        },
    )
    .unwrap()
}

fn run(
    sc: &mut StreamingClassifier,
    (t, g, a): &(Vec<f64>, Vec<f64>, Vec<f64>),
    tw: usize,
    chunks: &[usize],
) -> Vec<WindowResult> {
    let n = g.len() / S;
    let mut out = Vec::new();
    let (mut i, mut c) = (0, 0);
    while i < n {
        let k = chunks[c % chunks.len()].min(n - i);
        c += 1;
        let t_shape: Vec<usize> = if tw == 1 { vec![k] } else { vec![k, S] };
        out.extend(
            sc.push(
                &t[i * tw..(i + k) * tw],
                &t_shape,
                &g[i * S..(i + k) * S],
                &[k, S],
                &a[i * S..(i + k) * S],
                &[k, S],
            )
            .unwrap(),
        );
        i += k;
    }
    out.extend(sc.finish().unwrap());
    out
}

#[test]
fn equals_the_offline_path_bit_for_bit_in_any_chunking() {
    for per_servo in [false, true] {
        let tw = if per_servo { S } else { 1 };
        let data = log_rows(400, 20.0, per_servo);
        let n = 400;
        let t_shape: Vec<usize> = if per_servo { vec![n, S] } else { vec![n] };
        let log = ServoLog::from_row_major(&data.0, &t_shape, &data.1, &[n, S], &data.2, &[n, S])
            .unwrap();
        let ex = WindowExtractor::new(FeatureConfig::default()).unwrap();
        for hop in [0.9, 0.35, 3.1] {
            let offline = ex.recording(&log, hop, PhaseErrors::Skip).unwrap();
            assert!(offline.starts.len() >= 5 * (0.9 / hop).floor() as usize);
            let svm = model();
            let scores = svm.decision_function(&offline.features).unwrap();
            for chunks in [vec![1], vec![7, 1, 30], vec![400]] {
                let mut sc = stream(hop, None);
                let got = run(&mut sc, &data, tw, &chunks);
                let classified: Vec<&WindowResult> = got
                    .iter()
                    .filter(|r| matches!(r.outcome, Outcome::Classified { .. }))
                    .collect();
                assert_eq!(classified.len(), offline.starts.len(), "hop {hop}");
                for (r, row) in classified.iter().enumerate() {
                    assert_eq!(row.t_start.to_bits(), offline.starts[r].to_bits());
                    let f = &offline.features[r * 660..(r + 1) * 660];
                    assert!(same_bits(row.features.as_deref().unwrap(), f), "window {r}");
                    let Outcome::Classified {
                        class, scores: s, ..
                    } = &row.outcome
                    else {
                        unreachable!()
                    };
                    let one = svm.decision_function(f).unwrap();
                    assert!(same_bits(s, &one));
                    assert!((s[0] - scores[r * 3]).abs() <= 1e-9 * (1.0 + s[0].abs()));
                    assert_eq!(*class, svm.vote(&one));
                }
            }
        }
    }
}

#[test]
fn memory_stays_bounded_over_a_long_stream() {
    let data = log_rows(4000, 20.0, false);
    let mut sc = stream(0.9, None);
    let n = 4000;
    let mut caps = Vec::new();
    for i in (0..n).step_by(50) {
        sc.push(
            &data.0[i..i + 50],
            &[50],
            &data.1[i * S..(i + 50) * S],
            &[50, S],
            &data.2[i * S..(i + 50) * S],
            &[50, S],
        )
        .unwrap();
        caps.push(sc.capacity_rows());
        // One window of 2.7 s at 20 Hz is 54 rows: four more at most are kept.
        assert!(sc.buffered_rows() <= 54 + 4 + 1, "{}", sc.buffered_rows());
    }
    // The buffers grow by doubling and never shrink: constant after the first windows.
    assert!(caps[10..].iter().all(|&c| c == caps[10]));
    assert!(caps[10] <= 2 * (54 + 4 + 50), "{}", caps[10]);
}

#[test]
fn late_and_duplicate_rows() {
    let (t, g, a) = log_rows(10, 20.0, false);
    let mut sc = stream(0.9, None);
    sc.push(&t[..5], &[5], &g[..30], &[5, S], &a[..30], &[5, S])
        .unwrap();
    // An exact repeat of the last row is dropped.
    sc.push(&t[4..6], &[2], &g[24..36], &[2, S], &a[24..36], &[2, S])
        .unwrap();
    assert_eq!(sc.duplicates(), 1);
    assert_eq!(sc.buffered_rows(), 6);
    // The same time with other readings, or an earlier time, is refused whole.
    let mut other = a[30..36].to_vec();
    other[0] += 1.0;
    let e = sc
        .push(&t[5..6], &[1], &g[30..36], &[1, S], &other, &[1, S])
        .unwrap_err();
    assert!(matches!(e, Error::NotIncreasing { .. }), "{e}");
    assert!(e.to_string().contains("nothing of this chunk"), "{e}");
    let e = sc
        .push(&[t[9], t[3]], &[2], &g[..12], &[2, S], &a[..12], &[2, S])
        .unwrap_err();
    assert!(matches!(e, Error::NotIncreasing { index: 1, .. }), "{e}");
    assert_eq!(sc.buffered_rows(), 6);
    let e = sc
        .push(&[f64::NAN], &[1], &g[..6], &[1, S], &a[..6], &[1, S])
        .unwrap_err();
    assert!(matches!(e, Error::NonFinite { .. }), "{e}");
}

#[test]
fn majority_smoothing_by_hand() {
    let mut sm = Smoother::default();
    let picks: Vec<usize> = [0, 1, 1, 2, 0, 2, 0]
        .iter()
        .map(|&c| sm.smooth(Some(Smoothing::Majority(3)), c, &[0.0; 3], |_| 0))
        .collect();
    // windows: [0] [0,1] [0,1,1] [1,1,2] [1,2,0] [2,0,2] [0,2,0]
    assert_eq!(picks, vec![0, 1, 1, 1, 0, 2, 0]);
}

#[test]
fn hops_giving_too_many_windows_per_window_are_refused_at_construction() {
    let ex = || WindowExtractor::new(FeatureConfig::default()).unwrap();
    let options = |hop| StreamOptions {
        hop,
        max_gap: None,
        smoothing: None,
        keep_features: false,
    };
    // window 2.7 s: 5e7 windows per window below 5.4e-8 s
    for hop in [1e-300, 1e-12, 5e-8, 0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = StreamingClassifier::new(Box::new(model()), ex(), options(hop)).unwrap_err();
        assert!(
            matches!(&e, Error::Config { field, .. } if field == "hop"),
            "{hop}: {e}"
        );
    }
    assert!(StreamingClassifier::new(Box::new(model()), ex(), options(6e-8)).is_ok());
}

/// Push rows `lo..hi` of `data` (shared times) in chunks of `k`.
fn push_rows(
    sc: &mut StreamingClassifier,
    data: &(Vec<f64>, Vec<f64>, Vec<f64>),
    lo: usize,
    hi: usize,
    k: usize,
) -> Result<Vec<WindowResult>> {
    let mut out = Vec::new();
    let mut i = lo;
    while i < hi {
        let n = k.min(hi - i);
        out.extend(sc.push(
            &data.0[i..i + n],
            &[n],
            &data.1[i * S..(i + n) * S],
            &[n, S],
            &data.2[i * S..(i + n) * S],
            &[n, S],
        )?);
        i += n;
    }
    Ok(out)
}

#[test]
fn a_chunk_crossing_the_row_cap_is_refused_whole() {
    let data = log_rows(200, 20.0, false);
    let mut sc = stream(0.9, None);
    // a window holds 54 rows at 20 Hz, the buffer up to 59 between chunks
    sc.set_max_rows(70).unwrap();
    assert_eq!(sc.max_rows(), 70);
    let first = push_rows(&mut sc, &data, 0, 60, 60).unwrap();
    let (held, next) = (sc.buffered_rows(), sc.next_window_start());
    assert!(held + 40 > 70, "{held}");
    let e = push_rows(&mut sc, &data, 60, 100, 40).unwrap_err();
    assert!(matches!(&e, Error::Shape { arg, .. } if arg == "t"), "{e}");
    assert!(e.to_string().contains("at most 70 samples"), "{e}");
    assert!(e.to_string().contains("nothing of this chunk"), "{e}");
    assert_eq!(sc.buffered_rows(), held);
    assert_eq!(sc.next_window_start(), next);
    // after the refusal the stream goes on as one that never saw the chunk
    let mut after = first;
    after.extend(push_rows(&mut sc, &data, 60, 200, 5).unwrap());
    after.extend(sc.finish().unwrap());
    let mut fresh = stream(0.9, None);
    fresh.set_max_rows(70).unwrap();
    let mut want = push_rows(&mut fresh, &data, 0, 60, 60).unwrap();
    want.extend(push_rows(&mut fresh, &data, 60, 200, 5).unwrap());
    want.extend(fresh.finish().unwrap());
    assert!(after.len() >= 3);
    assert_eq!(after, want);
    // exact duplicates do not count against the cap; out-of-range caps are refused
    let mut sc = stream(0.9, None);
    sc.set_max_rows(4).unwrap();
    push_rows(&mut sc, &data, 0, 4, 4).unwrap();
    push_rows(&mut sc, &data, 3, 4, 1).unwrap();
    assert_eq!(sc.duplicates(), 1);
    for bad in [0, 3, MAX_BUFFERED_ROWS + 1] {
        assert!(
            matches!(sc.set_max_rows(bad), Err(Error::Config { .. })),
            "{bad}"
        );
    }
}

/// `log_rows` with every time on a 2^-10 s lattice, the first at `t0`: exact at any
/// magnitude below 2^42 s, so `t0 + t` and `t` are the same offsets.
fn lattice_rows(n: usize, t0: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let (t, g, a) = log_rows(n, 20.0, false);
    let lattice = |v: f64| ((v - 100.0) * 1024.0).round() / 1024.0;
    let first = lattice(t[0]);
    let t = t.iter().map(|&v| t0 + (lattice(v) - first)).collect();
    (t, g, a)
}

#[test]
fn unix_epoch_times_give_the_features_of_the_shifted_times_bit_for_bit() {
    let n = 400;
    let ex = WindowExtractor::new(FeatureConfig::default()).unwrap();
    let log_of = |d: &(Vec<f64>, Vec<f64>, Vec<f64>)| {
        ServoLog::from_row_major(&d.0, &[n], &d.1, &[n, S], &d.2, &[n, S]).unwrap()
    };
    // shifted by whole seconds (`window_origin` measures from the whole second of the
    // first sample): the first sample at 0.0 and at 0.375 s into its second
    for frac in [0.0, 0.375] {
        let near = lattice_rows(n, frac);
        let epoch = lattice_rows(n, 1.7e9 + frac);
        for (a, b) in near.0.iter().zip(&epoch.0) {
            assert_eq!(b - 1.7e9, *a); // the same offsets, exactly
        }
        for hop in [0.9, 0.35] {
            let want = ex
                .recording(&log_of(&near), hop, PhaseErrors::Skip)
                .unwrap();
            let got = ex
                .recording(&log_of(&epoch), hop, PhaseErrors::Skip)
                .unwrap();
            assert!(want.starts.len() >= 10);
            assert_eq!(got.starts.len(), want.starts.len());
            assert!(same_bits(&got.features, &want.features), "hop {hop}");
            for (g, w) in got.starts.iter().zip(&want.starts) {
                assert!((g - 1.7e9 - w).abs() <= 2.4e-7, "{g} {w}");
            }
            // the stream computes the same windows
            let mut sc = stream(hop, None);
            let res = run(&mut sc, &epoch, 1, &[7, 1, 30]);
            let feats: Vec<f64> = res
                .iter()
                .filter_map(|r| r.features.clone())
                .flatten()
                .collect();
            assert!(same_bits(&feats, &want.features), "stream, hop {hop}");
        }
    }
}

#[test]
fn a_first_sample_within_the_first_second_keeps_the_window_start_arithmetic() {
    // window m of a recording with 0 <= t_first < 1 is computed as the window at
    // t_start = t_first + m hop, bit for bit (so earlier results do not move)
    let n = 300;
    let d = lattice_rows(n, 0.0061);
    let log = ServoLog::from_row_major(&d.0, &[n], &d.1, &[n, S], &d.2, &[n, S]).unwrap();
    let ex = WindowExtractor::new(FeatureConfig::default()).unwrap();
    let all = ex.recording(&log, 0.9, PhaseErrors::Skip).unwrap();
    assert!(all.starts.len() >= 5);
    for (m, &start) in all.starts.iter().enumerate() {
        assert_eq!(start.to_bits(), (d.0[0] + m as f64 * 0.9).to_bits());
        let mut one = vec![0.0; 660];
        ex.window_into(&log, start, &mut WindowScratch::default(), &mut one)
            .unwrap();
        assert!(
            same_bits(&one, &all.features[m * 660..(m + 1) * 660]),
            "{m}"
        );
    }
}
