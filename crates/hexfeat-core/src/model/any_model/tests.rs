//! The model files of every format: exact round trips, hostile files, per-gait routing.

use super::*;
use crate::model::classifier::Scaler;
use crate::model::extras::ModelExtras;
use crate::model::kernel_svm::Kernel;
use crate::model::payloads::PerGaitPayload;

/// `model` described by `names` (no config, no feature set, no metadata).
fn saved(model: AnyModel, names: &[&str]) -> SavedModel {
    let names = names.iter().map(|n| (*n).to_string()).collect();
    SavedModel::new(model, None, names, None, BTreeMap::new()).unwrap()
}

fn kernel() -> SavedModel {
    let svm = KernelOvoSvm::new(
        vec![Label::Int(1), Label::Int(2), Label::Int(5)],
        2,
        Kernel::Rbf { gamma: 0.3 },
        vec![0.1, 1.0 / 3.0, -2.5e-300, 7.0, 1e300, -0.0, 0.5, 0.25],
        vec![1, 2, 1],
        vec![0.5, -0.25, 1.5, 2.0, 0.1, 0.2, -0.3, 0.4],
        vec![0.5, -1.25, std::f64::consts::PI],
        Some(Scaler {
            mean: vec![1.0, 2.0],
            scale: vec![0.5, 3.0],
        }),
    )
    .unwrap();
    let fs = serde_json::json!({"format": "hexfeat.featureset", "names": ["a", "b"]});
    SavedModel {
        feature_set: Some(fs),
        ..saved(AnyModel::Kernel(svm), &["a", "b"])
    }
}

fn bayes() -> SavedModel {
    let nb = GaussianNaiveBayes::new(
        vec![Label::Str("x".into()), Label::Str("y".into())],
        2,
        vec![0.1, 0.2, 1e-300, 3.0],
        vec![1.0 / 7.0, 2.0, 3.0, 4.0],
        vec![0.3, 0.7],
        None,
    )
    .unwrap();
    SavedModel {
        metadata: BTreeMap::from([("k".to_string(), "v".to_string())]),
        ..saved(AnyModel::NaiveBayes(nb), &["f0", "f1"])
    }
}

fn boosting() -> SavedModel {
    use crate::model::boosting::{Tree, TreeArrays};
    let tree = |v: f64| {
        Tree::new(
            TreeArrays {
                feature: vec![1, 0, 0],
                threshold: vec![f64::INFINITY, 0.0, 0.0],
                missing_left: vec![false, false, false],
                left: vec![1, 0, 0],
                right: vec![2, 0, 0],
                value: vec![0.0, v, -v / 3.0],
                is_leaf: vec![false, true, true],
            },
            2,
            "t",
        )
        .unwrap()
    };
    let gb = GradientBoosting::new(
        vec![Label::Int(0), Label::Int(1), Label::Int(2)],
        2,
        vec![0.1, -0.2, 1.0 / 3.0],
        vec![
            tree(0.1),
            tree(0.2),
            tree(-0.7),
            tree(1e-300),
            tree(0.5),
            tree(2.0),
        ],
        None,
    )
    .unwrap();
    saved(AnyModel::Boosting(gb), &["a", "b"])
}

#[test]
fn boosting_files_carry_infinite_thresholds() {
    let m = boosting();
    let text = m.to_json().unwrap();
    assert!(text.contains("\"inf\""), "{text}");
    let back = SavedModel::from_json(&text, "mem").unwrap();
    assert_eq!(back, m);
    let x = [0.0, f64::NAN, 1.0, 5.0];
    assert_eq!(back.predict_proba(&x).unwrap(), m.model.scores(&x).unwrap());
    let bad = text.replacen("\"inf\"", "\"huge\"", 1);
    let e = SavedModel::from_json(&bad, "f").unwrap_err();
    assert!(e.to_string().contains("threshold"), "{e}");
}

/// A two-class linear SVM over one feature `x`, in a v1 model file.
fn linear_file() -> ModelFile {
    let lin = LinearOvoSvm::new(
        vec![Label::Int(0), Label::Int(1)],
        1,
        vec![0.5],
        vec![0.1],
        None,
    )
    .unwrap();
    ModelFile::new(lin, None, vec!["x".into()], BTreeMap::new()).unwrap()
}

#[test]
fn every_format_round_trips_exactly() {
    for m in [kernel(), bayes(), boosting()] {
        let text = m.to_json().unwrap();
        assert_eq!(SavedModel::from_json(&text, "mem").unwrap(), m);
    }
    let text = linear_file().to_json().unwrap();
    assert!(
        !text.contains("feature_set"),
        "v1 files are written as before"
    );
    let any = SavedModel::from_json(&text, "mem").unwrap();
    assert_eq!(any.to_json().unwrap(), text);
    assert!(matches!(any.model, AnyModel::Linear(_)));
}

#[test]
fn predictor_payloads_keep_their_key_order_and_name_unknown_fields() {
    use crate::model::model_file::write_document;
    let lin = linear_file();
    let files = [
        (lin.to_json().unwrap(), FORMAT, "pairs"),
        (kernel().to_json().unwrap(), KERNEL_FORMAT, "kernel"),
        (bayes().to_json().unwrap(), NAIVE_BAYES_FORMAT, "theta"),
        (boosting().to_json().unwrap(), BOOSTING_FORMAT, "baseline"),
    ];
    for (text, format, own) in files {
        // the common fields, the predictor's own, then the extras and metadata
        let at = |key: &str| text.find(&format!("\"{key}\":")).unwrap_or(usize::MAX);
        let order = [
            "classes",
            "config",
            "feature_names",
            "scaler",
            own,
            "metadata",
        ];
        assert!(
            order.windows(2).all(|w| at(w[0]) < at(w[1])),
            "{format}: {text}"
        );
        let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
        doc["model"]["bogus"] = serde_json::json!(1);
        let bad = write_document(format, &doc["model"]).unwrap();
        let e = SavedModel::from_json(&bad, "f").unwrap_err().to_string();
        assert!(
            e.contains("unknown field `bogus`, expected one of"),
            "{format}: {e}"
        );
        assert!(e.contains(&format!("`{own}`")), "{format}: {e}");
    }
}

#[test]
fn edited_and_inconsistent_files_are_errors() {
    let text = kernel().to_json().unwrap();
    let e = SavedModel::from_json(&text.replacen("0.3", "0.4", 1), "f").unwrap_err();
    assert!(e.to_string().contains("checksum"), "{e}");
    let e = SavedModel::from_json(&text[..text.len() - 10], "f").unwrap_err();
    assert!(e.to_string().contains("truncated"), "{e}");
    let e = ModelFile::from_json(&text, "f").unwrap_err();
    assert!(e.to_string().contains("load_model"), "{e}");
    let other = text.replacen(KERNEL_FORMAT, "hexfeat-forest", 1);
    let e = SavedModel::from_json(&other, "f").unwrap_err();
    assert!(e.to_string().contains("\"hexfeat-forest\""), "{e}");
    let e = SavedModel::new(
        bayes().model,
        None,
        vec!["f0".into()],
        None,
        BTreeMap::new(),
    )
    .unwrap_err();
    assert!(e.to_string().starts_with("feature_names"), "{e}");
    let e = SavedModel::new(
        bayes().model,
        None,
        vec!["f0".into(), "f1".into()],
        Some(serde_json::json!([1])),
        BTreeMap::new(),
    )
    .unwrap_err();
    assert!(e.to_string().starts_with("feature_set"), "{e}");
}

#[test]
fn extras_round_trip_and_hostile_extras_name_the_field() {
    let cal = r#"{"method": "logistic", "coef": [[1.5, -0.5, 0.0], [0.25, 2.0, 0.0], [0.0, 1.0, 0.5]], "intercept": [0.1, 0.2, 0.3]}"#;
    let nov = r#"{"method": "loglik", "mean": [1.0, 2.0], "scale": [0.5, 3.0], "theta": [[0.0, 1.0], [1.0, 0.0]], "var": [[1.0, 2.0], [0.5, 1.0]], "class_prior": [0.4, 0.6], "threshold": 3.25}"#;
    let m = kernel();
    let extras = ModelExtras::from_json(Some(cal), Some(nov), &m.model).unwrap();
    let m = m.with_extras(extras).unwrap();
    let text = m.to_json().unwrap();
    let back = SavedModel::from_json(&text, "mem").unwrap();
    assert_eq!(back, m);
    let x = [0.5, 1.5, -1.0, 2.0];
    let p = back.predict_proba(&x).unwrap();
    assert!(p
        .chunks(3)
        .all(|r| (r.iter().sum::<f64>() - 1.0).abs() < 1e-15));
    assert_eq!(back.novelty_score(&x).unwrap().len(), 2);
    // a calibration of the wrong width, a negative variance: errors naming the field
    let wide = cal.replace("[1.5, -0.5, 0.0]", "[1.5, -0.5, 0.0, 1.0]");
    let e = ModelExtras::from_json(Some(&wide), None, &m.model).unwrap_err();
    assert!(e.to_string().starts_with("calibration.coef"), "{e}");
    let neg = nov.replace("[0.5, 1.0]", "[0.5, -1.0]");
    let e = ModelExtras::from_json(None, Some(&neg), &m.model).unwrap_err();
    assert!(e.to_string().starts_with("novelty.var"), "{e}");
    // no calibration: an SVM has no probabilities; naive Bayes has its own
    assert!(kernel().predict_proba(&x).is_err());
    assert_eq!(
        bayes().predict_proba(&x).unwrap(),
        bayes().model.scores(&x).unwrap()
    );
}

#[test]
fn temperature_calibration_round_trips_and_needs_probabilities() {
    let cal = r#"{"method": "temperature", "temperature": 2.5}"#;
    let m = bayes();
    let extras = ModelExtras::from_json(Some(cal), None, &m.model).unwrap();
    let m = m.with_extras(extras).unwrap();
    let text = m.to_json().unwrap();
    assert!(text.contains(r#""method": "temperature""#), "{text}");
    let back = SavedModel::from_json(&text, "mem").unwrap();
    assert_eq!(back, m);
    let x = [0.0, 0.0, 5.0, 5.0, 1.0, -2.0];
    let q = bayes().predict_proba(&x).unwrap();
    let p = back.predict_proba(&x).unwrap();
    // by hand: softmax(log q / T) of two classes is q^(1/T) / sum q^(1/T)
    for (qr, pr) in q.chunks(2).zip(p.chunks(2)) {
        let w: Vec<f64> = qr.iter().map(|v| v.max(1e-300).powf(1.0 / 2.5)).collect();
        let s = w[0] + w[1];
        for (a, b) in pr.iter().zip(&w) {
            assert!((a - b / s).abs() < 1e-12, "{pr:?} {qr:?}");
        }
    }
    // an SVM's scores are decisions: a temperature of its "probabilities" is refused
    let e = ModelExtras::from_json(Some(cal), None, &kernel().model).unwrap_err();
    assert!(e.to_string().starts_with("calibration.method"), "{e}");
    let cold = cal.replace("2.5", "-1.0");
    let e = ModelExtras::from_json(Some(&cold), None, &bayes().model).unwrap_err();
    assert!(e.to_string().starts_with("calibration.temperature"), "{e}");
}

#[test]
fn top_label_calibration_takes_the_files_novelty_score() {
    let cal = r#"{"method": "top_label", "coef": [1.5, -0.25], "intercept": 0.5}"#;
    let nov = r#"{"method": "loglik", "mean": [0.0, 0.0], "scale": [1.0, 2.0], "theta": [[0.0, 1.0], [1.0, 0.0]], "var": [[1.0, 2.0], [0.5, 1.0]], "class_prior": [0.4, 0.6], "threshold": 3.25}"#;
    // without the novelty score the map is refused, naming the field
    let e = ModelExtras::from_json(Some(cal), None, &bayes().model).unwrap_err();
    assert!(e.to_string().starts_with("calibration.coef"), "{e}");
    let e = ModelExtras::from_json(Some(cal), Some(nov), &kernel().model).unwrap_err();
    assert!(e.to_string().starts_with("calibration.method"), "{e}");
    let extras = ModelExtras::from_json(Some(cal), Some(nov), &bayes().model).unwrap();
    let m = bayes().with_extras(extras).unwrap();
    let back = SavedModel::from_json(&m.to_json().unwrap(), "mem").unwrap();
    assert_eq!(back, m);
    let x = [0.0, 0.0, 5.0, 5.0, 1.0, -2.0];
    let q = bayes().predict_proba(&x).unwrap();
    let s = back.novelty_score(&x).unwrap();
    let p = back.predict_proba(&x).unwrap();
    for ((qr, pr), s) in q.chunks(2).zip(p.chunks(2)).zip(&s) {
        let top = usize::from(qr[1] > qr[0]);
        let gap = (qr[top].max(1e-300).ln() - qr[1 - top].max(1e-300).ln()).min(700.0);
        let z = 1.5 * (1.0 + gap).ln() + 0.5 - 0.25 * s.signum() * (1.0 + s.abs()).ln();
        let c = (1.0 / (1.0 + (-z).exp())).clamp(0.5 + 1e-9, 1.0);
        assert!((pr[top] - c).abs() < 1e-14 && (pr[1 - top] - (1.0 - c)).abs() < 1e-14);
    }
    // the one-call path computes the novelty score once, to the same numbers
    let (p1, s1) = crate::model::extras::proba_and_novelty(&back.model, &back.extras, &x).unwrap();
    assert_eq!((p1, s1), (p, Some(s)));
}

#[test]
fn any_model_predicts_through_the_trait() {
    let m = bayes().model;
    let x = [0.0, 0.0, 5.0, 5.0];
    let AnyModel::NaiveBayes(nb) = &m else {
        unreachable!()
    };
    assert_eq!(
        Classifier::predict_indices(&m, &x).unwrap(),
        nb.predict_indices(&x).unwrap()
    );
    assert_eq!(m.scores(&x).unwrap(), nb.predict_proba(&x).unwrap());
    assert_eq!(m.n_scores(), 2);
}

/// Naive Bayes of two features `f0, f1` over `classes`.
fn bayes_of(classes: [&str; 2], shift: f64) -> SavedModel {
    let nb = GaussianNaiveBayes::new(
        classes.iter().map(|c| Label::Str((*c).into())).collect(),
        2,
        vec![shift, 0.0, shift + 2.0, 1.0],
        vec![1.0, 2.0, 0.5, 1.0],
        vec![0.4, 0.6],
        None,
    )
    .unwrap();
    saved(AnyModel::NaiveBayes(nb), &["f0", "f1"])
}

/// Gait 0: naive Bayes of x|y, gait 2.5: of y|z, gait 1: always "x"; the gait code in
/// the middle column.
fn per_gait() -> SavedModel {
    SavedModel::per_gait(
        1,
        vec![
            (0.0, Route::Model(bayes_of(["x", "y"], 0.0))),
            (2.5, Route::Model(bayes_of(["y", "z"], -1.0))),
            (1.0, Route::Constant(Label::Str("x".into()))),
        ],
        None,
        None,
        vec!["f0".into(), "f1".into()],
        None,
        BTreeMap::new(),
    )
    .unwrap()
}

#[test]
fn a_per_gait_file_round_trips_and_routes_rows_by_gait() {
    let m = per_gait();
    let text = m.to_json().unwrap();
    let back = SavedModel::from_json(&text, "mem").unwrap();
    assert_eq!(back, m);
    assert_eq!(back.to_json().unwrap(), text);
    let names: Vec<String> = back
        .model
        .classes()
        .iter()
        .map(ToString::to_string)
        .collect();
    assert_eq!(names, ["x", "y", "z"]);
    assert_eq!(back.model.n_features(), 3);
    // rows (f0, gait, f1); each row as its gait's model predicts it without the column
    let rows = [
        [0.1, 0.0, 2.0],
        [3.0, 2.5, -1.0],
        [9.0, 1.0, 9.0],
        [1.5, 0.0, 0.5],
    ];
    let x: Vec<f64> = rows.concat();
    let got = back.model.predict_indices(&x).unwrap();
    let (g0, g25) = (bayes_of(["x", "y"], 0.0), bayes_of(["y", "z"], -1.0));
    for (r, row) in rows.iter().enumerate() {
        let features = [row[0], row[2]];
        let want = match row[1] {
            0.0 => g0.model.predict_indices(&features).unwrap()[0],
            2.5 => g25.model.predict_indices(&features).unwrap()[0] + 1,
            _ => 0,
        };
        assert_eq!(got[r], want, "row {r}");
    }
    // probabilities: each gait's model's, 0 for a class it never saw
    let p = back.predict_proba(&x).unwrap();
    let p0 = g0.predict_proba(&[rows[0][0], rows[0][2]]).unwrap();
    assert_eq!(&p[0..3], &[p0[0], p0[1], 0.0]);
    assert_eq!(&p[6..9], &[1.0, 0.0, 0.0]);
    // an unknown gait code names the row and the gait column
    let e = back.model.predict_indices(&[0.0, 7.0, 0.0]).unwrap_err();
    assert!(e.to_string().starts_with("X[0, 1]: gait code 7 "), "{e}");
    // no calibration or novelty of its own
    let cal = ModelExtras::from_json(None, None, &back.model).unwrap();
    assert!(back.clone().with_extras(cal).is_ok());
}

/// The per-gait file `text` with `edit` applied to its payload, its checksum
/// recomputed as the reader computes it (so the edit, not the checksum, is what the
/// reader sees) when the payload still parses.
fn edited(text: &str, edit: impl FnOnce(&mut serde_json::Value)) -> String {
    use crate::model::model_file::write_document;
    let mut doc: serde_json::Value = serde_json::from_str(text).unwrap();
    edit(&mut doc["model"]);
    match serde_json::from_value::<PerGaitPayload>(doc["model"].clone()) {
        Ok(p) => write_document(PER_GAIT_FORMAT, &p).unwrap(),
        Err(_) => write_document(PER_GAIT_FORMAT, &doc["model"]).unwrap(),
    }
}

/// An edit of a payload.
type Edit<'a> = dyn FnOnce(&mut serde_json::Value) + 'a;

#[test]
fn hostile_per_gait_files_are_errors_naming_the_field() {
    use serde_json::json;
    let text = per_gait().to_json().unwrap();
    let inner_nb = bayes_of(["x", "y"], 0.0).to_json().unwrap();
    let other_width = {
        let nb = GaussianNaiveBayes::new(
            vec![Label::Str("x".into()), Label::Str("y".into())],
            1,
            vec![0.0, 1.0],
            vec![1.0, 1.0],
            vec![0.5, 0.5],
            None,
        )
        .unwrap();
        saved(AnyModel::NaiveBayes(nb), &["f0"]).to_json().unwrap()
    };
    let renamed = inner_nb.replace("\"f1\"", "\"g1\"");
    let renamed = SavedModel::from_json(&renamed, "m")
        .map(|_| ())
        .unwrap_err();
    assert!(renamed.to_string().contains("checksum"), "{renamed}");
    let v = |t: &str| serde_json::from_str::<serde_json::Value>(t).unwrap();
    let cases: Vec<(Box<Edit<'_>>, &str)> = vec![
        (
            Box::new(|m| m["gaits"][1]["gait"] = json!(0.0)),
            "gaits[1].gait",
        ),
        (Box::new(|m| m["gait_column"] = json!(3)), "gait_column"),
        (
            Box::new(|m| m["gait_column"] = json!(-1)),
            "malformed: invalid value: integer `-1`",
        ),
        (Box::new(|m| m["gaits"] = json!([])), "gaits"),
        (
            Box::new(|m| m["gaits"][2]["model"] = v(&inner_nb)),
            "gaits[2]",
        ),
        (Box::new(|m| m["gaits"][0]["constant"] = json!(null)), "ok"),
        (
            Box::new(|m| m["gaits"][2]["constant"] = json!(null)),
            "gaits[2]",
        ),
        (
            Box::new(|m| m["gaits"][0]["model"] = json!({"format": "x"})),
            "gaits[0].model",
        ),
        (
            Box::new(|m| m["gaits"][0]["model"] = json!(7)),
            "gaits[0].model",
        ),
        (
            Box::new(|m| m["gaits"][0]["model"] = v(&other_width)),
            "gaits[0].model.feature_names",
        ),
        (
            Box::new(|m| m["gaits"][0]["model"]["checksum"] = json!("fnv1a64:0")),
            "gaits[0].model: checksum",
        ),
        (
            Box::new(|m| m["gaits"][2]["constant"] = json!(3)),
            "all integers or all strings",
        ),
        (Box::new(|m| m["classes"] = json!(["x", "y"])), "classes"),
        (Box::new(|m| m["gaits"][0]["extra"] = json!(1)), "extra"),
        (Box::new(|m| m["calibration"] = json!({})), "calibration"),
        (
            Box::new(|m| m["feature_names"] = json!(["f0"])),
            "feature_names",
        ),
    ];
    for (edit, needle) in cases {
        let bad = edited(&text, edit);
        match SavedModel::from_json(&bad, "f") {
            Ok(_) => assert_eq!(needle, "ok", "{bad}"),
            Err(e) => {
                let msg = e.to_string();
                assert!(msg.starts_with("model file f: "), "{msg}");
                assert!(msg.contains(needle), "{needle}: {msg}");
            }
        }
    }
    // a per-gait model inside a per-gait model
    let nested = edited(&text, |m| m["gaits"][0]["model"] = v(&text));
    let e = SavedModel::from_json(&nested, "f").unwrap_err();
    assert!(
        e.to_string()
            .contains("gaits[0].model: a per-gait model cannot hold"),
        "{e}"
    );
    // deep nesting and non-finite literals: errors, no overflow of the stack
    let deep = text.replacen(
        "\"gaits\": [",
        &format!("\"gaits\": {}", "[".repeat(100_000)),
        1,
    );
    assert!(SavedModel::from_json(&deep, "f").is_err());
    for lit in ["NaN", "1e400", "Infinity"] {
        let bad = text.replacen("\"gait\": 0.0", &format!("\"gait\": {lit}"), 1);
        assert_ne!(bad, text);
        assert!(SavedModel::from_json(&bad, "f").is_err());
    }
}
