//! Robots, IK and motion planning with TTGO from Python (thesis 4.5): the submodule
//! `_tensortrain.robot` (named `tensortrain.robot`), re-exported by the package's
//! `tensortrain.robot`.
//!
//! `Robot(name_or_urdf, tip=None, joint_limits=None)` is a serial chain (the built-ins
//! `panda`, `ur10`, `planar2`..`planar7`, or a URDF file) with forward kinematics and the
//! geometric Jacobian; `train_ik` / `load_ik` give an `IkModel` (the model of `tt ik train`,
//! the same file format), `train_plan` / `load_plan` a `PlanModel` (`tt plan train`);
//! `scene(name_or_path)` is a scene's shapes. The builds and queries are the library's
//! (`robotics::robot::pipeline::IkModel`, `robotics::robot::plan::PlanModel`) with the
//! defaults of the CLI, so a model trained here answers `tt ik query` and vice versa.
//!
//! # Data layout
//!
//! - Joint configurations are `(n, dof)` `float64` arrays, one row per configuration, in the
//!   order of `joint_names` (rad, or m for prismatic joints); a 1-D `(dof,)` array is one
//!   configuration and is answered without the batch axis. Inputs go through
//!   `convert::points` (any lossless dtype; C-contiguous `float64` read in place).
//! - Poses are in the robot's root frame, metres: `position (3,)`, `quaternion (4,)` as
//!   `[w, x, y, z]`, `rotation (3, 3)` row-major (`R[i][j]`), as `tt robot fk --json`; batches
//!   add a leading axis. Jacobians are `(6, dof)`: rows 0-2 the tip's linear velocity, rows
//!   3-5 its angular velocity, both in the root frame.
//! - Targets are `[x, y]` for planar arms and `[x, y, z]` otherwise; task boxes are lists of
//!   `(lo, hi)` pairs. Query results are dicts with the keys of `tt ik query --json` and
//!   `tt plan query --json` (arrays for configurations and trajectories; a plan's trajectory
//!   is `(T, dof)`).
//!
//! # Threads and Ctrl-C
//!
//! Builds, queries, loads and saves release the GIL (FK and Jacobians of batches of at least
//! [`crate::tt::RELEASE_ROWS`] rows too). The crosses of a build take it back at each
//! progress event to check for Ctrl-C (`KeyboardInterrupt`) and call `progress`.
//!
//! # Errors
//!
//! `ValueError` for unusable input (a configuration of the wrong length or with NaN, an
//! unknown robot, scene or tip, a target outside the task box, a file that is a model of
//! another kind, invalid parameters), `OSError` for unreadable or corrupt files
//! (`FileNotFoundError` for a missing URDF), `RuntimeError` for the rest.
//!
//! # Files
//!
//! [`model`] (`Robot`, `scene`), [`ik`] (`IkModel`, `train_ik`, `load_ik`), [`plan`]
//! (`PlanModel`, `train_plan`, `load_plan`); here: errors and the arguments they share.

mod eval;
mod ik;
mod model;
mod plan;

use crate::cross::Pending;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use robotics::robot::{Orientation, Scene};

/// Largest `seeds` of a build (as `tt ik train --seeds` and `tt plan train --seeds`).
const MAX_SEEDS: usize = 100_000;

/// Add the classes and functions to the `robot` submodule.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<model::PyRobot>()?;
    m.add_class::<ik::PyIkModel>()?;
    m.add_class::<plan::PyPlanModel>()?;
    m.add_function(wrap_pyfunction!(model::scene, m)?)?;
    m.add_function(wrap_pyfunction!(ik::train_ik, m)?)?;
    m.add_function(wrap_pyfunction!(ik::load_ik, m)?)?;
    m.add_function(wrap_pyfunction!(plan::train_plan, m)?)?;
    m.add_function(wrap_pyfunction!(plan::load_plan, m)?)?;
    m.add("BUILTIN_ROBOTS", robotics::robot::BUILTIN_ROBOTS.to_vec())?;
    m.add(
        "BUILTIN_SCENES",
        robotics::robot::geometry::BUILTIN_SCENES.to_vec(),
    )?;
    Ok(())
}

/// The Python exception for an error of the robot code: a robot, scene or task that cannot
/// be used (`robotics::Error::Robot`: an unknown name, a target outside the box, a model of
/// another kind) is a `ValueError`; the rest as [`crate::rob_err`]. The CLI's flags in the
/// library's remedies are said as the Python keywords.
fn robot_err(e: robotics::Error) -> PyErr {
    match e {
        robotics::Error::Robot(msg) => PyValueError::new_err(crate::python_words(&msg)),
        e => crate::rob_err(e),
    }
}

/// The error of loading the `what` model `path`: the library's, its file errors naming the
/// file (a missing one as `FileNotFoundError`).
fn load_err(e: robotics::Error, what: &str, path: &std::path::Path) -> PyErr {
    let msg = format!("cannot load the {what} model '{}': {e}", path.display());
    match e {
        robotics::Error::Tt(tensortrain::Error::Io(io))
            if io.kind() == std::io::ErrorKind::NotFound =>
        {
            PyFileNotFoundError::new_err(msg)
        }
        robotics::Error::Tt(tensortrain::Error::Io(_) | tensortrain::Error::Format(_)) => {
            PyOSError::new_err(msg)
        }
        e => robot_err(e),
    }
}

/// Run `f` with the GIL released; a Python error (Ctrl-C, a progress callback's exception)
/// parked in `pending` wins over its result.
fn run_released<T: Send>(
    py: Python<'_>,
    pending: &Pending,
    f: impl FnOnce() -> robotics::Result<T> + Send,
) -> PyResult<T> {
    let r = py.allow_threads(f);
    if let Some(e) = pending.take() {
        return Err(e);
    }
    r.map_err(robot_err)
}

/// A `scene` argument: `None` (no obstacles), a built-in name or JSON file, or a dict of the
/// scene file schema (`{"shapes": [...]}`).
pub(crate) fn parse_scene(scene: Option<&Bound<'_, PyAny>>) -> PyResult<Scene> {
    let Some(s) = scene else {
        return Scene::builtin("none").map_err(robot_err);
    };
    if let Ok(d) = s.downcast::<PyDict>() {
        let text: String = s
            .py()
            .import("json")?
            .call_method1("dumps", (d,))?
            .extract()?;
        return Scene::from_json_str(&text, "dict").map_err(robot_err);
    }
    if let Ok(p) = s.extract::<std::path::PathBuf>() {
        let name = p.to_string_lossy();
        // A file that exists is read here, so that an unreadable one is an OSError; a
        // name that is neither a built-in scene nor a file is the library's "unknown scene"
        // (a ValueError listing the built-in ones), unless it looks like a path.
        if robotics::robot::geometry::BUILTIN_SCENES.contains(&name.as_ref()) || !p.exists() {
            if !p.exists() && (name.ends_with(".json") || name.contains(std::path::MAIN_SEPARATOR))
            {
                return Err(PyFileNotFoundError::new_err(format!(
                    "scene: no such file '{name}' (a scene is None, a built-in name: {}, a JSON file or a dict)",
                    robotics::robot::geometry::BUILTIN_SCENES.join(", ")
                )));
            }
            return Scene::builtin(&name).map_err(robot_err);
        }
        let text = std::fs::read_to_string(&p).map_err(|e| {
            PyOSError::new_err(format!("scene: cannot read the scene file '{name}': {e}"))
        })?;
        return Scene::from_json_str(&text, &name).map_err(robot_err);
    }
    Err(PyTypeError::new_err(
        "scene: expected None, a built-in scene name, a JSON file or a dict {'shapes': [...]}",
    ))
}

/// `orientation` `[w, x, y, z]` (a unit quaternion) with an optional `free_axis` (`'x'`,
/// `'y'`, `'z'`); `None`: free (as `tt ik train --orientation --free-axis`).
fn parse_orientation(
    orientation: Option<Vec<f64>>,
    free_axis: Option<&str>,
) -> PyResult<Orientation> {
    let axis = match free_axis {
        None => None,
        Some("x") => Some([1.0, 0.0, 0.0]),
        Some("y") => Some([0.0, 1.0, 0.0]),
        Some("z") => Some([0.0, 0.0, 1.0]),
        Some(s) => {
            return Err(PyValueError::new_err(format!(
                "free_axis: expected 'x', 'y' or 'z', got {s:?}"
            )))
        }
    };
    let Some(v) = orientation else {
        if axis.is_some() {
            return Err(PyValueError::new_err(
                "free_axis needs an orientation [w, x, y, z] to be free about",
            ));
        }
        return Ok(Orientation::Free);
    };
    let q = <[f64; 4]>::try_from(v.as_slice()).map_err(|_| {
        PyValueError::new_err(format!(
            "orientation takes [w, x, y, z], got {} values",
            v.len()
        ))
    })?;
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if !(n.is_finite() && (n - 1.0).abs() < 1e-3) {
        return Err(PyValueError::new_err(format!(
            "orientation must be a unit quaternion [w, x, y, z], its norm is {n}"
        )));
    }
    Ok(Orientation::from_quaternion(q, axis))
}

/// A box argument (`what`): `(lo, hi)` pairs with `lo < hi`, finite, `want` of them (or any
/// number when `want` is `None`).
fn parse_box(b: Vec<(f64, f64)>, want: Option<usize>, what: &str) -> PyResult<Vec<(f64, f64)>> {
    for &(lo, hi) in &b {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(PyValueError::new_err(format!(
                "{what}: the range ({lo}, {hi}) is empty, inverted or not finite; give (lo, hi) \
                 with lo < hi"
            )));
        }
    }
    if let Some(k) = want {
        if b.len() != k {
            return Err(PyValueError::new_err(format!(
                "{what} has {} ranges but the robot takes {k}-D targets ({})",
                b.len(),
                if k == 2 {
                    "[(x0, x1), (y0, y1)]"
                } else {
                    "[(x0, x1), (y0, y1), (z0, z1)]"
                }
            )));
        }
    }
    Ok(b)
}

/// The density transform of `beta` (`P = exp(-beta C^2)`), as `--beta`; `None`: the robot's
/// default ([`robotics::robot::default_density_beta`]).
fn density_transform(
    beta: Option<f64>,
    robot: &robotics::robot::Robot,
) -> PyResult<tensortrain::ttgo::pipeline::Transform> {
    let beta = beta.unwrap_or_else(|| robotics::robot::default_density_beta(robot));
    if !(beta.is_finite() && beta > 0.0) {
        return Err(PyValueError::new_err(format!(
            "beta must be a positive number, got {beta}"
        )));
    }
    Ok(tensortrain::ttgo::pipeline::Transform::ExpNegSquared { beta: Some(beta) })
}

/// `seeds` checked against [`MAX_SEEDS`].
fn check_seeds(seeds: usize) -> PyResult<()> {
    if seeds > MAX_SEEDS {
        return Err(PyValueError::new_err(format!(
            "seeds={seeds} is more than {MAX_SEEDS}: each seed is a numerical-IK solve before \
             the cross; a few hundred cover a task box"
        )));
    }
    Ok(())
}

/// The sampling arguments of a query (`alpha`, `samples`), as `--alpha` and `--samples`:
/// given either, prioritized sampling with `alpha` (default 0.9) and `samples` (default
/// 100); `None` otherwise.
fn sampling(
    alpha: Option<f64>,
    samples: Option<usize>,
    seed: u64,
) -> PyResult<Option<tensortrain::ttgo::pipeline::SearchMethod>> {
    if alpha.is_none() && samples.is_none() {
        return Ok(None);
    }
    let alpha = alpha.unwrap_or(0.9);
    if !(0.0..1.0).contains(&alpha) {
        return Err(PyValueError::new_err(format!(
            "alpha must be in [0, 1), got {alpha}"
        )));
    }
    let samples = samples.unwrap_or(100);
    if samples == 0 {
        return Err(PyValueError::new_err("samples must be at least 1"));
    }
    Ok(Some(tensortrain::ttgo::pipeline::SearchMethod::Sample {
        alpha,
        samples,
        seed,
    }))
}

/// The density kind named `name` (`'squared'` or `'linear'`).
fn density_kind(name: &str) -> PyResult<tensortrain::sample::DensityKind> {
    match name {
        "squared" => Ok(tensortrain::sample::DensityKind::Squared),
        "linear" => Ok(tensortrain::sample::DensityKind::Linear),
        other => Err(PyValueError::new_err(format!(
            "density must be 'squared' or 'linear', got {other:?}"
        ))),
    }
}

/// A clearance for a dict: `None` where there is nothing to clear (infinite).
fn clearance(c: f64) -> Option<f64> {
    c.is_finite().then_some(c)
}

/// The common part of a training report: the keys of `tt ik train --json` and `tt plan
/// train --json` that every model has.
struct TrainInfo {
    output: Option<std::path::PathBuf>,
    seconds: f64,
    evaluations: usize,
    model_error: f64,
    text: String,
}

impl TrainInfo {
    /// What a build that took `seconds` and wrote `output` reported (its text in Python's
    /// words, [`crate::python_words`]).
    fn new(
        output: Option<std::path::PathBuf>,
        seconds: f64,
        report: &tensortrain::ttgo::pipeline::BuildReport,
    ) -> Self {
        TrainInfo {
            output,
            seconds,
            evaluations: report.cross_evals + report.seed_evals,
            model_error: report.model_error,
            text: crate::python_words(&report.to_string()),
        }
    }

    /// The report dict with the model's `ranks` and `dims`.
    fn dict<'py>(
        &self,
        py: Python<'py>,
        model: &tensortrain::ttgo::pipeline::TtgoModel,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item(
            "output",
            self.output.as_ref().map(|p| p.display().to_string()),
        )?;
        d.set_item("seconds", self.seconds)?;
        d.set_item("ranks", model.tt().ranks().to_vec())?;
        d.set_item("evaluations", self.evaluations)?;
        d.set_item("model_error", self.model_error)?;
        d.set_item("dims", model.function().ndim())?;
        d.set_item("text", &self.text)?;
        Ok(d)
    }
}
