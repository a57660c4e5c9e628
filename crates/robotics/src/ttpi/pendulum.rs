//! Pendulum swing-up (thesis 5.4; the authors' `SinglePendulum`).
//!
//! State `(theta, theta_dot)`: angle in rad, `theta = 0` hanging down, wrapped into
//! `[-pi, pi)`; angular velocity in rad/s in `[-4 pi, 4 pi]` (clamped). Action `u`: torque per
//! unit inertia in rad/s^2, `|u| <= 0.25 m g l`. Explicit Euler with `dt = 0.01` s:
//!
//! ```text
//! theta_ddot = u - m g l sin(theta) - b theta_dot,   m = l = 1, g = 9.81, b = 0.01
//! theta'     = wrap(theta + theta_dot dt),   theta_dot' = theta_dot + theta_ddot dt
//! ```
//!
//! Reward (the authors'): with `e = (| |theta| - pi | + | |theta'| - pi |) / 2`,
//! `r = -(1/1.1) (e / 0.1)^2 - (0.1/1.1) (|u| / u_max)^2`.
//!
//! Success (ours): after the rollout (10 s), `| |theta| - pi | <= 0.1` rad and
//! `|theta_dot| <= 0.5` rad/s. Evaluation starts near the bottom: `theta ~ U(-pi/4, pi/4)`,
//! `theta_dot ~ U(-1, 1)`.

use super::system::{names, wrap_angle, System};
use rand::Rng;
use std::f64::consts::PI;
use tensortrain::Axis;

/// Mass in kg.
pub const MASS: f64 = 1.0;
/// Length in m.
pub const LENGTH: f64 = 1.0;
/// Gravity in m/s^2.
pub const GRAVITY: f64 = 9.81;
/// Viscous friction in 1/s.
pub const FRICTION: f64 = 0.01;
/// Time step in s.
pub const DT: f64 = 0.01;
/// Largest torque per unit inertia, `0.25 m g l`.
pub const U_MAX: f64 = 0.25 * MASS * GRAVITY * LENGTH;
/// Largest angular velocity of the domain, rad/s.
pub const THETA_DOT_MAX: f64 = 4.0 * PI;

/// The pendulum swing-up (see the module docs).
#[derive(Clone, Debug)]
pub struct Pendulum {
    state_axes: Vec<Axis>,
    action_axes: Vec<Axis>,
}

#[cfg(test)]
impl Pendulum {
    /// A shared instance (for test systems that borrow its axes).
    pub(crate) fn new_static() -> &'static Pendulum {
        static P: std::sync::OnceLock<Pendulum> = std::sync::OnceLock::new();
        P.get_or_init(Pendulum::new)
    }
}

impl Default for Pendulum {
    fn default() -> Self {
        Self::new()
    }
}

impl Pendulum {
    /// The system with its default grids (65 nodes per state axis, 41 torques).
    pub fn new() -> Self {
        Pendulum {
            state_axes: vec![
                Axis::Uniform {
                    lo: -PI,
                    hi: PI,
                    n: 65,
                },
                Axis::Uniform {
                    lo: -THETA_DOT_MAX,
                    hi: THETA_DOT_MAX,
                    n: 65,
                },
            ],
            action_axes: vec![Axis::Uniform {
                lo: -U_MAX,
                hi: U_MAX,
                n: 41,
            }],
        }
    }
}

fn dist_to_top(theta: f64) -> f64 {
    (theta.abs() - PI).abs()
}

impl System for Pendulum {
    fn name(&self) -> &'static str {
        "pendulum"
    }
    fn description(&self) -> String {
        format!(
            "pendulum swing-up: state (theta rad, theta_dot rad/s), action torque u, |u| <= {U_MAX}, dt {DT} s"
        )
    }
    fn state_axes(&self) -> &[Axis] {
        &self.state_axes
    }
    fn action_axes(&self) -> &[Axis] {
        &self.action_axes
    }
    fn state_names(&self) -> Vec<String> {
        names(&["theta [rad]", "theta_dot [rad/s]"])
    }
    fn action_names(&self) -> Vec<String> {
        names(&["u [rad/s^2]"])
    }
    fn dt(&self) -> f64 {
        DT
    }
    fn step_one(&self, s: &[f64], a: &[f64], next: &mut [f64]) -> f64 {
        let (th, thd, u) = (s[0], s[1], a[0]);
        let thdd = u - MASS * GRAVITY * LENGTH * th.sin() - FRICTION * thd;
        next[0] = wrap_angle(th + thd * DT);
        next[1] = (thd + thdd * DT).clamp(-THETA_DOT_MAX, THETA_DOT_MAX);
        let e = 0.5 * (dist_to_top(th) + dist_to_top(next[0]));
        -(1.0 / 1.1) * (e / 0.1).powi(2) - (0.1 / 1.1) * (u.abs() / U_MAX).powi(2)
    }
    fn success(&self, s: &[f64]) -> Option<bool> {
        Some(self.reached(s))
    }
    fn reached(&self, s: &[f64]) -> bool {
        dist_to_top(s[0]) <= 0.1 && s[1].abs() <= 0.5
    }
    fn eval_steps(&self) -> usize {
        1000
    }
    fn sample_start(&self, rng: &mut dyn rand::RngCore, out: &mut [f64]) {
        out[0] = rng.random_range(-PI / 4.0..PI / 4.0);
        out[1] = rng.random_range(-1.0..1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_step_matches_a_hand_computation() {
        let p = Pendulum::new();
        let (th, thd, u) = (0.5_f64, -1.0_f64, 2.0_f64);
        let mut next = [0.0; 2];
        let r = p.step_one(&[th, thd], &[u], &mut next);
        // theta_ddot = 2 - 9.81 sin(0.5) + 0.01 = 2.01 - 9.81 * 0.479425538604203
        let thdd = 2.01 - 9.81 * 0.479_425_538_604_203;
        assert!((next[0] - (0.5 - 0.01)).abs() < 1e-15);
        assert!((next[1] - (-1.0 + 0.01 * thdd)).abs() < 1e-15);
        // e = ((pi - 0.5) + (pi - 0.49)) / 2
        let e = PI - 0.495;
        let want = -(e / 0.1).powi(2) / 1.1 - 0.1 / 1.1 * (2.0 / U_MAX).powi(2);
        assert!((r - want).abs() < 1e-12 * want.abs());
    }

    #[test]
    fn the_angle_wraps_past_the_top() {
        let p = Pendulum::new();
        let mut next = [0.0; 2];
        p.step_one(&[PI - 0.001, 1.0], &[0.0], &mut next);
        assert!((next[0] - (-PI + 0.009)).abs() < 1e-12, "{}", next[0]);
    }
}
