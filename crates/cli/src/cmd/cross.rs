//! `tt cross`: approximate a built-in test function or an expression by TT-cross and save
//! the model.

use crate::common::cross_job::{run_cross, CrossJob};
use crate::common::{function, lib_err_as, usage, AxisKindArg, DomainArgs, Flags};
use anyhow::Result;
use clap::{Args, ValueEnum};
use std::path::PathBuf;
use tensortrain::cross::{CrossParams, Method};

/// `--method`.
#[derive(Copy, Clone, Debug, ValueEnum)]
pub enum MethodArg {
    /// Two-site (DMRG-style) cross with SVD truncation.
    TwoSite,
    /// One-site maxvol cross with rank kick (tntorch-style).
    OneSite,
}

/// Arguments of `tt cross`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct CrossArgs {
    /// Built-in test function (see `tt functions`).
    #[arg(
        long,
        short = 'f',
        conflicts_with = "expr",
        required_unless_present = "expr"
    )]
    pub function: Option<String>,
    /// Expression in x0..x{D-1}, e.g. "exp(-(x0^2 + x1^2))".
    #[arg(long, short = 'e', allow_hyphen_values = true)]
    pub expr: Option<String>,
    #[command(flatten)]
    pub domain: DomainArgs,
    /// Kind of grid on every axis.
    #[arg(long, value_enum, default_value = "uniform")]
    pub axis: AxisKindArg,
    /// Target relative error on a held-out validation set.
    #[arg(long, default_value_t = 1e-6)]
    pub tol: f64,
    /// Largest TT rank.
    #[arg(long, default_value_t = 100)]
    pub max_rank: usize,
    /// Hard budget of function evaluations.
    #[arg(long)]
    pub max_evals: Option<usize>,
    /// Largest number of sweeps.
    #[arg(long)]
    pub max_sweeps: Option<usize>,
    /// Cross scheme.
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// Random extra indices added per core and sweep by the one-site method (rank growth).
    #[arg(long)]
    pub kick_rank: Option<usize>,
    /// Number of starting pivots (the validation points of largest |f|).
    #[arg(long)]
    pub start_pivots: Option<usize>,
    /// Size of the held-out random validation set.
    #[arg(long)]
    pub validation_size: Option<usize>,
    /// Seed for every random choice (same seed, same model, bit for bit).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Where to write the model (.ttm native format, or .npz).
    #[arg(long, short = 'o')]
    pub output: PathBuf,
    /// Also plot the convergence history (validation error against evaluations): writes
    /// PATH.svg and PATH.png.
    #[arg(long, value_name = "PATH")]
    pub plot: Option<PathBuf>,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

/// Nodes per axis without `--grid`.
const DEFAULT_GRID: usize = 64;

/// The library's names of the cross parameters and the flags that set them.
const FLAGS: &Flags = &[
    ("validation_size", "--validation-size"),
    ("kick_rank", "--kick-rank"),
    ("start_pivots", "--start-pivots"),
    ("max_rank", "--max-rank"),
    ("max_sweeps", "--max-sweeps"),
    ("max_evals", "--max-evals"),
    ("tolerance", "--tol"),
    ("grid", "--grid"),
    ("dim", "--dim"),
    ("function", "--function"),
];

fn cross_params(a: &CrossArgs) -> Result<CrossParams> {
    let mut p = CrossParams {
        tolerance: a.tol,
        max_rank: a.max_rank,
        seed: a.seed,
        ..CrossParams::default()
    };
    if let Some(m) = a.max_evals {
        p.max_evals = m;
    }
    if let Some(k) = a.kick_rank {
        p.kick_rank = k;
    }
    if let Some(v) = a.start_pivots {
        p.start_pivots = Some(v);
    }
    if let Some(v) = a.validation_size {
        p.validation_size = v;
    }
    if let Some(s) = a.max_sweeps {
        p.max_sweeps = s;
    }
    if let Some(m) = a.method {
        p.method = match m {
            MethodArg::TwoSite => Method::TwoSite,
            MethodArg::OneSite => Method::OneSite,
        };
    }
    if !(a.tol.is_finite() && a.tol > 0.0) {
        return Err(usage(format!(
            "--tol must be a positive number, got {}",
            a.tol
        )));
    }
    Ok(p)
}

/// Runs `tt cross`.
///
/// # Errors
/// Usage errors for bad arguments; the cross's and the model file's errors.
pub fn run(a: CrossArgs) -> Result<()> {
    let dim = a.domain.ndim()?;
    let params = cross_params(&a)?;
    // The parameters against the grid before the domain computes its nodes (30 axes of 2^24
    // nodes are 4 GB of coordinates for a cross whose first matrix cannot fit).
    params
        .validate(&a.domain.grid_sizes(DEFAULT_GRID)?)
        .map_err(|e| lib_err_as(e, FLAGS))?;
    let f = function(a.function.as_deref(), a.expr.as_deref(), dim, FLAGS)?;
    run_cross(CrossJob {
        f: f.f.as_ref(),
        label: f.label,
        domain: a.domain.domain(a.axis, &f.default_bounds, DEFAULT_GRID)?,
        params,
        output: &a.output,
        plot: a.plot.as_deref(),
        json: a.json,
        flags: FLAGS,
    })
}
