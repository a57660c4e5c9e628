//! Tables of numbers that commands read (points, states, actions): numpy's `.npy`, or
//! `.csv` and whitespace-separated text. Every problem with such a file is bad input (exit
//! code 2) whose message names the flag and the file; model files are another matter
//! ([`super::load_model`]).

use super::error::usage;
use super::model::has_ext;
use anyhow::Result;
use std::path::Path;

/// A table given with `flag`: its shape (`[rows, cols]`, or `[n]` for a 1-D `.npy`) and its
/// numbers, row-major. A `.npy` file is read as such, anything else as text
/// ([`tensortrain::io::csv`]). The caller checks the width, and the values.
///
/// # Errors
/// A usage error naming the flag and the path for a file that cannot be read or parsed, an
/// array that is neither 1-D nor 2-D, and a table without rows.
pub fn read_table(path: &Path, flag: &str) -> Result<(Vec<usize>, Vec<f64>)> {
    let shown = path.display();
    let read = if has_ext(path, "npy") {
        tensortrain::io::npy::read_npy(path)
    } else {
        tensortrain::io::csv::read_csv(path).map(|(r, c, d)| (vec![r, c], d))
    };
    let (shape, data) = read.map_err(|e| {
        let msg = match e {
            // The library's format errors say "model file" and repeat the path.
            tensortrain::Error::Format(m) => m
                .strip_prefix(&format!("{shown}: "))
                .map_or(m.clone(), str::to_string),
            e => e.to_string(),
        };
        usage(format!("{flag} '{shown}': {msg}"))
    })?;
    match shape[..] {
        [0] | [0, _] => Err(usage(format!("{flag} '{shown}' holds no rows"))),
        [_] | [_, _] => Ok((shape, data)),
        _ => Err(usage(format!(
            "{flag} '{shown}' holds a {}-dimensional array of shape {shape:?}; give a 2-D \
             array, one row per point",
            shape.len()
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(r: Result<(Vec<usize>, Vec<f64>)>) -> String {
        let e = r.unwrap_err();
        assert!(
            e.downcast_ref::<super::super::UsageError>().is_some(),
            "{e}"
        );
        e.to_string()
    }

    #[test]
    fn bad_tables_are_usage_errors_that_name_the_flag_and_the_file() {
        let dir = std::env::temp_dir().join(format!("tt-table-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = |name: &str, shape: &[usize], data: &[f64]| {
            let p = dir.join(name);
            tensortrain::io::npy::write_npy_f64(&p, shape, data).unwrap();
            p
        };
        let ok = f("ok.npy", &[2, 2], &[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(
            read_table(&ok, "--x").unwrap(),
            (vec![2, 2], vec![1.0, 2.0, 3.0, 4.0])
        );
        let cube = f("cube.npy", &[1, 2, 2], &[1.0, 2.0, 3.0, 4.0]);
        let m = message(read_table(&cube, "--x"));
        assert!(m.contains("--x") && m.contains("3-dimensional"), "{m}");
        let empty = f("empty.npy", &[0, 2], &[]);
        assert!(message(read_table(&empty, "--x")).contains("holds no rows"));
        let junk = dir.join("junk.npy");
        std::fs::write(&junk, b"not numpy").unwrap();
        let m = message(read_table(&junk, "--x"));
        assert!(m.starts_with("--x '") && !m.contains("model file"), "{m}");
        let m = message(read_table(&dir.join("missing.csv"), "--x"));
        assert!(m.contains("missing.csv"), "{m}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
