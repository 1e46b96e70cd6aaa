//! Gradient-boosted trees predicting as scikit-learn's `HistGradientBoostingClassifier`
//! (`loss="log_loss"`, numerical features).
//!
//! A model is `K` trees per iteration (`K = 1` for two classes, else one per class)
//! and a baseline `b` `(K,)`. A tree is scikit-learn's raw-threshold predictor (the
//! `nodes` array of `_predictors[i][k]`): a row goes left at an internal node when its
//! feature `x_f <= threshold`, right otherwise, and a missing value (NaN) goes the
//! node's missing side; the leaf it reaches gives its value (the learning rate is in
//! the leaf values). With `z` the row (z-scored first when a scaler is given):
//!
//! ```text
//! raw_k = b_k + tree_{0,k}(z) + tree_{1,k}(z) + ...      (summed in that order, as scikit-learn)
//! two classes:  p_1 = 1 / (1 + exp(-raw)),  p_0 = 1 - p_1;  class 1 iff raw > 0
//! C >= 3:       p_k = exp(raw_k - max raw) / sum_j exp(raw_j - max raw);  class argmax raw (first)
//! ```
//!
//! Rows may hold NaN (missing) and infinities, as scikit-learn's predictor takes them.

use rayon::prelude::*;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::error::{Error, Result};
use crate::model::classifier::{labels_at, z_score, Label, Scaler};
use crate::model::naive_bayes::first_max;
use crate::model::validate::{check_classes, check_scaler, check_width, finite_field};

/// Rows per parallel task of batch prediction.
const CHUNK_ROWS: usize = 256;

/// One node of a tree, as scikit-learn's `nodes` record (the fields prediction reads).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Node {
    threshold: f64,
    value: f64,
    feature: u32,
    left: u32,
    right: u32,
    is_leaf: bool,
    missing_left: bool,
}

/// One regression tree: node arrays of equal length, node 0 the root; the children of
/// an internal node come after it (as scikit-learn numbers them), so every walk ends.
#[derive(Debug, Clone, PartialEq)]
pub struct Tree {
    nodes: Vec<Node>,
}

/// The node arrays of a tree (scikit-learn's `nodes` fields), for building and files.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TreeArrays {
    pub feature: Vec<u32>,
    pub threshold: Vec<f64>,
    pub missing_left: Vec<bool>,
    pub left: Vec<u32>,
    pub right: Vec<u32>,
    pub value: Vec<f64>,
    pub is_leaf: Vec<bool>,
}

impl Tree {
    /// A checked tree of `arrays` over rows of `n_features`; errors name `field`
    /// (`trees[i]`) and the node.
    pub fn new(arrays: TreeArrays, n_features: usize, field: &str) -> Result<Self> {
        let a = arrays;
        let lens = [
            ("feature", a.feature.len()),
            ("threshold", a.threshold.len()),
            ("missing_left", a.missing_left.len()),
            ("left", a.left.len()),
            ("right", a.right.len()),
            ("value", a.value.len()),
            ("is_leaf", a.is_leaf.len()),
        ];
        // the node count most arrays agree on: the array that differs is named
        let count = |n: usize| lens.iter().filter(|(_, l)| *l == n).count();
        let n = lens
            .iter()
            .map(|(_, l)| *l)
            .max_by_key(|&l| count(l))
            .unwrap_or(0);
        if n == 0 {
            return Err(Error::model(field, "a tree needs at least one node"));
        }
        if let Some((name, len)) = lens.iter().find(|(_, l)| *l != n) {
            return Err(Error::model(
                &format!("{field}.{name}"),
                format!("{len} values, expected {n} (one per node)"),
            ));
        }
        if n > u32::MAX as usize {
            return Err(Error::model(field, format!("{n} nodes is too many")));
        }
        let mut nodes = Vec::with_capacity(n);
        for i in 0..n {
            let node = Node {
                threshold: a.threshold[i],
                value: a.value[i],
                feature: a.feature[i],
                left: a.left[i],
                right: a.right[i],
                is_leaf: a.is_leaf[i],
                missing_left: a.missing_left[i],
            };
            if node.is_leaf {
                if !node.value.is_finite() {
                    return Err(Error::model(
                        &format!("{field}.value"),
                        format!("leaf {i} has the non-finite value {}", node.value),
                    ));
                }
            } else {
                if node.feature as usize >= n_features {
                    return Err(Error::model(
                        &format!("{field}.feature"),
                        format!(
                            "node {i} splits feature {}, the model has {n_features}",
                            node.feature
                        ),
                    ));
                }
                if node.threshold.is_nan() {
                    return Err(Error::model(
                        &format!("{field}.threshold"),
                        format!("node {i} has a NaN threshold"),
                    ));
                }
                for (name, c) in [("left", node.left), ("right", node.right)] {
                    let c = c as usize;
                    if c <= i || c >= n {
                        return Err(Error::model(
                            &format!("{field}.{name}"),
                            format!(
                                "node {i}'s child is {c}: children come after their node and before {n}"
                            ),
                        ));
                    }
                }
            }
            nodes.push(node);
        }
        Ok(Tree { nodes })
    }

    /// The value of the leaf row `z` reaches.
    #[inline]
    fn value(&self, z: &[f64]) -> f64 {
        let mut node = &self.nodes[0];
        while !node.is_leaf {
            let v = z[node.feature as usize];
            let left = if v.is_nan() {
                node.missing_left
            } else {
                v <= node.threshold
            };
            node = &self.nodes[if left { node.left } else { node.right } as usize];
        }
        node.value
    }

    /// The node arrays.
    pub fn arrays(&self) -> TreeArrays {
        let mut a = TreeArrays::default();
        for n in &self.nodes {
            a.feature.push(n.feature);
            a.threshold.push(n.threshold);
            a.missing_left.push(n.missing_left);
            a.left.push(n.left);
            a.right.push(n.right);
            a.value.push(n.value);
            a.is_leaf.push(n.is_leaf);
        }
        a
    }

    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }
}

/// A tree in a model file: its node arrays; a threshold of plus or minus infinity
/// (scikit-learn's split of the missing values from the rest) is the string `"inf"`
/// or `"-inf"`, as JSON has no infinity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct TreePayload {
    feature: Vec<u32>,
    #[serde(
        serialize_with = "write_thresholds",
        deserialize_with = "read_thresholds"
    )]
    threshold: Vec<f64>,
    missing_left: Vec<bool>,
    left: Vec<u32>,
    right: Vec<u32>,
    value: Vec<f64>,
    is_leaf: Vec<bool>,
}

#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum Threshold {
    Number(f64),
    Text(String),
}

fn write_thresholds<S: Serializer>(v: &[f64], s: S) -> std::result::Result<S::Ok, S::Error> {
    let t: Vec<Threshold> = v
        .iter()
        .map(|&x| match x {
            f64::INFINITY => Threshold::Text("inf".into()),
            f64::NEG_INFINITY => Threshold::Text("-inf".into()),
            x => Threshold::Number(x),
        })
        .collect();
    t.serialize(s)
}

fn read_thresholds<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<Vec<f64>, D::Error> {
    let t: Vec<Threshold> = Vec::deserialize(d)?;
    t.into_iter()
        .map(|t| match t {
            Threshold::Number(x) => Ok(x),
            Threshold::Text(s) if s == "inf" => Ok(f64::INFINITY),
            Threshold::Text(s) if s == "-inf" => Ok(f64::NEG_INFINITY),
            Threshold::Text(s) => Err(serde::de::Error::custom(format!(
                "threshold: {s:?} is not a number, \"inf\" or \"-inf\""
            ))),
        })
        .collect()
}

impl TreePayload {
    pub(crate) fn of(t: &Tree) -> Self {
        let a = t.arrays();
        TreePayload {
            feature: a.feature,
            threshold: a.threshold,
            missing_left: a.missing_left,
            left: a.left,
            right: a.right,
            value: a.value,
            is_leaf: a.is_leaf,
        }
    }

    pub(crate) fn tree(self, n_features: usize, field: &str) -> Result<Tree> {
        Tree::new(
            TreeArrays {
                feature: self.feature,
                threshold: self.threshold,
                missing_left: self.missing_left,
                left: self.left,
                right: self.right,
                value: self.value,
                is_leaf: self.is_leaf,
            },
            n_features,
            field,
        )
    }
}

/// A fitted `HistGradientBoostingClassifier`, ready to predict.
#[derive(Debug, Clone, PartialEq)]
pub struct GradientBoosting {
    classes: Vec<Label>,
    n_features: usize,
    /// `(K,)`, `_baseline_prediction`.
    baseline: Vec<f64>,
    /// Iteration-major: tree `k` of iteration `i` is `trees[i * K + k]`.
    trees: Vec<Tree>,
    scaler: Option<Scaler>,
}

impl GradientBoosting {
    /// A validated model: `baseline` `(K,)` (`_baseline_prediction`), `trees`
    /// iteration-major (`_predictors` flattened: `n_iter * K` trees), `K = 1` for two
    /// classes, else `C`.
    pub fn new(
        classes: Vec<Label>,
        n_features: usize,
        baseline: Vec<f64>,
        trees: Vec<Tree>,
        scaler: Option<Scaler>,
    ) -> Result<Self> {
        check_classes(&classes)?;
        if n_features == 0 {
            return Err(Error::model(
                "n_features",
                "a model needs at least one feature",
            ));
        }
        let c = classes.len();
        let k = if c == 2 { 1 } else { c };
        if baseline.len() != k {
            return Err(Error::model(
                "baseline",
                format!(
                    "expected {k} values for {c} classes, got {}",
                    baseline.len()
                ),
            ));
        }
        finite_field("baseline", &baseline)?;
        if !trees.len().is_multiple_of(k) {
            return Err(Error::model(
                "trees",
                format!(
                    "{} trees do not make whole iterations of {k} trees ({c} classes)",
                    trees.len()
                ),
            ));
        }
        if let Some(i) = trees.iter().position(|t| {
            t.nodes
                .iter()
                .any(|n| !n.is_leaf && n.feature as usize >= n_features)
        }) {
            return Err(Error::model(
                "trees",
                format!("tree {i} splits a feature beyond the model's {n_features}"),
            ));
        }
        check_scaler(scaler.as_ref(), n_features)?;
        Ok(GradientBoosting {
            classes,
            n_features,
            baseline,
            trees,
            scaler,
        })
    }

    pub fn classes(&self) -> &[Label] {
        &self.classes
    }
    pub fn n_features(&self) -> usize {
        self.n_features
    }
    pub fn baseline(&self) -> &[f64] {
        &self.baseline
    }
    pub fn trees(&self) -> &[Tree] {
        &self.trees
    }
    /// The number of trees (the work of one row).
    pub fn n_trees(&self) -> usize {
        self.trees.len()
    }
    pub fn scaler(&self) -> Option<&Scaler> {
        self.scaler.as_ref()
    }
    /// Trees per iteration (raw values per row): 1 for two classes, else one per class.
    pub fn n_decisions(&self) -> usize {
        self.baseline.len()
    }
    /// Boosting iterations (`n_iter_`).
    pub fn n_iter(&self) -> usize {
        self.trees.len() / self.n_decisions()
    }

    /// Check that rows of `got` features fit the model.
    pub fn check_width(&self, got: usize) -> Result<()> {
        check_width(self.n_features, got)
    }

    fn rows(&self, x: &[f64]) -> Result<usize> {
        crate::model::validate::whole_rows(x, self.n_features)
    }

    fn raw_one(&self, x: &[f64], z: &mut [f64], out: &mut [f64]) {
        z_score(self.scaler.as_ref(), x, z);
        out.copy_from_slice(&self.baseline);
        for it in self.trees.chunks_exact(out.len()) {
            for (o, t) in out.iter_mut().zip(it) {
                *o += t.value(z);
            }
        }
    }

    /// `f(x_row, raw_row, out_row)` over every row in parallel: `(n_rows, width)` out.
    fn map_rows(
        &self,
        x: &[f64],
        width: usize,
        f: impl Fn(&[f64], &mut [f64]) + Sync,
    ) -> Result<Vec<f64>> {
        let n = self.rows(x)?;
        let fw = self.n_features;
        let k = self.n_decisions();
        let mut out = vec![0.0; n * width];
        out.par_chunks_mut(CHUNK_ROWS * width)
            .zip(x.par_chunks(CHUNK_ROWS * fw))
            .for_each(|(o, xs)| {
                let mut z = vec![0.0; fw];
                let mut raw = vec![0.0; k];
                for (orow, xrow) in o.chunks_exact_mut(width).zip(xs.chunks_exact(fw)) {
                    self.raw_one(xrow, &mut z, &mut raw);
                    f(&raw, orow);
                }
            });
        Ok(out)
    }

    /// Raw values `(n_rows, K)` of row-major `x` (`decision_function`).
    pub fn decision_function(&self, x: &[f64]) -> Result<Vec<f64>> {
        self.map_rows(x, self.n_decisions(), |raw, o| o.copy_from_slice(raw))
    }

    /// The probabilities of one row of raw values into `p` (`C` values).
    fn proba_of(&self, raw: &[f64], p: &mut [f64]) {
        if self.classes.len() == 2 {
            let p1 = 1.0 / (1.0 + (-raw[0]).exp());
            p[0] = 1.0 - p1;
            p[1] = p1;
            return;
        }
        let m = raw.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
        let mut s = 0.0;
        for (pk, r) in p.iter_mut().zip(raw) {
            *pk = (r - m).exp();
            s += *pk;
        }
        for pk in p.iter_mut() {
            *pk /= s;
        }
    }

    /// Class probabilities `(n_rows, C)` of row-major `x` (`predict_proba`).
    pub fn predict_proba(&self, x: &[f64]) -> Result<Vec<f64>> {
        self.map_rows(x, self.classes.len(), |raw, p| self.proba_of(raw, p))
    }

    fn class_of_raw(raw: &[f64]) -> usize {
        if raw.len() == 1 {
            usize::from(raw[0] > 0.0)
        } else {
            first_max(raw)
        }
    }

    /// Predicted class indices of row-major `x`.
    pub fn predict_indices(&self, x: &[f64]) -> Result<Vec<usize>> {
        let c = self.map_rows(x, 1, |raw, o| o[0] = Self::class_of_raw(raw) as f64)?;
        Ok(c.into_iter().map(|v| v as usize).collect())
    }

    /// Predicted labels of row-major `x`.
    pub fn predict(&self, x: &[f64]) -> Result<Vec<Label>> {
        Ok(labels_at(&self.classes, self.predict_indices(x)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// x0 <= 0.5 (NaN right) -> leaf 1.0, else x1 <= inf (NaN left) -> 2.0 / -3.0.
    fn tree() -> Tree {
        Tree::new(
            TreeArrays {
                feature: vec![0, 0, 1, 0, 0],
                threshold: vec![0.5, 0.0, f64::INFINITY, 0.0, 0.0],
                missing_left: vec![false, false, true, false, false],
                left: vec![1, 0, 3, 0, 0],
                right: vec![2, 0, 4, 0, 0],
                value: vec![0.0, 1.0, 0.0, 2.0, -3.0],
                is_leaf: vec![false, true, false, true, true],
            },
            2,
            "trees[0]",
        )
        .unwrap()
    }

    #[test]
    fn walks_by_hand() {
        let m = GradientBoosting::new(
            vec![Label::Int(0), Label::Int(1)],
            2,
            vec![0.25],
            vec![tree(), tree()],
            None,
        )
        .unwrap();
        let nan = f64::NAN;
        let x = [
            0.5,
            0.0,
            0.6,
            1.0,
            nan,
            nan,
            0.6,
            f64::INFINITY,
            -1e300,
            nan,
        ];
        let d = m.decision_function(&x).unwrap();
        // 0.5 <= 0.5 left; 0.6 then x1 <= inf; NaN x0 right then NaN x1 left;
        // inf <= inf left; -1e300 left
        assert_eq!(d, vec![2.25, 4.25, 4.25, 4.25, 2.25]);
        let p = m.predict_proba(&x[..2]).unwrap();
        let p1 = 1.0 / (1.0 + (-2.25f64).exp());
        assert_eq!(p, vec![1.0 - p1, p1]);
        assert_eq!(m.predict_indices(&x).unwrap(), vec![1, 1, 1, 1, 1]);
    }

    #[test]
    fn bad_trees_are_errors_naming_the_field() {
        let mut a = tree().arrays();
        a.left[0] = 0;
        let e = Tree::new(a, 2, "trees[3]").unwrap_err();
        assert!(e.to_string().starts_with("trees[3].left"), "{e}");
        let mut a = tree().arrays();
        a.feature[2] = 2;
        let e = Tree::new(a, 2, "trees[0]").unwrap_err();
        assert!(e.to_string().starts_with("trees[0].feature"), "{e}");
        let mut a = tree().arrays();
        a.value.pop();
        assert!(Tree::new(a, 2, "t").is_err());
        let e = GradientBoosting::new(
            vec![Label::Int(0), Label::Int(1), Label::Int(2)],
            2,
            vec![0.0; 3],
            vec![tree(), tree()],
            None,
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("trees"), "{e}");
    }
}
