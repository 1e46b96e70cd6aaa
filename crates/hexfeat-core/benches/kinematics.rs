//! Criterion benchmarks of leg kinematics and body leveling (Mrva 2015; docs/math.md §4).
//!
//! Targets: one leveling of six feet <= 1 us, batch leveling >= 1 M stances/s,
//! IK of 18 joints <= 1 us.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hexfeat_core::{level_body, level_body_batch, Hexapod};

const N_BATCH: usize = 100_000;

/// Joint angles `(n, 6, 3)` of reachable knee-up stances, from a small xorshift.
fn angles(n: usize) -> Vec<f64> {
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut rand = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n * 6)
        .flat_map(|_| [-0.5 + rand(), -0.2 + 0.8 * rand(), -0.6 + 0.9 * rand()])
        .collect()
}

fn bench_kinematics(c: &mut Criterion) {
    let robot = Hexapod::phantomx();
    let q = angles(N_BATCH);
    let feet = robot.fk_batch(&q).expect("finite angles");
    let one: Vec<[f64; 3]> = feet[..18]
        .chunks_exact(3)
        .map(|p| [p[0], p[1], p[2]])
        .collect();

    let mut g = c.benchmark_group("kinematics");
    g.bench_function("level_body 6 feet", |b| {
        b.iter(|| level_body(black_box(&one), 0.1))
    });
    let mut out = vec![0.0; 18];
    g.bench_function("ik 18 joints (ik_into)", |b| {
        b.iter(|| robot.ik_into(black_box(&feet[..18]), &mut out))
    });
    g.bench_function("fk 18 joints (one leg at a time)", |b| {
        b.iter(|| {
            robot
                .legs()
                .iter()
                .zip(black_box(&q[..18]).chunks_exact(3))
                .map(|(leg, a)| leg.fk([a[0], a[1], a[2]])[2])
                .sum::<f64>()
        })
    });
    g.throughput(Throughput::Elements(N_BATCH as u64));
    g.sample_size(20);
    g.bench_function("level_body_batch 100k stances", |b| {
        b.iter(|| level_body_batch(black_box(&feet), N_BATCH, 6, 0.1))
    });
    g.bench_function("ik_batch 100k stances", |b| {
        b.iter(|| robot.ik_batch(black_box(&feet)))
    });
    g.bench_function("fk_batch 100k stances", |b| {
        b.iter(|| robot.fk_batch(black_box(&q)))
    });
    g.finish();
}

criterion_group!(benches, bench_kinematics);
criterion_main!(benches);
