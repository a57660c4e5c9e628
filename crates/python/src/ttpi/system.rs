//! `System`: a built-in simulator with a batched, checked step.

use super::helpers::type_name;
use crate::convert;
use crate::rob_err;
use crate::tt::RELEASE_ROWS;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use robotics::ttpi::{step_checked, system_by_name, System};
use std::sync::Arc;
use tensortrain::Axis;

/// `(lo, hi)` arrays of the axes.
fn bounds<'py>(py: Python<'py>, axes: &[Axis]) -> (Bound<'py, PyAny>, Bound<'py, PyAny>) {
    let (lo, hi): (Vec<f64>, Vec<f64>) = axes.iter().map(|a| a.bounds()).unzip();
    (
        convert::values(py, lo).into_any(),
        convert::values(py, hi).into_any(),
    )
}

/// A system parameter's text as an int, a float or the text itself.
fn param_value<'py>(py: Python<'py>, v: &str) -> PyResult<Bound<'py, PyAny>> {
    Ok(if let Ok(i) = v.parse::<i64>() {
        i.into_pyobject(py)?.into_any()
    } else if let Ok(f) = v.parse::<f64>() {
        f.into_pyobject(py)?.into_any()
    } else {
        v.into_pyobject(py)?.into_any()
    })
}

/// A built-in system (a simulator with a batched step and a reward).
#[pyclass(name = "System", module = "tensortrain.ttpi", frozen)]
pub struct PySystem {
    pub(super) sys: Arc<dyn System>,
}

#[pymethods]
impl PySystem {
    /// The built-in system `name` (see `systems()`); `hard-move` takes `actuators=` (1 to 32,
    /// default 8), the others take no parameters.
    #[new]
    #[pyo3(signature = (name, **params))]
    fn new(name: &str, params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut actuators = None;
        if let Some(kw) = params {
            for (k, v) in kw.iter() {
                let k: String = k.extract()?;
                match k.as_str() {
                    "actuators" if v.is_none() => {}
                    "actuators" => {
                        let n: i64 = v.extract().map_err(|_| {
                            PyTypeError::new_err(format!(
                                "System: actuators must be an int, got {}",
                                type_name(&v)
                            ))
                        })?;
                        // Out of range counts are the library's error; negative ones too.
                        actuators = Some(usize::try_from(n).unwrap_or(0));
                    }
                    _ => {
                        return Err(PyTypeError::new_err(format!(
                            "System() got an unexpected keyword argument '{k}' (the only system parameter is actuators=, of hard-move)"
                        )))
                    }
                }
            }
        }
        let sys = system_by_name(name, actuators).map_err(rob_err)?;
        Ok(PySystem {
            sys: Arc::from(sys),
        })
    }

    /// The system's name (as `System(name)` takes it).
    #[getter]
    fn name(&self) -> &'static str {
        self.sys.name()
    }

    /// A short description, units included.
    #[getter]
    fn description(&self) -> String {
        self.sys.description()
    }

    /// The parameters a saved policy reproduces (`{'actuators': 8}` for hard-move).
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in self.sys.params() {
            d.set_item(k, param_value(py, &v)?)?;
        }
        Ok(d)
    }

    /// Names of the state coordinates, with units.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.sys.state_names()
    }

    /// Names of the action coordinates, with units.
    #[getter]
    fn action_names(&self) -> Vec<String> {
        self.sys.action_names()
    }

    /// `(lo, hi)`: the state domain's box, two `(ds,)` arrays.
    #[getter]
    fn state_bounds<'py>(&self, py: Python<'py>) -> (Bound<'py, PyAny>, Bound<'py, PyAny>) {
        bounds(py, self.sys.state_axes())
    }

    /// `(lo, hi)`: the action domain's box, two `(da,)` arrays.
    #[getter]
    fn action_bounds<'py>(&self, py: Python<'py>) -> (Bound<'py, PyAny>, Bound<'py, PyAny>) {
        bounds(py, self.sys.action_axes())
    }

    /// The state axes with their default grids (`tensortrain.Axis`; discrete ones are
    /// categories).
    #[getter]
    fn state_axes(&self) -> Vec<crate::domain::PyAxis> {
        self.sys
            .state_axes()
            .iter()
            .cloned()
            .map(crate::domain::PyAxis)
            .collect()
    }

    /// The action axes with their default grids.
    #[getter]
    fn action_axes(&self) -> Vec<crate::domain::PyAxis> {
        self.sys
            .action_axes()
            .iter()
            .cloned()
            .map(crate::domain::PyAxis)
            .collect()
    }

    /// Number of state coordinates.
    #[getter]
    fn state_dims(&self) -> usize {
        self.sys.state_axes().len()
    }

    /// Number of action coordinates.
    #[getter]
    fn action_dims(&self) -> usize {
        self.sys.action_axes().len()
    }

    /// Time step in seconds.
    #[getter]
    fn dt(&self) -> f64 {
        self.sys.dt()
    }

    /// Default rollout length of evaluations, in steps.
    #[getter]
    fn eval_steps(&self) -> usize {
        self.sys.eval_steps()
    }

    /// One step of the simulator for each row: `states (n, ds)` and `actions (n, da)` give
    /// `(next_states (n, ds), rewards (n,))`; a 1-D state and action give a 1-D next state
    /// and a float. Inputs are checked: wrong widths, different row counts, NaN or values
    /// outside the domain are a `ValueError` naming the row and coordinate.
    fn step<'py>(
        &self,
        py: Python<'py>,
        states: &Bound<'py, PyAny>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (ds, da) = (self.sys.state_axes().len(), self.sys.action_axes().len());
        let s = convert::points(states, ds, "states")?;
        let a = convert::points(actions, da, "actions")?;
        let (sd, ad) = (s.data(), a.data());
        let (sd, ad): (&[f64], &[f64]) = (&sd, &ad);
        let sys = &*self.sys;
        let (next, rewards) = if s.rows >= RELEASE_ROWS {
            py.allow_threads(|| step_checked(sys, sd, ad))
        } else {
            step_checked(sys, sd, ad)
        }
        .map_err(rob_err)?;
        if s.single && a.single {
            Ok((
                convert::values(py, next).into_any(),
                rewards[0].into_pyobject(py)?.into_any(),
            ))
        } else {
            Ok((
                convert::batch(py, next, ds)?,
                convert::values(py, rewards).into_any(),
            ))
        }
    }

    fn __repr__(&self) -> String {
        let params: String = self
            .sys
            .params()
            .iter()
            .map(|(k, v)| format!(", {k}={v}"))
            .collect();
        format!("System('{}'{params})", self.sys.name())
    }
}
