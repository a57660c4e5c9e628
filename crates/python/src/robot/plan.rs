//! `PlanModel`, `train_plan` (`tt plan train`) and `load_plan`.

use super::model::{scene_dict, PyRobot};
use super::{
    check_seeds, clearance, density_kind, density_transform, load_err, parse_box,
    parse_orientation, parse_scene, robot_err, run_released, sampling, TrainInfo,
};
use crate::convert;
use crate::cross::{Pending, PyObserver};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use robotics::robot::pipeline::IkSpec;
use robotics::robot::plan::{plan_local_params, PlanModel, PlanSpec, PLAN_REFINE_ITERS};
use robotics::robot::{IkProblem, IkWeights};
use std::path::PathBuf;
use std::time::Instant;
use tensortrain::cross::CrossParams;
use tensortrain::ttgo::pipeline::{
    BuildParams, QueryParams, DEFAULT_EXPLORE_SAMPLES, DEFAULT_KEEP,
};

/// A TTGO model of a motion-planning problem (the model file of `tt plan train`).
#[pyclass(name = "PlanModel", module = "tensortrain.robot", frozen)]
pub struct PyPlanModel {
    model: PlanModel,
    /// The build's report (`None` for a loaded model).
    info: Option<TrainInfo>,
}

/// A configuration argument `what` of `n` finite values.
fn config(q: Vec<f64>, n: usize, what: &str) -> PyResult<Vec<f64>> {
    if q.len() != n || q.iter().any(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what} needs {n} finite joint values, got {q:?}"
        )));
    }
    Ok(q)
}

/// Build the TTGO model of a planning problem, as `tt plan train` with the same defaults.
/// `task`: `'reach'` (from `start`, reach a target of `task_box`: decides the end
/// configuration and the motion), `'pick-place'` (from `start`, a target of `task_box`, then
/// one of `place_box`, then back to `start`) or `'fixed'` (from `start` to `goal`: decides
/// the motion); `basis`: basis functions per joint, `steps`: phase intervals (a trajectory
/// has `steps + 9` points); `grid`: nodes per (task, other) axis; the other arguments as
/// `train_ik` (the cost's weights are the thesis's, B.3). Plans take seconds on planar arms,
/// minutes on the Panda.
#[pyfunction]
#[pyo3(signature = (robot, task, start, goal=None, task_box=None, place_box=None, scene=None, orientation=None, free_axis=None, basis=2, steps=20, grid=(20, 30), max_rank=40, max_evals=None, beta=None, seeds=100, seed=0, output=None, progress=None))]
#[allow(clippy::too_many_arguments)]
pub fn train_plan(
    py: Python<'_>,
    robot: &Bound<'_, PyAny>,
    task: &str,
    start: Vec<f64>,
    goal: Option<Vec<f64>>,
    task_box: Option<Vec<(f64, f64)>>,
    place_box: Option<Vec<(f64, f64)>>,
    scene: Option<&Bound<'_, PyAny>>,
    orientation: Option<Vec<f64>>,
    free_axis: Option<&str>,
    basis: usize,
    steps: usize,
    grid: (usize, usize),
    max_rank: usize,
    max_evals: Option<usize>,
    beta: Option<f64>,
    seeds: usize,
    seed: u64,
    output: Option<PathBuf>,
    progress: Option<Py<PyAny>>,
) -> PyResult<PyPlanModel> {
    let t0 = Instant::now();
    let r = PyRobot::from_arg(robot)?;
    let n = r.robot.dof();
    let k = if r.robot.planar { 2 } else { 3 };
    let q0 = config(start, n, "start")?;
    if !matches!(task, "reach" | "pick-place" | "fixed") {
        return Err(PyValueError::new_err(format!(
            "task: expected 'reach', 'pick-place' or 'fixed', got {task:?}"
        )));
    }
    let q1 = match (task, goal) {
        ("fixed", Some(g)) => Some(config(g, n, "goal")?),
        ("fixed", None) => return Err(PyValueError::new_err("task='fixed' needs goal")),
        (_, Some(_)) => {
            return Err(PyValueError::new_err(format!(
                "goal is for task='fixed'; task={task:?} decides its end configurations"
            )))
        }
        (_, None) => None,
    };
    let task_box = match (task, task_box) {
        ("fixed", _) => vec![],
        (_, Some(b)) => parse_box(b, Some(k), "task_box")?,
        (_, None) => {
            return Err(PyValueError::new_err(format!(
                "task={task:?} needs task_box"
            )))
        }
    };
    let place_box = match (task, place_box) {
        ("pick-place", Some(b)) => parse_box(b, Some(k), "place_box")?,
        ("pick-place", None) => {
            return Err(PyValueError::new_err(
                "task='pick-place' needs place_box (the box of place targets)",
            ))
        }
        (_, Some(_)) => return Err(PyValueError::new_err("place_box is for task='pick-place'")),
        (_, None) => vec![],
    };
    let scene = parse_scene(scene)?;
    let orientation = parse_orientation(orientation, free_axis)?;
    check_seeds(seeds)?;
    let transform = density_transform(beta, &r.robot)?;
    let PyRobot {
        robot,
        urdf,
        limits,
        tip_arg,
        ..
    } = r;
    let ik = IkProblem::new(robot, scene, orientation, IkWeights::thesis()).map_err(robot_err)?;
    let spec = PlanSpec {
        ik: IkSpec::new(&ik, urdf, limits, tip_arg, task_box),
        task: task.into(),
        place_box,
        q0,
        q1,
        basis,
        steps,
    };
    let mut cross = CrossParams {
        max_rank,
        seed,
        ..CrossParams::default()
    };
    if let Some(m) = max_evals {
        cross.max_evals = m;
    }
    let params = BuildParams::default()
        .transform(transform)
        .cross(cross)
        .fine_nodes(None);
    let pending = Pending::default();
    let mut observer = PyObserver {
        progress,
        pending: &pending,
    };
    let (model, report) = run_released(py, &pending, || {
        let r = PlanModel::build(spec, grid.0, grid.1, params, seeds, Some(&mut observer))?;
        if let Some(p) = &output {
            r.0.save(p)?;
        }
        Ok(r)
    })?;
    let info = TrainInfo::new(output, t0.elapsed().as_secs_f64(), &report);
    Ok(PyPlanModel {
        model,
        info: Some(info),
    })
}

/// Load a plan model written by `tt plan train` or `PlanModel.save`.
#[pyfunction]
pub fn load_plan(py: Python<'_>, path: PathBuf) -> PyResult<PyPlanModel> {
    let model = py
        .allow_threads(|| PlanModel::load(&path))
        .map_err(|e| load_err(e, "plan", &path))?;
    Ok(PyPlanModel { model, info: None })
}

#[pymethods]
impl PyPlanModel {
    /// Tables 4.2-4.3's protocol, as `tt plan eval --json` (`IkModel.evaluate`'s dict):
    /// `cases` test cases (reachable targets; pick-and-place: a pick and a place target;
    /// fixed ends: seeds), the best `refine_best` of `N` TTGO or uniform candidates refined
    /// for at most `refine_iters` iterations, success: exact cost <= `threshold`.
    #[pyo3(signature = (cases=20, alphas=vec![0.9, 0.75, 0.5, 0.0], samples=vec![1, 10, 100], refine_best=1, refine_iters=PLAN_REFINE_ITERS, threshold=0.25, seed=0, density="squared"))]
    #[allow(clippy::too_many_arguments)]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        cases: usize,
        alphas: Vec<f64>,
        samples: Vec<usize>,
        refine_best: usize,
        refine_iters: usize,
        threshold: f64,
        seed: u64,
        density: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        if refine_iters == 0 {
            return Err(PyValueError::new_err("refine_iters must be at least 1"));
        }
        let mut local = plan_local_params();
        local.max_iters = refine_iters;
        local.max_evals = refine_iters.saturating_mul(10);
        let params = super::eval::params(
            cases,
            alphas,
            samples,
            refine_best,
            threshold,
            seed,
            local,
            density,
        )?;
        let m = &self.model;
        super::eval::run(
            py,
            &m.model,
            &m.problem,
            m.problem.ik.robot.planar,
            &params,
            density,
            || m.test_targets(cases, seed),
        )
    }

    /// Plans for `target` (reach: `[x, y(, z)]`; pick-place: the pick then the place target,
    /// one list; fixed: `None`), as `tt plan query --json`: a dict with `plans`, a list of
    /// dicts `{trajectory (T, dof), configurations (m, dof) (the decided ones: the end, or
    /// the pick and the place), cost, position_error, obstacle, control, clearance (None
    /// without obstacles), points}` sorted by cost, and `query_seconds`, `refine_seconds`,
    /// `candidates`. Candidates: top-k search unless `alpha` or `samples` is given (then
    /// prioritized sampling, defaults 0.9 and 100, from `density`); `explore_samples`, `keep`,
    /// `seed` as `IkModel.query`; `refine_iters`: the iteration cap of each plan's refinement.
    /// A target outside the task box is a `ValueError`.
    #[pyo3(signature = (target=None, alpha=None, samples=None, keep=DEFAULT_KEEP, seed=0, density="squared", explore_samples=DEFAULT_EXPLORE_SAMPLES, refine_iters=PLAN_REFINE_ITERS))]
    #[allow(clippy::too_many_arguments)]
    fn query<'py>(
        &self,
        py: Python<'py>,
        target: Option<Vec<f64>>,
        alpha: Option<f64>,
        samples: Option<usize>,
        keep: usize,
        seed: u64,
        density: &str,
        explore_samples: usize,
        refine_iters: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        if keep == 0 {
            return Err(PyValueError::new_err("keep must be at least 1"));
        }
        if refine_iters == 0 {
            return Err(PyValueError::new_err("refine_iters must be at least 1"));
        }
        let mut local = plan_local_params();
        local.max_iters = refine_iters;
        local.max_evals = refine_iters.saturating_mul(10);
        let mut qp = QueryParams::default()
            .seed(seed)
            .density(density_kind(density)?)
            .explore_samples(explore_samples)
            .local(local);
        qp.keep = keep;
        if let Some(s) = sampling(alpha, samples, seed)? {
            qp = qp.search(s);
        }
        let target = target.unwrap_or_default();
        if target.iter().any(|v| !v.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "the target needs finite coordinates, got {target:?}"
            )));
        }
        let m = &self.model;
        let (plans, rep) = py
            .allow_threads(|| m.query(&target, &qp))
            .map_err(robot_err)?;
        let n = m.problem.ik.robot.dof();
        let decided = m.problem.task.targets() * n;
        let ps = PyList::empty(py);
        for p in &plans {
            let d = PyDict::new(py);
            d.set_item("trajectory", convert::batch(py, p.trajectory.clone(), n)?)?;
            d.set_item(
                "configurations",
                convert::batch(py, p.x[..decided].to_vec(), n)?,
            )?;
            d.set_item("cost", p.parts.cost)?;
            d.set_item("position_error", p.parts.position_error)?;
            d.set_item("obstacle", p.parts.obstacle)?;
            d.set_item("control", p.parts.control)?;
            d.set_item("clearance", clearance(p.clearance))?;
            d.set_item("points", p.trajectory.len() / n.max(1))?;
            ps.append(d)?;
        }
        let out = PyDict::new(py);
        out.set_item("plans", ps)?;
        out.set_item(
            "query_seconds",
            rep.condition_seconds + rep.search_seconds + rep.rescore_seconds,
        )?;
        out.set_item("refine_seconds", rep.refine_seconds)?;
        out.set_item("candidates", rep.candidates)?;
        Ok(out)
    }
    /// The robot.
    #[getter]
    fn robot(&self) -> PyRobot {
        let s = &self.model.spec.ik;
        PyRobot::from_parts(
            self.model.problem.ik.robot.clone(),
            s.urdf.clone(),
            s.joint_limits.clone(),
            s.tip.clone(),
        )
    }
    /// `'reach'`, `'pick-place'` or `'fixed'`.
    #[getter]
    fn task(&self) -> &str {
        &self.model.spec.task
    }
    /// The box of all task variables (reach: the targets'; pick-place: the pick box then the
    /// place box; fixed: empty).
    #[getter]
    fn task_box(&self) -> Vec<(f64, f64)> {
        self.model.spec.task_box()
    }
    /// The start configuration `(dof,)`.
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        convert::values(py, self.model.spec.q0.clone())
    }
    /// The goal configuration (`'fixed'` only; `None` otherwise).
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> Option<Bound<'py, numpy::PyArray1<f64>>> {
        self.model.spec.q1.clone().map(|q| convert::values(py, q))
    }
    /// Basis functions per joint.
    #[getter]
    fn basis(&self) -> usize {
        self.model.spec.basis
    }
    /// Phase intervals (a trajectory has `steps + 9` points).
    #[getter]
    fn steps(&self) -> usize {
        self.model.spec.steps
    }
    /// The scene as the dict of `tt robot scene --json`.
    #[getter]
    fn scene<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        scene_dict(py, &self.model.problem.ik.scene)
    }
    /// The TT ranks of the model.
    #[getter]
    fn ranks(&self) -> Vec<usize> {
        self.model.model.tt().ranks().to_vec()
    }
    /// The build's report, with the keys of `tt plan train --json` (`output`, `seconds`,
    /// `ranks`, `evaluations`, `dims`, `task`) and `model_error`, `text`; `None` for a loaded
    /// model.
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(info) = &self.info else {
            return Ok(None);
        };
        let d = info.dict(py, &self.model.model)?;
        d.set_item("task", &self.model.spec.task)?;
        Ok(Some(d))
    }
    /// Write the model (a `.ttm` file that `tt plan query` and `load_plan` read).
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.allow_threads(|| self.model.save(&path))
            .map_err(robot_err)
    }
    fn __repr__(&self) -> String {
        format!(
            "PlanModel(robot='{}', task='{}', dims={}, ranks={:?})",
            self.model.problem.ik.robot.name,
            self.model.spec.task,
            self.model.model.function().ndim(),
            self.model.model.tt().ranks()
        )
    }
}
