//! Command-line arguments (clap derive). Keep the documented interface stable; add freely.

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// Tensor-train methods: approximate, inspect, evaluate, compress and convert TT models.
#[derive(Parser, Debug)]
#[command(name = "tt", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Approximate a built-in test function or an expression by TT-cross and save the model.
    Cross(CrossArgs),
    /// Run cross on a built-in default problem (a 10-D Gaussian mixture) and print the report.
    Demo(DemoArgs),
    /// Show a model's dimensions, modes, ranks, parameter count, norm and axes.
    Info(InfoArgs),
    /// Evaluate a model at points or multi-indices.
    Eval(EvalArgs),
    /// Compress a model by TT-rounding to a relative accuracy and/or a maximum rank.
    Round(RoundArgs),
    /// Convert between the native model format (.ttm) and numpy's .npz, by extension.
    Convert(ConvertArgs),
    /// List the built-in test functions with their standard domains and known optima.
    Functions(FunctionsArgs),
    /// Draw samples from a model's TT distribution (Pr ∝ P^2, or Pr ∝ P with --linear).
    Sample(crate::ttgo_cmd::SampleArgs),
    /// TTGO: build (or load) a model of a cost, condition on a task, return the best solutions.
    Optimize(crate::ttgo_cmd::OptimizeArgs),
    /// Plot TTGO samples over the cost contours of a 2-D slice, one panel per alpha (PNG+SVG).
    Plot(crate::ttgo_cmd::PlotArgs),
    /// Deterministic top-k search (largest |P|) or the extrema of a model (Algorithm 5).
    Search(crate::ttgo_cmd::SearchArgs),
    /// Appendix B.1: TTGO against uniform initialization with the same local solver.
    Benchmark(crate::ttgo_bench::BenchmarkArgs),
    /// Ergodic exploration with TT (thesis chapter 3): run, bench, compare.
    Ergodic(crate::ergodic::ErgodicArgs),
}

#[derive(Copy, Clone, Debug, ValueEnum)]
pub enum MethodArg {
    /// Two-site (DMRG-style) cross with SVD truncation.
    TwoSite,
    /// One-site maxvol cross with rank kick (tntorch-style).
    OneSite,
}

#[derive(Copy, Clone, Debug, ValueEnum)]
pub enum AxisKindArg {
    /// Equispaced nodes including both ends.
    Uniform,
    /// Chebyshev points of the first kind.
    Chebyshev,
    /// Gauss-Legendre nodes.
    GaussLegendre,
}

#[derive(Copy, Clone, Debug, ValueEnum)]
pub enum InterpArg {
    /// Nearest grid node.
    Nearest,
    /// Piecewise linear.
    Linear,
    /// Cubic Catmull-Rom.
    Cubic,
}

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

#[derive(Args, Debug)]
pub struct DemoArgs {
    /// Where to write the model.
    #[arg(long, short = 'o', default_value = "demo.ttm")]
    pub output: PathBuf,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct InfoArgs {
    /// Model file (.ttm or .npz).
    pub model: PathBuf,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct EvalArgs {
    /// Model file (.ttm or .npz).
    pub model: PathBuf,
    /// Points as "x0,x1,..;x0,x1,.." (semicolon between points).
    #[arg(long, allow_hyphen_values = true, conflicts_with_all = ["indices", "input"])]
    pub points: Option<String>,
    /// Multi-indices as "i0,i1,..;i0,i1,..".
    #[arg(long, conflicts_with = "input")]
    pub indices: Option<String>,
    /// A .npy or .csv file with one point (or multi-index, with --as-indices) per row.
    #[arg(long)]
    pub input: Option<PathBuf>,
    /// Read --input rows as multi-indices instead of points.
    #[arg(long, requires = "input")]
    pub as_indices: bool,
    /// Interpolation along continuous axes.
    #[arg(long, value_enum, default_value = "linear")]
    pub interp: InterpArg,
    /// Write the values to a .npy or .csv file instead of stdout.
    #[arg(long, short = 'o')]
    pub output: Option<PathBuf>,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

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

#[derive(Args, Debug)]
pub struct ConvertArgs {
    /// Input model (.ttm or .npz).
    pub input: PathBuf,
    /// Output model (.ttm or .npz).
    pub output: PathBuf,
}

#[derive(Args, Debug)]
pub struct FunctionsArgs {
    /// Number of variables to describe the functions in.
    #[arg(long, short = 'd', default_value_t = 2)]
    pub dim: usize,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}
