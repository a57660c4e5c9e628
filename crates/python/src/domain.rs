//! `Axis` and `Domain`: the grids a TT's indices stand for.
//!
//! An axis is one of the library's kinds (uniform, Chebyshev, Gauss-Legendre, explicit
//! points, discrete); index 0 maps to the lower bound (the first node). A domain is a list
//! of axes, one per TT dimension; its nodes come out as 1-D `float64` arrays.

use crate::convert::values;
use crate::IntoPy;
use numpy::PyArray1;
use pyo3::prelude::*;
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
    /// The kind: `"uniform"`, `"chebyshev"`, `"gauss_legendre"`, `"points"` or `"discrete"`.
    #[getter]
    fn kind(&self) -> &'static str {
        match self.0 {
            Axis::Uniform { .. } => "uniform",
            Axis::Chebyshev { .. } => "chebyshev",
            Axis::GaussLegendre { .. } => "gauss_legendre",
            Axis::Points(_) => "points",
            Axis::Discrete(_) => "discrete",
            #[allow(unreachable_patterns)]
            _ => "other",
        }
    }
    /// `(lo, hi)`.
    #[getter]
    fn bounds(&self) -> (f64, f64) {
        self.0.bounds()
    }
    /// The nodes, increasing.
    #[getter]
    fn nodes<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        values(py, self.0.nodes())
    }
    /// Quadrature weights of the nodes.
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
