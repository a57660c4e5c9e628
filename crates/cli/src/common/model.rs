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

/// Checks that `path`, given with `flag`, names a model file to write: `.ttm` (native) or
/// `.npz` (numpy), in any case, in a folder that exists. Commands call it before their work:
/// any other extension was written in the native format under a misleading name.
///
/// # Errors
/// A usage error naming the flag, the path and the two extensions.
pub fn check_model_path(path: &Path, flag: &str) -> Result<()> {
    if !(has_ext(path, "ttm") || has_ext(path, "npz")) {
        return Err(super::usage(format!(
            "{flag} '{}': use the extension .ttm (native) or .npz (numpy); the extension \
             chooses the format",
            path.display()
        )));
    }
    super::output::check_output_path(path, flag)
}

/// Whether `path` ends in `.ext` (any case).
pub fn has_ext(path: &Path, ext: &str) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}
