//! Parameters of the ergodic controllers, validated once at construction.

use super::basis::Basis;
use crate::{Error, Result};

/// Default maximal speed (first order) or acceleration (second order).
pub const DEFAULT_U_MAX: f64 = 1.0;
/// Default time step in seconds.
pub const DEFAULT_DT: f64 = 0.01;
/// Default rank cap of the time-averaged statistics `W(t)` after rounding.
pub const DEFAULT_MAX_RANK: usize = 12;
/// Default number of steps between roundings of `W(t)` (its rank grows by one per step).
pub const DEFAULT_ROUND_PERIOD: usize = 8;
/// Default relative Frobenius tolerance of the rounding of `W(t)`.
pub const DEFAULT_ROUND_TOL: f64 = 1e-4;
/// Largest allowed rank cap plus rounding period.
pub const MAX_BUFFER_RANK: usize = 512;

/// The point-mass model the command is for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Dynamics {
    /// `x' = u`, `|u| = u_max`: the state is the position (`d` numbers), the command a velocity.
    FirstOrder,
    /// `x'' = a`: the state is position then velocity (`2 d` numbers), the command an
    /// acceleration `a = -u_max b / |b| - damping v`.
    SecondOrder {
        /// Viscous damping coefficient (`>= 0`, per second); the terminal speed is
        /// `u_max / damping`.
        damping: f64,
    },
}

/// Parameters of [`super::ErgodicController`] and [`super::NaiveController`].
#[derive(Clone, Debug, PartialEq)]
pub struct ErgodicParams {
    /// Maximal speed (first order) or acceleration (second order), `> 0`.
    pub u_max: f64,
    /// Time step `dt > 0`; a first-order step moves `u_max dt`, which must be at most half
    /// the shortest side of the box (the boundary reflection relies on it).
    pub dt: f64,
    /// Rank cap of `W(t)` after each rounding (`>= 1`).
    pub max_rank: usize,
    /// Steps between roundings of `W(t)` (`>= 1`).
    pub round_period: usize,
    /// Relative Frobenius tolerance of each rounding of `W(t)` (`0 <= tol < 1`).
    pub round_tol: f64,
    /// Relative Frobenius tolerance of the weights TT `Lambda` (`0 < tol < 1`).
    pub weights_tol: f64,
    /// The dynamics.
    pub dynamics: Dynamics,
}

impl Default for ErgodicParams {
    fn default() -> Self {
        ErgodicParams {
            u_max: DEFAULT_U_MAX,
            dt: DEFAULT_DT,
            max_rank: DEFAULT_MAX_RANK,
            round_period: DEFAULT_ROUND_PERIOD,
            round_tol: DEFAULT_ROUND_TOL,
            weights_tol: super::coeffs::DEFAULT_WEIGHTS_TOL,
            dynamics: Dynamics::FirstOrder,
        }
    }
}

impl ErgodicParams {
    /// Check every field against `basis` (see the field docs for the ranges).
    ///
    /// # Errors
    /// [`Error::InvalidParam`] naming the first bad field.
    pub fn validate(&self, basis: &Basis) -> Result<()> {
        if !(self.u_max > 0.0 && self.u_max.is_finite()) {
            return Err(Error::param(
                "u_max",
                format!("must be positive and finite, got {}", self.u_max),
            ));
        }
        if !(self.dt > 0.0 && self.dt.is_finite()) {
            return Err(Error::param(
                "dt",
                format!("must be positive and finite, got {}", self.dt),
            ));
        }
        let side = (0..basis.ndim())
            .map(|i| basis.hi()[i] - basis.lo()[i])
            .fold(f64::INFINITY, f64::min);
        if matches!(self.dynamics, Dynamics::FirstOrder) && self.u_max * self.dt > 0.5 * side {
            return Err(Error::param(
                "dt",
                format!(
                    "a step of u_max dt = {} exceeds half the shortest side {}",
                    self.u_max * self.dt,
                    side
                ),
            ));
        }
        for (name, v) in [
            ("max_rank", self.max_rank),
            ("round_period", self.round_period),
        ] {
            if v == 0 {
                return Err(Error::param(name, "must be >= 1, got 0"));
            }
        }
        if self.max_rank.saturating_add(self.round_period) > MAX_BUFFER_RANK {
            // Blame the larger of the two: the one most likely given by mistake.
            return Err(Error::param(
                if self.round_period > self.max_rank {
                    "round_period"
                } else {
                    "max_rank"
                },
                format!(
                    "need max_rank + round_period <= {MAX_BUFFER_RANK}, got {} + {}",
                    self.max_rank, self.round_period
                ),
            ));
        }
        if !(self.round_tol >= 0.0 && self.round_tol < 1.0) {
            return Err(Error::param(
                "round_tol",
                format!("must be in [0, 1), got {}", self.round_tol),
            ));
        }
        if !(self.weights_tol > 0.0 && self.weights_tol < 1.0) {
            return Err(Error::param(
                "weights_tol",
                format!("must be in (0, 1), got {}", self.weights_tol),
            ));
        }
        if let Dynamics::SecondOrder { damping } = self.dynamics {
            if !(damping >= 0.0 && damping.is_finite()) {
                return Err(Error::param(
                    "damping",
                    format!("must be finite and >= 0, got {damping}"),
                ));
            }
        }
        Ok(())
    }

    /// Length of the state vector for these dynamics in `d` dimensions.
    pub fn state_len(&self, d: usize) -> usize {
        match self.dynamics {
            Dynamics::FirstOrder => d,
            Dynamics::SecondOrder { .. } => 2 * d,
        }
    }
}

/// Check a state (position, and velocity for second order) and a command buffer.
pub(crate) fn check_state(
    basis: &Basis,
    params: &ErgodicParams,
    state: &[f64],
    command: &[f64],
) -> Result<()> {
    let d = basis.ndim();
    let len = params.state_len(d);
    if state.len() != len {
        return Err(Error::shape(format!(
            "state has {} numbers, these dynamics in {d} dimensions need {len}",
            state.len()
        )));
    }
    if command.len() != d {
        return Err(Error::shape(format!(
            "command buffer has {} numbers, need {d}",
            command.len()
        )));
    }
    basis.check_point(&state[..d])?;
    if let Some(i) = state[d..].iter().position(|v| !v.is_finite()) {
        return Err(Error::param(
            "state",
            format!("velocity {i} is {}", state[d + i]),
        ));
    }
    Ok(())
}

/// The command for the gradient `b` (see [`Dynamics`]), with the boundary rule: a component
/// whose next position would leave the box is reflected, so the state stays inside.
pub(crate) fn command_from_gradient(
    b: &[f64],
    basis: &Basis,
    params: &ErgodicParams,
    state: &[f64],
    command: &mut [f64],
) {
    let d = basis.ndim();
    let norm = b.iter().map(|v| v * v).sum::<f64>().sqrt();
    let scale = if norm > 0.0 && norm.is_finite() {
        -params.u_max / norm
    } else {
        0.0
    };
    let dt = params.dt;
    match params.dynamics {
        Dynamics::FirstOrder => {
            for i in 0..d {
                let mut u = scale * b[i];
                let next = state[i] + u * dt;
                if next < basis.lo()[i] || next > basis.hi()[i] {
                    u = -u;
                }
                command[i] = u;
            }
        }
        Dynamics::SecondOrder { damping } => {
            for i in 0..d {
                let (x, v) = (state[i], state[d + i]);
                let cap = 0.5 * (basis.hi()[i] - basis.lo()[i]) / dt;
                let mut vn = (v + (scale * b[i] - damping * v) * dt).clamp(-cap, cap);
                let next = x + vn * dt;
                if next < basis.lo()[i] || next > basis.hi()[i] {
                    vn = -vn;
                }
                command[i] = (vn - v) / dt;
            }
        }
    }
}

/// One explicit step of the dynamics (semi-implicit Euler for second order), clamped to the
/// box against rounding: what both controllers' `advance` do.
///
/// # Panics
/// If the lengths do not fit the dynamics.
pub(crate) fn integrate(basis: &Basis, params: &ErgodicParams, state: &mut [f64], command: &[f64]) {
    let d = basis.ndim();
    assert_eq!(state.len(), params.state_len(d), "state length");
    let dt = params.dt;
    match params.dynamics {
        Dynamics::FirstOrder => {
            for i in 0..d {
                state[i] += command[i] * dt;
            }
        }
        Dynamics::SecondOrder { .. } => {
            for i in 0..d {
                state[d + i] += command[i] * dt;
                state[i] += state[d + i] * dt;
            }
        }
    }
    for i in 0..d {
        state[i] = state[i].clamp(basis.lo()[i], basis.hi()[i]);
    }
}
