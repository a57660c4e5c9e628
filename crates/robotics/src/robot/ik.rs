//! The inverse-kinematics cost of thesis appendix B.2, over `x = (target, q)`:
//!
//! `C = w_p C_p / beta_p + w_obst C_obst / beta_obst + w_orient C_orient / beta_orient`
//!
//! with, by default, `w = 1/3` each and `beta = (0.05, 0.01, 0.2)` (B.2):
//! - `C_p = |p(q) - target|` (m), the tip's distance to the target (`x, y` for planar arms);
//! - `C_obst`: the CHOMP obstacle cost summed over the robot's collision spheres, with
//!   `d = sdf(c) - r` the sphere's signed distance to the nearest obstacle and margin `eps`:
//!   `-d + eps/2` for `d < 0`, `(d - eps)^2 / (2 eps)` for `0 <= d < eps`, 0 beyond; or, for
//!   the planar arms as in the authors' notebook, [`Penalty::Relative`];
//! - `C_orient`: for a fixed orientation `R_d`, `(3 - tr(R R_d^T)) / 4 = sin^2(theta/2)`
//!   (`theta` the angle of `R R_d^T`, the same as `1 - <q, q_d>^2`); for a fixed orientation
//!   up to rotations about the world axis `v`, `(1 - v . R R_d^T v) / 2 = sin^2(phi/2)` (`phi`
//!   the angle by which `R R_d^T` tilts `v`). The thesis writes the free-axis cost with the
//!   screw axis of `R R_d^T`, which is undefined at the identity; ours is zero exactly on the
//!   allowed set and smooth everywhere.
//!
//! Value and gradient are analytic ([`super::fk`]): one forward-kinematics pass and one
//! backward pass over the joints, whatever the number of joints and spheres.

use super::fk::{FkWorkspace, Kinematics};
use super::geometry::{Scene, Shape};
use super::model::Robot;
use super::transform::{dot, mat_vec, rotation_of, transpose, Mat3};
use crate::error::{Error, Result};
use tensortrain::func::{map_rows_with, BatchFn};
use tensortrain::ttgo::local::Objective;

/// The orientation constraint of the tip.
#[derive(Clone, Debug, PartialEq)]
pub enum Orientation {
    /// No orientation cost.
    Free,
    /// A fixed orientation (rotation of the tip frame in the root frame).
    Fixed(Mat3<f64>),
    /// A fixed orientation up to rotations about the world axis `axis` (unit).
    FreeAxis(Mat3<f64>, [f64; 3]),
}

impl Orientation {
    /// From a quaternion `[w, x, y, z]` and an optional free world axis.
    pub fn from_quaternion(q: [f64; 4], free_axis: Option<[f64; 3]>) -> Orientation {
        let r = rotation_of(&q);
        match free_axis {
            None => Orientation::Fixed(r),
            Some(a) => Orientation::FreeAxis(r, a),
        }
    }
}

/// How obstacles are penalized.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Penalty {
    /// CHOMP's cost with margin `eps` (m) on each sphere's signed distance (see module docs).
    Chomp,
    /// The authors' planar notebook: for each point and obstacle,
    /// `max(0, 1 - |c - centre| / (r + margin))`, written with the signed distance `d` as
    /// `max(0, (margin - d) / (r + margin))` (`r` the radius of a sphere or capsule, half the
    /// smallest side of a box).
    Relative,
}

/// Weights, scales and the obstacle penalty of the IK cost.
#[derive(Clone, Debug, PartialEq)]
pub struct IkWeights {
    /// Weights of (position, obstacle, orientation).
    pub w: [f64; 3],
    /// Scales `beta` of (position, obstacle, orientation).
    pub beta: [f64; 3],
    /// Obstacle margin (m).
    pub margin: f64,
    /// Obstacle penalty.
    pub penalty: Penalty,
}

impl IkWeights {
    /// Checks the weights: each finite and `>= 0` (a part of the cost may be off: the
    /// hierarchical build has a goal part without the obstacles and a rest without the
    /// target), each beta finite and positive, the margin finite and `>= 0`.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] naming `weights`, `betas` or `margin`.
    pub fn validate(&self) -> Result<()> {
        if !self.w.iter().all(|v| v.is_finite() && *v >= 0.0) {
            return Err(Error::param(
                "weights",
                format!(
                    "the weights of (position, obstacle, orientation) must be finite and >= 0, got {:?}",
                    self.w
                ),
            ));
        }
        if !self.beta.iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err(Error::param(
                "betas",
                format!(
                    "the scales of (position, obstacle, orientation) must be finite and > 0, got {:?}",
                    self.beta
                ),
            ));
        }
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return Err(Error::param(
                "margin",
                format!(
                    "the obstacle margin must be finite and >= 0 (metres), got {}",
                    self.margin
                ),
            ));
        }
        Ok(())
    }

    /// Thesis B.2: `w = 1/3`, `beta = (0.05, 0.01, 0.2)`, CHOMP with a 2 cm margin (ours).
    pub fn thesis() -> Self {
        IkWeights {
            w: [1.0 / 3.0; 3],
            beta: [0.05, 0.01, 0.2],
            margin: 0.02,
            penalty: Penalty::Chomp,
        }
    }

    /// The authors' planar IK notebook: `w = (0.5, 0.5, 0)`, `beta = (0.5, 4, 1)`, the
    /// relative penalty with a 3 cm margin.
    pub fn planar() -> Self {
        IkWeights {
            w: [0.5, 0.5, 0.0],
            beta: [0.5, 4.0, 1.0],
            margin: 0.03,
            penalty: Penalty::Relative,
        }
    }

    /// The defaults for a robot: [`IkWeights::planar`] for planar arms, else
    /// [`IkWeights::thesis`].
    pub fn for_robot(robot: &Robot) -> Self {
        if robot.planar {
            IkWeights::planar()
        } else {
            IkWeights::thesis()
        }
    }
}

/// The default sharpness `beta` of a robot's TTGO density `P = exp(-beta C^2)` (`tt ik train
/// --beta`, `tt plan train --beta`, Python's `beta=None`): 1 for planar arms, whose costs
/// and density are the authors' planar notebook's; [`SHARP_DENSITY_BETA`] for 3-D robots.
pub fn default_density_beta(robot: &Robot) -> f64 {
    if robot.planar {
        1.0
    } else {
        SHARP_DENSITY_BETA
    }
}

/// `beta = 4`, the 3-D robots' default in `P = exp(-beta C^2)`. The thesis writes `P =
/// exp(-C^2)` with `C` the mean of the three scaled terms (B.2), but the authors' code that
/// produced Tables 4.1-4.3 multiplies one density per term, `exp(-d_goal^2) exp(-(d_orient /
/// 2)^2) exp(-d_obst^2)` (the "combined by product"), which is sharper: where one term
/// `d` dominates, `exp(-C^2) = exp(-d^2 / 9)` against the product's `exp(-d^2)`. `beta = 4`
/// (`exp(-4 d^2 / 9)` there) lies between the two; on the Panda it made one sample solve
/// 94-96% of Table 4.1's targets instead of 75-83% and lifted Table 4.3 above the thesis in
/// 47 of 48 cells over three builds (docs/ROBOTICS.md, "The density's sharpness").
pub const SHARP_DENSITY_BETA: f64 = 4.0;

/// The parts of the cost at one point, for reports.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IkParts {
    /// The weighted total.
    pub cost: f64,
    /// `|p - target|` (m).
    pub position_error: f64,
    /// The orientation error angle (rad; 0 without an orientation constraint).
    pub orientation_error: f64,
    /// The obstacle cost `C_obst` (unweighted).
    pub obstacle: f64,
    /// The smallest signed distance of a collision sphere to the scene (m; `inf` without
    /// obstacles or spheres); only [`IkProblem::report`] measures it (NaN otherwise).
    pub clearance: f64,
}

/// An IK problem: robot, scene, orientation constraint, weights. Variables are the target
/// (`task_dims` = 2 for planar arms, 3 otherwise) followed by the joint angles.
#[derive(Clone, Debug)]
pub struct IkProblem {
    /// The robot.
    pub robot: Robot,
    /// The obstacles.
    pub scene: Scene,
    /// The orientation constraint.
    pub orientation: Orientation,
    /// Weights and scales.
    pub weights: IkWeights,
    kin: Kinematics,
    /// Per obstacle: the length scale of [`Penalty::Relative`].
    scales: Vec<f64>,
    /// Per obstacle: a bounding sphere (centre, radius).
    bounds: Vec<([f64; 3], f64)>,
}

impl IkProblem {
    /// A problem, checked: planar arms take planar scenes and no orientation constraint.
    ///
    /// # Errors
    /// [`Error::Robot`] for a planar arm with a non-planar scene or an orientation; invalid
    /// weights (negative or non-finite; `beta <= 0`; margin < 0).
    pub fn new(
        robot: Robot,
        scene: Scene,
        orientation: Orientation,
        weights: IkWeights,
    ) -> Result<Self> {
        if robot.planar {
            if let Some(i) = scene.shapes.iter().position(|s| !s.is_planar()) {
                return Err(Error::robot(format!(
                    "scene {}: shape {i} is not in the plane z = 0, but {} is a planar arm",
                    scene.name, robot.name
                )));
            }
            if orientation != Orientation::Free {
                return Err(Error::robot(format!(
                    "{} is a planar arm: it takes no orientation constraint",
                    robot.name
                )));
            }
        }
        weights.validate()?;
        let kin = Kinematics::new(&robot);
        let scales = scene
            .shapes
            .iter()
            .map(|s| match s {
                Shape::Sphere { radius, .. } | Shape::Capsule { radius, .. } => *radius,
                Shape::Box { size, .. } => 0.5 * size[0].min(size[1]).min(size[2]),
            })
            .collect();
        let bounds = scene.shapes.iter().map(Shape::bounding_sphere).collect();
        Ok(IkProblem {
            robot,
            scene,
            orientation,
            weights,
            kin,
            scales,
            bounds,
        })
    }

    /// Number of task variables (target coordinates).
    pub fn task_dims(&self) -> usize {
        if self.robot.planar {
            2
        } else {
            3
        }
    }

    /// Number of variables (`task_dims + dof`).
    pub fn ndim(&self) -> usize {
        self.task_dims() + self.robot.dof()
    }

    /// The kinematics.
    pub fn kinematics(&self) -> &Kinematics {
        &self.kin
    }

    /// Obstacle penalty of one sphere and its derivative in the distance: for CHOMP, of the
    /// signed distance `d`; for the relative penalty, of the distance `d` to obstacle `o`.
    fn penalty(&self, d: f64, o: usize) -> (f64, f64) {
        let eps = self.weights.margin;
        match self.weights.penalty {
            Penalty::Chomp => {
                if d < 0.0 {
                    (-d + 0.5 * eps, -1.0)
                } else if d < eps {
                    ((d - eps) * (d - eps) / (2.0 * eps), (d - eps) / eps)
                } else {
                    (0.0, 0.0)
                }
            }
            Penalty::Relative => {
                let s = self.scales[o] + eps;
                if d < eps {
                    ((eps - d) / s, -1.0 / s)
                } else {
                    (0.0, 0.0)
                }
            }
        }
    }

    /// The cost at `x = (target, q)` with its parts; with `grad` (length `ndim`), also the
    /// gradient (`grad` is overwritten).
    pub fn eval(&self, x: &[f64], ws: &mut FkWorkspace, grad: Option<&mut [f64]>) -> IkParts {
        self.eval_smoothed(x, ws, grad, 0.0)
    }

    /// [`IkProblem::eval`] with the position term's norm Huber-smoothed at `delta` (m):
    /// `|d|^2 / (2 delta)` below `delta`, `|d| - delta / 2` above (`delta = 0`: the exact
    /// cost). The local solver refines on this ([`REFINE_DELTA`]): the exact `|d|` is a cone
    /// at the target, where a quasi-Newton method cannot follow the curved set of
    /// configurations that reach it while it reduces the orientation error (its line search
    /// fails with the gradient far from zero). The smoothed cost is below the exact one by at
    /// most `w_p delta / (2 beta_p)` (0.033 with the B.2 weights and `delta` = 1 cm).
    pub fn eval_smoothed(
        &self,
        x: &[f64],
        ws: &mut FkWorkspace,
        mut grad: Option<&mut [f64]>,
        delta: f64,
    ) -> IkParts {
        let td = self.task_dims();
        let (target, q) = x.split_at(td);
        let n = q.len();
        self.kin.eval(q, ws);
        if let Some(g) = grad.as_deref_mut() {
            g.fill(0.0);
        }
        let [wp, wo, wr] = self.weights.w;
        let [bp, bo, br] = self.weights.beta;
        let tip = ws.tip.expect("eval sets the tip");
        // Position.
        let diff: Vec3 = std::array::from_fn(|i| if i < td { tip.p[i] - target[i] } else { 0.0 });
        let dist = dot(&diff, &diff).sqrt();
        let (hd, slope) = if dist < delta {
            (0.5 * dist * dist / delta, 1.0 / delta)
        } else {
            (
                dist - 0.5 * delta,
                if dist > 0.0 { 1.0 / dist } else { 0.0 },
            )
        };
        let mut cost = wp * hd / bp;
        if let Some(g) = grad.as_deref_mut() {
            if dist > 0.0 {
                let s = wp / bp * slope;
                let gp = diff.map(|v| v * s);
                for i in 0..td {
                    g[i] = -gp[i];
                }
                self.kin
                    .add_point_gradient(&ws.frames, n, &tip.p, &gp, &mut g[td..]);
            }
        }
        // Obstacles. A shape farther from a sphere's centre than its bounding radius plus
        // `margin + r` cannot contribute (both penalties vanish beyond the margin), so only the
        // shapes whose bounding sphere comes that close are measured exactly. A frame's group
        // of spheres is culled the same way, then by the exact signed distance at the
        // group's centre: signed distances are 1-Lipschitz and every sphere of the group lies
        // within `R - r` of its centre, so `sd(centre) >= R + margin` puts every sphere
        // beyond the margin (this prunes most of the shelf's large, thin boards).
        let mut obstacle = 0.0;
        if wo > 0.0 && !self.scene.shapes.is_empty() {
            let eps = self.weights.margin;
            let far = |c: &[f64; 3], r: f64, o: usize| {
                let (bc, br) = self.bounds[o];
                let dx = [c[0] - bc[0], c[1] - bc[1], c[2] - bc[2]];
                dot(&dx, &dx) >= (br + r + eps) * (br + r + eps)
            };
            for g in self.kin.groups() {
                // Shapes that may come within the margin of some sphere of this frame.
                let gc = ws.frames[g.frame].apply(&g.center);
                let mut near = [0usize; MAX_NEAR];
                let mut count = 0;
                let mut overflow = false;
                for o in 0..self.scene.shapes.len() {
                    if !far(&gc, g.radius, o)
                        && self.scene.shapes[o].signed_distance(&gc) < g.radius + eps
                    {
                        if count < MAX_NEAR {
                            near[count] = o;
                            count += 1;
                        } else {
                            overflow = true;
                        }
                    }
                }
                if count == 0 {
                    continue;
                }
                let all: Vec<usize>;
                let near: &[usize] = if overflow {
                    all = (0..self.scene.shapes.len()).collect();
                    &all
                } else {
                    &near[..count]
                };
                for s in g.range.clone() {
                    let (frame, _, r) = self.kin.spheres()[s];
                    let c = ws.centers[s];
                    let mut gc = [0.0; 3];
                    let mut nearest = (f64::INFINITY, [0.0; 3]);
                    for &o in near {
                        if far(&c, r, o) {
                            continue;
                        }
                        let shape = &self.scene.shapes[o];
                        let (sd, gsd) = if grad.is_some() {
                            shape.distance(&c)
                        } else {
                            (shape.signed_distance(&c), [0.0; 3])
                        };
                        match self.weights.penalty {
                            Penalty::Chomp => {
                                if sd < nearest.0 {
                                    nearest = (sd, gsd);
                                }
                            }
                            Penalty::Relative => {
                                let (p, dp) = self.penalty(sd - r, o);
                                if p > 0.0 {
                                    obstacle += p;
                                    for i in 0..3 {
                                        gc[i] += gsd[i] * dp;
                                    }
                                }
                            }
                        }
                    }
                    if self.weights.penalty == Penalty::Chomp && nearest.0.is_finite() {
                        let (p, dp) = self.penalty(nearest.0 - r, 0);
                        obstacle += p;
                        gc = nearest.1.map(|v| v * dp);
                    }
                    if let Some(g) = grad.as_deref_mut() {
                        if gc != [0.0; 3] {
                            let gc = gc.map(|v| v * wo / bo);
                            self.kin
                                .add_point_gradient(&ws.frames, frame, &c, &gc, &mut g[td..]);
                        }
                    }
                }
            }
            cost += wo * obstacle / bo;
        }
        // Orientation.
        let mut orientation_error = 0.0;
        let r = tip.r;
        let (c_orient, g_r): (f64, Option<Mat3<f64>>) = match &self.orientation {
            _ if wr == 0.0 && grad.is_some() => (0.0, None),
            Orientation::Free => (0.0, None),
            Orientation::Fixed(rd) => {
                let tr: f64 = (0..3)
                    .map(|i| (0..3).map(|j| r[i][j] * rd[i][j]).sum::<f64>())
                    .sum();
                let c = ((3.0 - tr) / 4.0).max(0.0);
                (c, Some(rd.map(|row| row.map(|v| -v / 4.0))))
            }
            Orientation::FreeAxis(rd, v) => {
                let u = mat_vec(&transpose(rd), v);
                let ru = mat_vec(&r, &u);
                let c = ((1.0 - dot(v, &ru)) / 2.0).max(0.0);
                let g: Mat3<f64> =
                    std::array::from_fn(|i| std::array::from_fn(|j| -v[i] * u[j] / 2.0));
                (c, Some(g))
            }
        };
        if let Some(gr) = g_r {
            orientation_error = 2.0 * c_orient.sqrt().min(1.0).asin();
            cost += wr * c_orient / br;
            if let Some(g) = grad {
                let s = wr / br;
                let gr = gr.map(|row| row.map(|v| v * s));
                self.kin
                    .add_rotation_gradient(&ws.frames, &r, &gr, &mut g[td..]);
            }
        }
        IkParts {
            cost,
            position_error: dist,
            orientation_error,
            obstacle,
            clearance: f64::NAN,
        }
    }

    /// The smallest signed distance of a collision sphere to the scene at the joint values
    /// `q` (m; `+inf` without obstacles), measured exactly over all shapes.
    pub fn clearance(&self, q: &[f64], ws: &mut FkWorkspace) -> f64 {
        self.kin.eval(q, ws);
        let mut best = f64::INFINITY;
        for (s, &(_, _, r)) in self.kin.spheres().iter().enumerate() {
            best = best.min(self.scene.distance(&ws.centers[s]).0 - r);
        }
        best
    }

    /// [`IkProblem::eval`] with the exact [`IkParts::clearance`] filled in.
    pub fn report(&self, x: &[f64], ws: &mut FkWorkspace) -> IkParts {
        let mut p = self.eval(x, ws, None);
        p.clearance = self.clearance(&x[self.task_dims()..], ws);
        p
    }

    /// The cost at `x`.
    pub fn cost(&self, x: &[f64]) -> f64 {
        self.eval(x, &mut FkWorkspace::default(), None).cost
    }
}

type Vec3 = [f64; 3];

/// Shapes kept per frame on the stack by the obstacle culling (more: all are checked).
const MAX_NEAR: usize = 32;

impl BatchFn for IkProblem {
    fn ndim(&self) -> usize {
        IkProblem::ndim(self)
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> tensortrain::Result<()> {
        map_rows_with(self.ndim(), x, out, FkWorkspace::default, |row, ws| {
            self.eval(row, ws, None).cost
        })
    }
}

/// Huber radius of the position term in the objective the local solver refines (m). 1 cm,
/// as the plans' [`super::plan::PLAN_REFINE_DELTA`]: on the Table 4.1 model (100 targets,
/// scored on the exact cost) 1 mm, 1 cm and 3 cm solve the same share within 2 targets per
/// cell, 10 cm within 4 (docs/ROBOTICS.md); the refined solution's position error stays far
/// below it (the quadratic's slope `|d| / (delta beta_p)` balances the other terms' pull),
/// and the reported cost is the exact one.
pub const REFINE_DELTA: f64 = 1e-2;

/// The local solver's objective: the cost with the position norm smoothed at
/// [`REFINE_DELTA`] (see [`IkProblem::eval_smoothed`]); re-scoring and refinement use it, the
/// reported solutions carry the exact cost.
impl Objective for IkProblem {
    fn ndim(&self) -> usize {
        IkProblem::ndim(self)
    }
    fn value(&self, x: &[f64]) -> f64 {
        with_workspace(|ws| self.eval_smoothed(x, ws, None, REFINE_DELTA).cost)
    }
    fn value_grad(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        with_workspace(|ws| self.eval_smoothed(x, ws, Some(grad), REFINE_DELTA).cost)
    }
}

/// Run `f` with this thread's forward-kinematics workspace (the local solver's objectives
/// call one point at a time, through `&self`).
pub(super) fn with_workspace<R>(f: impl FnOnce(&mut FkWorkspace) -> R) -> R {
    WS.with_borrow_mut(f)
}

thread_local! {
    /// One forward-kinematics workspace per thread for the solver's calls (no allocation per
    /// call).
    static WS: std::cell::RefCell<FkWorkspace> = std::cell::RefCell::new(FkWorkspace::default());
}
