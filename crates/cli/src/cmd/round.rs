//! `tt round`: compress a model by TT-rounding to a relative accuracy and/or a maximum rank.

use crate::common::{
    check_model_path, duration, lib_err, lib_err_as, load_model, num, outln, save_model, Flags,
};
use anyhow::Result;
use clap::Args;
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `tt round`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct RoundArgs {
    /// Model file (.ttm or .npz).
    pub model: PathBuf,
    /// Relative Frobenius accuracy.
    #[arg(long, default_value_t = 1e-10)]
    pub tol: f64,
    /// Largest rank after rounding.
    #[arg(long)]
    pub max_rank: Option<usize>,
    /// Where to write the rounded model.
    #[arg(long, short = 'o')]
    pub output: PathBuf,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

/// The library's parameters and the flags that set them.
const FLAGS: &Flags = &[("tol", "--tol"), ("max_rank", "--max-rank")];

/// Runs `tt round`.
///
/// # Errors
/// Usage errors for bad parameters; the model files' errors.
pub fn run(a: RoundArgs) -> Result<()> {
    let m = load_model(&a.model)?;
    check_model_path(&a.output, "--output")?;
    let start = Instant::now();
    let before = m.tt().ranks().to_vec();
    let rounded = m
        .tt()
        .round(a.tol, a.max_rank.unwrap_or(usize::MAX))
        .map_err(|e| lib_err_as(e, FLAGS))?;
    let seconds = start.elapsed().as_secs_f64();
    let rel_change = {
        let diff = rounded.sub(m.tt()).map_err(lib_err)?;
        let n = m.tt().norm();
        if n > 0.0 {
            diff.norm() / n
        } else {
            0.0
        }
    };
    outln!("ranks {:?} -> {:?}", before, rounded.ranks());
    outln!(
        "parameters {} -> {}; relative change {}; in {}",
        m.tt().num_params(),
        rounded.num_params(),
        num(rel_change),
        duration(seconds)
    );
    let out = m.with_tt(rounded).map_err(lib_err)?;
    save_model(&out, &a.output)?;
    outln!("wrote {}", a.output.display());
    if a.json {
        outln!(
            "{}",
            json!({
                "ranks_before": before,
                "ranks": out.tt().ranks(),
                "parameters": out.tt().num_params(),
                "relative_change": rel_change,
                "seconds": seconds,
            })
        );
    }
    Ok(())
}
