//! Motion-planning costs of thesis appendix B.3 over motion primitives ([`super::motion`]).
//!
//! Variables, in this order:
//! - [`PlanTask::Reach`]: the target (`task_dims`), the final configuration `q1` (`n`), the
//!   weights (`n K`); the start `q0` is fixed;
//! - [`PlanTask::Fixed`] (single-task planning, 4.5.3): the weights only; `q0` and `q1` fixed;
//! - [`PlanTask::PickPlace`] (4.5.2): the pick target and the place target (`2 task_dims`),
//!   the pick and place configurations `q1`, `q2` (`2 n`), then the weights of the three
//!   motions `q0 -> q1`, `q1 -> q2`, `q2 -> q0` (`3 n K`): for the Panda
//!   `2 * 3 + 2 * 7 + 3 * 2 * 7 = 62` variables, as in the thesis.
//!
//! A plan is a list of motions (segments) between configurations that are either fixed or
//! decided (variables), and a list of (target, configuration) pairs the tip must reach.
//! `C = (C_p / beta_p + C_obst / beta_obst + C_orient / beta_orient + C_control /
//! beta_control) / 4` with `beta = (0.05, 0.1, 0.2, 2)` (B.3):
//! - `C_p`, `C_orient`: the IK terms ([`super::ik`]) at each reached configuration, summed
//!   over the targets (none for `Fixed`);
//! - `C_obst`: the IK obstacle term integrated over the phase of each motion,
//!   `sum_t C_obst(tau_t) / (P - 1)` over the `P` points of its trajectory, summed over the
//!   motions;
//! - `C_control`: for each motion, the excess of the joint path's length
//!   `sum |tau_{t+1} - tau_t|` over the straight line between its ends, in units of
//!   `theta_ref = |theta_max - theta_min| / 2` (half the diagonal of the joint box: the
//!   authors' Panda code measures its joint sweep `d_control` in this unit), plus the excess
//!   of the tip path's length over the straight line between its ends, in units of
//!   `l_ref`, half the chain's reach (the sum of the joint and tip offsets after the first
//!   joint; our choice: the authors' `d_ee` divides by the straight distance, which blows up
//!   on short motions, and their Panda cost gives it weight 0); summed over the motions.
//!   Both parts are dimensionless, so that `beta_control = 2` means the same for every
//!   robot, and a motion that goes straight in joint space with a straight tip path costs
//!   nothing.
//!
//! Value and gradient are analytic: the IK gradients at each point chained through the
//! primitive's exact Jacobian (both ends and the weights).

use super::fk::FkWorkspace;
use super::ik::IkProblem;
use super::motion::Primitive;
use crate::error::{Error, Result};
use tensortrain::func::{map_rows_with, BatchFn};
use tensortrain::ttgo::local::Objective;

pub use super::plan_model::{Plan, PlanModel, PlanSpec, KIND_PLAN, META_PLAN_SPEC};

/// Huber radius (m) of the position terms in the objective the local solver refines
/// ([`PlanProblem::eval_smoothed`]), as the IK's [`super::ik::REFINE_DELTA`]: a plan's
/// refinement trades the end configurations against its motions, and at 1 mm the position
/// term's curvature (`1 / (delta beta_p)` = 2e4 against about 1 for the other terms) slows the
/// quasi-Newton steps along the set of configurations that reach the target. Measured on the
/// Table 4.3 model (12 candidates for each of two pick-and-place targets, 1000 iterations):
/// mean refined cost 0.268 and 0.307 at 1 cm against 0.316 and 0.338 at 1 mm. At the refined
/// optimum the position error is where the quadratic's slope `|d| / (delta beta_p)` meets
/// the other terms' pull, well under a millimetre.
pub const PLAN_REFINE_DELTA: f64 = 1e-2;

/// Default iteration cap of a plan's refinement (see [`plan_local_params`]).
pub const PLAN_REFINE_ITERS: usize = 1000;

/// The local solver's parameters for plan refinement: [`PLAN_REFINE_ITERS`] iterations (a
/// 62-D pick-and-place plan was still improving after 500), ten evaluations per iteration.
pub fn plan_local_params() -> tensortrain::ttgo::local::LocalParams {
    tensortrain::ttgo::local::LocalParams {
        max_iters: PLAN_REFINE_ITERS,
        max_evals: 10 * PLAN_REFINE_ITERS,
        ..tensortrain::ttgo::local::LocalParams::default()
    }
}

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
    /// From `q0` reach the pick target, then the place target, then return to `q0`: decide
    /// the pick and place configurations and the three motions' weights.
    PickPlace {
        /// Start (and return) configuration.
        q0: Vec<f64>,
    },
}

impl PlanTask {
    /// The start configuration.
    pub fn start(&self) -> &[f64] {
        match self {
            PlanTask::Reach { q0 } | PlanTask::Fixed { q0, .. } | PlanTask::PickPlace { q0 } => q0,
        }
    }

    /// The name stored in model files and taken by `tt plan --task`.
    pub fn name(&self) -> &'static str {
        match self {
            PlanTask::Reach { .. } => "reach",
            PlanTask::Fixed { .. } => "fixed",
            PlanTask::PickPlace { .. } => "pick-place",
        }
    }

    /// Number of targets the tip must reach.
    pub fn targets(&self) -> usize {
        match self {
            PlanTask::Reach { .. } => 1,
            PlanTask::Fixed { .. } => 0,
            PlanTask::PickPlace { .. } => 2,
        }
    }
}

/// One end of a motion.
#[derive(Copy, Clone, Debug, PartialEq)]
enum End {
    /// The task's start `q0`.
    Start,
    /// The fixed end `q1` of [`PlanTask::Fixed`].
    Goal,
    /// Decided: `n` variables from this offset of `x`.
    Var(usize),
}

/// One motion of a plan: its ends and the offset of its `n K` weights in `x`.
#[derive(Copy, Clone, Debug, PartialEq)]
struct Segment {
    from: End,
    to: End,
    weights: usize,
}

/// Where things are in `x`: the motions, and the (target offset, configuration offset) pairs
/// the tip must reach.
#[derive(Clone, Debug, PartialEq)]
struct Layout {
    segments: Vec<Segment>,
    reached: Vec<(usize, usize)>,
    ndim: usize,
}

impl Layout {
    fn new(task: &PlanTask, k: usize, n: usize, kb: usize) -> Layout {
        let w = n * kb;
        match task {
            PlanTask::Reach { .. } => Layout {
                segments: vec![Segment {
                    from: End::Start,
                    to: End::Var(k),
                    weights: k + n,
                }],
                reached: vec![(0, k)],
                ndim: k + n + w,
            },
            PlanTask::Fixed { .. } => Layout {
                segments: vec![Segment {
                    from: End::Start,
                    to: End::Goal,
                    weights: 0,
                }],
                reached: vec![],
                ndim: w,
            },
            PlanTask::PickPlace { .. } => {
                let (q1, q2) = (2 * k, 2 * k + n);
                let w0 = 2 * k + 2 * n;
                Layout {
                    segments: vec![
                        Segment {
                            from: End::Start,
                            to: End::Var(q1),
                            weights: w0,
                        },
                        Segment {
                            from: End::Var(q1),
                            to: End::Var(q2),
                            weights: w0 + w,
                        },
                        Segment {
                            from: End::Var(q2),
                            to: End::Start,
                            weights: w0 + 2 * w,
                        },
                    ],
                    reached: vec![(0, q1), (k, q2)],
                    ndim: w0 + 3 * w,
                }
            }
        }
    }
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
    /// The IK terms at a reached configuration: position / beta_p and orientation /
    /// beta_orient.
    at_end: IkProblem,
    /// The IK obstacle term alone.
    along: IkProblem,
    /// Where the motions and the reached configurations are in `x`.
    layout: Layout,
    /// The control term's units: `theta_ref` (rad) and `l_ref` (m), see the module docs.
    control_units: [f64; 2],
    /// The robot's joint limits (lower, upper), kept so that a cost evaluation does not
    /// allocate them once per motion.
    limits: (Vec<f64>, Vec<f64>),
}

/// The parts of a plan's cost.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlanParts {
    /// The total.
    pub cost: f64,
    /// The largest `|p(q_i) - target_i|` over the targets (m); 0 for fixed ends.
    pub position_error: f64,
    /// The integrated obstacle cost, summed over the motions.
    pub obstacle: f64,
    /// Excess joint path length (in units of `theta_ref`) plus excess tip path length (in
    /// units of `l_ref`) over the straight lines, summed over the motions (module docs).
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
        check(task.start(), "the start configuration")?;
        if let PlanTask::Fixed { q1, .. } = &task {
            check(q1, "the end configuration")?;
        }
        let [bp, _, br, _] = PLAN_BETAS;
        let mut at_end = ik.clone();
        at_end.weights.w = [1.0, 0.0, 1.0];
        at_end.weights.beta = [bp, 1.0, br];
        let mut along = ik.clone();
        along.weights.w = [0.0, 1.0, 0.0];
        along.weights.beta = [1.0, 1.0, 1.0];
        let layout = Layout::new(&task, ik.task_dims(), n, primitive.basis());
        let theta_ref = 0.5
            * lo.iter()
                .zip(&hi)
                .map(|(a, b)| (b - a) * (b - a))
                .sum::<f64>()
                .sqrt();
        let reach: f64 = ik
            .robot
            .joints
            .iter()
            .skip(1)
            .map(|j| j.origin.p)
            .chain(std::iter::once(ik.robot.tip_offset.p))
            .map(norm3)
            .sum();
        if !(theta_ref > 0.0 && reach > 0.0) {
            return Err(Error::robot(format!(
                "{} has no joint range or no reach after its first joint: a motion's length \
                 has no scale",
                ik.robot.name
            )));
        }
        let control_units = [theta_ref, 0.5 * reach];
        Ok(PlanProblem {
            ik,
            primitive,
            task,
            betas: PLAN_BETAS,
            at_end,
            along,
            layout,
            control_units,
            limits: (lo, hi),
        })
    }

    /// Number of task variables (the target for reaching, both targets for pick-and-place,
    /// none for fixed ends).
    pub fn task_dims(&self) -> usize {
        self.task.targets() * self.ik.task_dims()
    }

    /// Number of variables.
    pub fn ndim(&self) -> usize {
        self.layout.ndim
    }

    /// Number of motions (one, or three for pick-and-place).
    pub fn motions(&self) -> usize {
        self.layout.segments.len()
    }

    /// The configuration at one end of a motion.
    fn end<'a>(&'a self, e: End, x: &'a [f64]) -> &'a [f64] {
        let n = self.ik.robot.dof();
        match (e, &self.task) {
            (End::Start, t) => t.start(),
            (End::Goal, PlanTask::Fixed { q1, .. }) => q1,
            (End::Goal, _) => unreachable!("only fixed-ends plans have a fixed goal"),
            (End::Var(o), _) => &x[o..o + n],
        }
    }

    /// The trajectory of `x` (row-major points x joints): the motions one after the other
    /// (each [`Primitive::points`] long, so a pick-and-place plan has three times as many
    /// points; each motion starts and ends at rest).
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
        let (lo, hi) = &self.limits;
        let nw = self.ik.robot.dof() * self.primitive.basis();
        let mut out = Vec::new();
        for s in &self.layout.segments {
            out.extend(self.primitive.trajectory(
                self.end(s.from, x),
                self.end(s.to, x),
                &x[s.weights..s.weights + nw],
                lo,
                hi,
            )?);
        }
        Ok(out)
    }

    /// Cost and parts at `x`; with `grad`, also the gradient (overwritten).
    ///
    /// # Panics
    /// If `x` (or `grad`) does not have [`PlanProblem::ndim`] entries.
    pub fn eval(&self, x: &[f64], ws: &mut FkWorkspace, grad: Option<&mut [f64]>) -> PlanParts {
        self.eval_smoothed(x, ws, grad, 0.0)
    }

    /// [`PlanProblem::eval`] with the position terms' norms Huber-smoothed at `delta` (m), as
    /// [`IkProblem::eval_smoothed`]: the local solver refines on this
    /// ([`PLAN_REFINE_DELTA`]). The exact `|p(q) - target|` is a cone along the set of
    /// configurations that reach the target; once the solver is on it, every step that trades
    /// the end configuration for a shorter or safer motion leaves the cone at first order, so
    /// the line search fails and the refinement stops where the sample's motion happened to
    /// be (measured on the Table 4.2 model: 1-2 iterations, the detours kept, refined costs
    /// 0.18-0.29 where the smoothed refinement reaches 0.010-0.016). The smoothed cost is
    /// below the exact one by at most `delta / (2 beta_p) / 4` per target.
    ///
    /// # Panics
    /// As [`PlanProblem::eval`].
    pub fn eval_smoothed(
        &self,
        x: &[f64],
        ws: &mut FkWorkspace,
        mut grad: Option<&mut [f64]>,
        delta: f64,
    ) -> PlanParts {
        assert_eq!(x.len(), self.ndim(), "plan variables");
        let n = self.ik.robot.dof();
        let k = self.ik.task_dims();
        let want_grad = grad.is_some();
        if let Some(g) = grad.as_deref_mut() {
            assert_eq!(g.len(), x.len(), "gradient length");
            g.fill(0.0);
        }
        let mut ik_x = vec![0.0; k + n];
        let mut ik_g = vec![0.0; k + n];
        // Terms at each reached configuration: position and orientation of the IK cost with
        // weights 1/beta_p and 1/beta_orient, obstacle weight 0.
        let mut cost = 0.0;
        let mut position_error = 0.0f64;
        for &(t, q) in &self.layout.reached {
            ik_x[..k].copy_from_slice(&x[t..t + k]);
            ik_x[k..].copy_from_slice(&x[q..q + n]);
            let parts =
                self.at_end
                    .eval_smoothed(&ik_x, ws, want_grad.then_some(&mut ik_g[..]), delta);
            cost += parts.cost;
            position_error = position_error.max(parts.position_error);
            if let Some(g) = grad.as_deref_mut() {
                for i in 0..k {
                    g[t + i] += ik_g[i];
                }
                for j in 0..n {
                    g[q + j] += ik_g[k + j];
                }
            }
        }
        let (mut obstacle, mut control) = (0.0, 0.0);
        for s in &self.layout.segments {
            let (o, c) = self.segment(*s, x, ws, &mut ik_x, &mut ik_g, grad.as_deref_mut());
            obstacle += o;
            control += c;
        }
        let [_, bo, _, bc] = self.betas;
        cost += obstacle / bo + control / bc;
        if let Some(g) = grad {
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

fn sub3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm3(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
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

/// The local solver's objective: the cost with the position norms smoothed at
/// [`PLAN_REFINE_DELTA`] ([`PlanProblem::eval_smoothed`]); the reported plans carry the exact cost.
impl Objective for PlanProblem {
    fn ndim(&self) -> usize {
        PlanProblem::ndim(self)
    }
    fn value(&self, x: &[f64]) -> f64 {
        super::ik::with_workspace(|ws| self.eval_smoothed(x, ws, None, PLAN_REFINE_DELTA).cost)
    }
    fn value_grad(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        super::ik::with_workspace(|ws| {
            self.eval_smoothed(x, ws, Some(grad), PLAN_REFINE_DELTA)
                .cost
        })
    }
}

mod segment;
#[cfg(test)]
mod tests;
