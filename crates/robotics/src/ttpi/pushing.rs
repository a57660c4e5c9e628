//! Planar pushing with face switching (thesis 5.4.1; Hogan and Rodriguez's quasi-static
//! pusher-slider with an ellipsoidal limit surface and motion cones, explicit mode
//! selection, plus a face index).
//!
//! A square slider of side 0.12 m (half side `r = 0.06`) is pushed by a point pusher of
//! radius 0.005 m, friction `mu = 0.3` between them, limit-surface constant
//! `c = r (sqrt 2 + asinh 1) / 3`.
//!
//! State `(s_x, s_y, s_theta, p_x, p_y, f)`: the slider pose in the world (m, m, rad;
//! `s_x, s_y` in `[-0.5, 0.5]`, clamped; `s_theta` wrapped into `[-pi, pi)`); the pusher in the
//! frame of face `f` (m; contact at `p_x0 = -0.065`; `p_x` in `[-0.1, -0.065]`, `p_y` in
//! `[-0.06, 0.06]`, clamped); `f` in `{0, 1, 2, 3}`, face `f` being face 0 rotated by
//! `f pi / 2` about the slider centre. Action `(f', v_n, v_t)`: the face to push next and the
//! pusher velocity in m/s in that face's frame, `v_n` in `[0, 0.1]`, `v_t` in `[-0.1, 0.1]`.
//!
//! Dynamics, with `x0 = -0.065`, `y = p_y`, `u = (v_n, v_t)`, `dt = 0.025` s:
//!
//! ```text
//! gamma_t = (mu c^2 - x0 y + mu x0^2) / (c^2 + y^2 - mu x0 y)
//! gamma_b = (-mu c^2 - x0 y - mu x0^2) / (c^2 + y^2 + mu x0 y)
//! Q = [[c^2 + p_x^2, p_x p_y], [p_x p_y, c^2 + p_y^2]] / (c^2 + p_x^2 + p_y^2)
//! touching (|p_x - x0| <= 0.005):
//!   sticking (gamma_b v_n <= v_t <= gamma_t v_n): P = I,
//!       theta_dot = (-y v_n + x0 v_t) / (c^2 + x0^2 + y^2),  p_dot = 0
//!   sliding up (v_t > gamma_t v_n): P = [[1, 0], [gamma_t, 0]],
//!       theta_dot = (-y + gamma_t x0) v_n / (c^2 + x0^2 + y^2),  p_y_dot = v_t - gamma_t v_n
//!   sliding down (v_t < gamma_b v_n): the same with gamma_b
//!   [x_dot, y_dot] = R(s_theta) R(f' pi / 2) Q P u
//! not touching: the slider stays, p_dot = u
//! s and p advance by dt, f = f' (the pusher coordinates are kept when the face changes)
//! ```
//!
//! Reward `-cost`, `cost = 0.5 e_p + 0.5 e_theta + [f' != f]` with
//! `e_p = (|s_xy| + |s_xy'|) / 2 / 0.005` and `e_theta = (|s_theta| + |s_theta'|) / 2 / (0.01 pi)`.
//!
//! Success: `|s_x| <= 0.03` m, `|s_y| <= 0.03` m and `|s_theta| <= 15` degrees after the
//! rollout (2000 steps, 50 s). Evaluation starts are uniform over the whole state domain
//! (uniform faces).
//!
//! Note: since `v_n >= 0`, `p_x` never decreases; a pusher that touches stays in touch.

use super::system::{clamp_to, names, wrap_angle, System};
use std::f64::consts::PI;
use tensortrain::Axis;

/// Half side of the slider, m.
pub const SLIDER_HALF: f64 = 0.06;
/// Pusher radius, m.
pub const PUSHER_RADIUS: f64 = 0.005;
/// Contact coordinate in the face frame, m.
pub const X0: f64 = -(SLIDER_HALF + PUSHER_RADIUS);
/// Contact tolerance, m.
pub const CONTACT_TOL: f64 = 0.005;
/// Pusher-slider friction.
pub const MU: f64 = 0.3;
/// Time step, s.
pub const DT: f64 = 0.025;
/// Largest pusher speed per component, m/s.
pub const V_MAX: f64 = 0.1;

/// The limit-surface constant `c = r (sqrt 2 + asinh 1) / 3`, m.
pub fn limit_surface_c() -> f64 {
    SLIDER_HALF * (2.0f64.sqrt() + 1.0f64.asinh()) / 3.0
}

/// Planar pushing (see the module docs).
#[derive(Clone, Debug)]
pub struct Pushing {
    state_axes: Vec<Axis>,
    action_axes: Vec<Axis>,
    c2: f64,
}

impl Default for Pushing {
    fn default() -> Self {
        Self::new()
    }
}

impl Pushing {
    /// The system with its default grids (41 nodes on the slider axes, 11 on the pusher
    /// axes, 21 per pusher velocity).
    pub fn new() -> Self {
        Pushing {
            state_axes: vec![
                Axis::Uniform {
                    lo: -0.5,
                    hi: 0.5,
                    n: 41,
                },
                Axis::Uniform {
                    lo: -0.5,
                    hi: 0.5,
                    n: 41,
                },
                Axis::Uniform {
                    lo: -PI,
                    hi: PI,
                    n: 41,
                },
                Axis::Uniform {
                    lo: -0.1,
                    hi: X0,
                    n: 11,
                },
                Axis::Uniform {
                    lo: -SLIDER_HALF,
                    hi: SLIDER_HALF,
                    n: 11,
                },
                Axis::Discrete(4),
            ],
            action_axes: vec![
                Axis::Discrete(4),
                Axis::Uniform {
                    lo: 0.0,
                    hi: V_MAX,
                    n: 21,
                },
                Axis::Uniform {
                    lo: -V_MAX,
                    hi: V_MAX,
                    n: 21,
                },
            ],
            c2: limit_surface_c().powi(2),
        }
    }

    /// The velocities `(x_dot, y_dot, theta_dot, p_x_dot, p_y_dot)` of state `s` under
    /// action `a` (see the module docs).
    pub fn velocities(&self, s: &[f64], a: &[f64]) -> [f64; 5] {
        let (px, py) = (s[3], s[4]);
        let (face, vn, vt) = (a[0], a[1], a[2]);
        if (px - X0).abs() > CONTACT_TOL {
            return [0.0, 0.0, 0.0, vn, vt];
        }
        let (c2, y, x0) = (self.c2, py, X0);
        let gt = (MU * c2 - x0 * y + MU * x0 * x0) / (c2 + y * y - MU * x0 * y);
        let gb = (-MU * c2 - x0 * y - MU * x0 * x0) / (c2 + y * y + MU * x0 * y);
        let den = c2 + x0 * x0 + y * y;
        // P u, theta_dot and p_y_dot by mode.
        let (pu, thd, pyd) = if vt > gt * vn {
            ([vn, gt * vn], (-y + gt * x0) * vn / den, vt - gt * vn)
        } else if vt < gb * vn {
            ([vn, gb * vn], (-y + gb * x0) * vn / den, vt - gb * vn)
        } else {
            ([vn, vt], (-y * vn + x0 * vt) / den, 0.0)
        };
        let qd = c2 + px * px + py * py;
        let q = [
            (c2 + px * px) / qd,
            px * py / qd,
            px * py / qd,
            (c2 + py * py) / qd,
        ];
        let b = [q[0] * pu[0] + q[1] * pu[1], q[2] * pu[0] + q[3] * pu[1]];
        let ang = s[2] + face * PI / 2.0;
        let (sn, cs) = ang.sin_cos();
        [cs * b[0] - sn * b[1], sn * b[0] + cs * b[1], thd, 0.0, pyd]
    }
}

impl System for Pushing {
    fn name(&self) -> &'static str {
        "pushing"
    }
    fn description(&self) -> String {
        format!(
            "planar pushing with face switching: state (s_x, s_y m, s_theta rad, p_x, p_y m, face), action (face, v_n, v_t m/s), dt {DT} s"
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
            "s_x [m]",
            "s_y [m]",
            "s_theta [rad]",
            "p_x [m]",
            "p_y [m]",
            "face",
        ])
    }
    fn action_names(&self) -> Vec<String> {
        names(&["face", "v_n [m/s]", "v_t [m/s]"])
    }
    fn dt(&self) -> f64 {
        DT
    }
    fn step_one(&self, s: &[f64], a: &[f64], next: &mut [f64]) -> f64 {
        let v = self.velocities(s, a);
        for k in 0..5 {
            next[k] = s[k] + v[k] * DT;
        }
        next[2] = wrap_angle(next[2]);
        next[5] = a[0];
        clamp_to(&self.state_axes, next);
        let e_p = 0.5 * (s[0].hypot(s[1]) + next[0].hypot(next[1])) / 0.005;
        let e_t = 0.5 * (s[2].abs() + next[2].abs()) / (0.01 * PI);
        let switch = if a[0] != s[5] { 1.0 } else { 0.0 };
        -(0.5 * e_p + 0.5 * e_t + switch)
    }
    fn success(&self, s: &[f64]) -> Option<bool> {
        Some(self.reached(s))
    }
    fn reached(&self, s: &[f64]) -> bool {
        s[0].abs() <= 0.03 && s[1].abs() <= 0.03 && s[2].abs() <= 15f64.to_radians()
    }
    fn position(&self, s: &[f64]) -> Option<[f64; 2]> {
        Some([s[0], s[1]])
    }
    fn eval_steps(&self) -> usize {
        2000
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_limit_surface_constant_is_the_references() {
        assert!((limit_surface_c() - 0.045_911_7).abs() < 1e-7);
    }

    #[test]
    fn a_sticking_push_matches_a_hand_computation() {
        let p = Pushing::new();
        // Face 1 (rotated 90 degrees), slider at (0.1, -0.2), theta 0.3, pusher touching at
        // p_y = 0.01, pushing straight (v_t = 0 is inside the motion cone: sticking).
        let s = [0.1, -0.2, 0.3, X0, 0.01, 1.0];
        let a = [1.0, 0.05, 0.0];
        let c2 = limit_surface_c().powi(2);
        let (px, py) = (X0, 0.01);
        let qd = c2 + px * px + py * py;
        let b = [0.05 * (c2 + px * px) / qd, 0.05 * px * py / qd];
        let (sn, cs) = (0.3f64 + PI / 2.0).sin_cos();
        let xd = cs * b[0] - sn * b[1];
        let yd = sn * b[0] + cs * b[1];
        let thd = (-py * 0.05) / (c2 + X0 * X0 + py * py);
        let mut n = [0.0; 6];
        let r = p.step_one(&s, &a, &mut n);
        let want = [0.1 + xd * DT, -0.2 + yd * DT, 0.3 + thd * DT, X0, 0.01, 1.0];
        for k in 0..6 {
            assert!((n[k] - want[k]).abs() < 1e-15, "{k}: {n:?} {want:?}");
        }
        let e_p = 0.5 * (0.1f64.hypot(-0.2) + want[0].hypot(want[1])) / 0.005;
        let e_t = 0.5 * (0.3 + want[2]) / (0.01 * PI);
        assert!((r + 0.5 * e_p + 0.5 * e_t).abs() < 1e-12, "{r}");
    }

    #[test]
    fn sliding_and_separated_modes_and_the_switch_cost() {
        let p = Pushing::new();
        let c2 = limit_surface_c().powi(2);
        // Sliding up: v_t far above gamma_t v_n.
        let y = 0.0;
        let gt = (MU * c2 - X0 * y + MU * X0 * X0) / (c2 + y * y - MU * X0 * y);
        let s = [0.0, 0.0, 0.0, X0, y, 0.0];
        let v = p.velocities(&s, &[0.0, 0.02, 0.1]);
        assert!(0.1 > gt * 0.02);
        assert!((v[4] - (0.1 - gt * 0.02)).abs() < 1e-15);
        assert!((v[2] - gt * X0 * 0.02 / (c2 + X0 * X0)).abs() < 1e-15);
        // Q P u with P = [[1, 0], [gt, 0]] at p_y = 0: Q diagonal.
        let qd = c2 + X0 * X0;
        assert!((v[0] - 0.02 * (c2 + X0 * X0) / qd).abs() < 1e-15);
        assert!((v[1] - gt * 0.02 * c2 / qd).abs() < 1e-15);
        // Separated: the pusher moves, the slider does not.
        let s = [0.0, 0.0, 0.0, -0.09, 0.02, 2.0];
        let mut n = [0.0; 6];
        let r = p.step_one(&s, &[3.0, 0.04, -0.02], &mut n);
        assert_eq!(&n[..3], &[0.0, 0.0, 0.0]);
        assert!((n[3] - (-0.09 + 0.04 * DT)).abs() < 1e-15);
        assert!((n[4] - (0.02 - 0.02 * DT)).abs() < 1e-15);
        assert_eq!(n[5], 3.0);
        assert_eq!(r, -1.0, "only the face switch costs at the origin");
    }
}
