//! Criterion benchmarks of the any-sensor path: Hoffmann's period features (docs/math.md
//! §3) of one channel-period, of one BorealTC window (10 channels x 170 grid samples),
//! and a BorealTC-like run end to end in the core by the window rule
//! (`window_rule`: each 1.7-s window's channels interpolated at its own 100-Hz grid, the
//! feature set's blocks over every window), beside resampling onto one common grid.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hexfeat_core::resample::{resample, SensorSamples};
use hexfeat_core::window_rule::{rule_windows, WindowRule};
use hexfeat_core::{
    channel_period_features, feature_set_windows, period_features_batch, Block, FeatureSetSpec,
    PeriodScratch, PhaseErrors, Segment, N_PERIOD_FEATURES,
};

/// A xorshift generator in [0, 1).
fn rng(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed | 1;
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A BorealTC-like run of `seconds`: an IMU (6 channels) at 100 Hz with timing jitter
/// and a proprioceptive sensor (4 channels) at 6.5 Hz; returns (t, data) per sensor.
fn borealtc_run(seconds: f64, seed: u64) -> [(Vec<f64>, Vec<f64>); 2] {
    let mut r = rng(seed);
    let mut sensor = |rate: f64, c: usize| {
        let n = (seconds * rate) as usize;
        let mut t = Vec::with_capacity(n);
        let mut x = Vec::with_capacity(n * c);
        for i in 0..n {
            let ti = i as f64 / rate + 0.002 * r() / rate;
            t.push(ti);
            for j in 0..c {
                let w = 2.0 * std::f64::consts::PI * (0.8 + 0.3 * j as f64);
                x.push(
                    (w * ti).sin() * (1.0 + j as f64) + 0.2 * r() + if j == 5 { 9.8 } else { 0.0 },
                );
            }
        }
        (t, x)
    };
    [sensor(100.0, 6), sensor(6.5, 4)]
}

fn periods(c: &mut Criterion) {
    let mut r = rng(7);
    let one: Vec<Vec<f64>> = (0..32)
        .map(|_| {
            (0..50)
                .map(|i| 512.0 + 100.0 * (0.125 * i as f64).sin() + 3.0 * r())
                .collect()
        })
        .collect();
    let mut k = 0;
    c.bench_function("period: one channel-period, 50 samples", |b| {
        b.iter(|| {
            k = (k + 1) % one.len();
            black_box(channel_period_features(black_box(&one[k]), 50.0))
        })
    });

    let [imu, pro] = borealtc_run(60.0, 3);
    let sensors = [
        SensorSamples {
            t: &imu.0,
            data: &imu.1,
            n_channels: 6,
        },
        SensorSamples {
            t: &pro.0,
            data: &pro.1,
            n_channels: 4,
        },
    ];
    let grid = resample(&sensors, 100.0).expect("a grid");
    let (n, cols) = (170, 10);
    let window = &grid.x[..n * cols];
    let mut scratch = PeriodScratch::new();
    let mut out = vec![0.0; cols * N_PERIOD_FEATURES];
    c.bench_function("period: one BorealTC window, 10 channels x 170", |b| {
        b.iter(|| {
            scratch
                .period(black_box(window), cols, 100.0, &mut out)
                .expect("features");
            black_box(&out);
        })
    });

    // The windows of the rule, stacked: window m is rows m*n .. (m+1)*n.
    let rule = WindowRule::new(1.7, 1.7, 100.0).expect("a rule");
    let windows = rule_windows(&sensors, &rule).expect("windows");
    let segs: Vec<Segment> = (0..windows.starts.len())
        .map(|m| Segment {
            start: m * n,
            length: n,
        })
        .collect();
    let mut g = c.benchmark_group("borealtc run (60 s)");
    g.throughput(Throughput::Elements(segs.len() as u64));
    g.bench_function("period_features_batch of the cut windows", |b| {
        b.iter(|| black_box(period_features_batch(&windows.x, cols, 100.0, &segs)))
    });
    g.bench_function("resample two sensors onto the grid", |b| {
        b.iter(|| black_box(resample(black_box(&sensors), 100.0)))
    });
    g.bench_function("rule_windows: every window's channels on its grid", |b| {
        b.iter(|| black_box(rule_windows(black_box(&sensors), &rule)))
    });
    let spec = FeatureSetSpec::new(
        vec![Block::PeriodStats {
            channels: (0..cols).collect(),
        }],
        cols,
        100.0,
    )
    .expect("a spec");
    g.bench_function(
        "feature_set_windows: the window rule + the blocks of every window",
        |b| {
            b.iter(|| {
                black_box(
                    feature_set_windows(&spec, black_box(&sensors), 1.7, 1.7, PhaseErrors::Raise)
                        .expect("features"),
                )
            })
        },
    );
    g.finish();
}

criterion_group!(period, periods);
criterion_main!(period);
