//! The TTGO pipeline of an IK problem (thesis 4.5.1): offline, a TT model of
//! `P = exp(-C^2)` over the task box (target positions) and the joint ranges; online, for a
//! target, candidates from the model conditioned on it, re-scored with the true cost and
//! refined by the bounded solver with the target frozen.
//!
//! The model file is self-contained: its metadata (`ik.spec`) holds the robot (a built-in
//! name, or the URDF text of a robot loaded from a file), the tip, the scene (as JSON), the
//! orientation constraint, the weights and the task box, so `tt ik query` needs only it.
//!
//! Test cases for the evaluation (Table 4.1's protocol): see [`test_targets`] (in
//! `ik_eval.rs`, re-exported here).

use super::fk::FkWorkspace;
use super::geometry::{Scene, SceneJson};
use super::ik::{IkParts, IkProblem, IkWeights, Orientation, Penalty};
pub use super::ik_eval::{fmt_box, multistart, reachable_fraction, test_targets, TARGET_CLEARANCE};
use super::model::Robot;
pub(super) use super::tagging::{check_kind, read_spec, tag_model};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use tensortrain::cross::Observer;
use tensortrain::domain::{Axis, Domain};
use tensortrain::ttgo::pipeline::{
    BuildParams, BuildReport, QueryParams, QueryReport, Transform, TtgoModel,
};

/// Metadata key of the problem's description.
pub const META_SPEC: &str = "ik.spec";
/// The model kind recorded in [`META_KIND`].
pub const KIND_IK: &str = "ik";
/// Metadata key of the model's kind.
pub const META_KIND: &str = "robot.kind";

/// Everything that defines an IK problem, as stored in a model file.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct IkSpec {
    /// A built-in robot's name, or the path the URDF was read from.
    pub robot: String,
    /// The URDF text of a robot read from a file (`None` for built-ins).
    pub urdf: Option<String>,
    /// Joint limits given by the user, by joint name.
    pub joint_limits: Vec<(String, f64, f64)>,
    /// Tip link (`None`: the robot's default).
    pub tip: Option<String>,
    /// Scene name (a built-in name or the file's path) and its shapes.
    pub scene_name: String,
    /// The scene's shapes.
    pub scene: SceneJson,
    /// Desired orientation `[w, x, y, z]` (`None`: free).
    pub orientation: Option<[f64; 4]>,
    /// The world axis about which the orientation is free.
    pub free_axis: Option<[f64; 3]>,
    /// Weights of (position, obstacle, orientation).
    pub w: [f64; 3],
    /// Scales of (position, obstacle, orientation).
    pub beta: [f64; 3],
    /// Obstacle margin (m).
    pub margin: f64,
    /// `"chomp"` or `"relative"`.
    pub penalty: String,
    /// The task box: `(lo, hi)` per target coordinate.
    pub task_box: Vec<(f64, f64)>,
}

impl IkSpec {
    /// The problem this spec describes.
    ///
    /// # Errors
    /// The robot's, scene's and problem's errors.
    pub fn problem(&self) -> Result<IkProblem> {
        let limits: HashMap<String, (f64, f64)> = self
            .joint_limits
            .iter()
            .map(|(n, lo, hi)| (n.clone(), (*lo, *hi)))
            .collect();
        let robot = match &self.urdf {
            Some(text) => {
                let mut r = Robot::from_urdf_str(text, &self.robot, self.tip.as_deref(), &limits)?;
                r.source = self.robot.clone();
                r
            }
            None => Robot::builtin(&self.robot, self.tip.as_deref())?,
        };
        let shapes = self
            .scene
            .shapes
            .iter()
            .enumerate()
            .map(|(i, s)| {
                super::geometry::Shape::from_json(
                    s,
                    &format!("scene {}, shape {i}", self.scene_name),
                )
            })
            .collect::<Result<Vec<_>>>()?;
        let scene = Scene {
            name: self.scene_name.clone(),
            shapes,
        };
        let orientation = match self.orientation {
            None => Orientation::Free,
            Some(q) => Orientation::from_quaternion(q, self.free_axis),
        };
        let penalty = match self.penalty.as_str() {
            "chomp" => Penalty::Chomp,
            "relative" => Penalty::Relative,
            p => {
                return Err(Error::robot(format!(
                    "unknown obstacle penalty `{p}` (chomp or relative)"
                )))
            }
        };
        let weights = IkWeights {
            w: self.w,
            beta: self.beta,
            margin: self.margin,
            penalty,
        };
        let p = IkProblem::new(robot, scene, orientation, weights)?;
        // An empty box: no targets (planning between fixed configurations).
        if !self.task_box.is_empty() && self.task_box.len() != p.task_dims() {
            return Err(Error::robot(format!(
                "the task box has {} ranges but targets of {} have {} coordinates ({})",
                self.task_box.len(),
                p.robot.name,
                p.task_dims(),
                if p.task_dims() == 2 {
                    "X0:X1,Y0:Y1"
                } else {
                    "X0:X1,Y0:Y1,Z0:Z1"
                }
            )));
        }
        for &(lo, hi) in &self.task_box {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(Error::robot(format!(
                    "task box range {lo}:{hi} is empty or inverted; give LO:HI with LO < HI"
                )));
            }
        }
        Ok(p)
    }

    /// A spec from a problem's parts (`urdf` the file text for robots read from files).
    pub fn new(
        problem: &IkProblem,
        urdf: Option<String>,
        joint_limits: Vec<(String, f64, f64)>,
        tip: Option<String>,
        task_box: Vec<(f64, f64)>,
    ) -> IkSpec {
        let (orientation, free_axis) = match &problem.orientation {
            Orientation::Free => (None, None),
            Orientation::Fixed(r) => (Some(super::transform::quaternion_of(r)), None),
            Orientation::FreeAxis(r, a) => (Some(super::transform::quaternion_of(r)), Some(*a)),
        };
        IkSpec {
            robot: problem.robot.source.clone(),
            urdf,
            joint_limits,
            tip,
            scene_name: problem.scene.name.clone(),
            scene: problem.scene.to_json(),
            orientation,
            free_axis,
            w: problem.weights.w,
            beta: problem.weights.beta,
            margin: problem.weights.margin,
            penalty: match problem.weights.penalty {
                Penalty::Chomp => "chomp".into(),
                Penalty::Relative => "relative".into(),
            },
            task_box,
        }
    }
}

/// The local solver's parameters for IK refinement: up to 500 iterations (the position
/// term's scale `1/beta_p = 20` against the orientation's `sin^2(theta/2)/beta_o` makes the
/// problem ill-conditioned near a solution, and the default 100 iterations can leave 0.1 rad
/// of orientation error).
pub fn ik_local_params() -> tensortrain::ttgo::local::LocalParams {
    tensortrain::ttgo::local::LocalParams {
        max_iters: 500,
        max_evals: 5000,
        ..tensortrain::ttgo::local::LocalParams::default()
    }
}

/// Relative tolerance of the rounding of the hierarchical product.
pub const HIER_ROUND_TOL: f64 = 1e-3;
/// Rank cap of the joints-only part of the hierarchical build (the product's ranks are the
/// parts' ranks multiplied, so this part must stay small).
pub const HIER_REST_RANK: usize = 16;

/// The obstacle and orientation terms of an IK problem as a function of the joints alone
/// (its position weight is zero, so the target does not matter).
struct JointsOnly {
    problem: IkProblem,
}

impl tensortrain::func::BatchFn for JointsOnly {
    fn ndim(&self) -> usize {
        self.problem.robot.dof()
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> tensortrain::Result<()> {
        let k = self.problem.task_dims();
        let n = self.problem.robot.dof();
        tensortrain::func::map_rows_with(
            n,
            x,
            out,
            || (FkWorkspace::default(), vec![0.0; k + n]),
            |row, (ws, full)| {
                full[k..].copy_from_slice(row);
                self.problem.eval(full, ws, None).cost
            },
        )
    }
}

fn ra_max(r: &[usize]) -> usize {
    r.iter().max().copied().unwrap_or(1)
}

/// A ratio as a percentage.
fn pct(r: f64) -> String {
    if r.is_finite() {
        format!("{:.1}%", 100.0 * r)
    } else {
        "-".into()
    }
}

/// Grid of the offline model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkGrid {
    /// Nodes per task axis.
    pub task_nodes: usize,
    /// Nodes per joint axis.
    pub joint_nodes: usize,
}

impl Default for IkGrid {
    fn default() -> Self {
        IkGrid {
            task_nodes: 40,
            joint_nodes: 50,
        }
    }
}

/// A solution of an IK query, with the parts of its cost.
#[derive(Clone, Debug, PartialEq)]
pub struct IkSolution {
    /// Joint values.
    pub q: Vec<f64>,
    /// Cost parts at `q`.
    pub parts: IkParts,
    /// The candidate before refinement.
    pub initial_q: Vec<f64>,
    /// Its exact cost.
    pub initial_cost: f64,
}

/// What [`IkModel::query`] returns.
#[derive(Clone, Debug)]
pub struct IkQuery {
    /// Distinct solutions, sorted by cost.
    pub solutions: Vec<IkSolution>,
    /// The TTGO query report (timings, candidate count).
    pub report: QueryReport,
    /// Whether the target lay outside the task box (only with `extrapolate`): the model was
    /// conditioned on the nearest point of the box, the refinement used the true target.
    pub extrapolated: bool,
}

/// A TTGO model of an IK problem.
#[derive(Clone, Debug)]
pub struct IkModel {
    /// The problem's description (stored in the model file).
    pub spec: IkSpec,
    /// The problem.
    pub problem: IkProblem,
    /// The TTGO model over (target, q).
    pub model: TtgoModel,
}

impl IkModel {
    /// The coarse domain: the task box and the joint ranges, uniform grids.
    ///
    /// # Errors
    /// Grid sizes below 2.
    pub fn domain(problem: &IkProblem, task_box: &[(f64, f64)], grid: IkGrid) -> Result<Domain> {
        if grid.task_nodes < 2 || grid.joint_nodes < 2 {
            return Err(Error::param(
                "grid",
                format!(
                    "task and joint axes need at least 2 nodes each, got {} and {}",
                    grid.task_nodes, grid.joint_nodes
                ),
            ));
        }
        let mut axes = Vec::new();
        for &(lo, hi) in task_box {
            axes.push(Axis::uniform(lo, hi, grid.task_nodes)?);
        }
        for j in &problem.robot.joints {
            axes.push(Axis::uniform(j.lower, j.upper, grid.joint_nodes)?);
        }
        Ok(Domain::new(axes)?)
    }

    /// The offline phase, after a check that the task box is reachable at all: cross of
    /// `exp(-beta C^2)` on the grid ([`TtgoModel::build`]; the thesis's `beta = 1` unless
    /// `params.transform` sets another). With `hierarchical` (thesis 4.5.1, where the cost
    /// splits), two crosses instead: `P_goal = exp(-beta C_goal^2)` of the position term over
    /// (target, q) and `P_rest = exp(-beta C_rest^2)` of the obstacle and orientation terms
    /// over q alone, multiplied (Hadamard product, the second part constant along the
    /// target axes) and rounded to [`HIER_ROUND_TOL`] and the cross's rank cap. The product
    /// is `exp(-beta (C_goal^2 + C_rest^2))`, not `exp(-beta C^2)`: the same good
    /// configurations, which the query then re-scores with the true cost.
    ///
    /// With `seeds > 0` (one cross only), the cross also starts from the solutions of
    /// numerical IK at `seeds` random task-grid nodes ([`super::seeds`]), which are added
    /// to its pivots and validation points.
    ///
    /// # Errors
    /// The spec's errors; an unreachable task box (no configuration of `reach_samples`
    /// random ones has its tip in the box); the build's errors.
    pub fn build(
        spec: IkSpec,
        grid: IkGrid,
        mut params: BuildParams,
        hierarchical: bool,
        seeds: usize,
        observer: Option<&mut dyn Observer>,
    ) -> Result<(IkModel, BuildReport)> {
        let problem = spec.problem()?;
        let reach = reachable_fraction(&problem, &spec.task_box, 4096, 1);
        if reach == 0.0 {
            return Err(Error::robot(format!(
                "the task box {} is out of reach of {}: none of 4096 random joint \
                 configurations puts the tip `{}` inside it (check the box's units, metres, \
                 and the robot's base at the origin)",
                fmt_box(&spec.task_box),
                problem.robot.name,
                problem.robot.tip
            )));
        }
        let coarse = IkModel::domain(&problem, &spec.task_box, grid)?;
        let k = problem.task_dims();
        params.task_dims = k;
        if matches!(params.transform, Transform::ExpNegSquared { beta: None }) {
            params.transform = Transform::ExpNegSquared { beta: Some(1.0) };
        }
        let label = format!("ik:{}", problem.robot.name);
        let [wp, wo, wr] = problem.weights.w;
        let split = hierarchical
            && wp > 0.0
            && (wo > 0.0 && !problem.scene.shapes.is_empty()
                || wr > 0.0 && problem.orientation != Orientation::Free);
        let (model, report) = if !split {
            let seed_note = if seeds > 0 {
                Some(super::seeds::seed_ik_cross(
                    &problem,
                    &coarse,
                    seeds,
                    &mut params.cross,
                )?)
            } else {
                None
            };
            let (m, mut r) = TtgoModel::build(&problem, &coarse, &params, &label, observer)?;
            r.notes.extend(seed_note);
            (m, r)
        } else {
            // Goal part over (target, q); the rest over q only; P = P_goal P_rest.
            let part = |w: [f64; 3]| -> Result<IkProblem> {
                let mut weights = problem.weights.clone();
                weights.w = w;
                IkProblem::new(
                    problem.robot.clone(),
                    problem.scene.clone(),
                    problem.orientation.clone(),
                    weights,
                )
            };
            let goal = part([wp, 0.0, 0.0])?;
            let rest = JointsOnly {
                problem: part([0.0, wo, wr])?,
            };
            let mut pg = params.clone();
            pg.fine_nodes = None;
            let (ma, ra) = TtgoModel::build(&goal, &coarse, &pg, &label, None)?;
            let joints = Domain::new(coarse.axes()[k..].to_vec())?;
            let mut pr = pg.clone();
            pr.task_dims = 0;
            pr.cross.max_rank = pr.cross.max_rank.min(HIER_REST_RANK);
            let (mb, rb) = TtgoModel::build(&rest, &joints, &pr, &label, observer)?;
            // Each part rounded first (cross leaves some slack), then the product, whose
            // ranks are the products of the parts' (checked against the memory limit before
            // it is formed: the largest core, and about three times it while rounding).
            let a = ma.tt().round(HIER_ROUND_TOL, params.cross.max_rank)?;
            let b = mb.tt().round(HIER_ROUND_TOL, HIER_REST_RANK)?;
            let embedded = tensortrain::ttgo::hier::embed(
                &b,
                &(k..coarse.ndim()).collect::<Vec<_>>(),
                &coarse.modes(),
            )?;
            let (ra_, rb_) = (a.ranks(), embedded.ranks());
            let largest = (0..coarse.ndim())
                .map(|j| {
                    tensortrain::memory::bytes(&[
                        ra_[j] * rb_[j],
                        coarse.modes()[j],
                        ra_[j + 1] * rb_[j + 1],
                        8,
                    ])
                })
                .max()
                .unwrap_or(0);
            let total: usize = (0..coarse.ndim())
                .map(|j| ra_[j] * rb_[j] * coarse.modes()[j] * ra_[j + 1] * rb_[j + 1] * 8)
                .sum();
            tensortrain::memory::check(
                "max_rank",
                total.saturating_add(largest.saturating_mul(3)),
            )?;
            let product = a.hadamard(&embedded)?;
            let tt = product.round(HIER_ROUND_TOL, params.cross.max_rank)?;
            let mut report = ra;
            report.cross_evals += rb.cross_evals;
            report.seed_evals += rb.seed_evals;
            report.seconds += rb.seconds;
            report.notes.push(format!(
                "hierarchical: goal part over target and joints (ranks up to {}, {} error \
                 where dense), obstacle and orientation part over the joints (ranks up to {}, \
                 {} error), product rounded to ranks up to {}",
                ra_max(&report.cross.ranks),
                pct(report.model_error),
                ra_max(&rb.cross.ranks),
                pct(rb.model_error),
                ra_max(tt.ranks())
            ));
            report.cross.ranks = tt.ranks().to_vec();
            let f = tensortrain::TtFunction::new(tt, coarse.clone())?
                .with_meta(tensortrain::ttgo::pipeline::META_LABEL, label.clone())?
                .with_meta(
                    tensortrain::ttgo::pipeline::META_TRANSFORM,
                    "exp(-C_goal^2) exp(-C_rest^2)",
                )?;
            (TtgoModel::new(f, k)?, report)
        };
        let model = tag_model(model, KIND_IK, META_SPEC, &spec, problem.task_dims())?;
        Ok((
            IkModel {
                spec,
                problem,
                model,
            },
            report,
        ))
    }

    /// Save to a model file.
    ///
    /// # Errors
    /// I/O errors.
    pub fn save(&self, path: impl AsRef<std::path::Path>) -> Result<()> {
        Ok(self.model.save(path)?)
    }

    /// Load a model file written by [`IkModel::save`].
    ///
    /// # Errors
    /// The file's errors; [`Error::Robot`] for a model of another kind (not an IK model).
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<IkModel> {
        let path = path.as_ref();
        let what = path.display().to_string();
        let f = tensortrain::TtFunction::load(path)?;
        check_kind(&f, &what, KIND_IK, "tt ik train")?;
        let model = TtgoModel::from_function(f, None)?;
        IkModel::from_model(model, &what)
    }

    /// An IK model from a loaded TTGO model.
    ///
    /// # Errors
    /// [`Error::Robot`] if the model is not an IK model or its description is unreadable.
    pub fn from_model(model: TtgoModel, what: &str) -> Result<IkModel> {
        let f = model.function();
        check_kind(f, what, KIND_IK, "tt ik train")?;
        let spec: IkSpec = read_spec(f, META_SPEC, what)?;
        let problem = spec.problem()?;
        if model.task_dims() != problem.task_dims() || model.function().ndim() != problem.ndim() {
            return Err(Error::robot(format!(
                "{what}: the model's axes ({}, {} task) do not fit its IK description ({}, {} task)",
                model.function().ndim(),
                model.task_dims(),
                problem.ndim(),
                problem.task_dims()
            )));
        }
        Ok(IkModel {
            spec,
            problem,
            model,
        })
    }

    /// Whether `target` lies in the task box.
    pub fn in_box(&self, target: &[f64]) -> bool {
        target.len() == self.spec.task_box.len()
            && target
                .iter()
                .zip(&self.spec.task_box)
                .all(|(&t, &(lo, hi))| (lo..=hi).contains(&t))
    }

    /// The online phase for one target: see the module docs. A target outside the task box
    /// is an error unless `extrapolate`, in which case the model is conditioned on the
    /// nearest point of the box and the result is marked [`IkQuery::extrapolated`].
    ///
    /// # Errors
    /// A target of the wrong length, non-finite or outside the box (without `extrapolate`);
    /// the query's errors.
    pub fn query(
        &self,
        target: &[f64],
        params: &QueryParams,
        extrapolate: bool,
    ) -> Result<IkQuery> {
        let k = self.problem.task_dims();
        if target.len() != k || target.iter().any(|v| !v.is_finite()) {
            return Err(Error::shape(format!(
                "the target needs {k} finite coordinates ({}), got {target:?}",
                if k == 2 { "x,y" } else { "x,y,z" }
            )));
        }
        let inside = self.in_box(target);
        if !inside && !extrapolate {
            return Err(Error::robot(format!(
                "target {target:?} is outside the task box the model was trained on, {}: \
                 train a model over a larger box, or pass --extrapolate for an answer from the \
                 nearest point of the box (marked as extrapolated)",
                fmt_box(&self.spec.task_box)
            )));
        }
        let clamped: Vec<f64> = target
            .iter()
            .zip(&self.spec.task_box)
            .map(|(&t, &(lo, hi))| t.clamp(lo, hi))
            .collect();
        let report = self.model.query_conditioned(
            &clamped,
            target,
            &self.problem,
            params,
            &mut tensortrain::ttgo::pipeline::QueryWorkspace::new(),
        )?;
        let mut ws = FkWorkspace::default();
        let mut x = target.to_vec();
        // The query ranked and refined on the smoothed cost (the local solver's objective);
        // the solutions carry the exact cost, before and after refinement, and are sorted
        // by it.
        let mut x0 = target.to_vec();
        let mut solutions: Vec<IkSolution> = report
            .solutions
            .iter()
            .map(|s| {
                x.truncate(k);
                x.extend_from_slice(&s.x);
                x0.truncate(k);
                x0.extend_from_slice(&s.initial_x);
                IkSolution {
                    q: s.x.clone(),
                    parts: self.problem.report(&x, &mut ws),
                    initial_q: s.initial_x.clone(),
                    initial_cost: self.problem.eval(&x0, &mut ws, None).cost,
                }
            })
            .collect();
        solutions.sort_by(|a, b| a.parts.cost.total_cmp(&b.parts.cost));
        Ok(IkQuery {
            solutions,
            report,
            extrapolated: !inside,
        })
    }
}
