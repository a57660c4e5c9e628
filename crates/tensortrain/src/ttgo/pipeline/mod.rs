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
use crate::cross::{CrossParams, Observer};
use crate::domain::{Axis, Domain, Interp};
use crate::error::{Error, Result};
use crate::func::BatchFn;
use crate::memory;
use crate::model::TtFunction;
use crate::sample::{SampleParams, TtDistribution};
use crate::tt::TensorTrain;
use std::time::Instant;
use survey::survey;
use transform::fmt_num;

mod build_types;
mod fit;
mod survey;
mod transform;

pub use transform::{
    Density, Resolved, Transform, AUTO_BETA_LOG, MAX_LOG_DENSITY, META_BETA, META_KIND,
    META_OFFSET, NEGATIVE_ROUNDING,
};

use build_types::pct;
pub use build_types::*;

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
