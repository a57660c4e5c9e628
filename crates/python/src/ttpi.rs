//! TTPI from Python (policy iteration with tensor trains, thesis chapter 5): the submodule
//! `_tensortrain.ttpi` (named `tensortrain.ttpi`), re-exported by the package's `tensortrain.ttpi`.
//!
//! `System(name, **params)` is a built-in simulator (`systems()` lists them) with a batched,
//! checked `step`; `train(system, ...)` runs TTPI and returns a report and a `Policy`, writing
//! a checkpoint after each iteration when given `output`; `load(path)` reads a policy back
//! with its system; `evaluate` and `rollout` run the library's evaluation protocol and one
//! trajectory.
//!
//! # Data layout
//!
//! - States are `(n, ds)` and actions `(n, da)` `float64` arrays, one row per state, in the
//!   system's order (`state_names`, `action_names`); a 1-D `(ds,)` array is one state and is
//!   answered with 1-D arrays and floats. Discrete coordinates (faces, switches) are the
//!   floats `0.0, 1.0, ..` of their categories. Inputs go through `convert::points` (any
//!   lossless dtype; C-contiguous `float64` read in place).
//! - Bounds are `(lo, hi)` pairs of `(ds,)` / `(da,)` arrays (a discrete axis of `k`
//!   categories spans `0 .. k - 1`).
//! - Reports are dicts of plain Python values, with the keys of the CLI's `--json` (`tt ttpi
//!   train`, `tt ttpi eval`); a trajectory is a dict of arrays: `states (T + 1, ds)`,
//!   `actions (T, da)`, `rewards (T,)`.
//!
//! # Threads and Ctrl-C
//!
//! Training, evaluation and rollouts release the GIL (so do `step` and `act` on batches of at
//! least [`crate::tt::RELEASE_ROWS`] rows). Ctrl-C works: training takes the GIL back at each
//! progress event of its crosses and after each iteration to run `Python::check_signals`;
//! evaluations and rollouts run on a worker thread while the calling thread checks for
//! signals every [`POLL`]. On Ctrl-C the simulator is wrapped ([`Interruptible`]) so that its
//! next step returns a NaN reward, which the library turns into an error that ends the run at
//! once; `KeyboardInterrupt` is then raised, naming the checkpoint (the last complete
//! iteration) where there is one. A Ctrl-C during the quick rollout test of an iteration, or
//! at its end, lets the iteration finish and be written first.
//!
//! # Errors
//!
//! As the rest of the package (`crate::rob_err`): `ValueError` for unusable input (a wrong
//! width, NaN, a state outside the domain, an unknown system, an invalid parameter), `OSError`
//! for unreadable or corrupt files (`FileNotFoundError` for a missing one), `TypeError` for
//! unknown keywords, `RuntimeError` for a simulator that returns non-finite values.

use crate::convert;
use crate::cross::Pending;
use crate::rob_err;
use crate::tt::{PyTT, RELEASE_ROWS};
use pyo3::exceptions::{
    PyFileNotFoundError, PyKeyboardInterrupt, PyOSError, PyTypeError, PyValueError,
};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};
use robotics::ttpi::system::RngCore;
use robotics::ttpi::{
    evaluate as evaluate_policy, load_checkpoint, rollout_perturbed, save_checkpoint, step_checked,
    system_by_name, train_with_progress, value_path, EvalParams, IterationRecord, Perturbation,
    Policy, Pushing, System, TtpiParams, TtpiPhase, TtpiReport, TtpiState, SYSTEM_NAMES,
};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;
use tensortrain::Axis;

/// How often a waiting call checks for Ctrl-C.
const POLL: Duration = Duration::from_millis(50);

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

/// A system that answers NaN rewards once `stop` is set, so that the library's check of the
/// simulator's output ends a run at its next step (see the module docs); until then it is
/// `inner`, every method delegated (a method added to the trait must be delegated here too,
/// or the wrapper would answer with the trait's default).
#[derive(Debug)]
struct Interruptible<'a> {
    inner: &'a dyn System,
    stop: &'a AtomicBool,
}

impl System for Interruptible<'_> {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn description(&self) -> String {
        self.inner.description()
    }
    fn state_axes(&self) -> &[Axis] {
        self.inner.state_axes()
    }
    fn action_axes(&self) -> &[Axis] {
        self.inner.action_axes()
    }
    fn state_names(&self) -> Vec<String> {
        self.inner.state_names()
    }
    fn action_names(&self) -> Vec<String> {
        self.inner.action_names()
    }
    fn dt(&self) -> f64 {
        self.inner.dt()
    }
    fn params(&self) -> Vec<(String, String)> {
        self.inner.params()
    }
    fn step_one(&self, s: &[f64], a: &[f64], next: &mut [f64]) -> f64 {
        let r = self.inner.step_one(s, a, next);
        if self.stop.load(Ordering::Relaxed) {
            f64::NAN
        } else {
            r
        }
    }
    fn success(&self, s: &[f64]) -> Option<bool> {
        self.inner.success(s)
    }
    fn reached(&self, s: &[f64]) -> bool {
        self.inner.reached(s)
    }
    fn phase_axes(&self) -> [usize; 2] {
        self.inner.phase_axes()
    }
    fn position(&self, s: &[f64]) -> Option<[f64; 2]> {
        self.inner.position(s)
    }
    fn eval_steps(&self) -> usize {
        self.inner.eval_steps()
    }
    fn sample_start(&self, rng: &mut dyn RngCore, out: &mut [f64]) {
        self.inner.sample_start(rng, out);
    }
    fn step(&self, states: &[f64], actions: &[f64], next: &mut [f64], rewards: &mut [f64]) {
        self.inner.step(states, actions, next, rewards);
        if self.stop.load(Ordering::Relaxed) {
            rewards.fill(f64::NAN);
        }
    }
}

/// Run `f(stop)` on a worker thread with the GIL released while this thread checks for
/// Ctrl-C every [`POLL`]; a signal's exception sets `stop` (for an [`Interruptible`] system)
/// and is returned beside `f`'s result.
fn interruptible<R: Send>(
    py: Python<'_>,
    f: impl FnOnce(&AtomicBool) -> R + Send,
) -> (R, Option<PyErr>) {
    let stop = AtomicBool::new(false);
    let pending = Pending::default();
    let r = py.allow_threads(|| {
        std::thread::scope(|scope| {
            let (tx, rx) = std::sync::mpsc::channel();
            let stop = &stop;
            scope.spawn(move || {
                let _ = tx.send(f(stop));
            });
            loop {
                match rx.recv_timeout(POLL) {
                    Ok(r) => return Some(r),
                    Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                        if !stop.load(Ordering::Relaxed) {
                            if let Err(e) = Python::with_gil(|py| py.check_signals()) {
                                pending.set(e);
                                stop.store(true, Ordering::Relaxed);
                            }
                        }
                    }
                    // The worker panicked: the scope re-raises its panic on return.
                    Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => return None,
                }
            }
        })
    });
    (r.expect("the worker sent its result"), pending.take())
}

/// `(lo, hi)` arrays of the axes.
fn bounds<'py>(py: Python<'py>, axes: &[Axis]) -> (Bound<'py, PyAny>, Bound<'py, PyAny>) {
    let (lo, hi): (Vec<f64>, Vec<f64>) = axes.iter().map(|a| a.bounds()).unzip();
    (
        convert::values(py, lo).into_any(),
        convert::values(py, hi).into_any(),
    )
}

/// A system parameter's text as an int, a float or the text itself.
fn param_value<'py>(py: Python<'py>, v: &str) -> PyResult<Bound<'py, PyAny>> {
    Ok(if let Ok(i) = v.parse::<i64>() {
        i.into_pyobject(py)?.into_any()
    } else if let Ok(f) = v.parse::<f64>() {
        f.into_pyobject(py)?.into_any()
    } else {
        v.into_pyobject(py)?.into_any()
    })
}

/// `ValueError` for an invalid input, with the system's coordinate names appended; other
/// errors as [`rob_err`].
fn input_err(e: robotics::Error, what: &str, sys: &dyn System) -> PyErr {
    match e {
        robotics::Error::InvalidParam { reason, .. } => PyValueError::new_err(format!(
            "{what}: {reason} (system '{}': {})",
            sys.name(),
            sys.state_names().join(", ")
        )),
        other => rob_err(other),
    }
}

/// An error about a file: `OSError` or `ValueError` (a file that is not what `what` says)
/// naming the path.
fn file_err(e: robotics::Error, path: &Path, what: &str) -> PyErr {
    let msg = match &e {
        robotics::Error::InvalidParam { reason, .. } => reason.clone(),
        other => other.to_string(),
    };
    let msg = format!("cannot use '{}' as {what}: {msg}", path.display());
    match e {
        robotics::Error::InvalidParam { .. } => PyValueError::new_err(msg),
        robotics::Error::Tt(tensortrain::Error::Io(io))
            if io.kind() == std::io::ErrorKind::NotFound =>
        {
            PyFileNotFoundError::new_err(msg)
        }
        robotics::Error::Tt(tensortrain::Error::Io(_) | tensortrain::Error::Format(_)) => {
            PyOSError::new_err(msg)
        }
        other => rob_err(other),
    }
}

/// Refuse a `.npz` path for a policy: it keeps no metadata, so the policy would not know its
/// system.
fn check_ttm(path: &Path, what: &str) -> PyResult<()> {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("npz"))
    {
        return Err(PyValueError::new_err(format!(
            "{what}: a policy must be a .ttm file, not '{}' (.npz keeps no metadata, so the policy would not know its system)",
            path.display()
        )));
    }
    Ok(())
}

/// A built-in system (a simulator with a batched step and a reward).
#[pyclass(name = "System", module = "tensortrain.ttpi", frozen)]
pub struct PySystem {
    sys: Arc<dyn System>,
}

#[pymethods]
impl PySystem {
    /// The built-in system `name` (see `systems()`); `hard-move` takes `actuators=` (1 to 32,
    /// default 8), the others take no parameters.
    #[new]
    #[pyo3(signature = (name, **params))]
    fn new(name: &str, params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut actuators = None;
        if let Some(kw) = params {
            for (k, v) in kw.iter() {
                let k: String = k.extract()?;
                match k.as_str() {
                    "actuators" if v.is_none() => {}
                    "actuators" => {
                        let n: i64 = v.extract().map_err(|_| {
                            PyTypeError::new_err(format!(
                                "System: actuators must be an int, got {}",
                                type_name(&v)
                            ))
                        })?;
                        // Out of range counts are the library's error; negative ones too.
                        actuators = Some(usize::try_from(n).unwrap_or(0));
                    }
                    _ => {
                        return Err(PyTypeError::new_err(format!(
                            "System() got an unexpected keyword argument '{k}' (the only system parameter is actuators=, of hard-move)"
                        )))
                    }
                }
            }
        }
        let sys = system_by_name(name, actuators).map_err(rob_err)?;
        Ok(PySystem {
            sys: Arc::from(sys),
        })
    }

    /// The system's name (as `System(name)` takes it).
    #[getter]
    fn name(&self) -> &'static str {
        self.sys.name()
    }

    /// A short description, units included.
    #[getter]
    fn description(&self) -> String {
        self.sys.description()
    }

    /// The parameters a saved policy reproduces (`{'actuators': 8}` for hard-move).
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in self.sys.params() {
            d.set_item(k, param_value(py, &v)?)?;
        }
        Ok(d)
    }

    /// Names of the state coordinates, with units.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.sys.state_names()
    }

    /// Names of the action coordinates, with units.
    #[getter]
    fn action_names(&self) -> Vec<String> {
        self.sys.action_names()
    }

    /// `(lo, hi)`: the state domain's box, two `(ds,)` arrays.
    #[getter]
    fn state_bounds<'py>(&self, py: Python<'py>) -> (Bound<'py, PyAny>, Bound<'py, PyAny>) {
        bounds(py, self.sys.state_axes())
    }

    /// `(lo, hi)`: the action domain's box, two `(da,)` arrays.
    #[getter]
    fn action_bounds<'py>(&self, py: Python<'py>) -> (Bound<'py, PyAny>, Bound<'py, PyAny>) {
        bounds(py, self.sys.action_axes())
    }

    /// The state axes with their default grids (`tensortrain.Axis`; discrete ones are
    /// categories).
    #[getter]
    fn state_axes(&self) -> Vec<crate::domain::PyAxis> {
        self.sys
            .state_axes()
            .iter()
            .cloned()
            .map(crate::domain::PyAxis)
            .collect()
    }

    /// The action axes with their default grids.
    #[getter]
    fn action_axes(&self) -> Vec<crate::domain::PyAxis> {
        self.sys
            .action_axes()
            .iter()
            .cloned()
            .map(crate::domain::PyAxis)
            .collect()
    }

    /// Number of state coordinates.
    #[getter]
    fn state_dims(&self) -> usize {
        self.sys.state_axes().len()
    }

    /// Number of action coordinates.
    #[getter]
    fn action_dims(&self) -> usize {
        self.sys.action_axes().len()
    }

    /// Time step in seconds.
    #[getter]
    fn dt(&self) -> f64 {
        self.sys.dt()
    }

    /// Default rollout length of evaluations, in steps.
    #[getter]
    fn eval_steps(&self) -> usize {
        self.sys.eval_steps()
    }

    /// One step of the simulator for each row: `states (n, ds)` and `actions (n, da)` give
    /// `(next_states (n, ds), rewards (n,))`; a 1-D state and action give a 1-D next state
    /// and a float. Inputs are checked: wrong widths, different row counts, NaN or values
    /// outside the domain are a `ValueError` naming the row and coordinate.
    fn step<'py>(
        &self,
        py: Python<'py>,
        states: &Bound<'py, PyAny>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (ds, da) = (self.sys.state_axes().len(), self.sys.action_axes().len());
        let s = convert::points(states, ds, "states")?;
        let a = convert::points(actions, da, "actions")?;
        let (sd, ad) = (s.data(), a.data());
        let (sd, ad): (&[f64], &[f64]) = (&sd, &ad);
        let sys = &*self.sys;
        let (next, rewards) = if s.rows >= RELEASE_ROWS {
            py.allow_threads(|| step_checked(sys, sd, ad))
        } else {
            step_checked(sys, sd, ad)
        }
        .map_err(rob_err)?;
        if s.single && a.single {
            Ok((
                convert::values(py, next).into_any(),
                rewards[0].into_pyobject(py)?.into_any(),
            ))
        } else {
            Ok((
                convert::batch(py, next, ds)?,
                convert::values(py, rewards).into_any(),
            ))
        }
    }

    fn __repr__(&self) -> String {
        let params: String = self
            .sys
            .params()
            .iter()
            .map(|(k, v)| format!(", {k}={v}"))
            .collect();
        format!("System('{}'{params})", self.sys.name())
    }
}

/// The Python type name of `v`, for messages.
fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// A feedback policy `argmax_a A(s, a)` of an advantage TT, with the system it was trained for.
#[pyclass(name = "Policy", module = "tensortrain.ttpi")]
pub struct PyPolicy {
    policy: Policy,
    sys: Arc<dyn System>,
}

#[pymethods]
impl PyPolicy {
    /// The action and the model's value `A(s, a)` for a state: a 1-D `(ds,)` state gives
    /// `(action (da,), value float)`, a batch `(n, ds)` gives `(actions (n, da), values (n,))`
    /// (the same actions row by row). Actions are nodes of the action grid (between them on
    /// continuous axes with `refine = True`). States outside the domain, NaN or of the wrong
    /// width are a `ValueError`.
    fn act<'py>(
        &self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let ds = self.policy.state_dim();
        let pts = convert::points(state, ds, "state")?;
        let data = pts.data();
        let data: &[f64] = &data;
        let p = &self.policy;
        if pts.single {
            let (a, v) = p
                .try_act(data)
                .map_err(|e| input_err(e, "state", &*self.sys))?;
            return Ok((
                convert::values(py, a).into_any(),
                v.into_pyobject(py)?.into_any(),
            ));
        }
        let (a, v) = if pts.rows >= RELEASE_ROWS {
            py.allow_threads(|| p.try_act_batch(data))
        } else {
            p.try_act_batch(data)
        }
        .map_err(|e| input_err(e, "state", &*self.sys))?;
        Ok((
            convert::batch(py, a, p.action_dim())?,
            convert::values(py, v).into_any(),
        ))
    }

    /// The system the policy was trained for.
    #[getter]
    fn system(&self) -> PySystem {
        PySystem {
            sys: self.sys.clone(),
        }
    }

    /// Number of state coordinates.
    #[getter]
    fn state_dims(&self) -> usize {
        self.policy.state_dim()
    }

    /// Number of action coordinates.
    #[getter]
    fn action_dims(&self) -> usize {
        self.policy.action_dim()
    }

    /// Beam width of the search over the action axes.
    #[getter]
    fn beam(&self) -> usize {
        self.policy.beam()
    }

    /// Whether continuous actions are refined between grid nodes (coordinate ascent on the
    /// advantage's cubic interpolant; never worse than the grid action by the model). Off by
    /// default: grid actions, as in training.
    #[getter]
    fn get_refine(&self) -> bool {
        self.policy.refines()
    }

    #[setter]
    fn set_refine(&mut self, on: bool) {
        self.policy.set_refine(on);
    }

    /// The advantage `A(s, a)` as a `TT` over the state axes followed by the action axes
    /// (cubic interpolation).
    #[getter]
    fn advantage(&self) -> PyTT {
        PyTT::new(self.policy.model().clone())
    }

    /// Write the policy (a `.ttm` file with the system's name and parameters, the state
    /// dimension and the beam; `load` reads it back). Not a checkpoint: `train(...,
    /// resume=True)` continues from the file that `train(output=...)` writes.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        check_ttm(&path, "save")?;
        let (p, sys) = (&self.policy, &*self.sys);
        py.allow_threads(|| p.save(sys, &path))
            .map_err(|e| file_err(e, &path, "a policy file"))
    }

    fn __repr__(&self) -> String {
        format!(
            "Policy(system='{}', state_dims={}, action_dims={}, beam={}, ranks={:?}, refine={})",
            self.sys.name(),
            self.policy.state_dim(),
            self.policy.action_dim(),
            self.policy.beam(),
            self.policy.model().ranks(),
            if self.policy.refines() {
                "True"
            } else {
                "False"
            }
        )
    }
}

/// The names of the built-in systems.
#[pyfunction]
fn systems() -> Vec<&'static str> {
    SYSTEM_NAMES.to_vec()
}

/// A saved policy (a `.ttm` file from `Policy.save` or the checkpoint `train(output=...)`
/// writes) with its system (`policy.system`), found by the name and parameters in the file.
/// A file that is not a TTPI policy is a `ValueError`, an unreadable or corrupt one an
/// `OSError`.
#[pyfunction]
fn load(py: Python<'_>, path: PathBuf) -> PyResult<PyPolicy> {
    let (policy, sys) = py
        .allow_threads(|| Policy::load(&path))
        .map_err(|e| file_err(e, &path, "a policy"))?;
    Ok(PyPolicy {
        policy,
        sys: Arc::from(sys),
    })
}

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

/// The first error of a run's Python side (Ctrl-C or the progress callback), the flag that
/// poisons the simulator, and the checkpoint's iteration.
struct RunState<'a> {
    pending: Pending,
    stop: AtomicBool,
    progress: Option<&'a Py<PyAny>>,
}

impl RunState<'_> {
    /// Check Ctrl-C and pass a phase event to the progress callback; an error stops the run
    /// at once (the simulator poisoned), except in the quick test, which the iteration's
    /// checkpoint then follows.
    fn phase(&self, ph: TtpiPhase, evals: usize) {
        if self.pending.is_set() {
            return;
        }
        let r = Python::with_gil(|py| -> PyResult<()> {
            py.check_signals()?;
            if let Some(cb) = self.progress {
                cb.bind(py).call1((phase_dict(py, ph, evals)?,))?;
            }
            Ok(())
        });
        if let Err(e) = r {
            self.pending.set(e);
            if !matches!(ph, TtpiPhase::Test { .. }) {
                self.stop.store(true, Ordering::Relaxed);
            }
        }
    }

    /// After an iteration (its checkpoint written): check Ctrl-C and pass the record to the
    /// progress callback; whether the run goes on.
    fn iteration(&self, rec: &IterationRecord) -> bool {
        if self.pending.is_set() {
            return false;
        }
        let r = Python::with_gil(|py| -> PyResult<bool> {
            py.check_signals()?;
            let Some(cb) = self.progress else {
                return Ok(true);
            };
            let d = record_dict(py, rec)?;
            d.set_item("event", "iteration")?;
            let r = cb.bind(py).call1((d,))?;
            // Returning False stops the run (None or anything else goes on).
            Ok(!matches!(r.downcast::<PyBool>(), Ok(b) if !b.is_true()))
        });
        match r {
            Ok(go) => go,
            Err(e) => {
                self.pending.set(e);
                false
            }
        }
    }
}

/// Train a TTPI policy for `system` (a `System` or a name), starting from the system's
/// defaults (`TtpiParams::for_system`). Returns `(report, policy)`: the report is a dict with
/// `system`, `output`, `value_output`, `iterations` (completed, a resumed run's included),
/// `seconds`, `stop` (`'converged'`, `'max_iterations'`, `'max_seconds'` or `'observer'`),
/// `value_ranks`, `advantage_ranks`, `history` (a dict per iteration of this run) and
/// `params` (the parameters used).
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
/// once the checkpoint holds the last complete iteration.
#[pyfunction]
#[pyo3(signature = (system, output=None, iterations=None, seconds=None, seed=0, resume=false, grid=None, test_starts=None, progress=None, **overrides))]
#[allow(clippy::too_many_arguments)]
fn train<'py>(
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
        stop: AtomicBool::new(false),
        progress: progress.as_ref(),
    };
    let mut save_err = None;
    let (beam, gamma) = (p.beam, p.gamma);
    let inner = &*sys;
    let result = py.allow_threads(|| {
        let guarded = Interruptible {
            inner,
            stop: &run.stop,
        };
        let mut observer = |rec: &IterationRecord, st: &TtpiState| {
            if let Some(out) = &output {
                if let Err(e) = save_checkpoint(out, inner, beam, gamma, st) {
                    save_err = Some(e);
                    return ControlFlow::Break(());
                }
                saved = Some(st.iteration);
            }
            if run.iteration(rec) {
                ControlFlow::Continue(())
            } else {
                ControlFlow::Break(())
            }
        };
        let r = train_with_progress(
            &guarded,
            &p,
            grid,
            start,
            &mut observer,
            &mut |ph, evals| run.phase(ph, evals),
        );
        // Iteration 0 (the reward model, the greedy policy) of a fresh run is written too.
        if let (Ok(rep), Some(out), false) = (&r, &output, resume) {
            if rep.history.is_empty() && save_err.is_none() && !run.pending.is_set() {
                if let Err(e) = save_checkpoint(out, inner, beam, gamma, &rep.state) {
                    save_err = Some(e);
                }
            }
        }
        r
    });
    if let Some(e) = save_err {
        let out = output.as_deref().unwrap_or(Path::new(""));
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
                "ttpi.train interrupted before its first iteration completed; nothing was written"
                    .to_string()
            }
            (None, _) => "ttpi.train interrupted (no output= given: nothing was saved)".to_string(),
        };
        return Err(PyKeyboardInterrupt::new_err(msg));
    }
    let rep = result.map_err(train_err)?;
    let report = report_dict(py, inner, &rep, &p, grid, output.as_deref())?;
    let policy = Policy::new(
        rep.state.advantage.clone(),
        inner.state_axes().len(),
        p.beam,
    )
    .map_err(rob_err)?;
    Ok((report, PyPolicy { policy, sys }))
}

/// Evaluate a policy from `starts` random starts (the system's protocol, seeded by `seed`)
/// for `steps` steps each (default: the system's `eval_steps`). Returns a dict as `tt ttpi
/// eval --json`: `system`, `starts`, `steps`, `success_rate` (None where the system defines
/// no success), `mean_return`, `mean_path_efficiency` (None where undefined),
/// `seconds_per_step` (one policy query, one thread), the disturbances and `refine_actions`.
/// Disturbances: `action_noise` and `kick` (standard deviations as fractions of the axes'
/// ranges: per step on the action, once a quarter into the rollout on the state); for
/// pushing policies, `added_mass` (a fraction of the slider's mass) at `mass_offset` (m,
/// slider frame).
#[pyfunction]
#[pyo3(signature = (policy, starts=100, steps=None, seed=0, action_noise=0.0, kick=0.0, added_mass=0.0, mass_offset=(0.04, 0.04)))]
#[allow(clippy::too_many_arguments)]
fn evaluate<'py>(
    py: Python<'py>,
    policy: PyRef<'py, PyPolicy>,
    starts: usize,
    steps: Option<usize>,
    seed: u64,
    action_noise: f64,
    kick: f64,
    added_mass: f64,
    mass_offset: (f64, f64),
) -> PyResult<Bound<'py, PyDict>> {
    let mut sys = policy.sys.clone();
    if added_mass != 0.0 {
        if sys.name() != "pushing" {
            return Err(PyValueError::new_err(format!(
                "evaluate: added_mass is for pushing policies; this policy is for {}",
                sys.name()
            )));
        }
        let pushed = Pushing::with_added_mass(added_mass, [mass_offset.0, mass_offset.1])
            .map_err(rob_err)?;
        sys = Arc::new(pushed);
    }
    let ep = EvalParams {
        starts,
        steps: steps.unwrap_or(sys.eval_steps()),
        seed,
        perturb: Perturbation { action_noise, kick },
    };
    let p = &policy.policy;
    let inner = &*sys;
    let (r, interrupted) = interruptible(py, |stop| {
        evaluate_policy(p, &Interruptible { inner, stop }, &ep)
    });
    if let Some(e) = interrupted {
        return Err(e);
    }
    let rep = r.map_err(|e| match e {
        robotics::Error::InvalidParam { name, reason } => {
            PyValueError::new_err(format!("evaluate: {name}: {reason}"))
        }
        other => rob_err(other),
    })?;
    let d = PyDict::new(py);
    d.set_item("system", sys.name())?;
    d.set_item("starts", rep.starts)?;
    d.set_item("steps", rep.steps)?;
    d.set_item("success_rate", rep.success_rate)?;
    d.set_item("mean_return", rep.mean_return)?;
    d.set_item("mean_path_efficiency", rep.mean_path_efficiency)?;
    d.set_item("seconds_per_step", rep.seconds_per_step)?;
    d.set_item("action_noise", action_noise)?;
    d.set_item("kick", kick)?;
    d.set_item("refine_actions", p.refines())?;
    d.set_item("added_mass", added_mass)?;
    d.set_item("mass_offset", (added_mass != 0.0).then_some(mass_offset))?;
    Ok(d)
}

/// Roll the policy out from `state` (`(ds,)`) for `steps` steps (default: the system's
/// `eval_steps`), optionally disturbed as in `evaluate` (seeded by `seed`). Returns a dict:
/// `states (steps + 1, ds)` (the start first), `actions (steps, da)`, `rewards (steps,)`,
/// `return` (their sum), `success` (of the final state; None where the system defines none)
/// and `policy_seconds` (time spent in the policy).
#[pyfunction]
#[pyo3(signature = (policy, state, steps=None, seed=0, action_noise=0.0, kick=0.0))]
fn rollout<'py>(
    py: Python<'py>,
    policy: PyRef<'py, PyPolicy>,
    state: &Bound<'py, PyAny>,
    steps: Option<usize>,
    seed: u64,
    action_noise: f64,
    kick: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let sys = &*policy.sys;
    let ds = policy.policy.state_dim();
    let pts = convert::points(state, ds, "rollout: state")?;
    if !pts.single {
        return Err(PyValueError::new_err(format!(
            "rollout: state: give one state of shape ({ds},), got a batch of {} rows",
            pts.rows
        )));
    }
    let state = pts.data().into_owned();
    let steps = steps.unwrap_or(sys.eval_steps());
    if steps == 0 {
        return Err(PyValueError::new_err("rollout: steps must be >= 1, got 0"));
    }
    let p = &policy.policy;
    let perturb = Perturbation { action_noise, kick };
    let (r, interrupted) = interruptible(py, |stop| {
        let guarded = Interruptible { inner: sys, stop };
        rollout_perturbed(p, &guarded, &state, steps, &perturb, seed)
    });
    if let Some(e) = interrupted {
        return Err(e);
    }
    let tr = r.map_err(|e| match e {
        robotics::Error::InvalidParam {
            name: "state",
            reason,
        } => input_err(
            robotics::Error::InvalidParam {
                name: "state",
                reason,
            },
            "rollout: state",
            sys,
        ),
        robotics::Error::InvalidParam { name, reason } => {
            PyValueError::new_err(format!("rollout: {name}: {reason}"))
        }
        other => rob_err(other),
    })?;
    let da = p.action_dim();
    let success = sys.success(&tr.states[steps * ds..]);
    let d = PyDict::new(py);
    d.set_item("return", tr.rewards.iter().sum::<f64>())?;
    d.set_item("success", success)?;
    d.set_item("policy_seconds", tr.policy_seconds)?;
    d.set_item("states", convert::batch(py, tr.states, ds)?)?;
    d.set_item("actions", convert::batch(py, tr.actions, da)?)?;
    d.set_item("rewards", convert::values(py, tr.rewards))?;
    Ok(d)
}

/// Add the classes and functions to the `ttpi` submodule.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySystem>()?;
    m.add_class::<PyPolicy>()?;
    m.add_function(wrap_pyfunction!(systems, m)?)?;
    m.add_function(wrap_pyfunction!(train, m)?)?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(rollout, m)?)?;
    Ok(())
}
