//! One classifier per gait (Hoffmann et al. 2014): each row of `X` is routed by its
//! gait code, the value in the gait column, to its gait's model (with the gait column
//! removed), or answered by a constant for a gait whose training samples were all of
//! one class — what `hexfeat.GaitConditionedClassifier` does in scikit-learn.
//!
//! [`PerGait`] is generic over the gait's model so that it depends on the
//! [`Classifier`] trait only; the model file reads it with each gait's model a saved
//! model of any format ([`crate::model::any_model`]).

use crate::error::{Error, Refusal, Result};
use crate::model::classifier::{Classifier, Label};
use crate::model::naive_bayes::first_max;
use crate::model::validate::{check_classes, check_rows, whole_rows};

/// A gait's model as the router needs it: a classifier that may give class
/// probabilities (its own or a calibration map's).
pub trait GaitModel: Classifier {
    /// Whether [`GaitModel::probabilities`] is defined.
    fn has_probabilities(&self) -> bool;
    /// Class probabilities `(n_rows, classes)` of row-major `x`.
    fn probabilities(&self, x: &[f64]) -> Result<Vec<f64>>;
}

/// How rows of one gait are answered.
#[derive(Debug, Clone, PartialEq)]
pub enum Route<M> {
    /// By a model of the features besides the gait column.
    Model(M),
    /// By one class (a gait whose training samples were all of it).
    Constant(Label),
}

impl<M: GaitModel> Route<M> {
    fn has_probabilities(&self) -> bool {
        match self {
            Route::Model(m) => m.has_probabilities(),
            Route::Constant(_) => true,
        }
    }
}

/// A route with the indices of its classes in the union of every route's classes.
#[derive(Debug, Clone, PartialEq)]
struct Routed<M> {
    route: Route<M>,
    /// `to_union[k]`: the index of the route's class `k` among [`PerGait::classes`].
    to_union: Vec<usize>,
}

/// Per-gait classification: see the module.
#[derive(Debug, Clone, PartialEq)]
pub struct PerGait<M> {
    gait_column: usize,
    n_features: usize,
    classes: Vec<Label>,
    codes: Vec<f64>,
    gaits: Vec<Routed<M>>,
    pooled: Option<Box<Routed<M>>>,
}

/// The gait codes as a reader sees them (`0, 1, 2.5`).
fn codes_text(codes: &[f64]) -> String {
    codes
        .iter()
        .map(|c| crate::error::short(*c))
        .collect::<Vec<_>>()
        .join(", ")
}

impl<M: GaitModel> PerGait<M> {
    /// Route rows of `n_features + 1` values by the value at `gait_column`: `gaits`
    /// (gait code, route) — codes finite and distinct, at least one gait, each model
    /// of `n_features` features; `pooled`, the route of a gait code none of `gaits` has
    /// (none: such a row is an error). The classes are the sorted union of the routes'
    /// classes (two or more, all integers or all strings). Errors name the field
    /// (`gaits[i].gait`, `gaits[i].model`, `gait_column`, `classes`).
    pub fn new(
        gait_column: usize,
        n_features: usize,
        gaits: Vec<(f64, Route<M>)>,
        pooled: Option<Route<M>>,
    ) -> Result<Self> {
        if gaits.is_empty() {
            return Err(Error::model("gaits", "at least one gait is needed"));
        }
        if gait_column > n_features {
            return Err(Error::model(
                "gait_column",
                format!(
                    "column {gait_column} is not a column of rows of {} values ({n_features} features and the gait)",
                    n_features + 1
                ),
            ));
        }
        let mut codes = Vec::with_capacity(gaits.len());
        for (i, (code, route)) in gaits.iter().enumerate() {
            if !code.is_finite() {
                return Err(Error::model(
                    &format!("gaits[{i}].gait"),
                    format!("expected a finite gait code, got {code}"),
                ));
            }
            if codes.contains(code) {
                return Err(Error::model(
                    &format!("gaits[{i}].gait"),
                    format!("gait code {} is given twice", crate::error::short(*code)),
                ));
            }
            codes.push(*code);
            check_route(&format!("gaits[{i}].model"), route, n_features)?;
        }
        if let Some(p) = &pooled {
            check_route("pooled.model", p, n_features)?;
        }
        let mut classes: Vec<Label> = gaits
            .iter()
            .map(|(_, r)| r)
            .chain(pooled.as_ref())
            .flat_map(|r| match r {
                Route::Model(m) => m.classes().to_vec(),
                Route::Constant(c) => vec![c.clone()],
            })
            .collect();
        classes.sort();
        classes.dedup();
        check_classes(&classes)?;
        let routed = |route: Route<M>| {
            let own: &[Label] = match &route {
                Route::Model(m) => m.classes(),
                Route::Constant(c) => std::slice::from_ref(c),
            };
            let to_union = own
                .iter()
                .map(|c| classes.binary_search(c).unwrap_or(0))
                .collect();
            Routed { route, to_union }
        };
        let gaits: Vec<Routed<M>> = gaits.into_iter().map(|(_, r)| routed(r)).collect();
        let pooled = pooled.map(|p| Box::new(routed(p)));
        Ok(PerGait {
            gait_column,
            n_features,
            classes,
            codes,
            gaits,
            pooled,
        })
    }

    pub fn classes(&self) -> &[Label] {
        &self.classes
    }

    /// The width of a row of `X`: the features and the gait column.
    pub fn n_features(&self) -> usize {
        self.n_features + 1
    }

    /// The features besides the gait column (each gait's model's width).
    pub fn n_gait_features(&self) -> usize {
        self.n_features
    }

    pub fn gait_column(&self) -> usize {
        self.gait_column
    }

    /// The gait codes with their routes, in the file's order.
    pub fn gaits(&self) -> impl Iterator<Item = (f64, &Route<M>)> {
        self.codes
            .iter()
            .copied()
            .zip(self.gaits.iter().map(|g| &g.route))
    }

    /// The route of a gait code no gait has, if any.
    pub fn pooled(&self) -> Option<&Route<M>> {
        self.pooled.as_ref().map(|p| &p.route)
    }

    /// No scaler of its own (each gait's model has its own).
    pub fn scaler(&self) -> Option<&crate::model::classifier::Scaler> {
        None
    }

    /// Check that rows of `got` values fit (the features and the gait column).
    pub fn check_width(&self, got: usize) -> Result<()> {
        crate::model::validate::check_width(self.n_features(), got)
    }

    /// Whether every route gives probabilities (a constant gives its class
    /// probability 1).
    pub fn has_probabilities(&self) -> bool {
        self.gaits.iter().all(|g| g.route.has_probabilities())
            && self
                .pooled
                .as_ref()
                .is_none_or(|p| p.route.has_probabilities())
    }

    /// The route of gait code `code` (a gait's, else the pooled one), or an error
    /// naming `arg`.
    fn route_of(&self, code: f64, arg: &str) -> Result<&Routed<M>> {
        match self.codes.iter().position(|&c| c == code) {
            Some(g) => Ok(&self.gaits[g]),
            None => self.pooled.as_deref().ok_or_else(|| Error::Refused {
                kind: Refusal::Input,
                arg: arg.to_owned(),
                reason: format!(
                    "gait code {} is not one of the model's gait codes ({}), and the model has no pooled classifier for other gaits",
                    crate::error::short(code),
                    codes_text(&self.codes)
                ),
            }),
        }
    }

    /// For each route used by row-major `x`: the route and its rows' indices. Every
    /// row's gait code is checked first (an error naming `X[row, column]`).
    #[allow(clippy::type_complexity)]
    fn groups<'a>(&'a self, x: &[f64]) -> Result<Vec<(&'a Routed<M>, Vec<usize>)>> {
        let width = self.n_features();
        let n = check_rows(x, width)?;
        let mut groups: Vec<(&Routed<M>, Vec<usize>)> = Vec::new();
        for r in 0..n {
            let code = x[r * width + self.gait_column];
            let route = self.route_of(code, &format!("X[{r}, {}]", self.gait_column))?;
            match groups.iter_mut().find(|(g, _)| std::ptr::eq(*g, route)) {
                Some((_, rows)) => rows.push(r),
                None => groups.push((route, vec![r])),
            }
        }
        Ok(groups)
    }

    /// The rows `rows` of `x` without the gait column, row-major.
    fn features_of(&self, x: &[f64], rows: &[usize]) -> Vec<f64> {
        let width = self.n_features();
        let mut out = Vec::with_capacity(rows.len() * self.n_features);
        for &r in rows {
            let row = &x[r * width..(r + 1) * width];
            out.extend_from_slice(&row[..self.gait_column]);
            out.extend_from_slice(&row[self.gait_column + 1..]);
        }
        out
    }

    /// Class indices (into [`PerGait::classes`]) of row-major `x`, each row by its
    /// gait's route.
    pub fn predict_indices(&self, x: &[f64]) -> Result<Vec<usize>> {
        let mut out = vec![0; x.len() / self.n_features().max(1)];
        for (routed, rows) in self.groups(x)? {
            match &routed.route {
                Route::Constant(_) => rows.iter().for_each(|&r| out[r] = routed.to_union[0]),
                Route::Model(m) => {
                    let idx = m.predict_indices(&self.features_of(x, &rows))?;
                    for (&r, k) in rows.iter().zip(idx) {
                        out[r] = routed.to_union[k];
                    }
                }
            }
        }
        Ok(out)
    }

    /// Class probabilities `(n_rows, classes)` of row-major `x`: each row its gait's
    /// model's, a class that model never saw 0 (as `GaitConditionedClassifier`), a
    /// constant gait's class 1. An error naming `X` unless every route has them.
    pub fn predict_proba(&self, x: &[f64]) -> Result<Vec<f64>> {
        if !self.has_probabilities() {
            return Err(Error::model(
                "X",
                "a gait's model of this per-gait model has no probabilities (an SVM without a calibration map)",
            ));
        }
        let c = self.classes.len();
        let groups = self.groups(x)?;
        let mut out = vec![0.0; x.len() / self.n_features().max(1) * c];
        for (routed, rows) in groups {
            match &routed.route {
                Route::Constant(_) => rows
                    .iter()
                    .for_each(|&r| out[r * c + routed.to_union[0]] = 1.0),
                Route::Model(m) => {
                    let p = m.probabilities(&self.features_of(x, &rows))?;
                    let own = routed.to_union.len();
                    for (&r, pr) in rows.iter().zip(p.chunks_exact(own.max(1))) {
                        for (&k, &v) in routed.to_union.iter().zip(pr) {
                            out[r * c + k] = v;
                        }
                    }
                }
            }
        }
        Ok(out)
    }

    /// The votes `(n_rows, classes)` of row-major `x`: 1 for each row's class.
    fn votes(&self, x: &[f64]) -> Result<Vec<f64>> {
        let c = self.classes.len();
        let idx = self.predict_indices(x)?;
        let mut out = vec![0.0; idx.len() * c];
        for (r, k) in idx.into_iter().enumerate() {
            out[r * c + k] = 1.0;
        }
        Ok(out)
    }
}

/// The gait rule of every front end — the streams' and the fleet's `gait=`, `hexfeat
/// classify --gait`, `examples/classify-csv --gait` — for a model that is not per-gait
/// ([`PerGait::check_gait`] is the per-gait half): it takes no gait code. `model`
/// names it for the message (`a "hexfeat-gaussian-nb" model`; None: no model given).
/// A code is a `Config` error naming `gait`; front ends that spell the argument
/// otherwise (`--gait`) put their spelling before the message.
pub fn check_no_gait(gait: Option<f64>, model: Option<&str>) -> Result<()> {
    match gait {
        None => Ok(()),
        Some(code) => Err(Error::config(
            "gait",
            crate::error::short(code),
            match model {
                Some(m) => format!("only a per-gait model takes a gait code; this model is {m}"),
                None => "only a per-gait model takes a gait code; no model is given".into(),
            },
        )),
    }
}

impl<M: GaitModel> PerGait<M> {
    /// The gait rule of every front end for a per-gait model ([`check_no_gait`] is the
    /// other half): a recording is walked in one gait, whose code `gait` is needed,
    /// finite, and one of the model's gait codes unless the model has a pooled route.
    /// A missing or non-finite code is a `Config` error naming `gait` (the message says
    /// `pass gait=CODE` and lists the codes), a code the model does not have a `Model`
    /// error naming `gait`. Returns the code.
    pub fn check_gait(&self, gait: Option<f64>) -> Result<f64> {
        let Some(code) = gait else {
            return Err(Error::config(
                "gait",
                "no code",
                format!(
                    "a per-gait model needs the code of the gait the recording is walked in: \
                     pass gait=CODE (the model's gait codes: {})",
                    codes_text(&self.codes)
                ),
            ));
        };
        if !code.is_finite() {
            return Err(Error::config(
                "gait",
                code,
                "expected the gait code the recording is walked in, a finite number",
            ));
        }
        if self.pooled.is_none() && !self.codes.contains(&code) {
            return Err(Error::model(
                "gait",
                format!(
                    "{} is not one of the model's gait codes ({})",
                    crate::error::short(code),
                    codes_text(&self.codes)
                ),
            ));
        }
        Ok(code)
    }

    /// The model for rows all walked in gait `code` (a recording of one gait): rows of
    /// the features alone, the gait column inserted before routing. The code is checked
    /// by [`PerGait::check_gait`].
    pub fn in_gait(self, code: f64) -> Result<InGait<M>> {
        let code = self.check_gait(Some(code))?;
        Ok(InGait { model: self, code })
    }
}

/// A per-gait model for rows of one gait ([`PerGait::in_gait`]): a [`Classifier`] of
/// the features besides the gait column.
#[derive(Debug, Clone, PartialEq)]
pub struct InGait<M> {
    model: PerGait<M>,
    code: f64,
}

impl<M: GaitModel> InGait<M> {
    /// `x` (rows of the features) with the gait code inserted at the gait column.
    fn with_gait(&self, x: &[f64]) -> Result<Vec<f64>> {
        let f = self.model.n_features;
        let rows = whole_rows(x, f)?;
        let col = self.model.gait_column;
        let mut out = Vec::with_capacity(rows * (f + 1));
        for row in x.chunks_exact(f) {
            out.extend_from_slice(&row[..col]);
            out.push(self.code);
            out.extend_from_slice(&row[col..]);
        }
        Ok(out)
    }

    /// The gait code every row is given.
    pub fn gait(&self) -> f64 {
        self.code
    }
}

impl<M: GaitModel> Classifier for InGait<M> {
    fn classes(&self) -> &[Label] {
        &self.model.classes
    }
    fn n_features(&self) -> usize {
        self.model.n_features
    }
    fn n_scores(&self) -> usize {
        self.model.n_scores()
    }
    fn scores(&self, x: &[f64]) -> Result<Vec<f64>> {
        self.model.scores(&self.with_gait(x)?)
    }
    fn choose(&self, scores: &[f64]) -> usize {
        self.model.choose(scores)
    }
    fn scores_are_proba(&self) -> bool {
        self.model.scores_are_proba()
    }
    fn class_of(&self, x: &[f64], scores: &[f64]) -> Result<usize> {
        self.model.class_of(&self.with_gait(x)?, scores)
    }
    fn predict_indices(&self, x: &[f64]) -> Result<Vec<usize>> {
        PerGait::predict_indices(&self.model, &self.with_gait(x)?)
    }
}

fn check_route<M: Classifier>(field: &str, route: &Route<M>, n_features: usize) -> Result<()> {
    if let Route::Model(m) = route {
        if m.n_features() != n_features {
            return Err(Error::model(
                field,
                format!(
                    "a model of {} features, but the rows have {n_features} features besides the gait column",
                    m.n_features()
                ),
            ));
        }
    }
    Ok(())
}

/// The scores of a per-gait model are its class probabilities when every gait's model
/// gives them (then `scores_are_proba`), else one vote for each row's class; either
/// way one per class, and a row's class is its gait's model's prediction.
impl<M: GaitModel> Classifier for PerGait<M> {
    fn classes(&self) -> &[Label] {
        &self.classes
    }
    fn n_features(&self) -> usize {
        PerGait::n_features(self)
    }
    fn n_scores(&self) -> usize {
        self.classes.len()
    }
    fn scores(&self, x: &[f64]) -> Result<Vec<f64>> {
        if self.has_probabilities() {
            self.predict_proba(x)
        } else {
            self.votes(x)
        }
    }
    fn choose(&self, scores: &[f64]) -> usize {
        first_max(scores)
    }
    fn scores_are_proba(&self) -> bool {
        self.has_probabilities()
    }
    fn class_of(&self, x: &[f64], _scores: &[f64]) -> Result<usize> {
        PerGait::predict_indices(self, x)?
            .first()
            .copied()
            .ok_or_else(|| Error::model("X", "no row to predict"))
    }
    fn predict_indices(&self, x: &[f64]) -> Result<Vec<usize>> {
        PerGait::predict_indices(self, x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::naive_bayes::GaussianNaiveBayes;

    impl GaitModel for GaussianNaiveBayes {
        fn has_probabilities(&self) -> bool {
            true
        }
        fn probabilities(&self, x: &[f64]) -> Result<Vec<f64>> {
            self.predict_proba(x)
        }
    }

    fn nb(classes: &[&str], means: &[f64]) -> GaussianNaiveBayes {
        let labels = classes.iter().map(|c| Label::Str((*c).into())).collect();
        let k = classes.len();
        GaussianNaiveBayes::new(
            labels,
            1,
            means.to_vec(),
            vec![1.0; k],
            vec![1.0 / k as f64; k],
            None,
        )
        .unwrap()
    }

    fn model() -> PerGait<GaussianNaiveBayes> {
        PerGait::new(
            0,
            1,
            vec![
                (0.0, Route::Model(nb(&["a", "b"], &[-1.0, 1.0]))),
                (1.0, Route::Model(nb(&["b", "c"], &[-1.0, 1.0]))),
                (2.0, Route::Constant(Label::Str("a".into()))),
            ],
            None,
        )
        .unwrap()
    }

    #[test]
    fn rows_go_to_their_gait_and_classes_are_the_union() {
        let m = model();
        let names: Vec<String> = m.classes().iter().map(ToString::to_string).collect();
        assert_eq!(names, ["a", "b", "c"]);
        // (gait, feature) rows: gait 0 splits a|b at 0, gait 1 splits b|c, gait 2 is "a"
        let x = [0.0, -2.0, 1.0, -2.0, 0.0, 2.0, 1.0, 2.0, 2.0, 9.0];
        assert_eq!(m.predict_indices(&x).unwrap(), [0, 1, 1, 2, 0]);
        let p = m.predict_proba(&x).unwrap();
        // gait 1 never saw "a": probability 0; the constant gait: 1 for "a"
        assert_eq!(p[3 * 3], 0.0);
        assert_eq!(&p[12..15], &[1.0, 0.0, 0.0]);
        // by hand: equal variances and priors, means -1 and 1: P(b | x=2) = 1/(1+e^-4)
        let want = 1.0 / (1.0 + (-4.0f64).exp());
        assert!((p[3 * 3 + 2] - want).abs() < 1e-15, "{}", p[3 * 3 + 2]);
        assert!(m.scores_are_proba());
    }

    #[test]
    fn an_unknown_gait_names_the_row_and_column() {
        let m = model();
        let e = m.predict_indices(&[0.0, 1.0, 7.0, 1.0]).unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("X[1, 0]: gait code 7 "), "{msg}");
        assert!(msg.contains("(0, 1, 2)"), "{msg}");
        let e = m.predict_indices(&[f64::NAN, 1.0]).unwrap_err();
        assert!(e.to_string().starts_with("X"), "{e}");
        // a pooled route answers other codes
        let pooled = PerGait::new(
            1,
            1,
            vec![(0.0, Route::Model(nb(&["a", "b"], &[-1.0, 1.0])))],
            Some(Route::Constant(Label::Str("z".into()))),
        )
        .unwrap();
        assert_eq!(pooled.predict_indices(&[5.0, 3.0]).unwrap(), [2]);
    }

    #[test]
    fn in_one_gait_rows_of_the_features_alone() {
        let m = model();
        let one = m.clone().in_gait(1.0).unwrap();
        assert_eq!(Classifier::n_features(&one), 1);
        let x = [-2.0, 2.0];
        assert_eq!(
            Classifier::predict_indices(&one, &x).unwrap(),
            m.predict_indices(&[1.0, -2.0, 1.0, 2.0]).unwrap()
        );
        assert_eq!(
            one.scores(&x).unwrap(),
            m.scores(&[1.0, -2.0, 1.0, 2.0]).unwrap()
        );
        let e = m.clone().in_gait(7.0).unwrap_err();
        assert!(e.to_string().starts_with("gait: 7 is not one of"), "{e}");
        assert!(m.in_gait(f64::NAN).is_err());
    }

    #[test]
    fn the_gait_rule_names_gait() {
        let m = model();
        assert_eq!(m.check_gait(Some(1.0)).unwrap(), 1.0);
        let e = m.check_gait(None).unwrap_err();
        assert!(matches!(e, Error::Config { .. }), "{e:?}");
        let text = e.to_string();
        assert!(text.starts_with("gait: a per-gait model needs"), "{text}");
        assert!(
            text.contains("pass gait=CODE (the model's gait codes: 0, 1, 2)"),
            "{text}"
        );
        let e = m.check_gait(Some(f64::INFINITY)).unwrap_err();
        assert!(matches!(e, Error::Config { .. }), "{e:?}");
        assert!(
            e.to_string().starts_with("gait: expected the gait code"),
            "{e}"
        );
        let e = m.check_gait(Some(2.5)).unwrap_err();
        assert!(matches!(e, Error::Model { .. }), "{e:?}");
        assert!(e.to_string().starts_with("gait: 2.5 is not one of"), "{e}");
        check_no_gait(None, Some("a NB")).unwrap();
        check_no_gait(None, None).unwrap();
        let e = check_no_gait(Some(1.0), Some("a NB")).unwrap_err();
        assert!(matches!(e, Error::Config { .. }), "{e:?}");
        assert!(
            e.to_string()
                .starts_with("gait: only a per-gait model takes a gait code; this model is a NB"),
            "{e}"
        );
        let e = check_no_gait(Some(1.0), None).unwrap_err();
        assert!(e.to_string().contains("no model is given"), "{e}");
    }

    #[test]
    fn bad_routes_name_the_field() {
        let two = || Route::Model(nb(&["a", "b"], &[-1.0, 1.0]));
        let e = PerGait::new(0, 1, vec![(0.0, two()), (0.0, two())], None).unwrap_err();
        assert!(e.to_string().starts_with("gaits[1].gait"), "{e}");
        let e = PerGait::new(0, 1, vec![(f64::NAN, two())], None).unwrap_err();
        assert!(e.to_string().starts_with("gaits[0].gait"), "{e}");
        let e = PerGait::new(0, 2, vec![(0.0, two())], None).unwrap_err();
        assert!(e.to_string().starts_with("gaits[0].model"), "{e}");
        let e = PerGait::new(3, 1, vec![(0.0, two())], None).unwrap_err();
        assert!(e.to_string().starts_with("gait_column"), "{e}");
        let e = PerGait::<GaussianNaiveBayes>::new(0, 1, vec![], None).unwrap_err();
        assert!(e.to_string().starts_with("gaits"), "{e}");
        let one = Route::<GaussianNaiveBayes>::Constant(Label::Int(1));
        let e = PerGait::new(0, 1, vec![(0.0, one)], None).unwrap_err();
        assert!(e.to_string().starts_with("classes"), "{e}");
        let mixed = vec![(0.0, two()), (1.0, Route::Constant(Label::Int(1)))];
        let e = PerGait::new(0, 1, mixed, None).unwrap_err();
        assert!(e.to_string().contains("all integers or all strings"), "{e}");
    }
}
