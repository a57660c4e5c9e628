//! Python bindings of the `tensortrain` library: the extension module
//! `tensortrain._tensortrain`, wrapped by the pure-Python package `tensortrain`
//! (`crates/python/python/tensortrain`), built with maturin (abi3, CPython >= 3.9).
//!
//! # Data layout
//!
//! - Cores cross the boundary as numpy arrays of shape `(r_{k-1}, n_k, r_k)`, `float64`.
//!   The library stores each core column-major (entry `(a, i, b)` at `a + r_{k-1} (i + n_k
//!   b)`), so `TT` hands them out as Fortran-ordered arrays (one copy out of the
//!   shared buffer) and takes any layout in (read in Fortran order, one copy).
//! - Batches are row-major `(N, d)`: points `float64`, multi-indices any integer dtype.
//!   A C-contiguous `float64` batch is read in place (no copy); other layouts and lossless
//!   dtypes are converted once (module `convert`).
//! - Results are fresh `(N,)` `float64` arrays that own the library's output vector (no copy).
//!
//! # Threads
//!
//! Every call that may run long (cross, rounding, sampling, evaluation of large batches)
//! releases the GIL; a Python callable given to cross takes it back for each batch.
//!
//! # Errors
//!
//! Library errors become Python exceptions carrying the library's message (`to_py_err`):
//! `ValueError` for unusable input, `OSError` for files (unreadable or corrupt), and
//! `RuntimeError` for the rest.

mod convert;
mod cross;
mod domain;
mod ergodic;
mod fit;
mod robot;
mod tt;
mod ttgo;
mod ttpi;

use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use tensortrain::Error;

/// The Python exception for a library error, with the library's message.
pub(crate) fn to_py_err(e: Error) -> PyErr {
    let msg = e.to_string();
    match e {
        Error::InvalidParam { .. }
        | Error::Shape(_)
        | Error::NonFinite { .. }
        | Error::OutOfDomain(_)
        | Error::NotPositiveDefinite(_)
        | Error::Expr(_) => PyValueError::new_err(msg),
        // The library's remedy names the command-line flag; say the Python one too.
        Error::TooLarge(_) => PyValueError::new_err(format!(
            "{msg} (in Python: tensortrain.set_max_memory(\"16G\"), say)"
        )),
        // A missing file is FileNotFoundError (an OSError), as Python's own open() says.
        Error::Io(io) if io.kind() == std::io::ErrorKind::NotFound => {
            pyo3::exceptions::PyFileNotFoundError::new_err(msg)
        }
        Error::Io(_) | Error::Format(_) => PyOSError::new_err(msg),
        _ => PyRuntimeError::new_err(msg),
    }
}

/// The Python exception for an error of the robotics crate: its library errors as
/// [`to_py_err`], invalid parameters and shapes as `ValueError`, the rest `RuntimeError`.
pub(crate) fn rob_err(e: robotics::Error) -> PyErr {
    match e {
        robotics::Error::Tt(e) => to_py_err(e),
        robotics::Error::InvalidParam { .. }
        | robotics::Error::Shape(_)
        | robotics::Error::NonUnitQuaternion { .. } => PyValueError::new_err(e.to_string()),
        e => PyRuntimeError::new_err(e.to_string()),
    }
}

/// The library's text (errors, build reports) with the CLI's flags said as the Python
/// keywords: the few that differ in form first, then any `--word-word` as `word_word`.
pub(crate) fn python_words(msg: &str) -> String {
    let msg = msg
        .replace("pass --extrapolate", "pass extrapolate=True")
        .replace("(--transform exp-neg)", "(transform='exp_neg')")
        .replace("(--robot PATH.urdf)", "(Robot('PATH.urdf'))")
        .replace("(--tip LINK)", "(tip='LINK')")
        .replace("(--joint-limits ", "(joint_limits={")
        .replace("=LO:HI)", ": (LO, HI)})");
    let mut out = String::with_capacity(msg.len());
    let mut rest = msg.as_str();
    while let Some(i) = rest.find("--") {
        out.push_str(&rest[..i]);
        let tail = &rest[i + 2..];
        let n = tail
            .find(|c: char| !(c.is_ascii_lowercase() || c == '-'))
            .unwrap_or(tail.len());
        if n > 0 && tail.starts_with(|c: char| c.is_ascii_lowercase()) {
            out.push_str(&tail[..n].replace('-', "_"));
        } else {
            out.push_str("--");
            out.push_str(&tail[..n]);
        }
        rest = &tail[n..];
    }
    out.push_str(rest);
    out
}

/// `Result` of the library mapped to a Python result.
pub(crate) trait IntoPy<T> {
    /// Map the error with [`to_py_err`].
    fn py(self) -> PyResult<T>;
}

impl<T> IntoPy<T> for tensortrain::Result<T> {
    fn py(self) -> PyResult<T> {
        self.map_err(to_py_err)
    }
}

/// The process-wide memory limit in bytes that every user-sized allocation is checked
/// against (default: half of the RAM, or of `ulimit -v` where smaller).
#[pyfunction]
fn max_memory() -> usize {
    tensortrain::memory::limit()
}

/// Set the memory limit: bytes as an int, or a size such as `"8G"` or `"512M"` (K, M, G, T
/// are powers of 1024); `None` restores the default. Returns the new limit in bytes.
#[pyfunction]
#[pyo3(signature = (size))]
fn set_max_memory(size: Option<&Bound<'_, PyAny>>) -> PyResult<usize> {
    let bytes = match size {
        None => None,
        Some(s) => Some(if let Ok(b) = s.extract::<u64>() {
            usize::try_from(b).unwrap_or(usize::MAX)
        } else if let Ok(t) = s.extract::<String>() {
            tensortrain::memory::parse_size(&t).py()?
        } else {
            return Err(pyo3::exceptions::PyTypeError::new_err(
                "set_max_memory: give bytes as an int >= 1, a size such as '8G', or None",
            ));
        }),
    };
    tensortrain::memory::set_limit(bytes).py()?;
    Ok(tensortrain::memory::limit())
}

#[pymodule]
fn _tensortrain(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<domain::PyAxis>()?;
    m.add_class::<domain::PyDomain>()?;
    m.add_class::<tt::PyTT>()?;
    m.add_function(wrap_pyfunction!(cross::cross, m)?)?;
    m.add_class::<ttgo::PyTtgo>()?;
    m.add_function(wrap_pyfunction!(ttgo::build, m)?)?;
    m.add_function(wrap_pyfunction!(ttgo::load, m)?)?;
    m.add_class::<ergodic::PyController>()?;
    // A submodule: its `load` and `train` would clash with other names at the top level. Named
    // as the package's module that re-exports it, so that its functions' `__module__` is it.
    let ttpi = PyModule::new(m.py(), "tensortrain.ttpi")?;
    ttpi::register(&ttpi)?;
    m.add("ttpi", ttpi)?;
    let fit = PyModule::new(m.py(), "tensortrain.fit")?;
    fit::register(&fit)?;
    m.add("fit", fit)?;
    let robot = PyModule::new(m.py(), "tensortrain.robot")?;
    robot::register(&robot)?;
    m.add("robot", robot)?;
    m.add_function(wrap_pyfunction!(max_memory, m)?)?;
    m.add_function(wrap_pyfunction!(set_max_memory, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
