//! `tt cross`: approximate a built-in test function or an expression by TT-cross and save
//! the model.

use crate::common::cross_job::{run_cross, CrossJob};
use crate::common::{build_domain, grid_sizes, lib_err_as, usage, AxisKindArg, Flags};
use anyhow::Result;
use clap::{Args, ValueEnum};
use std::path::PathBuf;
use tensortrain::cross::{CrossParams, Method};
use tensortrain::func::expr::Expr;
use tensortrain::testfns;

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
    /// Number of variables D.
    #[arg(long, short = 'd')]
    pub dim: usize,
    /// Bounds LO:HI, once for every axis or D times, one per axis (default: the test
    /// function's standard domain, or -1:1 for expressions).
    #[arg(long, allow_hyphen_values = true, value_name = "LO:HI")]
    pub bounds: Vec<String>,
    /// Grid nodes per axis, once for every axis or D times (a uniform axis includes both ends).
    #[arg(long, value_name = "N")]
    pub grid: Vec<usize>,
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
    if a.dim == 0 {
        return Err(usage("--dim must be at least 1"));
    }
    let params = cross_params(&a)?;
    // The parameters against the grid before the domain computes its nodes (30 axes of 2^24
    // nodes are 4 GB of coordinates for a cross whose first matrix cannot fit).
    params
        .validate(&grid_sizes(a.dim, &a.grid, DEFAULT_GRID)?)
        .map_err(|e| lib_err_as(e, FLAGS))?;
    if let Some(name) = &a.function {
        let f = testfns::by_name(name, a.dim).map_err(|e| lib_err_as(e, FLAGS))?;
        let domain = build_domain(a.dim, &a.bounds, &a.grid, a.axis, &f.bounds(), DEFAULT_GRID)?;
        run_cross(CrossJob {
            f: f.as_ref(),
            label: name.clone(),
            domain,
            params,
            output: &a.output,
            plot: a.plot.as_deref(),
            json: a.json,
            flags: FLAGS,
        })
    } else {
        let src = a
            .expr
            .as_deref()
            .ok_or_else(|| usage("give --function or --expr"))?;
        let f = Expr::parse(src, a.dim).map_err(|e| usage(format!("--expr: {e}")))?;
        let domain = build_domain(
            a.dim,
            &a.bounds,
            &a.grid,
            a.axis,
            &vec![(-1.0, 1.0); a.dim],
            DEFAULT_GRID,
        )?;
        run_cross(CrossJob {
            f: &f,
            label: src.to_string(),
            domain,
            params,
            output: &a.output,
            plot: a.plot.as_deref(),
            json: a.json,
            flags: FLAGS,
        })
    }
}
