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

/// Checks that `path`, given with `flag`, names a table file: `.npy` or `.csv` (any case).
/// Commands call it before their work, so a typo costs no computation.
///
/// # Errors
/// A usage error naming the flag, the path and the two extensions.
pub fn check_table_path(path: &Path, flag: &str) -> Result<()> {
    if has_ext(path, "npy") || has_ext(path, "csv") {
        check_output_path(path, flag)
    } else {
        Err(super::usage(format!(
            "{flag} '{}': use the extension .npy (numpy, full precision) or .csv (text)",
            path.display()
        )))
    }
}

/// Checks that a file can be created at `path`, given with `flag`: it is not a folder and
/// its folder exists. Commands call it before their work, so that a typo in a folder name
/// does not throw away a finished run; permissions are left to the write, whose error names
/// the path.
///
/// # Errors
/// A usage error naming the flag and the path.
pub fn check_output_path(path: &Path, flag: &str) -> Result<()> {
    let ends_in_separator = path
        .to_str()
        .and_then(|s| s.chars().last())
        .is_some_and(std::path::is_separator);
    if path.is_dir() || ends_in_separator {
        return Err(super::usage(format!(
            "{flag} '{}' names a folder: give a file name (e.g. '{}')",
            path.display(),
            path.join("out").display()
        )));
    }
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => return Ok(()),
    };
    if folder.is_dir() {
        Ok(())
    } else {
        Err(super::usage(format!(
            "{flag} '{}': the folder '{}' does not exist; create it first (mkdir -p) or \
             give another path",
            path.display(),
            folder.display()
        )))
    }
}

/// A row-major `rows x cols` table to `.csv` (values as `fmt` prints them) or to `.npy` with
/// `npy`.
///
/// # Errors
/// A usage error for another extension ([`check_table_path`]); the write's error, naming
/// the path.
pub fn write_table<T: Copy>(
    path: &Path,
    cols: usize,
    data: &[T],
    fmt: impl Fn(T) -> String,
    npy: impl FnOnce() -> tensortrain::Result<()>,
) -> Result<()> {
    check_table_path(path, "the output")?;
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

/// Significant digits of [`num`]: enough to compare two numbers, few enough to read.
pub const DIGITS: usize = 4;

/// Significant digits of [`num_full`], for results a user reads off (values, coordinates).
pub const DIGITS_FULL: usize = 6;

/// A number as a person reads it: [`DIGITS`] significant digits ([`num_sig`]).
pub fn num(v: f64) -> String {
    num_sig(v, DIGITS)
}

/// A number with [`DIGITS_FULL`] significant digits ([`num_sig`]).
pub fn num_full(v: f64) -> String {
    num_sig(v, DIGITS_FULL)
}

/// A number rounded to `sig` significant digits (at least 1), without trailing zeros: plain
/// decimals for magnitudes from 0.001 to below 1e6 (`0.02020`, `142.9`, `123457`: an integer
/// part is never cut), scientific notation outside (`1.235e8`, `2.5e-7`); `0`, `NaN`, `inf`
/// and `-inf` as such (and `-0` as `0`). JSON output keeps full precision; this is for the
/// human-readable lines.
pub fn num_sig(v: f64, sig: usize) -> String {
    if v.is_nan() {
        return "NaN".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf".into() } else { "-inf".into() };
    }
    if v == 0.0 {
        return "0".into();
    }
    let sig = sig.max(1);
    // The exponent after rounding to `sig` digits (9.9996 at 4 digits is 1.000e1).
    let sci = format!("{:.*e}", sig - 1, v);
    let (mantissa, exp) = sci.split_once('e').expect("`{:e}` writes an exponent");
    let exp: i32 = exp.parse().expect("`{:e}` writes an integer exponent");
    if (-3..6).contains(&exp) {
        let decimals = (sig as i32 - 1 - exp).max(0) as usize;
        let s = trim_zeros(&format!("{v:.decimals$}"));
        if s == "-0" {
            "0".into()
        } else {
            s
        }
    } else {
        format!("{}e{exp}", trim_zeros(mantissa))
    }
}

/// `1.500` -> `1.5`, `2.000` -> `2`; integers unchanged.
fn trim_zeros(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

/// Numbers as `[a, b, c]`, each with `sig` significant digits ([`num_sig`]).
pub fn nums(v: &[f64], sig: usize) -> String {
    let items: Vec<String> = v.iter().map(|&x| num_sig(x, sig)).collect();
    format!("[{}]", items.join(", "))
}

/// A count and its noun, plural unless the count is 1: `1 sweep`, `3 sweeps`, `0 sweeps`.
pub fn count(n: usize, noun: &str) -> String {
    count_as(n, noun, &format!("{noun}s"))
}

/// [`count`] with an irregular plural: `count_as(1, "query", "queries")`.
pub fn count_as(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// A duration in seconds with three significant digits in a unit that suits it: `19.5 µs`,
/// `8.33 ms`, `2.59 s`.
pub fn duration(seconds: f64) -> String {
    let a = seconds.abs();
    if !a.is_finite() || a >= 1.0 || a == 0.0 {
        format!("{} s", num_sig(seconds, 3))
    } else if a >= 1e-3 {
        format!("{} ms", num_sig(seconds * 1e3, 3))
    } else if a >= 1e-6 {
        format!("{} µs", num_sig(seconds * 1e6, 3))
    } else {
        format!("{} ns", num_sig(seconds * 1e9, 3))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_plainly() {
        assert_eq!(num(0.0), "0");
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(f64::NAN), "NaN");
        assert_eq!(num(f64::INFINITY), "inf");
        assert_eq!(num(f64::NEG_INFINITY), "-inf");
        assert_eq!(num(1e-300), "1e-300");
        assert_eq!(num(-2.5e-7), "-2.5e-7");
        assert_eq!(num(123456789.0), "1.235e8");
        assert_eq!(num(123456.7), "123457");
        assert_eq!(num(9.999961340462643e-1), "1");
        assert_eq!(num_full(9.999961340462643e-1), "0.999996");
        assert_eq!(num(0.020202020202020332), "0.0202");
        assert_eq!(num(-0.02020202020202011), "-0.0202");
        assert_eq!(num(142.8689), "142.9");
        assert_eq!(num(-1.5), "-1.5");
        assert_eq!(num(100.0), "100");
        assert_eq!(num(0.001), "0.001");
        assert_eq!(num(0.00099996), "0.001");
        assert_eq!(num(0.0009999), "9.999e-4");
        assert_eq!(num(999999.7), "1e6");
        assert_eq!(num(-1e-12), "-1e-12");
        assert_eq!(num(f64::MAX), "1.798e308");
        assert_eq!(num(f64::MIN_POSITIVE), "2.225e-308");
        assert_eq!(num(5e-324), "4.941e-324");
        assert_eq!(num_sig(2.71, 0), "3");
        assert_eq!(nums(&[3.0, -0.5, 1e-9], 4), "[3, -0.5, 1e-9]");
        assert_eq!(nums(&[], 4), "[]");
    }

    #[test]
    fn counts_and_durations() {
        assert_eq!(count(1, "sweep"), "1 sweep");
        assert_eq!(count(0, "sweep"), "0 sweeps");
        assert_eq!(count(2, "solution"), "2 solutions");
        assert_eq!(count_as(1, "query", "queries"), "1 query");
        assert_eq!(count_as(7, "query", "queries"), "7 queries");
        assert_eq!(duration(2.5912), "2.59 s");
        assert_eq!(duration(0.008329), "8.33 ms");
        assert_eq!(duration(1.95e-5), "19.5 µs");
        assert_eq!(duration(4.4e-7), "440 ns");
        assert_eq!(duration(0.0), "0 s");
        assert_eq!(duration(f64::NAN), "NaN s");
        assert_eq!(duration(1234.6), "1235 s");
    }
}
