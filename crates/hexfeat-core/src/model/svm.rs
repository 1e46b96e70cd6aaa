//! Linear one-vs-one SVM prediction as LIBSVM / scikit-learn's `SVC(kernel="linear")`.
//!
//! Pairs `(i, j)`, `i < j`, in lexicographic order; pair `p` decides
//! `d_p = w_p . z + b_p` on the z-scored features `z = (x - mean) / scale`. With more
//! than two classes `d_p > 0` votes for `i`, otherwise for `j`, and the most votes win
//! (ties to the lowest index). With two classes `d >= 0` means class 1 (`d = 0` too),
//! as scikit-learn predicts after flipping LIBSVM's sign.

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;

use crate::error::{check_finite, Error, Result};
use crate::model::classifier::{ovo_classifier, ovo_vote, Classifier};
pub use crate::model::classifier::{ovo_pairs, Label, Scaler};

/// Rows per block of batch prediction: large enough for the matrix kernel, enough
/// blocks to share out between threads.
const BLOCK_ROWS: usize = 256;

/// A fitted linear one-vs-one SVM, ready to predict.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearOvoSvm {
    classes: Vec<Label>,
    n_features: usize,
    pairs: Vec<(usize, usize)>,
    coef: Vec<f64>,
    intercept: Vec<f64>,
    scaler: Option<Scaler>,
    /// The scaler folded into the weights, `w' = w / scale` and
    /// `b' = b - w' . mean`, so that prediction is one product with the raw features
    /// (no z-scored copy). Decisions agree with the unfolded form to ~1e-13 relative.
    folded_coef: Vec<f64>,
    folded_intercept: Vec<f64>,
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    // Eight independent partial sums let the compiler use SIMD lanes.
    let mut acc = [0.0f64; 8];
    let (ca, ra) = a.split_at(a.len() - a.len() % 8);
    let (cb, rb) = b.split_at(ca.len());
    for (x, y) in ca.chunks_exact(8).zip(cb.chunks_exact(8)) {
        for l in 0..8 {
            acc[l] += x[l] * y[l];
        }
    }
    let mut s = ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// `(dot(a0, x), dot(a1, x))`, each summed in exactly `dot`'s order.
#[inline]
fn dot2(a0: &[f64], a1: &[f64], x: &[f64]) -> (f64, f64) {
    let mut acc0 = [0.0f64; 8];
    let mut acc1 = [0.0f64; 8];
    let whole = x.len() - x.len() % 8;
    let (c0, r0) = a0.split_at(whole);
    let (c1, r1) = a1.split_at(whole);
    let (cx, rx) = x.split_at(whole);
    for ((p, q), y) in c0
        .chunks_exact(8)
        .zip(c1.chunks_exact(8))
        .zip(cx.chunks_exact(8))
    {
        for l in 0..8 {
            acc0[l] += p[l] * y[l];
            acc1[l] += q[l] * y[l];
        }
    }
    let fold = |acc: [f64; 8]| {
        ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]))
    };
    let (mut s0, mut s1) = (fold(acc0), fold(acc1));
    for ((p, q), y) in r0.iter().zip(r1).zip(rx) {
        s0 += p * y;
        s1 += q * y;
    }
    (s0, s1)
}

/// [`dot2`] in 256-bit vectors on CPUs with AVX2 (checked at run time through `pulp`,
/// safe code): lanes `0..4` of the low and of the high accumulator are `dot2`'s partial
/// sums `0..4` and `4..8`, added in the same order and folded the same way (no fused
/// multiply-add), so the results are `dot2`'s bit for bit, at a third of the time.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use pulp::x86::V3;
    use pulp::Simd;

    #[inline(always)]
    fn fold(lo: pulp::f64x4, hi: pulp::f64x4) -> f64 {
        let (l, h): ([f64; 4], [f64; 4]) = (pulp::cast(lo), pulp::cast(hi));
        ((l[0] + l[1]) + (l[2] + l[3])) + ((h[0] + h[1]) + (h[2] + h[3]))
    }

    #[inline(always)]
    pub(super) fn dot2(simd: V3, a0: &[f64], a1: &[f64], x: &[f64]) -> (f64, f64) {
        let whole = x.len() - x.len() % 8;
        let (v0, _) = V3::as_simd_f64s(&a0[..whole]);
        let (v1, _) = V3::as_simd_f64s(&a1[..whole]);
        let (vx, _) = V3::as_simd_f64s(&x[..whole]);
        let zero = simd.splat_f64s(0.0);
        let (mut lo0, mut hi0, mut lo1, mut hi1) = (zero, zero, zero, zero);
        for ((p, q), y) in v0
            .chunks_exact(2)
            .zip(v1.chunks_exact(2))
            .zip(vx.chunks_exact(2))
        {
            lo0 = simd.add_f64s(lo0, simd.mul_f64s(p[0], y[0]));
            hi0 = simd.add_f64s(hi0, simd.mul_f64s(p[1], y[1]));
            lo1 = simd.add_f64s(lo1, simd.mul_f64s(q[0], y[0]));
            hi1 = simd.add_f64s(hi1, simd.mul_f64s(q[1], y[1]));
        }
        let (mut s0, mut s1) = (fold(lo0, hi0), fold(lo1, hi1));
        for ((p, q), y) in a0[whole..].iter().zip(&a1[whole..]).zip(&x[whole..]) {
            s0 += p * y;
            s1 += q * y;
        }
        (s0, s1)
    }

    /// The CPU's AVX2 token, if it has AVX2 and FMA (x86-64-v3).
    #[inline]
    pub(super) fn detect() -> Option<V3> {
        V3::try_new()
    }
}

impl LinearOvoSvm {
    /// A validated model.
    ///
    /// `coef` is row-major `(n_pairs, n_features)` with `n_pairs = C(C-1)/2` for `C >= 3`
    /// classes and 1 for two; `intercept` has `n_pairs` values; the optional scaler has
    /// `n_features` means and positive scales. `classes` must be sorted and distinct
    /// (as `classes_` is).
    pub fn new(
        classes: Vec<Label>,
        n_features: usize,
        coef: Vec<f64>,
        intercept: Vec<f64>,
        scaler: Option<Scaler>,
    ) -> Result<Self> {
        crate::model::validate::check_classes(&classes)?;
        let c = classes.len();
        if n_features == 0 {
            return Err(Error::model("coef", "a model needs at least one feature"));
        }
        let n_pairs = if c == 2 { 1 } else { c * (c - 1) / 2 };
        if Some(coef.len()) != n_pairs.checked_mul(n_features) {
            return Err(Error::model(
                "coef",
                format!(
                    "expected {n_pairs} x {n_features} weights for {c} classes, got {} values",
                    coef.len()
                ),
            ));
        }
        crate::model::validate::check_intercept(&intercept, n_pairs, c)?;
        crate::model::validate::finite_field("coef", &coef)?;
        crate::model::validate::finite_field("intercept", &intercept)?;
        let pairs = ovo_pairs(c);
        crate::model::validate::check_scaler(scaler.as_ref(), n_features)?;
        let (folded_coef, folded_intercept) = match &scaler {
            None => (coef.clone(), intercept.clone()),
            Some(s) => {
                let mut fc = Vec::with_capacity(coef.len());
                let mut fi = Vec::with_capacity(intercept.len());
                for (w, b) in coef.chunks_exact(n_features).zip(&intercept) {
                    let start = fc.len();
                    fc.extend(w.iter().zip(&s.scale).map(|(wi, sc)| wi / sc));
                    fi.push(b - dot(&fc[start..], &s.mean));
                }
                crate::model::validate::finite_field("scaler.scale", &fc).map_err(|_| {
                    Error::model(
                        "scaler.scale",
                        "the weights divided by the scales overflow (coef / scale is infinite)",
                    )
                })?;
                crate::model::validate::finite_field("scaler.mean", &fi).map_err(|_| {
                    Error::model(
                        "scaler.mean",
                        "the intercepts overflow when the means are folded in (intercept - coef / scale . mean is not finite)",
                    )
                })?;
                (fc, fi)
            }
        };
        Ok(LinearOvoSvm {
            classes,
            n_features,
            pairs,
            coef,
            intercept,
            scaler,
            folded_coef,
            folded_intercept,
        })
    }

    pub fn classes(&self) -> &[Label] {
        &self.classes
    }

    pub fn n_features(&self) -> usize {
        self.n_features
    }

    pub fn n_pairs(&self) -> usize {
        self.intercept.len()
    }

    /// The class pairs of the decision columns (for two classes: `[(0, 1)]`).
    pub fn pairs(&self) -> &[(usize, usize)] {
        &self.pairs
    }

    /// Row-major `(n_pairs, n_features)` weights.
    pub fn coef(&self) -> &[f64] {
        &self.coef
    }

    pub fn intercept(&self) -> &[f64] {
        &self.intercept
    }

    pub fn scaler(&self) -> Option<&Scaler> {
        self.scaler.as_ref()
    }

    /// Check that rows of `got` features fit the model.
    pub fn check_width(&self, got: usize) -> Result<()> {
        crate::model::validate::check_width(self.n_features, got)
    }

    fn check_rows(&self, x: &[f64]) -> Result<usize> {
        // No pass over `x` for finiteness here: a NaN or infinity in a row makes every
        // decision of that row non-finite (NaN * 0 is NaN), so the check runs only when
        // a decision is not finite (`decision_function`), and batch prediction reads `X`
        // once.
        crate::model::validate::whole_rows(x, self.n_features)
    }

    /// Decisions of one feature vector as scikit-learn computes them, z-scoring first:
    /// slower, but finite for some `x` whose folded products overflow.
    fn decide_one_unfolded(&self, x: &[f64], out: &mut [f64]) {
        let z: Vec<f64> = match &self.scaler {
            None => x.to_vec(),
            Some(s) => x
                .iter()
                .zip(&s.mean)
                .zip(&s.scale)
                .map(|((xi, m), sc)| (xi - m) / sc)
                .collect(),
        };
        for ((o, w), b) in out
            .iter_mut()
            .zip(self.coef.chunks_exact(self.n_features))
            .zip(&self.intercept)
        {
            *o = dot(w, &z) + b;
        }
    }

    /// Recompute the rows of `out` that overflowed in the folded form; a row that is
    /// still not finite is an error naming the row and the size of its features.
    fn redo_overflowed(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        let p = self.n_pairs();
        for (r, (row, o)) in x
            .chunks_exact(self.n_features)
            .zip(out.chunks_exact_mut(p))
            .enumerate()
        {
            if o.iter().all(|d| d.is_finite()) {
                continue;
            }
            self.decide_one_unfolded(row, o);
            if !o.iter().all(|d| d.is_finite()) {
                let big = row.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                return Err(Error::model(
                    "X",
                    format!(
                        "decision values overflow for row {r} (|x| up to {big:e}): the features are too large for this model"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Decisions of one feature vector into `out` (`n_pairs` values).
    fn decide_one(&self, x: &[f64], out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = avx2::detect() {
            return simd.vectorize(
                #[inline(always)]
                || self.decide_one_with(|a0, a1, x| avx2::dot2(simd, a0, a1, x), x, out),
            );
        }
        self.decide_one_with(dot2, x, out);
    }

    /// [`LinearOvoSvm::decide_one`] with a given `dot2` (each equal to [`dot2`]).
    #[inline(always)]
    fn decide_one_with(
        &self,
        dot2: impl Fn(&[f64], &[f64], &[f64]) -> (f64, f64),
        x: &[f64],
        out: &mut [f64],
    ) {
        let f = self.n_features;
        // Two weight rows per pass: `x` is loaded half as often, each row summed
        // exactly as `dot` sums it.
        let mut o = out.chunks_exact_mut(2);
        let mut w = self.folded_coef.chunks_exact(2 * f);
        let mut b = self.folded_intercept.chunks_exact(2);
        for ((o, w), b) in (&mut o).zip(&mut w).zip(&mut b) {
            let (d0, d1) = dot2(&w[..f], &w[f..], x);
            o[0] = d0 + b[0];
            o[1] = d1 + b[1];
        }
        for ((o, w), b) in o
            .into_remainder()
            .iter_mut()
            .zip(w.remainder().chunks_exact(f))
            .zip(b.remainder())
        {
            *o = dot(w, x) + b;
        }
    }

    /// Decisions of a block of rows via one matrix product `X W'^T`.
    fn decide_block(&self, x: &[f64], out: &mut [f64]) {
        let f = self.n_features;
        let rows = x.len() / f;
        let p = self.n_pairs();
        let lhs = MatRef::from_row_major_slice(x, rows, f);
        let rhs = MatRef::from_row_major_slice(&self.folded_coef, p, f).transpose();
        let dst = MatMut::from_row_major_slice_mut(out, rows, p);
        matmul(dst, Accum::Replace, lhs, rhs, 1.0, Par::Seq);
        for row in out.chunks_exact_mut(p) {
            for (o, b) in row.iter_mut().zip(&self.folded_intercept) {
                *o += b;
            }
        }
    }

    /// Decision values, row-major `(n_rows, n_pairs)`, of row-major features `x`.
    pub fn decision_function(&self, x: &[f64]) -> Result<Vec<f64>> {
        let rows = self.check_rows(x)?;
        let p = self.n_pairs();
        let f = self.n_features;
        let mut out = vec![0.0; rows * p];
        if rows == 1 {
            self.decide_one(x, &mut out);
        } else {
            out.par_chunks_mut(BLOCK_ROWS * p)
                .zip(x.par_chunks(BLOCK_ROWS * f))
                .for_each(|(o, xb)| self.decide_block(xb, o));
        }
        if !out.iter().all(|d| d.is_finite()) {
            check_finite("X", x)?;
            self.redo_overflowed(x, &mut out)?;
        }
        Ok(out)
    }

    /// The class index chosen by one row of decisions.
    pub fn vote(&self, decisions: &[f64]) -> usize {
        ovo_vote(self.classes.len(), &self.pairs, decisions)
    }

    /// Predicted class indices (into [`LinearOvoSvm::classes`]) of row-major `x`.
    pub fn predict_indices(&self, x: &[f64]) -> Result<Vec<usize>> {
        let d = self.decision_function(x)?;
        Ok(d.chunks_exact(self.n_pairs())
            .map(|row| self.vote(row))
            .collect())
    }

    /// The class index of one feature vector `x` (exactly `n_features` values):
    /// [`LinearOvoSvm::predict_indices`] of one row, the same decisions and checks,
    /// without allocating (up to 64 pairs, i.e. 12 classes).
    pub fn predict_one(&self, x: &[f64]) -> Result<usize> {
        self.check_width(x.len())?;
        let mut few = [0.0f64; 64];
        let Some(out) = few.get_mut(..self.n_pairs()) else {
            return Ok(self.vote(&self.decision_function(x)?));
        };
        self.decide_one(x, out);
        if !out.iter().all(|d| d.is_finite()) {
            check_finite("X", x)?;
            self.redo_overflowed(x, out)?;
        }
        Ok(self.vote(out))
    }

    /// Predicted labels of row-major `x`.
    pub fn predict(&self, x: &[f64]) -> Result<Vec<Label>> {
        Ok(self
            .predict_indices(x)?
            .into_iter()
            .map(|i| self.classes[i].clone())
            .collect())
    }
}

ovo_classifier!(LinearOvoSvm);

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(names: &[&str]) -> Vec<Label> {
        names.iter().map(|s| Label::Str((*s).into())).collect()
    }

    #[test]
    fn pairs_are_lexicographic() {
        assert_eq!(
            ovo_pairs(4),
            vec![(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
        );
        assert_eq!(ovo_pairs(2), vec![(0, 1)]);
    }

    #[test]
    fn votes_by_hand() {
        // three classes, one feature: d01 = x, d02 = x - 1, d12 = -x
        let m = LinearOvoSvm::new(
            labels(&["a", "b", "c"]),
            1,
            vec![1.0, 1.0, -1.0],
            vec![0.0, -1.0, 0.0],
            None,
        )
        .unwrap();
        // x = 2: a beats b, a beats c, c beats b -> a
        assert_eq!(m.predict(&[2.0]).unwrap(), labels(&["a"]));
        // x = 0.5: a>b (0.5), c>a (-0.5), c>b (-0.5 -> vote j=c) -> c
        assert_eq!(m.predict(&[0.5]).unwrap(), labels(&["c"]));
        // x = -1: b>a, c>a, b>c (1 > 0 votes b) -> b
        assert_eq!(m.predict(&[-1.0]).unwrap(), labels(&["b"]));
    }

    #[test]
    fn ties_go_to_the_lowest_index() {
        // d01 > 0 (a), d02 < 0 (c), d12 > 0 (b): one vote each -> a
        let m = LinearOvoSvm::new(
            labels(&["a", "b", "c"]),
            1,
            vec![0.0; 3],
            vec![1.0, -1.0, 1.0],
            None,
        )
        .unwrap();
        assert_eq!(m.predict_indices(&[0.0]).unwrap(), vec![0]);
    }

    #[test]
    fn two_classes_positive_means_class_one() {
        let m = LinearOvoSvm::new(
            vec![Label::Int(3), Label::Int(7)],
            2,
            vec![1.0, -1.0],
            vec![0.5],
            None,
        )
        .unwrap();
        assert_eq!(
            m.predict(&[1.0, 0.0, 0.0, 1.0]).unwrap(),
            vec![Label::Int(7), Label::Int(3)]
        );
        // an exact tie, d = 0 (either sign of zero), is class 1 as in scikit-learn
        assert_eq!(
            m.predict(&[0.5, 1.0, -0.5, 0.0]).unwrap(),
            vec![Label::Int(7), Label::Int(7)]
        );
    }

    #[test]
    fn batch_equals_single_and_scaler_applies() {
        let f = 13;
        let classes = labels(&["a", "b", "c", "d"]);
        let coef: Vec<f64> = (0..6 * f)
            .map(|i| ((i * 37 % 11) as f64 - 5.0) / 3.0)
            .collect();
        let intercept = vec![0.1, -0.2, 0.3, -0.4, 0.5, -0.6];
        let scaler = Scaler {
            mean: (0..f).map(|i| i as f64).collect(),
            scale: (0..f).map(|i| 1.0 + i as f64).collect(),
        };
        let m = LinearOvoSvm::new(
            classes,
            f,
            coef.clone(),
            intercept.clone(),
            Some(scaler.clone()),
        )
        .unwrap();
        let x: Vec<f64> = (0..300 * f)
            .map(|i| ((i * 7919 % 1000) as f64) / 50.0)
            .collect();
        let batch = m.decision_function(&x).unwrap();
        for (r, row) in x.chunks_exact(f).enumerate() {
            let one = m.decision_function(row).unwrap();
            for p in 0..6 {
                let z: Vec<f64> = (0..f)
                    .map(|i| (row[i] - scaler.mean[i]) / scaler.scale[i])
                    .collect();
                let naive: f64 = (0..f).map(|i| coef[p * f + i] * z[i]).sum::<f64>() + intercept[p];
                assert!((one[p] - naive).abs() <= 1e-12 * (1.0 + naive.abs()));
                assert!((batch[r * 6 + p] - naive).abs() <= 1e-12 * (1.0 + naive.abs()));
            }
        }
    }

    #[test]
    fn rejects_inconsistent_models_and_input() {
        assert!(LinearOvoSvm::new(labels(&["a"]), 1, vec![], vec![], None).is_err());
        assert!(LinearOvoSvm::new(labels(&["b", "a"]), 1, vec![1.0], vec![0.0], None).is_err());
        assert!(LinearOvoSvm::new(
            labels(&["a", "b", "c"]),
            2,
            vec![1.0; 4],
            vec![0.0; 3],
            None
        )
        .is_err());
        let bad_scale = Scaler {
            mean: vec![0.0],
            scale: vec![0.0],
        };
        assert!(LinearOvoSvm::new(
            labels(&["a", "b"]),
            1,
            vec![1.0],
            vec![0.0],
            Some(bad_scale)
        )
        .is_err());
        let mixed = vec![Label::Int(1), Label::Str("a".into())];
        let e = LinearOvoSvm::new(mixed, 1, vec![1.0], vec![0.0], None).unwrap_err();
        assert!(
            e.to_string().starts_with("classes: labels must be all"),
            "{e}"
        );
        let m = LinearOvoSvm::new(labels(&["a", "b"]), 2, vec![1.0, 1.0], vec![0.0], None).unwrap();
        let e = m.predict(&[1.0, 2.0, 3.0]).unwrap_err();
        assert!(e.to_string().contains("2 features"), "{e}");
        assert!(m.predict(&[1.0, f64::NAN]).is_err());
    }

    fn one_feature(coef: f64, intercept: f64, scaler: Option<Scaler>) -> Result<LinearOvoSvm> {
        LinearOvoSvm::new(labels(&["a", "b"]), 1, vec![coef], vec![intercept], scaler)
    }

    fn scaler(mean: f64, scale: f64) -> Option<Scaler> {
        Some(Scaler {
            mean: vec![mean],
            scale: vec![scale],
        })
    }

    #[test]
    fn non_finite_or_overflowing_models_are_refused_naming_the_field() {
        let cases = [
            (one_feature(f64::NAN, 0.0, None), "coef"),
            (one_feature(1.0, f64::INFINITY, None), "intercept"),
            (one_feature(1.0, 0.0, scaler(f64::NAN, 1.0)), "scaler.mean"),
            (one_feature(1.0, 0.0, scaler(0.0, 1e-310)), "scaler.scale"),
            (one_feature(1e300, 0.0, scaler(0.0, 1e-10)), "scaler.scale"),
            (one_feature(1e300, 0.0, scaler(1e300, 1.0)), "scaler.mean"),
        ];
        for (result, field) in cases {
            let e = result.unwrap_err();
            assert!(matches!(e, Error::Model { .. }), "{e}");
            assert!(e.to_string().starts_with(&format!("{field}: ")), "{e}");
        }
    }

    #[test]
    fn overflow_of_the_folded_form_falls_back_to_z_scoring() {
        // folded: w' = 2, b' = -2 * 5e307 = -1e308, and w' x = 2e308 overflows;
        // z-scored: z = 1e308 - 5e307 = 5e307 and d = 2 z = 1e308 is finite.
        let m = one_feature(2.0, 0.0, scaler(5e307, 1.0)).unwrap();
        let d = m.decision_function(&[1e308]).unwrap();
        assert!((d[0] - 1e308).abs() <= 1e293, "{d:?}");
        assert_eq!(m.predict_indices(&[1e308, 0.0]).unwrap(), vec![1, 0]);
        // a row whose decision itself overflows is an error naming X and the row
        let m = one_feature(1e300, 0.0, None).unwrap();
        let e = m.decision_function(&[1.0, 1e10]).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("X: decision values overflow for row 1 (|x| up to 1e10)"),
            "{e}"
        );
    }
}
