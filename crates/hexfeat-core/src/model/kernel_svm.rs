//! Kernel one-vs-one SVM prediction as LIBSVM / scikit-learn's `SVC` (RBF, and the
//! linear, polynomial and sigmoid kernels).
//!
//! A fitted `SVC` keeps its support vectors grouped by class (`n_support_[k]` of class
//! `k`, in class order), the dual coefficients `dual_coef_` `(C - 1, n_sv)` and one
//! intercept per class pair. Pair `p = (i, j)`, `i < j`, in lexicographic order decides
//!
//! ```text
//! d_p = sum_{s in class i} dual_coef_[j - 1, s] K(x, s)
//!     + sum_{s in class j} dual_coef_[i, s]     K(x, s) + intercept_[p]
//! ```
//!
//! on the z-scored features when a scaler is given. With more than two classes
//! `d_p > 0` votes for `i`, otherwise for `j`, and the most votes win (ties to the
//! lowest index), as LIBSVM. With two classes scikit-learn negates LIBSVM's decision
//! and exposes `dual_coef_` and `intercept_` already negated, so that
//! `d = dual_coef_[0] . K + intercept_[0]` and `d >= 0` means class 1 (`d = 0` too).
//! The kernel row `K(x, s)` of a sample is computed once and shared by all pairs.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::model::classifier::{
    labels_at, ovo_classifier, ovo_pairs, ovo_vote, z_score, Classifier, Label, Scaler,
};
use crate::model::validate::{
    check_classes, check_intercept, check_rows, check_scaler, check_width, finite_field,
};

/// Rows per parallel task of batch prediction (their kernel rows stay in L2).
const CHUNK_ROWS: usize = 16;

/// Support vectors per tile of [`rbf_rows`]: ~100 kB at 190 features, in L2 while
/// every row of a block passes over them.
const SV_TILE: usize = 64;

/// The kernel of an `SVC`, with scikit-learn's parameters (`gamma` is the fitted
/// `_gamma`, a number, also for `gamma="scale"` or `"auto"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Kernel {
    /// `exp(-gamma |x - s|^2)`
    Rbf { gamma: f64 },
    /// `x . s`
    Linear,
    /// `(gamma x . s + coef0)^degree`
    Poly { gamma: f64, coef0: f64, degree: u32 },
    /// `tanh(gamma x . s + coef0)`
    Sigmoid { gamma: f64, coef0: f64 },
}

impl Kernel {
    fn validate(&self) -> Result<()> {
        let finite = |field: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(Error::model(field, format!("must be finite, got {v}")))
            }
        };
        match *self {
            Kernel::Rbf { gamma } => {
                finite("kernel.gamma", gamma)?;
                if gamma < 0.0 {
                    return Err(Error::model(
                        "kernel.gamma",
                        format!("must not be negative, got {gamma}"),
                    ));
                }
            }
            Kernel::Linear => {}
            Kernel::Poly {
                gamma,
                coef0,
                degree,
            } => {
                finite("kernel.gamma", gamma)?;
                finite("kernel.coef0", coef0)?;
                if degree > 1000 {
                    return Err(Error::model(
                        "kernel.degree",
                        format!("must be at most 1000, got {degree}"),
                    ));
                }
            }
            Kernel::Sigmoid { gamma, coef0 } => {
                finite("kernel.gamma", gamma)?;
                finite("kernel.coef0", coef0)?;
            }
        }
        Ok(())
    }

    #[inline]
    fn eval(&self, x: &[f64], s: &[f64]) -> f64 {
        match *self {
            Kernel::Rbf { gamma } => (-gamma * sq_dist(x, s)).exp(),
            Kernel::Linear => dot(x, s),
            Kernel::Poly {
                gamma,
                coef0,
                degree,
            } => powi(gamma * dot(x, s) + coef0, degree),
            Kernel::Sigmoid { gamma, coef0 } => (gamma * dot(x, s) + coef0).tanh(),
        }
    }
}

/// `base^times` by squaring, as LIBSVM's `powi`.
fn powi(base: f64, times: u32) -> f64 {
    let (mut tmp, mut ret, mut t) = (base, 1.0, times);
    while t > 0 {
        if t % 2 == 1 {
            ret *= tmp;
        }
        tmp *= tmp;
        t /= 2;
    }
    ret
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ca, ra) = a.split_at(a.len() - a.len() % 4);
    let (cb, rb) = b.split_at(ca.len());
    for (x, y) in ca.chunks_exact(4).zip(cb.chunks_exact(4)) {
        for l in 0..4 {
            acc[l] += x[l] * y[l];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// `|a - b|^2` from the differences (no `|a|^2 + |b|^2 - 2 a.b` cancellation).
#[inline]
fn sq_dist(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ca, ra) = a.split_at(a.len() - a.len() % 4);
    let (cb, rb) = b.split_at(ca.len());
    for (x, y) in ca.chunks_exact(4).zip(cb.chunks_exact(4)) {
        for l in 0..4 {
            let d = x[l] - y[l];
            acc[l] += d * d;
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        let d = x - y;
        s += d * d;
    }
    s
}

/// RBF kernel values `k[r * n_sv + s] = exp(-gamma |z_r - sv_s|^2)` of the rows `z`
/// (row-major, `f` features) against every support vector `sv` (row-major).
///
/// Each squared distance is [`sq_dist`]'s, bit for bit: the same four partial sums of
/// the differences (the lanes of one 256-bit vector on AVX2 CPUs, through `pulp`,
/// chosen at run time), folded the same way, without fused multiply-adds, then the
/// same remainder. What changes is the order of the work: the support vectors in
/// tiles of [`SV_TILE`], two rows by four support vectors at once in registers, so a
/// loaded feature serves four (or two) distances.
fn rbf_rows(gamma: f64, z: &[f64], sv: &[f64], f: usize, k: &mut [f64]) {
    let n_sv = sv.len() / f;
    let rows = z.len() / f;
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = pulp::x86::V3::try_new() {
        simd.vectorize(
            #[inline(always)]
            || avx2::sq_dists(simd, z, sv, f, k),
        );
        for kv in k.iter_mut() {
            *kv = (-gamma * *kv).exp();
        }
        return;
    }
    for t0 in (0..n_sv).step_by(SV_TILE) {
        let t1 = (t0 + SV_TILE).min(n_sv);
        for r in 0..rows {
            let zr = &z[r * f..(r + 1) * f];
            for s in t0..t1 {
                k[r * n_sv + s] = sq_dist(zr, &sv[s * f..(s + 1) * f]);
            }
        }
    }
    for kv in k.iter_mut() {
        *kv = (-gamma * *kv).exp();
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::SV_TILE;
    use pulp::x86::V3;
    use pulp::{f64x4, Simd};

    /// [`super::sq_dist`]'s fold of one accumulator and its scalar remainder.
    #[inline(always)]
    fn finish(acc: f64x4, a: &[f64], b: &[f64], whole: usize) -> f64 {
        let l: [f64; 4] = pulp::cast(acc);
        let mut s = (l[0] + l[1]) + (l[2] + l[3]);
        for (x, y) in a[whole..].iter().zip(&b[whole..]) {
            let d = x - y;
            s += d * d;
        }
        s
    }

    /// Squared distances of `R` rows against `S` support vectors, one accumulator each.
    #[inline(always)]
    fn tile<const R: usize, const S: usize>(
        simd: V3,
        zr: [&[f64]; R],
        svs: [&[f64]; S],
        whole: usize,
        out: &mut [[f64; S]; R],
    ) {
        let zero = simd.splat_f64s(0.0);
        let mut acc = [[zero; S]; R];
        let zv: [&[f64x4]; R] = std::array::from_fn(|r| V3::as_simd_f64s(&zr[r][..whole]).0);
        let sv: [&[f64x4]; S] = std::array::from_fn(|s| V3::as_simd_f64s(&svs[s][..whole]).0);
        for c in 0..whole / 4 {
            let xs: [f64x4; R] = std::array::from_fn(|r| zv[r][c]);
            for s in 0..S {
                let y = sv[s][c];
                for r in 0..R {
                    let d = simd.sub_f64s(xs[r], y);
                    acc[r][s] = simd.add_f64s(acc[r][s], simd.mul_f64s(d, d));
                }
            }
        }
        for r in 0..R {
            for s in 0..S {
                out[r][s] = finish(acc[r][s], zr[r], svs[s], whole);
            }
        }
    }

    /// Squared distances (not yet the kernel) into `k`, rows by support-vector tiles.
    #[inline(always)]
    pub(super) fn sq_dists(simd: V3, z: &[f64], sv: &[f64], f: usize, k: &mut [f64]) {
        let n_sv = sv.len() / f;
        let rows = z.len() / f;
        let whole = f - f % 4;
        let zrow = |r: usize| &z[r * f..(r + 1) * f];
        let svrow = |s: usize| &sv[s * f..(s + 1) * f];
        for t0 in (0..n_sv).step_by(SV_TILE) {
            let t1 = (t0 + SV_TILE).min(n_sv);
            let mut r = 0;
            while r < rows {
                let two = r + 1 < rows;
                let mut s = t0;
                while s + 4 <= t1 {
                    let svs = [svrow(s), svrow(s + 1), svrow(s + 2), svrow(s + 3)];
                    if two {
                        let mut o = [[0.0; 4]; 2];
                        tile::<2, 4>(simd, [zrow(r), zrow(r + 1)], svs, whole, &mut o);
                        k[r * n_sv + s..r * n_sv + s + 4].copy_from_slice(&o[0]);
                        k[(r + 1) * n_sv + s..(r + 1) * n_sv + s + 4].copy_from_slice(&o[1]);
                    } else {
                        let mut o = [[0.0; 4]; 1];
                        tile::<1, 4>(simd, [zrow(r)], svs, whole, &mut o);
                        k[r * n_sv + s..r * n_sv + s + 4].copy_from_slice(&o[0]);
                    }
                    s += 4;
                }
                for s in s..t1 {
                    for rr in r..(r + if two { 2 } else { 1 }) {
                        let mut o = [[0.0; 1]; 1];
                        tile::<1, 1>(simd, [zrow(rr)], [svrow(s)], whole, &mut o);
                        k[rr * n_sv + s] = o[0][0];
                    }
                }
                r += if two { 2 } else { 1 };
            }
        }
    }
}

/// A fitted kernel one-vs-one SVM (`SVC`), ready to predict.
#[derive(Debug, Clone, PartialEq)]
pub struct KernelOvoSvm {
    classes: Vec<Label>,
    n_features: usize,
    kernel: Kernel,
    support_vectors: Vec<f64>,
    n_support: Vec<usize>,
    dual_coef: Vec<f64>,
    intercept: Vec<f64>,
    scaler: Option<Scaler>,
    pairs: Vec<(usize, usize)>,
    /// Index of the first support vector of each class, and one past the last.
    starts: Vec<usize>,
}

impl KernelOvoSvm {
    /// A validated model.
    ///
    /// `support_vectors` is row-major `(n_sv, n_features)`, grouped by class as
    /// `n_support` (`C` counts summing to `n_sv`) says; `dual_coef` is row-major
    /// `(C - 1, n_sv)`; `intercept` has `C(C-1)/2` values (1 for two classes). For two
    /// classes `dual_coef` and `intercept` are scikit-learn's public (negated) ones.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        classes: Vec<Label>,
        n_features: usize,
        kernel: Kernel,
        support_vectors: Vec<f64>,
        n_support: Vec<usize>,
        dual_coef: Vec<f64>,
        intercept: Vec<f64>,
        scaler: Option<Scaler>,
    ) -> Result<Self> {
        check_classes(&classes)?;
        let c = classes.len();
        if n_features == 0 {
            return Err(Error::model(
                "support_vectors",
                "a model needs at least one feature",
            ));
        }
        kernel.validate()?;
        if n_support.len() != c {
            return Err(Error::model(
                "n_support",
                format!(
                    "expected {c} counts, one per class, got {}",
                    n_support.len()
                ),
            ));
        }
        let n_sv = n_support
            .iter()
            .try_fold(0usize, |a, &b| a.checked_add(b))
            .ok_or_else(|| Error::model("n_support", "the counts overflow"))?;
        if n_sv == 0 {
            return Err(Error::model(
                "n_support",
                "a model needs at least one support vector",
            ));
        }
        if Some(support_vectors.len()) != n_sv.checked_mul(n_features) {
            return Err(Error::model(
                "support_vectors",
                format!(
                    "expected {n_sv} x {n_features} values (n_support sums to {n_sv}), got {}",
                    support_vectors.len()
                ),
            ));
        }
        if Some(dual_coef.len()) != n_sv.checked_mul(c - 1) {
            return Err(Error::model(
                "dual_coef",
                format!(
                    "expected {} x {n_sv} values for {c} classes, got {}",
                    c - 1,
                    dual_coef.len()
                ),
            ));
        }
        let n_pairs = c * (c - 1) / 2;
        check_intercept(&intercept, n_pairs, c)?;
        finite_field("support_vectors", &support_vectors)?;
        finite_field("dual_coef", &dual_coef)?;
        finite_field("intercept", &intercept)?;
        check_scaler(scaler.as_ref(), n_features)?;
        let mut starts = Vec::with_capacity(c + 1);
        let mut acc = 0;
        starts.push(0);
        for &k in &n_support {
            acc += k;
            starts.push(acc);
        }
        Ok(KernelOvoSvm {
            classes,
            n_features,
            kernel,
            support_vectors,
            n_support,
            dual_coef,
            intercept,
            scaler,
            pairs: ovo_pairs(c),
            starts,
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
    pub fn pairs(&self) -> &[(usize, usize)] {
        &self.pairs
    }
    pub fn kernel(&self) -> &Kernel {
        &self.kernel
    }
    /// Row-major `(n_sv, n_features)`.
    pub fn support_vectors(&self) -> &[f64] {
        &self.support_vectors
    }
    pub fn n_support(&self) -> &[usize] {
        &self.n_support
    }
    pub fn n_sv(&self) -> usize {
        self.starts[self.starts.len() - 1]
    }
    /// Row-major `(C - 1, n_sv)`.
    pub fn dual_coef(&self) -> &[f64] {
        &self.dual_coef
    }
    pub fn intercept(&self) -> &[f64] {
        &self.intercept
    }
    pub fn scaler(&self) -> Option<&Scaler> {
        self.scaler.as_ref()
    }

    /// Check that rows of `got` features fit the model.
    pub fn check_width(&self, got: usize) -> Result<()> {
        check_width(self.n_features, got)
    }

    /// Decisions of one row into `out`, with scratch `z` (`n_features`) and `k` (`n_sv`).
    fn decide_one(&self, x: &[f64], z: &mut [f64], k: &mut [f64], out: &mut [f64]) {
        z_score(self.scaler.as_ref(), x, z);
        if let Kernel::Rbf { gamma } = self.kernel {
            rbf_rows(gamma, z, &self.support_vectors, self.n_features, k);
        } else {
            for (kv, s) in k
                .iter_mut()
                .zip(self.support_vectors.chunks_exact(self.n_features))
            {
                *kv = self.kernel.eval(z, s);
            }
        }
        self.pair_sums(k, out);
    }

    /// Decisions of a block of rows. The RBF kernel rows of the whole block come from
    /// [`rbf_rows`] (support vectors in tiles that stay in cache while every row of
    /// the block passes, two rows by four support vectors in registers); the other
    /// kernels row by row.
    fn decide_block(&self, x: &[f64], out: &mut [f64]) {
        let f = self.n_features;
        let n_sv = self.n_sv();
        let rows = x.len() / f;
        let Kernel::Rbf { gamma } = self.kernel else {
            let mut z = vec![0.0; f];
            let mut k = vec![0.0; n_sv];
            for (orow, xrow) in out.chunks_exact_mut(self.n_pairs()).zip(x.chunks_exact(f)) {
                self.decide_one(xrow, &mut z, &mut k, orow);
            }
            return;
        };
        let mut z = vec![0.0; rows * f];
        for (zr, xr) in z.chunks_exact_mut(f).zip(x.chunks_exact(f)) {
            z_score(self.scaler.as_ref(), xr, zr);
        }
        let mut k = vec![0.0; rows * n_sv];
        rbf_rows(gamma, &z, &self.support_vectors, f, &mut k);
        for (orow, krow) in out
            .chunks_exact_mut(self.n_pairs())
            .zip(k.chunks_exact(n_sv))
        {
            self.pair_sums(krow, orow);
        }
    }

    /// The pair decisions from one kernel row `k`.
    fn pair_sums(&self, k: &[f64], out: &mut [f64]) {
        let n_sv = self.n_sv();
        let coef_row = |r: usize| &self.dual_coef[r * n_sv..(r + 1) * n_sv];
        for ((o, &(i, j)), b) in out.iter_mut().zip(&self.pairs).zip(&self.intercept) {
            let (si, sj) = (
                self.starts[i]..self.starts[i + 1],
                self.starts[j]..self.starts[j + 1],
            );
            let ci = &coef_row(j - 1)[si.clone()];
            let cj = &coef_row(i)[sj.clone()];
            *o = dot(ci, &k[si]) + dot(cj, &k[sj]) + b;
        }
    }

    /// Decision values, row-major `(n_rows, n_pairs)`, of row-major features `x`, in
    /// scikit-learn's `decision_function(decision_function_shape="ovo")` layout.
    pub fn decision_function(&self, x: &[f64]) -> Result<Vec<f64>> {
        let rows = check_rows(x, self.n_features)?;
        let p = self.n_pairs();
        let f = self.n_features;
        let mut out = vec![0.0; rows * p];
        if rows == 1 {
            let mut z = vec![0.0; f];
            let mut k = vec![0.0; self.n_sv()];
            self.decide_one(x, &mut z, &mut k, &mut out);
        } else {
            out.par_chunks_mut(CHUNK_ROWS * p)
                .zip(x.par_chunks(CHUNK_ROWS * f))
                .for_each(|(o, xb)| self.decide_block(xb, o));
        }
        if let Some(i) = out.iter().position(|d| !d.is_finite()) {
            return Err(Error::model(
                "X",
                format!(
                    "decision values are not finite for row {}: the features are too large for this model",
                    i / p
                ),
            ));
        }
        Ok(out)
    }

    /// The class index chosen by one row of decisions (LIBSVM's vote).
    pub fn vote(&self, decisions: &[f64]) -> usize {
        ovo_vote(self.classes.len(), &self.pairs, decisions)
    }

    /// Predicted class indices (into [`KernelOvoSvm::classes`]) of row-major `x`.
    pub fn predict_indices(&self, x: &[f64]) -> Result<Vec<usize>> {
        Classifier::predict_indices(self, x)
    }

    /// Predicted labels of row-major `x`.
    pub fn predict(&self, x: &[f64]) -> Result<Vec<Label>> {
        Ok(labels_at(&self.classes, self.predict_indices(x)?))
    }
}

ovo_classifier!(KernelOvoSvm);

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(names: &[&str]) -> Vec<Label> {
        names.iter().map(|s| Label::Str((*s).into())).collect()
    }

    /// Three classes, one feature, one support vector each at 0, 1, 2; linear kernel
    /// so that decisions are easy by hand.
    fn three() -> KernelOvoSvm {
        // dual_coef rows: row 0 holds coefs of pairs (0,1),(0,2) for class-1/2 SVs...
        // layout (C-1, n_sv) = (2, 3):
        //   sv0 (class 0): row0 -> pair(0,1), row1 -> pair(0,2)
        //   sv1 (class 1): row0 -> pair(0,1), row1 -> pair(1,2)
        //   sv2 (class 2): row0 -> pair(0,2), row1 -> pair(1,2)
        KernelOvoSvm::new(
            labels(&["a", "b", "c"]),
            1,
            Kernel::Linear,
            vec![0.0, 1.0, 2.0],
            vec![1, 1, 1],
            vec![1.0, -1.0, 2.0, 3.0, 5.0, -2.0],
            vec![0.5, -0.5, 0.25],
            None,
        )
        .unwrap()
    }

    #[test]
    #[allow(clippy::neg_multiply, clippy::erasing_op, clippy::identity_op)]
    fn pair_decisions_use_libsvm_coefficient_layout() {
        let m = three();
        let x = 1.5;
        // pair (0,1): sv0 coef row j-1=0 col0 = 1.0; sv1 coef row i=0 col1 = -1.0
        let d01 = 1.0 * (x * 0.0) + -1.0 * (x * 1.0) + 0.5;
        // pair (0,2): sv0 coef row j-1=1 col0 = 3.0; sv2 coef row i=0 col2 = 2.0
        let d02 = 3.0 * (x * 0.0) + 2.0 * (x * 2.0) - 0.5;
        // pair (1,2): sv1 coef row j-1=1 col1 = 5.0; sv2 coef row i=1 col2 = -2.0
        let d12 = 5.0 * (x * 1.0) + -2.0 * (x * 2.0) + 0.25;
        assert_eq!(m.decision_function(&[x]).unwrap(), vec![d01, d02, d12]);
        // d01 < 0: b; d02 > 0: a; d12 > 0: b -> b
        assert_eq!(m.predict(&[x]).unwrap(), labels(&["b"]));
    }

    #[test]
    fn rbf_by_hand_and_batch_equals_single() {
        let m = KernelOvoSvm::new(
            vec![Label::Int(-1), Label::Int(4)],
            2,
            Kernel::Rbf { gamma: 0.5 },
            vec![0.0, 0.0, 1.0, 1.0],
            vec![1, 1],
            vec![-0.75, 0.75],
            vec![0.1],
            Some(Scaler {
                mean: vec![1.0, 1.0],
                scale: vec![2.0, 2.0],
            }),
        )
        .unwrap();
        let x = [3.0, 1.0];
        let z = [1.0, 0.0];
        let k0 = (-0.5f64 * (z[0] * z[0] + z[1] * z[1])).exp();
        let k1 = (-0.5f64 * ((z[0] - 1.0f64).powi(2) + 1.0)).exp();
        let d = -0.75 * k0 + 0.75 * k1 + 0.1;
        let got = m.decision_function(&x).unwrap()[0];
        assert!((got - d).abs() <= 1e-15, "{got} {d}");
        let rows: Vec<f64> = (0..500).map(|i| (i as f64 * 0.37).sin() * 3.0).collect();
        let batch = m.decision_function(&rows).unwrap();
        for (r, row) in rows.chunks_exact(2).enumerate() {
            let one = m.decision_function(row).unwrap()[0];
            assert!((one - batch[r]).abs() <= 1e-14, "{one} {}", batch[r]);
        }
        // two classes: d >= 0 is class 1
        assert_eq!(
            m.predict_indices(&rows).unwrap(),
            batch
                .iter()
                .map(|&d| usize::from(d >= 0.0))
                .collect::<Vec<_>>()
        );
    }

    #[test]
    fn tiled_rbf_rows_are_the_plain_kernel_bit_for_bit() {
        // Widths around the lane count, support vectors beyond one tile and not a
        // multiple of four, odd row counts: every kernel value is `Kernel::eval`'s.
        let mut state: u64 = 0x2545_f491_4f6c_dd1d;
        let mut rand = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0
        };
        let kernel = Kernel::Rbf { gamma: 0.37 };
        for (f, n_sv, rows) in [(1, 3, 1), (4, 5, 2), (7, 67, 3), (13, 130, 5), (190, 70, 4)] {
            let sv: Vec<f64> = (0..n_sv * f).map(|_| rand()).collect();
            let z: Vec<f64> = (0..rows * f).map(|_| rand()).collect();
            let mut k = vec![0.0; rows * n_sv];
            rbf_rows(0.37, &z, &sv, f, &mut k);
            for r in 0..rows {
                for s in 0..n_sv {
                    let want = kernel.eval(&z[r * f..(r + 1) * f], &sv[s * f..(s + 1) * f]);
                    assert_eq!(
                        k[r * n_sv + s].to_bits(),
                        want.to_bits(),
                        "{f} {n_sv} {r} {s}"
                    );
                }
            }
        }
    }

    #[test]
    fn poly_matches_powi_and_sigmoid_tanh() {
        assert_eq!(powi(1.5, 3), 1.5 * 1.5 * 1.5);
        assert_eq!(powi(2.0, 0), 1.0);
        let k = Kernel::Sigmoid {
            gamma: 0.5,
            coef0: 1.0,
        };
        assert_eq!(
            k.eval(&[1.0, 2.0], &[3.0, -1.0]),
            (0.5f64 * 1.0 + 1.0).tanh()
        );
    }

    #[test]
    fn inconsistent_models_and_input_are_errors_naming_the_field() {
        struct Parts {
            classes: Vec<Label>,
            kernel: Kernel,
            sv: Vec<f64>,
            ns: Vec<usize>,
            dc: Vec<f64>,
            b: Vec<f64>,
        }
        let base = || Parts {
            classes: labels(&["a", "b"]),
            kernel: Kernel::Linear,
            sv: vec![0.0, 1.0],
            ns: vec![1usize, 1],
            dc: vec![1.0, -1.0],
            b: vec![0.0],
        };
        // the base model with one part changed
        let with = |edit: fn(&mut Parts)| {
            let mut p = base();
            edit(&mut p);
            KernelOvoSvm::new(p.classes, 1, p.kernel, p.sv, p.ns, p.dc, p.b, None)
        };
        let cases = [
            (with(|p| p.ns = vec![1]), "n_support"),
            (with(|p| p.sv = vec![0.0]), "support_vectors"),
            (with(|p| p.dc = vec![1.0]), "dual_coef"),
            (with(|p| p.b = vec![]), "intercept"),
            (
                with(|p| p.kernel = Kernel::Rbf { gamma: f64::NAN }),
                "kernel.gamma",
            ),
            (with(|p| p.sv = vec![0.0, f64::INFINITY]), "support_vectors"),
            (with(|p| p.classes = labels(&["b", "a"])), "classes"),
        ];
        for (r, field) in cases {
            let e = r.unwrap_err();
            assert!(e.to_string().starts_with(&format!("{field}: ")), "{e}");
        }
        let m = with(|_| {}).unwrap();
        assert!(m.predict(&[f64::NAN]).is_err());
        let m2 = KernelOvoSvm::new(
            labels(&["a", "b"]),
            2,
            Kernel::Linear,
            vec![0.0; 4],
            vec![1, 1],
            vec![1.0, -1.0],
            vec![0.0],
            None,
        )
        .unwrap();
        let e = m2.predict(&[1.0, 2.0, 3.0]).unwrap_err();
        assert!(e.to_string().contains("2 features"), "{e}");
    }
}
