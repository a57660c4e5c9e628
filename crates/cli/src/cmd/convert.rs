//! `tt convert`: between the native model format (.ttm) and numpy's .npz, by extension.

use crate::common::{check_output_path, has_ext, load_model, outln, save_model, usage};
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `tt convert`.
#[derive(Args, Debug)]
pub struct ConvertArgs {
    /// Input model (.ttm or .npz).
    pub input: PathBuf,
    /// Output model (.ttm or .npz).
    pub output: PathBuf,
}

/// Runs `tt convert`.
///
/// # Errors
/// A usage error for an unknown extension; the model files' errors.
pub fn run(a: ConvertArgs) -> Result<()> {
    for p in [&a.input, &a.output] {
        if !(has_ext(p, "npz") || has_ext(p, "ttm")) {
            return Err(usage(format!(
                "'{}': use the extension .ttm (native) or .npz (numpy)",
                p.display()
            )));
        }
    }
    check_output_path(&a.output, "the output")?;
    let m = load_model(&a.input)?;
    save_model(&m, &a.output)?;
    outln!("wrote {}", a.output.display());
    Ok(())
}
