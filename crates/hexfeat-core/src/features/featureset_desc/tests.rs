//! Tests of `featureset_desc.rs`: Python's dicts read, names and specs as Python gives
//! them, hostile descriptions refused naming the field.

use super::*;
use serde_json::json;

fn chans() -> Vec<String> {
    ["imu.wx", "imu.ax", "imu.az", "pro.vl"]
        .iter()
        .map(|s| s.to_string())
        .collect()
}

#[test]
fn a_python_dict_gives_the_spec_and_the_names() {
    let v = json!({
        "format": FEATURE_SET_FORMAT, "version": 1, "rate_hz": 50.0,
        "extractors": [
            {"kind": "PeriodStats", "channels": ["imu.a*"]},
            {"kind": "PhaseBins", "channels": ["pro.*"], "reference": "imu.wx", "n_bins": 3, "gait_period_s": 0.5},
            {"kind": "Spectrum", "channels": ["imu.wx"], "n_bins": 2}
        ],
        "names": null
    });
    let d = FeatureSetDesc::from_value(&v).unwrap();
    let spec = d.spec(&chans()).unwrap();
    assert_eq!(spec.n_features(), 2 * 19 + 3 * 5 + 7);
    let names = d.feature_names(&chans()).unwrap();
    assert_eq!(names.len(), spec.n_features());
    assert_eq!(names[0], "imu.ax.min");
    assert_eq!(names[19], "imu.az.min");
    assert_eq!(names[38], "pro.vl.phase00.min");
    assert_eq!(names[53], "imu.wx.amp00");
    assert_eq!(names[55], "imu.wx.spectral_centroid");
    assert_eq!(names[59], "imu.wx.energy");
    match &spec.blocks()[1] {
        Block::PhaseBins { reference, .. } => assert_eq!(*reference, 0),
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_sets_are_errors_naming_the_field() {
    let base = |e: Value| json!({"format": FEATURE_SET_FORMAT, "version": 1, "rate_hz": 50.0, "extractors": [e]});
    let err = |v: Value| FeatureSetDesc::from_value(&v).unwrap_err().to_string();
    assert!(err(json!([])).starts_with("feature_set"));
    assert!(err(json!({"format": "x"})).starts_with("feature_set.format"));
    let e = err(base(
        json!({"kind": "PeriodStats", "channels": ["a"], "extra": 1}),
    ));
    assert!(e.contains("extra"), "{e}");
    let e = err(base(
        json!({"kind": "Spectrum", "channels": ["a"], "n_bins": 0}),
    ));
    assert!(e.starts_with("feature_set.extractors[0].n_bins"), "{e}");
    let d = FeatureSetDesc::from_value(&base(json!({"kind": "MyBlock", "channels": ["imu.ax"]})))
        .unwrap();
    let e = d.spec(&chans()).unwrap_err().to_string();
    assert!(
        e.starts_with("feature_set.extractors[0]: unknown kind \"MyBlock\""),
        "{e}"
    );
    assert!(d.feature_names(&chans()).is_err());
    let d =
        FeatureSetDesc::from_value(&base(json!({"kind": "PeriodStats", "channels": ["leg.*"]})))
            .unwrap();
    let e = d.spec(&chans()).unwrap_err().to_string();
    assert!(
        e.starts_with("feature_set.extractors[0].channels: pattern \"leg.*\""),
        "{e}"
    );
    let d = FeatureSetDesc::from_value(&base(
        json!({"kind": "PeriodStats", "channels": ["imu.*", "imu.ax"]}),
    ))
    .unwrap();
    assert_eq!(d.feature_names(&chans()).unwrap().len(), 3 * 19);
}

#[test]
fn servo_error_is_the_servo_layout() {
    let v = json!({"format": FEATURE_SET_FORMAT, "version": 1, "rate_hz": 100.0,
        "extractors": [{"kind": "ServoError"}]});
    let d = FeatureSetDesc::from_value(&v).unwrap();
    let ch: Vec<String> = (0..6)
        .map(|s| format!("goal.s{s}"))
        .chain((0..6).map(|s| format!("actual.s{s}")))
        .collect();
    let names = d.feature_names(&ch).unwrap();
    assert_eq!(names.len(), 660);
    assert_eq!(names[0], "servo_error.s0.phase00.min");
    assert_eq!(d.spec(&ch).unwrap().n_features(), 660);
    assert!((d.servo_window_s().unwrap() - 2.7).abs() < 1e-12);
}

#[test]
fn gravity_aligned_names_and_spec_are_pythons() {
    let base = |e: Value| json!({"format": FEATURE_SET_FORMAT, "version": 1, "rate_hz": 50.0, "extractors": [e]});
    let ch: Vec<String> = [
        "imu.wx", "imu.wy", "imu.wz", "imu.ax", "imu.ay", "imu.az", "pro.v",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let v = base(json!({"kind": "GravityAligned",
        "channels": ["imu.ax", "imu.ay", "imu.az", "imu.wx", "imu.wy", "imu.wz"]}));
    let d = FeatureSetDesc::from_value(&v).unwrap();
    let names = d.feature_names(&ch).unwrap();
    assert_eq!(names.len(), 6 * 19);
    assert_eq!(names[0], "imu.a_norm.min");
    assert_eq!(names[6], "imu.a_norm.std");
    assert_eq!(names[19 + 2], "imu.a_vert.mean");
    assert_eq!(names[5 * 19 + 18], "imu.w_horiz.peak3_amp");
    let spec = d.spec(&ch).unwrap();
    match &spec.blocks()[0] {
        Block::GravityAligned { channels } => assert_eq!(channels, &[3, 4, 5, 0, 1, 2]),
        other => panic!("{other:?}"),
    }
    // accelerometer only
    let v = base(json!({"kind": "GravityAligned", "channels": ["imu.a?"]}));
    let e = FeatureSetDesc::from_value(&v).unwrap_err().to_string();
    assert!(
        e.starts_with("feature_set.extractors[0].channels: expected the accelerometer's 3"),
        "{e}"
    );
    let v = base(json!({"kind": "GravityAligned", "channels": ["imu.ax", "imu.ay", "imu.az"]}));
    let d = FeatureSetDesc::from_value(&v).unwrap();
    assert_eq!(
        d.feature_names(&ch).unwrap()[3 * 19 - 1],
        "imu.a_horiz.peak3_amp"
    );
    assert_eq!(d.spec(&ch).unwrap().n_features(), 3 * 19);
    // a pattern matching two channels, one channel twice: refused, naming the field
    for pats in [
        json!(["imu.a*", "imu.ay", "imu.az"]),
        json!(["imu.ax", "imu.ax", "imu.az"]),
    ] {
        let v = base(json!({"kind": "GravityAligned", "channels": pats}));
        let d = FeatureSetDesc::from_value(&v).unwrap();
        let e = d.spec(&ch).unwrap_err().to_string();
        assert!(
            e.starts_with("feature_set.extractors[0].channels: each of the patterns"),
            "{e}"
        );
        assert!(d.feature_names(&ch).is_err());
    }
    let v =
        base(json!({"kind": "GravityAligned", "channels": ["imu.ax", "imu.ay", "imu.q"], "x": 1}));
    assert!(FeatureSetDesc::from_value(&v).is_err());
    let v = base(json!({"kind": "GravityAligned", "channels": ["imu.ax", "imu.ay", "imu.q"]}));
    let e = FeatureSetDesc::from_value(&v)
        .unwrap()
        .spec(&ch)
        .unwrap_err()
        .to_string();
    assert!(e.contains("pattern \"imu.q\" matches no channel"), "{e}");
}

#[test]
fn demeaned_and_speed_normalised_are_pythons() {
    let base = |e: Value| json!({"format": FEATURE_SET_FORMAT, "version": 1, "rate_hz": 50.0, "extractors": [e]});
    let ch: Vec<String> = ["imu.ax", "imu.az", "pro.velL", "pro.velR", "pro.curL"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let v = json!({"format": FEATURE_SET_FORMAT, "version": 1, "rate_hz": 50.0, "extractors": [
        {"kind": "Demeaned", "channels": ["pro.cur*", "imu.az"]},
        {"kind": "SpeedNormalised", "channels": ["imu.a*"]},
        {"kind": "SpeedNormalised", "channels": ["pro.curL"], "speed": ["pro.velR"], "floor_mps": 0.2}
    ]});
    let d = FeatureSetDesc::from_value(&v).unwrap();
    let names = d.feature_names(&ch).unwrap();
    assert_eq!(names.len(), 2 * 17 + 2 * 8 + 8);
    assert_eq!(names[0], "pro.curL.demeaned.min");
    assert_eq!(names[2], "pro.curL.demeaned.kurtosis");
    assert_eq!(names[16], "pro.curL.demeaned.peak3_amp");
    assert_eq!(names[17], "imu.az.demeaned.min");
    assert_eq!(names[34], "imu.ax.per_speed.std");
    assert_eq!(names[41], "imu.ax.per_speed.peak3_amp");
    assert_eq!(names[50], "pro.curL.per_speed.std");
    let spec = d.spec(&ch).unwrap();
    assert_eq!(spec.n_features(), names.len());
    match &spec.blocks()[1] {
        Block::SpeedNormalised {
            channels,
            speed,
            floor_mps,
        } => {
            assert_eq!((channels, speed), (&vec![0, 1], &vec![2, 3]));
            assert_eq!(*floor_mps, 0.05);
        }
        other => panic!("{other:?}"),
    }
    match &spec.blocks()[2] {
        Block::SpeedNormalised {
            speed, floor_mps, ..
        } => assert_eq!((speed, *floor_mps), (&vec![3], 0.2)),
        other => panic!("{other:?}"),
    }
    // hostile descriptions: errors naming the field
    let err = |e: Value| {
        FeatureSetDesc::from_value(&base(e))
            .unwrap_err()
            .to_string()
    };
    for (entry, field) in [
        (
            json!({"kind": "Demeaned"}),
            "feature_set.extractors[0]: Demeaned: missing field `channels`",
        ),
        (
            json!({"kind": "Demeaned", "channels": []}),
            "feature_set.extractors[0].channels: expected one or more",
        ),
        (
            json!({"kind": "Demeaned", "channels": "imu.ax"}),
            "feature_set.extractors[0]: Demeaned: invalid type",
        ),
        (
            json!({"kind": "Demeaned", "channels": ["imu.ax"], "n_bins": 3}),
            "feature_set.extractors[0]: Demeaned: unknown field `n_bins`",
        ),
        (
            json!({"kind": "SpeedNormalised", "channels": ["imu.ax"], "speed": []}),
            "feature_set.extractors[0].speed: expected one or more",
        ),
        (
            json!({"kind": "SpeedNormalised", "channels": ["imu.ax"], "speed": "pro.velL"}),
            "feature_set.extractors[0]: SpeedNormalised: invalid type",
        ),
        (
            json!({"kind": "SpeedNormalised", "channels": ["imu.ax"], "speed": [""]}),
            "feature_set.extractors[0].speed[0]: expected a non-empty",
        ),
        (
            json!({"kind": "SpeedNormalised", "channels": ["imu.ax"], "floor_mps": 0}),
            "feature_set.extractors[0].floor_mps: expected a positive",
        ),
        (
            json!({"kind": "SpeedNormalised", "channels": ["imu.ax"], "floor_mps": -1.0}),
            "feature_set.extractors[0].floor_mps: expected a positive",
        ),
        (
            json!({"kind": "SpeedNormalised", "channels": ["imu.ax"], "floor_mps": "0.1"}),
            "feature_set.extractors[0]: SpeedNormalised: invalid type",
        ),
    ] {
        let e = err(entry);
        assert!(e.starts_with(field), "{e}");
    }
    let d = FeatureSetDesc::from_value(&base(
        json!({"kind": "SpeedNormalised", "channels": ["imu.ax"], "speed": ["wheel.*"]}),
    ))
    .unwrap();
    let e = d.spec(&ch).unwrap_err().to_string();
    assert!(
        e.starts_with("feature_set.extractors[0].speed: pattern \"wheel.*\" matches no channel"),
        "{e}"
    );
    let d = FeatureSetDesc::from_value(&base(
        json!({"kind": "Demeaned", "channels": ["imu.ax", "imu.ax"]}),
    ))
    .unwrap();
    assert_eq!(d.feature_names(&ch).unwrap().len(), 17);
}

#[test]
fn vibration_per_speed_names_and_spec_are_pythons() {
    let ch: Vec<String> = [
        "imu.wx", "imu.wy", "imu.wz", "imu.ax", "imu.ay", "imu.az", "pro.velL", "pro.velR",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let imu = ["imu.ax", "imu.ay", "imu.az", "imu.wx", "imu.wy", "imu.wz"];
    let v = json!({"format": FEATURE_SET_FORMAT, "version": 1, "rate_hz": 100.0, "extractors": [
        {"kind": "VibrationPerSpeed", "channels": imu, "speed": ["pro.velR"], "floor_mps": 0.1}
    ]});
    let d = FeatureSetDesc::from_value(&v).unwrap();
    let names = d.feature_names(&ch).unwrap();
    assert_eq!(names.len(), 33);
    assert_eq!(names[0], "imu.a_vert.vibration.log_std");
    assert_eq!(names[10], "imu.a_vert.vibration.log_share_30_50hz");
    assert_eq!(names[11], "imu.a_horiz.vibration.log_std");
    assert_eq!(names[32], "imu.w_horiz.vibration.log_share_30_50hz");
    let spec = d.spec(&ch).unwrap();
    assert_eq!(spec.n_features(), 33);
    match &spec.blocks()[0] {
        Block::VibrationPerSpeed {
            channels,
            speed,
            floor_mps,
        } => {
            assert_eq!((channels, speed), (&vec![3, 4, 5, 0, 1, 2], &vec![7]));
            assert_eq!(*floor_mps, 0.1);
        }
        other => panic!("{other:?}"),
    }
    // the gyroscope is required; a bad floor names its field
    let three = json!({"format": FEATURE_SET_FORMAT, "version": 1, "rate_hz": 100.0, "extractors": [
        {"kind": "VibrationPerSpeed", "channels": ["imu.ax", "imu.ay", "imu.az"]}
    ]});
    let e = FeatureSetDesc::from_value(&three).unwrap_err().to_string();
    assert!(e.contains("extractors[0].channels"), "{e}");
    let floor = json!({"format": FEATURE_SET_FORMAT, "version": 1, "rate_hz": 100.0, "extractors": [
        {"kind": "VibrationPerSpeed", "channels": imu, "floor_mps": 0.0}
    ]});
    let e = FeatureSetDesc::from_value(&floor).unwrap_err().to_string();
    assert!(e.contains("extractors[0].floor_mps"), "{e}");
}
