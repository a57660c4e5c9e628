//! The TTGO problem that `tt optimize`, `tt plot` and `tt benchmark` share: a cost (a
//! built-in function or an expression) on its box, and the TTGO model of it, built or loaded.

use super::domain::{parse_list, AxisKindArg, DomainArgs};
use super::error::{lib_err, lib_err_as, usage, Flags};
use super::function::{function, Function};
use super::model::{check_model_path, load_model};
use super::output::outln;
use super::progress::Bar;
use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use std::path::PathBuf;
use std::time::Instant;
use tensortrain::cross::CrossParams;
use tensortrain::domain::MAX_AXIS_NODES;
use tensortrain::func::BatchFn;
use tensortrain::memory;
use tensortrain::testfns::TransformKind;
use tensortrain::ttgo::local::BatchObjective;
use tensortrain::ttgo::pipeline::{BuildParams, TtgoModel, META_TASK_DIMS};

/// `--transform`.
#[derive(Copy, Clone, Debug, ValueEnum)]
pub enum TransformArg {
    /// P = exp(-beta C^2) (the thesis's choice; needs C >= 0).
    ExpNegSquared,
    /// P = exp(-beta C).
    ExpNeg,
}

impl TransformArg {
    /// The library's transform kind.
    pub fn kind(self) -> TransformKind {
        match self {
            TransformArg::ExpNegSquared => TransformKind::ExpNegSquared,
            TransformArg::ExpNeg => TransformKind::ExpNeg,
        }
    }
}

/// The cost and how its TTGO model is built or loaded.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct ProblemArgs {
    /// Built-in function (see `tt functions`), e.g. gmm-modes (a 6-component mixture with a
    /// known global optimum, as the cost -ln P). The densities (gaussian, gmm) are maximized
    /// (their cost is -P); the others are costs to minimize.
    #[arg(long, short = 'f', conflicts_with = "expr")]
    pub function: Option<String>,
    /// A cost to minimize, an expression in x0..x{D-1}; the first --task-dims variables are
    /// the task.
    #[arg(long, short = 'e', allow_hyphen_values = true)]
    pub expr: Option<String>,
    // The box, and the coarse grid that cross works on.
    #[command(flatten)]
    pub domain: DomainArgs,
    /// Nodes per axis after refinement of the --grid model by interpolation (0: no
    /// refinement).
    #[arg(long, default_value_t = 500)]
    pub fine_grid: usize,
    /// Number of leading variables (of the D of --dim) that are task parameters.
    #[arg(long, default_value_t = 0)]
    pub task_dims: usize,
    /// Cost-to-density transform (costs only; default: the function's preferred one,
    /// exp-neg for himmelblau, himmelblau-task (as in thesis B.1) and gmm-modes,
    /// exp-neg-squared otherwise and for expressions).
    #[arg(long, value_enum)]
    pub transform: Option<TransformArg>,
    /// Scale beta of the transform (default: from the cost's scale, so that the density at
    /// the median cost of random points is exp(-5) of its peak).
    #[arg(long)]
    pub beta: Option<f64>,
    /// Cross: target relative validation error.
    #[arg(long, default_value_t = 1e-3)]
    pub tol: f64,
    /// Cross: largest rank.
    #[arg(long, default_value_t = 60)]
    pub max_rank: usize,
    /// Cross: evaluation budget.
    #[arg(long)]
    pub max_evals: Option<usize>,
    /// Cross starts from this many locally polished low-cost points (pivot seeding; 0: off).
    #[arg(long, default_value_t = tensortrain::ttgo::pipeline::DEFAULT_SEED_STARTS)]
    pub seed_starts: usize,
    /// Load the TTGO model from this file instead of building it (the function must be
    /// the one it was built from).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Save the built TTGO model to this file (.ttm native format, or .npz).
    #[arg(long)]
    pub save: Option<PathBuf>,
}

/// Nodes per axis of the coarse grid without `--grid`.
const DEFAULT_GRID: usize = 100;

/// The library's names of the build parameters and the flags that set them.
const FLAGS: &Flags = &[
    ("fine_nodes", "--fine-grid"),
    ("new_domain", "--fine-grid"),
    ("tolerance", "--tol"),
    ("max_rank", "--max-rank"),
    ("max_evals", "--max-evals"),
    ("beta", "--beta"),
    ("task_dims", "--task-dims"),
    ("seed_starts", "--seed-starts"),
    ("grid", "--grid"),
    ("dim", "--dim"),
    ("function", "--function"),
];

/// The flag that sets the grid of the model a query works on: `--fine-grid`, or `--grid`
/// without refinement.
pub fn model_grid_flag(p: &ProblemArgs) -> &'static str {
    if p.fine_grid == 0 {
        "--grid"
    } else {
        "--fine-grid"
    }
}

/// `--fine-grid`: 0 (no refinement) or 2..=[`MAX_AXIS_NODES`] nodes whose coordinates fit
/// the memory limit.
fn check_fine_grid(n: usize, dim: usize) -> Result<()> {
    if n == 1 || n > MAX_AXIS_NODES {
        return Err(usage(format!(
            "--fine-grid {n}: give 0 (no refinement) or 2 to {MAX_AXIS_NODES} nodes per axis"
        )));
    }
    memory::check("--fine-grid", memory::bytes(&[n, dim, 8])).map_err(lib_err)
}

/// The cost over the full variable vector (signed: a density's cost is `-P`), with
/// finite-difference gradients inside its box for the local solver.
pub type Cost = BatchObjective<Box<dyn BatchFn + Send>>;

/// A set-up problem.
pub struct Problem {
    /// The cost.
    pub cost: Cost,
    /// The function's name or the expression's source.
    pub label: String,
    /// Whether the function is a density (maximized; its cost is `-P`).
    pub is_density: bool,
    /// The TTGO model.
    pub model: TtgoModel,
    /// Seconds to build or load the model.
    pub build_seconds: f64,
    /// Whether the model was built (not loaded).
    pub built: bool,
}

/// Checks the arguments, then builds the model (with a progress bar; prints its report
/// unless `json`) or loads it, and saves it with `--save`.
///
/// # Errors
/// Usage errors for bad arguments or a model file of another function; the build's and the
/// files' errors.
pub fn setup(p: &ProblemArgs, json: bool) -> Result<Problem> {
    if let Some(path) = &p.save {
        check_model_path(path, "--save")?;
    }
    let dim = p.domain.ndim()?;
    if p.task_dims >= dim {
        return Err(usage(format!(
            "--task-dims {} leaves no decision variable: it must be below --dim {dim}",
            p.task_dims
        )));
    }
    check_fine_grid(p.fine_grid, dim)?;
    let Function {
        f,
        label,
        default_bounds,
        is_density,
        preferred,
        preferred_beta,
    } = function(p.function.as_deref(), p.expr.as_deref(), dim, FLAGS)?;
    let coarse = p
        .domain
        .domain(AxisKindArg::Uniform, &default_bounds, DEFAULT_GRID)?;
    let lower: Vec<f64> = coarse.axes().iter().map(|a| a.bounds().0).collect();
    let upper: Vec<f64> = coarse.axes().iter().map(|a| a.bounds().1).collect();
    let cost = if is_density {
        BatchObjective::maximize(f, lower, upper)
    } else {
        BatchObjective::minimize(f, lower, upper)
    }
    .map_err(lib_err)?;
    let start = Instant::now();
    let (model, built) = if let Some(path) = &p.model {
        let m = load_model(path)?;
        // Any TT would do as P, but a model without TTGO's metadata is not one: a `tt cross`
        // model approximates the cost itself (TTGO would seek its largest values), a policy
        // or a value is no density at all.
        if m.meta(META_TASK_DIMS).is_none() {
            return Err(usage(format!(
                "--model '{}' is not a TTGO model (it has no {META_TASK_DIMS} entry; a model \
                 of `tt cross` approximates the cost itself, not TTGO's density of it): build \
                 one with --save, or leave --model out",
                path.display()
            )));
        }
        let model =
            TtgoModel::from_function(m, Some(p.task_dims)).map_err(|e| lib_err_as(e, FLAGS))?;
        if model.domain().ndim() != dim {
            return Err(usage(format!(
                "the model in '{}' has {} axes, but --dim is {dim}",
                path.display(),
                model.domain().ndim(),
            )));
        }
        if !model.label().is_empty() && model.label() != label {
            return Err(usage(format!(
                "the model in '{}' was built from '{}', not '{}'",
                path.display(),
                model.label(),
                label
            )));
        }
        (model, false)
    } else {
        if !(p.tol.is_finite() && p.tol > 0.0) {
            return Err(usage(format!(
                "--tol must be a positive number, got {}",
                p.tol
            )));
        }
        let mut cross = CrossParams {
            tolerance: p.tol,
            max_rank: p.max_rank,
            ..CrossParams::default()
        };
        if let Some(m) = p.max_evals {
            cross.max_evals = m;
        }
        // A density is its own transform of the cost -P; a cost takes --transform or the
        // function's preference.
        let kind = if is_density {
            TransformKind::Negate
        } else {
            p.transform.map_or(preferred, TransformArg::kind)
        };
        // The function's own scale goes with its own transform only.
        let beta = p.beta.or(if kind == preferred {
            preferred_beta
        } else {
            None
        });
        let params = BuildParams::default()
            .task_dims(p.task_dims)
            .seed_starts(p.seed_starts)
            .transform(kind.with_beta(beta))
            .cross(cross.clone())
            .fine_nodes(if p.fine_grid == 0 {
                None
            } else {
                Some(p.fine_grid)
            });
        let mut bar = Bar::new(cross.max_sweeps);
        let r = TtgoModel::build(&cost, &coarse, &params, &label, Some(&mut bar));
        bar.finish();
        let (model, report) = r.map_err(|e| lib_err_as(e, FLAGS))?;
        if !json {
            outln!("{report}");
        }
        (model, true)
    };
    let build_seconds = start.elapsed().as_secs_f64();
    if let Some(path) = &p.save {
        model
            .save(path)
            .with_context(|| format!("cannot write model '{}'", path.display()))?;
        if !json {
            outln!("wrote {}", path.display());
        }
    }
    Ok(Problem {
        cost,
        label,
        is_density,
        model,
        build_seconds,
        built,
    })
}

/// `--task v1,..,vK` with exactly `k` values.
///
/// # Errors
/// A usage error for a malformed list or the wrong number of values.
pub fn parse_task(s: &Option<String>, k: usize) -> Result<Vec<f64>> {
    let v: Vec<f64> = match s {
        Some(s) => parse_list(s, "--task")?,
        None => Vec::new(),
    };
    if v.len() != k {
        return Err(usage(format!(
            "--task needs {k} values (one per task axis, --task-dims {k}), got {}",
            v.len()
        )));
    }
    Ok(v)
}
