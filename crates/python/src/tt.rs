//! `TT`: a tensor train on a domain (the library's `TtFunction`).
//!
//! Cores are `(r_{k-1}, n_k, r_k)` `float64` arrays (Fortran-ordered on the way out, see the
//! crate docs); `T[idx]` reads entries at an `(N, d)` integer batch, `T(x)` evaluates at an
//! `(N, d)` float batch of points by interpolation between the nodes. A TT built from bare
//! cores lives on its index grid (discrete axes), so `T(x)` there takes integer coordinates.
//!
//! On basis axes (`Axis.basis`, the models of `tensortrain.fit`) the entries are weights:
//! `T(x)`, `integrate`, `integrate_squared`, `condition` and `sample` act on the function
//! `F(x) = <W, Phi(x)>`; the tensor operations (`T[idx]`, `sum`, `norm`, `dot`, `full`,
//! `round`) on the weights; `T + U`, `T - U` and `c * T` are the function's too, but `T * U`
//! and `T + c` are not and are refused there (`T.projected()` gives the function on nodes).

use crate::convert::{self, values};
use crate::domain::PyDomain;
use crate::IntoPy;
use numpy::PyArrayMethods;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use tensortrain::model::{interp_name, parse_interp};
use tensortrain::sample::{DensityKind, SampleParams};
use tensortrain::{Interp, TensorTrain, TtFunction};

/// Largest dense tensor `full()` builds (entries): 2^27 float64 = 1 GiB.
pub const MAX_FULL: usize = 1 << 27;

/// Batches at least this long are evaluated with the GIL released.
pub(crate) const RELEASE_ROWS: usize = 4096;

/// A tensor train on a domain.
#[pyclass(name = "TT", module = "tensortrain", frozen)]
pub struct PyTT {
    pub(crate) f: TtFunction,
    /// What the cross that built it reported (None otherwise).
    pub(crate) info: Option<Info>,
}

/// The summary of a cross run that a TT keeps.
#[derive(Clone, Debug)]
pub struct Info {
    /// Stop reason, snake case.
    pub stop: &'static str,
    /// Complete sweeps.
    pub sweeps: usize,
    /// Distinct function evaluations.
    pub evals: usize,
    /// Requests served by the cache.
    pub cache_hits: usize,
    /// Relative error on the validation set.
    pub validation_error: f64,
    /// Wall time.
    pub seconds: f64,
}

impl PyTT {
    pub(crate) fn new(f: TtFunction) -> Self {
        PyTT { f, info: None }
    }

    /// A TT on this TT's domain (or its index grid when the modes no longer agree).
    fn derived(&self, tt: TensorTrain) -> PyResult<Self> {
        let interp = self.f.interp();
        Ok(PyTT::new(
            TtFunction::new(tt, self.f.domain().clone())
                .py()?
                .with_interp(interp),
        ))
    }

    fn binary(&self, other: &Bound<'_, PyAny>, op: char) -> PyResult<Option<Self>> {
        let basis = self.f.domain().has_basis();
        if let Ok(o) = other.downcast::<PyTT>() {
            let o = o.get();
            if o.f.domain() != self.f.domain() {
                return Err(PyValueError::new_err(format!(
                    "the two TTs live on different domains ({:?} and {:?} nodes)",
                    self.f.modes(),
                    o.f.modes()
                )));
            }
            if basis && op == '*' {
                return Err(PyValueError::new_err(
                    "T * U on basis axes: the product of the weights is not the product of \
                     the functions; project onto nodes first, T.projected() * U.projected() \
                     (or, for int T^2, T.integrate_squared())",
                ));
            }
            let (a, b) = (self.f.tt(), o.f.tt());
            let tt = match op {
                '+' => a.add(b),
                '-' => a.sub(b),
                _ => a.hadamard(b),
            };
            return self.derived(tt.py()?).map(Some);
        }
        let Ok(c) = other.extract::<f64>() else {
            return Ok(None);
        };
        if !c.is_finite() {
            return Err(PyValueError::new_err(format!(
                "TT {op} scalar: the scalar must be finite, got {c}"
            )));
        }
        if basis && op != '*' {
            return Err(PyValueError::new_err(format!(
                "T {op} scalar on basis axes: shifting every weight does not shift the \
                 function; use T.projected() {op} {c}"
            )));
        }
        let a = self.f.tt();
        let tt = match op {
            '+' => a.add_scalar(c),
            '-' => a.add_scalar(-c),
            _ => a.scale(c),
        };
        self.derived(tt).map(Some)
    }

    fn interp_arg(&self, interp: Option<&str>) -> PyResult<Interp> {
        match interp {
            None => Ok(self.f.interp()),
            Some(s) => parse_interp(s).ok_or_else(|| {
                PyValueError::new_err(format!(
                    "interp: expected 'nearest', 'linear' or 'cubic', got '{s}'"
                ))
            }),
        }
    }
}

/// The pure-Python interop module of the package.
fn interop(py: Python<'_>) -> PyResult<Bound<'_, PyModule>> {
    py.import("tensortrain.interop")
}

/// A list of axes from a Python int or sequence; negative axes count from the end, as in
/// numpy (`-1` is the last of `d`).
fn axes_arg(axes: &Bound<'_, PyAny>, d: usize) -> PyResult<Vec<usize>> {
    let ks: Vec<i64> = if let Ok(k) = axes.extract::<i64>() {
        vec![k]
    } else {
        axes.extract::<Vec<i64>>()
            .map_err(|_| PyTypeError::new_err("axes: expected an int or a sequence of ints"))?
    };
    ks.into_iter()
        .map(|k| {
            let j = if k < 0 { k + d as i64 } else { k };
            if (0..d as i64).contains(&j) {
                Ok(j as usize)
            } else {
                Err(PyValueError::new_err(format!(
                    "axes: axis {k} is out of range for a TT with {d} axes (-{d}..{d})"
                )))
            }
        })
        .collect()
}

#[pymethods]
impl PyTT {
    /// A TT from a list of `(r_{k-1}, n_k, r_k)` arrays (`r_0 = r_d = 1`), on `domain` when
    /// given (its node counts must equal the modes), else on the index grid.
    #[staticmethod]
    #[pyo3(signature = (cores, domain=None))]
    fn from_cores(cores: &Bound<'_, PyAny>, domain: Option<PyDomain>) -> PyResult<Self> {
        let list: Vec<Bound<'_, PyAny>> = cores
            .try_iter()?
            .collect::<PyResult<_>>()
            .map_err(|_| PyTypeError::new_err("cores: expected a list of 3-D float64 arrays"))?;
        let cores = list
            .iter()
            .enumerate()
            .map(|(k, c)| convert::core_in(c, k))
            .collect::<PyResult<Vec<_>>>()?;
        let tt = TensorTrain::from_cores(cores).py()?;
        let f = match domain {
            Some(d) => TtFunction::new(tt, d.0),
            None => TtFunction::on_index_grid(tt),
        };
        Ok(PyTT::new(f.py()?))
    }

    /// Read a model file (`.ttm`) or an `.npz` file (told apart by content).
    #[staticmethod]
    fn load(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Self> {
        let f = py.allow_threads(|| TtFunction::load(&path)).py()?;
        Ok(PyTT::new(f))
    }

    /// Write to `path`: `.npz` when the extension says so (cores and nodes), the native
    /// model file otherwise (versioned and checksummed, keeps the interpolation).
    fn save(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<()> {
        py.allow_threads(|| self.f.save(&path)).py()
    }

    /// The cores, `(r_{k-1}, n_k, r_k)` float64 arrays.
    #[getter]
    fn cores<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let cores = self
            .f
            .tt()
            .cores()
            .into_iter()
            .map(|c| convert::core(py, c))
            .collect::<PyResult<Vec<_>>>()?;
        PyList::new(py, cores)
    }
    /// Ranks `r_0..r_d` (`r_0 = r_d = 1`).
    #[getter]
    fn ranks(&self) -> Vec<usize> {
        self.f.ranks().to_vec()
    }
    /// Mode sizes `n_0..n_{d-1}`.
    #[getter]
    fn modes(&self) -> Vec<usize> {
        self.f.modes().to_vec()
    }
    /// Number of dimensions `d`.
    #[getter]
    fn ndim(&self) -> usize {
        self.f.ndim()
    }
    /// The domain (discrete axes for a TT made from bare cores).
    #[getter]
    fn domain(&self) -> PyDomain {
        PyDomain(self.f.domain().clone())
    }
    /// The interpolation used by `T(x)` and `condition`: `'nearest'`, `'linear'`, `'cubic'`.
    #[getter]
    fn interp(&self) -> &'static str {
        interp_name(self.f.interp())
    }
    /// The same TT with another default interpolation.
    fn with_interp(&self, interp: &str) -> PyResult<Self> {
        let i = self.interp_arg(Some(interp))?;
        Ok(PyTT::new(self.f.clone().with_interp(i)))
    }
    /// What the cross that built this TT reported (`stop`, `sweeps`, `evals`, `ranks`,
    /// `validation_error`, `seconds`), or None.
    #[getter]
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(i) = &self.info else { return Ok(None) };
        let d = PyDict::new(py);
        d.set_item("stop", i.stop)?;
        d.set_item("sweeps", i.sweeps)?;
        d.set_item("evals", i.evals)?;
        d.set_item("cache_hits", i.cache_hits)?;
        d.set_item("ranks", self.f.ranks().to_vec())?;
        d.set_item("validation_error", i.validation_error)?;
        d.set_item("seconds", i.seconds)?;
        Ok(Some(d))
    }
    /// Number of stored parameters.
    #[getter]
    fn num_params(&self) -> usize {
        self.f.tt().num_params()
    }

    /// Entries at multi-indices: `T[idx]` with an `(N, d)` integer array gives `(N,)`; a
    /// tuple or 1-D array of `d` ints gives a float.
    fn __getitem__(&self, py: Python<'_>, idx: &Bound<'_, PyAny>) -> PyResult<PyObject> {
        let (idx, rows, single) = convert::indices(idx, self.f.modes(), "index")?;
        let tt = self.f.tt();
        let v = if rows >= RELEASE_ROWS {
            py.allow_threads(|| tt.try_eval_batch(&idx))
        } else {
            tt.try_eval_batch(&idx)
        }
        .py()?;
        if single {
            Ok(v[0].into_pyobject(py)?.into_any().unbind())
        } else {
            Ok(values(py, v).into_any().unbind())
        }
    }

    /// Values at points: `T(x)` with an `(N, d)` float array gives `(N,)` (a `(d,)` point
    /// gives a float), interpolating between the nodes (`interp` overrides the TT's).
    #[pyo3(signature = (x, interp=None))]
    fn __call__(
        &self,
        py: Python<'_>,
        x: &Bound<'_, PyAny>,
        interp: Option<&str>,
    ) -> PyResult<PyObject> {
        let interp = self.interp_arg(interp)?;
        let pts = convert::points(x, self.f.ndim(), "x")?;
        let data = pts.data();
        let f = &self.f;
        let v = if pts.rows >= RELEASE_ROWS {
            let data: &[f64] = &data;
            py.allow_threads(|| f.eval_points_with(data, interp))
        } else {
            f.eval_points_with(&data, interp)
        }
        .py()?;
        if pts.single {
            Ok(v[0].into_pyobject(py)?.into_any().unbind())
        } else {
            Ok(values(py, v).into_any().unbind())
        }
    }

    fn __add__(&self, o: &Bound<'_, PyAny>) -> PyResult<Option<Self>> {
        self.binary(o, '+')
    }
    fn __radd__(&self, o: &Bound<'_, PyAny>) -> PyResult<Option<Self>> {
        self.binary(o, '+')
    }
    fn __sub__(&self, o: &Bound<'_, PyAny>) -> PyResult<Option<Self>> {
        self.binary(o, '-')
    }
    fn __rsub__(&self, o: &Bound<'_, PyAny>) -> PyResult<Option<Self>> {
        // c - T = (-T) + c
        let neg = self.derived(self.f.tt().scale(-1.0))?;
        neg.binary(o, '+')
    }
    fn __mul__(&self, o: &Bound<'_, PyAny>) -> PyResult<Option<Self>> {
        self.binary(o, '*')
    }
    fn __rmul__(&self, o: &Bound<'_, PyAny>) -> PyResult<Option<Self>> {
        self.binary(o, '*')
    }
    fn __truediv__(&self, c: f64) -> PyResult<Self> {
        if c == 0.0 || !c.is_finite() || !(1.0 / c).is_finite() {
            return Err(PyValueError::new_err(format!(
                "TT / scalar: the divisor must be finite and nonzero (with a finite inverse), \
                 got {c}"
            )));
        }
        self.derived(self.f.tt().scale(1.0 / c))
    }
    fn __neg__(&self) -> PyResult<Self> {
        self.derived(self.f.tt().scale(-1.0))
    }

    /// Inner product `sum_i T[i] U[i]` with a TT of the same modes.
    fn dot(&self, other: &PyTT) -> PyResult<f64> {
        self.f.tt().dot(other.f.tt()).py()
    }
    /// Frobenius norm `sqrt(sum_i T[i]^2)`.
    fn norm(&self) -> f64 {
        self.f.tt().norm()
    }
    /// Sum of all entries (`axes=None`, a float), or over the given axes (a TT of the
    /// remaining axes, on their part of the domain; negative axes count from the end).
    #[pyo3(signature = (axes=None))]
    fn sum(&self, py: Python<'_>, axes: Option<&Bound<'_, PyAny>>) -> PyResult<PyObject> {
        let Some(axes) = axes else {
            return Ok(self.f.tt().sum().into_pyobject(py)?.into_any().unbind());
        };
        let axes = axes_arg(axes, self.f.ndim())?;
        let tt = self.f.tt().sum_axes(&axes).py()?;
        let free: Vec<_> = (0..self.f.ndim())
            .filter(|k| !axes.contains(k))
            .map(|k| self.f.domain().axis(k).clone())
            .collect();
        let dom = tensortrain::Domain::new(free).py()?;
        let f = TtFunction::new(tt, dom).py()?.with_interp(self.f.interp());
        Ok(Py::new(py, PyTT::new(f))?.into_any())
    }
    /// Integral over the domain by each axis's quadrature (`axes=None`, a float), or over
    /// the given axes (a TT of the remaining axes; negative axes count from the end): the
    /// marginal of a density.
    #[pyo3(signature = (axes=None))]
    fn integrate(&self, py: Python<'_>, axes: Option<&Bound<'_, PyAny>>) -> PyResult<PyObject> {
        match axes {
            None => Ok(self
                .f
                .integral()
                .py()?
                .into_pyobject(py)?
                .into_any()
                .unbind()),
            Some(a) => {
                let f = self.f.integrate_axes(&axes_arg(a, self.f.ndim())?).py()?;
                Ok(Py::new(py, PyTT::new(f))?.into_any())
            }
        }
    }
    /// `int T(x)^2 dx` over the domain in closed form (thesis eq. 2.21: the basis's exact
    /// Gram matrices on basis axes, each axis's quadrature on nodal axes): the normalizer of
    /// the density `T^2 / Z`.
    fn integrate_squared(&self, py: Python<'_>) -> PyResult<f64> {
        let f = &self.f;
        py.allow_threads(|| f.squared_integral()).py()
    }
    /// The TT on nodes: every basis axis replaced by a uniform axis on the same interval
    /// whose entries are the function at its nodes (exact there, interpolated between them);
    /// a TT without basis axes is returned as is.
    fn projected(&self, py: Python<'_>) -> PyResult<Self> {
        let f = &self.f;
        Ok(PyTT::new(py.allow_threads(|| f.projected()).py()?))
    }
    /// TT-rounding: drop singular values below relative Frobenius accuracy `tol`, ranks at
    /// most `max_rank`.
    #[pyo3(signature = (tol, max_rank=None))]
    fn round(&self, py: Python<'_>, tol: f64, max_rank: Option<usize>) -> PyResult<Self> {
        let tt = self.f.tt();
        let r = py
            .allow_threads(|| tt.round(tol, max_rank.unwrap_or(usize::MAX)))
            .py()?;
        self.derived(r)
    }
    /// The dense tensor `(n_0, ..., n_{d-1})`; refused above 2^27 entries.
    fn full<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let modes = self.f.modes().to_vec();
        let numel = modes.iter().try_fold(1usize, |a, &n| a.checked_mul(n));
        if numel.is_none_or(|n| n > MAX_FULL) {
            return Err(PyValueError::new_err(format!(
                "full(): the dense tensor of modes {modes:?} would have more than 2^27 entries \
                 (1 GiB); evaluate T[idx] at the entries you need instead"
            )));
        }
        let tt = self.f.tt();
        let v = py.allow_threads(|| tt.full()).py()?;
        Ok(values(py, v).reshape(modes)?.into_any())
    }
    /// The function of the remaining axes with some axes fixed: `fixed` maps axis -> value
    /// (a point coordinate, interpolated; a category on discrete axes).
    #[pyo3(signature = (fixed, interp=None))]
    fn condition(
        &self,
        fixed: std::collections::BTreeMap<usize, f64>,
        interp: Option<&str>,
    ) -> PyResult<Self> {
        let interp = self.interp_arg(interp)?;
        let pairs: Vec<(usize, f64)> = fixed.into_iter().collect();
        Ok(PyTT::new(self.f.condition_with(&pairs, interp).py()?))
    }
    /// As `condition`, at grid indices: `fixed` maps axis -> index.
    fn condition_idx(&self, fixed: std::collections::BTreeMap<usize, usize>) -> PyResult<Self> {
        let pairs: Vec<(usize, usize)> = fixed.into_iter().collect();
        Ok(PyTT::new(self.f.condition_idx(&pairs).py()?))
    }
    /// `n` samples `(n, d)` of `Pr ∝ T^2` (`density='squared'`) or `Pr ∝ T` (`'linear'`,
    /// for a nonnegative TT); `alpha` in `[0, 1)` concentrates them on the modes; `spread`
    /// spreads continuous samples over their node's cell. Deterministic for a seed.
    #[pyo3(signature = (n, alpha=0.0, seed=0, density="squared", spread=false))]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        n: usize,
        alpha: f64,
        seed: u64,
        density: &str,
        spread: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let kind = match density {
            "squared" => DensityKind::Squared,
            "linear" => DensityKind::Linear,
            s => {
                return Err(PyValueError::new_err(format!(
                    "density: expected 'squared' or 'linear', got '{s}'"
                )))
            }
        };
        let params = SampleParams::default()
            .alpha(alpha)
            .seed(seed)
            .spread(spread);
        let f = &self.f;
        let v = py.allow_threads(|| f.sample(n, kind, &params)).py()?;
        convert::batch(py, v, self.f.ndim())
    }
    /// The point of each multi-index `(N, d)` (integers) on the domain, `(N, d)` floats.
    fn points<'py>(&self, py: Python<'py>, idx: &Bound<'_, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let (idx, _, _) = convert::indices(idx, self.f.modes(), "idx")?;
        let d = self.f.ndim();
        let v: Vec<f64> = idx.chunks(d.max(1)).flat_map(|i| self.f.point(i)).collect();
        convert::batch(py, v, d)
    }
    fn __repr__(&self) -> String {
        format!(
            "TT(ndim={}, modes={:?}, ranks={:?}, interp='{}')",
            self.f.ndim(),
            self.f.modes(),
            self.f.ranks(),
            self.interp()
        )
    }
    /// The cores as teneva's list of arrays (`tensortrain.interop.to_teneva`).
    fn to_teneva<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        interop(slf.py())?.call_method1("to_teneva", (slf,))
    }
    /// A `tntorch.Tensor` with the same cores (`tensortrain.interop.to_tntorch`; needs tntorch).
    fn to_tntorch<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        interop(slf.py())?.call_method1("to_tntorch", (slf,))
    }
    /// A TT from teneva's list of cores, on `domain` (default: the index grid).
    #[staticmethod]
    #[pyo3(signature = (cores, domain=None))]
    fn from_teneva(cores: &Bound<'_, PyAny>, domain: Option<PyDomain>) -> PyResult<Self> {
        Self::from_cores(cores, domain)
    }
}
