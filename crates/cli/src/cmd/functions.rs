//! `tt functions`: the built-in test functions with their standard domains and known optima.

use crate::common::{outln, usage};
use anyhow::Result;
use clap::Args;
use serde_json::json;
use tensortrain::testfns;

/// Arguments of `tt functions`.
#[derive(Args, Debug)]
pub struct FunctionsArgs {
    /// Number of variables to describe the functions in.
    #[arg(long, short = 'd', default_value_t = 2)]
    pub dim: usize,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `tt functions`.
///
/// # Errors
/// A usage error for `--dim 0`; a failure to write stdout.
pub fn run(a: FunctionsArgs) -> Result<()> {
    if a.dim == 0 {
        return Err(usage("--dim must be at least 1"));
    }
    let mut list = Vec::new();
    for name in testfns::NAMES {
        match testfns::by_name(name, a.dim) {
            Ok(f) => {
                let b = f.bounds();
                let opt = f.optimum();
                if !a.json {
                    let dom = b
                        .first()
                        .map(|(lo, hi)| format!("[{lo}, {hi}]^{}", a.dim))
                        .unwrap_or_default();
                    let o = opt
                        .as_ref()
                        .map(|(_, v)| format!("minimum {v}"))
                        .unwrap_or_else(|| "minimum unknown".into());
                    outln!("{name:<16} {dom:<28} {o}");
                }
                list.push(json!({
                    "name": name,
                    "bounds": b,
                    "argmin": opt.as_ref().map(|o| o.0.clone()),
                    "minimum": opt.as_ref().map(|o| o.1),
                }));
            }
            Err(e) => {
                if !a.json {
                    outln!("{name:<16} (not available in {} dimensions: {e})", a.dim);
                }
            }
        }
    }
    if a.json {
        outln!("{}", json!({ "functions": list }));
    }
    Ok(())
}
