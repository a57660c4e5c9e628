//! A cross job: approximate a function on a domain by TT-cross, save the model, print the
//! report (and optionally plot the convergence). `tt cross` and `tt demo` run it.

use super::error::{lib_err, lib_err_as, usage, Flags};
use super::model::{check_model_path, save_model};
use super::output::{check_output_path, count, count_as, duration, num, outln};
use super::progress::Bar;
use crate::plot;
use anyhow::Result;
use serde_json::json;
use std::path::Path;
use std::time::Instant;
use tensortrain::cross::{self, CrossParams, StopReason};
use tensortrain::func::BatchFn;
use tensortrain::Domain;
use tensortrain::TtFunction;

/// What to approximate, with what, and where the results go.
pub struct CrossJob<'a> {
    /// The function.
    pub f: &'a dyn BatchFn,
    /// Its name in the output.
    pub label: String,
    /// The grid.
    pub domain: Domain,
    /// Cross parameters.
    pub params: CrossParams,
    /// The model file to write.
    pub output: &'a Path,
    /// Where to plot the convergence history, if anywhere.
    pub plot: Option<&'a Path>,
    /// Print one JSON object as the last line of stdout.
    pub json: bool,
    /// The flags behind the cross parameters, for error messages ([`lib_err_as`]).
    pub flags: &'a Flags,
}

/// A stop reason in words, for the human-readable report.
pub fn stop_words(s: StopReason) -> &'static str {
    match s {
        StopReason::Converged => "converged",
        StopReason::Stalled => "stalled (the error stopped improving)",
        StopReason::MaxRank => "stopped at the rank limit (--max-rank)",
        StopReason::MaxSweeps => "stopped at the sweep limit (--max-sweeps)",
        StopReason::MaxEvals => "stopped: the evaluation budget ran out (--max-evals)",
        StopReason::Observer => "stopped on request",
        #[allow(unreachable_patterns)]
        _ => "stopped",
    }
}

/// Runs the job.
///
/// # Errors
/// The cross's errors (usage errors for bad parameters), the model file's.
pub fn run_cross(job: CrossJob<'_>) -> Result<()> {
    check_model_path(job.output, "--output")?;
    if let Some(p) = job.plot {
        check_output_path(p, "--plot")?;
    }
    let start = Instant::now();
    let mut bar = Bar::new(job.params.max_sweeps);
    let result = cross::cross_on_domain(&job.domain, job.f, &job.params, Some(&mut bar));
    bar.finish();
    let (tt, report) = result.map_err(|e| lib_err_as(e, job.flags))?;
    if report.sweeps == 0 {
        // A model from no finished sweep is zero: an error, not a saved wrong answer.
        let lower: usize = job.domain.axes().iter().map(|a| a.len()).sum();
        return Err(usage(format!(
            "--max-evals: the evaluation budget ({} evaluations) ran out before the first sweep \
             finished, so there is no model; raise --max-evals (a first sweep needs at least \
             {lower} here, one per node of every axis, and more at higher ranks)",
            report.evals
        )));
    }
    let model = TtFunction::new(tt, job.domain).map_err(lib_err)?;
    save_model(&model, job.output)?;
    let seconds = start.elapsed().as_secs_f64();
    let tt = model.tt();
    outln!(
        "{}: d = {}, ranks {:?}, {} parameters",
        job.label,
        tt.ndim(),
        tt.ranks(),
        tt.num_params()
    );
    let outcome = format!(
        "{} after {}",
        stop_words(report.stop),
        count(report.sweeps, "sweep")
    );
    outln!(
        "{outcome}: validation error {} (target {}); {} ({} from the cache) in {}",
        num(report.validation_error),
        num(job.params.tolerance),
        count_as(report.evals, "function evaluation", "function evaluations"),
        report.cache_hits,
        duration(report.seconds)
    );
    outln!("wrote {}", job.output.display());
    if let Some(path) = job.plot {
        let sweeps: Vec<plot::SweepPoint> = report
            .history
            .iter()
            .map(|h| plot::SweepPoint {
                evals: h.evals as f64,
                error: h.validation_error,
                max_rank: h.max_rank,
            })
            .collect();
        let fig = plot::convergence_chart(
            &format!("TT-cross of {}: {outcome}", job.label),
            &sweeps,
            job.params.tolerance,
        );
        for written in plot::save(&[fig], 1, path)? {
            outln!("wrote {}", written.display());
        }
    }
    if job.json {
        let v = json!({
            "function": job.label,
            "output": job.output.display().to_string(),
            "ndim": tt.ndim(),
            "modes": tt.modes(),
            "evals": report.evals,
            "cache_hits": report.cache_hits,
            "sweeps": report.sweeps,
            "ranks": report.ranks,
            "max_rank": tt.max_rank(),
            "parameters": tt.num_params(),
            "validation_error": report.validation_error,
            "stop": report.stop.name(),
            "seconds": report.seconds,
            "total_seconds": seconds,
            "history": report.history.iter().map(|h| json!({
                "sweep": h.sweep,
                "validation_error": h.validation_error,
                "change": h.change,
                "max_rank": h.max_rank,
                "pivots_added": h.pivots_added,
                "evals": h.evals,
                "seconds": h.seconds,
            })).collect::<Vec<_>>(),
        });
        outln!("{v}");
    }
    Ok(())
}
