//! `tt ik eval`: Table 4.1's protocol: TTGO samples of a trained model on random reachable
//! targets against uniform initialization with the same re-scoring and solver.

use super::{load, FLAGS};
use crate::common::domain::parse_list;
use crate::common::error::{rob_err, rob_err_as};
use crate::common::output::{duration, outln};
use crate::common::robot_task::{exact_cost, DensityArg};
use anyhow::Result;
use clap::Args;
use robotics::robot::pipeline::test_targets;
use robotics::ttgo_bench::{self, BenchParams, BenchProblem};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `tt ik eval`.
#[derive(Args, Debug)]
pub struct EvalArgs {
    /// A model from `tt ik train`.
    #[arg(long)]
    pub model: PathBuf,
    /// Number of test targets (planar arms: tips of random collision-free configurations;
    /// 3-D robots: random points of the box at least 8 cm from every obstacle).
    #[arg(long, default_value_t = 100)]
    pub cases: usize,
    /// Sample priorities of the TTGO rows.
    #[arg(long, default_value = "0.9,0.75,0.5,0")]
    pub alphas: String,
    /// Numbers of samples N.
    #[arg(long, default_value = "1,10,100,1000")]
    pub samples: String,
    /// Refine the best this many of the N candidates (the thesis refines the best one).
    #[arg(long, default_value_t = 1)]
    pub refine_best: usize,
    /// Success when the refined cost is at most this (default 0.25, Table 4.1; planar arms
    /// 0.02, the authors' notebook).
    #[arg(long)]
    pub threshold: Option<f64>,
    /// Seed of the targets and samples.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The distribution the TTGO samples are drawn from.
    #[arg(long, value_enum, default_value_t = DensityArg::Squared)]
    pub density: DensityArg,
    /// Print one JSON object as the last stdout line.
    #[arg(long)]
    pub json: bool,
}

/// Runs `tt ik eval`.
///
/// # Errors
/// Usage errors for invalid arguments; the model's and the benchmark's errors.
pub fn run(a: EvalArgs) -> Result<()> {
    let m = load(&a.model)?;
    let alphas: Vec<f64> = parse_list(&a.alphas, "--alphas")?;
    let samples: Vec<usize> = parse_list(&a.samples, "--samples")?;
    let threshold = a
        .threshold
        .unwrap_or(if m.problem.robot.planar { 0.02 } else { 0.25 });
    crate::common::robot_task::check_threshold(threshold)?;
    let params = BenchParams {
        cases: a.cases,
        alphas,
        samples,
        refine_best: a.refine_best,
        threshold: Some(threshold),
        seed: a.seed,
        local: robotics::robot::pipeline::ik_local_params(),
        density: a.density.kind(),
    };
    params.validate().map_err(|e| rob_err_as(e, FLAGS))?;
    let targets = test_targets(
        &m.problem,
        &m.spec.task_box,
        a.cases,
        a.seed,
        1000 * a.cases,
    )
    .map_err(rob_err)?;
    let label = format!(
        "IK {} (tip {}), TTGO samples of {}",
        m.problem.robot.name,
        m.problem.robot.tip,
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
            tasks: Some(&targets),
        },
        &params,
    )
    .map_err(|e| rob_err_as(e, FLAGS))?;
    // The authors' scoring is that of their Panda tables; the planar notebook counts every
    // target.
    let planar = m.problem.robot.planar;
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
                       "success": r.best_success_rate, "refined_success": r.success_rate,
                       "c_i": r.mean_initial_cost, "c_f": r.mean_final_cost,
                       "ms_per_query": 1e3 * r.mean_query_seconds})
            })
            .collect();
        outln!(
            "{}",
            json!({"rows": rows, "cases": report.cases, "threshold": threshold,
                   "density": a.density.name(), "seconds": start.elapsed().as_secs_f64()})
        );
    } else {
        outln!("{report}");
        if !planar {
            outln!("{}", report.authors_table());
        }
        outln!(
            "(success (best): the best refined solution per target; {})",
            duration(start.elapsed().as_secs_f64())
        );
    }
    Ok(())
}
