//! Motion-planning costs of thesis appendix B.3 over motion primitives ([`super::motion`]).
//!
//! Variables, in this order:
//! - [`PlanTask::Reach`]: the target (`task_dims`), the final configuration `q1` (`n`), the
//!   weights (`n K`); the start `q0` is fixed;
//! - [`PlanTask::Fixed`] (single-task planning, 4.5.3): the weights only; `q0` and `q1` fixed.
//!
//! `C = (C_p / beta_p + C_obst / beta_obst + C_orient / beta_orient + C_control /
//! beta_control) / 4` with `beta = (0.05, 0.1, 0.2, 2)` (B.3):
//! - `C_p`, `C_orient`: the IK terms ([`super::ik`]) at `q1` (zero for `Fixed`);
//! - `C_obst`: the IK obstacle term integrated over the phase, `sum_t C_obst(tau_t) / (P - 1)`
//!   over the `P` points of the trajectory;
//! - `C_control`: the excess of the joint path's length `sum |tau_{t+1} - tau_t|` (rad) over
//!   the straight line `|q1 - q0|`, plus the excess of the tip path's length over the
//!   straight line between its ends (m), as the authors' `d_control` and `d_ee`.
//!
//! Value and gradient are analytic: the IK gradients at each point chained through the
//! primitive's exact Jacobian.

use super::fk::FkWorkspace;
use super::ik::IkProblem;
use super::motion::Primitive;
use crate::error::{Error, Result};
use tensortrain::func::{map_rows_with, BatchFn};
use tensortrain::ttgo::local::Objective;

pub use super::plan_model::{Plan, PlanModel, PlanSpec, KIND_PLAN, META_PLAN_SPEC};

/// Scales of B.3: position, obstacle, orientation, control.
pub const PLAN_BETAS: [f64; 4] = [0.05, 0.1, 0.2, 2.0];

/// What the planner decides.
#[derive(Clone, Debug, PartialEq)]
pub enum PlanTask {
    /// Reach a target from `q0`: decide `q1` and the weights.
    Reach {
        /// Start configuration.
        q0: Vec<f64>,
    },
    /// From `q0` to `q1`: decide the weights.
    Fixed {
        /// Start configuration.
        q0: Vec<f64>,
        /// End configuration.
        q1: Vec<f64>,
    },
}

/// A planning problem: the IK problem (robot, scene, orientation, obstacle penalty and
/// margin) for the terms at points, a primitive family, the task.
#[derive(Clone, Debug)]
pub struct PlanProblem {
    /// Robot, scene, orientation; its weights' margin and penalty are used, its betas not.
    pub ik: IkProblem,
    /// The trajectory family.
    pub primitive: Primitive,
    /// What is decided.
    pub task: PlanTask,
    /// Scales of position, obstacle, orientation and control ([`PLAN_BETAS`]).
    betas: [f64; 4],
    /// The IK terms at `q1`: position / beta_p and orientation / beta_orient.
    at_end: IkProblem,
    /// The IK obstacle term alone.
    along: IkProblem,
}

/// The parts of a plan's cost.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlanParts {
    /// The total.
    pub cost: f64,
    /// `|p(q1) - target|` (m).
    pub position_error: f64,
    /// The integrated obstacle cost.
    pub obstacle: f64,
    /// Excess joint path length plus excess tip path length (over the straight lines).
    pub control: f64,
}

impl PlanProblem {
    /// A problem, checked.
    ///
    /// # Errors
    /// [`Error::Shape`] for configurations of the wrong length; [`Error::Robot`] for one
    /// outside the joint limits.
    pub fn new(ik: IkProblem, primitive: Primitive, task: PlanTask) -> Result<Self> {
        let n = ik.robot.dof();
        let (lo, hi) = ik.robot.limits();
        let check = |q: &[f64], what: &str| -> Result<()> {
            if q.len() != n {
                return Err(Error::shape(format!(
                    "{what} has {} values, the robot {n} joints",
                    q.len()
                )));
            }
            for (j, &v) in q.iter().enumerate() {
                if !(v >= lo[j] && v <= hi[j]) {
                    return Err(Error::robot(format!(
                        "{what}: joint {} = {v} is outside its limits [{}, {}]",
                        ik.robot.joints[j].name, lo[j], hi[j]
                    )));
                }
            }
            Ok(())
        };
        match &task {
            PlanTask::Reach { q0 } => check(q0, "the start configuration")?,
            PlanTask::Fixed { q0, q1 } => {
                check(q0, "the start configuration")?;
                check(q1, "the end configuration")?;
            }
        }
        let [bp, _, br, _] = PLAN_BETAS;
        let mut at_end = ik.clone();
        at_end.weights.w = [1.0, 0.0, 1.0];
        at_end.weights.beta = [bp, 1.0, br];
        let mut along = ik.clone();
        along.weights.w = [0.0, 1.0, 0.0];
        along.weights.beta = [1.0, 1.0, 1.0];
        Ok(PlanProblem {
            ik,
            primitive,
            task,
            betas: PLAN_BETAS,
            at_end,
            along,
        })
    }

    /// Number of task variables (the target for reaching, none for fixed ends).
    pub fn task_dims(&self) -> usize {
        match self.task {
            PlanTask::Reach { .. } => self.ik.task_dims(),
            PlanTask::Fixed { .. } => 0,
        }
    }

    /// Number of variables.
    pub fn ndim(&self) -> usize {
        let n = self.ik.robot.dof();
        let w = n * self.primitive.basis();
        match self.task {
            PlanTask::Reach { .. } => self.ik.task_dims() + n + w,
            PlanTask::Fixed { .. } => w,
        }
    }

    /// Split `x` into (target, q0, q1, weights).
    fn parts<'a>(&'a self, x: &'a [f64]) -> (&'a [f64], &'a [f64], &'a [f64], &'a [f64]) {
        let n = self.ik.robot.dof();
        match &self.task {
            PlanTask::Reach { q0 } => {
                let k = self.ik.task_dims();
                (&x[..k], q0, &x[k..k + n], &x[k + n..])
            }
            PlanTask::Fixed { q0, q1 } => (&[], q0, q1, x),
        }
    }

    /// The trajectory of `x` (row-major points x joints).
    ///
    /// # Errors
    /// Wrong length.
    pub fn trajectory(&self, x: &[f64]) -> Result<Vec<f64>> {
        if x.len() != self.ndim() {
            return Err(Error::shape(format!(
                "{} variables, the plan has {}",
                x.len(),
                self.ndim()
            )));
        }
        let (_, q0, q1, w) = self.parts(x);
        let (lo, hi) = self.ik.robot.limits();
        self.primitive.trajectory(q0, q1, w, &lo, &hi)
    }

    /// Cost and parts at `x`; with `grad`, also the gradient (overwritten).
    ///
    /// # Panics
    /// If `x` (or `grad`) does not have [`PlanProblem::ndim`] entries.
    pub fn eval(&self, x: &[f64], ws: &mut FkWorkspace, mut grad: Option<&mut [f64]>) -> PlanParts {
        assert_eq!(x.len(), self.ndim(), "plan variables");
        let n = self.ik.robot.dof();
        let kb = self.primitive.basis();
        let (target, q0, q1, w) = self.parts(x);
        let (lo, hi) = self.ik.robot.limits();
        let tau = self
            .primitive
            .trajectory(q0, q1, w, &lo, &hi)
            .expect("lengths checked");
        let np = self.primitive.points();
        let [_, bo, _, bc] = self.betas;
        let k = self.ik.task_dims();
        let reach = matches!(self.task, PlanTask::Reach { .. });
        // dC/dtau, points x joints.
        let mut dtau = vec![0.0; np * n];
        let want_grad = grad.is_some();
        if let Some(g) = grad.as_deref_mut() {
            g.fill(0.0);
        }
        // Terms at q1 (reaching only): position and orientation of the IK cost with weights
        // 1/beta_p and 1/beta_orient, obstacle weight 0.
        let mut cost = 0.0;
        let mut position_error = 0.0;
        let mut ik_x = vec![0.0; k + n];
        let mut ik_g = vec![0.0; k + n];
        if reach {
            let p1 = &self.at_end;
            ik_x[..k].copy_from_slice(target);
            ik_x[k..].copy_from_slice(q1);
            let parts = p1.eval(&ik_x, ws, want_grad.then_some(&mut ik_g[..]));
            cost += parts.cost;
            position_error = parts.position_error;
            if let Some(g) = grad.as_deref_mut() {
                g[..k].copy_from_slice(&ik_g[..k]);
                for j in 0..n {
                    g[k + j] += ik_g[k + j];
                }
            }
        }
        // Obstacles along the motion: the IK obstacle term alone at each point.
        let po = &self.along;
        let dt = 1.0 / (np - 1) as f64;
        let mut obstacle = 0.0;
        if !self.ik.scene.shapes.is_empty() {
            for t in 0..np {
                ik_x[k..].copy_from_slice(&tau[t * n..(t + 1) * n]);
                let parts = po.eval(&ik_x, ws, want_grad.then_some(&mut ik_g[..]));
                obstacle += parts.obstacle * dt;
                if want_grad {
                    for j in 0..n {
                        dtau[t * n + j] += ik_g[k + j] * dt / bo;
                    }
                }
            }
        }
        cost += obstacle / bo;
        // Control: joint path and tip path lengths.
        let kin = self.ik.kinematics();
        let mut control = 0.0;
        let mut tips = Vec::with_capacity(np);
        // dC/d(tip position) of each point, from the tip path's length.
        let mut gtip = vec![[0.0f64; 3]; if want_grad { np } else { 0 }];
        for t in 0..np {
            tips.push(kin.tip(&tau[t * n..(t + 1) * n]).p);
        }
        for t in 0..np - 1 {
            let dq: Vec<f64> = (0..n)
                .map(|j| tau[(t + 1) * n + j] - tau[t * n + j])
                .collect();
            let lq = dq.iter().map(|v| v * v).sum::<f64>().sqrt();
            let dp = [
                tips[t + 1][0] - tips[t][0],
                tips[t + 1][1] - tips[t][1],
                tips[t + 1][2] - tips[t][2],
            ];
            let lp = (dp[0] * dp[0] + dp[1] * dp[1] + dp[2] * dp[2]).sqrt();
            control += lq + lp;
            if want_grad {
                if lq > 0.0 {
                    for j in 0..n {
                        let g = dq[j] / lq / bc;
                        dtau[(t + 1) * n + j] += g;
                        dtau[t * n + j] -= g;
                    }
                }
                if lp > 0.0 {
                    for i in 0..3 {
                        let u = dp[i] / lp / bc;
                        gtip[t + 1][i] += u;
                        gtip[t][i] -= u;
                    }
                }
            }
        }
        // The excess over the straight lines (the authors' `d_control`, `d_ee`): a motion
        // that goes straight in joint space and whose tip goes straight costs nothing.
        let dq: Vec<f64> = (0..n).map(|j| q1[j] - q0[j]).collect();
        let sq = dq.iter().map(|v| v * v).sum::<f64>().sqrt();
        let (pa, pb) = (tips[0], tips[np - 1]);
        let dp = [pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]];
        let sp = (dp[0] * dp[0] + dp[1] * dp[1] + dp[2] * dp[2]).sqrt();
        control -= sq + sp;
        let mut straight_grad = vec![0.0; n];
        if reach && want_grad {
            if sq > 0.0 {
                for j in 0..n {
                    straight_grad[j] -= dq[j] / sq / bc;
                }
            }
            if sp > 0.0 {
                let u = dp.map(|v| -v / sp / bc);
                kin.eval(q1, ws);
                let tip = ws.tip.expect("eval sets the tip").p;
                kin.add_point_gradient(&ws.frames, n, &tip, &u, &mut straight_grad);
            }
        }
        cost += control / bc;
        // The tip path's gradient, one forward-kinematics pass per point.
        if want_grad {
            let mut gq = vec![0.0; n];
            for (t, g) in gtip.iter().enumerate() {
                if *g == [0.0; 3] {
                    continue;
                }
                gq.fill(0.0);
                kin.eval(&tau[t * n..(t + 1) * n], ws);
                let tip = ws.tip.expect("eval sets the tip").p;
                kin.add_point_gradient(&ws.frames, n, &tip, g, &mut gq);
                for j in 0..n {
                    dtau[t * n + j] += gq[j];
                }
            }
        }
        // Chain dC/dtau through the primitive to (q1, w).
        if let Some(g) = grad {
            for j in 0..n {
                let jac = self
                    .primitive
                    .joint_jacobian(q0[j], q1[j], &w[j * kb..(j + 1) * kb], lo[j], hi[j])
                    .expect("lengths checked");
                for c in 0..=kb {
                    let s: f64 = (0..np)
                        .map(|t| jac[t * (1 + kb) + c] * dtau[t * n + j])
                        .sum();
                    match (c, reach) {
                        (0, true) => g[k + j] += s + straight_grad[j],
                        (0, false) => {}
                        (c, true) => g[k + n + j * kb + c - 1] += s,
                        (c, false) => g[j * kb + c - 1] += s,
                    }
                }
            }
            g.iter_mut().for_each(|v| *v /= 4.0);
        }
        PlanParts {
            cost: cost / 4.0,
            position_error,
            obstacle,
            control,
        }
    }
}

impl BatchFn for PlanProblem {
    fn ndim(&self) -> usize {
        PlanProblem::ndim(self)
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> tensortrain::Result<()> {
        map_rows_with(self.ndim(), x, out, FkWorkspace::default, |row, ws| {
            self.eval(row, ws, None).cost
        })
    }
}

impl Objective for PlanProblem {
    fn ndim(&self) -> usize {
        PlanProblem::ndim(self)
    }
    fn value(&self, x: &[f64]) -> f64 {
        super::ik::with_workspace(|ws| self.eval(x, ws, None).cost)
    }
    fn value_grad(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        super::ik::with_workspace(|ws| self.eval(x, ws, Some(grad)).cost)
    }
}

#[cfg(test)]
mod tests {
    use super::super::{IkWeights, Orientation, Robot, Scene};
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn planar() -> IkProblem {
        let r = Robot::builtin("planar2", None).unwrap();
        let mut w = IkWeights::thesis();
        w.margin = 0.05;
        IkProblem::new(
            r,
            Scene::builtin("planar-obstacles").unwrap(),
            Orientation::Free,
            w,
        )
        .unwrap()
    }

    /// The analytic gradient against central differences, for reaching and fixed ends.
    #[test]
    fn plan_gradient_matches_central_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let q0 = vec![
            2.1 * std::f64::consts::PI / 4.0,
            -1.5 * std::f64::consts::PI / 4.0,
        ];
        for task in [
            PlanTask::Reach { q0: q0.clone() },
            PlanTask::Fixed {
                q0: q0.clone(),
                q1: vec![-1.0, 1.2],
            },
        ] {
            let p = PlanProblem::new(planar(), Primitive::new(2, 20).unwrap(), task).unwrap();
            let mut ws = FkWorkspace::default();
            let mut checked = 0;
            while checked < 10 {
                let mut x: Vec<f64> = vec![];
                if p.task_dims() > 0 {
                    x.extend([rng.random_range(-0.8..0.8), rng.random_range(-0.8..0.8)]);
                    x.extend([rng.random_range(-2.5..2.5), rng.random_range(-2.5..2.5)]);
                }
                x.extend((0..4).map(|_| rng.random_range(-1.0..1.0)));
                let mut g = vec![0.0; x.len()];
                let parts = p.eval(&x, &mut ws, Some(&mut g));
                if parts.obstacle == 0.0 {
                    continue;
                }
                checked += 1;
                let h = 1e-6;
                for i in 0..x.len() {
                    let (mut xp, mut xm) = (x.clone(), x.clone());
                    xp[i] += h;
                    xm[i] -= h;
                    let fd = (p.eval(&xp, &mut ws, None).cost - p.eval(&xm, &mut ws, None).cost)
                        / (2.0 * h);
                    assert!(
                        (fd - g[i]).abs() < 1e-5 * (1.0 + parts.cost),
                        "x{i}: fd {fd} vs {}",
                        g[i]
                    );
                }
            }
        }
    }

    /// The smallest clearance along the trajectory of `x`.
    fn min_clearance(p: &PlanProblem, x: &[f64]) -> f64 {
        let mut ws = FkWorkspace::default();
        let n = p.ik.robot.dof();
        p.trajectory(x)
            .unwrap()
            .chunks(n)
            .map(|q| p.ik.clearance(q, &mut ws))
            .fold(f64::INFINITY, f64::min)
    }

    /// Single-task planning (4.5.3) end to end on the planar arm: a TTGO model over the
    /// weights alone, queried and refined, gives a motion between the fixed ends that clears
    /// every obstacle, where the straight joint-space motion (weights 0) cuts 5.6 cm into
    /// a disc.
    #[test]
    fn fixed_end_planning_finds_a_collision_free_motion() {
        use tensortrain::domain::{Axis, Domain};
        use tensortrain::ttgo::pipeline::{BuildParams, QueryParams, Transform, TtgoModel};
        let p = PlanProblem::new(
            planar(),
            Primitive::new(2, 20).unwrap(),
            PlanTask::Fixed {
                q0: vec![1.5, 0.0],
                q1: vec![2.5, -2.0],
            },
        )
        .unwrap();
        let straight = min_clearance(&p, &[0.0; 4]);
        assert!(
            straight < -0.05,
            "the straight motion must collide: {straight}"
        );
        let (lo, hi) = p.ik.robot.limits();
        let axes: Vec<Axis> = (0..4)
            .map(|i| Axis::uniform(lo[i / 2], hi[i / 2], 30).unwrap())
            .collect();
        let dom = Domain::new(axes).unwrap();
        let params = BuildParams::default()
            .transform(Transform::ExpNegSquared { beta: Some(1.0) })
            .fine_nodes(None);
        let (m, _) = TtgoModel::build(&p, &dom, &params, "plan", None).unwrap();
        let r = m.query(&[], &p, &QueryParams::default()).unwrap();
        let best = min_clearance(&p, &r.solutions[0].x);
        assert!(best > 0.0, "the planned motion collides: clearance {best}");
    }
}
