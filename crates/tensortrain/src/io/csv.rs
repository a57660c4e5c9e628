//! Reading numeric tables from CSV or whitespace-separated text.
//!
//! Fields are separated by commas (spaces around them are ignored: `1, 2, 3` is three
//! fields) or, on lines without a comma, by runs of spaces and tabs. Blank lines and lines starting with `#` are skipped. If the
//! first remaining line does not parse as numbers it is taken as a header and skipped. Every
//! row must have the same number of fields. Values are parsed as `f64` (`nan` and `inf` are
//! accepted as Rust spells them; the caller decides whether they are allowed).
//!
//! The result is `(rows, cols, data)` with `data` row-major (`rows x cols`), the layout of
//! point batches.

use crate::error::{Error, Result};
use std::path::Path;

/// Read a numeric table from a file (see the module docs).
///
/// # Errors
/// [`Error::Io`] if the file cannot be read; [`Error::Format`] as [`parse_csv`], prefixed by
/// the path.
pub fn read_csv(path: impl AsRef<Path>) -> Result<(usize, usize, Vec<f64>)> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path)?;
    parse_csv(&text).map_err(|e| match e {
        Error::Format(m) => Error::Format(format!("{}: {m}", path.display())),
        e => e,
    })
}

/// Parse a numeric table (see the module docs) into `(rows, cols, data)`, row-major.
///
/// # Errors
/// [`Error::Format`] naming the line (1-based) and column of a field that is not a number,
/// an empty field, a row of the wrong length, or a table without data rows.
pub fn parse_csv(text: &str) -> Result<(usize, usize, Vec<f64>)> {
    let mut cols = None;
    let mut rows = 0usize;
    let mut data = Vec::new();
    let mut first = true;
    for (lineno, line) in text.lines().enumerate().map(|(i, l)| (i + 1, l)) {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields = split_fields(line);
        let parsed: Vec<std::result::Result<f64, ()>> = fields
            .iter()
            .map(|f| f.parse::<f64>().map_err(|_| ()))
            .collect();
        if first {
            first = false;
            if fields
                .iter()
                .zip(&parsed)
                .any(|(f, p)| !f.is_empty() && p.is_err())
            {
                // A header line: skip it.
                continue;
            }
        }
        let n = fields.len();
        match cols {
            None => cols = Some(n),
            Some(c) if c != n => {
                return Err(Error::Format(format!(
                    "line {lineno}: {n} fields, but the first data row has {c}"
                )))
            }
            Some(_) => {}
        }
        for (c, (f, p)) in fields.iter().zip(parsed).enumerate() {
            match p {
                Ok(v) => data.push(v),
                Err(()) if f.is_empty() => {
                    return Err(Error::Format(format!(
                        "line {lineno}, column {}: empty field",
                        c + 1
                    )))
                }
                Err(()) => {
                    return Err(Error::Format(format!(
                        "line {lineno}, column {}: cannot parse {f:?} as a number",
                        c + 1
                    )))
                }
            }
        }
        rows += 1;
    }
    match cols {
        Some(c) => Ok((rows, c, data)),
        None => Err(Error::Format("the table has no data rows".into())),
    }
}

/// Split on commas, or on whitespace when the line has no comma.
fn split_fields(line: &str) -> Vec<&str> {
    if line.contains(',') {
        line.split(',').map(str::trim).collect()
    } else {
        line.split_whitespace().collect()
    }
}
