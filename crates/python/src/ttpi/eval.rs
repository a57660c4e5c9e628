//! `evaluate` and `rollout`, on a worker thread that Ctrl-C stops.

use super::helpers::input_err;
use super::policy::PyPolicy;
use crate::convert;
use crate::cross::Pending;
use crate::rob_err;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use robotics::ttpi::{
    evaluate as evaluate_policy, rollout_stoppable, EvalParams, Perturbation, Pushing,
};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// How often a waiting call checks for Ctrl-C.
pub(super) const POLL: Duration = Duration::from_millis(50);

/// Run `f(stop)` on a worker thread with the GIL released while this thread checks for
/// Ctrl-C every [`POLL`]; a signal's exception sets `stop` (the library's stop flag, which
/// `f` passes on: [`EvalParams::stop`], [`rollout_stoppable`]) and is returned beside `f`'s
/// result.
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
pub(super) fn evaluate<'py>(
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
        stop: None,
    };
    let p = &policy.policy;
    let inner = &*sys;
    let (r, interrupted) = interruptible(py, |stop| {
        evaluate_policy(
            p,
            inner,
            &EvalParams {
                stop: Some(stop),
                ..ep
            },
        )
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
pub(super) fn rollout<'py>(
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
        rollout_stoppable(p, sys, &state, steps, &perturb, seed, stop)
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
