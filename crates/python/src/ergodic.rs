//! Ergodic control from Python: `ergodic.Controller(density, lo, hi, ...)`, `step(state)`.
//!
//! The reference density is a `TT` (a function on a domain that contains the box, evaluated
//! with its own interpolation: `with_interp('cubic')` for smooth densities, whose commands then
//! agree with the mixture's to the interpolation error; a box beyond the domain is a
//! `ValueError`) or a Gaussian mixture given as `gmm=(weights, means, covariances)` (`(c,)`, `(c, d)`, `(c, d, d)`).
//! States are position vectors of length `d` (first-order dynamics: `step` returns the
//! velocity command, of norm `u_max`), or position then velocity (`2 d` numbers) with
//! `second_order=damping` (`step` returns the acceleration); `simulate(start, steps)` returns
//! the states `(steps + 1, state length)`, the commands `(steps, d)` and the ergodic metric
//! over time.

use crate::convert;
use crate::rob_err as err;
use crate::tt::PyTT;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use robotics::ergodic::{
    fourier_coefficients, Basis, CoefficientParams, Dynamics, ErgodicController, ErgodicParams,
};
use tensortrain::func::BatchFn;
use tensortrain::gmm::{Gaussian, Gmm};

/// `(weights, means, covariances)` of a Gaussian mixture.
type GmmArgs = (Vec<f64>, Vec<Vec<f64>>, Vec<Vec<Vec<f64>>>);

/// An ergodic controller (thesis chapter 3) that covers a reference density.
#[pyclass(name = "Controller", module = "tensortrain.ergodic")]
pub struct PyController {
    c: ErgodicController,
    /// Dimension of the box (the command's length).
    d: usize,
    /// Length of a state: `d` (first order) or `2 d` (second order: position, velocity).
    sl: usize,
}

/// A Gaussian mixture from numpy-like weights, means and covariances.
fn gmm(w: Vec<f64>, means: Vec<Vec<f64>>, covs: Vec<Vec<Vec<f64>>>) -> PyResult<Gmm> {
    let comps = means
        .into_iter()
        .zip(covs)
        .map(|(m, c)| Gaussian::new(m, c.into_iter().flatten().collect()))
        .collect::<tensortrain::Result<Vec<_>>>()
        .map_err(crate::to_py_err)?;
    Gmm::new(w, comps).map_err(crate::to_py_err)
}

#[pymethods]
impl PyController {
    /// A controller on the box `[lo, hi]` (lists of `d` floats) for `density` (a `TT` whose
    /// domain contains the box, evaluated with its interpolation; cubic for smooth densities) or
    /// `gmm=(weights, means, covariances)`, with `basis_size` cosines per axis.
    /// `second_order=damping` drives an acceleration-controlled point mass instead (`x'' =
    /// -u_max b/|b| - damping v`): states are then position and velocity (`2 d` numbers), the
    /// command an acceleration.
    #[new]
    #[pyo3(signature = (lo, hi, density=None, gmm=None, basis_size=10, u_max=None, dt=None, max_rank=None, second_order=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        lo: Vec<f64>,
        hi: Vec<f64>,
        density: Option<PyRef<'_, PyTT>>,
        gmm: Option<GmmArgs>,
        basis_size: usize,
        u_max: Option<f64>,
        dt: Option<f64>,
        max_rank: Option<usize>,
        second_order: Option<f64>,
    ) -> PyResult<Self> {
        let d = lo.len();
        let basis = Basis::new(lo, hi, basis_size).map_err(err)?;
        let cp = CoefficientParams::for_basis(basis_size);
        let mixture;
        let f: &dyn BatchFn = match (&density, gmm) {
            (Some(t), None) => &t.f,
            (None, Some((w, m, c))) => {
                mixture = self::gmm(w, m, c)?;
                &mixture
            }
            _ => {
                return Err(PyTypeError::new_err(
                    "ergodic.Controller: give exactly one of density= (a TT) or gmm=(weights, means, covariances)",
                ))
            }
        };
        let mut params = ErgodicParams::default();
        if let Some(u) = u_max {
            params.u_max = u;
        }
        if let Some(t) = dt {
            params.dt = t;
        }
        if let Some(r) = max_rank {
            params.max_rank = r;
        }
        if let Some(damping) = second_order {
            params.dynamics = Dynamics::SecondOrder { damping };
        }
        let sl = params.state_len(d);
        let c = py
            .allow_threads(|| {
                let (coeffs, _) = fourier_coefficients(f, &basis, &cp)?;
                ErgodicController::new(&coeffs, &params)
            })
            .map_err(err)?;
        Ok(PyController { c, d, sl })
    }

    /// One control step from `state` (length `d`): updates the time-averaged statistics and
    /// returns the command (a velocity of norm `u_max`).
    fn step<'py>(&mut self, py: Python<'py>, state: Vec<f64>) -> PyResult<Bound<'py, PyAny>> {
        let mut cmd = vec![0.0; self.d];
        self.c.step(&state, &mut cmd).map_err(err)?;
        Ok(convert::values(py, cmd).into_any())
    }

    /// The state after one step of the dynamics under `command` (clamped to the box).
    fn advance<'py>(
        &self,
        py: Python<'py>,
        mut state: Vec<f64>,
        command: Vec<f64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        if state.len() != self.sl || command.len() != self.d {
            return Err(PyValueError::new_err(format!(
                "advance: the state needs {} numbers and the command {}, got {} and {}",
                self.sl,
                self.d,
                state.len(),
                command.len()
            )));
        }
        self.c.advance(&mut state, &command);
        Ok(convert::values(py, state).into_any())
    }

    /// Run `steps` closed-loop steps from `start`: a dict with `states` `(steps + 1, d)`,
    /// `commands` `(steps, d)`, `metric_steps` and `metric`.
    fn simulate<'py>(
        &mut self,
        py: Python<'py>,
        start: Vec<f64>,
        steps: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let c = &mut self.c;
        let t = py
            .allow_threads(|| c.simulate(&start, steps))
            .map_err(err)?;
        let out = PyDict::new(py);
        out.set_item("states", convert::batch(py, t.states, t.state_len)?)?;
        out.set_item("commands", convert::batch(py, t.commands, self.d)?)?;
        out.set_item("metric_steps", t.metric_steps)?;
        out.set_item("metric", convert::values(py, t.metric))?;
        Ok(out)
    }

    /// The ergodic metric of the steps so far.
    #[getter]
    fn metric(&self) -> f64 {
        self.c.metric()
    }

    /// Steps taken since the start or the last `reset`.
    #[getter]
    fn steps(&self) -> usize {
        self.c.steps()
    }

    /// Forget the steps taken.
    fn reset(&mut self) {
        self.c.reset();
    }
}
