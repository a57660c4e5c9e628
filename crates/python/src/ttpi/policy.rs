//! `Policy` (act, save) and `load`, `systems`.

use super::helpers::{check_ttm, file_err, input_err};
use super::system::PySystem;
use crate::convert;
use crate::tt::{PyTT, RELEASE_ROWS};
use pyo3::prelude::*;
use robotics::ttpi::{Policy, System, SYSTEM_NAMES};
use std::path::PathBuf;
use std::sync::Arc;

/// A feedback policy `argmax_a A(s, a)` of an advantage TT, with the system it was trained for.
#[pyclass(name = "Policy", module = "tensortrain.ttpi")]
pub struct PyPolicy {
    pub(super) policy: Policy,
    pub(super) sys: Arc<dyn System>,
}

#[pymethods]
impl PyPolicy {
    /// The action and the model's value `A(s, a)` for a state: a 1-D `(ds,)` state gives
    /// `(action (da,), value float)`, a batch `(n, ds)` gives `(actions (n, da), values (n,))`
    /// (the same actions row by row). Actions are nodes of the action grid (between them on
    /// continuous axes with `refine = True`). States outside the domain, NaN or of the wrong
    /// width are a `ValueError`.
    fn act<'py>(
        &self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let ds = self.policy.state_dim();
        let pts = convert::points(state, ds, "state")?;
        let data = pts.data();
        let data: &[f64] = &data;
        let p = &self.policy;
        if pts.single {
            let (a, v) = p
                .try_act(data)
                .map_err(|e| input_err(e, "state", &*self.sys))?;
            return Ok((
                convert::values(py, a).into_any(),
                v.into_pyobject(py)?.into_any(),
            ));
        }
        let (a, v) = if pts.rows >= RELEASE_ROWS {
            py.allow_threads(|| p.try_act_batch(data))
        } else {
            p.try_act_batch(data)
        }
        .map_err(|e| input_err(e, "state", &*self.sys))?;
        Ok((
            convert::batch(py, a, p.action_dim())?,
            convert::values(py, v).into_any(),
        ))
    }

    /// The system the policy was trained for.
    #[getter]
    fn system(&self) -> PySystem {
        PySystem {
            sys: self.sys.clone(),
        }
    }

    /// Number of state coordinates.
    #[getter]
    fn state_dims(&self) -> usize {
        self.policy.state_dim()
    }

    /// Number of action coordinates.
    #[getter]
    fn action_dims(&self) -> usize {
        self.policy.action_dim()
    }

    /// Beam width of the search over the action axes.
    #[getter]
    fn beam(&self) -> usize {
        self.policy.beam()
    }

    /// Whether continuous actions are refined between grid nodes (coordinate ascent on the
    /// advantage's cubic interpolant; never worse than the grid action by the model). Off by
    /// default: grid actions, as in training.
    #[getter]
    fn get_refine(&self) -> bool {
        self.policy.refines()
    }

    #[setter]
    fn set_refine(&mut self, on: bool) {
        self.policy.set_refine(on);
    }

    /// The advantage `A(s, a)` as a `TT` over the state axes followed by the action axes
    /// (cubic interpolation).
    #[getter]
    fn advantage(&self) -> PyTT {
        PyTT::new(self.policy.model().clone())
    }

    /// Write the policy (a `.ttm` file with the system's name and parameters, the state
    /// dimension and the beam; `load` reads it back). Not a checkpoint: `train(...,
    /// resume=True)` continues from the file that `train(output=...)` writes.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        check_ttm(&path, "save")?;
        let (p, sys) = (&self.policy, &*self.sys);
        py.allow_threads(|| p.save(sys, &path))
            .map_err(|e| file_err(e, &path, "a policy file"))
    }

    fn __repr__(&self) -> String {
        format!(
            "Policy(system='{}', state_dims={}, action_dims={}, beam={}, ranks={:?}, refine={})",
            self.sys.name(),
            self.policy.state_dim(),
            self.policy.action_dim(),
            self.policy.beam(),
            self.policy.model().ranks(),
            if self.policy.refines() {
                "True"
            } else {
                "False"
            }
        )
    }
}

/// The names of the built-in systems.
#[pyfunction]
pub(super) fn systems() -> Vec<&'static str> {
    SYSTEM_NAMES.to_vec()
}

/// A saved policy (a `.ttm` file from `Policy.save` or the checkpoint `train(output=...)`
/// writes) with its system (`policy.system`), found by the name and parameters in the file.
/// A file that is not a TTPI policy is a `ValueError`, an unreadable or corrupt one an
/// `OSError`.
#[pyfunction]
pub(super) fn load(py: Python<'_>, path: PathBuf) -> PyResult<PyPolicy> {
    let (policy, sys) = py
        .allow_threads(|| Policy::load(&path))
        .map_err(|e| file_err(e, &path, "a policy"))?;
    Ok(PyPolicy {
        policy,
        sys: Arc::from(sys),
    })
}
