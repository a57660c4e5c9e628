//! The [`System`] trait: a simulator with mixed continuous/discrete states and actions.
//!
//! A system names its state and action axes (a [`tensortrain::Axis`] each: continuous axes
//! give the box bounds and are re-gridded by the caller, discrete axes give the categories,
//! whose values are the floats `0.0, 1.0, ..`), and advances a batch of states by one step of
//! its explicit Euler scheme, returning the next states and the rewards of the transitions.
//!
//! Batches are row-major: `states` is `len x state_dim`, `actions` is `len x action_dim`,
//! `next` is `len x state_dim`, `rewards` has `len` entries. Implementors write
//! [`System::step_one`]; [`System::step`] runs it over a batch in parallel, and [`step_checked`]
//! adds the checks that untrusted input needs (widths, domain, non-finite results naming the
//! state and action).

use crate::error::{Error, Result};
use rand::Rng;
/// The random source of [`System::sample_start`], re-exported for implementors and wrappers
/// outside this crate.
pub use rand::RngCore;
use rayon::prelude::*;
use tensortrain::Axis;

/// Rows per rayon task in [`System::step`].
const STEP_CHUNK: usize = 256;

/// A discrete-time system `s' = f(s, a)` with a reward `r(s, a, s')` (see the module docs).
pub trait System: Send + Sync + std::fmt::Debug {
    /// The name under which the system is registered ([`system_by_name`]).
    fn name(&self) -> &'static str;
    /// Short description (units included).
    fn description(&self) -> String;
    /// State axes in state order (continuous: the bounds; discrete: the categories).
    fn state_axes(&self) -> &[Axis];
    /// Action axes in action order.
    fn action_axes(&self) -> &[Axis];
    /// State names with units, one per state axis.
    fn state_names(&self) -> Vec<String>;
    /// Action names with units, one per action axis.
    fn action_names(&self) -> Vec<String>;
    /// Time step in seconds.
    fn dt(&self) -> f64;
    /// The system's parameters that a saved policy must reproduce (`("actuators", "8")`).
    fn params(&self) -> Vec<(String, String)> {
        Vec::new()
    }
    /// One transition: writes the next state into `next` and returns the reward. `s` and `a`
    /// lie in the domain; `next` is brought back into it by the system (wrapping angles,
    /// clamping what the system documents as clamped).
    fn step_one(&self, s: &[f64], a: &[f64], next: &mut [f64]) -> f64;
    /// Whether a state at the end of an evaluation rollout counts as a success (`None`: the
    /// system defines no success).
    fn success(&self, _s: &[f64]) -> Option<bool> {
        None
    }
    /// Whether the task is done at state `s` during a rollout (path efficiency is measured up
    /// to the first such state); by default never.
    fn reached(&self, _s: &[f64]) -> bool {
        false
    }
    /// The two state axes that show the system best in a phase portrait or a value slice
    /// (for plots); by default the first two.
    fn phase_axes(&self) -> [usize; 2] {
        [0, 1]
    }
    /// The planar position of the thing being moved (for path efficiency), if defined.
    fn position(&self, _s: &[f64]) -> Option<[f64; 2]> {
        None
    }
    /// Default rollout length of evaluations, in steps.
    fn eval_steps(&self) -> usize;
    /// A random start state for evaluations (by default uniform over the state domain,
    /// uniform categories on discrete axes).
    fn sample_start(&self, rng: &mut dyn rand::RngCore, out: &mut [f64]) {
        for (x, a) in out.iter_mut().zip(self.state_axes()) {
            *x = sample_axis(a, rng);
        }
    }
    /// A batch of transitions (see the module docs), in parallel; the same numbers for any
    /// thread count.
    ///
    /// # Panics
    /// If the slice lengths do not fit (use [`step_checked`] for untrusted input).
    fn step(&self, states: &[f64], actions: &[f64], next: &mut [f64], rewards: &mut [f64]) {
        let (ds, da) = (self.state_axes().len(), self.action_axes().len());
        assert!(
            states.len() == rewards.len() * ds
                && next.len() == states.len()
                && actions.len() == rewards.len() * da,
            "step: batch shapes do not fit"
        );
        next.par_chunks_mut(STEP_CHUNK * ds)
            .zip(rewards.par_chunks_mut(STEP_CHUNK))
            .enumerate()
            .for_each(|(c, (nx, rw))| {
                let base = c * STEP_CHUNK;
                for (j, (n, r)) in nx.chunks_exact_mut(ds).zip(rw.iter_mut()).enumerate() {
                    let i = base + j;
                    *r = self.step_one(
                        &states[i * ds..(i + 1) * ds],
                        &actions[i * da..(i + 1) * da],
                        n,
                    );
                }
            });
    }
}

/// A uniform draw on one axis (a uniform category on a discrete axis).
pub fn sample_axis(a: &Axis, rng: &mut dyn rand::RngCore) -> f64 {
    match a {
        Axis::Discrete(k) => rng.random_range(0..*k) as f64,
        _ => {
            let (lo, hi) = a.bounds();
            lo + (hi - lo) * rng.random::<f64>()
        }
    }
}

/// Check that every row of `x` (row-major, `width` columns) lies on the axes: continuous
/// coordinates finite and within the bounds, discrete ones integer categories.
///
/// # Errors
/// [`Error::Shape`] for a batch whose length is not a multiple of the width;
/// [`Error::InvalidParam`] (`what`) naming the row, the column and the allowed range.
pub fn check_rows(what: &'static str, x: &[f64], axes: &[Axis], names: &[String]) -> Result<()> {
    let w = axes.len();
    if !x.len().is_multiple_of(w) {
        return Err(Error::shape(format!(
            "{what}: {} numbers are not rows of {w} ({})",
            x.len(),
            names.join(", ")
        )));
    }
    for (row, r) in x.chunks_exact(w).enumerate() {
        for (k, (&v, a)) in r.iter().zip(axes).enumerate() {
            let (lo, hi) = a.bounds();
            let ok = match a {
                Axis::Discrete(_) => v >= 0.0 && v <= hi && v.fract() == 0.0,
                _ => {
                    v.is_finite() && v >= lo - bound_slack(lo, hi) && v <= hi + bound_slack(lo, hi)
                }
            };
            if !ok {
                let allowed = if a.is_discrete() {
                    format!("one of 0..={hi}")
                } else {
                    format!("in [{lo}, {hi}]")
                };
                return Err(Error::param(
                    what,
                    format!(
                        "row {row}: {} = {} must be {allowed}",
                        names[k],
                        tensortrain::domain::fmt_value(v)
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Tolerance on continuous bounds: values written in text with 17 digits round-trip, but a
/// bound such as `pi` typed by hand (`3.14159265358979`) is a hair inside or outside; allow
/// a few ulps of the range.
fn bound_slack(lo: f64, hi: f64) -> f64 {
    8.0 * f64::EPSILON * lo.abs().max(hi.abs())
}

/// Clamp the continuous coordinates of a state into the axes' bounds (in place).
pub fn clamp_to(axes: &[Axis], x: &mut [f64]) {
    for (v, a) in x.iter_mut().zip(axes) {
        if !a.is_discrete() {
            let (lo, hi) = a.bounds();
            *v = v.clamp(lo, hi);
        }
    }
}

/// [`System::step`] for untrusted input: the widths and domains of the states and actions
/// are checked, and a non-finite next state or reward is an error naming the state and the
/// action that produced it.
///
/// # Errors
/// [`Error::Shape`] for batches of the wrong widths or of different lengths;
/// [`Error::InvalidParam`] (`states`, `actions`) for a row outside the domain;
/// [`Error::Tt`] wrapping [`tensortrain::Error::Function`] for a non-finite result.
pub fn step_checked(
    sys: &dyn System,
    states: &[f64],
    actions: &[f64],
) -> Result<(Vec<f64>, Vec<f64>)> {
    let (ds, da) = (sys.state_axes().len(), sys.action_axes().len());
    check_rows("states", states, sys.state_axes(), &sys.state_names())?;
    check_rows("actions", actions, sys.action_axes(), &sys.action_names())?;
    let len = states.len() / ds;
    if actions.len() / da != len {
        return Err(Error::shape(format!(
            "{len} states but {} actions",
            actions.len() / da
        )));
    }
    let mut next = vec![0.0; states.len()];
    let mut rewards = vec![0.0; len];
    sys.step(states, actions, &mut next, &mut rewards);
    check_finite(sys, states, actions, &next, &rewards)?;
    Ok((next, rewards))
}

/// A non-finite entry of `next` or `rewards` as an error naming the row's state and action.
///
/// # Errors
/// [`Error::Tt`] wrapping [`tensortrain::Error::Function`] for the first non-finite row.
pub fn check_finite(
    sys: &dyn System,
    states: &[f64],
    actions: &[f64],
    next: &[f64],
    rewards: &[f64],
) -> Result<()> {
    let (ds, da) = (sys.state_axes().len(), sys.action_axes().len());
    for (i, r) in rewards.iter().enumerate() {
        let n = &next[i * ds..(i + 1) * ds];
        if !r.is_finite() || n.iter().any(|v| !v.is_finite()) {
            return Err(Error::Tt(tensortrain::Error::Function(format!(
                "system '{}' returned next state {:?} and reward {r} for state {:?} and action {:?}",
                sys.name(),
                n,
                &states[i * ds..(i + 1) * ds],
                &actions[i * da..(i + 1) * da]
            ))));
        }
    }
    Ok(())
}

/// Owned copies of static names (for [`System::state_names`] and [`System::action_names`]).
pub fn names(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| (*s).to_string()).collect()
}

/// Wrap an angle into `[-pi, pi)`.
pub fn wrap_angle(x: f64) -> f64 {
    use std::f64::consts::PI;
    let y = (x + PI).rem_euclid(2.0 * PI) - PI;
    // rem_euclid can return exactly 2 pi for tiny negative inputs.
    if y >= PI {
        y - 2.0 * PI
    } else {
        y
    }
}

/// The built-in systems' names, for help texts and error messages.
pub const SYSTEM_NAMES: [&str; 8] = [
    "pendulum",
    "cartpole",
    "pushing",
    "hard-move",
    "catch-point",
    "point-mass-velocity",
    "point-mass-acceleration",
    "pivoting",
];

/// A built-in system by name. `actuators` is the actuator count of `hard-move` (ignored by
/// the others, which take `None`).
///
/// # Errors
/// [`Error::InvalidParam`] (`system`) for an unknown name, (`actuators`) for an actuator
/// count out of range or given to a system that has none.
pub fn system_by_name(name: &str, actuators: Option<usize>) -> Result<Box<dyn System>> {
    match name {
        "pendulum"
        | "cartpole"
        | "pushing"
        | "catch-point"
        | "point-mass-velocity"
        | "point-mass-acceleration"
        | "pivoting"
            if actuators.is_some() =>
        {
            Err(Error::param(
                "actuators",
                format!("only hard-move has actuators, not '{name}'"),
            ))
        }
        "pendulum" => Ok(Box::new(super::Pendulum::new())),
        "cartpole" => Ok(Box::new(super::CartPole::new())),
        "pushing" => Ok(Box::new(super::Pushing::new())),
        "catch-point" => Ok(Box::new(super::CatchPoint::new())),
        "point-mass-velocity" => Ok(Box::new(super::PointMass::new(
            super::pointmass::Control::Velocity,
        ))),
        "point-mass-acceleration" => Ok(Box::new(super::PointMass::new(
            super::pointmass::Control::Acceleration,
        ))),
        "pivoting" => Ok(Box::new(super::Pivoting::new())),
        "hard-move" => Ok(Box::new(super::HardMove::new(
            actuators.unwrap_or(super::hardmove::DEFAULT_ACTUATORS),
        )?)),
        _ => Err(Error::param(
            "system",
            format!(
                "unknown system '{name}'; the systems are {}",
                SYSTEM_NAMES.join(", ")
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_listed_name_builds_its_system_and_only_hard_move_takes_actuators() {
        for name in SYSTEM_NAMES {
            let sys = system_by_name(name, None).unwrap();
            assert_eq!(sys.name(), name);
            assert_eq!(sys.state_names().len(), sys.state_axes().len());
            assert_eq!(sys.action_names().len(), sys.action_axes().len());
            assert_eq!(system_by_name(name, Some(4)).is_ok(), name == "hard-move");
        }
        assert!(system_by_name("cart-pole", None).is_err());
    }
}
