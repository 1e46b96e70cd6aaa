//! Binding of the gradient-boosted trees predictor (`hexfeat.GradientBoostedTrees`
//! wraps it).

use hexfeat_core::{AnyModel, GradientBoosting, SavedModel, Tree, TreeArrays};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::args::{release_gil, slice};
use crate::errors::{shape_error, BindResult};
use crate::model_common::{labels_from_py, matrix, model_pymethods};

/// A `HistGradientBoostingClassifier` with its scaler and feature description (private;
/// `hexfeat.GradientBoostedTrees` wraps it).
#[pyclass(frozen, name = "GradientBoostedTrees", module = "hexfeat._native")]
pub struct PyGradientBoostedTrees {
    saved: SavedModel,
    pub(crate) gb: GradientBoosting,
}

impl PyGradientBoostedTrees {
    /// A `(n, cols)` matrix of `f` (a core method over row-major `X`) of `X`, the GIL
    /// released by the trees' work.
    fn per_row<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
        cols: usize,
        f: fn(&GradientBoosting, &[f64]) -> hexfeat_core::Result<Vec<f64>>,
    ) -> BindResult<Bound<'py, PyArray2<f64>>> {
        let (rows, xs) = self.rows(&x)?;
        let gb = &self.gb;
        let out = release_gil(py, rows.saturating_mul(gb.n_trees()), || f(gb, xs))?;
        matrix(py, "X", rows, cols, out)
    }
}

/// The node arrays of every tree, concatenated, cut into trees of `n_nodes` nodes.
struct Nodes<'a> {
    feature: &'a [u32],
    threshold: &'a [f64],
    missing_left: &'a [u8],
    left: &'a [u32],
    right: &'a [u32],
    value: &'a [f64],
    is_leaf: &'a [u8],
}

fn trees(nodes: &Nodes<'_>, n_nodes: &[usize], n_features: usize) -> BindResult<Vec<Tree>> {
    let total: usize = n_nodes.iter().sum();
    for (name, len) in [
        ("feature", nodes.feature.len()),
        ("threshold", nodes.threshold.len()),
        ("missing_left", nodes.missing_left.len()),
        ("left", nodes.left.len()),
        ("right", nodes.right.len()),
        ("value", nodes.value.len()),
        ("is_leaf", nodes.is_leaf.len()),
    ] {
        if len != total {
            return Err(shape_error(
                name,
                format!("{len} values, expected {total} (the sum of n_nodes)"),
            ));
        }
    }
    let mut out = Vec::with_capacity(n_nodes.len());
    let mut a = 0;
    for (i, &n) in n_nodes.iter().enumerate() {
        let r = a..a + n;
        a += n;
        let arrays = TreeArrays {
            feature: nodes.feature[r.clone()].to_vec(),
            threshold: nodes.threshold[r.clone()].to_vec(),
            missing_left: nodes.missing_left[r.clone()]
                .iter()
                .map(|&b| b != 0)
                .collect(),
            left: nodes.left[r.clone()].to_vec(),
            right: nodes.right[r.clone()].to_vec(),
            value: nodes.value[r.clone()].to_vec(),
            is_leaf: nodes.is_leaf[r].iter().map(|&b| b != 0).collect(),
        };
        out.push(Tree::new(arrays, n_features, &format!("trees[{i}]"))?);
    }
    Ok(out)
}

model_pymethods! {
    PyGradientBoostedTrees {
        description: saved,
        model: gb,
        saved: AnyModel::Boosting => BOOSTING_FORMAT,
        row_cost: n_trees,
        new(
            classes: &Bound<'_, PyAny>,
            n_features: usize,
            baseline: PyReadonlyArray1<'_, f64>,
            n_nodes: Vec<usize>,
            feature: PyReadonlyArray1<'_, u32>,
            threshold: PyReadonlyArray1<'_, f64>,
            missing_left: PyReadonlyArray1<'_, u8>,
            left: PyReadonlyArray1<'_, u32>,
            right: PyReadonlyArray1<'_, u32>,
            value: PyReadonlyArray1<'_, f64>,
            is_leaf: PyReadonlyArray1<'_, u8>,
        ) |scaler| {
            let classes = labels_from_py(classes)?;
            let nodes = Nodes {
                feature: slice("feature", &feature)?,
                threshold: slice("threshold", &threshold)?,
                missing_left: slice("missing_left", &missing_left)?,
                left: slice("left", &left)?,
                right: slice("right", &right)?,
                value: slice("value", &value)?,
                is_leaf: slice("is_leaf", &is_leaf)?,
            };
            GradientBoosting::new(
                classes,
                n_features,
                slice("baseline", &baseline)?.to_vec(),
                trees(&nodes, &n_nodes, n_features)?,
                scaler,
            )
            .map(AnyModel::Boosting)
        },
    }

    #[getter]
    fn baseline<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.gb.baseline().to_vec().into_pyarray(py)
    }

    /// Boosting iterations (`n_iter_`).
    #[getter]
    fn n_iter(&self) -> usize {
        self.gb.n_iter()
    }

    /// Trees per iteration: 1 for two classes, else one per class.
    #[getter]
    fn n_trees_per_iteration(&self) -> usize {
        self.gb.n_decisions()
    }

    /// Nodes of each tree, iteration-major.
    #[getter]
    fn n_nodes(&self) -> Vec<usize> {
        self.gb.trees().iter().map(Tree::n_nodes).collect()
    }

    /// Raw values `(n, K)` of `X` (K = 1 for two classes, else one per class).
    fn decision_function<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
    ) -> BindResult<Bound<'py, PyArray2<f64>>> {
        self.per_row(py, x, self.gb.n_decisions(), GradientBoosting::decision_function)
    }

    /// Class probabilities `(n, n_classes)` of `X`.
    fn predict_proba<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
    ) -> BindResult<Bound<'py, PyArray2<f64>>> {
        self.per_row(py, x, self.gb.classes().len(), GradientBoosting::predict_proba)
    }
}
