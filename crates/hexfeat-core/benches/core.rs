//! Criterion benchmarks of the core: one window, a 10-minute recording, SVM prediction.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hexfeat_core::pchip::{Hermite, Located};
use hexfeat_core::phase::{gait_phase_into, phase_bin, PhaseScratch};
use hexfeat_core::phase_stats::{bin_statistics, bin_statistics_lanes, LANES};
use hexfeat_core::spectrum::Spectrum;
use hexfeat_core::window::window_grid;
use hexfeat_core::{
    FeatureConfig, Label, LinearOvoSvm, PhaseErrors, Scaler, ServoLog, WindowExtractor,
    WindowScratch,
};

/// Servo-like signals: a 0.9 s tripod-gait trajectory per servo sampled at ~20 Hz with
/// bus jitter, the actual position lagging the goal with a load-dependent error,
/// both quantized to AX-12 ticks.
fn servo_log(seconds: f64) -> ServoLog {
    let n = (seconds * 20.0) as usize;
    let s = 6;
    let mut t = Vec::with_capacity(n);
    let mut goal = Vec::with_capacity(n * s);
    let mut actual = Vec::with_capacity(n * s);
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    let mut rand = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let w = 2.0 * std::f64::consts::PI / 0.9;
    for i in 0..n {
        let ti = i as f64 * 0.05 + 0.01 * rand();
        t.push(ti);
        for j in 0..s {
            let ph = j as f64 * 0.7;
            let g = 512.0 + 100.0 * (w * ti + ph).sin() + 20.0 * (2.0 * w * ti + ph).sin();
            let a = 512.0
                + 95.0 * (w * (ti - 0.03) + ph).sin()
                + 18.0 * (2.0 * w * (ti - 0.03) + ph).sin()
                + 4.0 * rand();
            goal.push(g.round());
            actual.push(a.round());
        }
    }
    ServoLog::from_row_major(&t, &[n], &goal, &[n, s], &actual, &[n, s]).expect("valid log")
}

fn model(n_classes: usize, f: usize) -> LinearOvoSvm {
    let p = n_classes * (n_classes - 1) / 2;
    let coef: Vec<f64> = (0..p * f)
        .map(|i| ((i * 7919 % 1000) as f64 - 500.0) / 1e4)
        .collect();
    let scaler = Scaler {
        mean: vec![1.0; f],
        scale: vec![2.0; f],
    };
    let classes = (0..n_classes as i64).map(Label::Int).collect();
    LinearOvoSvm::new(classes, f, coef, vec![0.1; p], Some(scaler)).expect("valid model")
}

fn benches(c: &mut Criterion) {
    let ex = WindowExtractor::new(FeatureConfig::default()).expect("config");
    let log = servo_log(600.0);
    let mut scratch = WindowScratch::default();
    let mut out = vec![0.0; ex.n_features()];
    c.bench_function("window_into (660 features)", |b| {
        b.iter(|| {
            ex.window_into(&log, black_box(100.0), &mut scratch, &mut out)
                .expect("window")
        })
    });
    // Cycling through 32 consecutive windows: repeating one lets the branch predictor
    // learn it and flatters the figure.
    let starts: Vec<f64> = (0..32).map(|m| 100.0 + 0.9 * m as f64).collect();
    let mut next = starts.iter().cycle();
    c.bench_function("window_into cycled over 32 windows (660 features)", |b| {
        b.iter(|| {
            let t0 = *next.next().expect("cycle");
            ex.window_into(&log, black_box(t0), &mut scratch, &mut out)
                .expect("window")
        })
    });
    let mut g = c.benchmark_group("recording");
    let n_windows = ex.starts(&log, 0.9).expect("starts").len();
    g.throughput(Throughput::Elements(n_windows as u64));
    g.sample_size(20);
    g.bench_function("10 min, hop 0.9 s", |b| {
        b.iter(|| {
            ex.recording(&log, 0.9, PhaseErrors::Raise)
                .expect("recording")
        })
    });
    g.finish();
    let m = model(5, 660);
    let x1: Vec<f64> = (0..660).map(|i| i as f64 / 100.0).collect();
    c.bench_function("svm predict 1 x 660 (5 classes)", |b| {
        b.iter(|| m.predict_indices(black_box(&x1)).expect("predict"))
    });
    let xb: Vec<f64> = (0..10_000 * 660)
        .map(|i| (i % 977) as f64 / 100.0)
        .collect();
    let mut g = c.benchmark_group("svm batch");
    g.throughput(Throughput::Elements(10_000));
    g.sample_size(20);
    g.bench_function("predict 10000 x 660 (5 classes)", |b| {
        b.iter(|| m.predict_indices(black_box(&xb)).expect("predict"))
    });
    // The floor of batch prediction: one pass reading the same array, summed with
    // eight partial sums (as NumPy's `X.sum()`) so that memory, not the latency of one
    // chain of additions, bounds it.
    g.bench_function("plain sum of the same 10000 x 660 array", |b| {
        b.iter(|| {
            let mut acc = [0.0f64; 8];
            for c in black_box(&xb).chunks_exact(8) {
                for l in 0..8 {
                    acc[l] += c[l];
                }
            }
            acc.iter().sum::<f64>()
        })
    });
    g.finish();
}

/// The stages of one window, each timed alone on the 32 cycled windows of `benches`
/// (what `window_into` spends where; the sum is a little below the whole, which also
/// checks its arguments and the finiteness of the output).
fn stages(c: &mut Criterion) {
    let config = FeatureConfig::default();
    let ex = WindowExtractor::new(config.clone()).expect("config");
    let log = servo_log(600.0);
    let (n, n_servos, n_bins) = (config.n_grid(), config.n_servos, config.n_phase_bins);
    let starts: Vec<f64> = (0..32).map(|m| 100.0 + 0.9 * m as f64).collect();
    let windows: Vec<(Vec<f64>, Vec<f64>)> = starts
        .iter()
        .map(|&t0| ex.window_error_and_phase(&log, t0).expect("window"))
        .collect();
    let mut grid = Vec::new();
    window_grid(0.0, config.fs, n, &mut grid);
    // The raw rows around one window, as the Python API hands them over.
    let rows: (Vec<f64>, Vec<f64>, Vec<f64>) = {
        let t = log.times(0);
        let lo = t.partition_point(|&v| v < 100.0 - 0.2);
        let hi = t.partition_point(|&v| v < 100.0 + config.window_s() + 0.2);
        let mut goal = Vec::new();
        let mut actual = Vec::new();
        for i in lo..hi {
            for s in 0..n_servos {
                goal.push(log.goal(s)[i]);
                actual.push(log.actual(s)[i]);
            }
        }
        (t[lo..hi].to_vec(), goal, actual)
    };
    let m = rows.0.len();
    c.bench_function("stage: ServoLog::from_row_major (~62 rows x 6)", |b| {
        b.iter(|| {
            ServoLog::from_row_major(
                black_box(&rows.0),
                &[m],
                &rows.1,
                &[m, n_servos],
                &rows.2,
                &[m, n_servos],
            )
            .expect("log")
        })
    });
    let mut next = starts.iter().cycle();
    let mut at = Located::default();
    c.bench_function("stage: locate the grid (shared timestamps)", |b| {
        b.iter(|| {
            let t0 = *next.next().expect("cycle");
            at.locate_sorted_from(log.times(0), black_box(t0), &grid);
        })
    });
    let (mut hg, mut ha) = (Hermite::default(), Hermite::default());
    // The intervals of every window located beforehand: the building alone is timed.
    let spans: Vec<(usize, usize)> = starts
        .iter()
        .map(|&t0| {
            at.locate_sorted_from(log.times(0), t0, &grid);
            (at.lo, at.hi)
        })
        .collect();
    let mut next = spans.iter().cycle();
    c.bench_function("stage: build the pieces (6 servos x goal, actual)", |b| {
        b.iter(|| {
            let &(lo, hi) = next.next().expect("cycle");
            for s in 0..n_servos {
                hg.build(log.times(s), log.goal(s), black_box(lo), hi);
                ha.build(log.times(s), log.actual(s), lo, hi);
            }
        })
    });
    let (mut goal, mut e) = (vec![0.0; n], vec![0.0; n]);
    at.locate_sorted_from(log.times(0), starts[0], &grid);
    hg.build(log.times(0), log.goal(0), at.lo, at.hi);
    ha.build(log.times(0), log.actual(0), at.lo, at.hi);
    c.bench_function("stage: evaluate goal and error (6 servos)", |b| {
        b.iter(|| {
            for _ in 0..n_servos {
                Hermite::eval_diff_into(
                    (&ha, log.actual(0)),
                    (&hg, log.goal(0)),
                    black_box(&at),
                    &mut goal,
                    &mut e,
                );
            }
        })
    });
    let gait_goals: Vec<Vec<f64>> = starts
        .iter()
        .map(|&t0| {
            at.locate_sorted_from(log.times(0), t0, &grid);
            hg.build(log.times(0), log.goal(0), at.lo, at.hi);
            let mut g = vec![0.0; n];
            hg.eval_into(log.goal(0), &at, &mut g);
            g
        })
        .collect();
    let mut phase_scratch = PhaseScratch::default();
    let mut phase = vec![0.0; n];
    let mut next = gait_goals.iter().cycle();
    c.bench_function("stage: gait phase", |b| {
        b.iter(|| {
            gait_phase_into(
                black_box(next.next().expect("cycle")),
                config.min_spacing(),
                config.period_samples(),
                &mut phase_scratch,
                &mut phase,
            )
            .expect("phase")
        })
    });
    // Sample indices of every bin, grouped beforehand: the statistics alone are timed.
    let groups: Vec<Vec<Vec<usize>>> = windows
        .iter()
        .map(|(_, phase)| {
            let mut g = vec![Vec::new(); n_bins];
            for (k, &p) in phase.iter().enumerate() {
                if let Some(b) = phase_bin(p, n_bins) {
                    g[b].push(k);
                }
            }
            g
        })
        .collect();
    let mut values = Vec::new();
    let mut stats = vec![0.0; 5 * n_bins * n_servos];
    let mut next = windows.iter().zip(&groups).cycle();
    c.bench_function("stage: bin statistics (6 servos x 16 bins)", |b| {
        b.iter(|| {
            let ((error, _), bins) = next.next().expect("cycle");
            // as the window does: LANES bins at a time in one sorting network
            for s in 0..n_servos {
                let e = &error[s * n..(s + 1) * n];
                for (g, four) in bins.chunks(LANES).enumerate() {
                    let mut starts = [0usize; LANES + 1];
                    values.clear();
                    for (q, idx) in four.iter().enumerate() {
                        values.extend(idx.iter().map(|&k| e[k]));
                        starts[q + 1] = values.len();
                    }
                    let at = 5 * (s * n_bins + g * LANES);
                    bin_statistics_lanes(
                        &mut values,
                        &starts[..four.len() + 1],
                        &mut stats[at..at + 5 * four.len()],
                    );
                }
            }
        })
    });
    // the same statistics one bin at a time (the rank counts): the network's gain
    let mut next = windows.iter().zip(&groups).cycle();
    c.bench_function(
        "stage: bin statistics one bin at a time (rank counts)",
        |b| {
            b.iter(|| {
                let ((error, _), bins) = next.next().expect("cycle");
                for s in 0..n_servos {
                    let e = &error[s * n..(s + 1) * n];
                    for (bin, idx) in bins.iter().enumerate() {
                        values.clear();
                        values.extend(idx.iter().map(|&k| e[k]));
                        let at = 5 * (s * n_bins + bin);
                        bin_statistics(&mut values, &mut stats[at..at + 5]);
                    }
                }
            })
        },
    );
    let spectrum = Spectrum::new(n, config.n_freq_bins, config.fs).expect("spectrum");
    let mut scratch = spectrum.scratch();
    let (mut amp, mut shape) = (vec![0.0; config.n_freq_bins], [0.0; 4]);
    let mut next = windows.iter().cycle();
    c.bench_function("stage: spectrum (6 servos)", |b| {
        b.iter(|| {
            let (error, _) = next.next().expect("cycle");
            for s in 0..n_servos {
                spectrum
                    .features_into(
                        &error[s * n..(s + 1) * n],
                        &mut scratch,
                        &mut amp,
                        &mut shape,
                    )
                    .expect("spectrum");
            }
        })
    });
}

/// The prediction stages of one vector: the ten decisions (the scaler is folded into
/// the weights when the model is built, so scaling costs nothing per vector) and the vote.
fn predict_stages(c: &mut Criterion) {
    let m = model(5, 660);
    let x1: Vec<f64> = (0..660).map(|i| i as f64 / 100.0).collect();
    c.bench_function("stage: decisions (10 pairs x 660)", |b| {
        b.iter(|| m.decision_function(black_box(&x1)).expect("decisions"))
    });
    let d = m.decision_function(&x1).expect("decisions");
    c.bench_function("stage: votes (10 pairs, 5 classes)", |b| {
        b.iter(|| m.vote(black_box(&d)))
    });
}

/// What this CPU does per nanosecond, the rates the floor table divides by: 256-bit
/// vectors (AVX2 through `pulp`, as the core's own kernels) on arrays that sit in L1,
/// with enough independent accumulators that throughput, not latency, bounds them.
fn floor_rates(c: &mut Criterion) {
    const L: usize = 1024;
    let a: Vec<f64> = (0..L).map(|i| 1.0 + (i % 17) as f64 * 0.01).collect();
    let bv: Vec<f64> = (0..L).map(|i| 1.5 + (i % 13) as f64 * 0.02).collect();
    let mut out = vec![0.0; L];
    let l2: Vec<f64> = (0..8192).map(|i| (i % 977) as f64).collect();
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = pulp::x86::V3::try_new() {
        use pulp::x86::V3;
        use pulp::Simd;
        // One load feeds eight independent multiply-add chains: the FP pipes, not the
        // loads, bound it (8 x 4 lanes x 2 = 64 flops per loaded vector).
        c.bench_function(
            "floor: add+mul (8192 mul + 8192 add, registers, AVX2)",
            |b| {
                b.iter(|| {
                    simd.vectorize(
                        #[inline(always)]
                        || {
                            let (va, _) = V3::as_simd_f64s(black_box(&a));
                            let k: [_; 8] =
                                std::array::from_fn(|l| simd.splat_f64s(1.0 + l as f64 * 1e-3));
                            let mut acc = [simd.splat_f64s(0.0); 8];
                            for x in va {
                                for l in 0..8 {
                                    acc[l] = simd.add_f64s(acc[l], simd.mul_f64s(*x, k[l]));
                                }
                            }
                            let s = simd.add_f64s(
                                simd.add_f64s(
                                    simd.add_f64s(acc[0], acc[1]),
                                    simd.add_f64s(acc[2], acc[3]),
                                ),
                                simd.add_f64s(
                                    simd.add_f64s(acc[4], acc[5]),
                                    simd.add_f64s(acc[6], acc[7]),
                                ),
                            );
                            simd.reduce_sum_f64s(s)
                        },
                    )
                })
            },
        );
        c.bench_function("floor: division (1024, L1, AVX2)", |b| {
            b.iter(|| {
                simd.vectorize(
                    #[inline(always)]
                    || {
                        let (va, _) = V3::as_simd_f64s(black_box(&a));
                        let (vb, _) = V3::as_simd_f64s(black_box(&bv));
                        let (vo, _) = V3::as_mut_simd_f64s(&mut out);
                        for ((o, x), y) in vo.iter_mut().zip(va).zip(vb) {
                            *o = simd.div_f64s(*x, *y);
                        }
                    },
                )
            })
        });
        // Eight loaded vectors through the 19 comparators of Batcher's network of 8
        // in registers (a sorting network's work): 1024 / 32 x 19 x 2 = 1216 vector min/max.
        c.bench_function(
            "floor: compare-exchange (1216 x 4 min/max, registers, AVX2)",
            |b| {
                b.iter(|| {
                    simd.vectorize(
                        #[inline(always)]
                        || {
                            let (va, _) = V3::as_simd_f64s(black_box(&a));
                            let mut acc = simd.splat_f64s(0.0);
                            const NET: [(usize, usize); 19] = [
                                (0, 1),
                                (2, 3),
                                (4, 5),
                                (6, 7),
                                (0, 2),
                                (1, 3),
                                (4, 6),
                                (5, 7),
                                (1, 2),
                                (5, 6),
                                (0, 4),
                                (1, 5),
                                (2, 6),
                                (3, 7),
                                (2, 4),
                                (3, 5),
                                (1, 2),
                                (3, 4),
                                (5, 6),
                            ];
                            for x in va.chunks_exact(8) {
                                let mut v: [_; 8] = std::array::from_fn(|l| x[l]);
                                for &(i, j) in &NET {
                                    let (lo, hi) =
                                        (simd.min_f64s(v[i], v[j]), simd.max_f64s(v[i], v[j]));
                                    v[i] = lo;
                                    v[j] = hi;
                                }
                                acc = simd.add_f64s(acc, simd.add_f64s(v[3], v[4]));
                            }
                            simd.reduce_sum_f64s(acc)
                        },
                    )
                })
            },
        );
        c.bench_function("floor: read 64 KiB (L2, AVX2)", |b| {
            b.iter(|| {
                simd.vectorize(
                    #[inline(always)]
                    || {
                        let (v, _) = V3::as_simd_f64s(black_box(&l2));
                        let mut acc = [simd.splat_f64s(0.0); 4];
                        for x in v.chunks_exact(4) {
                            for l in 0..4 {
                                acc[l] = simd.add_f64s(acc[l], x[l]);
                            }
                        }
                        simd.reduce_sum_f64s(
                            simd.add_f64s(
                                simd.add_f64s(acc[0], acc[1]),
                                simd.add_f64s(acc[2], acc[3]),
                            ),
                        )
                    },
                )
            })
        });
    }
}

criterion_group!(core, benches, stages, predict_stages, floor_rates);
criterion_main!(core);
