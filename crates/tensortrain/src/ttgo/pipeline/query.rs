//! The online phase of the TTGO pipeline: see [`super`] (the pipeline module docs).

use super::{
    Polished, QueryParams, QueryReport, QueryWorkspace, SearchMethod, Selection, Solution,
    TtgoModel, DEDUP_RADIUS,
};
use crate::domain::{Domain, Interp};
use crate::error::{Error, Result};
use crate::model::TtFunction;
use crate::sample::{DensityKind, SampleParams, TtDistribution};
use crate::ttgo::local::{minimize_box, LocalParams, Objective};
use crate::ttgo::search::SearchParams;
use rayon::prelude::*;
use std::time::Instant;

impl TtgoModel {
    /// Condition on the task values: the density as a function of the decision axes (with
    /// no task axes, the model's function itself). Conditioning the leading axes keeps the
    /// right-orthogonal form, so sampling and searching it need no orthogonalization.
    ///
    /// # Errors
    /// Wrong number of task values; values outside the task axes' domain.
    pub fn condition(&self, task: &[f64], interp: Interp) -> Result<TtFunction> {
        if task.len() != self.task_dims {
            return Err(Error::shape(format!(
                "{} task values given, the model has {} task axes",
                task.len(),
                self.task_dims
            )));
        }
        let fixed: Vec<(usize, f64)> = task.iter().copied().enumerate().collect();
        self.f.condition_with(&fixed, interp)
    }

    /// Candidate decision multi-indices for one task, de-duplicated (row-major, `count x
    /// decision_dims`), the decision domain, and the seconds spent conditioning and searching.
    ///
    /// # Errors
    /// As [`TtgoModel::condition`]; search parameter errors.
    pub fn candidates(
        &self,
        task: &[f64],
        params: &QueryParams,
        ws: &mut QueryWorkspace,
    ) -> Result<(Vec<usize>, Domain, f64, f64)> {
        params.validate()?;
        if task.len() != self.task_dims {
            return Err(Error::shape(format!(
                "{} task values given, the model has {} task axes",
                task.len(),
                self.task_dims
            )));
        }
        let t0 = Instant::now();
        let k = self.task_dims;
        let domain = Domain::new(self.f.domain().axes()[k..].to_vec())?;
        let m = domain.ndim();
        // Sampling reads the model in place from a distribution made once; the top-k search
        // needs the conditioned TT.
        let cond = match params.search {
            SearchMethod::TopK { .. } => Some(self.condition(task, params.interp)?),
            SearchMethod::Sample { .. } => None,
        };
        let dist = if params.explore_samples > 0 || cond.is_none() {
            Some(self.distribution(params.density)?)
        } else {
            None
        };
        let t1 = Instant::now();
        let sample = |count: usize, sp: &SampleParams| -> Result<Vec<usize>> {
            let d = dist.expect("made above for sampling");
            if k == 0 {
                d.sample(count, sp)
            } else {
                d.sample_conditioned(self.f.domain(), task, params.interp, count, sp)
            }
        };
        let mut idx: Vec<usize> = match params.search {
            SearchMethod::Sample {
                alpha,
                samples,
                seed,
            } => sample(samples, &SampleParams::default().alpha(alpha).seed(seed))?,
            SearchMethod::TopK { k, beam } => {
                // The coordinate passes of the search cost about as much as the beam; when
                // the local solver polishes the candidates anyway they are skipped.
                let sp = SearchParams::default()
                    .beam(beam)
                    .top_k(k)
                    .coordinate_sweeps(usize::from(!params.refine));
                cond.as_ref()
                    .expect("conditioned for the search")
                    .top_k_with(&sp, &mut ws.search)?
                    .into_iter()
                    .flat_map(|c| c.idx)
                    .collect()
            }
        };
        if params.explore_samples > 0 {
            idx.extend(sample(
                params.explore_samples,
                &SampleParams::default().seed(params.seed),
            )?);
        }
        dedup_rows(&mut idx, m);
        let t2 = Instant::now();
        Ok((
            idx,
            domain,
            (t1 - t0).as_secs_f64(),
            (t2 - t1).as_secs_f64(),
        ))
    }

    /// Make the sampling distribution of `density` now (it is otherwise made by the first
    /// query that samples it, which then takes the time of one pass over the model: tens of
    /// milliseconds for a rank-100 IK model). A controller calls this before its loop so
    /// that every query in the loop costs the same.
    ///
    /// # Errors
    /// A model that defines no such distribution (a zero TT; for the linear density, a sum
    /// that is not positive).
    pub fn prepare(&self, density: DensityKind) -> Result<()> {
        self.distribution(density).map(|_| ())
    }

    /// The distribution of the whole model that queries sample: `Pr ∝ P^2` (right-orthogonal
    /// already) or `Pr ∝ max(P, 0)`, each made once.
    fn distribution(&self, kind: DensityKind) -> Result<&TtDistribution> {
        let cell = match kind {
            DensityKind::Squared => &self.dist,
            DensityKind::Linear => &self.dist_linear,
        };
        if let Some(d) = cell.get() {
            return Ok(d);
        }
        let d = match kind {
            DensityKind::Squared => TtDistribution::squared_right_orthogonal(self.f.tt())?,
            DensityKind::Linear => TtDistribution::linear_clamped(self.f.tt())?,
        };
        Ok(cell.get_or_init(|| d))
    }

    /// The online phase for one task value (see the module docs). `cost` is the true cost
    /// over the full variable vector `task ++ decision`, with its gradient (see
    /// [`crate::ttgo::local`] for gradient adapters: user-given, dual numbers, finite differences).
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
        self.query_with(task, cost, params, &mut QueryWorkspace::new())
    }

    /// [`TtgoModel::query`] reusing the buffers of `ws`.
    ///
    /// # Errors
    /// As [`TtgoModel::query`].
    pub fn query_with(
        &self,
        task: &[f64],
        cost: &dyn Objective,
        params: &QueryParams,
        ws: &mut QueryWorkspace,
    ) -> Result<QueryReport> {
        self.query_conditioned(task, task, cost, params, ws)
    }

    /// [`TtgoModel::query_with`] with candidates from the model conditioned on `condition`
    /// and re-scored and refined for `task`: for a task outside the model's task box,
    /// conditioned on the nearest point of the box (an extrapolated answer).
    ///
    /// # Errors
    /// As [`TtgoModel::query`].
    pub fn query_conditioned(
        &self,
        condition: &[f64],
        task: &[f64],
        cost: &dyn Objective,
        params: &QueryParams,
        ws: &mut QueryWorkspace,
    ) -> Result<QueryReport> {
        let start = Instant::now();
        let d = self.f.ndim();
        if cost.ndim() != d {
            return Err(Error::shape(format!(
                "the cost has {} variables but the model has {d} axes",
                cost.ndim()
            )));
        }
        let (idx, dom, condition_seconds, search_seconds) =
            self.candidates(condition, params, ws)?;
        let m = dom.ndim();
        let count = idx.len() / m.max(1);
        let mut points = Vec::with_capacity(count * m);
        for row in idx.chunks_exact(m) {
            points.extend(row.iter().enumerate().map(|(k, &i)| dom.nodes(k)[i]));
        }
        let polished = self.polish(task, cost, &points, params)?;
        Ok(QueryReport {
            solutions: polished.solutions,
            candidates: count,
            condition_seconds,
            search_seconds,
            rescore_seconds: polished.rescore_seconds,
            refine_seconds: polished.refine_seconds,
            seconds: start.elapsed().as_secs_f64(),
        })
    }

    /// The last steps of a query on given candidate decision points (row-major, `count x
    /// decision_dims`): re-score with the true cost, keep the best [`QueryParams::keep`],
    /// refine (if [`QueryParams::refine`]), sort by cost and drop duplicates (or, with
    /// [`QueryParams::diversity`], all but the best per mode). Also the baseline of the B.1
    /// comparison, fed with uniform random candidates.
    ///
    /// # Errors
    /// Wrong lengths; the local solver's errors.
    pub fn polish(
        &self,
        task: &[f64],
        cost: &dyn Objective,
        points: &[f64],
        params: &QueryParams,
    ) -> Result<Polished> {
        params.validate()?;
        let d = self.f.ndim();
        let m = d - self.task_dims;
        if task.len() != self.task_dims || !points.len().is_multiple_of(m) {
            return Err(Error::shape(format!(
                "{} task values and {} candidate coordinates for a model with {} task and {m} \
                 decision axes",
                task.len(),
                points.len(),
                self.task_dims
            )));
        }
        let count = points.len() / m;
        let t_rescore = Instant::now();
        let full: Vec<Vec<f64>> = points
            .chunks_exact(m)
            .map(|p| {
                let mut x = Vec::with_capacity(d);
                x.extend_from_slice(task);
                x.extend_from_slice(p);
                x
            })
            .collect();
        let costs: Vec<f64> = full.par_iter().map(|x| cost.value(x)).collect();
        let mut order: Vec<usize> = (0..count).filter(|&c| !costs[c].is_nan()).collect();
        order.sort_by(|&a, &b| costs[a].total_cmp(&costs[b]).then(a.cmp(&b)));
        let scale = self.decision_scale();
        let order = match params.select {
            Selection::Best => order.into_iter().take(params.keep).collect::<Vec<_>>(),
            Selection::Diverse { radius } => {
                let mut chosen: Vec<usize> = Vec::with_capacity(params.keep.min(count));
                for c in order {
                    if chosen.len() == params.keep {
                        break;
                    }
                    let p = &points[c * m..(c + 1) * m];
                    let far = chosen
                        .iter()
                        .all(|&o| !within(&points[o * m..(o + 1) * m], p, &scale, radius));
                    if far {
                        chosen.push(c);
                    }
                }
                chosen
            }
        };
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
        let radius = params.diversity.unwrap_or(DEDUP_RADIUS);
        let mut kept: Vec<Solution> = Vec::with_capacity(solutions.len());
        for s in solutions {
            if !kept.iter().any(|k| within(&k.x, &s.x, &scale, radius)) {
                kept.push(s);
            }
        }
        if let (Some(t), Some(best)) = (&self.transform, kept.first()) {
            if params.min_relative_density > 0.0 {
                let floor = params.min_relative_density.ln();
                if let Some(top) = t.log_density(best.cost) {
                    kept.retain(|s| t.log_density(s.cost).is_some_and(|l| l - top >= floor));
                }
            }
        }
        Ok(Polished {
            solutions: kept,
            rescore_seconds,
            refine_seconds: t_refine.elapsed().as_secs_f64(),
        })
    }

    /// `1 / width` of each decision axis (1 for a zero-width axis): box-normalized distances.
    fn decision_scale(&self) -> Vec<f64> {
        (self.task_dims..self.f.ndim())
            .map(|k| {
                let (lo, hi) = self.f.domain().axis(k).bounds();
                if hi > lo {
                    1.0 / (hi - lo)
                } else {
                    1.0
                }
            })
            .collect()
    }

    /// Box bounds for the local solver: the task coordinates frozen (equal bounds), the
    /// decision axes their domain bounds.
    pub fn bounds(&self, task: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let d = self.f.ndim();
        let mut lo = task[..self.task_dims].to_vec();
        let mut hi = lo.clone();
        for k in self.task_dims..d {
            let (a, b) = self.f.domain().axis(k).bounds();
            lo.push(a);
            hi.push(b);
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

/// Whether `a` and `b` are within `radius` of each other in box-normalized max-norm.
fn within(a: &[f64], b: &[f64], scale: &[f64], radius: f64) -> bool {
    a.iter()
        .zip(b)
        .zip(scale)
        .all(|((x, y), w)| ((x - y) * w).abs() <= radius)
}

setters!(QueryParams {
    search: SearchMethod,
    keep: usize,
    explore_samples: usize,
    seed: u64,
    select: Selection,
    refine: bool,
    diversity: Option<f64>,
    min_relative_density: f64,
    local: LocalParams,
    density: DensityKind,
});
