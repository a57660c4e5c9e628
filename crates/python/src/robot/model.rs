//! `Robot` (a serial chain with FK and the geometric Jacobian) and `scene`.

use super::robot_err;
use crate::convert;
use crate::tt::RELEASE_ROWS;
use numpy::PyArrayMethods;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use robotics::robot::geometry::ShapeJson;
use robotics::robot::transform::quaternion_of;
use robotics::robot::{Kinematics, Robot, Scene, BUILTIN_ROBOTS};
use std::collections::HashMap;

/// A robot: the chain from its root link to a tip link, with what a model file needs to
/// load it again (the URDF text, the user's joint limits and tip).
#[pyclass(name = "Robot", module = "tensortrain.robot", frozen)]
pub struct PyRobot {
    pub(crate) robot: Robot,
    kin: Kinematics,
    /// The URDF text of a robot read from a file (`None` for built-ins).
    pub(crate) urdf: Option<String>,
    /// Joint limits given by the user.
    pub(crate) limits: Vec<(String, f64, f64)>,
    /// The tip the user asked for (`None`: the robot's default).
    pub(crate) tip_arg: Option<String>,
}

impl PyRobot {
    /// A robot from its parts.
    pub(crate) fn from_parts(
        robot: Robot,
        urdf: Option<String>,
        limits: Vec<(String, f64, f64)>,
        tip_arg: Option<String>,
    ) -> PyRobot {
        PyRobot {
            kin: Kinematics::new(&robot),
            robot,
            urdf,
            limits,
            tip_arg,
        }
    }

    /// A built-in robot or a URDF file, as `tt --robot NAME --tip TIP --joint-limits ..`.
    pub(crate) fn load(
        name: &str,
        tip: Option<String>,
        limits: Vec<(String, f64, f64)>,
    ) -> PyResult<PyRobot> {
        if BUILTIN_ROBOTS.contains(&name) {
            if !limits.is_empty() {
                return Err(PyValueError::new_err(
                    "joint_limits can only be given for a robot loaded from a URDF file",
                ));
            }
            let r = Robot::builtin(name, tip.as_deref()).map_err(robot_err)?;
            return Ok(PyRobot::from_parts(r, None, limits, tip));
        }
        let p = std::path::Path::new(name);
        if !p.exists() {
            if name.ends_with(".urdf") || name.contains(std::path::MAIN_SEPARATOR) {
                return Err(PyFileNotFoundError::new_err(format!(
                    "URDF file {name} does not exist"
                )));
            }
            // An unknown name: the library's error lists the built-ins.
            let r = Robot::builtin(name, tip.as_deref()).map_err(robot_err)?;
            return Ok(PyRobot::from_parts(r, None, limits, tip));
        }
        let text = std::fs::read_to_string(p)
            .map_err(|e| PyOSError::new_err(format!("cannot read URDF file {name}: {e}")))?;
        let map: HashMap<String, (f64, f64)> = limits
            .iter()
            .map(|(n, lo, hi)| (n.clone(), (*lo, *hi)))
            .collect();
        let mut r = Robot::from_urdf_str(&text, name, tip.as_deref(), &map).map_err(robot_err)?;
        r.source = name.to_string();
        Ok(PyRobot::from_parts(r, Some(text), limits, tip))
    }

    /// A copy (pyclasses are not `Clone`: the kinematics are rebuilt).
    pub(crate) fn duplicate(&self) -> PyRobot {
        PyRobot::from_parts(
            self.robot.clone(),
            self.urdf.clone(),
            self.limits.clone(),
            self.tip_arg.clone(),
        )
    }

    /// A robot argument: a `Robot`, or a name or URDF path with the default tip.
    pub(crate) fn from_arg(obj: &Bound<'_, PyAny>) -> PyResult<PyRobot> {
        if let Ok(r) = obj.downcast::<PyRobot>() {
            return Ok(r.get().duplicate());
        }
        match obj.extract::<std::path::PathBuf>() {
            Ok(p) => PyRobot::load(&p.to_string_lossy(), None, vec![]),
            Err(_) => Err(PyTypeError::new_err(
                "robot: expected a tensortrain.robot.Robot, a built-in name or a URDF path",
            )),
        }
    }

    /// Configurations `q` as a checked row-major batch (finite values), with its row count
    /// and whether it was one configuration.
    fn configs(&self, q: &Bound<'_, PyAny>) -> PyResult<(Vec<f64>, usize, bool)> {
        let n = self.robot.dof();
        let pts = convert::points(q, n, "q")?;
        let data = pts.data().into_owned();
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "q: joint {} is {} (configuration {})",
                self.robot.joints[i % n].name,
                data[i],
                i / n
            )));
        }
        Ok((data, pts.rows, pts.single))
    }
}

/// Run `f` on `rows` rows, the GIL released for large batches.
fn maybe_released<T: Send>(py: Python<'_>, rows: usize, f: impl FnOnce() -> T + Send) -> T {
    if rows >= RELEASE_ROWS {
        py.allow_threads(f)
    } else {
        f()
    }
}

#[pymethods]
impl PyRobot {
    /// A built-in robot (`panda`, `ur10`, `planar2`..`planar7`) or a URDF file; `tip`: the
    /// tip link (default: the robot's; for a URDF the end of its longest chain);
    /// `joint_limits`: `{joint name: (lo, hi)}` for a URDF file (needed for joints whose URDF
    /// has no limits; overrides the file's).
    #[new]
    #[pyo3(signature = (name, tip=None, joint_limits=None))]
    fn new(
        name: std::path::PathBuf,
        tip: Option<String>,
        joint_limits: Option<HashMap<String, (f64, f64)>>,
    ) -> PyResult<PyRobot> {
        let mut limits: Vec<(String, f64, f64)> = joint_limits
            .unwrap_or_default()
            .into_iter()
            .map(|(n, (lo, hi))| (n, lo, hi))
            .collect();
        limits.sort_by(|a, b| a.0.cmp(&b.0));
        for (n, lo, hi) in &limits {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(PyValueError::new_err(format!(
                    "joint_limits: {n} = ({lo}, {hi}) is empty, inverted or not finite"
                )));
            }
        }
        PyRobot::load(&name.to_string_lossy(), tip, limits)
    }
    /// The robot's name (the URDF's, or the built-in's).
    #[getter]
    fn name(&self) -> &str {
        &self.robot.name
    }
    /// Where it came from: a built-in name or the URDF path.
    #[getter]
    fn source(&self) -> &str {
        &self.robot.source
    }
    /// The root link.
    #[getter]
    fn root(&self) -> &str {
        &self.robot.root
    }
    /// The tip link.
    #[getter]
    fn tip(&self) -> &str {
        &self.robot.tip
    }
    /// The moving joints from the root to the tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.robot.joints.iter().map(|j| j.name.clone()).collect()
    }
    /// Joint types: `'revolute'`, `'continuous'` or `'prismatic'`.
    #[getter]
    fn joint_types(&self) -> Vec<String> {
        self.robot
            .joints
            .iter()
            .map(|j| format!("{:?}", j.kind).to_lowercase())
            .collect()
    }
    /// Lower joint limits `(dof,)`.
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        convert::values(py, self.robot.limits().0)
    }
    /// Upper joint limits `(dof,)`.
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        convert::values(py, self.robot.limits().1)
    }
    /// Number of moving joints.
    #[getter]
    fn dof(&self) -> usize {
        self.robot.dof()
    }
    /// Whether the robot moves in the plane `z = 0` (targets are `[x, y]`).
    #[getter]
    fn planar(&self) -> bool {
        self.robot.planar
    }
    /// Coordinates of a target: 2 for planar arms, 3 otherwise.
    #[getter]
    fn task_dims(&self) -> usize {
        if self.robot.planar {
            2
        } else {
            3
        }
    }
    /// The tip pose at `q`: for one configuration `(dof,)` a dict with `position` `(3,)`,
    /// `quaternion` `(4,)` `[w, x, y, z]` and `rotation` `(3, 3)` (`tt robot fk --json`);
    /// for a batch `(n, dof)` the same keys with arrays `(n, 3)`, `(n, 4)`, `(n, 3, 3)`.
    /// Configurations outside the joint limits are evaluated as given and flagged:
    /// `within_limits` (a bool, or an `(n,)` bool array), and for one configuration
    /// `outside_limits` (the CLI's strings, `"joint = value outside [lo, hi]"`); `tip` names
    /// the tip link.
    fn fk<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let (data, rows, single) = self.configs(q)?;
        let n = self.robot.dof().max(1);
        let (p, quat, rot) = maybe_released(py, rows, || {
            let mut p = Vec::with_capacity(3 * rows);
            let mut quat = Vec::with_capacity(4 * rows);
            let mut rot = Vec::with_capacity(9 * rows);
            for row in data.chunks(n).take(rows) {
                let t = self.kin.tip(row);
                p.extend_from_slice(&t.p);
                quat.extend_from_slice(&quaternion_of(&t.r));
                rot.extend(t.r.iter().flatten());
            }
            (p, quat, rot)
        });
        // Out-of-limit configurations are evaluated as given (as `tt robot fk`), and said so.
        let joints = &self.robot.joints;
        let outside = |row: &[f64]| -> Vec<String> {
            row.iter()
                .zip(joints)
                .filter(|(v, j)| !(j.lower..=j.upper).contains(*v))
                .map(|(v, j)| format!("{} = {v:?} outside [{}, {}]", j.name, j.lower, j.upper))
                .collect()
        };
        let d = PyDict::new(py);
        if single {
            d.set_item("position", convert::values(py, p))?;
            d.set_item("quaternion", convert::values(py, quat))?;
            d.set_item("rotation", convert::values(py, rot).reshape([3, 3])?)?;
            let out = outside(&data[..self.robot.dof()]);
            d.set_item("within_limits", out.is_empty())?;
            d.set_item("outside_limits", out)?;
            d.set_item("tip", &self.robot.tip)?;
        } else {
            d.set_item("position", convert::batch(py, p, 3)?)?;
            d.set_item("quaternion", convert::batch(py, quat, 4)?)?;
            d.set_item("rotation", convert::values(py, rot).reshape([rows, 3, 3])?)?;
            let within: Vec<bool> = data
                .chunks(n)
                .take(rows)
                .map(|row| outside(row).is_empty())
                .collect();
            d.set_item("within_limits", numpy::PyArray1::from_vec(py, within))?;
            d.set_item("tip", &self.robot.tip)?;
        }
        Ok(d)
    }
    /// The geometric Jacobian of the tip at `q`: `(6, dof)` for one configuration, `(n, 6,
    /// dof)` for a batch; rows 0-2 map joint velocities to the tip's linear velocity, rows
    /// 3-5 to its angular velocity, both in the root frame.
    fn jacobian<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let (data, rows, single) = self.configs(q)?;
        let n = self.robot.dof();
        let out = maybe_released(py, rows, || {
            let mut out = vec![0.0; rows * 6 * n];
            let mut frames = Vec::new();
            if n > 0 {
                for (row, o) in data.chunks(n).zip(out.chunks_mut(6 * n)) {
                    self.kin.tip_jacobian_into(row, &mut frames, o);
                }
            }
            out
        });
        let a = convert::values(py, out);
        Ok(if single {
            a.reshape([6, n])?.into_any()
        } else {
            a.reshape([rows, 6, n])?.into_any()
        })
    }
    fn __repr__(&self) -> String {
        format!(
            "Robot('{}', tip='{}', dof={})",
            self.robot.source,
            self.robot.tip,
            self.robot.dof()
        )
    }
}

/// A shape as the dict of the scene file schema.
fn shape_dict<'py>(py: Python<'py>, s: &ShapeJson) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match s {
        ShapeJson::Box {
            center,
            size,
            quaternion,
        } => {
            d.set_item("kind", "box")?;
            d.set_item("center", center.to_vec())?;
            d.set_item("size", size.to_vec())?;
            d.set_item("quaternion", quaternion.to_vec())?;
        }
        ShapeJson::Sphere { center, radius } => {
            d.set_item("kind", "sphere")?;
            d.set_item("center", center.to_vec())?;
            d.set_item("radius", radius)?;
        }
        ShapeJson::Capsule { a, b, radius } => {
            d.set_item("kind", "capsule")?;
            d.set_item("a", a.to_vec())?;
            d.set_item("b", b.to_vec())?;
            d.set_item("radius", radius)?;
        }
    }
    Ok(d)
}

/// A scene's shapes as a dict of the scene file schema (`tt robot scene --json`).
pub(crate) fn scene_dict<'py>(py: Python<'py>, s: &Scene) -> PyResult<Bound<'py, PyDict>> {
    let shapes = PyList::empty(py);
    for sh in &s.to_json().shapes {
        shapes.append(shape_dict(py, sh)?)?;
    }
    let d = PyDict::new(py);
    d.set_item("shapes", shapes)?;
    Ok(d)
}

/// The shapes of a built-in scene (`none`, `planar-obstacles`, `panda-shelf`) or a JSON scene
/// file, as the dict of `tt robot scene --json`: `{"shapes": [{"kind": "box" | "sphere" |
/// "capsule", ...}]}` (lists of floats, metres, in the robot's root frame).
#[pyfunction]
pub fn scene<'py>(py: Python<'py>, name: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    if name.is_none() || name.downcast::<PyDict>().is_ok() {
        return Err(PyTypeError::new_err(
            "scene: expected a built-in scene name or a JSON file's path",
        ));
    }
    let s = super::parse_scene(Some(name))?;
    scene_dict(py, &s)
}
