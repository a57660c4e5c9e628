//! Box pivoting against a wall (thesis 5.4's "Box-pivoting"; the authors' `pwall_env` in
//! `pivoting_wall.py`, constants as coded there).
//!
//! A box of half-length `l1 = 0.06` m and half-height `l2 = 0.02` m (mass 0.16 kg) rests on
//! the ground against a wall and pivots about its lower corner at the wall; a finger pushes on
//! its top face with a normal force `f1` and a tangential force `f2`, at the offset `p_y`
//! along the face. State `(theta, theta_dot, p_y, theta_des)`: the box's angle in rad, `theta`
//! in `[0, pi/2]` (0: lying, pi/2: upright), its angular velocity in `[-pi, pi]` rad/s, the
//! finger's offset in `[-0.02, 0.02]` m, and the target angle in `[0, pi/2]` (constant).
//! Action `(f1, f2, v_y)`: `f1` in `[0, 4 m g]` N, `f2` in `[-0.3 4 m g, 0.3 4 m g]` N,
//! `v_y` in `[0, 0.05]` m/s (the finger's sliding speed). Explicit Euler, `dt = 0.001` s:
//!
//! ```text
//! f2  <- clip(f2, -mu f1, mu f1)                                  (mu = 0.3)
//! tau  = 2 l1 f2 + p_y f1 - m g sqrt(l1^2 + l2^2) cos(theta + atan(l2 / l1))
//! theta_ddot = tau / I,   I = (8/3) m l1 l2   (as the authors code it)
//! (theta, theta_dot, p_y) += (theta_dot, theta_ddot, p_y_dot) dt
//! at the stops (ours): theta' <= 0 -> theta' = 0, theta_dot' = max(theta_dot', 0);
//!                      theta' >= pi/2 -> theta' = pi/2, theta_dot' = min(theta_dot', 0)
//! then theta_dot' clamped to [-pi, pi]
//! ```
//!
//! **The stops are our change.** The authors clamp the state to its bounds, which keeps the
//! angular velocity of a box that lies on the ground: gravity alone then winds `theta_dot`
//! down to `-pi` rad/s while `theta` stays at 0, and a finger must first undo that speed
//! before the box moves at all (17 ms of lying still store `-pi` rad/s). A box on the
//! ground, or upright against the stop, does not move into it: we make the contact
//! inelastic (the speed into the stop is lost), which also keeps the value function free of
//! that unphysical wind-up (with the authors' clamp, TTPI's quick test peaked at 45% once and
//! stayed at 0-20% otherwise; with the stops, 65%; measured, docs/TTPI.md).
//!
//! The authors' model slides the finger (`p_y_dot = v_y`) only when `|f2| > mu f1`, which
//! the friction clip just before it never lets happen: `p_y` stays constant and `v_y` has no
//! effect (reference quirk 4). We reproduce the model as coded, so that its states, actions
//! and rewards are the authors'; `v_y` is kept as an action axis (policies trained on it come
//! out flat along it).
//!
//! Reward (the authors', `w_goal = 100`, `w_action = 0.1`, normalized):
//! `-(w_goal ((theta - theta_des) / 0.1)^2 + w_action |(f1, f2)|) / N` at the current state
//! and the commanded forces, with `N = w_goal (pi / 2 / 0.1)^2 + w_action |(4 m g, 1.2 m g)|`,
//! the largest magnitude over the domain, so that rewards lie in `[-1, 0]` (the authors divide
//! by the largest `|r|` of their reward model).
//!
//! Evaluation (the authors' test): the box lying still (`theta = theta_dot = 0`), the finger
//! at `p_y = 0` (their other entries are uninitialized memory, in practice 0), a target
//! `theta_des ~ U(0, pi/2)`, 1000 steps (1 s). Success (ours, the authors' code defines
//! none): at the end, `|theta - theta_des| <= 0.05` rad (2.9 degrees). The angular speed is
//! not part of it: at `dt = 0.001` s a policy on the action grid holds the box by switching
//! between forces, and one step of the largest net torque changes `theta_dot` by about
//! 0.4 rad/s (while `theta` moves by 0.0004 rad), so the final speed is whatever the last
//! switch left (within `+-1.3` rad/s in our rollouts, the angle within 0.025 rad).

use super::system::{clamp_to, names, System};
use rand::Rng;
use std::f64::consts::FRAC_PI_2;
use tensortrain::Axis;

/// Half-length of the box (its long side is `2 L1`), m.
pub const L1: f64 = 0.06;
/// Half-height of the box, m.
pub const L2: f64 = 0.02;
/// Mass of the box, kg.
pub const MASS: f64 = 0.16;
/// Gravity, m/s^2.
pub const GRAVITY: f64 = 9.81;
/// Moment of inertia about the pivot as the authors code it, `(8/3) m l1 l2`, kg m^2.
pub const INERTIA: f64 = 8.0 / 3.0 * MASS * L1 * L2;
/// Finger-box friction coefficient.
pub const MU: f64 = 0.3;
/// Time step, s.
pub const DT: f64 = 0.001;
/// Largest normal force, `4 m g`, N.
pub const F1_MAX: f64 = 4.0 * MASS * GRAVITY;
/// Largest tangential force, `0.3 * 4 m g`, N.
pub const F2_MAX: f64 = 0.3 * F1_MAX;
/// Largest finger sliding speed, m/s.
pub const VY_MAX: f64 = 0.05;
/// Largest angular speed of the domain, rad/s.
pub const THETA_DOT_MAX: f64 = std::f64::consts::PI;
/// Largest finger offset, m.
pub const PY_MAX: f64 = 0.02;
/// Weight of the angle error in the reward.
pub const W_GOAL: f64 = 100.0;
/// Weight of the force magnitude in the reward.
pub const W_ACTION: f64 = 0.1;
/// Success tolerance on the final angle error, rad (ours).
pub const ANGLE_TOLERANCE: f64 = 0.05;

/// Box pivoting (see the module docs).
#[derive(Clone, Debug)]
pub struct Pivoting {
    state_axes: Vec<Axis>,
    action_axes: Vec<Axis>,
    norm: f64,
}

impl Default for Pivoting {
    fn default() -> Self {
        Self::new()
    }
}

impl Pivoting {
    /// The system with the authors' grids (50 nodes on every state and action axis).
    pub fn new() -> Self {
        let u = |lo: f64, hi: f64| Axis::Uniform { lo, hi, n: 50 };
        Pivoting {
            state_axes: vec![
                u(0.0, FRAC_PI_2),
                u(-THETA_DOT_MAX, THETA_DOT_MAX),
                u(-PY_MAX, PY_MAX),
                u(0.0, FRAC_PI_2),
            ],
            action_axes: vec![u(0.0, F1_MAX), u(-F2_MAX, F2_MAX), u(0.0, VY_MAX)],
            norm: W_GOAL * (FRAC_PI_2 / 0.1).powi(2) + W_ACTION * F1_MAX.hypot(F2_MAX),
        }
    }
}

impl System for Pivoting {
    fn name(&self) -> &'static str {
        "pivoting"
    }
    fn description(&self) -> String {
        format!(
            "box pivoting against a wall: state (theta rad, theta_dot rad/s, p_y m, theta_des rad), \
             action (f1 N in [0, {F1_MAX:.4}], f2 N in [-{F2_MAX:.4}, {F2_MAX:.4}], v_y m/s), dt {DT} s"
        )
    }
    fn state_axes(&self) -> &[Axis] {
        &self.state_axes
    }
    fn action_axes(&self) -> &[Axis] {
        &self.action_axes
    }
    fn state_names(&self) -> Vec<String> {
        names(&[
            "theta [rad]",
            "theta_dot [rad/s]",
            "p_y [m]",
            "theta_des [rad]",
        ])
    }
    fn action_names(&self) -> Vec<String> {
        names(&["f1 [N]", "f2 [N]", "v_y [m/s]"])
    }
    fn dt(&self) -> f64 {
        DT
    }
    fn step_one(&self, s: &[f64], a: &[f64], next: &mut [f64]) -> f64 {
        let (th, thd, py, des) = (s[0], s[1], s[2], s[3]);
        let (f1, f2_cmd) = (a[0], a[1]);
        let f2 = f2_cmd.clamp(-MU * f1, MU * f1);
        let tau =
            2.0 * L1 * f2 + py * f1 - MASS * GRAVITY * L1.hypot(L2) * (th + (L2 / L1).atan()).cos();
        let thdd = tau / INERTIA;
        // Sticking always (the clip above): the finger does not slide, p_y_dot = 0.
        next[0] = th + thd * DT;
        next[1] = thd + thdd * DT;
        next[2] = py;
        next[3] = des;
        // Inelastic stops at the ground and upright (see the module docs).
        if next[0] <= 0.0 {
            next[0] = 0.0;
            next[1] = next[1].max(0.0);
        } else if next[0] >= FRAC_PI_2 {
            next[0] = FRAC_PI_2;
            next[1] = next[1].min(0.0);
        }
        clamp_to(&self.state_axes, next);
        -(W_GOAL * ((th - des) / 0.1).powi(2) + W_ACTION * f1.hypot(f2_cmd)) / self.norm
    }
    fn success(&self, s: &[f64]) -> Option<bool> {
        Some(self.reached(s))
    }
    fn reached(&self, s: &[f64]) -> bool {
        (s[0] - s[3]).abs() <= ANGLE_TOLERANCE
    }
    fn eval_steps(&self) -> usize {
        1000
    }
    fn sample_start(&self, rng: &mut dyn rand::RngCore, out: &mut [f64]) {
        out[0] = 0.0;
        out[1] = 0.0;
        out[2] = 0.0;
        out[3] = rng.random_range(0.0..FRAC_PI_2);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_step_matches_a_hand_computation() {
        let p = Pivoting::new();
        let (th, thd, py, des) = (0.4, 0.5, 0.01, 1.0);
        let (f1, f2, vy) = (2.0, 0.5, 0.03);
        let mut next = [0.0; 4];
        let r = p.step_one(&[th, thd, py, des], &[f1, f2, vy], &mut next);
        // |f2| = 0.5 <= mu f1 = 0.6: no clip. sqrt(0.06^2 + 0.02^2) = 0.0632455532033676,
        // atan(1/3) = 0.3217505543966422, cos(0.7217505543966422) = 0.7506502890620966.
        let grav = 0.16 * 9.81 * 0.063_245_553_203_367_58 * 0.750_650_289_062_096_6;
        let tau = 0.12 * 0.5 + 0.01 * 2.0 - grav;
        let inertia = 8.0 / 3.0 * 0.16 * 0.06 * 0.02;
        assert!((next[0] - (0.4 + 0.5 * 0.001)).abs() < 1e-15);
        assert!((next[1] - (0.5 + tau / inertia * 0.001)).abs() < 1e-12);
        assert_eq!((next[2], next[3]), (py, des));
        let norm = 100.0 * (FRAC_PI_2 / 0.1).powi(2) + 0.1 * (6.2784f64).hypot(1.88352);
        let want = -(100.0 * (0.6f64 / 0.1).powi(2) + 0.1 * 2.0f64.hypot(0.5)) / norm;
        assert!((r - want).abs() < 1e-14, "{r} vs {want}");
        assert!((F1_MAX - 6.2784).abs() < 1e-12 && (F2_MAX - 1.88352).abs() < 1e-12);
    }

    #[test]
    fn friction_clips_the_tangential_force_and_the_finger_never_slides() {
        let p = Pivoting::new();
        let s = [0.3, 0.0, -0.01, 0.5];
        let mut clipped = [0.0; 4];
        let mut at_limit = [0.0; 4];
        // f2 = 1.5 > mu f1 = 0.3 acts as f2 = 0.3; v_y changes nothing.
        p.step_one(&s, &[1.0, 1.5, 0.05], &mut clipped);
        p.step_one(&s, &[1.0, 0.3, 0.0], &mut at_limit);
        assert_eq!(clipped, at_limit);
        assert_eq!(clipped[2], -0.01);
    }

    #[test]
    fn the_stops_are_inelastic_and_the_speed_is_clamped() {
        let p = Pivoting::new();
        let mut next = [0.0; 4];
        // Lying and pushed down by gravity alone: the ground holds it, no speed builds up.
        p.step_one(&[0.0, 0.0, 0.0, 1.0], &[0.0, 0.0, 0.0], &mut next);
        assert_eq!((next[0], next[1]), (0.0, 0.0));
        // Falling onto the ground: the speed into it is lost.
        p.step_one(&[0.001, -2.0, 0.0, 1.0], &[0.0, 0.0, 0.0], &mut next);
        assert_eq!((next[0], next[1]), (0.0, 0.0));
        // Lifted off the ground: the speed away from it is kept.
        p.step_one(&[0.0, 0.0, 0.0, 1.0], &[6.0, 1.8, 0.0], &mut next);
        assert_eq!(next[0], 0.0);
        assert!(next[1] > 0.0);
        // Upright and turning on: stopped there.
        p.step_one(
            &[FRAC_PI_2 - 0.001, 3.0, 0.0, 1.0],
            &[6.0, 1.8, 0.0],
            &mut next,
        );
        assert_eq!((next[0], next[1]), (FRAC_PI_2, 0.0));
        // Fast in mid-air: the speed is clamped to the domain.
        p.step_one(&[0.5, 3.1, 0.0, 1.0], &[6.0, 1.8, 0.0], &mut next);
        assert_eq!(next[1], THETA_DOT_MAX);
    }

    #[test]
    fn holding_the_target_needs_a_finger_torque_that_balances_gravity() {
        // At theta = theta_des with zero speed, the static balance 2 l1 f2 + p_y f1 = the
        // gravity torque keeps the box still (theta_ddot = 0): the target is a fixed point
        // that some action in the domain reaches, for every target angle.
        let p = Pivoting::new();
        for des in [0.0, 0.4, 1.0, FRAC_PI_2] {
            let grav = MASS * GRAVITY * L1.hypot(L2) * (des + (L2 / L1).atan()).cos();
            let f1 = F1_MAX / 2.0;
            let f2 = grav / (2.0 * L1);
            assert!(f2.abs() <= MU * f1, "target {des} needs f2 = {f2}");
            let mut next = [0.0; 4];
            p.step_one(&[des, 0.0, 0.0, des], &[f1, f2, 0.0], &mut next);
            assert!(next[1].abs() < 1e-12, "theta_dot {}", next[1]);
            assert!(p.reached(&next));
        }
    }
}
