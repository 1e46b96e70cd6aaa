//! Fuzzing that keeps running: hostile input to every core entry point, in `cargo test`.
//!
//! The property is the same everywhere: no panic; `Ok` carries only finite numbers
//! (NaN only where the API documents it: a phase outside [0, 360)); anything else is
//! an `Err`. Failures proptest finds are saved under `proptest-regressions/` and
//! replayed first on every run.

use hexfeat_core::leveling::level_body;
use hexfeat_core::model::per_gait::Route;
use hexfeat_core::pchip::pchip;
use hexfeat_core::phase::{gait_phase_into, PhaseScratch};
use hexfeat_core::{
    AnyModel, Classifier, FeatureConfig, GaussianNaiveBayes, Label, PhaseErrors, SavedModel,
    ServoLog, WindowExtractor, WindowScratch,
};
use proptest::prelude::*;

/// A float from anywhere in the double range: sign, mantissa and a decimal exponent.
fn wide() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -1e3f64..1e3,
        1 => (-1.0f64..1.0, -300i32..300).prop_map(|(m, e)| m * 10f64.powi(e)),
        1 => Just(0.0),
        1 => prop::sample::select(vec![1e308, -1e308, 1e155, -1e155, 1e-300, f64::MIN_POSITIVE]),
    ]
}

/// Strictly increasing timestamps: an offset (0, epoch-like or wide) plus positive gaps.
fn timestamps(n: usize) -> impl Strategy<Value = Vec<f64>> {
    (
        prop_oneof![Just(0.0), Just(1.7e9), -1e3f64..1e3, Just(1e12)],
        prop::collection::vec(
            prop_oneof![4 => 0.01f64..0.1, 1 => 1e-6f64..1.0, 1 => Just(0.05)],
            n,
        ),
    )
        .prop_map(|(t0, gaps)| {
            let mut t = Vec::with_capacity(gaps.len());
            let mut acc = t0;
            for g in gaps {
                t.push(acc);
                // keep strictly increasing even where the gap is below the resolution
                let next = acc + g;
                acc = if next > acc { next } else { acc.next_up() };
            }
            t
        })
}

/// A small configuration (grids of a few hundred points keep debug runs fast).
fn config() -> impl Strategy<Value = Option<FeatureConfig>> {
    (
        1usize..4,
        prop::sample::select(vec![10.0, 20.0, 50.0, 100.0, 137.0]),
        prop::sample::select(vec![0.1, 0.3, 0.9, 1.3]),
        1usize..4,
        1usize..20,
        1usize..12,
    )
        .prop_map(|(s, fs, p, c, b, k)| FeatureConfig::new(s, fs, p, c, b, k, 0).ok())
}

/// A walking-like goal (so windows often succeed) or arbitrary values.
fn signal(t: &[f64], kind: u8, amp: f64, values: &[f64]) -> Vec<f64> {
    t.iter()
        .enumerate()
        .map(|(i, &ti)| match kind {
            0 => amp * (7.0 * (ti - t[0])).cos(),
            1 => (amp * (7.0 * (ti - t[0])).cos()).round(),
            _ => values[i % values.len()],
        })
        .collect()
}

fn assert_finite(values: &[f64], what: &str) -> Result<(), TestCaseError> {
    if let Some(v) = values.iter().find(|v| !v.is_finite()) {
        return Err(TestCaseError::fail(format!("{what}: Ok with {v}")));
    }
    Ok(())
}

/// 192 cases per target in `cargo test`; CI's fuzz step sets `PROPTEST_CASES` higher.
fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(192)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn servo_log_and_config_to_features(
        n in 2usize..160,
        seed_t in timestamps(160),
        cfg in config(),
        kinds in (0u8..3, 0u8..3),
        amps in (wide(), wide()),
        values in prop::collection::vec(wide(), 1..40),
        start_frac in -0.2f64..1.2,
        // short hops over long logs are legitimate but slow in a debug build: the
        // tiny and bad ones here are refused before any work
        hop in prop_oneof![
            4 => 0.2f64..2.0,
            1 => prop::sample::select(vec![0.0, -0.9, 1e-300, 1e-9, f64::NAN, f64::INFINITY, 1e300]),
        ],
    ) {
        let Some(cfg) = cfg else { return Ok(()) };
        let s = cfg.n_servos;
        let t = &seed_t[..n];
        let mut goal = Vec::with_capacity(n * s);
        let mut actual = Vec::with_capacity(n * s);
        let g = signal(t, kinds.0, amps.0, &values);
        let a = signal(t, kinds.1, amps.1, &values[values.len() / 2..]);
        for i in 0..n {
            for j in 0..s {
                goal.push(g[i] + j as f64);
                actual.push(a[i] - g[(i + j) % n] + g[i]);
            }
        }
        let log = match ServoLog::from_row_major(t, &[n], &goal, &[n, s], &actual, &[n, s]) {
            Ok(log) => log,
            Err(_) => return Ok(()),
        };
        let ex = WindowExtractor::new(cfg).expect("validated config");
        let t_start = t[0] + start_frac * (t[n - 1] - t[0]);
        let mut out = vec![0.0; ex.n_features()];
        if ex.window_into(&log, t_start, &mut WindowScratch::default(), &mut out).is_ok() {
            assert_finite(&out, "window features")?;
        }
        if let Ok((e, phase)) = ex.window_error_and_phase(&log, t_start) {
            assert_finite(&e, "window error")?;
            prop_assert!(phase.iter().all(|p| p.is_nan() || (0.0..360.0).contains(p)));
        }
        // A tiny hop over a long log is a legitimate request for up to 5e7 windows
        // (gigabytes, hours in a debug build): the size limits are tested on their own;
        // here only requests of a size a test can afford are run.
        let windows = (t[n - 1] - t[0]) / hop;
        if hop > 0.0 && windows > 1e5 {
            return Ok(());
        }
        for mode in [PhaseErrors::Raise, PhaseErrors::Skip] {
            if let Ok(rec) = ex.recording(&log, hop, mode) {
                prop_assert_eq!(rec.features.len(), rec.starts.len() * rec.n_features);
                assert_finite(&rec.features, "recording features")?;
            }
        }
    }

    #[test]
    fn feet_to_leveling(
        feet in prop::collection::vec((wide(), wide(), wide()), 0..9),
        scale_exp in -200i32..200,
        height in wide(),
    ) {
        let s = 10f64.powi(scale_exp);
        let feet: Vec<[f64; 3]> = feet.iter().map(|&(x, y, z)| [x * s, y * s, z * s]).collect();
        if let Ok(r) = level_body(&feet, height) {
            assert_finite(&r.plane, "plane")?;
            assert_finite(r.rotation.as_slice(), "rotation")?;
            assert_finite(r.translation.as_slice(), "translation")?;
            let flat: Vec<f64> = r.feet.iter().flatten().copied().collect();
            assert_finite(&flat, "leveled feet")?;
            let rtr = r.rotation.transpose() * r.rotation;
            prop_assert!((rtr - nalgebra::Matrix3::identity()).norm() < 1e-9);
        }
    }

    #[test]
    fn pchip_of_wide_values(
        t in timestamps(40),
        n in 2usize..40,
        y in prop::collection::vec(wide(), 40),
        q in prop::collection::vec(-0.1f64..1.1, 0..20),
    ) {
        let x = &t[..n];
        let span = x[n - 1] - x[0];
        let xq: Vec<f64> = q.iter().map(|f| x[0] + f * span).collect();
        if let Ok(v) = pchip(x, &y[..n], &xq) {
            prop_assert_eq!(v.len(), xq.len());
            assert_finite(&v, "pchip")?;
        }
    }

    #[test]
    fn gait_phase_of_any_signal(
        g in prop::collection::vec(prop_oneof![wide(), (0i32..4).prop_map(f64::from)], 0..300),
        d in 1usize..60,
        period in 1.0f64..100.0,
    ) {
        let mut phase = vec![0.0; g.len()];
        if gait_phase_into(&g, d, period, &mut PhaseScratch::default(), &mut phase).is_ok() {
            prop_assert!(phase.iter().all(|p| p.is_nan() || (0.0..360.0).contains(p)));
        }
    }

    #[test]
    fn per_gait_rows_and_damaged_files(
        rows in proptest::collection::vec((0u8..5, wide(), wide()), 0..12),
        at in 0.0f64..1.0,
        junk in proptest::collection::vec(any::<u8>(), 1..12),
        cut in any::<bool>(),
    ) {
        let model = per_gait_model();
        // rows (f0, gait, f1): codes 0 and 1 known, 2 the constant gait, others not
        let codes = [0.0, 1.0, 2.0, 7.5, f64::NAN];
        let x: Vec<f64> = rows.iter().flat_map(|&(g, a, b)| [a, codes[g as usize], b]).collect();
        match model.model.predict_indices(&x) {
            Ok(idx) => {
                prop_assert_eq!(idx.len(), rows.len());
                prop_assert!(rows.iter().all(|r| r.0 < 3));
                prop_assert!(idx.iter().all(|&i| i < 3));
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
        if let Ok(p) = model.predict_proba(&x) {
            prop_assert_eq!(p.len(), 3 * rows.len());
            // a row beyond naive Bayes' range (|x| ~ 1e154 overflows every class's log
            // likelihood to -inf) is the gait model's own all-zero row; the others sum to 1
            for r in p.chunks(3) {
                let sum: f64 = r.iter().sum();
                prop_assert!(r.iter().all(|v| (0.0..=1.0).contains(v)));
                prop_assert!((sum - 1.0).abs() < 1e-12 || sum == 0.0, "{:?}", r);
            }
        }
        let text = model.to_json().unwrap();
        let data = text.as_bytes();
        let i = (at * data.len() as f64) as usize;
        let mut damaged = data[..i].to_vec();
        if !cut {
            damaged.extend_from_slice(&junk);
            damaged.extend_from_slice(&data[(i + junk.len()).min(data.len())..]);
        }
        if let Ok(back) = SavedModel::from_slice(&damaged, "f") {
            prop_assert!(back.model.n_features() == 3);
        }
    }
}

/// Naive Bayes of two features over `classes`.
fn bayes(classes: [&str; 2], shift: f64) -> SavedModel {
    let nb = GaussianNaiveBayes::new(
        classes.iter().map(|c| Label::Str((*c).into())).collect(),
        2,
        vec![shift, 0.0, shift + 2.0, 1.0],
        vec![1.0, 2.0, 0.5, 1.0],
        vec![0.4, 0.6],
        None,
    )
    .expect("a valid naive Bayes");
    let names = vec!["f0".to_string(), "f1".to_string()];
    SavedModel::new(
        AnyModel::NaiveBayes(nb),
        None,
        names,
        None,
        Default::default(),
    )
    .expect("a valid per-gait model")
}

/// Gaits 0 and 1 with a model each, gait 2 a constant; the gait code in the middle.
fn per_gait_model() -> SavedModel {
    SavedModel::per_gait(
        1,
        vec![
            (0.0, Route::Model(bayes(["x", "y"], 0.0))),
            (1.0, Route::Model(bayes(["y", "z"], -1.0))),
            (2.0, Route::Constant(Label::Str("x".into()))),
        ],
        None,
        None,
        vec!["f0".into(), "f1".into()],
        None,
        Default::default(),
    )
    .expect("a valid per-gait model")
}
