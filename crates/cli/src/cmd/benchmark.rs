//! `tt benchmark`: the comparison of appendix B.1 ([`robotics::ttgo_bench`]), TTGO against
//! uniform initialization with the same local solver. Parses the arguments, sets up the
//! problem, prints the library's table (and with `--json` its rows).

use crate::common::problem::{model_grid_flag, setup, ProblemArgs};
use crate::common::{count_as, lib_err, num, outln, parse_list, rob_err_as, usage, Flags};
use anyhow::Result;
use clap::Args;
use robotics::ttgo_bench::{self, BenchParams, BenchProblem, BenchReport};
use serde_json::json;
use tensortrain::memory;

/// Arguments of `tt benchmark`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct BenchmarkArgs {
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Number of test cases (random task values, or repeated seeds without task axes).
    #[arg(long, default_value_t = ttgo_bench::DEFAULT_CASES)]
    pub cases: usize,
    /// Sample priorities to compare.
    #[arg(long, default_value = "0,0.5,0.75,0.9")]
    pub alphas: String,
    /// Numbers of samples N to compare.
    #[arg(long, default_value = "1,10,100,1000")]
    pub samples: String,
    /// Refine the best this many candidates of each run (min(N, this)).
    #[arg(long, default_value_t = ttgo_bench::DEFAULT_REFINE_BEST)]
    pub refine_best: usize,
    /// A refined solution is a success when its cost is below this (default: 1e-3 above the
    /// known optimum for the B.1 costs; for densities, 99% of the global maximum).
    #[arg(long)]
    pub threshold: Option<f64>,
    /// Seed of the task values and the samples.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

/// The benchmark's names of its parameters and the flags that set them.
const FLAGS: &Flags = &[
    ("cases", "--cases"),
    ("alphas", "--alphas"),
    ("samples", "--samples"),
    ("count", "--samples"),
    ("alpha", "--alphas"),
    ("refine_best", "--refine-best"),
    ("threshold", "--threshold"),
];

fn params(a: &BenchmarkArgs) -> Result<BenchParams> {
    let alphas: Vec<f64> = parse_list(&a.alphas, "--alphas")?;
    let ns: Vec<f64> = parse_list(&a.samples, "--samples")?;
    if ns
        .iter()
        .any(|&n| n < 1.0 || n.fract() != 0.0 || n > usize::MAX as f64)
    {
        return Err(usage(
            "--samples: give positive integers, e.g. 1,10,100,1000",
        ));
    }
    let p = BenchParams {
        cases: a.cases,
        alphas,
        samples: ns.iter().map(|&n| n as usize).collect(),
        refine_best: a.refine_best,
        threshold: a.threshold,
        seed: a.seed,
        ..BenchParams::default()
    };
    p.validate().map_err(|e| rob_err_as(e, FLAGS))?;
    // Per sample of the largest query: as in `tt optimize`, its multi-index and point, the
    // point with the task, its cost and rank.
    // Per case its task values (a vector: 3 words and one per task axis).
    memory::check(
        "--cases",
        memory::bytes(&[p.cases, a.problem.task_dims.saturating_add(3), 8]),
    )
    .map_err(lib_err)?;
    let n = p.samples.iter().copied().max().unwrap_or(0);
    let d = a.problem.domain.dim;
    memory::check(
        "--samples",
        memory::bytes(&[n, d.saturating_mul(4).saturating_add(5), 8]),
    )
    .map_err(lib_err)?;
    Ok(p)
}

/// The report as a markdown table (numbers to four significant digits), with what the
/// columns mean under it.
fn print_table(r: &BenchReport) -> Result<()> {
    let (sign, what) = if r.maximized {
        (-1.0, "value")
    } else {
        (1.0, "cost")
    };
    outln!(
        "{} (d = {}, {}), {}; success: {what} {} {}; the best {} of the N candidates refined",
        r.function,
        r.ndim,
        count_as(r.task_dims, "task axis", "task axes"),
        count_as(r.cases, "case", "cases"),
        if r.maximized { ">=" } else { "<=" },
        num(sign * r.threshold),
        r.refine_best
    );
    outln!("| method | alpha | N | success (refined) | success (best) | c_i | c_f | ms/query |");
    outln!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    for row in &r.rows {
        outln!(
            "| {} | {} | {} | {:.2} | {:.2} | {} | {} | {} |",
            row.method,
            row.alpha.map_or("-".to_string(), num),
            row.samples,
            row.success_rate,
            row.best_success_rate,
            num(sign * row.mean_initial_cost),
            num(sign * row.mean_final_cost),
            num(1e3 * row.mean_query_seconds)
        );
    }
    outln!("");
    outln!(
        "method: uniform = N random points of the decision box; ttgo = N samples of the TTGO \
         model with priority alpha (0: exact sampling, near 1: concentrated on the modes)"
    );
    outln!(
        "success (refined): fraction of all refined candidates that end as successes; \
         success (best): fraction of cases whose best solution is a success"
    );
    outln!(
        "c_i, c_f: mean {what} of the best candidate before refinement (c_i) and of the best \
         solution after it (c_f); ms/query: mean milliseconds per query (drawing, re-scoring, \
         refinement)"
    );
    Ok(())
}

/// Runs `tt benchmark`.
///
/// # Errors
/// Usage errors for bad arguments (checked before the model is built); the build's and the
/// queries' errors.
pub fn run(a: BenchmarkArgs) -> Result<()> {
    let params = params(&a)?;
    let prob = setup(&a.problem, a.json)?;
    let flags = [FLAGS, &[("grid", model_grid_flag(&a.problem))]].concat();
    let report = ttgo_bench::run(
        &BenchProblem {
            tasks: None,
            label: &prob.label,
            model: &prob.model,
            cost: &prob.cost,
            maximized: prob.is_density,
            exact: None,
        },
        &params,
    )
    .map_err(|e| rob_err_as(e, &flags))?;
    print_table(&report)?;
    if a.json {
        let recs: Vec<_> = report
            .rows
            .iter()
            .map(|r| {
                json!({
                    "success_rate": r.success_rate,
                    "best_success_rate": r.best_success_rate,
                    "mean_initial_cost": r.mean_initial_cost,
                    "mean_final_cost": r.mean_final_cost,
                    "mean_query_seconds": r.mean_query_seconds,
                    "method": r.method.name(),
                    "samples": r.samples,
                    "alpha": r.alpha,
                })
            })
            .collect();
        outln!(
            "{}",
            json!({
                "function": report.function,
                "ndim": report.ndim,
                "task_dims": report.task_dims,
                "cases": report.cases,
                "threshold": report.threshold,
                "build_seconds": prob.build_seconds,
                "ranks": prob.model.tt().ranks(),
                "results": recs,
            })
        );
    }
    Ok(())
}
