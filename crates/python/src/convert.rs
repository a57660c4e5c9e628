//! numpy arrays in and out.
//!
//! Inputs are taken as any array-like: a C-contiguous `float64` array is borrowed in place;
//! other layouts are copied; integer, unsigned, `float16` and `float32` arrays are converted
//! to `float64` (exact for them; `int64` values beyond `2^53` are rejected); anything else is
//! a `TypeError` naming the expected dtype and shape. Multi-indices take any integer dtype.

use numpy::ndarray::{Array1, Array3, ShapeBuilder};
use numpy::{
    IntoPyArray, PyArray1, PyArray3, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyAnyMethods;
use std::borrow::Cow;

/// Largest integer that `float64` holds exactly.
const MAX_EXACT_INT: f64 = 9_007_199_254_740_992.0;

/// `numpy.asarray(obj)` and its dtype kind character and item size.
fn asarray<'py>(obj: &Bound<'py, PyAny>) -> PyResult<(Bound<'py, PyAny>, char, usize)> {
    let np = obj.py().import("numpy")?;
    let arr = np.call_method1("asarray", (obj,))?;
    let dtype = arr.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    let size: usize = dtype.getattr("itemsize")?.extract()?;
    Ok((arr, kind.chars().next().unwrap_or('O'), size))
}

/// A batch of points, borrowed in place when the input is a C-contiguous `float64` array.
pub(crate) struct Points<'py> {
    arr: PyReadonlyArray2<'py, f64>,
    /// Number of rows.
    pub rows: usize,
    /// Whether the input was a single point (1-D).
    pub single: bool,
}

impl Points<'_> {
    /// The row-major data (a copy only for a non-contiguous array).
    pub fn data(&self) -> Cow<'_, [f64]> {
        // `as_slice` also accepts Fortran order, whose memory is not row-major.
        match self.arr.as_slice() {
            Ok(s) if self.arr.is_c_contiguous() => Cow::Borrowed(s),
            _ => Cow::Owned(self.arr.as_array().iter().copied().collect()),
        }
    }
}

/// Read `obj` as a float64 batch `(N, d)`, or `(d,)` for one point (see [`Points`]); `what`
/// names the argument in messages.
pub(crate) fn points<'py>(obj: &Bound<'py, PyAny>, d: usize, what: &str) -> PyResult<Points<'py>> {
    let expected =
        || format!("{what}: expected a float64 array of shape (N, {d}) (or ({d},) for one point)");
    let (arr, single) = if let Ok(a) = obj.downcast::<numpy::PyArray2<f64>>() {
        (a.clone(), false)
    } else {
        let (arr, kind, size) = asarray(obj)?;
        if !(matches!(kind, 'f' if size <= 8) || matches!(kind, 'i' | 'u')) {
            let dt: String = arr.getattr("dtype")?.str()?.extract()?;
            return Err(PyTypeError::new_err(format!(
                "{}, got dtype {dt}",
                expected()
            )));
        }
        if matches!(kind, 'i' | 'u') && size == 8 {
            let big: bool = obj
                .py()
                .import("numpy")?
                .call_method1("abs", (arr.call_method1("astype", ("float64",))?,))?
                .call_method0("max")
                .and_then(|m| m.extract::<f64>())
                .map(|m| m > MAX_EXACT_INT)
                .unwrap_or(false);
            if big {
                return Err(PyTypeError::new_err(format!(
                    "{}: integers above 2^53 do not convert to float64 exactly",
                    expected()
                )));
            }
        }
        let (arr, single) = cast_2d(&arr, "float64", &expected)?;
        (arr.downcast_into::<numpy::PyArray2<f64>>()?, single)
    };
    let a = arr.readonly();
    let shape = a.shape().to_vec();
    if shape[1] != d {
        let got = if single {
            vec![shape[1]]
        } else {
            shape.clone()
        };
        return Err(PyValueError::new_err(format!(
            "{}, got shape {got:?}",
            expected()
        )));
    }
    Ok(Points {
        arr: a,
        rows: shape[0],
        single,
    })
}

/// `arr` cast to `dtype` as a 2-D array: a 1-D array becomes one row (and `true` says so);
/// any other number of dimensions is a `ValueError` that starts with `expected()`.
fn cast_2d<'py>(
    arr: &Bound<'py, PyAny>,
    dtype: &str,
    expected: &dyn Fn() -> String,
) -> PyResult<(Bound<'py, PyAny>, bool)> {
    let arr = arr.call_method1("astype", (dtype,))?;
    let nd: usize = arr.getattr("ndim")?.extract()?;
    match nd {
        2 => Ok((arr, false)),
        1 => Ok((arr.call_method1("reshape", ((1usize, -1isize),))?, true)),
        _ => {
            let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
            Err(PyValueError::new_err(format!(
                "{}, got shape {shape:?}",
                expected()
            )))
        }
    }
}

/// Read `obj` as a batch of multi-indices `(N, d)` in range of `modes` (row-major `usize`)
/// and whether it was a single one (1-D).
pub(crate) fn indices(
    obj: &Bound<'_, PyAny>,
    modes: &[usize],
    what: &str,
) -> PyResult<(Vec<usize>, usize, bool)> {
    let d = modes.len();
    let expected = || {
        format!(
            "{what}: expected an integer array of shape (N, {d}) (or ({d},) for one multi-index)"
        )
    };
    let (arr, kind, _) = asarray(obj)?;
    if !matches!(kind, 'i' | 'u') {
        let dt: String = arr.getattr("dtype")?.str()?.extract()?;
        return Err(PyTypeError::new_err(format!(
            "{}, got dtype {dt}",
            expected()
        )));
    }
    let (arr, single) = cast_2d(&arr, "int64", &expected)?;
    let a = arr.downcast::<numpy::PyArray2<i64>>()?.readonly();
    let shape = a.shape().to_vec();
    if shape[1] != d {
        return Err(PyValueError::new_err(format!(
            "{}, got shape {shape:?}",
            expected()
        )));
    }
    let mut out = Vec::with_capacity(shape[0] * d);
    for (j, &v) in a.as_array().iter().enumerate() {
        let k = j % d;
        if v < 0 || v as u64 >= modes[k] as u64 {
            return Err(PyValueError::new_err(format!(
                "{what}: index {v} at row {}, axis {k} is out of range 0..{}",
                j / d,
                modes[k]
            )));
        }
        out.push(v as usize);
    }
    Ok((out, shape[0], single))
}

/// A vector of values as a 1-D float64 array (owning the vector, no copy).
pub(crate) fn values(py: Python<'_>, v: Vec<f64>) -> Bound<'_, PyArray1<f64>> {
    Array1::from_vec(v).into_pyarray(py)
}

/// A row-major `rows x cols` batch as a 2-D array (owning the vector, no copy).
pub(crate) fn batch(py: Python<'_>, v: Vec<f64>, cols: usize) -> PyResult<Bound<'_, PyAny>> {
    let rows = v.len().checked_div(cols).unwrap_or(0);
    Ok(values(py, v).reshape([rows, cols])?.into_any())
}

/// A column-major core as a Fortran-ordered `(r0, n, r1)` array.
pub(crate) fn core<'py>(
    py: Python<'py>,
    c: tensortrain::Core,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let a = Array3::from_shape_vec((c.r0, c.n, c.r1).f(), c.data)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py))
}

/// Read a core `(r0, n, r1)` of any layout and lossless dtype (see the module docs).
pub(crate) fn core_in(obj: &Bound<'_, PyAny>, k: usize) -> PyResult<tensortrain::Core> {
    let what = format!("core {k}");
    let (arr, kind, size) = asarray(obj)?;
    if !(matches!(kind, 'f' if size <= 8) || matches!(kind, 'i' | 'u')) {
        let dt: String = arr.getattr("dtype")?.str()?.extract()?;
        return Err(PyTypeError::new_err(format!(
            "{what}: expected a float64 array of shape (r_{{k-1}}, n_k, r_k), got dtype {dt}"
        )));
    }
    let arr = arr.call_method1("astype", ("float64",))?;
    let a = arr.downcast::<PyArray3<f64>>().map_err(|_| {
        let shape: Vec<usize> = arr.getattr("shape").and_then(|s| s.extract()).unwrap_or_default();
        PyValueError::new_err(format!(
            "{what}: expected a 3-D float64 array of shape (r_{{k-1}}, n_k, r_k), got shape {shape:?}"
        ))
    })?;
    let ro = a.readonly();
    let v = ro.as_array();
    let (r0, n, r1) = v.dim();
    // Column-major order: the reversed axes iterated in logical order.
    let data: Vec<f64> = v.reversed_axes().iter().copied().collect();
    Ok(tensortrain::Core { r0, n, r1, data })
}
