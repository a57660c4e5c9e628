//! The TTGO planning pipeline's model: [`PlanSpec`] (the problem as stored in a model
//! file) and [`PlanModel`] (build, save, load, query). Re-exported from [`super::plan`].

use super::fk::FkWorkspace;
use super::motion::Primitive;
use super::plan::{PlanParts, PlanProblem, PlanTask};
use crate::error::{Error, Result};

/// Everything that defines a planning problem, as stored in a model file.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize, PartialEq)]
pub struct PlanSpec {
    /// Robot, scene, orientation, obstacle margin and penalty, and (for reaching and
    /// pick-and-place) the task box of (pick) targets.
    pub ik: super::pipeline::IkSpec,
    /// `"reach"`, `"fixed"` or `"pick-place"`.
    pub task: String,
    /// The box of place targets (`pick-place` only; empty otherwise).
    #[serde(default)]
    pub place_box: Vec<(f64, f64)>,
    /// Start configuration.
    pub q0: Vec<f64>,
    /// End configuration (`fixed` only).
    pub q1: Option<Vec<f64>>,
    /// Basis functions per joint.
    pub basis: usize,
    /// Phase intervals of the primitive.
    pub steps: usize,
}

/// Metadata key of a plan model's description.
pub const META_PLAN_SPEC: &str = "plan.spec";
/// The kind recorded in [`super::pipeline::META_KIND`].
pub const KIND_PLAN: &str = "plan";

impl PlanSpec {
    /// The problem.
    ///
    /// # Errors
    /// The IK spec's errors; an unknown task; configurations or boxes that do not fit.
    pub fn problem(&self) -> Result<PlanProblem> {
        let ik = self.ik.problem()?;
        let task = match (self.task.as_str(), &self.q1) {
            ("reach", _) => PlanTask::Reach {
                q0: self.q0.clone(),
            },
            ("pick-place", _) => {
                let k = ik.task_dims();
                if self.place_box.len() != k {
                    return Err(Error::robot(format!(
                        "a pick-and-place plan needs a place box of {k} ranges (--place-box), got {}",
                        self.place_box.len()
                    )));
                }
                for &(lo, hi) in &self.place_box {
                    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                        return Err(Error::robot(format!(
                            "the place box range [{lo}, {hi}] is empty, inverted or not finite"
                        )));
                    }
                }
                PlanTask::PickPlace {
                    q0: self.q0.clone(),
                }
            }
            ("fixed", Some(q1)) => PlanTask::Fixed {
                q0: self.q0.clone(),
                q1: q1.clone(),
            },
            ("fixed", None) => {
                return Err(Error::robot(
                    "a fixed-ends plan needs the end configuration (--goal)",
                ))
            }
            (t, _) => {
                return Err(Error::robot(format!(
                    "unknown planning task `{t}`: reach, fixed or pick-place"
                )))
            }
        };
        PlanProblem::new(ik, Primitive::new(self.basis, self.steps)?, task)
    }

    /// The box of the task variables: the targets' box for reaching, the pick box then the
    /// place box for pick-and-place, empty for fixed ends.
    pub fn task_box(&self) -> Vec<(f64, f64)> {
        match self.task.as_str() {
            "fixed" => vec![],
            "pick-place" => {
                let mut b = self.ik.task_box.clone();
                b.extend(&self.place_box);
                b
            }
            _ => self.ik.task_box.clone(),
        }
    }
}

/// A TTGO model of a planning problem.
#[derive(Clone, Debug)]
pub struct PlanModel {
    /// The description (in the model file).
    pub spec: PlanSpec,
    /// The problem.
    pub problem: PlanProblem,
    /// The TTGO model (task axes = the target for reaching, the pick and place targets for
    /// pick-and-place, none for fixed ends).
    pub model: tensortrain::ttgo::pipeline::TtgoModel,
}

/// One planned motion.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The decision variables (the decided configurations, then the weights).
    pub x: Vec<f64>,
    /// The trajectory, row-major points x joints.
    pub trajectory: Vec<f64>,
    /// Cost parts.
    pub parts: PlanParts,
    /// Smallest clearance along the motion (m).
    pub clearance: f64,
}

impl PlanModel {
    /// The grid: the task box (`task_box`, all task variables: see [`PlanSpec::task_box`]),
    /// the joint ranges for each decided configuration, and for each motion's weights of
    /// each joint (as the authors' code: a weight's range is its joint's range).
    ///
    /// # Errors
    /// Grid sizes below 2; a task box of the wrong length.
    pub fn domain(
        problem: &PlanProblem,
        task_box: &[(f64, f64)],
        task_nodes: usize,
        nodes: usize,
    ) -> Result<tensortrain::Domain> {
        use tensortrain::domain::Axis;
        if task_nodes < 2 || nodes < 2 {
            return Err(Error::param("grid", "every axis needs at least 2 nodes"));
        }
        if task_box.len() != problem.task_dims() {
            return Err(Error::shape(format!(
                "the {} task needs a box of {} ranges, got {}",
                problem.task.name(),
                problem.task_dims(),
                task_box.len()
            )));
        }
        let mut axes = Vec::new();
        let joints = &problem.ik.robot.joints;
        for &(lo, hi) in task_box {
            axes.push(Axis::uniform(lo, hi, task_nodes)?);
        }
        for _ in 0..problem.task.targets() {
            for j in joints {
                axes.push(Axis::uniform(j.lower, j.upper, nodes)?);
            }
        }
        for _ in 0..problem.motions() {
            for j in joints {
                for _ in 0..problem.primitive.basis() {
                    axes.push(Axis::uniform(j.lower, j.upper, nodes)?);
                }
            }
        }
        Ok(tensortrain::Domain::new(axes)?)
    }

    /// Build `exp(-C^2)` by TT-cross ([`tensortrain::ttgo::pipeline::TtgoModel::build`]);
    /// with `seeds > 0`, the cross also starts from refined plans at that many random
    /// task-grid nodes ([`super::seeds::plan_seeds`]).
    ///
    /// # Errors
    /// The spec's and the build's errors.
    pub fn build(
        spec: PlanSpec,
        task_nodes: usize,
        nodes: usize,
        mut params: tensortrain::ttgo::pipeline::BuildParams,
        seeds: usize,
        observer: Option<&mut dyn tensortrain::cross::Observer>,
    ) -> Result<(PlanModel, tensortrain::ttgo::pipeline::BuildReport)> {
        use tensortrain::ttgo::pipeline::{Transform, TtgoModel};
        let problem = spec.problem()?;
        let dom = PlanModel::domain(&problem, &spec.task_box(), task_nodes, nodes)?;
        params.task_dims = problem.task_dims();
        if matches!(params.transform, Transform::ExpNegSquared { beta: None }) {
            params.transform = Transform::ExpNegSquared { beta: Some(1.0) };
        }
        let label = format!("plan:{}:{}", spec.task, problem.ik.robot.name);
        let seed_note = if seeds > 0 && problem.task_dims() > 0 {
            Some(super::seeds::seed_plan_cross(
                &problem,
                &dom,
                seeds,
                &mut params.cross,
            )?)
        } else {
            None
        };
        let (m, mut report) = TtgoModel::build(&problem, &dom, &params, &label, observer)?;
        report.notes.extend(seed_note);
        let model =
            super::pipeline::tag_model(m, KIND_PLAN, META_PLAN_SPEC, &spec, problem.task_dims())?;
        Ok((
            PlanModel {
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

    /// Load a model written by [`PlanModel::save`].
    ///
    /// # Errors
    /// The file's errors; [`Error::Robot`] for a model of another kind.
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<PlanModel> {
        use tensortrain::ttgo::pipeline::TtgoModel;
        let path = path.as_ref();
        let what = path.display().to_string();
        let f = tensortrain::TtFunction::load(path)?;
        super::pipeline::check_kind(&f, &what, KIND_PLAN, "tt plan train")?;
        let spec: PlanSpec = super::pipeline::read_spec(&f, META_PLAN_SPEC, &what)?;
        let problem = spec.problem()?;
        let model = TtgoModel::from_function(f, Some(problem.task_dims()))?;
        Ok(PlanModel {
            spec,
            problem,
            model,
        })
    }

    /// Plans for a target (the pick then the place target for pick-and-place; empty for
    /// fixed ends), sorted by cost. The candidates are refined with `params.local`:
    /// [`super::plan::plan_local_params`] is what `tt plan` uses (the solver's default 100
    /// iterations leave long plans unconverged).
    ///
    /// # Errors
    /// A target of the wrong length or outside the task box; the query's errors.
    pub fn query(
        &self,
        target: &[f64],
        params: &tensortrain::ttgo::pipeline::QueryParams,
    ) -> Result<(Vec<Plan>, tensortrain::ttgo::pipeline::QueryReport)> {
        let k = self.problem.task_dims();
        if target.len() != k {
            return Err(Error::shape(format!(
                "the target needs {k} coordinates, got {}",
                target.len()
            )));
        }
        for (i, (&t, &(lo, hi))) in target.iter().zip(&self.spec.task_box()).enumerate() {
            if !(lo..=hi).contains(&t) {
                return Err(Error::robot(format!(
                    "target coordinate {i} = {t} is outside the task box [{lo}, {hi}] the model was trained on"
                )));
            }
        }
        let r = self.model.query(target, &self.problem, params)?;
        let mut ws = FkWorkspace::default();
        let n = self.problem.ik.robot.dof();
        // Ranked and refined on the smoothed cost; reported and sorted by the exact one.
        let mut plans: Vec<Plan> = r
            .solutions
            .iter()
            .map(|s| {
                let mut x = target.to_vec();
                x.extend(&s.x);
                let trajectory = self.problem.trajectory(&x).expect("lengths fit");
                let clearance = trajectory
                    .chunks(n)
                    .map(|q| self.problem.ik.clearance(q, &mut ws))
                    .fold(f64::INFINITY, f64::min);
                Plan {
                    parts: self.problem.eval(&x, &mut ws, None),
                    x: s.x.clone(),
                    trajectory,
                    clearance,
                }
            })
            .collect();
        plans.sort_by(|a, b| a.parts.cost.total_cmp(&b.parts.cost));
        Ok((plans, r))
    }

    /// Test targets of Tables 4.2-4.3's protocol, `cases` of them, seeded
    /// ([`super::pipeline::test_targets`] in the task box; for pick-and-place a pick target
    /// and a place target, each drawn so in its box, joined); `None` for fixed ends (no task
    /// axes: the cases differ by their seeds only).
    ///
    /// # Errors
    /// [`Error::Robot`] when fewer than `cases` targets were found in `1000 cases` draws.
    pub fn test_targets(&self, cases: usize, seed: u64) -> Result<Option<Vec<Vec<f64>>>> {
        if self.problem.task_dims() == 0 {
            return Ok(None);
        }
        let ik = &self.problem.ik;
        let tries = cases.saturating_mul(1000);
        let pick = super::pipeline::test_targets(ik, &self.spec.ik.task_box, cases, seed, tries)?;
        if self.spec.task != "pick-place" {
            return Ok(Some(pick));
        }
        let place = super::pipeline::test_targets(
            ik,
            &self.spec.place_box,
            cases,
            seed ^ 0x9e37_79b9_7f4a_7c15,
            tries,
        )?;
        Ok(Some(
            pick.into_iter()
                .zip(place)
                .map(|(mut p, q)| {
                    p.extend(q);
                    p
                })
                .collect(),
        ))
    }
}
