//! Model files, by extension: `.npz` is numpy's exchange format, anything else the native
//! `.ttm` format.

use anyhow::{Context, Result};
use std::path::Path;
use tensortrain::io::{self, Model};

/// Reads a model (`.npz` or native).
///
/// # Errors
/// The library's error (I/O, format), naming the file.
pub fn load_model(path: &Path) -> Result<Model> {
    let m = if has_ext(path, "npz") {
        io::import_npz(path)
    } else {
        io::load(path)
    };
    m.with_context(|| format!("cannot read model '{}'", path.display()))
}

/// Writes a model (`.npz` or native).
///
/// # Errors
/// The library's error (I/O), naming the file.
pub fn save_model(model: &Model, path: &Path) -> Result<()> {
    let r = if has_ext(path, "npz") {
        io::export_npz(model, path)
    } else {
        io::save(model, path)
    };
    r.with_context(|| format!("cannot write model '{}'", path.display()))
}

/// Whether `path` ends in `.ext` (any case).
pub fn has_ext(path: &Path, ext: &str) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}
