//! TTGO from Python: `ttgo.build(cost, domain, task_dims=...)` and `model.query(task)`.
//!
//! The cost is a Python callable of `(N, d)` float64 batches returning `(N,)` (the columns
//! are the task variables first, then the decision variables) or an expression string in
//! `x0 .. x{d-1}`. The model keeps it: queries polish candidates on the true cost (finite
//! differences inside the domain's box). Solutions come back as arrays: `x` is `(m, d -
//! task_dims)`, best first.

use crate::convert;
use crate::cross::{cross_params, Pending, PyBatch, PyObserver};
use crate::domain::PyDomain;
use crate::tt::PyTT;
use crate::IntoPy;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;
use tensortrain::func::expr::Expr;
use tensortrain::func::BatchFn;
use tensortrain::ttgo::local::BatchObjective;
use tensortrain::ttgo::pipeline::{
    BuildParams, QueryParams, SearchMethod, Selection, Transform, TtgoModel,
};

/// The cost a model was built from.
enum Cost {
    Expr(Expr),
    Py(Py<PyAny>),
}

/// A TTGO model and the cost it was built from.
#[pyclass(name = "TtgoModel", module = "tensortrain.ttgo", frozen)]
pub struct PyTtgo {
    model: TtgoModel,
    cost: Cost,
    maximize: bool,
    report: String,
}

impl PyTtgo {
    /// Run `f` with the cost as a batch function; a Python error it raised wins.
    fn with_cost<T>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&dyn BatchFn) -> tensortrain::Result<T> + Send,
    ) -> PyResult<T>
    where
        T: Send,
    {
        let pending = Arc::new(Pending::default());
        run_with_cost(py, &self.cost, self.model.domain().ndim(), &pending, f)
    }
}

/// Run `f` with `cost` (of `d` variables) as a batch function, the GIL released; a Python
/// error that the cost or an observer parked in `pending` wins over `f`'s result.
fn run_with_cost<T: Send>(
    py: Python<'_>,
    cost: &Cost,
    d: usize,
    pending: &Arc<Pending>,
    f: impl FnOnce(&dyn BatchFn) -> tensortrain::Result<T> + Send,
) -> PyResult<T> {
    let r = match cost {
        Cost::Expr(e) => py.allow_threads(|| f(e)),
        Cost::Py(c) => {
            let g = PyBatch {
                f: c.clone_ref(py),
                d,
                pending: pending.clone(),
            };
            py.allow_threads(|| f(&g))
        }
    };
    if let Some(e) = pending.take() {
        return Err(e);
    }
    r.py()
}

/// A cost argument: an expression in `x0 .. x{d-1}` or a callable of `(N, d)` batches, with
/// its label (the expression, or the callable's `__name__`).
fn parse_cost(cost: &Bound<'_, PyAny>, d: usize, what: &str) -> PyResult<(Cost, String)> {
    if let Ok(src) = cost.extract::<String>() {
        let e = Expr::parse(&src, d).map_err(|e| crate::to_py_err(e.into()))?;
        Ok((Cost::Expr(e), src))
    } else if cost.is_callable() {
        let name = cost
            .getattr("__name__")
            .and_then(|n| n.extract::<String>())
            .unwrap_or_else(|_| "python".into());
        Ok((Cost::Py(cost.clone().unbind()), name))
    } else {
        Err(PyTypeError::new_err(format!(
            "{what}: cost must be a callable taking an (N, d) float64 array or an expression string"
        )))
    }
}

/// Load a model written by `TtgoModel.save`, with the cost its queries refine on (the same
/// cost it was built from: a callable or an expression; the file keeps the model, not the
/// cost). `maximize` as in `build`.
#[pyfunction]
#[pyo3(signature = (path, cost, maximize=false))]
pub fn load(
    py: Python<'_>,
    path: std::path::PathBuf,
    cost: &Bound<'_, PyAny>,
    maximize: bool,
) -> PyResult<PyTtgo> {
    let model = py.allow_threads(|| TtgoModel::load(&path)).py()?;
    let (cost, _) = parse_cost(cost, model.domain().ndim(), "ttgo.load")?;
    Ok(PyTtgo {
        model,
        cost,
        maximize,
        report: String::new(),
    })
}

/// The box of a domain.
fn bounds(d: &tensortrain::Domain) -> (Vec<f64>, Vec<f64>) {
    d.axes().iter().map(|a| a.bounds()).unzip()
}

/// Build a TTGO model of `cost` on `domain` (the coarse grid of the cross); the first
/// `task_dims` axes are task variables. `maximize=True` treats `cost` as a density or reward
/// to maximize. `transform`: `'exp_neg_squared'` (`exp(-beta C^2)`, needs `C >= 0`) or
/// `'exp_neg'` (`exp(-beta C)`); `beta=None` picks the scale from the cost's values.
/// `fine_nodes`: nodes per axis after refinement (None: the library's default, 0: none).
#[pyfunction]
#[pyo3(signature = (cost, domain, task_dims=0, tol=None, max_rank=32, max_evals=None, seed=0, transform="exp_neg_squared", beta=None, maximize=false, fine_nodes=None, progress=None))]
#[allow(clippy::too_many_arguments)]
pub fn build(
    py: Python<'_>,
    cost: &Bound<'_, PyAny>,
    domain: PyDomain,
    task_dims: usize,
    tol: Option<f64>,
    max_rank: usize,
    max_evals: Option<usize>,
    seed: u64,
    transform: &str,
    beta: Option<f64>,
    maximize: bool,
    fine_nodes: Option<usize>,
    progress: Option<Py<PyAny>>,
) -> PyResult<PyTtgo> {
    let defaults = BuildParams::default();
    let tol = tol.unwrap_or(defaults.cross.tolerance);
    let cross = cross_params(tol, max_rank, max_evals, seed, None, "one_site")?;
    let transform = match transform {
        "exp_neg_squared" => Transform::ExpNegSquared { beta },
        "exp_neg" => Transform::ExpNeg { beta },
        s => {
            return Err(PyValueError::new_err(format!(
                "transform: expected 'exp_neg_squared' or 'exp_neg', got '{s}'"
            )))
        }
    };
    let fine = match fine_nodes {
        None => defaults.fine_nodes,
        Some(0) => None,
        Some(n) => Some(n),
    };
    let params = defaults
        .task_dims(task_dims)
        .transform(transform)
        .cross(cross)
        .fine_nodes(fine);
    let dom = domain.0;
    let d = dom.ndim();
    let (lower, upper) = bounds(&dom);
    let (cost, label) = parse_cost(cost, d, "ttgo.build")?;
    let pending = Arc::new(Pending::default());
    let mut observer = PyObserver {
        progress,
        pending: &pending,
    };
    let (model, report) = run_with_cost(py, &cost, d, &pending, |f| {
        let obj = if maximize {
            BatchObjective::maximize(f, lower, upper)?
        } else {
            BatchObjective::minimize(f, lower, upper)?
        };
        TtgoModel::build(&obj, &dom, &params, &label, Some(&mut observer))
    })?;
    Ok(PyTtgo {
        model,
        cost,
        maximize,
        report: crate::python_words(&report.to_string()),
    })
}

#[pymethods]
impl PyTtgo {
    /// Solutions for one task value `task` (`task_dims` floats): a dict with `x`
    /// `(m, decision_dims)`, `cost` `(m,)` (the true cost; for `maximize=True` the value of
    /// the maximized function), `initial_x`, `initial_cost` (the candidates before
    /// refinement) and `candidates` (how many the search produced). `k`: candidates of the
    /// top-k search; or `samples=N` (with priority `alpha` in [0, 1)) to draw the candidates
    /// by prioritized sampling instead (thesis Algorithm 4); `explore_samples`: exact samples
    /// added to the candidates (default 100); `keep`: how many are refined; `diversity`: the
    /// box-normalized radius within which candidates of one basin are skipped (default 0.05),
    /// or `'best'` for the best candidates wherever they are; `refine=False` skips the local
    /// solver; `density`: the distribution samples are drawn from, `'squared'` (`P^2`, the
    /// thesis's, default) or `'linear'` (`max(P, 0)`: a lone sample of a large model is many
    /// times faster).
    #[pyo3(signature = (task, k=None, keep=None, refine=true, seed=0, samples=None, alpha=0.0, explore_samples=None, diversity=None, density="squared"))]
    #[allow(clippy::too_many_arguments)]
    fn query<'py>(
        &self,
        py: Python<'py>,
        task: Vec<f64>,
        k: Option<usize>,
        keep: Option<usize>,
        refine: bool,
        seed: u64,
        samples: Option<usize>,
        alpha: f64,
        explore_samples: Option<usize>,
        diversity: Option<&Bound<'py, PyAny>>,
        density: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let kind = density_kind("query", density)?;
        let mut qp = QueryParams::default()
            .refine(refine)
            .seed(seed)
            .density(kind);
        match (k, samples) {
            (Some(_), Some(_)) => {
                return Err(PyValueError::new_err(
                    "query: give k (top-k search) or samples (prioritized sampling), not both",
                ))
            }
            (None, Some(n)) => {
                qp = qp.search(SearchMethod::Sample {
                    alpha,
                    samples: n,
                    seed,
                });
            }
            (Some(k), None) => {
                if let SearchMethod::TopK { beam, .. } = qp.search.clone() {
                    qp = qp.search(SearchMethod::TopK {
                        k,
                        beam: beam.max(k),
                    });
                }
            }
            (None, None) => {}
        }
        if let Some(n) = explore_samples {
            qp = qp.explore_samples(n);
        }
        if let Some(m) = keep {
            qp = qp.keep(m);
        }
        if let Some(dv) = diversity {
            if let Ok(r) = dv.extract::<f64>() {
                qp = qp.select(Selection::Diverse { radius: r });
            } else if dv.extract::<String>().is_ok_and(|s| s == "best") {
                qp = qp.select(Selection::Best);
            } else {
                return Err(PyTypeError::new_err(
                    "query: diversity must be a radius in [0, 1] or 'best'",
                ));
            }
        }
        qp.validate().py()?;
        let (lower, upper) = bounds(self.model.domain());
        let maximize = self.maximize;
        let model = &self.model;
        let rep = self.with_cost(py, |f| {
            let obj = if maximize {
                BatchObjective::maximize(f, lower, upper)?
            } else {
                BatchObjective::minimize(f, lower, upper)?
            };
            // The sample count is `samples` or `explore_samples` here.
            model.query(&task, &obj, &qp).map_err(|e| match e {
                tensortrain::Error::TooLarge(m) => tensortrain::Error::TooLarge(
                    m.replace("`count`", "`samples` or `explore_samples`"),
                ),
                e => e,
            })
        })?;
        let m = self.model.decision_dims();
        let sign = if maximize { -1.0 } else { 1.0 };
        let s = &rep.solutions;
        let out = PyDict::new(py);
        out.set_item(
            "x",
            convert::batch(py, s.iter().flat_map(|s| s.x.clone()).collect(), m)?,
        )?;
        out.set_item(
            "cost",
            convert::values(py, s.iter().map(|s| sign * s.cost).collect()),
        )?;
        out.set_item(
            "initial_x",
            convert::batch(py, s.iter().flat_map(|s| s.initial_x.clone()).collect(), m)?,
        )?;
        out.set_item(
            "initial_cost",
            convert::values(py, s.iter().map(|s| sign * s.initial_cost).collect()),
        )?;
        out.set_item("candidates", rep.candidates)?;
        Ok(out)
    }
    /// Make the sampling distribution of `density` (`'squared'` or `'linear'`) now, so that
    /// the first sampling query costs what the others do (a control loop calls this once
    /// before it starts).
    #[pyo3(signature = (density="squared"))]
    fn prepare(&self, density: &str) -> PyResult<()> {
        let kind = density_kind("prepare", density)?;
        self.model.prepare(kind).py()
    }
    /// The density model as a `TT` over all axes (task axes first).
    #[getter]
    fn tt(&self) -> PyTT {
        PyTT::new(self.model.function().clone())
    }
    /// Number of task axes.
    #[getter]
    fn task_dims(&self) -> usize {
        self.model.task_dims()
    }
    /// Number of decision axes.
    #[getter]
    fn decision_dims(&self) -> usize {
        self.model.decision_dims()
    }
    /// The build's report, for people.
    #[getter]
    fn report(&self) -> &str {
        &self.report
    }
    /// Write the model (a `.ttm` file with the task axes, transform and label).
    fn save(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<()> {
        py.allow_threads(|| self.model.save(&path)).py()
    }
    fn __repr__(&self) -> String {
        format!(
            "TtgoModel(label='{}', task_dims={}, decision_dims={}, ranks={:?})",
            self.model.label(),
            self.model.task_dims(),
            self.model.decision_dims(),
            self.model.tt().ranks()
        )
    }
}

/// The density kind named `name` (`'squared'` or `'linear'`), for `what`'s error message.
fn density_kind(what: &str, name: &str) -> PyResult<tensortrain::sample::DensityKind> {
    match name {
        "squared" => Ok(tensortrain::sample::DensityKind::Squared),
        "linear" => Ok(tensortrain::sample::DensityKind::Linear),
        other => Err(PyValueError::new_err(format!(
            "{what}: density must be 'squared' or 'linear', got {other:?}"
        ))),
    }
}
