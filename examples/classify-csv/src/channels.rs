//! A feature-set model (BorealTC's, the quadruped's, any `FeatureSet` of the core's
//! blocks) over a recording of named channels: the sensor CSVs `NAME=FILE.csv` (or a
//! servo recording CSV, as the sensors `goal` and `actual`), the feature set read from
//! the model file and resolved against the recording's channels as Python resolves it,
//! every window by the window rule (`hexfeat_core::feature_set_windows`, the windows in
//! parallel), one prediction per window. What Python gives for the same recording and
//! model: `model.predict(fs.transform(cut_windows(rec, window_s, hop_s))[0])`, or with a
//! novelty score `model.predict_or_unknown(...)`.

use std::io::Write;
use std::path::Path;

use hexfeat_core::features::resample::span;
use hexfeat_core::io::{read_sensor_csv, servo_csv_sensors, ChannelRecording};
use hexfeat_core::{
    feature_set_windows, Classifier, Error, FeatureSetDesc, PhaseErrors, SavedModel, WindowRule,
};

/// Seconds from the model's metadata `key` (written by `export_shipped_model` and
/// `MultiChannelStreamingClassifier`'s models), if there.
fn metadata_seconds(model: &SavedModel, key: &str) -> Result<Option<f64>, String> {
    let Some(text) = model.metadata.get(key) else {
        return Ok(None);
    };
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(Some(v)),
        _ => Err(format!(
            "model metadata {key:?}: expected a positive number of seconds, got {text:?}"
        )),
    }
}

/// The recording the arguments name: `NAME=FILE.csv` per sensor, or one servo
/// recording CSV.
fn recording(logs: &[String]) -> Result<ChannelRecording, String> {
    if logs.is_empty() || logs.iter().any(|l| l == "-") {
        return Err(
            "a feature-set model reads files: give one NAME=FILE.csv per sensor (e.g. imu=imu_02.csv pro=pro_02.csv) or one servo recording CSV; stdin is for servo models"
                .into(),
        );
    }
    if let [one] = logs {
        if !one.contains('=') {
            return servo_csv_sensors(Path::new(one)).map_err(|e| e.to_string());
        }
    }
    let mut sensors = Vec::new();
    for arg in logs {
        let Some((name, path)) = arg
            .split_once('=')
            .filter(|(n, p)| !n.is_empty() && !p.is_empty())
        else {
            return Err(format!(
                "{arg:?}: expected NAME=FILE.csv (one per sensor, e.g. imu=imu_02.csv)"
            ));
        };
        sensors.push(read_sensor_csv(Path::new(path), name, "time").map_err(|e| e.to_string())?);
    }
    ChannelRecording::new(sensors).map_err(|e| e.to_string())
}

/// Classify every window with `predictor` (the model's classifier, or a per-gait
/// model's for the recording's gait); one line per window on `out`. Returns the
/// number of windows.
pub fn run(
    model: &SavedModel,
    predictor: &dyn Classifier,
    logs: &[String],
    out: &mut impl Write,
) -> Result<usize, String> {
    let desc = model
        .feature_set
        .as_ref()
        .map(FeatureSetDesc::from_value)
        .transpose()
        .map_err(|e| e.to_string())?
        .ok_or("the model carries no feature set")?;
    let rec = recording(logs)?;
    let channels = rec.channels();
    let names = desc.feature_names(&channels).map_err(|e| e.to_string())?;
    if let Some(i) = (0..names.len().max(model.feature_names.len()))
        .find(|&i| names.get(i) != model.feature_names.get(i))
    {
        let show = |v: Option<&String>| v.map_or("nothing".to_string(), |s| format!("{s:?}"));
        return Err(format!(
            "feature names: on this recording's channels {channels:?} the model's feature set gives {} features, the model has {}; feature {i} is {} but the model has {}",
            names.len(),
            model.feature_names.len(),
            show(names.get(i)),
            show(model.feature_names.get(i))
        ));
    }
    let spec = desc.spec(&channels).map_err(|e| e.to_string())?;
    let window_s = match metadata_seconds(model, "window_s")? {
        Some(w) => w,
        None => desc.servo_window_s().ok_or(
            "window_s: the model's metadata has no \"window_s\" and its feature set no ServoError block, so the window length is unknown",
        )?,
    };
    let hop_s = metadata_seconds(model, "hop_s")?.unwrap_or(window_s);
    let samples = rec.samples();
    let rule = WindowRule::new(window_s, hop_s, spec.rate_hz()).map_err(|e| e.to_string())?;
    let (first, last) = span(&samples).map_err(|e| e.to_string())?;
    let count = match rule.count(first, last) {
        Ok(n) => n,
        Err(Error::NoWindow { .. }) => return Ok(0),
        Err(e) => return Err(e.to_string()),
    };
    let rows = feature_set_windows(&spec, &samples, window_s, hop_s, PhaseErrors::Skip)
        .map_err(|e| e.to_string())?;
    let classes = predictor.classes();
    let predicted = if rows.starts.is_empty() {
        Vec::new()
    } else {
        predictor
            .predict_indices(&rows.features)
            .map_err(|e| e.to_string())?
    };
    let unknown: Vec<bool> = match &model.extras.novelty {
        Some(nov) if !rows.starts.is_empty() => nov
            .score(&rows.features)
            .map_err(|e| e.to_string())?
            .into_iter()
            .map(|s| nov.is_unknown(s))
            .collect(),
        _ => vec![false; rows.starts.len()],
    };
    let mut kept = 0;
    for m in 0..count {
        let t_start = first + m as f64 * hop_s;
        let t_end = t_start + window_s;
        let line = if rows.starts.get(kept) == Some(&t_start) {
            let label = if unknown[kept] {
                "unknown".to_string()
            } else {
                classes[predicted[kept]].to_string()
            };
            kept += 1;
            format!("{t_start:.3} {t_end:.3} {label}")
        } else {
            format!("{t_start:.3} {t_end:.3} skipped phase: no gait phase in the window")
        };
        writeln!(out, "{line}").map_err(|e| format!("stdout: {e}"))?;
    }
    Ok(count)
}
