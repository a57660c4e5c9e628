//! `IkModel.evaluate` and `PlanModel.evaluate`: the TTGO-against-uniform protocol of Tables
//! 4.1-4.3 (`robotics::ttgo_bench`), as `tt ik eval` / `tt plan eval --json` report it.

use super::{density_kind, robot_err};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use robotics::ttgo_bench::{self, BenchParams, BenchProblem, AUTHORS_THRESHOLD};
use std::time::Instant;
use tensortrain::func::BatchFn;
use tensortrain::ttgo::local::{LocalParams, Objective};
use tensortrain::ttgo::pipeline::TtgoModel;

/// The benchmark's parameters, validated (errors name the Python keywords, which are the
/// library's names).
#[allow(clippy::too_many_arguments)]
pub(super) fn params(
    cases: usize,
    alphas: Vec<f64>,
    samples: Vec<usize>,
    refine_best: usize,
    threshold: f64,
    seed: u64,
    local: LocalParams,
    density: &str,
) -> PyResult<BenchParams> {
    let p = BenchParams {
        cases,
        alphas,
        samples,
        refine_best,
        threshold: Some(threshold),
        seed,
        local,
        density: density_kind(density)?,
    };
    p.validate().map_err(robot_err)?;
    Ok(p)
}

/// Run the benchmark on `model` with `cost` (its exact batch values score the results), the
/// GIL released, and return the `--json` dict: `rows` of {`method`, `alpha`, `samples`,
/// `success`, `refined_success`, `c_i`, `c_f`, `ms_per_query`, `authors_success`}, `cases`,
/// `threshold`, `density`, `seconds`. `targets` draws the test cases (`None`: no task axes).
pub(super) fn run<'py, C>(
    py: Python<'py>,
    model: &TtgoModel,
    cost: &C,
    planar: bool,
    params: &BenchParams,
    density: &str,
    targets: impl FnOnce() -> robotics::Result<Option<Vec<Vec<f64>>>> + Send,
) -> PyResult<Bound<'py, PyDict>>
where
    C: Objective + BatchFn + Sync,
{
    let start = Instant::now();
    let report = py
        .allow_threads(|| {
            let tasks = targets()?;
            // The solver refines the smoothed cost; results are scored on the exact one.
            let exact = |x: &[f64]| {
                let mut out = [0.0];
                match cost.eval_points(x, &mut out) {
                    Ok(()) => out[0],
                    Err(_) => f64::INFINITY,
                }
            };
            ttgo_bench::run(
                &BenchProblem {
                    label: "python",
                    model,
                    cost,
                    exact: Some(&exact),
                    maximized: false,
                    tasks: tasks.as_deref(),
                },
                params,
            )
        })
        .map_err(robot_err)?;
    let rows = PyList::empty(py);
    for (i, r) in report.rows.iter().enumerate() {
        let d = PyDict::new(py);
        d.set_item("method", r.method.name())?;
        d.set_item("alpha", r.alpha)?;
        d.set_item("samples", r.samples)?;
        d.set_item("success", r.best_success_rate)?;
        d.set_item("refined_success", r.success_rate)?;
        d.set_item("c_i", r.mean_initial_cost)?;
        d.set_item("c_f", r.mean_final_cost)?;
        d.set_item("ms_per_query", 1e3 * r.mean_query_seconds)?;
        // The authors' scoring is that of their Panda tables; the planar notebook counts
        // every target.
        let authors = (!planar)
            .then(|| report.union_success(i, AUTHORS_THRESHOLD))
            .flatten();
        match authors {
            Some((tt, uniform)) => {
                let a = PyDict::new(py);
                a.set_item("ttgo", tt)?;
                a.set_item("uniform", uniform)?;
                d.set_item("authors_success", a)?;
            }
            None => d.set_item("authors_success", py.None())?,
        }
        rows.append(d)?;
    }
    let out = PyDict::new(py);
    out.set_item("rows", rows)?;
    out.set_item("cases", report.cases)?;
    out.set_item("threshold", report.threshold)?;
    out.set_item("density", density)?;
    out.set_item("seconds", start.elapsed().as_secs_f64())?;
    Ok(out)
}
