//! Model files: the native `.ttm` format or numpy's `.npz`, told apart by their content when
//! read and by the extension when written ([`TtFunction::load`], [`TtFunction::save`]).

use anyhow::{Context, Result};
use std::path::Path;
use tensortrain::TtFunction;

/// Reads a model (`.ttm` or `.npz`).
///
/// # Errors
/// The library's error (I/O, format), naming the file.
pub fn load_model(path: &Path) -> Result<TtFunction> {
    TtFunction::load(path).with_context(|| format!("cannot read model '{}'", path.display()))
}

/// Writes a model (`.npz` by extension, native otherwise).
///
/// # Errors
/// The library's error (I/O), naming the file.
pub fn save_model(model: &TtFunction, path: &Path) -> Result<()> {
    model
        .save(path)
        .with_context(|| format!("cannot write model '{}'", path.display()))
}

/// Whether `path` ends in `.ext` (any case).
pub fn has_ext(path: &Path, ext: &str) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}
