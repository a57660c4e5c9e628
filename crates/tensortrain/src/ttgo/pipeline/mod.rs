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

use super::optima::extrema;
use super::search::{self, SearchParams};
use crate::cross::{CrossParams, CrossReport, Observer};
use crate::domain::{Axis, Domain, Interp};
use crate::error::{Error, Result};
use crate::func::BatchFn;
use crate::memory;
use crate::model::TtFunction;
use crate::sample::{SampleParams, TtDistribution};
use crate::tt::TensorTrain;
use std::fmt;
use std::time::Instant;
use survey::survey;
use transform::fmt_num;

mod fit;
mod survey;
mod transform;

pub use transform::{
    Density, Resolved, Transform, AUTO_BETA_LOG, MAX_LOG_DENSITY, META_BETA, META_KIND, META_OFFSET,
};

/// Refined solutions closer than this (box-normalized, max-norm) count as one: 0.1% of each
/// axis. The local solver stops within about `1e-8` of a well-conditioned minimizer, but in a
/// flat valley (a 30-D Rosenbrock) runs from different candidates stop up to `1e-4` apart
/// along it; minima closer than 0.1% of the box are one solution for any practical purpose.
pub const DEDUP_RADIUS: f64 = 1e-3;

/// Default number of nodes per resizable axis after refinement.
pub const DEFAULT_FINE_NODES: usize = 500;

/// Default relative validation tolerance of the cross inside [`TtgoModel::build`] (on uniform
/// random points): a model that proposes candidates for a local solver needs the location of
/// the modes, not six digits of the density.
pub const DEFAULT_CROSS_TOLERANCE: f64 = 1e-3;
/// Default [`BuildParams::tolerance`]: 1% relative error where the density is high.
pub const DEFAULT_MODEL_TOLERANCE: f64 = 1e-2;
/// Default [`BuildParams::check_samples`].
pub const DEFAULT_CHECK_SAMPLES: usize = 256;
/// Default [`BuildParams::max_rounds`].
pub const DEFAULT_MAX_ROUNDS: usize = 3;
/// Default [`BuildParams::seed_starts`].
pub const DEFAULT_SEED_STARTS: usize = 32;
/// Default [`BuildParams::seed_samples`].
pub const DEFAULT_SEED_SAMPLES: usize = 1024;

/// Parameters of the offline phase.
#[derive(Clone, Debug)]
pub struct BuildParams {
    /// Number of leading task axes (`0..task_dims`); may be 0.
    pub task_dims: usize,
    /// Cost-to-density map (default `exp(-beta C^2)` with `beta` from the cost's scale).
    pub transform: Transform,
    /// TT-cross parameters (default: [`CrossParams::default`] with tolerance
    /// [`DEFAULT_CROSS_TOLERANCE`]).
    pub cross: CrossParams,
    /// Target relative error of the model where the density is high: on
    /// [`BuildParams::check_samples`] points drawn from the model's own distribution
    /// (`Pr ∝ P^2`, where TTGO's candidates come from). A peaked density is close to zero on
    /// most of the box, so the cross's uniform validation error says little about the modes;
    /// this one does. Above it, the points join the validation set and the pivots and the
    /// cross runs again from where it stopped (a warm start), up to
    /// [`BuildParams::max_rounds`] times.
    pub tolerance: f64,
    /// Points drawn from the model to measure [`BuildParams::tolerance`] (0: no check).
    pub check_samples: usize,
    /// Cross runs at most (`>= 1`).
    pub max_rounds: usize,
    /// Nodes per resizable axis after refinement (`None`: keep the coarse grid). Axes that
    /// already have at least this many nodes are kept. The refined model, about four times
    /// its size while it is normalized, must fit [`memory::limit`] ([`Error::TooLarge`]).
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
    /// Uniform random points drawn for pivot seeding and the cost's scale.
    pub seed_samples: usize,
}

impl Default for BuildParams {
    fn default() -> Self {
        BuildParams {
            task_dims: 0,
            transform: Transform::default(),
            cross: CrossParams::default().tolerance(DEFAULT_CROSS_TOLERANCE),
            tolerance: DEFAULT_MODEL_TOLERANCE,
            check_samples: DEFAULT_CHECK_SAMPLES,
            max_rounds: DEFAULT_MAX_ROUNDS,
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
    fn validate(&self, d: usize) -> Result<()> {
        check_task_dims(self.task_dims, d)?;
        self.transform.validate()?;
        if let Some(n) = self.fine_nodes {
            if n < 2 {
                return Err(Error::param(
                    "fine_nodes",
                    format!("must be at least 2, got {n}"),
                ));
            }
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(Error::param(
                "tolerance",
                format!("must be finite and > 0, got {}", self.tolerance),
            ));
        }
        if self.max_rounds == 0 {
            return Err(Error::param("max_rounds", "must be >= 1, got 0"));
        }
        Ok(())
    }
}

/// What the offline phase did.
#[derive(Clone, Debug)]
pub struct BuildReport {
    /// The last cross run.
    pub cross: CrossReport,
    /// Cross runs (1 + the warm-started reruns after a failed accuracy check).
    pub rounds: usize,
    /// Distinct cost evaluations of all cross runs together.
    pub cross_evals: usize,
    /// Relative error of the model on points drawn from its own distribution (where the
    /// density is high; NaN when the check is off), see [`BuildParams::tolerance`].
    pub model_error: f64,
    /// The transform in use, with its scale (`exp(-0.04*C)`).
    pub transform: String,
    /// What the build chose and why (the scale `beta`, a switched transform...), for people.
    pub notes: Vec<String>,
    /// Seconds for the whole build.
    pub seconds: f64,
    /// Density range `[min, max]` found on the grid before normalization.
    pub density_range: (f64, f64),
    /// Cost evaluations spent on the survey and pivot seeding (not in `cross_evals`).
    pub seed_evals: usize,
    /// Initial pivots the seeding gave cross.
    pub seed_pivots: usize,
}

impl BuildReport {
    /// Whether the model reached [`BuildParams::tolerance`] where the density is high.
    pub fn accurate(&self, tolerance: f64) -> bool {
        self.model_error <= tolerance
    }
}

impl fmt::Display for BuildReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = &self.cross;
        writeln!(
            f,
            "model: P = {} as a TT of ranks {:?}, from {} cost evaluations ({} for the survey) \
             in {:.2} s",
            self.transform,
            c.ranks,
            self.cross_evals + self.seed_evals,
            self.seed_evals,
            self.seconds
        )?;
        if self.model_error.is_nan() {
            write!(
                f,
                "accuracy: {} relative error on random points of the box",
                pct(c.validation_error)
            )?;
        } else {
            write!(
                f,
                "accuracy: {} relative error where the density is high (points drawn from the \
                 model), {} on random points of the box",
                pct(self.model_error),
                pct(c.validation_error)
            )?;
        }
        if self.rounds > 1 {
            write!(f, "; {} cross runs", self.rounds)?;
        }
        let (lo, hi) = self.density_range;
        if hi > 0.0 && lo < -1e-3 * hi {
            write!(
                f,
                "\nnote: the model dips to {} of its peak in places (approximation error; \
                 sampling and search use P^2, where such dips weigh little)",
                pct(lo / hi)
            )?;
        }
        for n in &self.notes {
            write!(f, "\nnote: {n}")?;
        }
        Ok(())
    }
}

/// A ratio as a percentage with two significant digits (`0.41%`, `12%`).
fn pct(r: f64) -> String {
    if !r.is_finite() {
        return format!("{r}");
    }
    let p = 100.0 * r;
    if p.abs() >= 10.0 {
        format!("{p:.0}%")
    } else if p.abs() >= 1.0 {
        format!("{p:.1}%")
    } else if p.abs() >= 1e-3 {
        let digits = (1 - p.abs().log10().floor() as i32).max(0) as usize;
        format!("{p:.digits$}%")
    } else {
        format!("{p:.1e}%")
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
    /// The built-in transform of the build, when known (compares densities of solutions).
    transform: Option<Resolved>,
    /// `Pr ∝ P^2` of the whole model, made at the first sampling query and kept: queries
    /// sample it with the task axes fixed in place ([`TtDistribution::sample_conditioned`]),
    /// without copying the model.
    dist: std::sync::OnceLock<crate::sample::TtDistribution>,
    /// `Pr ∝ max(P, 0)` ([`TtDistribution::linear_clamped`]), made at the first query that
    /// asks for it ([`QueryParams::density`]).
    dist_linear: std::sync::OnceLock<crate::sample::TtDistribution>,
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
        params.validate(d)?;
        params.cross.validate(&coarse.modes())?;
        let seeds = survey(cost, coarse, params)?;
        let (seed_evals, seed_pivots) = (seeds.evals, seeds.pivots.len());
        // Known good points (the survey's polished seeds and the caller's starting pivots),
        // where the model is checked if the search for its maximum finds nothing positive.
        let mut anchors = seeds.pivots.clone();
        anchors.extend(params.cross.init_pivots.iter().cloned());
        let fit::Fit {
            mut tt,
            report: cross_report,
            model_error,
            rounds,
            cross_evals,
            resolved,
            notes,
        } = fit::fit(cost, coarse, params, seeds, observer)?;
        // The model's largest value at the anchors, on the coarse grid (a refinement below
        // interpolates between nodes and keeps the nodes' values).
        // (Both kinds are multi-indices of the coarse grid: the survey makes them there and
        // the cross's parameter check has bounded the caller's.)
        let anchor_max = anchors
            .iter()
            .map(|p| tt.eval(p))
            .filter(|v| v.is_finite())
            .fold(f64::NEG_INFINITY, f64::max);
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
                // The refined TT, and while its extrema are found its right-orthogonal copy,
                // the QR factors of its largest core (about four times its entries) and the
                // search's beam over the fine axes.
                let r = tt.ranks();
                let entries = modes.iter().enumerate().fold(0usize, |t, (k, &n)| {
                    t.saturating_add(memory::bytes(&[r[k], n, r[k + 1]]))
                });
                let beam = search::beam::workspace_bytes(&modes, r, 0, params.extrema_beam);
                memory::check(
                    "fine_nodes",
                    memory::bytes(&[entries, 8, 4]).saturating_add(beam),
                )?;
                let fine = coarse.with_modes(&modes)?;
                tt = tt.refine(coarse, &fine, params.refine_interp)?;
                domain = fine;
            }
        }
        let sp = SearchParams::default()
            .beam(params.extrema_beam.max(1))
            .continuous(Some(continuous_axes(&domain)));
        let ext = extrema(&tt, &sp)?;
        let mut range = (ext.min.value, ext.max.value);
        let mut notes = notes;
        if (range.1.is_nan() || range.1 <= 0.0) && anchor_max > 0.0 {
            // The search can miss the maximum: when the model's negative lobes (approximation
            // error) are far larger than its peak, the first search of 4.3.3 finds the
            // lobe, and the second, for the largest `|P - min|`, sees a nearly constant
            // tensor. The anchors lie where the density is high.
            notes.push(format!(
                "the search for the model's maximum found {:e}; the model is normalized by its \
                 largest value at the {} seed points instead ({:e})",
                range.1,
                anchors.len(),
                anchor_max
            ));
            range.1 = anchor_max;
            range.0 = range.0.min(anchor_max);
        }
        if range.1.is_nan() || range.1 <= 0.0 {
            let at_anchors = if anchors.is_empty() {
                String::new()
            } else if anchor_max.is_finite() {
                format!(
                    ", largest at the {} seed points {anchor_max:e}",
                    anchors.len()
                )
            } else {
                format!(", none of the {} seed points finite", anchors.len())
            };
            return Err(Error::param(
                "cost",
                format!(
                    "the density {} is not positive anywhere on the grid (largest value found \
                     {:e}{at_anchors}): rescale the cost or use a smaller beta",
                    resolved.describe(),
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
        if model_error > params.tolerance {
            notes.push(format!(
                "the model did not reach its tolerance ({} where the density is high, target \
                 {}) at ranks up to {}: the density may be too flat or too sharp for that \
                 rank. Queries still refine their candidates on the true cost, but consider \
                 a higher --max-rank, or another --beta (now {}): smaller for broader modes \
                 (lower rank when the modes move with the task), larger for sharp, separated \
                 modes",
                pct(model_error),
                pct(params.tolerance),
                cross_report.ranks.iter().max().copied().unwrap_or(1),
                fmt_num(resolved.beta())
            ));
        }
        let mut f = TtFunction::new(tt, domain)?;
        for (k, v) in resolved.meta() {
            f.set_meta(k, v)?;
        }
        let f = f
            .with_meta(META_TRANSFORM, resolved.describe())?
            .with_meta(META_LABEL, label)?;
        let model = TtgoModel::new(f, params.task_dims)?;
        let report = BuildReport {
            cross: cross_report,
            rounds,
            cross_evals,
            model_error,
            transform: resolved.describe().to_string(),
            notes,
            seconds: start.elapsed().as_secs_f64(),
            density_range: range,
            seed_evals,
            seed_pivots,
        };
        Ok((model, report))
    }

    /// A model from a density function (for instance one combined part by part with
    /// [`super::hier`]), with the first `task_dims` axes the task. The function is brought to
    /// right-orthogonal form and its metadata records `task_dims`.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] if `task_dims >= ndim`, or for a model with basis axes.
    pub fn new(mut f: TtFunction, task_dims: usize) -> Result<Self> {
        check_task_dims(task_dims, f.ndim())?;
        if let Some(k) = f.domain().axes().iter().position(|a| a.is_basis()) {
            return Err(Error::param(
                "model",
                format!(
                    "axis {k} is a basis axis: TTGO conditions, samples and searches on nodes; \
                     project the model onto nodes first (TtFunction::projected)"
                ),
            ));
        }
        f.set_meta(META_TASK_DIMS, task_dims.to_string())?;
        f.orthogonalize_right();
        let transform = Resolved::from_meta(&f);
        Ok(TtgoModel {
            f,
            task_dims,
            transform,
            dist: std::sync::OnceLock::new(),
            dist_linear: std::sync::OnceLock::new(),
        })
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
    /// The transform with its scale, when the model was built by [`TtgoModel::build`].
    pub fn resolved_transform(&self) -> Option<&Resolved> {
        self.transform.as_ref()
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

pub(super) fn continuous_axes(domain: &Domain) -> Vec<bool> {
    domain.axes().iter().map(|a| !a.is_discrete()).collect()
}

mod query;
mod query_types;
pub use query_types::*;

#[cfg(test)]
mod tests;

/// The model's relative error on `m` points drawn from its own squared distribution (on the
/// grid it was built on), and those points (row-major multi-indices).
fn check_model(
    tt: &TensorTrain,
    domain: &Domain,
    density: &Density<'_>,
    m: usize,
    seed: u64,
) -> Result<(f64, Vec<usize>)> {
    let dist = match TtDistribution::squared(tt) {
        Ok(dist) => dist,
        // A zero TT: nothing to draw from, and nothing right.
        Err(_) => return Ok((1.0, Vec::new())),
    };
    let idx = dist.sample(m, &SampleParams::default().seed(seed))?;
    let d = domain.ndim();
    let mut x = vec![0.0; idx.len()];
    for (xs, is) in x.chunks_exact_mut(d).zip(idx.chunks_exact(d)) {
        domain.point_into(is, xs);
    }
    let mut want = vec![0.0; m];
    density.eval_points(&x, &mut want)?;
    let got = tt.try_eval_batch(&idx)?;
    let num: f64 = want.iter().zip(&got).map(|(a, b)| (a - b) * (a - b)).sum();
    let den: f64 = want.iter().map(|a| a * a).sum();
    let err = if den > 0.0 { (num / den).sqrt() } else { 1.0 };
    Ok((err, idx))
}

setters!(BuildParams {
    task_dims: usize,
    transform: Transform,
    cross: CrossParams,
    tolerance: f64,
    max_rounds: usize,
    fine_nodes: Option<usize>,
    refine_interp: Interp,
    seed_starts: usize,
    normalize: bool,
});
