//! `tt search`: deterministic top-k search (largest |P|) or the extrema of a model
//! (Algorithm 5).

use crate::common::output::DIGITS_FULL;
use crate::common::{duration, lib_err, load_model, num_full, nums, outln, usage};
use anyhow::Result;
use clap::Args;
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;
use tensortrain::ttgo::optima::extrema;
use tensortrain::ttgo::search::{top_k, SearchParams};

/// Arguments of `tt search`.
#[derive(Args, Debug)]
pub struct SearchArgs {
    /// Model file (.ttm or .npz).
    pub model: PathBuf,
    /// Number of candidates to return (largest |P| first).
    #[arg(long, default_value_t = 1)]
    pub top_k: usize,
    /// Beam width N of the search (Algorithm 5).
    #[arg(long, default_value_t = 100)]
    pub beam: usize,
    /// Find the minimum and the maximum of P (4.3.3) instead of the largest |P|.
    #[arg(long)]
    pub extrema: bool,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `tt search`.
///
/// # Errors
/// Usage errors for bad parameters; the model file's errors.
pub fn run(a: SearchArgs) -> Result<()> {
    let m = load_model(&a.model)?;
    let continuous: Vec<bool> = m.domain().axes().iter().map(|x| !x.is_discrete()).collect();
    let sp = SearchParams::default()
        .beam(a.beam)
        .top_k(a.top_k.min(a.beam).max(1))
        .continuous(Some(continuous));
    let cand =
        |idx: &[usize], value: f64| json!({"idx": idx, "x": m.domain().point(idx), "value": value});
    let start = Instant::now();
    if a.extrema {
        let e = extrema(m.tt(), &sp).map_err(lib_err)?;
        let seconds = start.elapsed().as_secs_f64();
        outln!(
            "min P = {} at x = {}",
            num_full(e.min.value),
            nums(&m.domain().point(&e.min.idx), DIGITS_FULL)
        );
        outln!(
            "max P = {} at x = {}",
            num_full(e.max.value),
            nums(&m.domain().point(&e.max.idx), DIGITS_FULL)
        );
        outln!("(found in {})", duration(seconds));
        if a.json {
            outln!(
                "{}",
                json!({"min": cand(&e.min.idx, e.min.value), "max": cand(&e.max.idx, e.max.value), "seconds": seconds})
            );
        }
    } else {
        if a.top_k == 0 {
            return Err(usage("--top-k must be at least 1"));
        }
        let sp = sp.top_k(a.top_k).beam(a.beam.max(a.top_k));
        let c = top_k(m.tt(), &sp).map_err(lib_err)?;
        let seconds = start.elapsed().as_secs_f64();
        for (i, c) in c.iter().enumerate() {
            outln!(
                "{:>3}  P = {:<12}  x = {}",
                i + 1,
                num_full(c.value),
                nums(&m.domain().point(&c.idx), DIGITS_FULL)
            );
        }
        outln!("(found in {})", duration(seconds));
        if a.json {
            outln!(
                "{}",
                json!({"candidates": c.iter().map(|c| cand(&c.idx, c.value)).collect::<Vec<_>>(), "seconds": seconds})
            );
        }
    }
    Ok(())
}
