//! Point mass in the plane with a disc obstacle (the authors' `PointMass`), with velocity
//! control (`point-mass-velocity`) or acceleration control (`point-mass-acceleration`).
//!
//! The target is the origin; one disc obstacle of centre `(0, -0.4)` m and radius `0.2` m
//! (plus a margin of `0.01` m in the reward). `dt = 0.01` s, explicit Euler.
//!
//! - Velocity control: state `(x, y)` in m, `[-1, 1]^2`; action the velocity `(u_x, u_y)` in
//!   m/s, `[-0.25, 0.25]^2`; `p' = p + u dt`, clamped to the domain.
//! - Acceleration control: state `(x, y, v_x, v_y)`, velocities in m/s in `[-0.25, 0.25]`;
//!   action the acceleration in m/s^2, `[-0.25, 0.25]^2`; `p' = p + v dt`, `v' = v + a dt`
//!   (the old velocity moves the point), clamped to the domain.
//!
//! Reward (the authors', at the current state): with the penetration
//! `d_obst = min(0, |p - c| / (r + 0.01) - 1)` in `(-1, 0]` and the goal distance `d_goal`
//! (`|p|` for velocity control, `|(p, v)|` for acceleration control),
//! `r = -w_goal d_goal / 0.1 - w_obst |d_obst| / 0.1 - w_action |u|`, with
//! `(w_goal, w_obst, w_action) = (1e2, 1e2, 5e2)` for velocity control and `(1e3, 1e3, 1)`
//! for acceleration control.
//!
//! Success (ours; the authors' code defines none): at the end of the rollout `|p| <= 0.05` m
//! (and `|v| <= 0.05` m/s under acceleration control). Evaluation starts are uniform over the
//! domain outside the obstacle (acceleration control: at rest). Whether a rollout went
//! through the obstacle is not part of the success; [`PointMass::in_obstacle`] tells, and
//! `docs/TTPI.md` reports it from the rollouts.

use super::system::{names, System};
use rand::Rng;
use tensortrain::Axis;

/// Time step in s.
pub const DT: f64 = 0.01;
/// Centre of the disc obstacle in m.
pub const OBSTACLE_CENTRE: [f64; 2] = [0.0, -0.4];
/// Radius of the disc obstacle in m.
pub const OBSTACLE_RADIUS: f64 = 0.2;
/// Margin added to the radius in the reward, m.
pub const OBSTACLE_MARGIN: f64 = 0.01;
/// Half side of the position domain in m.
pub const POSITION_MAX: f64 = 1.0;
/// Largest commanded velocity (velocity control) and largest velocity of the domain
/// (acceleration control), m/s.
pub const VELOCITY_MAX: f64 = 0.25;
/// Largest commanded acceleration in m/s^2.
pub const ACCELERATION_MAX: f64 = 0.25;
/// Distance to the target that counts as arrived, m (and speed in m/s under acceleration
/// control).
pub const SUCCESS_RADIUS: f64 = 0.05;

/// Which derivative the action sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    /// The action is the velocity; state `(x, y)`.
    Velocity,
    /// The action is the acceleration; state `(x, y, v_x, v_y)`.
    Acceleration,
}

/// The point mass with a disc obstacle (see the module docs).
#[derive(Clone, Debug)]
pub struct PointMass {
    control: Control,
    state_axes: Vec<Axis>,
    action_axes: Vec<Axis>,
}

impl PointMass {
    /// The system with its default grids: 41 nodes per position axis, 21 per velocity axis
    /// and 21 per action axis.
    pub fn new(control: Control) -> Self {
        let pos = Axis::Uniform {
            lo: -POSITION_MAX,
            hi: POSITION_MAX,
            n: 41,
        };
        let mut state_axes = vec![pos.clone(), pos];
        let amax = match control {
            Control::Velocity => VELOCITY_MAX,
            Control::Acceleration => {
                let vel = Axis::Uniform {
                    lo: -VELOCITY_MAX,
                    hi: VELOCITY_MAX,
                    n: 21,
                };
                state_axes.extend([vel.clone(), vel]);
                ACCELERATION_MAX
            }
        };
        let act = Axis::Uniform {
            lo: -amax,
            hi: amax,
            n: 21,
        };
        PointMass {
            control,
            state_axes,
            action_axes: vec![act.clone(), act],
        }
    }

    /// The control variant.
    pub fn control(&self) -> Control {
        self.control
    }

    /// Whether the position `(x, y)` lies inside the disc obstacle (without the margin).
    pub fn in_obstacle(p: [f64; 2]) -> bool {
        obstacle_distance(p) < OBSTACLE_RADIUS
    }
}

fn obstacle_distance(p: [f64; 2]) -> f64 {
    (p[0] - OBSTACLE_CENTRE[0]).hypot(p[1] - OBSTACLE_CENTRE[1])
}

fn weights(control: Control) -> (f64, f64, f64) {
    match control {
        Control::Velocity => (1e2, 1e2, 5e2),
        Control::Acceleration => (1e3, 1e3, 1.0),
    }
}

impl System for PointMass {
    fn name(&self) -> &'static str {
        match self.control {
            Control::Velocity => "point-mass-velocity",
            Control::Acceleration => "point-mass-acceleration",
        }
    }
    fn description(&self) -> String {
        match self.control {
            Control::Velocity => format!(
                "point mass, velocity control, disc obstacle: state (x, y) m, action velocity m/s, |u_i| <= {VELOCITY_MAX}, dt {DT} s"
            ),
            Control::Acceleration => format!(
                "point mass, acceleration control, disc obstacle: state (x, y m, v_x, v_y m/s), action acceleration m/s^2, |a_i| <= {ACCELERATION_MAX}, dt {DT} s"
            ),
        }
    }
    fn state_axes(&self) -> &[Axis] {
        &self.state_axes
    }
    fn action_axes(&self) -> &[Axis] {
        &self.action_axes
    }
    fn state_names(&self) -> Vec<String> {
        match self.control {
            Control::Velocity => names(&["x [m]", "y [m]"]),
            Control::Acceleration => names(&["x [m]", "y [m]", "v_x [m/s]", "v_y [m/s]"]),
        }
    }
    fn action_names(&self) -> Vec<String> {
        match self.control {
            Control::Velocity => names(&["u_x [m/s]", "u_y [m/s]"]),
            Control::Acceleration => names(&["a_x [m/s^2]", "a_y [m/s^2]"]),
        }
    }
    fn dt(&self) -> f64 {
        DT
    }
    fn step_one(&self, s: &[f64], a: &[f64], next: &mut [f64]) -> f64 {
        let p = [s[0], s[1]];
        let d_goal = match self.control {
            Control::Velocity => {
                for k in 0..2 {
                    next[k] = (p[k] + a[k] * DT).clamp(-POSITION_MAX, POSITION_MAX);
                }
                p[0].hypot(p[1])
            }
            Control::Acceleration => {
                for k in 0..2 {
                    next[k] = (p[k] + s[2 + k] * DT).clamp(-POSITION_MAX, POSITION_MAX);
                    next[2 + k] = (s[2 + k] + a[k] * DT).clamp(-VELOCITY_MAX, VELOCITY_MAX);
                }
                s[..4].iter().map(|v| v * v).sum::<f64>().sqrt()
            }
        };
        let d_obst = (obstacle_distance(p) / (OBSTACLE_RADIUS + OBSTACLE_MARGIN) - 1.0).min(0.0);
        let (wg, wo, wa) = weights(self.control);
        -wg * d_goal / 0.1 - wo * d_obst.abs() / 0.1 - wa * a[0].hypot(a[1])
    }
    fn success(&self, s: &[f64]) -> Option<bool> {
        Some(self.reached(s))
    }
    fn reached(&self, s: &[f64]) -> bool {
        let near = s[0].hypot(s[1]) <= SUCCESS_RADIUS;
        match self.control {
            Control::Velocity => near,
            Control::Acceleration => near && s[2].hypot(s[3]) <= SUCCESS_RADIUS,
        }
    }
    fn position(&self, s: &[f64]) -> Option<[f64; 2]> {
        Some([s[0], s[1]])
    }
    fn eval_steps(&self) -> usize {
        match self.control {
            Control::Velocity => 1000,
            Control::Acceleration => 2000,
        }
    }
    fn sample_start(&self, rng: &mut dyn rand::RngCore, out: &mut [f64]) {
        // Rejection keeps the starts outside the obstacle's reward margin; the disc covers
        // 3.5% of the square, so this ends after a few draws.
        loop {
            let p = [
                rng.random_range(-POSITION_MAX..POSITION_MAX),
                rng.random_range(-POSITION_MAX..POSITION_MAX),
            ];
            if obstacle_distance(p) > OBSTACLE_RADIUS + OBSTACLE_MARGIN {
                out[0] = p[0];
                out[1] = p[1];
                break;
            }
        }
        for v in out.iter_mut().skip(2) {
            *v = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn velocity_control_one_step_matches_a_hand_computation() {
        let sys = PointMass::new(Control::Velocity);
        let mut next = [0.0; 2];
        // p = (0.1, -0.3): 0.1 m from the obstacle's centre, inside it.
        let r = sys.step_one(&[0.1, -0.3], &[0.2, -0.1], &mut next);
        assert!((next[0] - 0.102).abs() < 1e-15 && (next[1] + 0.301).abs() < 1e-15);
        // d_goal = sqrt(0.1) = 0.316227766016838; |c - p| = sqrt(0.02) = 0.141421356237310
        // d_obst = 0.141421356237310 / 0.21 - 1 = -0.326564970298524
        // |u| = sqrt(0.05) = 0.223606797749979
        let want = -1e2 * 0.316_227_766_016_838 / 0.1
            - 1e2 * 0.326_564_970_298_524 / 0.1
            - 5e2 * 0.223_606_797_749_979;
        assert!((r - want).abs() < 1e-9, "{r} vs {want}");
        // Outside the margin the obstacle costs nothing.
        let r = sys.step_one(&[0.5, 0.5], &[0.0, 0.0], &mut next);
        assert!((r + 1e3 * 0.5_f64.hypot(0.5)).abs() < 1e-9, "{r}");
    }

    #[test]
    fn acceleration_control_moves_with_the_old_velocity() {
        let sys = PointMass::new(Control::Acceleration);
        let mut next = [0.0; 4];
        let r = sys.step_one(&[0.5, 0.5, 0.1, -0.2], &[0.25, 0.1], &mut next);
        let want_next = [0.501, 0.498, 0.1025, -0.199];
        for (a, b) in next.iter().zip(want_next) {
            assert!((a - b).abs() < 1e-15, "{next:?}");
        }
        // d_goal = |(0.5, 0.5, 0.1, -0.2)| = sqrt(0.55); no obstacle term; |a| = sqrt(0.0725)
        let want = -1e3 * 0.55_f64.sqrt() / 0.1 - 0.0725_f64.sqrt();
        assert!((r - want).abs() < 1e-9, "{r} vs {want}");
        // The velocity is clamped to the domain.
        sys.step_one(&[0.0, 0.0, 0.25, -0.25], &[0.25, -0.25], &mut next);
        assert_eq!((next[2], next[3]), (VELOCITY_MAX, -VELOCITY_MAX));
    }

    #[test]
    fn starts_avoid_the_obstacle_and_success_needs_rest_under_acceleration() {
        let sys = PointMass::new(Control::Acceleration);
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        let mut s = [0.0; 4];
        for _ in 0..1000 {
            sys.sample_start(&mut rng, &mut s);
            assert!(obstacle_distance([s[0], s[1]]) > OBSTACLE_RADIUS + OBSTACLE_MARGIN);
            assert_eq!((s[2], s[3]), (0.0, 0.0));
        }
        assert_eq!(sys.success(&[0.03, 0.0, 0.0, 0.0]), Some(true));
        assert_eq!(sys.success(&[0.03, 0.0, 0.1, 0.0]), Some(false));
        let vel = PointMass::new(Control::Velocity);
        assert_eq!(vel.success(&[0.03, 0.03]), Some(true));
        assert_eq!(vel.success(&[0.04, 0.04]), Some(false));
        assert!(PointMass::in_obstacle([0.1, -0.3]) && !PointMass::in_obstacle([0.0, 0.0]));
    }

    /// The velocity-controlled point mass with its defaults (30 iterations, crosses at
    /// 1e-5) steers 100 seeded starts to the target: 99 of them (measured; at the former
    /// 1e-3 crosses 94, the failures stuck behind the obstacle), so at least 97.
    #[test]
    fn the_velocity_controlled_point_mass_reaches_the_target_with_its_defaults() {
        use crate::ttpi::{evaluate, train, EvalParams, Policy, TtpiParams};
        let sys = PointMass::new(Control::Velocity);
        let params = TtpiParams::for_system(sys.name()).test_starts(0);
        let report = train(&sys, &params, None, None, &mut |_, _| {
            std::ops::ControlFlow::Continue(())
        })
        .unwrap();
        let policy = Policy::new(report.state.advantage.clone(), 2, params.beam).unwrap();
        let ev = evaluate(
            &policy,
            &sys,
            &EvalParams {
                starts: 100,
                steps: sys.eval_steps(),
                seed: 0,
                ..Default::default()
            },
        )
        .unwrap();
        let success = ev.success_rate.unwrap();
        assert!(success >= 0.97, "success {success}");
    }
}
