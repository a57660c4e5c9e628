//! Catch-Point, **defined by us** after HyAR's kinematics (heading, and move or catch) with
//! the TTPI conventions (target at the origin, `dt = 0.01` s); the authors' TTPI code has no
//! Catch-Point, so this is not their system (`shared/reference/ttpi-systems.md`, 1.5).
//!
//! State `(x, y, c)`: the point's position in m in `[-1, 1]^2` (clamped) and `c` in `{0, 1}`,
//! whether the target has been caught. Action `(h, k)`: heading `h` in rad in `[-pi, pi]`
//! (continuous) and `k` in `{0: move, 1: catch}`. With speed `1` m/s:
//!
//! ```text
//! caught (c = 1):   nothing moves, c' = 1, reward 0 (absorbing)
//! move (k = 0):     p' = p + (cos h, sin h) dt, c' = 0, reward -|p|
//! catch (k = 1):    p' = p, c' = [|p| <= 0.1], reward -|p| - 1 [|p| > 0.1]
//! ```
//!
//! Success: caught at the end of the rollout (300 steps, 3 s). Path efficiency: `|p_0 - p_c|`
//! over the length of the path until the catch. Starts: uniform position, `c = 0`.

use super::system::{clamp_to, names, sample_axis, System};
use std::f64::consts::PI;
use tensortrain::Axis;

/// Time step, s.
pub const DT: f64 = 0.01;
/// Speed, m/s.
pub const SPEED: f64 = 1.0;
/// Catch radius, m.
pub const CATCH_RADIUS: f64 = 0.1;
/// Extra cost of a catch outside the radius. Large against the value's approximation error
/// near the radius, where the value jumps: with 0.1 a policy could prefer failing catches to
/// moving (seen as 13% of rollouts stuck just outside the radius).
pub const MISSED_CATCH_COST: f64 = 1.0;

/// Catch-Point (see the module docs).
#[derive(Clone, Debug)]
pub struct CatchPoint {
    state_axes: Vec<Axis>,
    action_axes: Vec<Axis>,
}

impl Default for CatchPoint {
    fn default() -> Self {
        Self::new()
    }
}

impl CatchPoint {
    /// The system with its default grids (41 nodes per position axis, 33 headings).
    pub fn new() -> Self {
        CatchPoint {
            state_axes: vec![
                Axis::Uniform {
                    lo: -1.0,
                    hi: 1.0,
                    n: 41,
                },
                Axis::Uniform {
                    lo: -1.0,
                    hi: 1.0,
                    n: 41,
                },
                Axis::Discrete(2),
            ],
            action_axes: vec![
                Axis::Uniform {
                    lo: -PI,
                    hi: PI,
                    n: 33,
                },
                Axis::Discrete(2),
            ],
        }
    }
}

impl System for CatchPoint {
    fn name(&self) -> &'static str {
        "catch-point"
    }
    fn description(&self) -> String {
        format!(
            "catch-point (ours, after HyAR): state (x, y m, caught), action (heading rad, move/catch), speed {SPEED} m/s, dt {DT} s"
        )
    }
    fn state_axes(&self) -> &[Axis] {
        &self.state_axes
    }
    fn action_axes(&self) -> &[Axis] {
        &self.action_axes
    }
    fn state_names(&self) -> Vec<String> {
        names(&["x [m]", "y [m]", "caught"])
    }
    fn action_names(&self) -> Vec<String> {
        names(&["heading [rad]", "catch"])
    }
    fn dt(&self) -> f64 {
        DT
    }
    fn step_one(&self, s: &[f64], a: &[f64], next: &mut [f64]) -> f64 {
        next.copy_from_slice(s);
        if s[2] == 1.0 {
            return 0.0;
        }
        let d = s[0].hypot(s[1]);
        if a[1] == 1.0 {
            let near = d <= CATCH_RADIUS;
            next[2] = if near { 1.0 } else { 0.0 };
            return -d - if near { 0.0 } else { MISSED_CATCH_COST };
        }
        let (sn, cs) = a[0].sin_cos();
        next[0] = s[0] + SPEED * cs * DT;
        next[1] = s[1] + SPEED * sn * DT;
        clamp_to(&self.state_axes, next);
        -d
    }
    fn success(&self, s: &[f64]) -> Option<bool> {
        Some(self.reached(s))
    }
    fn reached(&self, s: &[f64]) -> bool {
        s[2] == 1.0
    }
    fn position(&self, s: &[f64]) -> Option<[f64; 2]> {
        Some([s[0], s[1]])
    }
    fn eval_steps(&self) -> usize {
        300
    }
    fn sample_start(&self, rng: &mut dyn rand::RngCore, out: &mut [f64]) {
        out[0] = sample_axis(&self.state_axes[0], rng);
        out[1] = sample_axis(&self.state_axes[1], rng);
        out[2] = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moves_catches_and_stays_caught() {
        let c = CatchPoint::new();
        let mut n = [0.0; 3];
        let r = c.step_one(&[0.3, -0.4, 0.0], &[PI / 2.0, 0.0], &mut n);
        assert!((n[0] - 0.3).abs() < 1e-15 && (n[1] - (-0.4 + 0.01)).abs() < 1e-15 && n[2] == 0.0);
        assert!((r + 0.5).abs() < 1e-15);
        // A catch too far away costs 1 more and fails; near, it succeeds.
        let r = c.step_one(&[0.3, -0.4, 0.0], &[0.0, 1.0], &mut n);
        assert_eq!((n[2], r), (0.0, -1.5));
        let r = c.step_one(&[0.06, -0.08, 0.0], &[0.0, 1.0], &mut n);
        assert_eq!(n[2], 1.0);
        assert!((r + 0.1).abs() < 1e-15);
        let r = c.step_one(&[0.03, 0.04, 0.0], &[0.0, 1.0], &mut n);
        assert_eq!(n[2], 1.0);
        assert!((r + 0.05).abs() < 1e-15);
        let r = c.step_one(&[0.03, 0.04, 1.0], &[1.0, 0.0], &mut n);
        assert_eq!((n, r), ([0.03, 0.04, 1.0], 0.0));
    }
}
