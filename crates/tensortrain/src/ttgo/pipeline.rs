//! The TTGO pipeline of thesis 4.4: offline, a cost `C(task, decision)` on a box becomes a
//! density, a TT by cross on a coarse grid, refined by interpolation and normalized; online,
//! for one task value, the model is conditioned, searched, the candidates re-scored with the
//! true cost and polished by a bounded local solver with the task frozen.
//!
//! # Layout
//!
//! A [`TtgoModel`] holds the density TT on its (fine) domain and the number of leading task
//! axes: axes `0..task_dims` are the task `x_1`, the rest the decision `x_2`. Points are
//! full-length (`task ++ decision`) when they go to the user's cost; [`Solution::x`] holds the
//! decision part only.
//!
//! # Offline
//!
//! [`TtgoModel::build`]: `P = transform(C)` ([`Transform`]: `exp(-beta C^2)`, `exp(-beta C)`
//! or the user's own), cross on the coarse domain ([`crate::cross::cross_on_domain`]),
//! refinement of every resizable axis to [`BuildParams::fine_nodes`] nodes by interpolating
//! the cores ([`TensorTrain::refine`], 2.5.2), and normalization of 4.3.4 to `[0, 1]` (the
//! extrema found by [`super::optima::extrema`]): cross leaves small negative values where
//! the density is near zero, and after normalization the model is nonnegative on the grid up to
//! the accuracy of the extrema search.
//!
//! # Online
//!
//! [`TtgoModel::query`]: condition on the task values (interpolated, [`crate::sample`]),
//! generate candidates by prioritized sampling (Algorithm 4, [`SearchMethod::Sample`]) or the
//! deterministic top-k search (Algorithm 5, [`SearchMethod::TopK`]), de-duplicate, re-score
//! with the true cost, keep the best [`QueryParams::keep`], refine each with
//! [`super::local::minimize_box`] (task coordinates frozen by equal bounds), and return them
//! sorted by cost; with [`QueryParams::diversity`], one solution per distinct mode.

use super::local::{minimize_box, LocalParams, Objective};
use super::optima::extrema;
use super::search::{top_k, SearchParams};
use crate::cross::{cross_on_domain, CrossParams, CrossReport, Observer};
use crate::domain::{Axis, Domain, Interp};
use crate::error::{Error, Result};
use crate::func::BatchFn;
use crate::io::Model;
use crate::sample::{SampleParams, TtDistribution};
use crate::tt::TensorTrain;
use rayon::prelude::*;
use std::fmt;
use std::sync::Arc;
use std::time::Instant;

/// How a cost becomes an unnormalized density (monotonically non-increasing).
#[derive(Clone)]
pub enum Transform {
    /// `P = exp(-beta C^2)`, the thesis's choice for the B.1 benchmarks (needs `C >= 0`).
    ExpNegSquared {
        /// Scale `beta > 0`.
        beta: f64,
    },
    /// `P = exp(-beta C)`.
    ExpNeg {
        /// Scale `beta > 0`.
        beta: f64,
    },
    /// The user's own map; `name` is what model files record.
    Custom {
        /// A short description, stored in model metadata.
        name: String,
        /// The map from a cost value to a density value.
        f: Arc<dyn Fn(f64) -> f64 + Send + Sync>,
    },
}

impl fmt::Debug for Transform {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.describe())
    }
}

impl Default for Transform {
    fn default() -> Self {
        Transform::ExpNegSquared { beta: 1.0 }
    }
}

impl Transform {
    /// Apply to one cost value.
    #[inline]
    pub fn apply(&self, c: f64) -> f64 {
        match self {
            Transform::ExpNegSquared { beta } => (-beta * c * c).exp(),
            Transform::ExpNeg { beta } => (-beta * c).exp(),
            Transform::Custom { f, .. } => f(c),
        }
    }

    /// A one-line description (`exp(-1*C^2)`), as stored in model files.
    pub fn describe(&self) -> String {
        match self {
            Transform::ExpNegSquared { beta } => format!("exp(-{beta}*C^2)"),
            Transform::ExpNeg { beta } => format!("exp(-{beta}*C)"),
            Transform::Custom { name, .. } => name.clone(),
        }
    }

    fn validate(&self) -> Result<()> {
        match self {
            Transform::ExpNegSquared { beta } | Transform::ExpNeg { beta } => {
                if !(beta.is_finite() && *beta > 0.0) {
                    return Err(Error::param(
                        "beta",
                        format!("the transform scale must be finite and > 0, got {beta}"),
                    ));
                }
                Ok(())
            }
            Transform::Custom { .. } => Ok(()),
        }
    }
}

/// A cost seen through a [`Transform`]: the density that cross approximates.
pub struct Density<'a> {
    cost: &'a dyn BatchFn,
    transform: &'a Transform,
}

impl<'a> Density<'a> {
    /// `transform(cost(x))`.
    pub fn new(cost: &'a dyn BatchFn, transform: &'a Transform) -> Self {
        Density { cost, transform }
    }
}

impl BatchFn for Density<'_> {
    fn ndim(&self) -> usize {
        self.cost.ndim()
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        self.cost.eval_points(x, out)?;
        for v in out.iter_mut() {
            *v = self.transform.apply(*v);
        }
        Ok(())
    }
}

/// Default number of nodes per resizable axis after refinement.
pub const DEFAULT_FINE_NODES: usize = 500;

/// Parameters of the offline phase.
#[derive(Clone, Debug)]
pub struct BuildParams {
    /// Number of leading task axes (`0..task_dims`); may be 0.
    pub task_dims: usize,
    /// Cost-to-density map.
    pub transform: Transform,
    /// TT-cross parameters.
    pub cross: CrossParams,
    /// Nodes per resizable axis after refinement (`None`: keep the coarse grid). Axes that
    /// already have at least this many nodes are kept.
    pub fine_nodes: Option<usize>,
    /// Interpolation used to refine the cores.
    pub refine_interp: Interp,
    /// Normalize to `[0, 1]` (4.3.4).
    pub normalize: bool,
    /// Beam of the extrema search used by the normalization.
    pub extrema_beam: usize,
}

impl Default for BuildParams {
    fn default() -> Self {
        BuildParams {
            task_dims: 0,
            transform: Transform::default(),
            cross: CrossParams::default(),
            fine_nodes: Some(DEFAULT_FINE_NODES),
            refine_interp: Interp::Linear,
            normalize: true,
            extrema_beam: 100,
        }
    }
}

impl BuildParams {
    /// Sets [`BuildParams::task_dims`].
    pub fn task_dims(mut self, k: usize) -> Self {
        self.task_dims = k;
        self
    }
    /// Sets [`BuildParams::transform`].
    pub fn transform(mut self, t: Transform) -> Self {
        self.transform = t;
        self
    }
    /// Sets [`BuildParams::cross`].
    pub fn cross(mut self, c: CrossParams) -> Self {
        self.cross = c;
        self
    }
    /// Sets [`BuildParams::fine_nodes`].
    pub fn fine_nodes(mut self, n: Option<usize>) -> Self {
        self.fine_nodes = n;
        self
    }
    /// Sets [`BuildParams::refine_interp`].
    pub fn refine_interp(mut self, i: Interp) -> Self {
        self.refine_interp = i;
        self
    }
    /// Sets [`BuildParams::normalize`].
    pub fn normalize(mut self, on: bool) -> Self {
        self.normalize = on;
        self
    }
}

/// What the offline phase did.
#[derive(Clone, Debug)]
pub struct BuildReport {
    /// The cross run.
    pub cross: CrossReport,
    /// Seconds for cross, refinement and normalization together.
    pub seconds: f64,
    /// Density range `[min, max]` found on the grid before normalization.
    pub density_range: (f64, f64),
}

impl fmt::Display for BuildReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}; density range [{:.3e}, {:.3e}]; built in {:.3} s",
            self.cross, self.density_range.0, self.density_range.1, self.seconds
        )
    }
}

/// A TTGO model: the density TT on its domain, with the first `task_dims` axes the task.
#[derive(Clone, Debug)]
pub struct TtgoModel {
    tt: TensorTrain,
    domain: Domain,
    task_dims: usize,
    transform: String,
    label: String,
}

const META_TASK_DIMS: &str = "ttgo.task_dims";
const META_TRANSFORM: &str = "ttgo.transform";
const META_LABEL: &str = "ttgo.label";

impl TtgoModel {
    /// The offline phase: cross of `transform(cost)` on `coarse`, refinement, normalization.
    /// `label` names the cost in model files and reports.
    ///
    /// # Errors
    /// Parameter errors before any evaluation (task dims, transform, cross parameters); the
    /// cost's errors; a density that is zero on the whole grid.
    pub fn build(
        cost: &dyn BatchFn,
        coarse: &Domain,
        params: &BuildParams,
        label: &str,
        observer: Option<&mut dyn Observer>,
    ) -> Result<(TtgoModel, BuildReport)> {
        let start = Instant::now();
        let d = coarse.ndim();
        if cost.ndim() != d {
            return Err(Error::shape(format!(
                "the cost has {} variables but the domain has {d} axes",
                cost.ndim()
            )));
        }
        if params.task_dims >= d {
            return Err(Error::param(
                "task_dims",
                format!("must leave at least one decision axis: 0..={} for {d} axes, got {}", d - 1, params.task_dims),
            ));
        }
        params.transform.validate()?;
        if let Some(n) = params.fine_nodes {
            if n < 2 {
                return Err(Error::param("fine_nodes", format!("must be at least 2, got {n}")));
            }
        }
        let density = Density::new(cost, &params.transform);
        let (mut tt, cross_report) = cross_on_domain(coarse, &density, &params.cross, observer)?;
        let mut domain = coarse.clone();
        if let Some(n) = params.fine_nodes {
            let modes: Vec<usize> = coarse
                .axes()
                .iter()
                .map(|a| match a {
                    Axis::Discrete(_) | Axis::Points(_) => a.len(),
                    _ => a.len().max(n),
                })
                .collect();
            if modes != coarse.modes() {
                let fine = coarse.with_modes(&modes)?;
                tt = tt.refine(coarse, &fine, params.refine_interp)?;
                domain = fine;
            }
        }
        let sp = SearchParams::default()
            .beam(params.extrema_beam.max(1))
            .continuous(Some(continuous_axes(&domain)));
        let ext = extrema(&tt, &sp)?;
        let range = (ext.min.value, ext.max.value);
        if !(range.1 > 0.0) {
            return Err(Error::param(
                "cost",
                format!(
                    "the density {} is not positive anywhere on the grid (largest value {:e}): \
                     rescale the cost or use a smaller beta",
                    params.transform.describe(),
                    range.1
                ),
            ));
        }
        if params.normalize && range.1 > range.0 {
            // 4.3.4 with target range [0, 1]: (P - p_min) / (p_max - p_min).
            tt = tt
                .add_scalar(-range.0)
                .scale(1.0 / (range.1 - range.0));
        }
        let model = TtgoModel {
            tt,
            domain,
            task_dims: params.task_dims,
            transform: params.transform.describe(),
            label: label.to_string(),
        };
        let report = BuildReport {
            cross: cross_report,
            seconds: start.elapsed().as_secs_f64(),
            density_range: range,
        };
        Ok((model, report))
    }

    /// A model from an existing density TT (for instance one combined part by part with
    /// [`super::hier`]), with the first `task_dims` axes the task.
    ///
    /// # Errors
    /// Mismatched modes and domain; `task_dims >= ndim`.
    pub fn from_parts(tt: TensorTrain, domain: Domain, task_dims: usize, label: &str) -> Result<Self> {
        let model = Model::new(tt, domain)?;
        let d = model.tt.ndim();
        if task_dims >= d {
            return Err(Error::param(
                "task_dims",
                format!("must leave at least one decision axis: 0..={} for {d} axes, got {task_dims}", d - 1),
            ));
        }
        Ok(TtgoModel {
            tt: model.tt,
            domain: model.domain,
            task_dims,
            transform: "given".into(),
            label: label.to_string(),
        })
    }

    /// The density TT.
    pub fn tt(&self) -> &TensorTrain {
        &self.tt
    }
    /// Its domain.
    pub fn domain(&self) -> &Domain {
        &self.domain
    }
    /// Number of leading task axes.
    pub fn task_dims(&self) -> usize {
        self.task_dims
    }
    /// Number of decision axes.
    pub fn decision_dims(&self) -> usize {
        self.domain.ndim() - self.task_dims
    }
    /// The cost's label.
    pub fn label(&self) -> &str {
        &self.label
    }
    /// The transform's description.
    pub fn transform(&self) -> &str {
        &self.transform
    }

    /// As a model file (the TT, its domain, and the TTGO metadata).
    pub fn to_model(&self) -> Model {
        let mut m = Model::new(self.tt.clone(), self.domain.clone()).expect("consistent model");
        m.metadata.insert(META_TASK_DIMS.into(), self.task_dims.to_string());
        m.metadata.insert(META_TRANSFORM.into(), self.transform.clone());
        m.metadata.insert(META_LABEL.into(), self.label.clone());
        m
    }

    /// From a model file written by [`TtgoModel::to_model`]; a plain model (no TTGO metadata)
    /// needs `task_dims` from the caller, which otherwise must agree with the file.
    ///
    /// # Errors
    /// [`Error::Format`] for unreadable metadata; [`Error::InvalidParam`] when `task_dims`
    /// disagrees with the file or is missing for a plain model.
    pub fn from_model(model: Model, task_dims: Option<usize>) -> Result<Self> {
        let stored = match model.metadata.get(META_TASK_DIMS) {
            Some(s) => Some(s.parse::<usize>().map_err(|_| {
                Error::Format(format!("metadata {META_TASK_DIMS} = '{s}' is not a count"))
            })?),
            None => None,
        };
        let k = match (stored, task_dims) {
            (Some(a), Some(b)) if a != b => {
                return Err(Error::param(
                    "task_dims",
                    format!("the model was built with {a} task axes, not {b}"),
                ))
            }
            (Some(a), _) => a,
            (None, Some(b)) => b,
            (None, None) => {
                return Err(Error::param(
                    "task_dims",
                    "this model file has no TTGO metadata: give the number of task axes",
                ))
            }
        };
        let label = model.metadata.get(META_LABEL).cloned().unwrap_or_default();
        let transform = model
            .metadata
            .get(META_TRANSFORM)
            .cloned()
            .unwrap_or_else(|| "given".into());
        let mut m = TtgoModel::from_parts(model.tt, model.domain, k, &label)?;
        m.transform = transform;
        Ok(m)
    }

    /// Save as a model file.
    ///
    /// # Errors
    /// [`Error::Io`].
    pub fn save(&self, path: impl AsRef<std::path::Path>) -> Result<()> {
        crate::io::save(&self.to_model(), path)
    }

    /// Load a model file written by [`TtgoModel::save`].
    ///
    /// # Errors
    /// As [`crate::io::load`] and [`TtgoModel::from_model`].
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Self> {
        TtgoModel::from_model(crate::io::load(path)?, None)
    }
}

fn continuous_axes(domain: &Domain) -> Vec<bool> {
    domain.axes().iter().map(|a| !a.is_discrete()).collect()
}

/// How candidates are generated from the conditioned model.
#[derive(Clone, Debug, PartialEq)]
pub enum SearchMethod {
    /// Prioritized sampling (Algorithm 4): `samples` draws with priority `alpha` in [0, 1).
    Sample {
        /// Sample priority; 0 is exact sampling.
        alpha: f64,
        /// Number of samples `N`.
        samples: usize,
        /// Seed.
        seed: u64,
    },
    /// Deterministic top-k search (Algorithm 5).
    TopK {
        /// Candidates returned by the search.
        k: usize,
        /// Beam width `N >= k`.
        beam: usize,
    },
}

/// Parameters of one online query.
#[derive(Clone, Debug)]
pub struct QueryParams {
    /// Candidate generation.
    pub search: SearchMethod,
    /// How many re-scored candidates to keep (and refine).
    pub keep: usize,
    /// Refine with the local solver.
    pub refine: bool,
    /// Local solver parameters.
    pub local: LocalParams,
    /// With `Some(radius)`, solutions closer than `radius` (in box-normalized coordinates,
    /// each decision axis scaled to [0, 1], max-norm) to a better one are dropped: one
    /// solution per distinct mode.
    pub diversity: Option<f64>,
    /// Interpolation used to condition on task values between nodes.
    pub interp: Interp,
}

impl Default for QueryParams {
    fn default() -> Self {
        QueryParams {
            search: SearchMethod::TopK { k: 10, beam: 100 },
            keep: 10,
            refine: true,
            local: LocalParams::default(),
            diversity: None,
            interp: Interp::Linear,
        }
    }
}

impl QueryParams {
    /// Sets [`QueryParams::search`].
    pub fn search(mut self, s: SearchMethod) -> Self {
        self.search = s;
        self
    }
    /// Sets [`QueryParams::keep`].
    pub fn keep(mut self, k: usize) -> Self {
        self.keep = k;
        self
    }
    /// Sets [`QueryParams::refine`].
    pub fn refine(mut self, on: bool) -> Self {
        self.refine = on;
        self
    }
    /// Sets [`QueryParams::diversity`].
    pub fn diversity(mut self, radius: Option<f64>) -> Self {
        self.diversity = radius;
        self
    }

    fn validate(&self) -> Result<()> {
        match self.search {
            SearchMethod::Sample { alpha, samples, .. } => {
                if !(0.0..1.0).contains(&alpha) {
                    return Err(Error::param(
                        "alpha",
                        format!("the sample priority must be in [0, 1), got {alpha}"),
                    ));
                }
                if samples == 0 {
                    return Err(Error::param("samples", "must be at least 1"));
                }
            }
            SearchMethod::TopK { k, beam } => {
                if k == 0 {
                    return Err(Error::param("k", "the number of candidates must be at least 1"));
                }
                if beam < k {
                    return Err(Error::param(
                        "beam",
                        format!("the beam ({beam}) must be at least k ({k})"),
                    ));
                }
            }
        }
        if self.keep == 0 {
            return Err(Error::param("keep", "must keep at least one solution"));
        }
        if let Some(r) = self.diversity {
            if !(r.is_finite() && r >= 0.0) {
                return Err(Error::param(
                    "diversity",
                    format!("the mode radius must be finite and >= 0, got {r}"),
                ));
            }
        }
        Ok(())
    }
}

/// One solution of a query.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// Decision variables (task axes excluded).
    pub x: Vec<f64>,
    /// True cost at `x` (after refinement, if any).
    pub cost: f64,
    /// The candidate before refinement.
    pub initial_x: Vec<f64>,
    /// True cost of the candidate before refinement.
    pub initial_cost: f64,
}

/// What a query returns.
#[derive(Clone, Debug)]
pub struct QueryReport {
    /// Solutions sorted by cost, best first.
    pub solutions: Vec<Solution>,
    /// Distinct candidates the search produced.
    pub candidates: usize,
    /// Seconds spent conditioning.
    pub condition_seconds: f64,
    /// Seconds spent in the TT search.
    pub search_seconds: f64,
    /// Seconds spent re-scoring with the true cost.
    pub rescore_seconds: f64,
    /// Seconds spent refining.
    pub refine_seconds: f64,
    /// Seconds for the whole query.
    pub seconds: f64,
}

impl fmt::Display for QueryReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} solutions from {} candidates; best cost {}; {:.3} ms (condition {:.3}, search \
             {:.3}, re-score {:.3}, refine {:.3})",
            self.solutions.len(),
            self.candidates,
            self.solutions
                .first()
                .map_or("-".to_string(), |s| format!("{:.6e}", s.cost)),
            1e3 * self.seconds,
            1e3 * self.condition_seconds,
            1e3 * self.search_seconds,
            1e3 * self.rescore_seconds,
            1e3 * self.refine_seconds
        )
    }
}

impl TtgoModel {
    /// Condition on the task values: the decision-axis TT and its domain. With no task
    /// axes, the model itself.
    ///
    /// # Errors
    /// Wrong number of task values; values outside the task axes' domain.
    pub fn condition(&self, task: &[f64], interp: Interp) -> Result<(TensorTrain, Domain)> {
        if task.len() != self.task_dims {
            return Err(Error::shape(format!(
                "{} task values given, the model has {} task axes",
                task.len(),
                self.task_dims
            )));
        }
        if self.task_dims == 0 {
            return Ok((self.tt.clone(), self.domain.clone()));
        }
        let fixed: Vec<(usize, f64)> = task.iter().copied().enumerate().collect();
        self.tt.condition(&self.domain, &fixed, interp)
    }

    /// Candidate decision multi-indices for one task, de-duplicated (row-major, `count x
    /// decision_dims`), and the decision domain.
    ///
    /// # Errors
    /// As [`TtgoModel::condition`]; search parameter errors.
    pub fn candidates(
        &self,
        task: &[f64],
        params: &QueryParams,
    ) -> Result<(Vec<usize>, Domain, f64, f64)> {
        params.validate()?;
        let t0 = Instant::now();
        let (tt, dom) = self.condition(task, params.interp)?;
        let t1 = Instant::now();
        let m = tt.ndim();
        let mut idx: Vec<usize> = match params.search {
            SearchMethod::Sample {
                alpha,
                samples,
                seed,
            } => {
                let dist = TtDistribution::squared(&tt)?;
                dist.sample(samples, &SampleParams::default().alpha(alpha).seed(seed))?
            }
            SearchMethod::TopK { k, beam } => {
                let sp = SearchParams::default()
                    .beam(beam)
                    .top_k(k)
                    .continuous(Some(continuous_axes(&dom)));
                top_k(&tt, &sp)?
                    .into_iter()
                    .flat_map(|c| c.idx)
                    .collect()
            }
        };
        dedup_rows(&mut idx, m);
        let t2 = Instant::now();
        Ok((
            idx,
            dom,
            (t1 - t0).as_secs_f64(),
            (t2 - t1).as_secs_f64(),
        ))
    }

    /// The online phase for one task value (see the module docs). `cost` is the true cost
    /// over the full variable vector `task ++ decision`, with its gradient (see
    /// [`super::local`] for gradient adapters: user-given, dual numbers, finite differences).
    ///
    /// # Errors
    /// As [`TtgoModel::candidates`]; a cost of the wrong dimension; the local solver's
    /// errors (a non-finite cost at a candidate).
    pub fn query(
        &self,
        task: &[f64],
        cost: &dyn Objective,
        params: &QueryParams,
    ) -> Result<QueryReport> {
        let start = Instant::now();
        let d = self.domain.ndim();
        if cost.ndim() != d {
            return Err(Error::shape(format!(
                "the cost has {} variables but the model has {d} axes",
                cost.ndim()
            )));
        }
        let (idx, dom, condition_seconds, search_seconds) = self.candidates(task, params)?;
        let m = dom.ndim();
        let count = idx.len() / m.max(1);
        let t_rescore = Instant::now();
        // Full points task ++ decision, re-scored in parallel.
        let full: Vec<Vec<f64>> = (0..count)
            .map(|c| {
                let mut x = Vec::with_capacity(d);
                x.extend_from_slice(task);
                x.extend(
                    idx[c * m..(c + 1) * m]
                        .iter()
                        .enumerate()
                        .map(|(k, &i)| dom.nodes(k)[i]),
                );
                x
            })
            .collect();
        let costs: Vec<f64> = full.par_iter().map(|x| cost.value(x)).collect();
        let mut order: Vec<usize> = (0..count).filter(|&c| !costs[c].is_nan()).collect();
        order.sort_by(|&a, &b| costs[a].total_cmp(&costs[b]).then(a.cmp(&b)));
        order.truncate(params.keep);
        let rescore_seconds = t_rescore.elapsed().as_secs_f64();
        let t_refine = Instant::now();
        let (lower, upper) = self.bounds(task);
        let mut solutions: Vec<Solution> = order
            .par_iter()
            .map(|&c| -> Result<Solution> {
                let x0 = &full[c];
                let (x, value) = if params.refine {
                    let r = minimize_box(cost, x0, &lower, &upper, &params.local)?;
                    if r.value <= costs[c] {
                        (r.x, r.value)
                    } else {
                        (x0.clone(), costs[c])
                    }
                } else {
                    (x0.clone(), costs[c])
                };
                Ok(Solution {
                    x: x[self.task_dims..].to_vec(),
                    cost: value,
                    initial_x: x0[self.task_dims..].to_vec(),
                    initial_cost: costs[c],
                })
            })
            .collect::<Result<Vec<_>>>()?;
        solutions.sort_by(|a, b| a.cost.total_cmp(&b.cost));
        let scale: Vec<f64> = (self.task_dims..d)
            .map(|k| {
                let (lo, hi) = self.domain.axis(k).bounds();
                if hi > lo {
                    1.0 / (hi - lo)
                } else {
                    1.0
                }
            })
            .collect();
        let radius = params.diversity.unwrap_or(1e-9);
        let mut kept: Vec<Solution> = Vec::with_capacity(solutions.len());
        for s in solutions {
            let close = kept.iter().any(|k| {
                k.x.iter()
                    .zip(&s.x)
                    .zip(&scale)
                    .all(|((a, b), w)| ((a - b) * w).abs() <= radius)
            });
            if !close {
                kept.push(s);
            }
        }
        let refine_seconds = t_refine.elapsed().as_secs_f64();
        Ok(QueryReport {
            solutions: kept,
            candidates: count,
            condition_seconds,
            search_seconds,
            rescore_seconds,
            refine_seconds,
            seconds: start.elapsed().as_secs_f64(),
        })
    }

    /// Box bounds for the local solver: the task coordinates frozen (equal bounds), the
    /// decision axes their domain bounds.
    pub fn bounds(&self, task: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let d = self.domain.ndim();
        let mut lo = Vec::with_capacity(d);
        let mut hi = Vec::with_capacity(d);
        for k in 0..d {
            if k < self.task_dims {
                lo.push(task[k]);
                hi.push(task[k]);
            } else {
                let (a, b) = self.domain.axis(k).bounds();
                lo.push(a);
                hi.push(b);
            }
        }
        (lo, hi)
    }
}

/// Sort the rows of a row-major `count x m` index matrix and drop repeats.
fn dedup_rows(idx: &mut Vec<usize>, m: usize) {
    if m == 0 {
        return;
    }
    let mut rows: Vec<&[usize]> = idx.chunks_exact(m).collect();
    // Keep first occurrences in order (sampling order carries no meaning, but stability
    // makes results reproducible).
    let mut seen = std::collections::HashSet::with_capacity(rows.len());
    rows.retain(|r| seen.insert(*r));
    let out: Vec<usize> = rows.concat();
    *idx = out;
}
