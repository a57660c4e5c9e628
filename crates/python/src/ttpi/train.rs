//! `train`: TTPI with checkpoints, resume, progress and Ctrl-C.

use super::helpers::{check_ttm, file_err, type_name};
use super::policy::PyPolicy;
use super::system::PySystem;
use crate::cross::Pending;
use crate::rob_err;
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};
use robotics::ttpi::{
    best_path, load_checkpoint, save_checkpoint, system_by_name, train_with_progress, value_path,
    IterationRecord, Policy, System, TtpiParams, TtpiPhase, TtpiReport, TtpiState,
};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The keywords of `train` that override [`TtpiParams`], in the order they are applied.
const OVERRIDES: [&str; 7] = [
    "gamma",
    "value_sweeps",
    "tolerance",
    "max_rank",
    "value_max_rank",
    "beam",
    "convergence",
];

/// The system argument: a `System` or a name.
fn system_arg(system: &Bound<'_, PyAny>) -> PyResult<Arc<dyn System>> {
    if let Ok(s) = system.downcast::<PySystem>() {
        return Ok(s.get().sys.clone());
    }
    if let Ok(name) = system.extract::<String>() {
        return Ok(Arc::from(system_by_name(&name, None).map_err(rob_err)?));
    }
    Err(PyTypeError::new_err(format!(
        "train: system must be a tensortrain.ttpi.System or a system name, got {}",
        type_name(system)
    )))
}

/// The Python keyword that sets a [`TtpiParams`] field.
fn keyword_of(field: &str) -> &str {
    match field {
        "value_max_rank" => "max_rank or value_max_rank",
        "advantage_max_rank" => "max_rank",
        "value_tolerance" | "advantage_tolerance" | "value_round" | "advantage_round" => {
            "tolerance"
        }
        "max_iterations" => "iterations",
        "max_seconds" => "seconds",
        other => other,
    }
}

/// A training error: invalid parameters named by their keywords.
fn train_err(e: robotics::Error) -> PyErr {
    match e {
        robotics::Error::InvalidParam { name, reason } => {
            PyValueError::new_err(format!("train: {}: {reason}", keyword_of(name)))
        }
        other => rob_err(other),
    }
}

/// A float keyword.
fn float_kw(v: &Bound<'_, PyAny>, k: &str) -> PyResult<f64> {
    v.extract::<f64>().map_err(|_| {
        PyTypeError::new_err(format!("train: {k} must be a number, got {}", type_name(v)))
    })
}

/// A count keyword (`>= 0`; zero is left to the library's validation).
fn count_kw(v: &Bound<'_, PyAny>, k: &str) -> PyResult<usize> {
    if v.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "train: {k} must be an int, got bool"
        )));
    }
    let n: i64 = v.extract().map_err(|_| {
        PyTypeError::new_err(format!("train: {k} must be an int, got {}", type_name(v)))
    })?;
    usize::try_from(n)
        .map_err(|_| PyValueError::new_err(format!("train: {k}: must be >= 1, got {n}")))
}

/// Apply the overrides of `train` ([`OVERRIDES`]) to `p`; whether `beam` was given.
fn apply_overrides(
    mut p: TtpiParams,
    kw: Option<&Bound<'_, PyDict>>,
) -> PyResult<(TtpiParams, bool)> {
    let Some(kw) = kw else {
        return Ok((p, false));
    };
    for k in kw.keys() {
        let k: String = k.extract()?;
        if !OVERRIDES.contains(&k.as_str()) {
            return Err(PyTypeError::new_err(format!(
                "train() got an unexpected keyword argument '{k}' (the parameters it overrides are {})",
                OVERRIDES.join(", ")
            )));
        }
    }
    let get = |k: &str| kw.get_item(k);
    if let Some(v) = get("gamma")? {
        p = p.gamma(float_kw(&v, "gamma")?);
    }
    if let Some(v) = get("value_sweeps")? {
        p = p.value_sweeps(count_kw(&v, "value_sweeps")?);
    }
    if let Some(v) = get("tolerance")? {
        // As `tt ttpi train --tolerance`: both crosses, and the roundings no looser.
        let t = float_kw(&v, "tolerance")?;
        let (vr, ar) = (p.value_round.min(t), p.advantage_round.min(t));
        p = p
            .value_tolerance(t)
            .advantage_tolerance(t)
            .value_round(vr)
            .advantage_round(ar);
    }
    if let Some(v) = get("max_rank")? {
        let r = count_kw(&v, "max_rank")?;
        p = p.value_max_rank(r).advantage_max_rank(r);
    }
    if let Some(v) = get("value_max_rank")? {
        p = p.value_max_rank(count_kw(&v, "value_max_rank")?);
    }
    let beam = get("beam")?;
    if let Some(v) = &beam {
        p = p.beam(count_kw(v, "beam")?);
    }
    if let Some(v) = get("convergence")? {
        p = p.convergence(float_kw(&v, "convergence")?);
    }
    Ok((p, beam.is_some()))
}

/// One iteration's record as a dict (the keys of `tt ttpi train --json`'s history).
fn record_dict<'py>(py: Python<'py>, h: &IterationRecord) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("iteration", h.iteration)?;
    d.set_item("delta", h.delta.is_finite().then_some(h.delta))?;
    d.set_item("value_ranks", h.value_ranks.clone())?;
    d.set_item("advantage_ranks", h.advantage_ranks.clone())?;
    d.set_item("value_evals", h.value_evals)?;
    d.set_item("advantage_evals", h.advantage_evals)?;
    d.set_item("seconds", h.seconds)?;
    d.set_item("total_seconds", h.total_seconds)?;
    d.set_item("test_success", h.test_success)?;
    Ok(d)
}

/// A progress event of a phase as a dict.
fn phase_dict(py: Python<'_>, ph: TtpiPhase, evals: usize) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("event", "phase")?;
    let (name, iteration, update, updates) = match ph {
        TtpiPhase::Reward => ("reward", 0, None, None),
        TtpiPhase::Value {
            iteration,
            update,
            updates,
        } => ("value", iteration, Some(update), Some(updates)),
        TtpiPhase::Advantage { iteration } => ("advantage", iteration, None, None),
        TtpiPhase::Test { iteration } => ("test", iteration, None, None),
    };
    d.set_item("phase", name)?;
    d.set_item("iteration", iteration)?;
    d.set_item("update", update)?;
    d.set_item("updates", updates)?;
    d.set_item("evals", evals)?;
    Ok(d)
}

/// The report of a run (the keys of `tt ttpi train --json`, plus the parameters used).
fn report_dict<'py>(
    py: Python<'py>,
    sys: &dyn System,
    rep: &TtpiReport,
    p: &TtpiParams,
    grid: Option<(usize, usize)>,
    output: Option<&Path>,
) -> PyResult<Bound<'py, PyDict>> {
    let st = &rep.state;
    let d = PyDict::new(py);
    d.set_item("system", sys.name())?;
    d.set_item("output", output.map(|o| o.display().to_string()))?;
    d.set_item(
        "value_output",
        output.map(|o| value_path(o).display().to_string()),
    )?;
    d.set_item("iterations", st.iteration)?;
    d.set_item("seconds", st.seconds)?;
    d.set_item("stop", rep.stop.name())?;
    d.set_item("value_ranks", st.value.as_ref().map(|v| v.ranks().to_vec()))?;
    d.set_item("advantage_ranks", st.advantage.ranks().to_vec())?;
    let history = rep
        .history
        .iter()
        .map(|h| record_dict(py, h))
        .collect::<PyResult<Vec<_>>>()?;
    d.set_item("history", history)?;
    let params = PyDict::new(py);
    params.set_item("gamma", p.gamma)?;
    params.set_item("value_sweeps", p.value_sweeps)?;
    params.set_item("value_tolerance", p.value_tolerance)?;
    params.set_item("advantage_tolerance", p.advantage_tolerance)?;
    params.set_item("value_round", p.value_round)?;
    params.set_item("advantage_round", p.advantage_round)?;
    params.set_item("value_max_rank", p.value_max_rank)?;
    params.set_item("advantage_max_rank", p.advantage_max_rank)?;
    params.set_item("beam", p.beam)?;
    params.set_item("convergence", p.convergence)?;
    params.set_item("max_iterations", p.max_iterations)?;
    params.set_item(
        "max_seconds",
        p.max_seconds.is_finite().then_some(p.max_seconds),
    )?;
    params.set_item("test_starts", p.test_starts)?;
    params.set_item("seed", p.seed)?;
    params.set_item("grid", grid)?;
    d.set_item("params", params)?;
    Ok(d)
}

/// The first error of a run's Python side (Ctrl-C or the progress callback) and the
/// progress callback.
struct RunState<'a> {
    pending: Pending,
    progress: Option<&'a Py<PyAny>>,
}

impl RunState<'_> {
    /// Check Ctrl-C and pass a phase event to the progress callback; an error is kept and
    /// stops the run (`Break`): at once in a cross, the interrupted iteration discarded; at
    /// the quick test's announcement the test is skipped and the iteration's checkpoint
    /// written first (see `robotics::ttpi::train_with_progress`).
    fn phase(&self, ph: TtpiPhase, evals: usize) -> ControlFlow<()> {
        if self.pending.is_set() {
            return ControlFlow::Break(());
        }
        let r = Python::with_gil(|py| -> PyResult<()> {
            py.check_signals()?;
            if let Some(cb) = self.progress {
                cb.bind(py).call1((phase_dict(py, ph, evals)?,))?;
            }
            Ok(())
        });
        match r {
            Ok(()) => ControlFlow::Continue(()),
            Err(e) => {
                self.pending.set(e);
                ControlFlow::Break(())
            }
        }
    }

    /// After an iteration (its checkpoint written): check Ctrl-C and pass the record to the
    /// progress callback (see `Pending::event`).
    fn iteration(&self, rec: &IterationRecord) -> ControlFlow<()> {
        self.pending.event(self.progress, |py| {
            let d = record_dict(py, rec)?;
            d.set_item("event", "iteration")?;
            Ok(d)
        })
    }
}

/// Train a TTPI policy for `system` (a `System` or a name), starting from the system's
/// defaults (`TtpiParams::for_system`). Returns `(report, policy)`: the report is a dict with
/// `system`, `output`, `value_output`, `iterations` (completed, a resumed run's included),
/// `seconds`, `stop` (`'converged'`, `'max_iterations'`, `'max_seconds'` or `'observer'`),
/// `value_ranks`, `advantage_ranks`, `history` (a dict per iteration of this run), `best`
/// (see `keep_best`; None without it) and `params` (the parameters used).
///
/// `output`: a `.ttm` path; the checkpoint (the policy, and the value in `P.value.ttm`) is
/// written after every iteration, and `resume=True` continues from it (same system and grid).
/// `iterations` and `seconds` are budgets (a resumed run counts its earlier ones); `grid =
/// (state_nodes, action_nodes)` re-grids the continuous axes; `test_starts` random starts of
/// the quick rollout test after each iteration (0: none). The overrides: `gamma`,
/// `value_sweeps`, `tolerance` (both crosses), `max_rank` (value and advantage),
/// `value_max_rank`, `beam`, `convergence`. `progress`: a callable receiving a dict per event
/// (`event` = `'phase'`, with `phase`, `iteration`, `update`, `updates`, `evals`; or
/// `'iteration'`, with the history record, after its checkpoint); returning `False` from an
/// iteration event stops the run (`stop = 'observer'`). Ctrl-C raises `KeyboardInterrupt`
/// once the checkpoint holds the last complete iteration (iteration 0, the reward model,
/// when the first iteration was interrupted).
///
/// `keep_best=True` also keeps the policy of the iteration with the best quick-test success
/// (the latest of equals) in `P.best.ttm` beside `output` (its value in `P.best.value.ttm`),
/// as `tt ttpi train --keep-best`: policy iteration on a grid can degrade once the value
/// reaches its rank cap, and the checkpoint is always the last iteration. It needs `output`
/// and `test_starts > 0`; after a resume it ranks the resumed iterations only. The report's
/// `best` is then `{iteration, test_success, output}` (None until an iteration was kept).
#[pyfunction]
#[pyo3(signature = (system, output=None, iterations=None, seconds=None, seed=0, resume=false, grid=None, test_starts=None, progress=None, keep_best=false, **overrides))]
#[allow(clippy::too_many_arguments)]
pub(super) fn train<'py>(
    py: Python<'py>,
    system: &Bound<'py, PyAny>,
    output: Option<PathBuf>,
    iterations: Option<usize>,
    seconds: Option<f64>,
    seed: u64,
    resume: bool,
    grid: Option<(usize, usize)>,
    test_starts: Option<usize>,
    progress: Option<Py<PyAny>>,
    keep_best: bool,
    overrides: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Bound<'py, PyDict>, PyPolicy)> {
    let sys = system_arg(system)?;
    let mut p = TtpiParams::for_system(sys.name()).seed(seed);
    if let Some(n) = iterations {
        p = p.max_iterations(n);
    }
    if let Some(t) = seconds {
        p = p.max_seconds(t);
    }
    if let Some(n) = test_starts {
        p = p.test_starts(n);
    }
    let (mut p, beam_given) = apply_overrides(p, overrides)?;
    p.validate().map_err(train_err)?;
    if let Some(out) = &output {
        check_ttm(out, "train: output")?;
    }
    let best_out = match (keep_best, &output) {
        (false, _) => None,
        (true, None) => {
            return Err(PyValueError::new_err(
                "train: keep_best=True writes P.best.ttm beside the checkpoint: give output",
            ))
        }
        (true, Some(_)) if p.test_starts == 0 => {
            return Err(PyValueError::new_err(
                "train: keep_best=True ranks the iterations by the quick rollout test: give test_starts > 0",
            ))
        }
        (true, Some(out)) => Some(best_path(out)),
    };
    // (iteration, quick-test success) of the policy in `best_out`.
    let mut best: Option<(usize, f64)> = None;
    let start = if resume {
        let out = output.as_deref().ok_or_else(|| {
            PyValueError::new_err(
                "train: resume=True continues the checkpoint at output=; give output",
            )
        })?;
        let (csys, st, beam) = py
            .allow_threads(|| load_checkpoint(out))
            .map_err(|e| file_err(e, out, "a checkpoint to resume"))?;
        if csys.name() != sys.name() || csys.params() != sys.params() {
            return Err(PyValueError::new_err(format!(
                "train: resume: '{}' is a checkpoint of '{}' {:?}, not of '{}' {:?}",
                out.display(),
                csys.name(),
                csys.params(),
                sys.name(),
                sys.params()
            )));
        }
        if !beam_given {
            p.beam = beam;
        }
        Some(st)
    } else {
        None
    };
    let mut saved = start.as_ref().map(|s| s.iteration);
    let run = RunState {
        pending: Pending::default(),
        progress: progress.as_ref(),
    };
    let mut save_err: Option<(robotics::Error, PathBuf)> = None;
    let (beam, gamma) = (p.beam, p.gamma);
    let inner = &*sys;
    let result = py.allow_threads(|| {
        let mut observer = |rec: &IterationRecord, st: &TtpiState| {
            if let Some(out) = &output {
                if let Err(e) = save_checkpoint(out, inner, beam, gamma, st) {
                    save_err = Some((e, out.clone()));
                    return ControlFlow::Break(());
                }
                saved = Some(st.iteration);
            }
            if let (Some(path), Some(s)) = (&best_out, rec.test_success) {
                if best.is_none_or(|(_, b)| s >= b) {
                    if let Err(e) = save_checkpoint(path, inner, beam, gamma, st) {
                        save_err = Some((e, path.clone()));
                        return ControlFlow::Break(());
                    }
                    best = Some((rec.iteration, s));
                }
            }
            run.iteration(rec)
        };
        let r = train_with_progress(inner, &p, grid, start, &mut observer, &mut |ph, evals| {
            run.phase(ph, evals)
        });
        // Iteration 0 (the reward model, the greedy policy) of a fresh run is written too,
        // also when the first iteration was interrupted (Ctrl-C, the callback): the run
        // returns the last complete state, and resuming from it continues the same run.
        if let (Ok(rep), Some(out), false) = (&r, &output, resume) {
            if rep.history.is_empty() && save_err.is_none() {
                match save_checkpoint(out, inner, beam, gamma, &rep.state) {
                    Ok(()) => saved = Some(rep.state.iteration),
                    Err(e) => save_err = Some((e, out.clone())),
                }
            }
        }
        r
    });
    if let Some((e, out)) = save_err {
        return Err(PyOSError::new_err(format!(
            "train: cannot write the checkpoint '{}': {e}",
            out.display()
        )));
    }
    if let Some(e) = run.pending.take() {
        if !e.is_instance_of::<PyKeyboardInterrupt>(py) {
            return Err(e);
        }
        let msg = match (&output, saved) {
            (Some(out), Some(k)) => format!(
                "ttpi.train interrupted; the checkpoint '{}' holds iteration {k} (resume=True continues it)",
                out.display()
            ),
            (Some(_), None) => {
                "ttpi.train interrupted while building the reward model; nothing was written"
                    .to_string()
            }
            (None, _) => "ttpi.train interrupted (no output= given: nothing was saved)".to_string(),
        };
        return Err(PyKeyboardInterrupt::new_err(msg));
    }
    let rep = result.map_err(train_err)?;
    let report = report_dict(py, inner, &rep, &p, grid, output.as_deref())?;
    let best = match (best, &best_out) {
        (Some((it, s)), Some(path)) => {
            let b = PyDict::new(py);
            b.set_item("iteration", it)?;
            b.set_item("test_success", s)?;
            b.set_item("output", path.display().to_string())?;
            Some(b)
        }
        _ => None,
    };
    report.set_item("best", best)?;
    let policy = Policy::new(
        rep.state.advantage.clone(),
        inner.state_axes().len(),
        p.beam,
    )
    .map_err(rob_err)?;
    Ok((report, PyPolicy { policy, sys }))
}
