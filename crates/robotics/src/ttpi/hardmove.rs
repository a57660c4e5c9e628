//! Hard-Move with `m` actuators (HyAR's benchmark in the TTPI version, thesis Table 5.1).
//!
//! State `(x, y, x_dot, y_dot)`: position in m in `[-1, 1]^2`, velocity in m/s in
//! `[-0.25, 0.25]^2` (both clamped). The authors' code grids the velocity on `[0, 0.25]`
//! (`velocity_min = 0 * velocity_max`), which leaves every negative velocity outside the TT
//! domain; we take the symmetric domain. Action, interleaved: `(v_0, s_0, .., v_{m-1},
//! s_{m-1})`, `v_i` in `[-0.25, 0.25]` (continuous), `s_i` in `{0, 1}` (switch, discrete).
//! Actuator `i` pushes along the angle `2 pi i / m`. Explicit (semi-implicit) Euler,
//! `dt = 0.01` s:
//!
//! ```text
//! x_dot' = 0.99 x_dot + sum_i s_i v_i cos(2 pi i / m) dt,   x' = x + x_dot' dt
//! y_dot' = 0.99 y_dot + sum_i s_i v_i sin(2 pi i / m) dt,   y' = y + y_dot' dt
//! ```
//!
//! Reward: `(-1e3 (|(x, y)| / 0.01)^2 - 1e4 sum_i |v_i| s_i) / N` at the current state, with
//! the constant `N = 1e3 (sqrt(2) / 0.01)^2 + 1e4 m 0.25`, the largest magnitude over the
//! domain, so that rewards lie in `[-1, 0]` (the authors divide by the largest `|r|` of the
//! reward model, the same up to the model's accuracy).
//!
//! Success and path efficiency (ours): success when `|(x, y)| <= 0.05` m at the end of the
//! rollout (1000 steps, 10 s); path efficiency = `|p_0|` / the length of the path until the
//! first state within 0.05 m.

use super::system::{clamp_to, names, System};
use crate::error::{Error, Result};
use std::f64::consts::PI;
use tensortrain::Axis;

/// Default actuator count.
pub const DEFAULT_ACTUATORS: usize = 8;
/// Largest actuator count (the action has `2 m` axes).
pub const MAX_ACTUATORS: usize = 32;
/// Time step in s.
pub const DT: f64 = 0.01;
/// Velocity damping per step.
pub const DAMPING: f64 = 0.01;
/// Largest actuator command and largest velocity of the domain, m/s.
pub const V_MAX: f64 = 0.25;
/// Goal radius of success and path efficiency, m.
pub const GOAL_RADIUS: f64 = 0.05;

/// Hard-Move (see the module docs).
#[derive(Clone, Debug)]
pub struct HardMove {
    m: usize,
    dirs: Vec<(f64, f64)>,
    state_axes: Vec<Axis>,
    action_axes: Vec<Axis>,
    norm: f64,
}

impl HardMove {
    /// The system with `m` actuators and its default grids (33 nodes per state axis, 11
    /// commands per actuator).
    ///
    /// # Errors
    /// [`Error::InvalidParam`] (`actuators`) unless `1 <= m <= MAX_ACTUATORS`.
    pub fn new(m: usize) -> Result<Self> {
        if m == 0 || m > MAX_ACTUATORS {
            return Err(Error::param(
                "actuators",
                format!("must be in 1..={MAX_ACTUATORS}, got {m}"),
            ));
        }
        let n = 33;
        let mut action_axes = Vec::new();
        for _ in 0..m {
            action_axes.push(Axis::Uniform {
                lo: -V_MAX,
                hi: V_MAX,
                n: 11,
            });
            action_axes.push(Axis::Discrete(2));
        }
        Ok(HardMove {
            m,
            dirs: (0..m)
                .map(|i| {
                    let a = 2.0 * PI * i as f64 / m as f64;
                    (a.cos(), a.sin())
                })
                .collect(),
            state_axes: vec![
                Axis::Uniform {
                    lo: -1.0,
                    hi: 1.0,
                    n,
                },
                Axis::Uniform {
                    lo: -1.0,
                    hi: 1.0,
                    n,
                },
                Axis::Uniform {
                    lo: -V_MAX,
                    hi: V_MAX,
                    n,
                },
                Axis::Uniform {
                    lo: -V_MAX,
                    hi: V_MAX,
                    n,
                },
            ],
            action_axes,
            norm: 1e3 * (2.0f64.sqrt() / 0.01).powi(2) + 1e4 * m as f64 * V_MAX,
        })
    }

    /// The actuator count `m`.
    pub fn actuators(&self) -> usize {
        self.m
    }
}

impl System for HardMove {
    fn name(&self) -> &'static str {
        "hard-move"
    }
    fn description(&self) -> String {
        format!(
            "hard-move with {} actuators: state (x, y m, x_dot, y_dot m/s), action (v_i m/s, s_i on/off) per actuator, dt {DT} s",
            self.m
        )
    }
    fn state_axes(&self) -> &[Axis] {
        &self.state_axes
    }
    fn action_axes(&self) -> &[Axis] {
        &self.action_axes
    }
    fn state_names(&self) -> Vec<String> {
        names(&["x [m]", "y [m]", "x_dot [m/s]", "y_dot [m/s]"])
    }
    fn action_names(&self) -> Vec<String> {
        (0..self.m)
            .flat_map(|i| [format!("v_{i} [m/s]"), format!("s_{i} [on/off]")])
            .collect()
    }
    fn dt(&self) -> f64 {
        DT
    }
    fn params(&self) -> Vec<(String, String)> {
        vec![("actuators".into(), self.m.to_string())]
    }
    fn step_one(&self, s: &[f64], a: &[f64], next: &mut [f64]) -> f64 {
        let (mut fx, mut fy, mut effort) = (0.0, 0.0, 0.0);
        for (i, &(c, sn)) in self.dirs.iter().enumerate() {
            let (v, on) = (a[2 * i], a[2 * i + 1]);
            fx += on * v * c;
            fy += on * v * sn;
            effort += v.abs() * on;
        }
        next[2] = (1.0 - DAMPING) * s[2] + fx * DT;
        next[3] = (1.0 - DAMPING) * s[3] + fy * DT;
        next[0] = s[0] + next[2] * DT;
        next[1] = s[1] + next[3] * DT;
        clamp_to(&self.state_axes, next);
        let d = s[0].hypot(s[1]);
        (-1e3 * (d / 0.01).powi(2) - 1e4 * effort) / self.norm
    }
    fn success(&self, s: &[f64]) -> Option<bool> {
        Some(self.reached(s))
    }
    fn reached(&self, s: &[f64]) -> bool {
        s[0].hypot(s[1]) <= GOAL_RADIUS
    }
    fn position(&self, s: &[f64]) -> Option<[f64; 2]> {
        Some([s[0], s[1]])
    }
    fn eval_steps(&self) -> usize {
        1000
    }
    fn sample_start(&self, rng: &mut dyn rand::RngCore, out: &mut [f64]) {
        // The authors' protocol: a random position, zero velocity.
        for (x, a) in out[..2].iter_mut().zip(&self.state_axes) {
            *x = super::system::sample_axis(a, rng);
        }
        out[2] = 0.0;
        out[3] = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_step_matches_a_hand_computation() {
        let h = HardMove::new(4).unwrap();
        // Actuators at 0, 90, 180, 270 degrees; 0 and 1 on, 2 off, 3 on.
        let a = [0.2, 1.0, -0.1, 1.0, 0.25, 0.0, 0.05, 1.0];
        let s = [0.3, -0.4, 0.1, -0.2];
        let mut n = [0.0; 4];
        let r = h.step_one(&s, &a, &mut n);
        let fx = 0.2; // cos 0 * 0.2 (+ ~0 from the others)
        let fy = -0.1 - 0.05; // sin 90 * -0.1 + sin 270 * 0.05
        let xd = 0.99 * 0.1 + fx * 0.01;
        let yd = 0.99 * -0.2 + fy * 0.01;
        assert!(
            (n[2] - xd).abs() < 1e-15 && (n[3] - yd).abs() < 1e-15,
            "{n:?}"
        );
        assert!((n[0] - (0.3 + xd * 0.01)).abs() < 1e-15);
        assert!((n[1] - (-0.4 + yd * 0.01)).abs() < 1e-15);
        let norm = 1e3 * 2.0 / 1e-4 + 1e4 * 4.0 * 0.25;
        let want = (-1e3 * 0.25 / 1e-4 - 1e4 * (0.2 + 0.1 + 0.05)) / norm;
        assert!((r - want).abs() < 1e-14, "{r} {want}");
    }

    #[test]
    fn actuator_counts_are_checked() {
        assert!(HardMove::new(0).is_err());
        assert!(HardMove::new(MAX_ACTUATORS + 1).is_err());
        assert_eq!(HardMove::new(3).unwrap().action_axes().len(), 6);
    }
}
