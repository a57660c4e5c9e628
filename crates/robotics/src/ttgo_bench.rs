//! The comparison of thesis appendix B.1: TTGO's candidates against uniform random
//! initialization, with the same local solver and the same number of samples `N`.
//!
//! For each of [`BenchParams::cases`] task values (drawn uniformly from the task box, 5% away
//! from its edges; without task axes the cases repeat with different seeds), and each `N` of
//! [`BenchParams::samples`]:
//! - *uniform*: `N` decision points drawn uniformly from the decision box, re-scored with the
//!   true cost, the best `min(N, refine_best)` refined ([`TtgoModel::polish`]);
//! - *ttgo*, for each sample priority `alpha` of [`BenchParams::alphas`]: `N` prioritized
//!   samples of the conditioned model (Algorithm 4), the same re-scoring and refinement
//!   ([`TtgoModel::query`]).
//!
//! A refined solution is a success when its cost is at most the threshold
//! ([`BenchParams::threshold`]; by default `1e-3`, i.e. `1e-3` above the known minimum 0 of
//! the B.1 costs, or for a maximized function 99% of the best value that a wide top-k query
//! finds for the first case). A [`BenchRow`] holds the tallies of one method, `N` and
//! `alpha`: the success rate over all refined solutions, over the best solution of each
//! case, the mean initial cost `c_i` (the best candidate before refinement) and final cost
//! `c_f` (the best after), and the mean query time.
//!
//! The same parameters give the same candidates and costs (every draw is seeded); only the
//! times vary.

use crate::error::{Error, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt;
use std::time::Instant;
use tensortrain::ttgo::local::Objective;
use tensortrain::ttgo::pipeline::{QueryParams, SearchMethod, Selection, Solution, TtgoModel};

/// The query protocol of appendix B.1, the same for TTGO and uniform candidates: exactly the
/// `N` candidates drawn (no exploration samples added), the best `min(N, refine_best)` by
/// true cost refined wherever they are, and every refined candidate counted (no merging of
/// solutions, no filtering by density), so that the success rates count candidates as the
/// thesis does.
fn b1_query() -> QueryParams {
    QueryParams::default()
        .explore_samples(0)
        .select(Selection::Best)
        .diversity(Some(0.0))
        .min_relative_density(0.0)
}

/// Default number of cases (task values).
pub const DEFAULT_CASES: usize = 20;
/// Default sample priorities, as in Table B.1.
pub const DEFAULT_ALPHAS: [f64; 4] = [0.0, 0.5, 0.75, 0.9];
/// Default numbers of samples `N`, as in Table B.1.
pub const DEFAULT_SAMPLES: [usize; 4] = [1, 10, 100, 1000];
/// Default number of candidates refined per run (the best `min(N, this)`).
pub const DEFAULT_REFINE_BEST: usize = 10;
/// Default success threshold on the cost of a minimized function (its known minimum is 0).
pub const DEFAULT_THRESHOLD: f64 = 1e-3;
/// The success threshold of the authors' scoring of Tables 4.1-4.3 (their
/// `test_robotics_task`: optimized total cost `< 0.33`), see [`BenchReport::union_success`].
pub const AUTHORS_THRESHOLD: f64 = 0.33;
/// Fraction of the best value a maximized function must reach by default.
pub const DEFAULT_MAX_FRACTION: f64 = 0.99;

/// What to compare (see the [module docs](self)).
#[derive(Clone, Debug, PartialEq)]
pub struct BenchParams {
    /// Number of test cases (random task values, or repeated seeds without task axes).
    pub cases: usize,
    /// Sample priorities in `[0, 1)` of the TTGO runs.
    pub alphas: Vec<f64>,
    /// Numbers of samples `N` to compare, each at least 1.
    pub samples: Vec<usize>,
    /// Refine the best `min(N, refine_best)` candidates of each run.
    pub refine_best: usize,
    /// Success when a refined cost is at most this (`None`: the default of the module docs).
    pub threshold: Option<f64>,
    /// Seed of the task values and of every sample.
    pub seed: u64,
    /// The local solver's parameters, the same for both methods.
    pub local: tensortrain::ttgo::local::LocalParams,
    /// The distribution the TTGO samples are drawn from
    /// ([`tensortrain::ttgo::pipeline::QueryParams::density`]).
    pub density: tensortrain::sample::DensityKind,
}

impl Default for BenchParams {
    fn default() -> Self {
        BenchParams {
            cases: DEFAULT_CASES,
            alphas: DEFAULT_ALPHAS.to_vec(),
            samples: DEFAULT_SAMPLES.to_vec(),
            refine_best: DEFAULT_REFINE_BEST,
            threshold: None,
            seed: 0,
            local: tensortrain::ttgo::local::LocalParams::default(),
            density: tensortrain::sample::DensityKind::Squared,
        }
    }
}

impl BenchParams {
    /// Check the parameters (done by [`run`] before any evaluation; call it earlier to fail
    /// before an expensive model build).
    ///
    /// # Errors
    /// [`Error::InvalidParam`] naming the parameter: `cases` or `refine_best` zero, no
    /// `samples` or one of them zero, no `alphas` or one outside `[0, 1)`, a non-finite
    /// `threshold`; `TooLarge` (`cases`, `samples`) for sizes whose bookkeeping or candidates
    /// would not fit [`tensortrain::memory::limit`].
    pub fn validate(&self) -> Result<()> {
        if self.cases == 0 {
            return Err(Error::param("cases", "must be at least 1, got 0"));
        }
        if self.refine_best == 0 {
            return Err(Error::param("refine_best", "must be at least 1, got 0"));
        }
        if self.samples.is_empty() || self.samples.contains(&0) {
            return Err(Error::param(
                "samples",
                format!(
                    "give one or more positive numbers of samples, e.g. 1,10,100,1000; got {:?}",
                    self.samples
                ),
            ));
        }
        if self.alphas.is_empty() {
            return Err(Error::param(
                "alphas",
                "give one or more sample priorities in [0, 1), e.g. 0,0.5,0.75,0.9",
            ));
        }
        if let Some(a) = self.alphas.iter().find(|a| !(0.0..1.0).contains(*a)) {
            return Err(Error::param(
                "alphas",
                format!("a sample priority must be in [0, 1), got {a}"),
            ));
        }
        if let Some(t) = self.threshold.filter(|t| !t.is_finite()) {
            return Err(Error::param(
                "threshold",
                format!("must be a finite number, got {t}"),
            ));
        }
        // Each case keeps its task and one tally entry per row; each query holds its N
        // candidates (points, indices and costs; 64 bytes per sample and axis bounds the
        // dimensions of every problem here to a few hundred axes). Checked before anything is
        // allocated, so absurd sizes are an error, not an abort.
        let rows = self.samples.len() * (self.alphas.len() + 1);
        tensortrain::memory::check(
            "cases",
            tensortrain::memory::bytes(&[self.cases, rows.max(8), 64]),
        )?;
        let n_max = self.samples.iter().copied().max().unwrap_or(0);
        tensortrain::memory::check("samples", tensortrain::memory::bytes(&[n_max, 1024]))?;
        Ok(())
    }
}

/// A cost at one point `task ++ x` (see [`BenchProblem::exact`]).
pub type ExactCost<'a> = dyn Fn(&[f64]) -> f64 + Sync + 'a;

/// What the comparison runs on.
#[derive(Clone, Copy)]
pub struct BenchProblem<'a> {
    /// The function's name, for the report.
    pub label: &'a str,
    /// The TTGO model of the function (task axes first).
    pub model: &'a TtgoModel,
    /// The cost over `task ++ decision` that the local solver minimizes, with its gradient
    /// (and that ranks the candidates).
    pub cost: &'a dyn Objective,
    /// The cost that scores the results (`c_i`, `c_f`, success), where `cost` is a surrogate:
    /// the robot pipelines refine a smoothed cost and report the exact one. `None`: `cost`.
    pub exact: Option<&'a ExactCost<'a>>,
    /// Whether `cost` is the negative of a function to maximize (a density): the default
    /// threshold is then relative to the best value found, and the table prints the
    /// function's values (`-cost`).
    pub maximized: bool,
    /// The task values of the cases (each `task_dims` long); `None`: [`BenchParams::cases`]
    /// values drawn uniformly from the task box, 5% away from its edges.
    pub tasks: Option<&'a [Vec<f64>]>,
}

/// How the candidates of a run were generated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// Uniform random points of the decision box.
    Uniform,
    /// Prioritized samples of the TTGO model.
    Ttgo,
}

impl Method {
    /// `"uniform"` or `"ttgo"`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Uniform => "uniform",
            Method::Ttgo => "ttgo",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The tallies of one method, `N` and `alpha` over all cases. Costs are the cost's own
/// values (for a maximized function, the negative of the function).
#[derive(Clone, Debug, PartialEq)]
pub struct BenchRow {
    /// How the candidates were generated.
    pub method: Method,
    /// Number of samples `N`.
    pub samples: usize,
    /// Sample priority (`None` for [`Method::Uniform`]).
    pub alpha: Option<f64>,
    /// Runs (one per case).
    pub runs: usize,
    /// Fraction of all refined solutions at or below the threshold.
    pub success_rate: f64,
    /// Fraction of runs whose best solution is at or below the threshold.
    pub best_success_rate: f64,
    /// Mean over runs of the best candidate's cost before refinement (`c_i`).
    pub mean_initial_cost: f64,
    /// Mean over runs of the best cost after refinement (`c_f`).
    pub mean_final_cost: f64,
    /// Mean seconds per run (sampling or drawing, re-scoring, refinement).
    pub mean_query_seconds: f64,
    /// The best refined cost of each case, in case order (infinite where a run returned no
    /// solution): what [`BenchReport::success_at`] and [`BenchReport::union_success`]
    /// re-score at another threshold.
    pub case_final_costs: Vec<f64>,
}

/// What [`run`] returns; `Display` prints a caption line and a markdown table.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchReport {
    /// The function's name.
    pub function: String,
    /// Number of variables (task and decision).
    pub ndim: usize,
    /// Number of task variables.
    pub task_dims: usize,
    /// Number of cases.
    pub cases: usize,
    /// Candidates refined per run (at most).
    pub refine_best: usize,
    /// Whether the cost is the negative of a maximized function.
    pub maximized: bool,
    /// Success threshold on the cost.
    pub threshold: f64,
    /// For each `N`: the uniform row, then one TTGO row per `alpha`.
    pub rows: Vec<BenchRow>,
}

impl BenchReport {
    /// The fraction of row `row`'s cases whose best refined cost is at most `threshold`
    /// ([`BenchRow::best_success_rate`] at another threshold).
    ///
    /// # Panics
    /// If `row` is out of range.
    pub fn success_at(&self, row: usize, threshold: f64) -> f64 {
        let c = &self.rows[row].case_final_costs;
        c.iter().filter(|&&v| v <= threshold).count() as f64 / c.len().max(1) as f64
    }

    /// The authors' scoring of Tables 4.1-4.3 (`test_robotics_task` in their code, see
    /// `shared/reference/ttgo-robotics.md`): the success of TTGO row `row`, and of uniform
    /// initialization with the same `N`, over only the cases that either solved (best refined
    /// cost at most `threshold`; they used 0.33): `(ttgo, uniform)`. `None` for a uniform row,
    /// a row without a uniform row of its `N`, or where neither solved any case.
    ///
    /// # Panics
    /// If `row` is out of range.
    pub fn union_success(&self, row: usize, threshold: f64) -> Option<(f64, f64)> {
        let r = &self.rows[row];
        if r.method != Method::Ttgo {
            return None;
        }
        let uni = self
            .rows
            .iter()
            .find(|u| u.method == Method::Uniform && u.samples == r.samples)?;
        let (mut tt, mut un, mut either) = (0usize, 0usize, 0usize);
        for (&t, &u) in r.case_final_costs.iter().zip(&uni.case_final_costs) {
            if t <= threshold || u <= threshold {
                either += 1;
                tt += usize::from(t <= threshold);
                un += usize::from(u <= threshold);
            }
        }
        let e = either as f64;
        (either > 0).then(|| (tt as f64 / e, un as f64 / e))
    }
}

impl BenchReport {
    /// The TTGO rows under the authors' scoring ([`union_success`](Self::union_success) at
    /// [`AUTHORS_THRESHOLD`]), as markdown: one line per `alpha`, one column per `N`, and a
    /// last line for uniform initialization, its rate averaged over the alphas' unions (the
    /// thesis's uniform rows, 37.75 / 45.5 / ..., are such means); `-` where undefined.
    pub fn authors_table(&self) -> String {
        let mut ns: Vec<usize> = Vec::new();
        let mut alphas: Vec<f64> = Vec::new();
        for r in &self.rows {
            if !ns.contains(&r.samples) {
                ns.push(r.samples);
            }
            if let Some(a) = r.alpha.filter(|a| !alphas.contains(a)) {
                alphas.push(a);
            }
        }
        let cell =
            |v: Option<f64>| v.map_or(" - |".to_string(), |v| format!(" {:.1}% |", 100.0 * v));
        let mut out = format!(
            "authors' scoring (success: cost <= {AUTHORS_THRESHOLD}, over the cases that TTGO \
             or uniform initialization with the same N solved):\n| alpha |"
        );
        for n in &ns {
            out += &format!(" N = {n} |");
        }
        out += "\n| --- |";
        out += &" --- |".repeat(ns.len());
        let mut uniform: Vec<Vec<f64>> = vec![Vec::new(); ns.len()];
        for a in &alphas {
            out += &format!("\n| {a} |");
            for (j, n) in ns.iter().enumerate() {
                let i = self
                    .rows
                    .iter()
                    .position(|r| r.alpha == Some(*a) && r.samples == *n);
                let u = i.and_then(|i| self.union_success(i, AUTHORS_THRESHOLD));
                if let Some((_, un)) = u {
                    uniform[j].push(un);
                }
                out += &cell(u.map(|u| u.0));
            }
        }
        out += "\n| uniform |";
        for u in &uniform {
            out += &cell((!u.is_empty()).then(|| u.iter().sum::<f64>() / u.len() as f64));
        }
        out
    }
}

impl fmt::Display for BenchReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let sign = if self.maximized { -1.0 } else { 1.0 };
        writeln!(
            f,
            "{} (d = {}, {} task axes), {} cases, success: cost <= {:.3e}; best {} of N refined",
            self.function,
            self.ndim,
            self.task_dims,
            self.cases,
            sign * self.threshold,
            self.refine_best
        )?;
        writeln!(
            f,
            "| method | alpha | N | success (refined) | success (best) | c_i | c_f | ms/query |"
        )?;
        writeln!(f, "| --- | --- | --- | --- | --- | --- | --- | --- |")?;
        for r in &self.rows {
            writeln!(
                f,
                "| {} | {} | {} | {:.2} | {:.2} | {:.3e} | {:.3e} | {:.2} |",
                r.method,
                r.alpha.map_or("-".to_string(), |a| format!("{a}")),
                r.samples,
                r.success_rate,
                r.best_success_rate,
                sign * r.mean_initial_cost,
                sign * r.mean_final_cost,
                1e3 * r.mean_query_seconds
            )?;
        }
        Ok(())
    }
}

/// Running sums of one row.
#[derive(Default)]
struct Tally {
    runs: usize,
    refined: usize,
    refined_success: usize,
    best_success: usize,
    ci_sum: f64,
    cf_sum: f64,
    seconds: f64,
    case_final: Vec<f64>,
}

/// The (initial, final) costs of the solutions, by `exact` at `task ++ x` where given.
fn scored(sols: &[Solution], task: &[f64], exact: Option<&ExactCost<'_>>) -> Vec<(f64, f64)> {
    let at = |x: &[f64]| {
        let mut p = task.to_vec();
        p.extend_from_slice(x);
        p
    };
    sols.iter()
        .map(|s| match exact {
            Some(f) => (f(&at(&s.initial_x)), f(&at(&s.x))),
            None => (s.initial_cost, s.cost),
        })
        .collect()
}

impl Tally {
    fn add(&mut self, costs: &[(f64, f64)], threshold: f64, seconds: f64) {
        self.runs += 1;
        self.seconds += seconds;
        let mut best = f64::INFINITY;
        if !costs.is_empty() {
            self.ci_sum += costs.iter().map(|c| c.0).fold(f64::INFINITY, f64::min);
            best = costs.iter().map(|c| c.1).fold(f64::INFINITY, f64::min);
            self.cf_sum += best;
            if best <= threshold {
                self.best_success += 1;
            }
        }
        self.case_final.push(best);
        self.refined += costs.len();
        self.refined_success += costs.iter().filter(|c| c.1 <= threshold).count();
    }

    fn row(&self, method: Method, samples: usize, alpha: Option<f64>) -> BenchRow {
        let r = self.runs.max(1) as f64;
        BenchRow {
            method,
            samples,
            alpha,
            runs: self.runs,
            success_rate: self.refined_success as f64 / self.refined.max(1) as f64,
            best_success_rate: self.best_success as f64 / r,
            mean_initial_cost: self.ci_sum / r,
            mean_final_cost: self.cf_sum / r,
            mean_query_seconds: self.seconds / r,
            case_final_costs: self.case_final.clone(),
        }
    }
}

/// Run the comparison (see the [module docs](self)).
///
/// # Errors
/// [`BenchParams::validate`]'s errors, before any evaluation; the model's query errors (a
/// cost of the wrong dimension, a non-finite cost at a candidate).
pub fn run(problem: &BenchProblem<'_>, params: &BenchParams) -> Result<BenchReport> {
    params.validate()?;
    let model = problem.model;
    let cost = problem.cost;
    let k = model.task_dims();
    let m = model.decision_dims();
    let dom = model.domain();
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    if let Some(t) = problem
        .tasks
        .and_then(|ts| ts.iter().find(|t| t.len() != k))
    {
        return Err(Error::shape(format!(
            "a case's task has {} values, the model has {k} task axes",
            t.len()
        )));
    }
    let to_draw = if problem.tasks.is_some() {
        0
    } else {
        params.cases
    };
    let drawn: Vec<Vec<f64>> = (0..to_draw)
        .map(|_| {
            (0..k)
                .map(|i| {
                    let (lo, hi) = dom.axis(i).bounds();
                    // Keep away from the task box's edges by 5%, where the grid ends.
                    let (lo, hi) = (lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo));
                    rng.random_range(lo..=hi)
                })
                .collect()
        })
        .collect();
    let tasks: &[Vec<f64>] = problem.tasks.unwrap_or(&drawn);
    if tasks.is_empty() {
        return Err(Error::param("tasks", "no test cases given"));
    }
    let threshold = match params.threshold {
        Some(t) => t,
        None if problem.maximized => {
            // The cost is -f: success within 1% of the largest value that a wide top-k
            // search and refinement find for the first case.
            let best = model
                .query(
                    &tasks[0],
                    cost,
                    &QueryParams::default().search(SearchMethod::TopK { k: 10, beam: 200 }),
                )?
                .solutions
                .first()
                .map_or(0.0, |s| s.cost);
            DEFAULT_MAX_FRACTION * best
        }
        None => DEFAULT_THRESHOLD,
    };
    let mut rows = Vec::new();
    for &n in &params.samples {
        let keep = n.min(params.refine_best);
        // Uniform baseline: same N, same re-scoring and local solver.
        let mut uni = Tally::default();
        for (c, task) in tasks.iter().enumerate() {
            let mut r =
                ChaCha8Rng::seed_from_u64(params.seed ^ (0x9e37_79b9 + c as u64 * 7919 + n as u64));
            let mut pts = Vec::with_capacity(n * m);
            for _ in 0..n {
                for j in 0..m {
                    let (lo, hi) = dom.axis(k + j).bounds();
                    pts.push(r.random_range(lo..=hi));
                }
            }
            let t = Instant::now();
            let qp = b1_query().keep(keep).local(params.local.clone());
            let p = model.polish(task, cost, &pts, &qp)?;
            let secs = t.elapsed().as_secs_f64();
            uni.add(&scored(&p.solutions, task, problem.exact), threshold, secs);
        }
        rows.push(uni.row(Method::Uniform, n, None));
        for &alpha in &params.alphas {
            let mut tt = Tally::default();
            for (c, task) in tasks.iter().enumerate() {
                let qp = b1_query()
                    .search(SearchMethod::Sample {
                        alpha,
                        samples: n,
                        seed: params.seed.wrapping_add(c as u64),
                    })
                    .keep(keep)
                    .local(params.local.clone())
                    .density(params.density);
                let t = Instant::now();
                let r = model.query(task, cost, &qp)?;
                let secs = t.elapsed().as_secs_f64();
                tt.add(&scored(&r.solutions, task, problem.exact), threshold, secs);
            }
            rows.push(tt.row(Method::Ttgo, n, Some(alpha)));
        }
    }
    Ok(BenchReport {
        function: problem.label.to_string(),
        ndim: k + m,
        task_dims: k,
        cases: tasks.len(),
        refine_best: params.refine_best,
        maximized: problem.maximized,
        threshold,
        rows,
    })
}

#[cfg(test)]
mod tests;
