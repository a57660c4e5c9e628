//! `tt sample`: draw samples from a model's TT distribution (Pr ∝ P^2, or Pr ∝ P). A density
//! fitted by `tt fit --density` is sampled exactly and continuously (with `--alpha 0`, the
//! default); other models with basis axes through their projection onto nodes.

use crate::common::{
    count, duration, has_ext, lib_err, lib_err_as, load_model, num, outln, usage, write_table,
    Flags,
};
use anyhow::Result;
use clap::Args;
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;
use tensortrain::sample::{DensityKind, SampleParams, TtDistribution};
use tensortrain::{io, memory};

/// Arguments of `tt sample`.
#[derive(Args, Debug)]
pub struct SampleArgs {
    /// Model file (.ttm or .npz).
    pub model: PathBuf,
    /// Number of samples N.
    #[arg(long, short = 'n')]
    pub count: usize,
    /// Sample priority in [0, 1): 0 is exact sampling, near 1 concentrates on the modes.
    #[arg(long, default_value_t = 0.0)]
    pub alpha: f64,
    /// Seed (the same seed gives the same samples on any machine and thread count).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write int64 multi-indices of shape (N, D) instead of float64 points.
    #[arg(long)]
    pub indices: bool,
    /// Sample Pr ∝ P instead of Pr ∝ P^2 (the model must have no negative values, e.g. a
    /// density; Pr ∝ P^2 works for any model).
    #[arg(long)]
    pub linear: bool,
    /// Spread samples uniformly within the grid cell of their node on continuous axes.
    #[arg(long, conflicts_with = "indices")]
    pub spread: bool,
    /// Output file (.npy or .csv).
    #[arg(long, short = 'o')]
    pub output: PathBuf,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

/// The library's names of the sampling parameters and the flags that set them.
const FLAGS: &Flags = &[("count", "--count"), ("alpha", "--alpha")];

/// Bytes per sampled value: the multi-index and the point (or its `int64` copy), and with a
/// `.csv` output its text (a `{:e}` float is up to 24 characters and a comma).
fn bytes_per_value(output: &std::path::Path) -> usize {
    16 + if has_ext(output, "csv") { 25 } else { 0 }
}

/// `tt sample` of a density fitted by `tt fit --density`: exact continuous draws of
/// `p = F^2 / Z` ([`tensortrain::fit::Density::sample`]).
fn exact_density(a: &SampleArgs, m: tensortrain::TtFunction) -> Result<()> {
    let d = m.ndim();
    memory::check(
        "--count",
        memory::bytes(&[a.count, d, bytes_per_value(&a.output)]),
    )
    .map_err(lib_err)?;
    let start = Instant::now();
    let dens = tensortrain::fit::Density::from_model(m).map_err(lib_err)?;
    let x = dens
        .sample(a.count, a.seed)
        .map_err(|e| lib_err_as(e, FLAGS))?;
    let seconds = start.elapsed().as_secs_f64();
    write_table(
        &a.output,
        d,
        &x,
        |v| format!("{v:e}"),
        || io::npy::write_npy_f64(&a.output, &[a.count, d], &x),
    )?;
    outln!(
        "drew {} of the fitted density p = F^2 / Z exactly in {}; wrote points ({} x {}) to {}",
        count(a.count, "sample"),
        duration(seconds),
        a.count,
        d,
        a.output.display()
    );
    if a.json {
        outln!(
            "{}",
            json!({
                "count": a.count,
                "ndim": d,
                "alpha": 0.0,
                "density": "fitted F^2/Z (exact)",
                "log_normalizer": dens.normalizer().ln(),
                "output": a.output.display().to_string(),
                "seconds": seconds,
            })
        );
    }
    Ok(())
}

/// Runs `tt sample`.
///
/// # Errors
/// Usage errors for bad parameters or a model that is not a density for `--linear`; the
/// files' errors.
pub fn run(a: SampleArgs) -> Result<()> {
    crate::common::check_table_path(&a.output, "--output")?;
    let m = load_model(&a.model)?;
    if m.meta(tensortrain::fit::META_FIT_KIND) == Some("density")
        && a.alpha == 0.0
        && !a.indices
        && !a.linear
    {
        return exact_density(&a, m);
    }
    // Any other model on basis axes is sampled through its projection onto nodes (see
    // tensortrain::basis): Pr ∝ F^2 on a fine uniform grid of every basis axis.
    let m = m.projected().map_err(lib_err)?;
    let d = m.tt().ndim();
    memory::check(
        "--count",
        memory::bytes(&[a.count, d, bytes_per_value(&a.output)]),
    )
    .map_err(lib_err)?;
    let kind = if a.linear {
        DensityKind::Linear
    } else {
        DensityKind::Squared
    };
    let start = Instant::now();
    // With --linear, a model with negative values is the user's choice of flag to undo, said
    // in the CLI's words rather than the library's.
    let err = |e: tensortrain::Error| match e {
        tensortrain::Error::InvalidParam { name: "tt", reason }
            if a.linear && reason.contains("negative") =>
        {
            usage(format!(
                "--linear samples Pr ∝ P, which needs a model without negative values, but '{}' \
                 takes negative values (`tt search {} --extrema` shows its minimum); drop \
                 --linear to sample Pr ∝ P^2, which works for any model",
                a.model.display(),
                a.model.display()
            ))
        }
        // "invalid parameter `tt`: the TT is zero": the model is the argument at fault.
        tensortrain::Error::InvalidParam { name: "tt", reason } => {
            usage(format!("the model '{}': {reason}", a.model.display()))
        }
        e => lib_err_as(e, FLAGS),
    };
    let dist = TtDistribution::new(m.tt(), kind).map_err(err)?;
    let params = SampleParams::default()
        .alpha(a.alpha)
        .seed(a.seed)
        .spread(a.spread);
    let written;
    // Preparing the distribution and drawing; writing the file is not included.
    let seconds;
    if a.indices {
        let idx = dist.sample(a.count, &params).map_err(err)?;
        seconds = start.elapsed().as_secs_f64();
        let data: Vec<i64> = idx.iter().map(|&i| i as i64).collect();
        write_table(
            &a.output,
            d,
            &data,
            |v| v.to_string(),
            || io::npy::write_npy_i64(&a.output, &[a.count, d], &data),
        )?;
        written = data.len();
    } else {
        let x = dist
            .sample_points(m.domain(), a.count, &params)
            .map_err(err)?;
        seconds = start.elapsed().as_secs_f64();
        write_table(
            &a.output,
            d,
            &x,
            |v| format!("{v:e}"),
            || io::npy::write_npy_f64(&a.output, &[a.count, d], &x),
        )?;
        written = x.len();
    }
    outln!(
        "drew {} of Pr ∝ {} (alpha {}) in {}; wrote {} ({} x {}) to {}",
        count(a.count, "sample"),
        if a.linear { "P" } else { "P^2" },
        num(a.alpha),
        duration(seconds),
        if a.indices { "multi-indices" } else { "points" },
        written / d.max(1),
        d,
        a.output.display()
    );
    if a.json {
        outln!(
            "{}",
            json!({
                "count": a.count,
                "ndim": d,
                "alpha": a.alpha,
                "density": if a.linear { "P" } else { "P^2" },
                "log_normalizer": dist.log_normalizer(),
                "output": a.output.display().to_string(),
                "seconds": seconds,
            })
        );
    }
    Ok(())
}
