//! The checks every model constructor and predictor shares: class labels as
//! scikit-learn's `classes_`, finite fields, the optional scaler, and the width and
//! row count of a feature matrix. Each error names the field or argument.

use crate::error::{check_finite, Error, Result};
use crate::model::classifier::{Label, Scaler};

/// Check model field `field` for non-finite values (a model error).
pub(crate) fn finite_field(field: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Error::model(
            field,
            format!(
                "non-finite value {} at index {i}: a model must be finite",
                values[i]
            ),
        )),
    }
}

/// Check a class list as `classes_` is: two or more, sorted, distinct, one kind.
pub(crate) fn check_classes(classes: &[Label]) -> Result<()> {
    let c = classes.len();
    if c < 2 {
        return Err(Error::model(
            "classes",
            format!("at least two classes are needed, got {c}"),
        ));
    }
    let ints = classes
        .iter()
        .filter(|l| matches!(l, Label::Int(_)))
        .count();
    if ints != 0 && ints != c {
        return Err(Error::model(
            "classes",
            format!(
                "labels must be all integers or all strings, got {ints} integers and {} strings",
                c - ints
            ),
        ));
    }
    if classes.windows(2).any(|w| w[0] >= w[1]) {
        return Err(Error::model(
            "classes",
            "classes must be sorted and distinct, as classes_ is",
        ));
    }
    Ok(())
}

/// Check that `intercept` has one value per class pair (`n_pairs` for `c` classes).
pub(crate) fn check_intercept(intercept: &[f64], n_pairs: usize, c: usize) -> Result<()> {
    if intercept.len() != n_pairs {
        return Err(Error::model(
            "intercept",
            format!(
                "expected {n_pairs} values for {c} classes, got {}",
                intercept.len()
            ),
        ));
    }
    Ok(())
}

/// Check an optional scaler of `n_features` means and positive normal scales.
pub(crate) fn check_scaler(scaler: Option<&Scaler>, n_features: usize) -> Result<()> {
    if let Some(s) = scaler {
        if s.mean.len() != n_features || s.scale.len() != n_features {
            return Err(Error::model(
                "scaler",
                format!(
                    "expected {n_features} means and scales, got {} and {}",
                    s.mean.len(),
                    s.scale.len()
                ),
            ));
        }
        finite_field("scaler.mean", &s.mean)?;
        finite_field("scaler.scale", &s.scale)?;
        // A subnormal scale folds into weights of ~1e308 and more: refused, as
        // StandardScaler never makes one (it replaces near-zero scales by 1).
        if let Some(i) = s.scale.iter().position(|&v| !(v > 0.0 && v.is_normal())) {
            return Err(Error::model(
                "scaler.scale",
                format!(
                    "scales must be positive normal numbers, got {:e} at feature {i}",
                    s.scale[i]
                ),
            ));
        }
    }
    Ok(())
}

/// Check that rows of `got` features fit a model of `n_features`.
pub(crate) fn check_width(n_features: usize, got: usize) -> Result<()> {
    if got != n_features {
        return Err(Error::model(
            "X",
            format!("the model expects {n_features} features per row, got {got}"),
        ));
    }
    Ok(())
}

/// The number of rows of row-major `x` of `n_features` columns: a `Model` error naming
/// `X` unless its values make whole rows (the one statement of the rule).
pub(crate) fn whole_rows(x: &[f64], n_features: usize) -> Result<usize> {
    if n_features == 0 || !x.len().is_multiple_of(n_features) {
        return Err(Error::model(
            "X",
            format!(
                "the model expects {n_features} features per row; {} values do not make whole rows",
                x.len()
            ),
        ));
    }
    Ok(x.len() / n_features)
}

/// The number of rows of row-major `x` of `n_features` columns ([`whole_rows`]), checked
/// finite.
pub(crate) fn check_rows(x: &[f64], n_features: usize) -> Result<usize> {
    let rows = whole_rows(x, n_features)?;
    check_finite("X", x)?;
    Ok(rows)
}
