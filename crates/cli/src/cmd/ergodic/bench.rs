//! `tt ergodic bench`: the control step and the pre-processing timed with and without TT
//! (thesis Table 3.1).

use super::params::{params, StatsArgs, FLAGS};
use crate::common::{count, duration, lib_err, num, rob_err_as, usage};
use anyhow::Result;
use clap::Args;
use robotics::ergodic::bench::{bench_dim, BenchSpec, TABLE_VARIANCE};
use serde_json::json;
use std::io::Write;
use tensortrain::memory;

/// Arguments of `tt ergodic bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Dimensions to time, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "2,4,6,8,10")]
    pub dims: Vec<usize>,
    /// Basis functions per axis K.
    #[arg(long, default_value_t = 10)]
    pub basis: usize,
    /// Isotropic components (variance 0.005) of the reference mixture.
    #[arg(long, default_value_t = 6)]
    pub components: usize,
    /// Timed TT steps per dimension (after as many warm-up steps).
    #[arg(long, default_value_t = 2000)]
    pub steps: usize,
    /// Timed naive steps per dimension where K^d <= 1e6 (0 to skip).
    #[arg(long, default_value_t = 20)]
    pub naive_steps: usize,
    #[command(flatten)]
    pub stats: StatsArgs,
    /// Seed of the mixtures.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

/// What the columns of `tt ergodic bench` mean (printed under the table).
const BENCH_LEGEND: [&str; 6] = [
    "d: dimension of the exploration box [0, 1]^d",
    "step median, step mean: time of one TT control step (the mean includes the periodic \
     roundings of W(t))",
    "pre-processing: cross of the density, its Fourier coefficients, the weights and the \
     controller set-up",
    "#Lambda, #W_hat, #W(t): numbers stored for the weights, the density's coefficients and \
     the running statistics in TT form (K^d each without TT)",
    "naive step: one control step with the dense K^d tensors (timed where K^d <= 1e6, \
     '-' otherwise)",
    "(times are wall-clock on this machine; --json gives them in seconds)",
];

/// Runs `tt ergodic bench`.
///
/// # Errors
/// Usage errors for bad arguments; the benchmark's errors.
pub fn run(a: BenchArgs) -> Result<()> {
    if a.steps == 0 {
        return Err(usage("--steps must be at least 1 (the timed TT steps)"));
    }
    // One time per timed step is kept for the statistics.
    memory::check("--steps", memory::bytes(&[a.steps, 8])).map_err(lib_err)?;
    memory::check("--naive-steps", memory::bytes(&[a.naive_steps, 8])).map_err(lib_err)?;
    let p = params(1.0, 0.01, &a.stats, None);
    let mut records = Vec::new();
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "ergodic bench: K = {} basis functions per axis, {} of variance {}, W(t) rank cap {} + {} \
         (rounded every {})",
        a.basis,
        count(a.components, "component"),
        num(TABLE_VARIANCE),
        a.stats.max_rank,
        a.stats.round_period,
        count(a.stats.round_period, "step")
    )?;
    writeln!(
        out,
        "{:>3} {:>12} {:>12} {:>15} {:>10} {:>10} {:>10} {:>12}",
        "d",
        "step median",
        "step mean",
        "pre-processing",
        "#Lambda",
        "#W_hat",
        "#W(t)",
        "naive step"
    )?;
    for &d in &a.dims {
        let spec = BenchSpec {
            dim: d,
            basis: a.basis,
            components: a.components,
            seed: a.seed,
            steps: a.steps,
            naive_steps: a.naive_steps,
            params: p.clone(),
        };
        let r = bench_dim(&spec).map_err(|e| rob_err_as(e, FLAGS))?;
        writeln!(
            out,
            "{:>3} {:>12} {:>12} {:>15} {:>10} {:>10} {:>10} {:>12}",
            d,
            duration(r.step_seconds),
            duration(r.step_mean_seconds),
            duration(r.preprocess_seconds),
            r.parameters.weights,
            r.parameters.coefficients,
            r.parameters.statistics,
            r.naive_step_seconds.map_or("-".to_string(), duration)
        )?;
        records.push(json!({
            "dim": d,
            "step_seconds": r.step_seconds,
            "step_mean_seconds": r.step_mean_seconds,
            "preprocess_seconds": r.preprocess_seconds,
            "coefficients_seconds": r.coefficients_seconds,
            "parameters": {
                "grad_phi": r.parameters.grad_phi,
                "weights": r.parameters.weights,
                "coefficients": r.parameters.coefficients,
                "statistics": r.parameters.statistics,
                "dense": r.dense_parameters,
            },
            "coefficient_ranks": r.coefficient_ranks,
            "weight_ranks": r.weight_ranks,
            "density_evals": r.evals,
            "cross_error": r.cross_error,
            "naive_step_seconds": r.naive_step_seconds,
            "metric": r.metric,
        }));
    }
    writeln!(out)?;
    for line in BENCH_LEGEND {
        writeln!(out, "{line}")?;
    }
    if a.json {
        let j = json!({
            "basis": a.basis,
            "components": a.components,
            "variance": TABLE_VARIANCE,
            "steps": a.steps,
            "max_rank": a.stats.max_rank,
            "round_period": a.stats.round_period,
            "records": records,
        });
        writeln!(out, "{j}")?;
    }
    Ok(())
}
