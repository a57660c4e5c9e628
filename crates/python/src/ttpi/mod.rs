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
//! least [`crate::tt::RELEASE_ROWS`] rows). Ctrl-C works through the library's own stops,
//! and the binding then raises `KeyboardInterrupt`:
//!
//! - Training takes the GIL back at each progress event of its crosses (after every batch of
//!   evaluations) and after each iteration to run `Python::check_signals`; a pending signal
//!   (or an exception of the `progress` callback) makes the progress callback of
//!   `robotics::ttpi::train_with_progress` return `Break`, which stops the cross in progress
//!   and ends the run at once with the last complete iteration, the interrupted one
//!   discarded ([`train`]). `KeyboardInterrupt` names the checkpoint (the last complete
//!   iteration) where there is one. A Ctrl-C at the start of an iteration's quick rollout
//!   test skips the test, and one during the test or at the iteration's end lets the
//!   iteration finish; either way the iteration is written first.
//! - Evaluations and rollouts run on a worker thread while the calling thread checks for
//!   signals every [`POLL`](eval::POLL); on Ctrl-C it sets the library's stop flag
//!   (`EvalParams::stop`, `rollout_stoppable`), which ends every rollout at its next step
//!   ([`eval`]).
//!
//! # Errors
//!
//! As the rest of the package (`crate::rob_err`): `ValueError` for unusable input (a wrong
//! width, NaN, a state outside the domain, an unknown system, an invalid parameter), `OSError`
//! for unreadable or corrupt files (`FileNotFoundError` for a missing one), `TypeError` for
//! unknown keywords, `RuntimeError` for a simulator that returns non-finite values.
//!
//! # Files
//!
//! [`system`] (`System`), [`policy`] (`Policy`, `load`, `systems`), [`train`] (`train` and
//! its keywords, reports and progress events), [`eval`] (`evaluate`, `rollout`, the worker
//! thread that Ctrl-C stops), [`helpers`] (error messages and checks they share).

mod eval;
mod helpers;
mod policy;
mod system;
mod train;

use policy::PyPolicy;
use pyo3::prelude::*;
use system::PySystem;

/// Add the classes and functions to the `ttpi` submodule.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySystem>()?;
    m.add_class::<PyPolicy>()?;
    m.add_function(wrap_pyfunction!(policy::systems, m)?)?;
    m.add_function(wrap_pyfunction!(train::train, m)?)?;
    m.add_function(wrap_pyfunction!(policy::load, m)?)?;
    m.add_function(wrap_pyfunction!(eval::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(eval::rollout, m)?)?;
    Ok(())
}
