//! Output: [`outln!`] for stdout lines (a closed stdout ends the command quietly) and
//! [`write_table`] for `.csv`/`.npy` tables. With `--json`, every command prints one JSON
//! object as the last line of stdout.

use super::error::StdoutClosed;
use super::model::has_ext;
use anyhow::{Context, Result};
use std::io::Write as _;
use std::path::Path;

/// `println!` that returns from the enclosing function with an error instead of panicking
/// when stdout cannot be written: [`StdoutClosed`] when the reader went away (`main` exits
/// quietly with 0), otherwise a failure naming stdout.
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::common::output::print_line(format_args!($($arg)*))?
    };
}
pub(crate) use outln;

/// Writes one line to stdout (see [`outln!`]).
///
/// # Errors
/// [`StdoutClosed`] on a broken pipe; any other write error, with context.
pub fn print_line(args: std::fmt::Arguments<'_>) -> Result<()> {
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{args}") {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
            Err(anyhow::Error::new(StdoutClosed))
        }
        Err(e) => Err(anyhow::Error::new(e).context("cannot write to stdout")),
    }
}

/// A row-major `rows x cols` table to `.csv` (values as `fmt` prints them) or, otherwise,
/// to `.npy` with `npy`.
///
/// # Errors
/// The write's error, naming the path.
pub fn write_table<T: Copy>(
    path: &Path,
    cols: usize,
    data: &[T],
    fmt: impl Fn(T) -> String,
    npy: impl FnOnce() -> tensortrain::Result<()>,
) -> Result<()> {
    let r = if has_ext(path, "csv") {
        let mut s = String::with_capacity(data.len() * 12);
        for row in data.chunks(cols.max(1)) {
            let line: Vec<String> = row.iter().map(|&v| fmt(v)).collect();
            s.push_str(&line.join(","));
            s.push('\n');
        }
        std::fs::write(path, s).map_err(tensortrain::Error::from)
    } else {
        npy()
    };
    r.with_context(|| format!("cannot write '{}'", path.display()))
}
