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
//!
//! # Added mass (a robustness test, ours)
//!
//! [`Pushing::with_added_mass`] puts a point mass `rho m` (a fraction `rho` of the slider's
//! mass) at `o` in the slider frame, for evaluating a policy trained on the nominal slider
//! (the thesis tested its pushing policy on the robot with added mass). In the quasi-static
//! model the mass itself does not enter (friction scales with it); what changes is the
//! pressure distribution: its centre moves to `delta = rho o / (1 + rho)`, and the
//! limit-surface constant becomes `c' = (E|r - delta| + rho |o - delta|) / (1 + rho)`
//! (`E` over the uniform square; `c' = c` for `rho = 0`). The motion-cone equations above are
//! then written about `delta`: `x0`, `y`, `p_x`, `p_y` are taken relative to it (in the face
//! frame), they give the velocity of the point `delta` and `theta_dot`, and the centre's
//! velocity adds `theta_dot z x (centre - delta)`. Success and reward stay on the slider's
//! geometric centre. A push through `delta` translates the slider without turning it
//! (tested).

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
    /// Centre of pressure in the slider frame (m); 0 for the nominal slider.
    cop: [f64; 2],
}

/// `int_0^x int_0^y sqrt(u^2 + v^2) dv du` for `x, y >= 0`.
fn corner_integral(x: f64, y: f64) -> f64 {
    let r = x.hypot(y);
    let mut g = x * y * r / 3.0;
    if x > 0.0 && y > 0.0 {
        g += (x.powi(3) * (y / x).asinh() + y.powi(3) * (x / y).asinh()) / 6.0;
    }
    g
}

/// Mean distance from `d` of a point uniform on the square `[-h, h]^2` (`|d_i| <= h`).
fn mean_distance_square(h: f64, d: [f64; 2]) -> f64 {
    let mut sum = 0.0;
    for x in [h - d[0], h + d[0]] {
        for y in [h - d[1], h + d[1]] {
            sum += corner_integral(x, y);
        }
    }
    sum / (4.0 * h * h)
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
            cop: [0.0, 0.0],
        }
    }

    /// The slider with an added point mass, `ratio` times its own, at `offset` (m, slider
    /// frame, inside the slider); see the module docs. `ratio = 0` is the nominal slider.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParam`] (`added_mass`, `mass_offset`) for a negative or
    /// non-finite ratio, or an offset outside the slider.
    pub fn with_added_mass(ratio: f64, offset: [f64; 2]) -> crate::Result<Self> {
        if !(ratio.is_finite() && ratio >= 0.0) {
            return Err(crate::Error::param(
                "added_mass",
                format!("must be finite and >= 0, got {ratio}"),
            ));
        }
        if !offset
            .iter()
            .all(|v| v.is_finite() && v.abs() <= SLIDER_HALF)
        {
            return Err(crate::Error::param(
                "mass_offset",
                format!(
                    "must lie on the slider, each coordinate in [-{SLIDER_HALF}, {SLIDER_HALF}] m, got ({}, {})",
                    offset[0], offset[1]
                ),
            ));
        }
        let mut p = Pushing::new();
        if ratio > 0.0 {
            let delta = offset.map(|v| ratio * v / (1.0 + ratio));
            let point = (offset[0] - delta[0]).hypot(offset[1] - delta[1]);
            let c = (mean_distance_square(SLIDER_HALF, delta) + ratio * point) / (1.0 + ratio);
            p.c2 = c * c;
            p.cop = delta;
        }
        Ok(p)
    }

    /// The centre of pressure in the slider frame (m) and the limit-surface constant `c`
    /// about it (m).
    pub fn support(&self) -> ([f64; 2], f64) {
        (self.cop, self.c2.sqrt())
    }

    /// The velocities `(x_dot, y_dot, theta_dot, p_x_dot, p_y_dot)` of state `s` under
    /// action `a` (see the module docs).
    pub fn velocities(&self, s: &[f64], a: &[f64]) -> [f64; 5] {
        let (face, vn, vt) = (a[0], a[1], a[2]);
        if (s[3] - X0).abs() > CONTACT_TOL {
            return [0.0, 0.0, 0.0, vn, vt];
        }
        // The centre of pressure in the frame of the pushed face (0 for the nominal slider),
        // and the contact relative to it.
        let d = if self.cop == [0.0, 0.0] {
            [0.0, 0.0]
        } else {
            let (sf, cf) = (face * PI / 2.0).sin_cos();
            [
                cf * self.cop[0] + sf * self.cop[1],
                -sf * self.cop[0] + cf * self.cop[1],
            ]
        };
        let (px, py) = (s[3] - d[0], s[4] - d[1]);
        let (c2, y, x0) = (self.c2, py, X0 - d[0]);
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
        let mut b = [q[0] * pu[0] + q[1] * pu[1], q[2] * pu[0] + q[3] * pu[1]];
        if d != [0.0, 0.0] {
            // The centre's velocity: theta_dot z x (centre - delta), centre - delta = -d.
            b[0] += thd * d[1];
            b[1] -= thd * d[0];
        }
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

    #[test]
    fn the_mean_distance_of_the_square_matches_quadrature_and_the_limit_surface_constant() {
        // About the centre: the closed form c = r (sqrt 2 + asinh 1) / 3.
        let c0 = mean_distance_square(SLIDER_HALF, [0.0, 0.0]);
        assert!((c0 - limit_surface_c()).abs() < 1e-15, "{c0}");
        // Off the centre: a 2000 x 2000 midpoint rule (error O(h^2) ~ 1e-9 here).
        for d in [[0.02, -0.035], [-0.059, 0.0], [0.0, 0.06]] {
            let m = 2000;
            let h = 2.0 * SLIDER_HALF / m as f64;
            let mut sum = 0.0;
            for i in 0..m {
                for j in 0..m {
                    let x = -SLIDER_HALF + (i as f64 + 0.5) * h;
                    let y = -SLIDER_HALF + (j as f64 + 0.5) * h;
                    sum += (x - d[0]).hypot(y - d[1]);
                }
            }
            let q = sum / (m * m) as f64;
            let exact = mean_distance_square(SLIDER_HALF, d);
            assert!((q - exact).abs() < 1e-8, "{d:?}: {q} {exact}");
        }
    }

    #[test]
    fn added_mass_moves_the_centre_of_pressure() {
        // No added mass: the nominal slider, bit for bit.
        let nominal = Pushing::new();
        let same = Pushing::with_added_mass(0.0, [0.03, -0.02]).unwrap();
        let heavy = Pushing::with_added_mass(1.0, [0.0, 0.04]).unwrap();
        let (cop, c) = heavy.support();
        assert_eq!(cop, [0.0, 0.02]);
        let want_c = (mean_distance_square(SLIDER_HALF, [0.0, 0.02]) + 0.02) / 2.0;
        assert!((c - want_c).abs() < 1e-15);
        let states = [
            [0.1, -0.2, 0.3, X0, 0.01, 1.0],
            [-0.3, 0.05, -2.0, X0 + 0.002, -0.03, 0.0],
        ];
        for s in &states {
            for a in [
                [1.0, 0.05, 0.0],
                [2.0, 0.03, 0.09],
                [0.0, 0.08, -0.1],
                [3.0, 0.0, 0.05],
            ] {
                assert_eq!(nominal.velocities(s, &a), same.velocities(s, &a));
            }
        }
        // Pushing face 0 straight through the centre of pressure (p_y = 0.02, v_t = 0,
        // sticking): the slider translates along the push without turning. Through the
        // geometric centre it turns counterclockwise (the push passes below the centre of
        // pressure; the light side, away from the mass, advances).
        let through_cop = heavy.velocities(&[0.0, 0.0, 0.0, X0, 0.02, 0.0], &[0.0, 0.05, 0.0]);
        assert!(through_cop[2].abs() < 1e-15, "{through_cop:?}");
        assert!(
            through_cop[1].abs() < 1e-15 && through_cop[0] > 0.0,
            "{through_cop:?}"
        );
        let through_centre = heavy.velocities(&[0.0, 0.0, 0.0, X0, 0.0, 0.0], &[0.0, 0.05, 0.0]);
        assert!(through_centre[2] > 1e-3, "{through_centre:?}");
        assert!(nominal.velocities(&[0.0, 0.0, 0.0, X0, 0.0, 0.0], &[0.0, 0.05, 0.0])[2] == 0.0);
        // The same mass seen from face 1 (rotated 90 degrees): its centre of pressure is at
        // (0.02, 0) in that face's frame (x along the face normal, into the slider).
        let f1 = heavy.velocities(&[0.0, 0.0, 0.0, X0, 0.0, 1.0], &[1.0, 0.05, 0.0]);
        assert!(
            f1[2].abs() < 1e-15,
            "pushing face 1 through its centre line: {f1:?}"
        );
        // Bad input.
        assert!(Pushing::with_added_mass(-0.1, [0.0, 0.0]).is_err());
        assert!(Pushing::with_added_mass(f64::NAN, [0.0, 0.0]).is_err());
        let e = Pushing::with_added_mass(0.5, [0.0, 0.07])
            .unwrap_err()
            .to_string();
        assert!(e.contains("mass_offset"), "{e}");
    }
}
