//! Cart-pole swing-up (thesis 5.4; our constants, see below).
//!
//! A cart of mass `M` on a horizontal track carries a pole, modelled as a point mass `m` at
//! the end of a massless rod of length `l`, free to rotate about the cart. State
//! `(x, x_dot, theta, theta_dot)`: cart position in m (`[-1.5, 1.5]`, clamped), cart velocity
//! in m/s (`[-3, 3]`, clamped), pole angle in rad with `theta = 0` hanging down (wrapped into
//! `[-pi, pi)`), pole angular velocity in rad/s (`[-10, 10]`, clamped). Action: the horizontal
//! force `F` on the cart in N, `|F| <= F_max`. No friction. The standard equations (from the
//! Lagrangian of the cart and the point-mass pole; the authors' `CartPole` without its
//! friction terms):
//!
//! ```text
//! D          = M + m sin^2(theta)
//! x_ddot     = (F + m sin(theta) (l theta_dot^2 + g cos(theta))) / D
//! theta_ddot = (-F cos(theta) - m l theta_dot^2 sin(theta) cos(theta) - (M + m) g sin(theta)) / (l D)
//! ```
//!
//! Explicit Euler with the old derivatives, `dt = 0.01` s:
//! `x' = x + x_dot dt`, `x_dot' = x_dot + x_ddot dt`, `theta' = wrap(theta + theta_dot dt)`,
//! `theta_dot' = theta_dot + theta_ddot dt`, then the clamps.
//!
//! Constants (ours: the authors' notebook for this task is not public, and their model file
//! has `l = 0.1` m, whose fast pole would need finer grids): `M = 0.5` kg, `m = 0.25` kg,
//! `l = 0.5` m, `g = 9.81` m/s^2, `F_max = 3` N. At the bottom, full force swings the pole
//! with `F_max / (M l) = 12` rad/s^2 against the `g / l = 19.6` rad/s^2 of gravity, so the
//! swing-up needs a few pumps; the pole reaches the top with `|theta_dot| <= 2 sqrt(g / l)
//! = 8.9` rad/s, inside the domain.
//!
//! Reward (ours, in the pendulum's form): with `e = (| |theta| - pi | + | |theta'| - pi |) / 2`,
//! `r = -(1/1.1) ((e / 0.1)^2 + (x' / 0.2)^2) - (0.1/1.1) (F / F_max)^2`.
//!
//! Success (ours): after the rollout (10 s), `| |theta| - pi | <= 0.2` rad,
//! `|theta_dot| <= 1` rad/s and `|x| <= 0.5` m. Evaluation starts near the bottom:
//! `theta ~ U(-pi/4, pi/4)`, `theta_dot ~ U(-1, 1)`, `x ~ U(-0.25, 0.25)`,
//! `x_dot ~ U(-0.25, 0.25)`.

use super::system::{names, wrap_angle, System};
use rand::Rng;
use std::f64::consts::PI;
use tensortrain::Axis;

/// Cart mass in kg.
pub const CART_MASS: f64 = 0.5;
/// Pole (point) mass in kg.
pub const POLE_MASS: f64 = 0.25;
/// Pole length in m.
pub const POLE_LENGTH: f64 = 0.5;
/// Gravity in m/s^2.
pub const GRAVITY: f64 = 9.81;
/// Time step in s.
pub const DT: f64 = 0.01;
/// Largest force on the cart in N.
pub const FORCE_MAX: f64 = 3.0;
/// Half length of the track in m.
pub const X_MAX: f64 = 1.5;
/// Largest cart speed of the domain in m/s.
pub const X_DOT_MAX: f64 = 3.0;
/// Largest pole angular velocity of the domain in rad/s.
pub const THETA_DOT_MAX: f64 = 10.0;

/// The cart-pole swing-up (see the module docs).
#[derive(Clone, Debug)]
pub struct CartPole {
    state_axes: Vec<Axis>,
    action_axes: Vec<Axis>,
}

impl Default for CartPole {
    fn default() -> Self {
        Self::new()
    }
}

impl CartPole {
    /// The system with its default grids (21 nodes on the cart axes, 41 on the pole axes,
    /// 21 forces).
    pub fn new() -> Self {
        CartPole {
            state_axes: vec![
                Axis::Uniform {
                    lo: -X_MAX,
                    hi: X_MAX,
                    n: 21,
                },
                Axis::Uniform {
                    lo: -X_DOT_MAX,
                    hi: X_DOT_MAX,
                    n: 21,
                },
                Axis::Uniform {
                    lo: -PI,
                    hi: PI,
                    n: 41,
                },
                Axis::Uniform {
                    lo: -THETA_DOT_MAX,
                    hi: THETA_DOT_MAX,
                    n: 41,
                },
            ],
            action_axes: vec![Axis::Uniform {
                lo: -FORCE_MAX,
                hi: FORCE_MAX,
                n: 21,
            }],
        }
    }
}

/// The accelerations `(x_ddot, theta_ddot)` at a state under force `f`.
fn accelerations(th: f64, thd: f64, f: f64) -> (f64, f64) {
    let (s, c) = th.sin_cos();
    let (mc, mp, l, g) = (CART_MASS, POLE_MASS, POLE_LENGTH, GRAVITY);
    let d = mc + mp * s * s;
    let xdd = (f + mp * s * (l * thd * thd + g * c)) / d;
    let thdd = (-f * c - mp * l * thd * thd * s * c - (mc + mp) * g * s) / (l * d);
    (xdd, thdd)
}

fn dist_to_top(theta: f64) -> f64 {
    (theta.abs() - PI).abs()
}

impl System for CartPole {
    fn name(&self) -> &'static str {
        "cartpole"
    }
    fn description(&self) -> String {
        format!(
            "cart-pole swing-up: state (x m, x_dot m/s, theta rad, theta_dot rad/s), action force F N, |F| <= {FORCE_MAX}, dt {DT} s"
        )
    }
    fn state_axes(&self) -> &[Axis] {
        &self.state_axes
    }
    fn action_axes(&self) -> &[Axis] {
        &self.action_axes
    }
    fn state_names(&self) -> Vec<String> {
        names(&["x [m]", "x_dot [m/s]", "theta [rad]", "theta_dot [rad/s]"])
    }
    fn action_names(&self) -> Vec<String> {
        names(&["F [N]"])
    }
    fn dt(&self) -> f64 {
        DT
    }
    fn step_one(&self, s: &[f64], a: &[f64], next: &mut [f64]) -> f64 {
        let (x, xd, th, thd, f) = (s[0], s[1], s[2], s[3], a[0]);
        let (xdd, thdd) = accelerations(th, thd, f);
        next[0] = (x + xd * DT).clamp(-X_MAX, X_MAX);
        next[1] = (xd + xdd * DT).clamp(-X_DOT_MAX, X_DOT_MAX);
        next[2] = wrap_angle(th + thd * DT);
        next[3] = (thd + thdd * DT).clamp(-THETA_DOT_MAX, THETA_DOT_MAX);
        let e = 0.5 * (dist_to_top(th) + dist_to_top(next[2]));
        -(1.0 / 1.1) * ((e / 0.1).powi(2) + (next[0] / 0.2).powi(2))
            - (0.1 / 1.1) * (f / FORCE_MAX).powi(2)
    }
    fn success(&self, s: &[f64]) -> Option<bool> {
        Some(self.reached(s))
    }
    /// The pole's angle and rate: the cart's own axes show little of the swing-up.
    fn phase_axes(&self) -> [usize; 2] {
        [2, 3]
    }
    fn reached(&self, s: &[f64]) -> bool {
        dist_to_top(s[2]) <= 0.2 && s[3].abs() <= 1.0 && s[0].abs() <= 0.5
    }
    fn eval_steps(&self) -> usize {
        1000
    }
    fn sample_start(&self, rng: &mut dyn rand::RngCore, out: &mut [f64]) {
        out[0] = rng.random_range(-0.25..0.25);
        out[1] = rng.random_range(-0.25..0.25);
        out[2] = rng.random_range(-PI / 4.0..PI / 4.0);
        out[3] = rng.random_range(-1.0..1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_step_matches_a_hand_computation() {
        let sys = CartPole::new();
        let s = [0.1, -0.2, 0.5, 1.0];
        let f = 2.0;
        let mut next = [0.0; 4];
        let r = sys.step_one(&s, &[f], &mut next);
        // sin(0.5) = 0.479425538604203, cos(0.5) = 0.877582561890373
        // D = 0.5 + 0.25 * 0.229848847065930 = 0.557462211766483
        // x_ddot = (2 + 0.25 * 0.479425538604203 * (0.5 + 9.81 * 0.877582561890373)) / D
        //        = 5.546173215309052 (computed separately, in Python)
        // theta_ddot = (-2 * 0.877582561890373 - 0.125 * 0.420735492403948
        //               - 0.75 * 9.81 * 0.479425538604203) / (0.5 * D)
        let (sn, cs) = (0.479_425_538_604_203_f64, 0.877_582_561_890_373_f64);
        let d = 0.5 + 0.25 * sn * sn;
        let xdd = (2.0 + 0.25 * sn * (0.5 + 9.81 * cs)) / d;
        let thdd = (-2.0 * cs - 0.125 * sn * cs - 0.75 * 9.81 * sn) / (0.5 * d);
        assert!((d - 0.557_462_211_766_483).abs() < 1e-14);
        assert!((xdd - 5.546_173_215_309_052).abs() < 1e-12, "{xdd}");
        assert!((next[0] - (0.1 - 0.002)).abs() < 1e-15);
        assert!((next[1] - (-0.2 + 0.01 * xdd)).abs() < 1e-14);
        assert!((next[2] - 0.51).abs() < 1e-15);
        assert!((next[3] - (1.0 + 0.01 * thdd)).abs() < 1e-14);
        let e = PI - 0.505;
        let want = -((e / 0.1).powi(2) + (0.098_f64 / 0.2).powi(2)) / 1.1
            - 0.1 / 1.1 * (2.0_f64 / 3.0).powi(2);
        assert!((r - want).abs() < 1e-12 * want.abs());
    }

    #[test]
    fn the_upright_pole_is_an_equilibrium_and_hanging_still_is_rest() {
        let sys = CartPole::new();
        let mut next = [0.0; 4];
        sys.step_one(&[0.0, 0.0, -PI, 0.0], &[0.0], &mut next);
        assert!(next
            .iter()
            .all(|v| v.abs() < 1e-12 || (v.abs() - PI).abs() < 1e-12));
        // Pushing the cart right tips the hanging pole backwards (theta_ddot < 0).
        sys.step_one(&[0.0, 0.0, 0.0, 0.0], &[FORCE_MAX], &mut next);
        assert!(next[1] > 0.0 && next[3] < 0.0, "{next:?}");
        assert!((next[1] - DT * FORCE_MAX / CART_MASS).abs() < 1e-15);
    }

    #[test]
    fn success_needs_the_pole_up_slow_and_the_cart_near_the_centre() {
        let sys = CartPole::new();
        assert_eq!(sys.success(&[0.0, 0.0, PI - 0.1, 0.5]), Some(true));
        assert_eq!(sys.success(&[0.0, 0.0, -PI + 0.1, -0.5]), Some(true));
        assert_eq!(sys.success(&[0.6, 0.0, PI - 0.1, 0.5]), Some(false));
        assert_eq!(sys.success(&[0.0, 0.0, PI - 0.3, 0.0]), Some(false));
        assert_eq!(sys.success(&[0.0, 0.0, PI, 1.5]), Some(false));
    }
}
