//! What the files of the `ttpi` submodule share: error messages and argument checks.

use crate::rob_err;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyValueError};
use pyo3::prelude::*;
use robotics::ttpi::System;
use std::path::Path;

/// `ValueError` for an invalid input, with the system's coordinate names appended; other
/// errors as [`rob_err`].
pub(super) fn input_err(e: robotics::Error, what: &str, sys: &dyn System) -> PyErr {
    match e {
        robotics::Error::InvalidParam { reason, .. } => PyValueError::new_err(format!(
            "{what}: {reason} (system '{}': {})",
            sys.name(),
            sys.state_names().join(", ")
        )),
        other => rob_err(other),
    }
}

/// An error about a file: `OSError` or `ValueError` (a file that is not what `what` says)
/// naming the path.
pub(super) fn file_err(e: robotics::Error, path: &Path, what: &str) -> PyErr {
    let msg = match &e {
        robotics::Error::InvalidParam { reason, .. } => reason.clone(),
        other => other.to_string(),
    };
    let msg = format!("cannot use '{}' as {what}: {msg}", path.display());
    match e {
        robotics::Error::InvalidParam { .. } => PyValueError::new_err(msg),
        robotics::Error::Tt(tensortrain::Error::Io(io))
            if io.kind() == std::io::ErrorKind::NotFound =>
        {
            PyFileNotFoundError::new_err(msg)
        }
        robotics::Error::Tt(tensortrain::Error::Io(_) | tensortrain::Error::Format(_)) => {
            PyOSError::new_err(msg)
        }
        other => rob_err(other),
    }
}

/// Refuse a `.npz` path for a policy: it keeps no metadata, so the policy would not know its
/// system.
pub(super) fn check_ttm(path: &Path, what: &str) -> PyResult<()> {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("npz"))
    {
        return Err(PyValueError::new_err(format!(
            "{what}: a policy must be a .ttm file, not '{}' (.npz keeps no metadata, so the policy would not know its system)",
            path.display()
        )));
    }
    Ok(())
}

/// The Python type name of `v`, for messages.
pub(super) fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}
