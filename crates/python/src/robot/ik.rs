//! `IkModel`, `train_ik` (`tt ik train`) and `load_ik`.

use super::model::{scene_dict, PyRobot};
use super::{
    check_seeds, clearance, density_kind, density_transform, load_err, parse_box,
    parse_orientation, parse_scene, robot_err, run_released, sampling, TrainInfo,
};
use crate::convert;
use crate::cross::{Pending, PyObserver};
use crate::tt::PyTT;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use robotics::robot::pipeline::{IkGrid, IkModel, IkSpec};
use robotics::robot::{IkProblem, IkWeights, Orientation};
use std::path::PathBuf;
use std::time::Instant;
use tensortrain::cross::CrossParams;
use tensortrain::ttgo::pipeline::{
    BuildParams, QueryParams, SearchMethod, DEFAULT_EXPLORE_SAMPLES, DEFAULT_KEEP,
};

/// A TTGO model of an IK problem over a task box (the model file of `tt ik train`).
#[pyclass(name = "IkModel", module = "tensortrain.robot", frozen)]
pub struct PyIkModel {
    model: IkModel,
    /// The build's report (`None` for a loaded model).
    info: Option<TrainInfo>,
}

/// Three floats of `what` (weights, betas).
fn three(v: Option<Vec<f64>>, what: &str) -> PyResult<Option<[f64; 3]>> {
    v.map(|v| {
        <[f64; 3]>::try_from(v.as_slice()).map_err(|_| {
            PyValueError::new_err(format!("{what} takes three values, got {}", v.len()))
        })
    })
    .transpose()
}

/// Build the TTGO model of an IK problem over `task_box` and return it, as `tt ik train`
/// with the same defaults (the same seed gives the same model). `robot`: a `Robot` or a
/// built-in name / URDF path; `task_box`: `[(x0, x1), (y0, y1)]` for planar arms, three
/// ranges otherwise (metres); `scene`: `None` (no obstacles), a built-in name
/// (`planar-obstacles`, `panda-shelf`), a JSON file or a dict `{"shapes": [...]}`;
/// `orientation`: the tip's `[w, x, y, z]` (None: free), `free_axis`: `'x'`, `'y'` or `'z'`
/// to leave it free about; `grid`: nodes per (task, joint) axis of the cross; `fine_grid`:
/// nodes per axis after refinement (0: keep the grid); `max_rank`, `max_evals`, `tol`: the
/// cross's; `beta`: the model is `exp(-beta C^2)` (None: 4 for 3-D robots, 1 for planar
/// arms, as the CLI); `weights`, `betas`, `margin`: the cost's
/// (default: the robot's, planar arms `(0.5, 0.5, 0)`, `(0.5, 4, 1)`, 0.03); `hierarchical`,
/// `seeds`, `seed`: as the flags; `output`: also write the model there; `progress`: a
/// callable of the cross's events (as `tensortrain.cross`). `model.report` holds the keys of
/// `tt ik train --json`.
#[pyfunction]
#[pyo3(signature = (robot, task_box, scene=None, orientation=None, free_axis=None, grid=(40, 50), fine_grid=200, max_rank=60, max_evals=None, tol=1e-2, beta=None, weights=None, betas=None, margin=None, hierarchical=false, seeds=200, seed=0, output=None, progress=None))]
#[allow(clippy::too_many_arguments)]
pub fn train_ik(
    py: Python<'_>,
    robot: &Bound<'_, PyAny>,
    task_box: Vec<(f64, f64)>,
    scene: Option<&Bound<'_, PyAny>>,
    orientation: Option<Vec<f64>>,
    free_axis: Option<&str>,
    grid: (usize, usize),
    fine_grid: usize,
    max_rank: usize,
    max_evals: Option<usize>,
    tol: f64,
    beta: Option<f64>,
    weights: Option<Vec<f64>>,
    betas: Option<Vec<f64>>,
    margin: Option<f64>,
    hierarchical: bool,
    seeds: usize,
    seed: u64,
    output: Option<PathBuf>,
    progress: Option<Py<PyAny>>,
) -> PyResult<PyIkModel> {
    let start = Instant::now();
    let r = PyRobot::from_arg(robot)?;
    let scene = parse_scene(scene)?;
    let want = if r.robot.planar { 2 } else { 3 };
    let task_box = parse_box(task_box, Some(want), "task_box")?;
    let orientation = parse_orientation(orientation, free_axis)?;
    let mut w = IkWeights::for_robot(&r.robot);
    if let Some(v) = three(weights, "weights")? {
        if v[0].is_nan() || v[0] <= 0.0 {
            return Err(PyValueError::new_err(format!(
                "weights: the position weight (the first) must be positive, or the model \
                 ignores the target; got {}",
                v[0]
            )));
        }
        w.w = v;
    }
    if let Some(b) = three(betas, "betas")? {
        w.beta = b;
    }
    if let Some(m) = margin {
        w.margin = m;
    }
    if !(tol.is_finite() && tol > 0.0) {
        return Err(PyValueError::new_err(format!(
            "tol must be a positive number, got {tol}"
        )));
    }
    check_seeds(seeds)?;
    let transform = density_transform(beta, &r.robot)?;
    let PyRobot {
        robot,
        urdf,
        limits,
        tip_arg,
        ..
    } = r;
    let problem = IkProblem::new(robot, scene, orientation, w).map_err(robot_err)?;
    let spec = IkSpec::new(&problem, urdf, limits, tip_arg, task_box);
    let mut cross = CrossParams {
        tolerance: tol,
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
        .fine_nodes((fine_grid > 0).then_some(fine_grid));
    let grid = IkGrid {
        task_nodes: grid.0,
        joint_nodes: grid.1,
    };
    let pending = Pending::default();
    let mut observer = PyObserver {
        progress,
        pending: &pending,
    };
    let (model, report) = run_released(py, &pending, || {
        let r = IkModel::build(spec, grid, params, hierarchical, seeds, Some(&mut observer))?;
        if let Some(p) = &output {
            r.0.save(p)?;
        }
        Ok(r)
    })?;
    let info = TrainInfo::new(output, start.elapsed().as_secs_f64(), &report);
    Ok(PyIkModel {
        model,
        info: Some(info),
    })
}

/// Load an IK model written by `tt ik train` or `IkModel.save` (the file holds the robot,
/// scene, orientation and task box: nothing else is needed).
#[pyfunction]
pub fn load_ik(py: Python<'_>, path: PathBuf) -> PyResult<PyIkModel> {
    let model = py
        .allow_threads(|| IkModel::load(&path))
        .map_err(|e| load_err(e, "IK", &path))?;
    Ok(PyIkModel { model, info: None })
}

#[pymethods]
impl PyIkModel {
    /// Solutions for one `target` (`[x, y]` for planar arms, `[x, y, z]` otherwise), as `tt ik
    /// query --json`: a dict with `solutions`, a list of dicts `{q (dof,), cost,
    /// position_error, orientation_error, clearance (None without obstacles), initial_q,
    /// initial_cost}` sorted by cost, and `query_seconds` (condition + search + re-score),
    /// `refine_seconds`, `candidates`, `extrapolated`, `target`. Candidates: a deterministic
    /// top-k search (`top_k`, default 100 of the library) unless `alpha` or `samples` is given,
    /// then prioritized sampling with `alpha` (default 0.9) and `samples` (default 100) from
    /// `density` (`'squared'`: `P^2`, or `'linear'`); `explore_samples` exact samples are
    /// added; `keep`: at most this many are refined and come back; `refine=False` skips the
    /// local solver. A target outside the task box is a `ValueError` unless `extrapolate`:
    /// the model is then conditioned on the nearest point of the box.
    #[pyo3(signature = (target, alpha=None, samples=None, top_k=None, refine=true, keep=DEFAULT_KEEP, seed=0, density="squared", explore_samples=DEFAULT_EXPLORE_SAMPLES, extrapolate=false))]
    #[allow(clippy::too_many_arguments)]
    fn query<'py>(
        &self,
        py: Python<'py>,
        target: Vec<f64>,
        alpha: Option<f64>,
        samples: Option<usize>,
        top_k: Option<usize>,
        refine: bool,
        keep: usize,
        seed: u64,
        density: &str,
        explore_samples: usize,
        extrapolate: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        if keep == 0 {
            return Err(PyValueError::new_err("keep must be at least 1"));
        }
        let mut qp = QueryParams::default()
            .refine(refine)
            .seed(seed)
            .density(density_kind(density)?)
            .explore_samples(explore_samples);
        qp.keep = keep;
        match (sampling(alpha, samples, seed)?, top_k) {
            (Some(_), Some(_)) => {
                return Err(PyValueError::new_err(
                    "query: give top_k (top-k search) or alpha/samples (prioritized sampling), \
                     not both",
                ))
            }
            (Some(s), None) => qp = qp.search(s),
            (None, Some(0)) => return Err(PyValueError::new_err("top_k must be at least 1")),
            (None, Some(k)) => {
                qp = qp.search(SearchMethod::TopK {
                    k,
                    beam: k.max(100),
                })
            }
            (None, None) => {}
        }
        let m = &self.model;
        let r = py
            .allow_threads(|| m.query(&target, &qp, extrapolate))
            .map_err(robot_err)?;
        let sols = PyList::empty(py);
        for s in &r.solutions {
            let d = PyDict::new(py);
            d.set_item("q", convert::values(py, s.q.clone()))?;
            d.set_item("cost", s.parts.cost)?;
            d.set_item("position_error", s.parts.position_error)?;
            d.set_item("orientation_error", s.parts.orientation_error)?;
            d.set_item("clearance", clearance(s.parts.clearance))?;
            d.set_item("initial_q", convert::values(py, s.initial_q.clone()))?;
            d.set_item("initial_cost", s.initial_cost)?;
            sols.append(d)?;
        }
        let rep = &r.report;
        let out = PyDict::new(py);
        out.set_item("solutions", sols)?;
        out.set_item(
            "query_seconds",
            rep.condition_seconds + rep.search_seconds + rep.rescore_seconds,
        )?;
        out.set_item("refine_seconds", rep.refine_seconds)?;
        out.set_item("candidates", rep.candidates)?;
        out.set_item("extrapolated", r.extrapolated)?;
        out.set_item("target", target)?;
        Ok(out)
    }
    /// Table 4.1's protocol, as `tt ik eval`: `cases` test targets (planar arms: tips of
    /// random collision-free configurations; 3-D robots: random points of the box at least
    /// 8 cm from every obstacle), and for each `N` of `samples` the best of `N` uniform
    /// candidates and, for each `alpha`, of `N` TTGO samples, the best `refine_best`
    /// refined, scored on the exact cost; success: cost <= `threshold` (default 0.25, planar
    /// arms 0.02). Returns the `--json` dict: `rows` of {`method`, `alpha`, `samples`,
    /// `success`, `refined_success`, `c_i`, `c_f`, `ms_per_query`, `authors_success`}
    /// (`authors_success`: the authors' scoring, cost <= 0.33 over the cases either method
    /// solved, `{ttgo, uniform}`, 3-D robots' TTGO rows only), `cases`, `threshold`,
    /// `density`, `seconds`.
    #[pyo3(signature = (cases=100, alphas=vec![0.9, 0.75, 0.5, 0.0], samples=vec![1, 10, 100, 1000], refine_best=1, threshold=None, seed=0, density="squared"))]
    #[allow(clippy::too_many_arguments)]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        cases: usize,
        alphas: Vec<f64>,
        samples: Vec<usize>,
        refine_best: usize,
        threshold: Option<f64>,
        seed: u64,
        density: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let m = &self.model;
        let planar = m.problem.robot.planar;
        let threshold = threshold.unwrap_or(if planar { 0.02 } else { 0.25 });
        let params = super::eval::params(
            cases,
            alphas,
            samples,
            refine_best,
            threshold,
            seed,
            robotics::robot::pipeline::ik_local_params(),
            density,
        )?;
        super::eval::run(py, &m.model, &m.problem, planar, &params, density, || {
            robotics::robot::pipeline::test_targets(
                &m.problem,
                &m.spec.task_box,
                cases,
                seed,
                cases.saturating_mul(1000),
            )
            .map(Some)
        })
    }

    /// The robot (with the tip and joint limits the model was trained with).
    #[getter]
    fn robot(&self) -> PyRobot {
        let s = &self.model.spec;
        PyRobot::from_parts(
            self.model.problem.robot.clone(),
            s.urdf.clone(),
            s.joint_limits.clone(),
            s.tip.clone(),
        )
    }
    /// The task box: `(lo, hi)` per target coordinate.
    #[getter]
    fn task_box(&self) -> Vec<(f64, f64)> {
        self.model.spec.task_box.clone()
    }
    /// The scene's name (a built-in name or the file's path).
    #[getter]
    fn scene_name(&self) -> &str {
        &self.model.spec.scene_name
    }
    /// The scene as the dict of `tt robot scene --json`.
    #[getter]
    fn scene<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        scene_dict(py, &self.model.problem.scene)
    }
    /// The desired tip orientation `[w, x, y, z]` (`None`: free).
    #[getter]
    fn orientation(&self) -> Option<Vec<f64>> {
        self.model.spec.orientation.map(|q| q.to_vec())
    }
    /// The world axis about which the orientation is free (`None`: fixed or free).
    #[getter]
    fn free_axis(&self) -> Option<Vec<f64>> {
        match self.model.problem.orientation {
            Orientation::FreeAxis(_, a) => Some(a.to_vec()),
            _ => None,
        }
    }
    /// Coordinates of a target.
    #[getter]
    fn task_dims(&self) -> usize {
        self.model.problem.task_dims()
    }
    /// The TT ranks of the model.
    #[getter]
    fn ranks(&self) -> Vec<usize> {
        self.model.model.tt().ranks().to_vec()
    }
    /// The density model as a `TT` over (target, q).
    #[getter]
    fn tt(&self) -> PyTT {
        PyTT::new(self.model.model.function().clone())
    }
    /// The build's report, with the keys of `tt ik train --json` (`output`, `seconds`,
    /// `ranks`, `evaluations`, `model_error`, `robot`, `tip`, `dims`) and `text` (for
    /// people); `None` for a loaded model.
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(info) = &self.info else {
            return Ok(None);
        };
        let d = info.dict(py, &self.model.model)?;
        d.set_item("robot", &self.model.problem.robot.name)?;
        d.set_item("tip", &self.model.problem.robot.tip)?;
        Ok(Some(d))
    }
    /// Write the model (a `.ttm` file that `tt ik query` and `load_ik` read).
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.allow_threads(|| self.model.save(&path))
            .map_err(robot_err)
    }
    fn __repr__(&self) -> String {
        format!(
            "IkModel(robot='{}', tip='{}', task_box={}, ranks={:?})",
            self.model.problem.robot.name,
            self.model.problem.robot.tip,
            robotics::robot::pipeline::fmt_box(&self.model.spec.task_box),
            self.model.model.tt().ranks()
        )
    }
}
