//! `tt optimize`: TTGO. Build (or load) a model of a cost, condition on a task, return the
//! best solutions.

use crate::common::output::DIGITS_FULL;
use crate::common::problem::{model_grid_flag, parse_task, setup, ProblemArgs};
use crate::common::{count, duration, lib_err, lib_err_as, num_full, nums, outln, usage, Flags};
use anyhow::Result;
use clap::Args;
use serde_json::json;
use tensortrain::memory;
use tensortrain::ttgo::pipeline::{
    QueryParams, SearchMethod, Solution, DEFAULT_CANDIDATES, DEFAULT_QUERY_BEAM,
};

/// Arguments of `tt optimize`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct OptimizeArgs {
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Task values v1,..,vK (K = --task-dims).
    #[arg(long, allow_hyphen_values = true)]
    pub task: Option<String>,
    /// Prioritized sampling with priority A in [0, 1) (with --samples).
    #[arg(long, conflicts_with = "top_k")]
    pub alpha: Option<f64>,
    /// Number of samples for prioritized sampling.
    #[arg(long, conflicts_with = "top_k")]
    pub samples: Option<usize>,
    /// Deterministic top-k search (Algorithm 5) for K candidates (the default, K = 100).
    #[arg(long)]
    pub top_k: Option<usize>,
    /// Beam width of the top-k search, at least the number of candidates (default: 100, or
    /// --top-k if larger).
    #[arg(long, conflicts_with_all = ["alpha", "samples"])]
    pub beam: Option<usize>,
    /// Number of solutions to keep and refine.
    #[arg(long)]
    pub keep: Option<usize>,
    /// Do not refine the candidates with the local solver.
    #[arg(long)]
    pub no_refine: bool,
    /// Return one solution per distinct mode: drop solutions within this distance (box
    /// scaled to [0, 1] per axis, max-norm) of a better one.
    #[arg(long)]
    pub diversity: Option<f64>,
    /// Seed of the sampling.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

/// The library's names of the query parameters and the flags that set them.
const FLAGS: &Flags = &[
    ("k", "--top-k"),
    ("beam", "--beam"),
    ("alpha", "--alpha"),
    ("samples", "--samples"),
    ("count", "--samples"),
    ("keep", "--keep"),
    ("diversity", "--diversity"),
];

/// The beam: `--beam` if given (at least `k`), otherwise the default or `k` if larger.
fn beam(a: &OptimizeArgs, k: usize) -> Result<usize> {
    match a.beam {
        Some(b) if b < k => Err(usage(format!(
            "--beam {b} is below the {k} candidates of the top-k search ({}): give --beam {k} \
             or more, or leave it out",
            if a.top_k.is_some() {
                "--top-k"
            } else {
                "the default --top-k"
            }
        ))),
        Some(b) => Ok(b),
        None => Ok(DEFAULT_QUERY_BEAM.max(k)),
    }
}

fn query_params(a: &OptimizeArgs) -> Result<QueryParams> {
    let search = match (a.alpha, a.samples, a.top_k) {
        (_, _, Some(k)) => SearchMethod::TopK {
            k,
            beam: beam(a, k)?,
        },
        (None, None, None) => SearchMethod::TopK {
            k: DEFAULT_CANDIDATES,
            beam: beam(a, DEFAULT_CANDIDATES)?,
        },
        (alpha, n, None) => SearchMethod::Sample {
            alpha: alpha.unwrap_or(0.0),
            samples: n.unwrap_or(100),
            seed: a.seed,
        },
    };
    let keep = a.keep.unwrap_or(QueryParams::default().keep);
    let qp = QueryParams::default()
        .search(search)
        .keep(keep)
        .refine(!a.no_refine)
        .diversity(a.diversity);
    qp.validate().map_err(|e| lib_err_as(e, FLAGS))?;
    if let SearchMethod::Sample { samples, .. } = qp.search {
        // Per sample: its multi-index and point, the point with the task, its cost and rank.
        let d = a.problem.domain.dim;
        memory::check(
            "--samples",
            memory::bytes(&[samples, d.saturating_mul(4).saturating_add(5), 8]),
        )
        .map_err(lib_err)?;
    }
    Ok(qp)
}

/// Runs `tt optimize`.
///
/// # Errors
/// Usage errors for bad arguments; the build's, the query's and the files' errors.
pub fn run(a: OptimizeArgs) -> Result<()> {
    let task = parse_task(&a.task, a.problem.task_dims)?;
    let qp = query_params(&a)?;
    let prob = setup(&a.problem, a.json)?;
    let flags = [FLAGS, &[("grid", model_grid_flag(&a.problem))]].concat();
    let report = prob
        .model
        .query(&task, &prob.cost, &qp)
        .map_err(|e| lib_err_as(e, &flags))?;
    let sign = prob.cost.sign();
    let what = if prob.is_density { "density" } else { "cost" };
    outln!(
        "{}: {} from {}; best {what} {}; query {} (condition {}, search {}, re-score {}, \
         refine {})",
        prob.label,
        count(report.solutions.len(), "solution"),
        count(report.candidates, "candidate"),
        report
            .solutions
            .first()
            .map_or("-".to_string(), |s| num_full(sign * s.cost)),
        duration(report.seconds),
        duration(report.condition_seconds),
        duration(report.search_seconds),
        duration(report.rescore_seconds),
        duration(report.refine_seconds),
    );
    for (i, s) in report.solutions.iter().enumerate() {
        outln!(
            "{:>3}  {what} {:<12}  x = {}  (before refinement: {what} {})",
            i + 1,
            num_full(sign * s.cost),
            nums(&s.x, DIGITS_FULL),
            num_full(sign * s.initial_cost),
        );
    }
    if a.json {
        let sol = |s: &Solution| json!({"x": s.x, "cost": s.cost, "initial_x": s.initial_x, "initial_cost": s.initial_cost});
        outln!(
            "{}",
            json!({
                "function": prob.label,
                "task": task,
                "solutions": report.solutions.iter().map(sol).collect::<Vec<_>>(),
                "candidates": report.candidates,
                "build_seconds": if prob.built { prob.build_seconds } else { 0.0 },
                "load_seconds": if prob.built { 0.0 } else { prob.build_seconds },
                "query_seconds": report.seconds,
                "condition_seconds": report.condition_seconds,
                "search_seconds": report.search_seconds,
                "rescore_seconds": report.rescore_seconds,
                "refine_seconds": report.refine_seconds,
                "ranks": prob.model.tt().ranks(),
                "modes": prob.model.tt().modes(),
            })
        );
    }
    Ok(())
}
