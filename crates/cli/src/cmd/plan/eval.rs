//! `tt plan eval`: TTGO samples of a trained plan model against uniform initialization with
//! the same re-scoring and solver (Tables 4.2-4.3).

use super::{load, refine_params, FLAGS};
use crate::common::domain::parse_list;
use crate::common::error::{rob_err, rob_err_as};
use crate::common::output::outln;
use crate::common::robot_task::{exact_cost, DensityArg};
use anyhow::Result;
use clap::Args;
use robotics::ttgo_bench::{self, BenchParams, BenchProblem};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `tt plan eval`.
#[derive(Args, Debug)]
pub struct EvalArgs {
    /// A model from `tt plan train`.
    #[arg(long)]
    pub model: PathBuf,
    /// Test cases (targets for reaching, pairs of targets for pick-and-place; seeds for
    /// fixed ends).
    #[arg(long, default_value_t = 20)]
    pub cases: usize,
    /// Sample priorities of the TTGO rows.
    #[arg(long, default_value = "0.9,0.75,0.5,0")]
    pub alphas: String,
    /// Numbers of samples N.
    #[arg(long, default_value = "1,10,100")]
    pub samples: String,
    /// Refine the best this many of the N candidates (the thesis refines the best one).
    #[arg(long, default_value_t = 1)]
    pub refine_best: usize,
    /// Iteration cap of each plan's refinement (the local solver; ten evaluations per
    /// iteration at most). Larger: slower queries, lower costs on long plans.
    #[arg(long, default_value_t = robotics::robot::plan::PLAN_REFINE_ITERS)]
    pub refine_iters: usize,
    /// Success when the refined cost is at most this (Tables 4.2-4.3: 0.25).
    #[arg(long, default_value_t = 0.25)]
    pub threshold: f64,
    /// Seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The distribution the TTGO samples are drawn from.
    #[arg(long, value_enum, default_value_t = DensityArg::Squared)]
    pub density: DensityArg,
    /// Print one JSON object as the last stdout line.
    #[arg(long)]
    pub json: bool,
}

/// Runs `tt plan eval`.
///
/// # Errors
/// Usage errors for invalid arguments; the model's and the benchmark's errors.
pub fn run(a: EvalArgs) -> Result<()> {
    let m = load(&a.model)?;
    let alphas: Vec<f64> = parse_list(&a.alphas, "--alphas")?;
    let samples: Vec<usize> = parse_list(&a.samples, "--samples")?;
    crate::common::robot_task::check_threshold(a.threshold)?;
    let params = BenchParams {
        cases: a.cases,
        alphas,
        samples,
        refine_best: a.refine_best,
        threshold: Some(a.threshold),
        seed: a.seed,
        local: refine_params(a.refine_iters)?,
        density: a.density.kind(),
    };
    params.validate().map_err(|e| rob_err_as(e, FLAGS))?;
    let targets = m.test_targets(a.cases, a.seed).map_err(rob_err)?;
    let label = format!(
        "plan {} {}, TTGO samples of {}",
        m.spec.task,
        m.problem.ik.robot.name,
        a.density.formula()
    );
    let start = Instant::now();
    // The solver refines the smoothed cost; results are scored on the exact one.
    let exact = |x: &[f64]| exact_cost(&m.problem, x);
    let report = ttgo_bench::run(
        &BenchProblem {
            label: &label,
            model: &m.model,
            cost: &m.problem,
            exact: Some(&exact),
            maximized: false,
            tasks: targets.as_deref(),
        },
        &params,
    )
    .map_err(|e| rob_err_as(e, FLAGS))?;
    // The authors' scoring is that of their Panda tables; the planar notebook counts every
    // target.
    let planar = m.problem.ik.robot.planar;
    if a.json {
        let rows: Vec<_> = report
            .rows
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let authors = (!planar)
                    .then(|| report.union_success(i, ttgo_bench::AUTHORS_THRESHOLD))
                    .flatten()
                    .map(|(tt, uniform)| json!({"ttgo": tt, "uniform": uniform}));
                json!({"method": r.method.name(), "alpha": r.alpha, "samples": r.samples,
                       "authors_success": authors,
                       "success": r.best_success_rate, "c_i": r.mean_initial_cost,
                       "c_f": r.mean_final_cost, "ms_per_query": 1e3 * r.mean_query_seconds})
            })
            .collect();
        outln!(
            "{}",
            json!({"rows": rows, "cases": report.cases, "density": a.density.name(),
                   "seconds": start.elapsed().as_secs_f64()})
        );
    } else {
        outln!("{report}");
        if !planar {
            outln!("{}", report.authors_table());
        }
    }
    Ok(())
}
