//! `tensortrain.fit`: TT-basis regression and density estimation from data (thesis 2.10),
//! the library's `tensortrain::fit` with `tt fit`'s defaults and reports.
//!
//! `regress(x, y, basis)` returns `(TT, report)`: the TT holds basis weights on a domain of
//! basis axes (`Axis.basis`), so `T(x)` evaluates `F(x) = <W, Phi(x)>` and the TT's other
//! methods (sums, conditioning, sampling through its projection) apply. `density(x, basis)`
//! returns `(Density, report)` for `p = F^2 / Z`, with `pdf`, `log_pdf` and exact `sample`.
//! `load(path)` reads either back from a `.ttm` file (the files of `tt fit`, both ways).
//! Samples are `(N, d)` float64 arrays (a 1-D array is one variable); reports are dicts with
//! the keys of `tt fit --json`.

use crate::convert::{self, values};
use crate::cross::Pending;
use crate::domain::PyDomain;
use crate::tt::{PyTT, RELEASE_ROWS};
use crate::{to_py_err, IntoPy};
use numpy::PyArrayMethods;
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::time::Instant;
use tensortrain::fit::{
    data_domain, fit_density, holdout, regress_loss, regress_observed, relative_rmse,
    smoothness_grid, AdamParams, AxisSpec, Density, FitParams, FitReport, FitStop, LocalSolver,
    Loss, SweepRecord, DEFAULT_BATCH, DEFAULT_LEARNING_RATE, DEFAULT_MAX_RANK, DEFAULT_MAX_SWEEPS,
    DEFAULT_RIDGE, DEFAULT_VALIDATION, META_FIT_KIND,
};
use tensortrain::{Domain, TtFunction};

/// The samples `x` (`(N, d)`, or `(N,)` for one variable), borrowed in place when they are a
/// C-contiguous float64 array (no copy of 10^7 rows), and their shape.
fn samples<'py>(x: &Bound<'py, PyAny>) -> PyResult<(convert::Points<'py>, usize, usize)> {
    let np = x.py().import("numpy")?;
    let arr = np.call_method1("asarray", (x,))?;
    let nd: usize = arr.getattr("ndim")?.extract()?;
    let arr = match nd {
        1 => arr.call_method1("reshape", ((-1isize, 1usize),))?,
        2 => arr,
        _ => {
            let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
            return Err(PyValueError::new_err(format!(
                "x: expected a float64 array of shape (N, d) (or (N,) for one variable), got shape {shape:?}"
            )));
        }
    };
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    let (n, d) = (shape[0], shape[1]);
    if n == 0 || d == 0 {
        return Err(PyValueError::new_err(format!(
            "x: no samples (shape {shape:?}); give an (N, d) array with N >= 1 rows"
        )));
    }
    Ok((convert::points(&arr, d, "x")?, n, d))
}

/// The targets `y`: `(N,)` float64, one per row of `x`.
fn targets(y: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<f64>> {
    let np = y.py().import("numpy")?;
    let arr = np.call_method1("asarray", (y,))?;
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    if shape != [n] {
        return Err(PyValueError::new_err(format!(
            "y: expected {n} targets (shape ({n},)), one per row of x, got shape {shape:?}"
        )));
    }
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u") {
        return Err(PyTypeError::new_err(format!(
            "y: expected float64 targets, got dtype kind '{kind}'"
        )));
    }
    let arr = np
        .call_method1("ascontiguousarray", (arr,))?
        .call_method1("astype", ("float64",))?;
    let arr = arr.downcast::<numpy::PyArray1<f64>>()?.readonly();
    Ok(arr.as_slice()?.to_vec())
}

/// `basis`: one `KIND:N` string for every axis or a list of them, one per axis.
fn specs(basis: &Bound<'_, PyAny>) -> PyResult<Vec<AxisSpec>> {
    let list: Vec<String> = if let Ok(s) = basis.extract::<String>() {
        vec![s]
    } else {
        basis.extract().map_err(|_| {
            PyTypeError::new_err(
                "basis: expected 'KIND:N' (every axis) or a list of them (one per axis), e.g. 'legendre:8'",
            )
        })?
    };
    list.iter().map(|s| s.parse::<AxisSpec>().py()).collect()
}

/// `bounds`: None (every axis from the data, padded by 5%), one `(lo, hi)` for every axis,
/// or a list with one `(lo, hi)` or None per axis.
fn bounds(b: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<Option<(f64, f64)>>> {
    let Some(b) = b else {
        return Ok(Vec::new());
    };
    if let Ok(one) = b.extract::<(f64, f64)>() {
        return Ok(vec![Some(one)]);
    }
    b.extract::<Vec<Option<(f64, f64)>>>().map_err(|_| {
        PyTypeError::new_err(
            "bounds: expected None, (lo, hi) for every axis, or a list of (lo, hi) or None per axis",
        )
    })
}

/// A sweep record as a dict (the keys of `tt fit --json`'s history).
fn sweep_dict<'py>(py: Python<'py>, h: &SweepRecord) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("sweep", h.sweep)?;
    d.set_item("ranks", h.ranks.clone())?;
    d.set_item("train", h.train)?;
    d.set_item("validation", h.validation)?;
    d.set_item("seconds", h.seconds)?;
    Ok(d)
}

/// The report of a fit, with the keys of `tt fit --json` (less `output`).
fn report_dict<'py>(
    py: Python<'py>,
    r: &FitReport,
    density: bool,
    rows: usize,
    ndim: usize,
    seconds: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("kind", if density { "density" } else { "regression" })?;
    d.set_item("ndim", ndim)?;
    d.set_item("rows", rows)?;
    d.set_item("n_train", r.n_train)?;
    d.set_item("n_validation", r.n_validation)?;
    d.set_item("ranks", r.ranks.clone())?;
    d.set_item("sweeps", r.sweeps)?;
    d.set_item("local_iterations", r.local_iterations)?;
    d.set_item("stop", r.stop.name())?;
    d.set_item("seconds", seconds)?;
    let history = r
        .history
        .iter()
        .map(|h| sweep_dict(py, h))
        .collect::<PyResult<Vec<_>>>()?;
    d.set_item("history", history)?;
    let (tk, vk) = if density {
        ("train_loglik", "validation_loglik")
    } else {
        ("train_error", "validation_error")
    };
    d.set_item(tk, r.train)?;
    d.set_item(vk, r.validation)?;
    Ok(d)
}

/// Ctrl-C and the progress callback after each sweep; the first Python error is kept.
struct Progress<'a> {
    callback: Option<&'a Py<PyAny>>,
    pending: &'a Pending,
}

impl Progress<'_> {
    fn sweep(&self, rec: &SweepRecord) -> ControlFlow<()> {
        self.pending.event(self.callback, |py| sweep_dict(py, rec))
    }
}

/// The parameters shared by both fits.
fn params(
    max_rank: usize,
    initial_rank: usize,
    seed: u64,
    validation: f64,
    max_sweeps: usize,
    batch: usize,
) -> FitParams {
    FitParams::default()
        .max_rank(max_rank)
        .initial_rank(initial_rank)
        .seed(seed)
        .validation(validation)
        .max_sweeps(max_sweeps)
        .batch(batch)
}

/// The error of a fit: a Python error of the callback (or Ctrl-C) first.
fn fit_err(py: Python<'_>, pending: &Pending, e: Option<tensortrain::Error>) -> PyErr {
    match pending.take() {
        Some(p) if p.is_instance_of::<PyKeyboardInterrupt>(py) => {
            PyKeyboardInterrupt::new_err("fit interrupted; nothing was returned")
        }
        Some(p) => p,
        None => match e {
            Some(e) => to_py_err(e),
            None => PyRuntimeError::new_err("the fit returned no model"),
        },
    }
}

/// Fit a TT-basis regression `y ~ F(x)` by alternating least squares (thesis 2.10), ranks
/// growing from `initial_rank` while the validation error improves, up to `max_rank`.
///
/// `x`: `(N, d)` samples (`(N,)` for one variable); `y`: `(N,)` targets. `basis`: `'KIND:N'`
/// for every axis or a list, one per axis (`legendre`, `chebyshev`, `bspline` (cubic;
/// `bspline:N:DEGREE`), `fourier`, `discrete` for categories `0..N-1`). `bounds`: None (the
/// data's range padded by 5%), `(lo, hi)` for every axis, or a list of `(lo, hi)` or None
/// per axis. `validation`: the share of rows held out for early stopping (0: validate on
/// the training rows). `ridge`: relative ridge of the least-squares problems. `loss`:
/// `'l2'` (least squares), or `'l1'` / `'huber:DELTA'` fitted by Adam from the least-squares
/// model (robust to outliers; no progress events) by Adam on the targets in units of their
/// RMS, at `learning_rate` (default 2e-3, relative to that scale) for at most `epochs`
/// epochs (default, as `tt fit`: 200, or as many as 4000 mini-batch steps take where the
/// data are few batches; an explicit `epochs` is the limit as given). `solver`: the local least-squares solver
/// (`'auto'`, `'normal'`, `'cg'`, `'cg:ITERS'`, as `tt fit --solver`). `progress`: a callable
/// receiving a dict per sweep (`sweep`, `ranks`, `train`, `validation`, `seconds`);
/// returning False stops the fit (the best model so far is returned, `stop = 'observer'`).
///
/// Returns `(T, report)`: `T` a `TT` on the basis domain (`T(x)` is the fitted function;
/// points outside the bounds are a ValueError), `report` the dict of `tt fit --json`
/// (`train_error` / `validation_error` are relative RMSE; with another loss also `loss`,
/// `train_loss`, `validation_loss`). The same seed gives the same model bytes.
#[pyfunction]
#[pyo3(signature = (x, y, basis, bounds=None, max_rank=DEFAULT_MAX_RANK, initial_rank=1, seed=0, validation=DEFAULT_VALIDATION, ridge=DEFAULT_RIDGE, loss="l2", max_sweeps=DEFAULT_MAX_SWEEPS, batch=DEFAULT_BATCH, solver="auto", progress=None, epochs=None, learning_rate=DEFAULT_LEARNING_RATE))]
#[allow(clippy::too_many_arguments)]
pub fn regress<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    y: &Bound<'py, PyAny>,
    basis: &Bound<'py, PyAny>,
    bounds: Option<&Bound<'py, PyAny>>,
    max_rank: usize,
    initial_rank: usize,
    seed: u64,
    validation: f64,
    ridge: f64,
    loss: &str,
    max_sweeps: usize,
    batch: usize,
    solver: &str,
    progress: Option<Py<PyAny>>,
    epochs: Option<usize>,
    learning_rate: f64,
) -> PyResult<(PyTT, Bound<'py, PyDict>)> {
    let (pts, rows, d) = samples(x)?;
    let xd = pts.data();
    let x: &[f64] = &xd;
    let y = targets(y, rows)?;
    let dom = data_domain(x, d, &specs(basis)?, &self::bounds(bounds)?).py()?;
    let loss: Loss = loss.parse().py()?;
    let solver: LocalSolver = solver.parse().py()?;
    let p = params(max_rank, initial_rank, seed, validation, max_sweeps, batch)
        .ridge(ridge)
        .solver(solver);
    let pending = Pending::default();
    let prog = Progress {
        callback: progress.as_ref(),
        pending: &pending,
    };
    let start = Instant::now();
    let (xs, ys) = (x, &y[..]);
    let r = py.allow_threads(|| {
        if loss == Loss::Squared {
            regress_observed(&dom, xs, ys, &p, Some(&mut |r| prog.sweep(r)))
        } else {
            let d = AdamParams::default();
            let adam = AdamParams {
                loss,
                epochs: epochs.unwrap_or(d.epochs),
                min_steps: if epochs.is_some() { 0 } else { d.min_steps },
                learning_rate,
                ..d
            };
            regress_loss(&dom, xs, ys, &p, &adam)
        }
    });
    let (model, mut report) = match r {
        Ok(ok) if !pending.is_set() => ok,
        Ok(_) => return Err(fit_err(py, &pending, None)),
        Err(e) => return Err(fit_err(py, &pending, Some(e))),
    };
    // An Adam fit reports mean losses; the scores are relative RMSE on the same split.
    let losses = (loss != Loss::Squared).then_some((report.train, report.validation));
    if losses.is_some() {
        let (train, val) = holdout(rows, validation, seed);
        let val = if val.is_empty() { train.clone() } else { val };
        report.train = relative_rmse(&model, x, &y, &train).py()?;
        report.validation = relative_rmse(&model, x, &y, &val).py()?;
    }
    let seconds = start.elapsed().as_secs_f64();
    let rep = report_dict(py, &report, false, rows, d, seconds)?;
    if let Some((tl, vl)) = losses {
        rep.set_item("loss", loss_name(loss))?;
        rep.set_item("train_loss", tl)?;
        rep.set_item("validation_loss", vl)?;
    }
    Ok((PyTT::new(model), rep))
}

/// The spelling of a loss (as `loss=` takes it).
fn loss_name(l: Loss) -> String {
    match l {
        Loss::Squared => "l2".into(),
        Loss::Absolute => "l1".into(),
        Loss::Huber(d) => format!("huber:{d}"),
    }
}

/// The penalties of `smoothness`: a number `>= 0`, or `'auto'` (the grid of `tt fit
/// --smoothness auto`).
fn penalties(s: &Bound<'_, PyAny>, dom: &Domain) -> PyResult<Vec<f64>> {
    if let Ok(t) = s.extract::<String>() {
        if t.trim() == "auto" {
            return Ok(smoothness_grid(dom));
        }
        return Err(PyValueError::new_err(format!(
            "smoothness: expected a number >= 0 or 'auto', got '{t}'"
        )));
    }
    match s.extract::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(vec![v]),
        _ => Err(PyValueError::new_err(format!(
            "smoothness: expected a number >= 0 or 'auto', got {}",
            s.repr()?
        ))),
    }
}

/// Fit a density `p(x) = F(x)^2 / Z` to samples by maximum likelihood (thesis 2.10, eq.
/// 2.21: `Z` in closed form), ranks growing while the validation log-likelihood improves.
///
/// `x`, `basis`, `bounds`, `max_rank`, `initial_rank`, `seed`, `validation`, `max_sweeps`,
/// `batch` and `progress` as in `regress` (the sweep dicts' scores are mean log-likelihoods).
/// `smoothness`: the weight `lambda >= 0` of Good and Gaskins' roughness penalty `lambda int
/// |grad sqrt p|^2` (in squared units of the inputs), or `'auto'`: fits with `lambda` = 0,
/// 1e-4, 1e-3 and 1e-2 times the squared mean half-width of the bounds, keeping the best
/// validation log-likelihood (the report's `smoothness` says which).
///
/// Returns `(Density, report)` with the keys of `tt fit --density --json`
/// (`train_loglik`, `validation_loglik`: mean log-likelihood per sample).
#[pyfunction]
#[pyo3(signature = (x, basis, bounds=None, max_rank=DEFAULT_MAX_RANK, initial_rank=1, seed=0, validation=DEFAULT_VALIDATION, smoothness=None, max_sweeps=DEFAULT_MAX_SWEEPS, batch=DEFAULT_BATCH, progress=None))]
#[allow(clippy::too_many_arguments)]
pub fn density<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    basis: &Bound<'py, PyAny>,
    bounds: Option<&Bound<'py, PyAny>>,
    max_rank: usize,
    initial_rank: usize,
    seed: u64,
    validation: f64,
    smoothness: Option<&Bound<'py, PyAny>>,
    max_sweeps: usize,
    batch: usize,
    progress: Option<Py<PyAny>>,
) -> PyResult<(PyDensity, Bound<'py, PyDict>)> {
    let (pts, rows, d) = samples(x)?;
    let xd = pts.data();
    let x: &[f64] = &xd;
    let dom = data_domain(x, d, &specs(basis)?, &self::bounds(bounds)?).py()?;
    let lambdas = match smoothness {
        None => vec![0.0],
        Some(s) => penalties(s, &dom)?,
    };
    let p = params(max_rank, initial_rank, seed, validation, max_sweeps, batch);
    let pending = Pending::default();
    let prog = Progress {
        callback: progress.as_ref(),
        pending: &pending,
    };
    let start = Instant::now();
    let xs = x;
    let r = py.allow_threads(|| {
        let mut best: Option<(TtFunction, FitReport, f64)> = None;
        for &lambda in &lambdas {
            let q = p.clone().smoothness(lambda);
            let (m, r) = fit_density(&dom, xs, &q, Some(&mut |r| prog.sweep(r)))?;
            if prog.pending.is_set() {
                break;
            }
            // A callback's False ends the whole search, with the best fit so far.
            let stopped = r.stop == FitStop::Observer;
            if best.as_ref().is_none_or(|b| r.validation > b.1.validation) {
                best = Some((m, r, lambda));
            }
            if stopped {
                break;
            }
        }
        Ok(best)
    });
    let (model, report, lambda) = match r {
        Ok(Some(ok)) if !pending.is_set() => ok,
        Ok(_) => return Err(fit_err(py, &pending, None)),
        Err(e) => return Err(fit_err(py, &pending, Some(e))),
    };
    let seconds = start.elapsed().as_secs_f64();
    let rep = report_dict(py, &report, true, rows, d, seconds)?;
    rep.set_item("smoothness", lambda)?;
    Ok((
        PyDensity {
            d: Density::from_model(model).py()?,
        },
        rep,
    ))
}

/// Read a fitted model (`tt fit` or `save`): a `Density` when it is a density fit, else a
/// `TT`.
#[pyfunction]
pub fn load(py: Python<'_>, path: PathBuf) -> PyResult<PyObject> {
    let m = py.allow_threads(|| TtFunction::load(&path)).py()?;
    if m.meta(META_FIT_KIND) == Some("density") {
        let d = PyDensity {
            d: Density::from_model(m).py()?,
        };
        Ok(Py::new(py, d)?.into_any())
    } else {
        Ok(Py::new(py, PyTT::new(m))?.into_any())
    }
}

/// A TT density `p(x) = F(x)^2 / Z` (`Z = int F^2` in closed form).
#[pyclass(name = "Density", module = "tensortrain.fit", frozen)]
pub struct PyDensity {
    d: Density,
}

impl PyDensity {
    /// `p` at the points `x` (`(N, d)`, or `(d,)` for one point: a float).
    fn values_at(
        &self,
        py: Python<'_>,
        x: &Bound<'_, PyAny>,
        map: fn(f64) -> f64,
    ) -> PyResult<PyObject> {
        let pts = convert::points(x, self.d.model().ndim(), "x")?;
        let data = pts.data();
        let dens = &self.d;
        let data: &[f64] = &data;
        let mut v = if pts.rows >= RELEASE_ROWS {
            py.allow_threads(|| dens.values(data))
        } else {
            dens.values(data)
        }
        .py()?;
        v.iter_mut().for_each(|p| *p = map(*p));
        if pts.single {
            Ok(v[0].into_pyobject(py)?.into_any().unbind())
        } else {
            Ok(values(py, v).into_any().unbind())
        }
    }
}

#[pymethods]
impl PyDensity {
    /// The density `p(x)` at `(N, d)` points (a float for one `(d,)` point); points outside
    /// the bounds are a ValueError.
    fn pdf(&self, py: Python<'_>, x: &Bound<'_, PyAny>) -> PyResult<PyObject> {
        self.values_at(py, x, |p| p)
    }
    /// `pdf(x)`.
    fn __call__(&self, py: Python<'_>, x: &Bound<'_, PyAny>) -> PyResult<PyObject> {
        self.pdf(py, x)
    }
    /// `log p(x)` (`-inf` where `F(x) = 0`).
    fn log_pdf(&self, py: Python<'_>, x: &Bound<'_, PyAny>) -> PyResult<PyObject> {
        self.values_at(py, x, f64::ln)
    }
    /// The mean of `log p` over `(N, d)` samples (the reports' `validation_loglik`).
    fn mean_log_likelihood(&self, py: Python<'_>, x: &Bound<'_, PyAny>) -> PyResult<f64> {
        let pts = convert::points(x, self.d.model().ndim(), "x")?;
        let data = pts.data();
        let data: &[f64] = &data;
        let dens = &self.d;
        py.allow_threads(|| dens.mean_log_likelihood(data)).py()
    }
    /// `n` exact samples `(n, d)` of `p` (sequential conditionals, thesis Algorithm 1, each
    /// inverted through its exact CDF); the same seed gives the same samples.
    #[pyo3(signature = (n, seed=0))]
    fn sample<'py>(&self, py: Python<'py>, n: usize, seed: u64) -> PyResult<Bound<'py, PyAny>> {
        let dens = &self.d;
        let v = py.allow_threads(|| dens.sample(n, seed)).py()?;
        convert::batch(py, v, self.d.model().ndim())
    }
    /// The conditional density of the other variables given `fixed` (a dict axis -> value;
    /// categories as their floats on discrete axes): `p(x_B | x_A = a) = F(a, x_B)^2 /
    /// int F(a, t)^2 dt`, itself a `Density` (sample it for exact conditional draws).
    /// Axes are numbered as in this density; the result's axes are the rest, in order.
    fn condition(&self, fixed: std::collections::BTreeMap<usize, f64>) -> PyResult<Self> {
        let pairs: Vec<(usize, f64)> = fixed.into_iter().collect();
        let f = self
            .d
            .model()
            .condition(&pairs)
            .and_then(|f| f.with_meta(META_FIT_KIND, "density"))
            .py()?;
        Ok(PyDensity {
            d: Density::from_model(f).map_err(|e| {
                PyValueError::new_err(format!(
                    "condition: the density is zero on that slice ({e})"
                ))
            })?,
        })
    }
    /// The model `F` as a `TT` (basis weights; `p = F^2 / normalizer`).
    #[getter]
    fn tt(&self) -> PyTT {
        PyTT::new(self.d.model().clone())
    }
    /// `Z = int F^2` (1 for a fresh fit, which is scaled so).
    #[getter]
    fn normalizer(&self) -> f64 {
        self.d.normalizer()
    }
    /// Number of variables.
    #[getter]
    fn ndim(&self) -> usize {
        self.d.model().ndim()
    }
    /// Ranks of `F`.
    #[getter]
    fn ranks(&self) -> Vec<usize> {
        self.d.model().ranks().to_vec()
    }
    /// The basis domain.
    #[getter]
    fn domain(&self) -> PyDomain {
        PyDomain(self.d.model().domain().clone())
    }
    /// Write to a `.ttm` file (`tt eval` and `tt sample` read it as a density).
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let m = self.d.model();
        py.allow_threads(|| m.save(&path)).py()
    }
    fn __repr__(&self) -> String {
        let m = self.d.model();
        let specs: Vec<String> = m
            .domain()
            .axes()
            .iter()
            .map(|a| match a {
                tensortrain::Axis::Basis(b) => AxisSpec::Basis {
                    kind: b.kind(),
                    n: b.len(),
                }
                .to_string(),
                a => format!("discrete:{}", a.len()),
            })
            .collect();
        format!(
            "Density(ndim={}, basis={specs:?}, ranks={:?})",
            m.ndim(),
            m.ranks()
        )
    }
}

/// Add the functions and the class to the `fit` submodule.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyDensity>()?;
    m.add_function(wrap_pyfunction!(regress, m)?)?;
    m.add_function(wrap_pyfunction!(density, m)?)?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    Ok(())
}
