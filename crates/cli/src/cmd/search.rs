//! `tt search`: deterministic top-k search (largest |P|) or the extrema of a model
//! (Algorithm 5).

use crate::common::output::DIGITS_FULL;
use crate::common::{
    duration, lib_err, lib_err_as, load_model, num_full, nums, outln, usage, Flags,
};
use anyhow::Result;
use clap::Args;
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;
use tensortrain::ttgo::optima::extrema;
use tensortrain::ttgo::search::{top_k, SearchParams, DEFAULT_BEAM};

/// Arguments of `tt search`.
#[derive(Args, Debug)]
pub struct SearchArgs {
    /// Model file (.ttm or .npz).
    pub model: PathBuf,
    /// Number of candidates to return (largest |P| first).
    #[arg(long, default_value_t = 1)]
    pub top_k: usize,
    /// Beam width N of the search (Algorithm 5), at least --top-k (default: 100, or --top-k
    /// if larger).
    #[arg(long)]
    pub beam: Option<usize>,
    /// Find the minimum and the maximum of P (4.3.3) instead of the largest |P|.
    #[arg(long)]
    pub extrema: bool,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

/// The library's names of the search parameters and the flags that set them.
const FLAGS: &Flags = &[("beam", "--beam"), ("top_k", "--top-k")];

/// Runs `tt search`.
///
/// # Errors
/// Usage errors for bad parameters; the model file's errors.
pub fn run(a: SearchArgs) -> Result<()> {
    if a.top_k == 0 {
        return Err(usage("--top-k must be at least 1"));
    }
    let beam = match a.beam {
        Some(b) if b < a.top_k => {
            return Err(usage(format!(
                "--beam {b} is below --top-k {}: the search keeps at most --beam candidates; \
                 give --beam {} or more, or leave it out",
                a.top_k, a.top_k
            )))
        }
        Some(b) => b,
        None => DEFAULT_BEAM.max(a.top_k),
    };
    // A model on basis axes (tt fit) is searched on its projection onto nodes.
    let m = load_model(&a.model)?.projected().map_err(lib_err)?;
    let continuous: Vec<bool> = m.domain().axes().iter().map(|x| !x.is_discrete()).collect();
    let sp = SearchParams::default()
        .beam(beam)
        .top_k(a.top_k)
        .continuous(Some(continuous));
    let cand =
        |idx: &[usize], value: f64| json!({"idx": idx, "x": m.domain().point(idx), "value": value});
    let start = Instant::now();
    if a.extrema {
        let e = extrema(m.tt(), &sp).map_err(|e| lib_err_as(e, FLAGS))?;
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
        // Without --beam the beam is --top-k (when larger than the default): name that flag.
        let flags: &Flags = if a.beam.is_none() && a.top_k > DEFAULT_BEAM {
            &[("beam", "--top-k"), ("top_k", "--top-k")]
        } else {
            FLAGS
        };
        let c = top_k(m.tt(), &sp).map_err(|e| lib_err_as(e, flags))?;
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
