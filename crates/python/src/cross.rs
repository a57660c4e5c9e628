//! `cross(f, domain, ...)`: TT-cross of a Python callable or an expression string.
//!
//! A callable receives whole batches: a fresh C-contiguous `(N, d)` `float64` array of
//! points (row-major, one row per point), and must return `N` values (any array-like that
//! converts to float64 `(N,)` or `(N, 1)`). The cross runs with the GIL released; each batch
//! takes it back to call `f`. The first exception `f` raises stops the run and is re-raised
//! as it was (with its traceback). Ctrl-C is checked before each batch and at each progress
//! event (`Python::check_signals`): the run stops and `KeyboardInterrupt` is raised.
//!
//! An expression string (the library's `func::expr` language, variables `x0 .. x{d-1}`) is
//! compiled and evaluated in Rust, with no Python in the loop.

use crate::convert;
use crate::domain::PyDomain;
use crate::tt::{Info, PyTT};
use crate::IntoPy;
use numpy::{PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::ops::ControlFlow;
use std::sync::{Arc, Mutex};
use tensortrain::cross::{CrossEvent, CrossParams, Method, Observer};
use tensortrain::func::expr::Expr;
use tensortrain::func::BatchFn;
use tensortrain::{Error, TtFunction};

/// The first Python error of a run, kept to be raised when the run returns.
#[derive(Default)]
pub(crate) struct Pending(Mutex<Option<PyErr>>);

impl Pending {
    pub(crate) fn set(&self, e: PyErr) {
        let mut g = self.0.lock().unwrap_or_else(|p| p.into_inner());
        if g.is_none() {
            *g = Some(e);
        }
    }
    pub(crate) fn is_set(&self) -> bool {
        self.0.lock().map(|g| g.is_some()).unwrap_or(true)
    }
    pub(crate) fn take(&self) -> Option<PyErr> {
        self.0.lock().unwrap_or_else(|p| p.into_inner()).take()
    }

    /// A run's event: check Ctrl-C and pass the dict `event` builds to the progress
    /// callback `cb`. `Break` once an error is kept (this one, from the callback or Ctrl-C,
    /// or an earlier one) or when the callback returned `False`; `None` or anything else
    /// goes on.
    pub(crate) fn event(
        &self,
        cb: Option<&Py<PyAny>>,
        event: impl for<'py> FnOnce(Python<'py>) -> PyResult<Bound<'py, PyDict>>,
    ) -> ControlFlow<()> {
        if self.is_set() {
            return ControlFlow::Break(());
        }
        let r = Python::with_gil(|py| -> PyResult<bool> {
            py.check_signals()?;
            let Some(cb) = cb else {
                return Ok(true);
            };
            let r = cb.bind(py).call1((event(py)?,))?;
            Ok(!matches!(r.downcast::<pyo3::types::PyBool>(), Ok(b) if !b.is_true()))
        });
        match r {
            Ok(true) => ControlFlow::Continue(()),
            Ok(false) => ControlFlow::Break(()),
            Err(e) => {
                self.set(e);
                ControlFlow::Break(())
            }
        }
    }
}

/// A Python callable as a batch function; its first error is kept in `pending`.
pub(crate) struct PyBatch {
    pub(crate) f: Py<PyAny>,
    pub(crate) d: usize,
    pub(crate) pending: Arc<Pending>,
}

impl PyBatch {
    fn call(&self, py: Python<'_>, x: &[f64], out: &mut [f64]) -> PyResult<()> {
        py.check_signals()?;
        let n = out.len();
        let arr = convert::batch(py, x.to_vec(), self.d)?;
        let r = self.f.bind(py).call1((arr,))?;
        let np = py.import("numpy")?;
        // numpy would drop the imaginary parts with only a warning.
        if np.call_method1("iscomplexobj", (&r,))?.is_truthy()? {
            return Err(PyTypeError::new_err(format!(
                "cross: f returned complex values for a batch of shape ({n}, {}); return real \
                 float64 values (e.g. np.real(y) or np.abs(y), whichever you mean)",
                self.d
            )));
        }
        let v = np.call_method1("asarray", (r, "float64")).map_err(|e| {
            PyTypeError::new_err(format!(
                "cross: f must return float64 values of shape ({n},) for a batch of shape \
                 ({n}, {}): {e}",
                self.d
            ))
        })?;
        let shape: Vec<usize> = v.getattr("shape")?.extract()?;
        if !(shape == [n] || shape == [n, 1]) {
            return Err(PyValueError::new_err(format!(
                "cross: f returned shape {shape:?} for a batch of shape ({n}, {}); expected ({n},)",
                self.d
            )));
        }
        let v = v.call_method1("reshape", (n,))?;
        let a = v.downcast::<numpy::PyArray1<f64>>()?.readonly();
        debug_assert_eq!(a.len(), n);
        for (o, &y) in out.iter_mut().zip(a.as_array().iter()) {
            *o = y;
        }
        Ok(())
    }
}

impl BatchFn for PyBatch {
    fn ndim(&self) -> usize {
        self.d
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> tensortrain::Result<()> {
        if self.pending.is_set() {
            return Err(Error::Function("stopped by an earlier Python error".into()));
        }
        Python::with_gil(|py| self.call(py, x, out)).map_err(|e| {
            let msg = e.to_string();
            self.pending.set(e);
            Error::Function(msg)
        })
    }
}

/// Checks Ctrl-C and calls the progress callback with a dict per event.
pub(crate) struct PyObserver<'a> {
    pub(crate) progress: Option<Py<PyAny>>,
    pub(crate) pending: &'a Pending,
}

impl PyObserver<'_> {
    /// The dict of a cross event.
    fn event_dict<'py>(py: Python<'py>, ev: &CrossEvent<'_>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        match ev {
            CrossEvent::Sweep {
                sweep,
                ranks,
                evals,
                max_evals,
                validation_error,
            } => {
                d.set_item("event", "sweep")?;
                d.set_item("sweep", sweep)?;
                d.set_item("ranks", ranks.to_vec())?;
                d.set_item("evals", evals)?;
                d.set_item("max_evals", max_evals)?;
                d.set_item("validation_error", validation_error)?;
            }
            CrossEvent::Batch {
                sweep,
                evals,
                max_evals,
            } => {
                d.set_item("event", "batch")?;
                d.set_item("sweep", sweep)?;
                d.set_item("evals", evals)?;
                d.set_item("max_evals", max_evals)?;
            }
        }
        Ok(d)
    }
}

impl Observer for PyObserver<'_> {
    fn event(&mut self, ev: &CrossEvent<'_>) -> ControlFlow<()> {
        self.pending
            .event(self.progress.as_ref(), |py| Self::event_dict(py, ev))
    }
}

/// Cross parameters from the Python keywords (validated later, before any evaluation).
pub(crate) fn cross_params(
    tol: f64,
    max_rank: usize,
    max_evals: Option<usize>,
    seed: u64,
    max_sweeps: Option<usize>,
    method: &str,
) -> PyResult<CrossParams> {
    let mut params = CrossParams::default()
        .tolerance(tol)
        .max_rank(max_rank)
        .seed(seed);
    if let Some(m) = max_evals {
        params = params.max_evals(m);
    }
    if let Some(s) = max_sweeps {
        params = params.max_sweeps(s);
    }
    params = params.method(match method {
        "one_site" => Method::OneSite,
        "two_site" => Method::TwoSite,
        s => {
            return Err(PyValueError::new_err(format!(
                "method: expected 'one_site' or 'two_site', got '{s}'"
            )))
        }
    });
    Ok(params)
}

/// TT-cross of `f` on the nodes of `domain` (see the module docs); returns a `TT` on that
/// domain whose `info` holds the run's report.
#[pyfunction]
#[pyo3(signature = (f, domain, tol=1e-6, max_rank=32, max_evals=None, seed=0, max_sweeps=None, method="one_site", progress=None))]
#[allow(clippy::too_many_arguments)]
pub fn cross(
    py: Python<'_>,
    f: &Bound<'_, PyAny>,
    domain: PyDomain,
    tol: f64,
    max_rank: usize,
    max_evals: Option<usize>,
    seed: u64,
    max_sweeps: Option<usize>,
    method: &str,
    progress: Option<Py<PyAny>>,
) -> PyResult<PyTT> {
    let params = cross_params(tol, max_rank, max_evals, seed, max_sweeps, method)?;
    let d = domain.0.ndim();
    let pending = Arc::new(Pending::default());
    let mut observer = PyObserver {
        progress,
        pending: &pending,
    };
    let dom = domain.0;
    let result = if let Ok(src) = f.extract::<String>() {
        let e = Expr::parse(&src, d).map_err(|e| crate::to_py_err(e.into()))?;
        py.allow_threads(|| TtFunction::cross_observed(&e, dom, &params, Some(&mut observer)))
    } else if f.is_callable() {
        let g = PyBatch {
            f: f.clone().unbind(),
            d,
            pending: pending.clone(),
        };
        py.allow_threads(|| TtFunction::cross_observed(&g, dom, &params, Some(&mut observer)))
    } else {
        return Err(PyTypeError::new_err(
            "cross: f must be a callable taking an (N, d) float64 array or an expression string",
        ));
    };
    if let Some(e) = pending.take() {
        return Err(e);
    }
    let (model, report) = result.py()?;
    let info = Info {
        stop: report.stop.name(),
        sweeps: report.sweeps,
        evals: report.evals,
        cache_hits: report.cache_hits,
        validation_error: report.validation_error,
        seconds: report.seconds,
    };
    Ok(PyTT {
        f: model,
        info: Some(info),
    })
}
