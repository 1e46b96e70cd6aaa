//! The multi-channel stream against the offline path (the window rule's windows, the
//! feature set, the model) on two sensors at different rates, in random chunkings.

use super::*;
use crate::features::featureset::Block;
use crate::features::resample::SensorSamples;
use crate::features::window_rule::{rule_windows, WindowRule};
use crate::model::classifier::Label;
use crate::model::svm::LinearOvoSvm;

struct Rec {
    t: Vec<Vec<f64>>,
    x: Vec<Vec<f64>>,
    c: Vec<usize>,
}

/// Sensor 0: 3 channels at 50 Hz from t = 0.013; sensor 1: 2 channels at ~17 Hz
/// (jittered) from t = 0.
fn recording(seconds: f64) -> Rec {
    let mut t = vec![Vec::new(), Vec::new()];
    let mut x = vec![Vec::new(), Vec::new()];
    let mut k = 0;
    while 0.013 + k as f64 * 0.02 <= seconds {
        let tk = 0.013 + k as f64 * 0.02;
        t[0].push(tk);
        for j in 0..3 {
            x[0].push(
                ((13.0 + 3.0 * j as f64) * tk + j as f64).sin() * (1.0 + j as f64)
                    + 0.1 * (17.0 * tk).cos(),
            );
        }
        k += 1;
    }
    let mut k = 0;
    while k as f64 * 0.06 <= seconds + 0.1 {
        let tk = k as f64 * 0.06 + 0.004 * ((k * 7919) % 5) as f64;
        t[1].push(tk);
        x[1].push((3.0 * tk).cos());
        x[1].push(tk * 0.5 + (11.0 * tk).sin());
        k += 1;
    }
    Rec {
        t,
        x,
        c: vec![3, 2],
    }
}

fn spec() -> FeatureSetSpec {
    FeatureSetSpec::new(
        vec![
            Block::PeriodStats {
                channels: vec![0, 3],
            },
            Block::PhaseBins {
                channels: vec![1, 4],
                reference: 0,
                n_bins: 4,
                gait_period_s: 0.5,
            },
            Block::Spectrum {
                channels: vec![2],
                n_bins: 6,
            },
        ],
        5,
        50.0,
    )
    .unwrap()
}

fn model(n_features: usize) -> LinearOvoSvm {
    let classes: Vec<Label> = (0..3).map(Label::Int).collect();
    let coef: Vec<f64> = (0..3 * n_features)
        .map(|i| ((i * 37) % 11) as f64 / 11.0 - 0.5)
        .collect();
    LinearOvoSvm::new(classes, n_features, coef, vec![0.1, -0.2, 0.05], None).unwrap()
}

fn options(hop: f64) -> ChannelStreamOptions {
    ChannelStreamOptions {
        window_s: 1.0,
        hop,
        max_gap: None,
        smoothing: None,
        keep_features: true,
        max_rows: DEFAULT_MAX_ROWS,
    }
}

fn stream(hop: f64) -> ChannelStream {
    let s = spec();
    let m = model(s.n_features());
    let sensors = vec![
        SensorSpec {
            name: "a".into(),
            channels: vec!["x".into(), "y".into(), "z".into()],
        },
        SensorSpec {
            name: "b".into(),
            channels: vec!["p".into(), "q".into()],
        },
    ];
    ChannelStream::new(Box::new(m), s, sensors, options(hop)).unwrap()
}

/// The offline windows: start times and features.
fn offline(rec: &Rec, hop: f64) -> (Vec<f64>, Vec<Option<Vec<f64>>>) {
    let sensors: Vec<SensorSamples<'_>> = (0..2)
        .map(|i| SensorSamples {
            t: &rec.t[i],
            data: &rec.x[i],
            n_channels: rec.c[i],
        })
        .collect();
    // the window rule offline (`cut_windows(grid="window")`'s windows)
    let w = rule_windows(&sensors, &WindowRule::new(1.0, hop, 50.0).unwrap()).unwrap();
    let (n, c) = (w.n, w.n_channels);
    assert_eq!(n, 50);
    let s = spec();
    let feats = (0..w.starts.len())
        .map(|m| s.window(&w.x[m * n * c..(m + 1) * n * c]).ok())
        .collect();
    let starts = w.starts;
    (starts, feats)
}

/// Messages of 1..=most rows per sensor, interleaved by the time of their last row.
fn messages(rec: &Rec, seed: u64, most: usize) -> Vec<(usize, Vec<f64>, Vec<f64>)> {
    let mut state = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
    let mut next = |m: usize| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        1 + ((state >> 33) as usize) % m
    };
    let mut out = Vec::new();
    for s in 0..2 {
        let mut i = 0;
        while i < rec.t[s].len() {
            let j = (i + next(most)).min(rec.t[s].len());
            out.push((
                s,
                rec.t[s][i..j].to_vec(),
                rec.x[s][i * rec.c[s]..j * rec.c[s]].to_vec(),
            ));
            i = j;
        }
    }
    out.sort_by(|a, b| a.1.last().unwrap().total_cmp(b.1.last().unwrap()));
    out
}

fn run(
    st: &mut ChannelStream,
    rec: &Rec,
    msgs: &[(usize, Vec<f64>, Vec<f64>)],
) -> Vec<WindowResult> {
    let mut res = Vec::new();
    for (s, t, x) in msgs {
        res.extend(st.push(*s, t, x, &[t.len(), rec.c[*s]]).unwrap());
    }
    res.extend(st.finish().unwrap());
    res
}

#[test]
fn windows_equal_the_offline_path_in_any_chunking() {
    let rec = recording(6.0);
    for hop in [1.0, 0.45] {
        let (starts, feats) = offline(&rec, hop);
        let feats: Vec<Vec<f64>> = feats.into_iter().map(Option::unwrap).collect();
        assert!(starts.len() >= 5);
        let m = model(spec().n_features());
        for (seed, most) in [(1, 1), (2, 3), (3, 17), (4, 400)] {
            let mut st = stream(hop);
            let res = run(&mut st, &rec, &messages(&rec, seed, most));
            assert_eq!(res.len(), starts.len(), "hop {hop} most {most}");
            for (i, r) in res.iter().enumerate() {
                assert_eq!(r.index, i);
                assert_eq!(r.t_start.to_bits(), starts[i].to_bits());
                let f = r.features.as_ref().unwrap();
                assert!(f
                    .iter()
                    .zip(&feats[i])
                    .all(|(a, b)| a.to_bits() == b.to_bits()));
                let Outcome::Classified { class, scores, .. } = &r.outcome else {
                    panic!("window {i} skipped: {:?}", r.outcome);
                };
                assert_eq!(scores, &m.decision_function(&feats[i]).unwrap());
                assert_eq!(*class, m.predict_indices(&feats[i]).unwrap()[0]);
            }
            // memory: about one window per sensor
            assert!(st.buffered_rows()[0] <= 60, "{:?}", st.buffered_rows());
        }
    }
}

#[test]
fn refused_chunks_change_nothing() {
    let rec = recording(3.0);
    let mut st = stream(1.0);
    let t = &rec.t[0][..10];
    let x = &rec.x[0][..30];
    assert!(st.push(0, t, x, &[10, 3]).unwrap().is_empty());
    let bad_shape = st.push(0, &rec.t[0][10..12], &rec.x[0][30..34], &[2, 2]);
    assert!(matches!(
        bad_shape,
        Err(Error::Refused {
            kind: Refusal::Shape,
            ..
        })
    ));
    let mut nan = rec.x[0][30..36].to_vec();
    nan[4] = f64::NAN;
    let e = st.push(0, &rec.t[0][10..12], &nan, &[2, 3]).unwrap_err();
    assert_eq!(e.to_string(), "data[1, 1]: a.y is nan");
    let e = st
        .push(0, &rec.t[0][5..7], &rec.x[0][15..21], &[2, 3])
        .unwrap_err();
    assert!(e
        .to_string()
        .starts_with("t[0]: samples of sensor 'a' must come in time order"));
    assert_eq!(st.buffered_rows(), vec![10, 0]);
    // an exact duplicate of the last row is dropped and counted
    st.push(0, &rec.t[0][9..11], &rec.x[0][27..33], &[2, 3])
        .unwrap();
    assert_eq!((st.duplicates(), st.buffered_rows()[0]), (1, 11));
    assert!(st
        .sensor_index("lidar")
        .unwrap_err()
        .to_string()
        .contains("unknown sensor 'lidar'"));
    // a silent sensor: the other's buffer is bounded
    let mut small = ChannelStream::new(
        Box::new(model(spec().n_features())),
        spec(),
        stream(1.0).sensors().to_vec(),
        ChannelStreamOptions {
            max_rows: 20,
            ..options(1.0)
        },
    )
    .unwrap();
    small.push(0, t, x, &[10, 3]).unwrap();
    let e = small
        .push(0, &rec.t[0][10..21], &rec.x[0][30..63], &[11, 3])
        .unwrap_err();
    assert!(e.to_string().contains("no sample yet from ['b']"), "{e}");
    assert_eq!(small.buffered_rows(), vec![10, 0]);
    st.finish().unwrap();
    assert!(st
        .push(0, &rec.t[0][11..12], &rec.x[0][33..36], &[1, 3])
        .is_err());
    st.reset();
    assert_eq!(st.buffered_rows(), vec![0, 0]);
}

#[test]
fn a_gap_skips_the_windows_over_it() {
    let mut rec = recording(8.0);
    // 1.6 s without samples of sensor 0
    let keep: Vec<usize> = (0..rec.t[0].len())
        .filter(|&i| !(rec.t[0][i] > 3.0 && rec.t[0][i] < 4.6))
        .collect();
    rec.x[0] = keep
        .iter()
        .flat_map(|&i| rec.x[0][i * 3..i * 3 + 3].to_vec())
        .collect();
    rec.t[0] = keep.iter().map(|&i| rec.t[0][i]).collect();
    let (starts, feats) = offline(&rec, 0.5);
    let mut st = ChannelStream::new(
        Box::new(model(spec().n_features())),
        spec(),
        stream(0.5).sensors().to_vec(),
        ChannelStreamOptions {
            max_gap: Some(0.5),
            ..options(0.5)
        },
    )
    .unwrap();
    // the gap of sensor 0: samples k and k + 1; a window depends on the knots
    // lo - 1 ..= hi + 2 (lo, hi the intervals of its first and last grid points)
    let t = &rec.t[0];
    let k = t.iter().position(|&v| v > 3.0).unwrap() - 1;
    assert!(t[k + 1] >= 4.6);
    let interval = |q: f64| t.partition_point(|&v| v <= q) - 1;
    let over: Vec<usize> = (0..starts.len())
        .filter(|&m| {
            let (lo, hi) = (interval(starts[m]), interval(starts[m] + 49.0 / 50.0));
            lo.saturating_sub(1) <= k && k < hi + 2 // knots k and k + 1
        })
        .collect();
    assert!(over.len() > 3);
    let key = |r: &WindowResult| (r.index, r.n_windows, r.outcome.clone());
    let mut first: Option<Vec<_>> = None;
    for (seed, most) in [(5, 7), (6, 1), (7, 400)] {
        st.reset();
        let res = run(&mut st, &rec, &messages(&rec, seed, most));
        let mut skipped = Vec::new();
        for r in &res {
            match &r.outcome {
                Outcome::Skipped(reason) => {
                    assert_eq!(reason.kind(), "gap");
                    skipped.extend(r.index..r.index + r.n_windows);
                }
                Outcome::Classified { .. } => {
                    assert_eq!(r.features.as_ref(), feats[r.index].as_ref());
                }
            }
        }
        assert_eq!(skipped, over, "most {most}");
        // the last gap result stands for the windows starting before sample k + 2
        let last = res.iter().rev().find(|r| r.features.is_none()).unwrap();
        assert!(last.n_windows > 1);
        assert!(starts[last.index + last.n_windows - 1] < t[k + 2]);
        assert_eq!(res.iter().map(|r| r.n_windows).sum::<usize>(), starts.len());
        // chunking and interleaving do not change a result
        let keys: Vec<_> = res.iter().map(key).collect();
        match &first {
            None => first = Some(keys),
            Some(f) => assert_eq!(f, &keys, "most {most}"),
        }
    }
}

#[test]
fn several_sensors_in_one_push_are_the_pushes_one_by_one() {
    let rec = recording(6.0);
    let msgs = messages(&rec, 11, 9);
    let one = run(&mut stream(0.45), &rec, &msgs);
    let mut st = stream(0.45);
    let mut many = Vec::new();
    // a message of each sensor, pushed together
    let (a, b): (Vec<_>, Vec<_>) = msgs.iter().partition(|m| m.0 == 0);
    for i in 0..a.len().max(b.len()) {
        let ms: Vec<_> = [a.get(i), b.get(i)].into_iter().flatten().collect();
        let shapes: Vec<[usize; 2]> = ms.iter().map(|m| [m.1.len(), rec.c[m.0]]).collect();
        let chunks: Vec<SensorChunk<'_>> = ms
            .iter()
            .zip(&shapes)
            .map(|(m, sh)| SensorChunk {
                sensor: m.0,
                t: &m.1,
                data: &m.2,
                shape: sh,
            })
            .collect();
        many.extend(st.push_many(&chunks).unwrap());
    }
    many.extend(st.finish().unwrap());
    assert_eq!(one.len(), many.len());
    for (x, y) in one.iter().zip(&many) {
        assert_eq!(
            (x.index, x.t_start.to_bits()),
            (y.index, y.t_start.to_bits())
        );
        assert_eq!(x.features, y.features);
    }
    // a refused chunk refuses the whole push: nothing of the other sensor is kept
    let mut st = stream(0.45);
    let (t0, x0) = (vec![0.1, 0.2], vec![0.0; 6]);
    let (t1, x1) = (vec![0.1, f64::NAN], vec![0.0; 4]);
    let err = st
        .push_many(&[
            SensorChunk {
                sensor: 0,
                t: &t0,
                data: &x0,
                shape: &[2, 3],
            },
            SensorChunk {
                sensor: 1,
                t: &t1,
                data: &x1,
                shape: &[2, 2],
            },
        ])
        .unwrap_err()
        .to_string();
    assert!(err.contains("chunks['b'].t[1]"), "{err}");
    assert_eq!(st.buffered_rows(), vec![0, 0]);
    let twice = st
        .push_many(&[
            SensorChunk {
                sensor: 0,
                t: &t0,
                data: &x0,
                shape: &[2, 3],
            },
            SensorChunk {
                sensor: 0,
                t: &t0,
                data: &x0,
                shape: &[2, 3],
            },
        ])
        .unwrap_err()
        .to_string();
    assert!(twice.contains("appears twice"), "{twice}");
}

#[test]
fn a_huge_value_skips_its_windows_and_the_stream_goes_on() {
    let mut rec = recording(6.0);
    for v in rec.x[0][3 * 120..3 * 122].iter_mut() {
        *v = 1e308;
    }
    rec.x[0][3 * 121] = -1e308;
    let mut st = stream(1.0);
    let res = run(&mut st, &rec, &messages(&rec, 9, 5));
    let kinds: Vec<&str> = res
        .iter()
        .map(|r| match &r.outcome {
            Outcome::Skipped(s) => s.kind(),
            Outcome::Classified { .. } => "ok",
        })
        .collect();
    let at = kinds.iter().position(|&k| k == "overflow");
    assert!(at.is_some(), "{kinds:?}");
    assert!(kinds[at.unwrap_or(0)..].contains(&"ok"), "{kinds:?}");
}

#[test]
fn unix_times_stream_as_the_times_shifted_by_whole_seconds() {
    // times on a 2^-10 s lattice: exact near 1.7e9 s
    let mut rec = recording(5.0);
    for t in rec.t.iter_mut() {
        for v in t.iter_mut() {
            *v = (*v * 1024.0).round() / 1024.0;
        }
    }
    let near = run(&mut stream(0.5), &rec, &messages(&rec, 3, 9));
    for t in rec.t.iter_mut() {
        for v in t.iter_mut() {
            *v += 1.7e9;
        }
    }
    let (starts, feats) = offline(&rec, 0.5);
    let far = run(&mut stream(0.5), &rec, &messages(&rec, 4, 5));
    assert_eq!(near.len(), far.len());
    assert_eq!(far.len(), starts.len());
    for (i, (a, b)) in near.iter().zip(&far).enumerate() {
        assert_eq!(a.features, b.features, "window {i}");
        assert_eq!(b.features.as_ref(), feats[i].as_ref());
        assert_eq!(b.t_start.to_bits(), starts[i].to_bits());
    }
}

/// The linear model, failing (an I/O error, not a skip reason) on one call of `scores`.
struct Failing {
    inner: LinearOvoSvm,
    calls: std::sync::atomic::AtomicUsize,
    fail_at: usize,
}

impl Classifier for Failing {
    fn classes(&self) -> &[Label] {
        self.inner.classes()
    }
    fn n_features(&self) -> usize {
        self.inner.n_features()
    }
    fn n_scores(&self) -> usize {
        self.inner.n_pairs()
    }
    fn scores(&self, x: &[f64]) -> Result<Vec<f64>> {
        let n = self.calls.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
        if n == self.fail_at {
            return Err(Error::Io {
                path: "model".into(),
                reason: "disk on fire".into(),
            });
        }
        self.inner.decision_function(x)
    }
    fn choose(&self, scores: &[f64]) -> usize {
        self.inner.vote(scores)
    }
}

#[test]
fn a_failure_after_some_windows_of_a_chunk_undoes_the_whole_chunk() {
    let rec = recording(6.0);
    for smoothing in [
        None,
        Some(Smoothing::Majority(3)),
        Some(Smoothing::SumScores(2)),
    ] {
        let make = |fail_at| {
            let m = Failing {
                inner: model(spec().n_features()),
                calls: 0.into(),
                fail_at,
            };
            ChannelStream::new(
                Box::new(m),
                spec(),
                stream(0.5).sensors().to_vec(),
                ChannelStreamOptions {
                    smoothing,
                    ..options(0.5)
                },
            )
            .unwrap()
        };
        let n0 = rec.t[0].len() / 4;
        let n1 = rec.t[1].len() / 4;
        let first = |st: &mut ChannelStream| {
            let mut r = st
                .push(1, &rec.t[1][..n1], &rec.x[1][..n1 * 2], &[n1, 2])
                .unwrap();
            r.extend(
                st.push(0, &rec.t[0][..n0], &rec.x[0][..n0 * 3], &[n0, 3])
                    .unwrap(),
            );
            r.extend(
                st.push(
                    1,
                    &rec.t[1][n1..],
                    &rec.x[1][n1 * 2..],
                    &[rec.t[1].len() - n1, 2],
                )
                .unwrap(),
            );
            r
        };
        let big = |st: &mut ChannelStream| {
            st.push(
                0,
                &rec.t[0][n0..],
                &rec.x[0][n0 * 3..],
                &[rec.t[0].len() - n0, 3],
            )
        };
        let mut fresh = make(usize::MAX);
        let mut want = first(&mut fresh);
        let done = want.len();
        want.extend(big(&mut fresh).unwrap());
        want.extend(fresh.finish().unwrap());
        assert!(want.len() > done + 4);
        // the third window of the big chunk fails: the chunk is undone as a whole
        let mut st = make(done + 3);
        let mut got = first(&mut st);
        let before = (st.buffered_rows(), st.next_window_start(), st.duplicates());
        assert!(matches!(big(&mut st), Err(Error::Io { .. })));
        assert_eq!(
            (st.buffered_rows(), st.next_window_start(), st.duplicates()),
            before
        );
        got.extend(big(&mut st).unwrap());
        got.extend(st.finish().unwrap());
        assert_eq!(got, want, "smoothing {smoothing:?}");
    }
}

/// A servo log (3 servos at 50 Hz, goal and actual as two sensors) beside sensor `b` of
/// [`recording`] (~17 Hz): the servo-error block and a period block.
fn servo_rec(seconds: f64) -> Rec {
    let base = recording(seconds);
    let t: Vec<f64> = (0..)
        .map(|k| 0.021 + k as f64 * 0.02 + 0.002 * ((k * 31) % 3) as f64)
        .take_while(|&v| v <= seconds)
        .collect();
    let goal: Vec<f64> = t
        .iter()
        .flat_map(|&v| (0..3).map(move |s| 500.0 + 90.0 * (12.566 * v + 1.7 * s as f64).cos()))
        .collect();
    let actual: Vec<f64> = goal
        .iter()
        .enumerate()
        .map(|(i, g)| g + 4.0 * (i as f64 * 0.7).sin())
        .collect();
    Rec {
        t: vec![t.clone(), t, base.t[1].clone()],
        x: vec![goal, actual, base.x[1].clone()],
        c: vec![3, 3, 2],
    }
}

fn servo_spec() -> FeatureSetSpec {
    let config = crate::features::config::FeatureConfig::new(3, 50.0, 0.5, 2, 4, 6, 1).unwrap();
    FeatureSetSpec::new(
        vec![
            Block::ServoError {
                goal: vec![0, 1, 2],
                actual: vec![3, 4, 5],
                extractor: std::sync::Arc::new(
                    crate::features::window::WindowExtractor::new(config).unwrap(),
                ),
            },
            Block::PeriodStats {
                channels: vec![6, 4],
            },
        ],
        8,
        50.0,
    )
    .unwrap()
}

#[test]
fn a_servo_error_set_streams_by_the_window_rule_in_any_chunking() {
    use crate::features::recording::PhaseErrors;
    use crate::features::window_rule::feature_set_windows;
    let rec = servo_rec(8.0);
    let sensors: Vec<SensorSamples<'_>> = (0..3)
        .map(|i| SensorSamples {
            t: &rec.t[i],
            data: &rec.x[i],
            n_channels: rec.c[i],
        })
        .collect();
    for hop in [0.5, 0.37] {
        let want =
            feature_set_windows(&servo_spec(), &sensors, 1.0, hop, PhaseErrors::Raise).unwrap();
        assert!(want.starts.len() >= 8);
        let f = want.n_features;
        let names = |n: &[&str]| n.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        for most in [1, 4, 29, 500] {
            let spec = servo_spec();
            let mut st = ChannelStream::new(
                Box::new(model(spec.n_features())),
                spec,
                vec![
                    SensorSpec {
                        name: "goal".into(),
                        channels: names(&["a", "b", "c"]),
                    },
                    SensorSpec {
                        name: "actual".into(),
                        channels: names(&["a", "b", "c"]),
                    },
                    SensorSpec {
                        name: "b".into(),
                        channels: names(&["p", "q"]),
                    },
                ],
                options(hop),
            )
            .unwrap();
            let mut msgs = Vec::new();
            for s in 0..3 {
                let mut i = 0;
                while i < rec.t[s].len() {
                    let j = (i + 1 + (i * 7 + s) % most).min(rec.t[s].len());
                    msgs.push((
                        s,
                        rec.t[s][i..j].to_vec(),
                        rec.x[s][i * rec.c[s]..j * rec.c[s]].to_vec(),
                    ));
                    i = j;
                }
            }
            msgs.sort_by(|a, b| a.1.last().unwrap().total_cmp(b.1.last().unwrap()));
            let mut res = Vec::new();
            for (s, t, x) in &msgs {
                res.extend(st.push(*s, t, x, &[t.len(), rec.c[*s]]).unwrap());
            }
            res.extend(st.finish().unwrap());
            assert_eq!(res.len(), want.starts.len(), "hop {hop} most {most}");
            for (m, r) in res.iter().enumerate() {
                assert_eq!(r.t_start.to_bits(), want.starts[m].to_bits());
                let got = r.features.as_ref().unwrap();
                let row = &want.features[m * f..(m + 1) * f];
                assert!(
                    got.iter().zip(row).all(|(a, b)| a.to_bits() == b.to_bits()),
                    "window {m}"
                );
            }
            assert!(st.buffered_rows()[0] <= 60, "{:?}", st.buffered_rows());
        }
    }
}
