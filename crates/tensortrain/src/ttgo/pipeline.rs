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
//! the cores ([`TensorTrain::refine`], 2.5.2), and scaling so that the largest value (found by
//! [`super::optima::extrema`]) is 1; the shift of 4.3.4 to `[0, 1]` is available
//! ([`BuildParams::normalize`]) but off by default, because it raises the floor of `P^2`.
//!
//! # Online
//!
//! [`TtgoModel::query`]: condition on the task values (interpolated, [`crate::sample`]),
//! generate candidates by prioritized sampling (Algorithm 4, [`SearchMethod::Sample`]) or the
//! deterministic top-k search (Algorithm 5, [`SearchMethod::TopK`]), de-duplicate, re-score
//! with the true cost, keep the best [`QueryParams::keep`], refine each with
//! [`super::local::minimize_box`] (task coordinates frozen by equal bounds), and return them
//! sorted by cost; with [`QueryParams::diversity`], one solution per distinct mode.

use super::local::{minimize_box, FiniteDiff, LocalParams};
use super::optima::extrema;
use super::search::SearchParams;
use crate::cross::{cross_on_domain, CrossParams, CrossReport, Observer};
use crate::domain::{Axis, Domain, Interp};
use crate::error::{Error, Result};
use crate::func::BatchFn;
use crate::model::TtFunction;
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

/// Solutions closer than this (box-normalized, max-norm) count as the same point when
/// [`QueryParams::diversity`] is `None`: the local solver stops within about `1e-8` of a
/// minimizer, so two runs converging to one minimum differ by less.
pub const DEDUP_RADIUS: f64 = 1e-6;

/// Default number of nodes per resizable axis after refinement.
pub const DEFAULT_FINE_NODES: usize = 500;

/// Default relative validation tolerance of the cross inside [`TtgoModel::build`]: a model
/// that proposes candidates for a local solver needs the location of the modes, not six
/// digits of the density.
pub const DEFAULT_CROSS_TOLERANCE: f64 = 1e-3;
/// Default [`BuildParams::seed_starts`].
pub const DEFAULT_SEED_STARTS: usize = 32;
/// Default [`BuildParams::seed_samples`].
pub const DEFAULT_SEED_SAMPLES: usize = 1024;
/// Evaluation budget of each local run of the pivot seeding.
const SEED_LOCAL_EVALS: usize = 20_000;
/// Validation points added around each seed pivot.
const SEED_VALIDATION: usize = 64;

/// Parameters of the offline phase.
#[derive(Clone, Debug)]
pub struct BuildParams {
    /// Number of leading task axes (`0..task_dims`); may be 0.
    pub task_dims: usize,
    /// Cost-to-density map.
    pub transform: Transform,
    /// TT-cross parameters (default: [`CrossParams::default`] with tolerance
    /// [`DEFAULT_CROSS_TOLERANCE`]).
    pub cross: CrossParams,
    /// Nodes per resizable axis after refinement (`None`: keep the coarse grid). Axes that
    /// already have at least this many nodes are kept.
    pub fine_nodes: Option<usize>,
    /// Interpolation used to refine the cores.
    pub refine_interp: Interp,
    /// Shift and scale to `[0, 1]` (4.3.4), which makes the model nonnegative on the grid (as
    /// `Pr ∝ P` needs). Off by default: for the squared distribution `Pr ∝ P^2` that TTGO
    /// samples and searches, the shift lifts the whole floor of the density to
    /// `-p_min / (p_max - p_min)` (about 0.1 when cross leaves `p_min = -0.1 p_max`) and a
    /// large part of the mass then sits far from the modes; without it the model is only scaled
    /// so that its largest value is 1, and small negative lobes weigh `p_min^2` locally.
    pub normalize: bool,
    /// Beam of the extrema search used by the normalization.
    pub extrema_beam: usize,
    /// Pivot seeding: the best [`BuildParams::seed_starts`] of [`BuildParams::seed_samples`]
    /// uniform random points are polished by the local solver on the cost (finite
    /// differences, all variables free) and, snapped to the grid, become the initial pivots
    /// of cross (added to any given in [`BuildParams::cross`]). Densities like
    /// `exp(-C^2)` of a 30-D Rosenbrock are zero to machine precision at random points, so
    /// cross started from random pivots sees the zero function; 0 turns seeding off.
    pub seed_starts: usize,
    /// Uniform random points drawn for pivot seeding.
    pub seed_samples: usize,
}

impl Default for BuildParams {
    fn default() -> Self {
        BuildParams {
            task_dims: 0,
            transform: Transform::default(),
            cross: CrossParams::default().tolerance(DEFAULT_CROSS_TOLERANCE),
            fine_nodes: Some(DEFAULT_FINE_NODES),
            refine_interp: Interp::Linear,
            normalize: false,
            extrema_beam: 100,
            seed_starts: DEFAULT_SEED_STARTS,
            seed_samples: DEFAULT_SEED_SAMPLES,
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
    /// Sets [`BuildParams::seed_starts`] (0: no pivot seeding).
    pub fn seed_starts(mut self, n: usize) -> Self {
        self.seed_starts = n;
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
    /// Cost evaluations spent on pivot seeding (not counted in `cross.evals`).
    pub seed_evals: usize,
    /// Initial pivots the seeding gave cross.
    pub seed_pivots: usize,
}

impl fmt::Display for BuildReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}; {} seed pivots ({} cost evaluations); density range [{:.3e}, {:.3e}]; \
             built in {:.3} s",
            self.cross,
            self.seed_pivots,
            self.seed_evals,
            self.density_range.0,
            self.density_range.1,
            self.seconds
        )
    }
}

/// A TTGO model: the density as a [`TtFunction`] on its domain, with the first `task_dims`
/// axes the task.
///
/// The function is kept right-orthogonal ([`TtFunction::orthogonalize_right`]), so that
/// conditioning the leading task axes yields a function that sampling and the search use
/// without orthogonalizing it again at every online query. Its metadata records the task
/// axes, the transform and the cost's label, so a saved model loads with all three.
#[derive(Clone, Debug)]
pub struct TtgoModel {
    f: TtFunction,
    task_dims: usize,
}

/// Metadata key of the number of task axes.
pub const META_TASK_DIMS: &str = "ttgo.task_dims";
/// Metadata key of the transform's description.
pub const META_TRANSFORM: &str = "ttgo.transform";
/// Metadata key of the cost's label.
pub const META_LABEL: &str = "ttgo.label";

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
        check_task_dims(params.task_dims, d)?;
        params.transform.validate()?;
        if let Some(n) = params.fine_nodes {
            if n < 2 {
                return Err(Error::param(
                    "fine_nodes",
                    format!("must be at least 2, got {n}"),
                ));
            }
        }
        let density = Density::new(cost, &params.transform);
        let mut cross_params = params.cross.clone();
        let (seed_pivots, extra_validation, seed_evals) = seed_pivots(cost, coarse, params)?;
        cross_params.extra_validation.extend(extra_validation);
        let n_seed = seed_pivots.len();
        for p in seed_pivots {
            if !cross_params.init_pivots.contains(&p) {
                cross_params.init_pivots.push(p);
            }
        }
        let (mut tt, cross_report) = cross_on_domain(coarse, &density, &cross_params, observer)?;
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
        if range.1.is_nan() || range.1 <= 0.0 {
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
            tt = tt.add_scalar(-range.0).scale(1.0 / (range.1 - range.0));
        } else {
            // Scale only: the largest value becomes 1.
            tt = tt.scale(1.0 / range.1);
        }
        let f = TtFunction::new(tt, domain)?
            .with_meta(META_TRANSFORM, params.transform.describe())?
            .with_meta(META_LABEL, label)?;
        let model = TtgoModel::new(f, params.task_dims)?;
        let report = BuildReport {
            cross: cross_report,
            seconds: start.elapsed().as_secs_f64(),
            density_range: range,
            seed_evals,
            seed_pivots: n_seed,
        };
        Ok((model, report))
    }

    /// A model from a density function (for instance one combined part by part with
    /// [`super::hier`]), with the first `task_dims` axes the task. The function is brought to
    /// right-orthogonal form and its metadata records `task_dims`.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] if `task_dims >= ndim`.
    pub fn new(mut f: TtFunction, task_dims: usize) -> Result<Self> {
        check_task_dims(task_dims, f.ndim())?;
        f.set_meta(META_TASK_DIMS, task_dims.to_string())?;
        f.orthogonalize_right();
        Ok(TtgoModel { f, task_dims })
    }

    /// A model from a function read from a file: the number of task axes comes from its
    /// metadata ([`META_TASK_DIMS`]); `task_dims`, when given, must agree with it, and is
    /// required for a plain model without TTGO metadata.
    ///
    /// # Errors
    /// [`Error::Format`] for unreadable metadata; [`Error::InvalidParam`] when `task_dims`
    /// disagrees with the file or is missing for a plain model.
    pub fn from_function(f: TtFunction, task_dims: Option<usize>) -> Result<Self> {
        let stored = match f.meta(META_TASK_DIMS) {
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
        TtgoModel::new(f, k)
    }

    /// The density function (right-orthogonal, with the TTGO metadata).
    pub fn function(&self) -> &TtFunction {
        &self.f
    }
    /// The density function, taken out.
    pub fn into_function(self) -> TtFunction {
        self.f
    }
    /// The density TT.
    pub fn tt(&self) -> &TensorTrain {
        self.f.tt()
    }
    /// Its domain.
    pub fn domain(&self) -> &Domain {
        self.f.domain()
    }
    /// Number of leading task axes.
    pub fn task_dims(&self) -> usize {
        self.task_dims
    }
    /// Number of decision axes.
    pub fn decision_dims(&self) -> usize {
        self.f.ndim() - self.task_dims
    }
    /// The cost's label (empty when unknown).
    pub fn label(&self) -> &str {
        self.f.meta(META_LABEL).unwrap_or("")
    }
    /// The transform's description (`given` when unknown).
    pub fn transform(&self) -> &str {
        self.f.meta(META_TRANSFORM).unwrap_or("given")
    }

    /// Save as a model file (the function with its TTGO metadata).
    ///
    /// # Errors
    /// [`Error::Io`].
    pub fn save(&self, path: impl AsRef<std::path::Path>) -> Result<()> {
        self.f.save(path)
    }

    /// Load a model file written by [`TtgoModel::save`].
    ///
    /// # Errors
    /// As [`TtFunction::load`] and [`TtgoModel::from_function`].
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Self> {
        TtgoModel::from_function(TtFunction::load(path)?, None)
    }
}

fn check_task_dims(task_dims: usize, d: usize) -> Result<()> {
    if task_dims >= d {
        return Err(Error::param(
            "task_dims",
            format!(
                "must leave at least one decision axis: 0..={} for {d} axes, got {task_dims}",
                d.saturating_sub(1)
            ),
        ));
    }
    Ok(())
}

/// Seed pivots, validation points around them, and the cost evaluations spent.
type Seeds = (Vec<Vec<usize>>, Vec<Vec<usize>>, usize);

/// Pivot seeding (see [`BuildParams::seed_starts`]): grid multi-indices of locally polished
/// low-cost points, and the cost evaluations spent.
fn seed_pivots(cost: &dyn BatchFn, domain: &Domain, params: &BuildParams) -> Result<Seeds> {
    use rand::{Rng, SeedableRng};
    if params.seed_starts == 0 || params.seed_samples == 0 {
        return Ok((Vec::new(), Vec::new(), 0));
    }
    let d = domain.ndim();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(params.cross.seed ^ 0x5eed_5eed);
    let n = params.seed_samples;
    let mut x = Vec::with_capacity(n * d);
    for _ in 0..n {
        for k in 0..d {
            let nodes = domain.nodes(k);
            let v = match domain.axis(k) {
                Axis::Discrete(_) | Axis::Points(_) => nodes[rng.random_range(0..nodes.len())],
                a => {
                    let (lo, hi) = a.bounds();
                    rng.random_range(lo..=hi)
                }
            };
            x.push(v);
        }
    }
    let mut c = vec![0.0; n];
    cost.eval_points(&x, &mut c)?;
    let mut order: Vec<usize> = (0..n).filter(|&i| c[i].is_finite()).collect();
    order.sort_by(|&a, &b| c[a].total_cmp(&c[b]).then(a.cmp(&b)));
    order.truncate(params.seed_starts);
    let lower: Vec<f64> = (0..d).map(|k| domain.axis(k).bounds().0).collect();
    let upper: Vec<f64> = (0..d)
        .map(|k| match domain.axis(k) {
            // Discrete coordinates are not polished.
            Axis::Discrete(_) | Axis::Points(_) => domain.axis(k).bounds().0,
            a => a.bounds().1,
        })
        .collect();
    let evals = std::sync::atomic::AtomicUsize::new(n);
    let point = |y: &[f64]| {
        evals.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let mut out = [0.0];
        match cost.eval_points(y, &mut out) {
            Ok(()) if out[0].is_finite() => out[0],
            _ => f64::INFINITY,
        }
    };
    let local = LocalParams::default().max_evals(SEED_LOCAL_EVALS);
    let pivots: Vec<Vec<usize>> = order
        .par_iter()
        .map(|&i| {
            let mut x0 = x[i * d..(i + 1) * d].to_vec();
            let mut lo = lower.clone();
            let mut hi = upper.clone();
            for k in 0..d {
                if matches!(domain.axis(k), Axis::Discrete(_) | Axis::Points(_)) {
                    lo[k] = x0[k];
                    hi[k] = x0[k];
                }
            }
            let obj = match FiniteDiff::new(d, &point).with_bounds(&lo, &hi) {
                Ok(o) => o,
                Err(_) => return nearest_idx(domain, &x0),
            };
            if let Ok(r) = minimize_box(&obj, &x0, &lo, &hi, &local) {
                if r.value.is_finite() {
                    x0 = r.x;
                }
            }
            nearest_idx(domain, &x0)
        })
        .collect();
    let mut unique: Vec<Vec<usize>> = Vec::with_capacity(pivots.len());
    for p in pivots {
        if !unique.contains(&p) {
            unique.push(p);
        }
    }
    // Validation points around the seeds: each seed with a few coordinates moved by up to a
    // tenth of their axis, so that the validation error sees the high-density region.
    let modes = domain.modes();
    let mut extra = Vec::with_capacity(unique.len() * (SEED_VALIDATION + 1));
    for p in &unique {
        extra.push(p.clone());
        for _ in 0..SEED_VALIDATION {
            let mut q = p.clone();
            let moves = rng.random_range(1..=(d / 4).max(1));
            for _ in 0..moves {
                let k = rng.random_range(0..d);
                let reach = (modes[k] / 10).max(1) as i64;
                let v = q[k] as i64 + rng.random_range(-reach..=reach);
                q[k] = v.clamp(0, modes[k] as i64 - 1) as usize;
            }
            extra.push(q);
        }
    }
    Ok((unique, extra, evals.into_inner()))
}

/// The multi-index of the grid node nearest to `x` on every axis (the stencil of
/// [`Interp::Nearest`]; `x` is inside the domain, the local solver keeps it there).
fn nearest_idx(domain: &Domain, x: &[f64]) -> Vec<usize> {
    (0..domain.ndim())
        .map(|k| {
            let st =
                crate::domain::axis_stencil(domain.axis(k), domain.nodes(k), x[k], Interp::Nearest);
            let i = st.pairs().next().map_or(0, |(i, _)| i);
            i
        })
        .collect()
}

pub(super) fn continuous_axes(domain: &Domain) -> Vec<bool> {
    domain.axes().iter().map(|a| !a.is_discrete()).collect()
}

#[path = "query.rs"]
mod query;
pub use query::*;

#[cfg(test)]
#[path = "pipeline_tests.rs"]
mod tests;
