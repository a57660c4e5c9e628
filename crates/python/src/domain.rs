//! `Axis` and `Domain`: the grids a TT's indices stand for.
//!
//! An axis is one of the library's kinds (uniform, Chebyshev, Gauss-Legendre, explicit
//! points, discrete, or a basis of functions as `tensortrain.fit` uses); index 0 maps to the
//! lower bound (the first node, or the first basis function). A domain is a list
//! of axes, one per TT dimension; its nodes come out as 1-D `float64` arrays.

use crate::convert::values;
use crate::IntoPy;
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use tensortrain::fit::AxisSpec;
use tensortrain::{Axis, Domain};

/// One axis of a domain. Build with the static constructors.
#[pyclass(name = "Axis", module = "tensortrain", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyAxis(pub Axis);

#[pymethods]
impl PyAxis {
    /// `n` equispaced nodes from `lo` to `hi` inclusive.
    #[staticmethod]
    fn uniform(lo: f64, hi: f64, n: usize) -> PyResult<Self> {
        Ok(PyAxis(Axis::uniform(lo, hi, n).py()?))
    }
    /// `n` Chebyshev points of the first kind on `[lo, hi]`, increasing.
    #[staticmethod]
    fn chebyshev(lo: f64, hi: f64, n: usize) -> PyResult<Self> {
        Ok(PyAxis(Axis::chebyshev(lo, hi, n).py()?))
    }
    /// `n` Gauss-Legendre nodes on `[lo, hi]`, increasing.
    #[staticmethod]
    fn gauss_legendre(lo: f64, hi: f64, n: usize) -> PyResult<Self> {
        Ok(PyAxis(Axis::gauss_legendre(lo, hi, n).py()?))
    }
    /// Explicit strictly increasing finite nodes.
    #[staticmethod]
    fn points(nodes: Vec<f64>) -> PyResult<Self> {
        Ok(PyAxis(Axis::points(nodes).py()?))
    }
    /// `k` categories `0..k` (never interpolated).
    #[staticmethod]
    fn discrete(k: usize) -> PyResult<Self> {
        Ok(PyAxis(Axis::discrete(k).py()?))
    }
    /// A basis of functions on `[lo, hi]`, spelled `KIND:N` as `tt fit --basis`: `N`
    /// Legendre or Chebyshev polynomials (`'legendre:8'`, `'chebyshev:8'`), cubic B-splines
    /// (`'bspline:12'`; `'bspline:12:5'` for degree 5) or Fourier functions (`'fourier:9'`).
    /// A TT on such an axis holds weights: `T(x) = sum_i W[.., i, ..] phi_i(x)`.
    #[staticmethod]
    fn basis(spec: &str, lo: f64, hi: f64) -> PyResult<Self> {
        match spec.parse::<AxisSpec>().py()? {
            AxisSpec::Basis { kind, n } => Ok(PyAxis(Axis::basis(kind, lo, hi, n).py()?)),
            AxisSpec::Discrete(_) => Err(PyValueError::new_err(format!(
                "Axis.basis: '{spec}' is a discrete axis; use Axis.discrete(k)"
            ))),
        }
    }
    /// The kind: `"uniform"`, `"chebyshev"`, `"gauss_legendre"`, `"points"`, `"discrete"`
    /// or `"basis"` (see `basis_spec`).
    #[getter]
    fn kind(&self) -> &'static str {
        match self.0 {
            Axis::Uniform { .. } => "uniform",
            Axis::Chebyshev { .. } => "chebyshev",
            Axis::GaussLegendre { .. } => "gauss_legendre",
            Axis::Points(_) => "points",
            Axis::Discrete(_) => "discrete",
            Axis::Basis(_) => "basis",
            #[allow(unreachable_patterns)]
            _ => "other",
        }
    }
    /// A basis axis's `KIND:N` spelling (as `Axis.basis` takes it); None for other kinds.
    #[getter]
    fn basis_spec(&self) -> Option<String> {
        match &self.0 {
            Axis::Basis(b) => Some(
                AxisSpec::Basis {
                    kind: b.kind(),
                    n: b.len(),
                }
                .to_string(),
            ),
            _ => None,
        }
    }
    /// `(lo, hi)`.
    #[getter]
    fn bounds(&self) -> (f64, f64) {
        self.0.bounds()
    }
    /// The nodes, increasing (on a basis axis the nominal coordinates of its functions,
    /// which carry no values).
    #[getter]
    fn nodes<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        values(py, self.0.nodes())
    }
    /// Quadrature weights of the nodes (on a basis axis the integrals of its functions).
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        values(py, self.0.weights())
    }
    fn __len__(&self) -> usize {
        self.0.len()
    }
    fn __repr__(&self) -> String {
        let (lo, hi) = self.0.bounds();
        match &self.0 {
            Axis::Discrete(k) => format!("Axis.discrete({k})"),
            Axis::Points(v) => format!("Axis.points(<{} nodes in [{lo}, {hi}]>)", v.len()),
            Axis::Basis(_) => format!(
                "Axis.basis('{}', {lo}, {hi})",
                self.basis_spec().unwrap_or_default()
            ),
            a => format!("Axis.{}({lo}, {hi}, {})", self.kind(), a.len()),
        }
    }
}

/// A product grid: one axis per dimension.
#[pyclass(name = "Domain", module = "tensortrain", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyDomain(pub Domain);

/// `d` copies of an axis.
fn repeat(d: usize, a: Axis) -> PyResult<PyDomain> {
    Ok(PyDomain(Domain::new(vec![a; d]).py()?))
}

#[pymethods]
impl PyDomain {
    /// A domain from a list of `Axis` objects.
    #[new]
    fn new(axes: Vec<PyAxis>) -> PyResult<Self> {
        Ok(PyDomain(
            Domain::new(axes.into_iter().map(|a| a.0).collect()).py()?,
        ))
    }
    /// `d` uniform axes of `n` nodes on `[lo, hi]`.
    #[staticmethod]
    fn uniform(d: usize, lo: f64, hi: f64, n: usize) -> PyResult<Self> {
        repeat(d, Axis::uniform(lo, hi, n).py()?)
    }
    /// `d` Chebyshev axes of `n` nodes on `[lo, hi]`.
    #[staticmethod]
    fn chebyshev(d: usize, lo: f64, hi: f64, n: usize) -> PyResult<Self> {
        repeat(d, Axis::chebyshev(lo, hi, n).py()?)
    }
    /// `d` Gauss-Legendre axes of `n` nodes on `[lo, hi]`.
    #[staticmethod]
    fn gauss_legendre(d: usize, lo: f64, hi: f64, n: usize) -> PyResult<Self> {
        repeat(d, Axis::gauss_legendre(lo, hi, n).py()?)
    }
    /// One explicit-points axis per list of nodes.
    #[staticmethod]
    fn points(nodes: Vec<Vec<f64>>) -> PyResult<Self> {
        let axes = nodes
            .into_iter()
            .map(Axis::points)
            .collect::<tensortrain::Result<Vec<_>>>();
        Ok(PyDomain(Domain::new(axes.py()?).py()?))
    }
    /// One discrete axis per category count.
    #[staticmethod]
    fn discrete(counts: Vec<usize>) -> PyResult<Self> {
        let axes = counts
            .into_iter()
            .map(Axis::discrete)
            .collect::<tensortrain::Result<Vec<_>>>();
        Ok(PyDomain(Domain::new(axes.py()?).py()?))
    }
    /// Number of axes.
    #[getter]
    fn ndim(&self) -> usize {
        self.0.ndim()
    }
    /// Node counts per axis.
    #[getter]
    fn modes(&self) -> Vec<usize> {
        self.0.modes()
    }
    /// The axes.
    #[getter]
    fn axes(&self) -> Vec<PyAxis> {
        self.0.axes().iter().cloned().map(PyAxis).collect()
    }
    /// The nodes of axis `k`.
    fn nodes<'py>(&self, py: Python<'py>, k: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
        if k >= self.0.ndim() {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "axis {k} out of range 0..{}",
                self.0.ndim()
            )));
        }
        Ok(values(py, self.0.nodes(k).to_vec()))
    }
    fn __len__(&self) -> usize {
        self.0.ndim()
    }
    fn __getitem__(&self, k: usize) -> PyResult<PyAxis> {
        self.0.axes().get(k).cloned().map(PyAxis).ok_or_else(|| {
            pyo3::exceptions::PyIndexError::new_err(format!("axis {k} out of range"))
        })
    }
    fn __repr__(&self) -> String {
        let axes: Vec<String> = self.axes().iter().map(|a| a.__repr__()).collect();
        format!("Domain([{}])", axes.join(", "))
    }
}
