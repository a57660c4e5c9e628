//! What the `tt ttpi` subcommands share: the system of `--system`, policies, tables of rows.

use crate::common::error::rob_err;
use crate::common::{read_table, usage, write_table};
use anyhow::{Context, Result};
use robotics::ttpi::{system_by_name, Policy, System};
use std::path::Path;

/// The built-in system `name` (with `actuators` for hard-move), as a usage error when unknown.
pub fn system(name: &str, actuators: Option<usize>) -> Result<Box<dyn System>> {
    system_by_name(name, actuators).map_err(|e| match e {
        robotics::Error::InvalidParam { name: "system", .. } => {
            usage(format!("--system: {}", inner(&e)))
        }
        robotics::Error::InvalidParam {
            name: "actuators", ..
        } => usage(format!("--actuators: {}", inner(&e))),
        other => rob_err(other),
    })
}

fn inner(e: &robotics::Error) -> String {
    match e {
        robotics::Error::InvalidParam { reason, .. } => reason.clone(),
        other => other.to_string(),
    }
}

/// A saved policy and its system; with `expect`, a policy for another system is a usage
/// error.
pub fn policy(path: &Path, expect: Option<&str>) -> Result<(Policy, Box<dyn System>)> {
    let (p, sys) = Policy::load(path)
        .map_err(rob_err)
        .with_context(|| format!("cannot use '{}' as a policy", path.display()))?;
    if let Some(want) = expect {
        if want != sys.name() {
            return Err(usage(format!(
                "--policy '{}' was trained for system '{}', not '{want}' (--system)",
                path.display(),
                sys.name()
            )));
        }
    }
    Ok((p, sys))
}

/// Rows of `width` numbers from `.npy` (2-D, or 1-D for one row) or `.csv`, at least one;
/// `flag` names the option in messages.
pub fn read_rows(path: &Path, width: usize, flag: &str, what: &str) -> Result<Vec<f64>> {
    let (shape, data) = read_table(path, flag)?;
    let cols = match shape.as_slice() {
        [n] if *n == width => width,
        [_, c] => *c,
        s => {
            return Err(usage(format!(
                "{flag} '{}' has shape {s:?}; give rows of {width} {what}",
                path.display()
            )))
        }
    };
    if cols != width {
        return Err(usage(format!(
            "{flag} '{}' has rows of {cols} numbers, the system's {what} have {width}",
            path.display()
        )));
    }
    Ok(data)
}

/// Rows of `cols` numbers to `.csv` (by extension) or `.npy`.
pub fn write_rows(path: &Path, cols: usize, data: &[f64]) -> Result<()> {
    write_table(
        path,
        cols,
        data,
        |v| format!("{v:e}"),
        || tensortrain::io::npy::write_npy_f64(path, &[data.len() / cols.max(1), cols], data),
    )
}
