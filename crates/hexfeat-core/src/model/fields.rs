//! Reading a model file's JSON objects field by field, so that an error names the
//! field (`calibration.coef: ...`, `novelty.mean: missing`), and the row-major
//! conversions of their matrices.

use crate::error::{Error, Result};
use crate::model::classifier::Label;

/// The fields of JSON object `v`, the object named `parent` in errors.
pub(crate) struct Fields {
    parent: &'static str,
    map: serde_json::Map<String, serde_json::Value>,
}

impl Fields {
    pub(crate) fn of(parent: &'static str, v: serde_json::Value) -> Result<Self> {
        match v {
            serde_json::Value::Object(map) => Ok(Fields { parent, map }),
            other => Err(Error::model(
                parent,
                format!("expected a JSON object, got {other}"),
            )),
        }
    }

    /// Field `name`, read as a `T`; an error names `parent.name`.
    pub(crate) fn take<T: serde::de::DeserializeOwned>(&mut self, name: &str) -> Result<T> {
        let field = format!("{}.{name}", self.parent);
        let v = self
            .map
            .remove(name)
            .ok_or_else(|| Error::model(&field, "missing"))?;
        serde_json::from_value(v).map_err(|e| Error::model(&field, e.to_string()))
    }

    /// No field left unread (an unknown field is an error naming it).
    pub(crate) fn done(self) -> Result<()> {
        match self.map.keys().next() {
            None => Ok(()),
            Some(k) => Err(Error::model(
                &format!("{}.{k}", self.parent),
                "unknown field",
            )),
        }
    }
}

/// Prefix `field` onto a model error's field ("calibration.coef: ...").
pub(crate) fn within(field: &'static str) -> impl Fn(Error) -> Error {
    move |e| match e {
        Error::Model { arg, reason } => Error::Model {
            arg: format!("{field}.{arg}"),
            reason,
        },
        other => other,
    }
}

pub(crate) fn joined(field: &str, rows: &[Vec<f64>], width: usize) -> Result<Vec<f64>> {
    if let Some(i) = rows.iter().position(|r| r.len() != width) {
        return Err(Error::model(
            field,
            format!("row {i} has {} values, expected {width}", rows[i].len()),
        ));
    }
    Ok(rows.concat())
}

pub(crate) fn split(flat: &[f64], width: usize) -> Vec<Vec<f64>> {
    flat.chunks_exact(width.max(1))
        .map(<[f64]>::to_vec)
        .collect()
}

/// A top-label map's `coef` and `intercept` all finite (errors naming
/// `calibration.coef` / `calibration.intercept`).
pub(crate) fn check_finite_map(coef: &[f64], intercept: f64) -> Result<()> {
    if let Some(i) = coef.iter().position(|v| !v.is_finite()) {
        return Err(Error::model(
            "calibration.coef",
            format!("value {i} is not finite: {}", coef[i]),
        ));
    }
    if !intercept.is_finite() {
        return Err(Error::model(
            "calibration.intercept",
            format!("must be a finite number, got {intercept}"),
        ));
    }
    Ok(())
}

/// A temperature finite and > 0 (an error naming `calibration.temperature`) and valid
/// classes.
pub(crate) fn check_temperature(classes: &[Label], temperature: f64) -> Result<()> {
    if !(temperature.is_finite() && temperature > 0.0) {
        return Err(Error::model(
            "calibration.temperature",
            format!("must be a finite number > 0, got {temperature}"),
        ));
    }
    crate::model::validate::check_classes(classes).map_err(within("calibration"))
}
