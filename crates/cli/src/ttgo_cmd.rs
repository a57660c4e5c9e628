//! `tt sample`, `tt optimize`, `tt plot` and `tt benchmark`: TT distributions and TTGO.

use crate::commands::{build_domain, has_ext, lib_err, load_model, parse_list, usage};
use crate::plot::{self, Figure, PALETTE};
use crate::progress::Bar;
use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;
use tensortrain::cross::CrossParams;
use tensortrain::func::BatchFn;
use tensortrain::io;
use tensortrain::sample::{DensityKind, SampleParams, TtDistribution};
use tensortrain::testfns;
use tensortrain::ttgo::local::{FiniteDiff, Objective};
use tensortrain::ttgo::pipeline::{
    BuildParams, QueryParams, SearchMethod, Solution, Transform, TtgoModel,
};
use tensortrain::Interp;
use tensortrain::func::expr::Expr;

// ---------------------------------------------------------------------------------------
// tt sample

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
    /// Sample Pr ∝ P (the model must be nonnegative) instead of Pr ∝ P^2.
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

pub fn cmd_sample(a: SampleArgs) -> Result<()> {
    let m = load_model(&a.model)?;
    let kind = if a.linear {
        DensityKind::Linear
    } else {
        DensityKind::Squared
    };
    let start = Instant::now();
    let dist = TtDistribution::new(&m.tt, kind).map_err(lib_err)?;
    let params = SampleParams::default()
        .alpha(a.alpha)
        .seed(a.seed)
        .spread(a.spread);
    let d = m.tt.ndim();
    let written;
    // Preparing the distribution and drawing; writing the file is not included.
    let seconds;
    if a.indices {
        let idx = dist.sample(a.count, &params).map_err(lib_err)?;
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
            .sample_points(&m.domain, a.count, &params)
            .map_err(lib_err)?;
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
        "drew {} samples of Pr ∝ {} (alpha {}) in {:.3} s; wrote {} values to {}",
        a.count,
        if a.linear { "P" } else { "P^2" },
        a.alpha,
        seconds,
        written,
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

/// A row-major `rows x cols` table to `.csv` (values as `fmt` prints them) or, otherwise,
/// to `.npy` with `npy`.
fn write_table<T: Copy>(
    path: &Path,
    cols: usize,
    data: &[T],
    fmt: impl Fn(T) -> String,
    npy: impl FnOnce() -> tensortrain::Result<()>,
) -> Result<()> {
    let r = if has_ext(path, "csv") {
        let mut s = String::with_capacity(data.len() * 12);
        for row in data.chunks(cols.max(1)) {
            let line: Vec<String> = row.iter().map(|&v| fmt(v)).collect();
            s.push_str(&line.join(","));
            s.push('\n');
        }
        std::fs::write(path, s).map_err(tensortrain::Error::from)
    } else {
        npy()
    };
    r.with_context(|| format!("cannot write '{}'", path.display()))
}

// ---------------------------------------------------------------------------------------
// The problem: a cost, its domain, and how the TTGO model is built or loaded.

#[derive(Copy, Clone, Debug, ValueEnum)]
pub enum TransformArg {
    /// P = exp(-beta C^2) (the thesis's choice; needs C >= 0).
    ExpNegSquared,
    /// P = exp(-beta C).
    ExpNeg,
}

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct ProblemArgs {
    /// Built-in function (see `tt functions`), or gmm-modes (a 6-component mixture with a
    /// known global optimum, as the cost -ln P). The densities gaussian and gmm are maximized
    /// (their cost is -P); the others are costs to minimize.
    #[arg(long, short = 'f', conflicts_with = "expr")]
    pub function: Option<String>,
    /// A cost to minimize, an expression in x0..x{D-1}; the first --task-dims variables are
    /// the task.
    #[arg(long, short = 'e', allow_hyphen_values = true)]
    pub expr: Option<String>,
    /// Number of variables D (task and decision together).
    #[arg(long, short = 'd')]
    pub dim: usize,
    /// Bounds LO:HI, once for every axis or D times (default: the function's standard
    /// domain, or -1:1 for expressions).
    #[arg(long, allow_hyphen_values = true, value_name = "LO:HI")]
    pub bounds: Vec<String>,
    /// Nodes per axis of the coarse grid that cross works on (once, or D times).
    #[arg(long, value_name = "N")]
    pub grid: Vec<usize>,
    /// Nodes per axis after refinement by interpolation (0: no refinement).
    #[arg(long, default_value_t = 500)]
    pub fine_grid: usize,
    /// Number of leading variables that are task parameters.
    #[arg(long, default_value_t = 0)]
    pub task_dims: usize,
    /// Cost-to-density transform (costs only; default exp-neg for himmelblau,
    /// himmelblau-task (as in thesis B.1) and gmm-modes, exp-neg-squared otherwise).
    #[arg(long, value_enum)]
    pub transform: Option<TransformArg>,
    /// Scale beta of the transform.
    #[arg(long, default_value_t = 1.0)]
    pub beta: f64,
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
    /// Save the built TTGO model to this file (.ttm).
    #[arg(long)]
    pub save: Option<PathBuf>,
}

/// A cost over the full variable vector, with finite-difference gradients for the local
/// solver (expressions and built-ins have no derivative code).
pub struct Cost {
    f: Box<dyn BatchFn + Send>,
    sign: f64,
    lower: Vec<f64>,
    upper: Vec<f64>,
    pub label: String,
    pub is_density: bool,
}

impl Cost {
    fn point(&self, x: &[f64]) -> f64 {
        let mut out = [0.0];
        match self.f.eval_points(x, &mut out) {
            Ok(()) => self.sign * out[0],
            Err(_) => f64::NAN,
        }
    }
}

impl BatchFn for Cost {
    fn ndim(&self) -> usize {
        self.f.ndim()
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> tensortrain::Result<()> {
        self.f.eval_points(x, out)?;
        for v in out.iter_mut() {
            *v *= self.sign;
        }
        Ok(())
    }
}

impl Objective for Cost {
    fn ndim(&self) -> usize {
        self.f.ndim()
    }
    fn value(&self, x: &[f64]) -> f64 {
        self.point(x)
    }
    fn value_grad(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        // The library's bounded differences (never evaluated outside the box).
        match FiniteDiff::new(x.len(), |y: &[f64]| self.point(y))
            .with_bounds(&self.lower, &self.upper)
        {
            Ok(fd) => fd.value_grad(x, grad),
            Err(_) => {
                grad.iter_mut().for_each(|g| *g = f64::NAN);
                f64::NAN
            }
        }
    }
}

const DENSITIES: &[&str] = &["gaussian", "gmm"];

/// The B.1-style Gaussian mixture with a known global optimum and competing modes, as a
/// cost: `C(x) = -ln sum_j alpha_j exp(-beta ||x - a_j||^2)` on `[-2, 2]^d` with 6
/// components, the heaviest (alpha 1) at `(0.5, ..., 0.5)` and five lighter ones (alpha
/// 0.9 .. 0.5) at seeded positions at least 1.5 apart. With the transform `exp(-C)` the
/// density is exactly the mixture; the global minimum `C ~ 0` is at the heaviest center (the
/// other components contribute below `exp(-beta 1.5^2)` there), the competing modes have
/// `C ~ -ln(alpha_j)` (0.105 .. 0.69). Unlike the mixture itself, the cost has useful
/// gradients far from the centers, which the pivot seeding of the TTGO build needs in high
/// dimension.
pub struct GmmModes {
    d: usize,
    beta: f64,
    log_alpha: Vec<f64>,
    centers: Vec<Vec<f64>>,
}

impl GmmModes {
    pub fn new(d: usize, beta: f64) -> Self {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut centers = vec![vec![0.5; d]];
        let mut tries = 0;
        while centers.len() < 6 && tries < 100_000 {
            tries += 1;
            let c: Vec<f64> = (0..d).map(|_| rng.random_range(-1.5..1.5)).collect();
            let far = centers.iter().all(|o| {
                o.iter()
                    .zip(&c)
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum::<f64>()
                    >= 1.5 * 1.5
            });
            if far {
                centers.push(c);
            }
        }
        let log_alpha = [1.0f64, 0.9, 0.8, 0.7, 0.6, 0.5][..centers.len()]
            .iter()
            .map(|a| a.ln())
            .collect();
        GmmModes {
            d,
            beta,
            log_alpha,
            centers,
        }
    }
    fn value(&self, x: &[f64]) -> f64 {
        let terms: Vec<f64> = self
            .centers
            .iter()
            .zip(&self.log_alpha)
            .map(|(c, la)| {
                la - self.beta * c.iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum::<f64>()
            })
            .collect();
        let m = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        -(m + terms.iter().map(|t| (t - m).exp()).sum::<f64>().ln())
    }
}

impl BatchFn for GmmModes {
    fn ndim(&self) -> usize {
        self.d
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> tensortrain::Result<()> {
        for (o, p) in out.iter_mut().zip(x.chunks_exact(self.d)) {
            *o = self.value(p);
        }
        Ok(())
    }
}

pub struct Problem {
    pub cost: Arc<Cost>,
    pub model: TtgoModel,
    pub build_seconds: f64,
    pub built: bool,
}

/// The cost, its label, its default bounds, and whether it is a density.
type CostParts = (Box<dyn BatchFn + Send>, String, Vec<(f64, f64)>, bool);

pub fn setup(p: &ProblemArgs, json: bool) -> Result<Problem> {
    if p.dim == 0 {
        return Err(usage("--dim must be at least 1"));
    }
    if p.task_dims >= p.dim {
        return Err(usage(format!(
            "--task-dims {} leaves no decision variable: it must be below --dim {}",
            p.task_dims, p.dim
        )));
    }
    let (f, label, default_bounds, is_density): CostParts = if let Some(name) = &p.function {
        if name == "gmm-modes" {
            let g = GmmModes::new(p.dim, 25.0);
            (Box::new(g), name.clone(), vec![(-2.0, 2.0); p.dim], false)
        } else {
            let f = testfns::by_name(name, p.dim).map_err(lib_err)?;
            let b = f.bounds();
            let dens = DENSITIES.contains(&name.as_str());
            (Box::new(BoxedTest(f)), name.clone(), b, dens)
        }
    } else if let Some(src) = &p.expr {
        let e = Expr::parse(src, p.dim).map_err(|e| usage(format!("--expr: {e}")))?;
        (Box::new(e), src.clone(), vec![(-1.0, 1.0); p.dim], false)
    } else {
        return Err(usage("give --function NAME or --expr COST"));
    };
    let coarse = build_domain(
        p.dim,
        &p.bounds,
        &p.grid,
        crate::args::AxisKindArg::Uniform,
        &default_bounds,
        100,
    )?;
    let lower: Vec<f64> = coarse.axes().iter().map(|a| a.bounds().0).collect();
    let upper: Vec<f64> = coarse.axes().iter().map(|a| a.bounds().1).collect();
    let cost = Arc::new(Cost {
        f,
        sign: if is_density { -1.0 } else { 1.0 },
        lower,
        upper,
        label: label.clone(),
        is_density,
    });
    let start = Instant::now();
    let (model, built) = if let Some(path) = &p.model {
        let m = load_model(path)?;
        let model = TtgoModel::from_model(m, Some(p.task_dims)).map_err(lib_err)?;
        if model.domain().ndim() != p.dim {
            return Err(usage(format!(
                "the model in '{}' has {} axes, but --dim is {}",
                path.display(),
                model.domain().ndim(),
                p.dim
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
        let transform = if is_density {
            Transform::Custom {
                name: "-C (the function is a density)".into(),
                f: Arc::new(|c: f64| -c),
            }
        } else {
            let default = if label.starts_with("himmelblau") || label == "gmm-modes" {
                TransformArg::ExpNeg
            } else {
                TransformArg::ExpNegSquared
            };
            match p.transform.unwrap_or(default) {
                TransformArg::ExpNegSquared => Transform::ExpNegSquared { beta: p.beta },
                TransformArg::ExpNeg => Transform::ExpNeg { beta: p.beta },
            }
        };
        let params = BuildParams::default()
            .task_dims(p.task_dims)
            .seed_starts(p.seed_starts)
            .transform(transform)
            .cross(cross.clone())
            .fine_nodes(if p.fine_grid == 0 {
                None
            } else {
                Some(p.fine_grid)
            });
        let mut bar = Bar::new(cross.max_sweeps);
        let r = TtgoModel::build(cost.as_ref(), &coarse, &params, &label, Some(&mut bar));
        bar.finish();
        let (model, report) = r.map_err(lib_err)?;
        if !json {
            outln!("built: {report}");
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
        model,
        build_seconds,
        built,
    })
}

struct BoxedTest(Box<dyn testfns::TestFunction>);

impl BatchFn for BoxedTest {
    fn ndim(&self) -> usize {
        self.0.ndim()
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> tensortrain::Result<()> {
        self.0.eval_points(x, out)
    }
}

fn parse_task(s: &Option<String>, k: usize) -> Result<Vec<f64>> {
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

// ---------------------------------------------------------------------------------------
// tt optimize

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct OptimizeArgs {
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Task values v1,..,vK (K = --task-dims).
    #[arg(long, allow_hyphen_values = true)]
    pub task: Option<String>,
    /// Prioritized sampling with priority A in [0, 1) (with --samples).
    #[arg(long, conflicts_with = "top_k")]
    pub alpha: Option<f64>,
    /// Number of samples for prioritized sampling.
    #[arg(long, conflicts_with = "top_k")]
    pub samples: Option<usize>,
    /// Deterministic top-k search (Algorithm 5) for K candidates (the default, K = 10).
    #[arg(long)]
    pub top_k: Option<usize>,
    /// Beam width of the top-k search.
    #[arg(long, default_value_t = 100)]
    pub beam: usize,
    /// Number of solutions to keep and refine.
    #[arg(long)]
    pub keep: Option<usize>,
    /// Do not refine the candidates with the local solver.
    #[arg(long)]
    pub no_refine: bool,
    /// Return one solution per distinct mode: drop solutions within this distance (box
    /// scaled to [0, 1] per axis, max-norm) of a better one.
    #[arg(long)]
    pub diversity: Option<f64>,
    /// Seed of the sampling.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

fn query_params(a: &OptimizeArgs) -> Result<QueryParams> {
    let (beam, seed) = (a.beam, a.seed);
    let search = match (a.alpha, a.samples, a.top_k) {
        (_, _, Some(k)) => SearchMethod::TopK {
            k,
            beam: beam.max(k),
        },
        (None, None, None) => SearchMethod::TopK {
            k: 10,
            beam: beam.max(10),
        },
        (a, n, None) => SearchMethod::Sample {
            alpha: a.unwrap_or(0.0),
            samples: n.unwrap_or(100),
            seed,
        },
    };
    let keep = a.keep.unwrap_or(match search {
        SearchMethod::TopK { k, .. } => k,
        SearchMethod::Sample { samples, .. } => samples.min(10),
    });
    Ok(QueryParams::default()
        .search(search)
        .keep(keep)
        .refine(!a.no_refine)
        .diversity(a.diversity))
}

pub fn cmd_optimize(a: OptimizeArgs) -> Result<()> {
    let task = parse_task(&a.task, a.problem.task_dims)?;
    let qp = query_params(&a)?;
    let prob = setup(&a.problem, a.json)?;
    let report = prob
        .model
        .query(&task, prob.cost.as_ref(), &qp)
        .map_err(lib_err)?;
    let sign = if prob.cost.is_density { -1.0 } else { 1.0 };
    {
        outln!("{}: {}", prob.cost.label, report);
        for (i, s) in report.solutions.iter().enumerate() {
            outln!(
                "{:>3}  {} = {:.6e}  (candidate {:.6e})  x = [{}]",
                i + 1,
                if prob.cost.is_density {
                    "density"
                } else {
                    "cost"
                },
                sign * s.cost,
                sign * s.initial_cost,
                s.x.iter()
                    .map(|v| format!("{v:.6}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }
    if a.json {
        let sol = |s: &Solution| json!({"x": s.x, "cost": s.cost, "initial_x": s.initial_x, "initial_cost": s.initial_cost});
        outln!(
            "{}",
            json!({
                "function": prob.cost.label,
                "task": task,
                "solutions": report.solutions.iter().map(sol).collect::<Vec<_>>(),
                "candidates": report.candidates,
                "build_seconds": if prob.built { prob.build_seconds } else { 0.0 },
                "load_seconds": if prob.built { 0.0 } else { prob.build_seconds },
                "query_seconds": report.seconds,
                "condition_seconds": report.condition_seconds,
                "search_seconds": report.search_seconds,
                "rescore_seconds": report.rescore_seconds,
                "refine_seconds": report.refine_seconds,
                "ranks": prob.model.tt().ranks(),
                "modes": prob.model.tt().modes(),
            })
        );
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// tt plot

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct PlotArgs {
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Task values v1,..,vK (K = --task-dims).
    #[arg(long, allow_hyphen_values = true)]
    pub task: Option<String>,
    /// One panel per sample priority.
    #[arg(long, default_value = "0,0.5,0.75,0.9")]
    pub alphas: String,
    /// Samples per panel.
    #[arg(long, default_value_t = 1000)]
    pub samples: usize,
    /// The two decision axes to show (0-based among the decision variables).
    #[arg(long, default_value = "0,1")]
    pub axes: String,
    /// Contour resolution per axis.
    #[arg(long, default_value_t = 120)]
    pub resolution: usize,
    /// Seed of the sampling.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output path: writes PATH.svg and PATH.png.
    #[arg(long, short = 'o')]
    pub output: PathBuf,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

pub fn cmd_plot(a: PlotArgs) -> Result<()> {
    let task = parse_task(&a.task, a.problem.task_dims)?;
    let alphas: Vec<f64> = parse_list(&a.alphas, "--alphas")?;
    let axes: Vec<f64> = parse_list(&a.axes, "--axes")?;
    let prob = setup(&a.problem, a.json)?;
    let k = prob.model.task_dims();
    let m = prob.model.decision_dims();
    if axes.len() != 2
        || axes
            .iter()
            .any(|&v| v < 0.0 || v.fract() != 0.0 || v as usize >= m)
    {
        return Err(usage(format!(
            "--axes needs two distinct decision-axis numbers in 0..{m}, got '{}'",
            a.axes
        )));
    }
    let (ax, ay) = (axes[0] as usize, axes[1] as usize);
    if ax == ay && m > 1 {
        return Err(usage("--axes: the two axes must differ"));
    }
    if !(2..=1000).contains(&a.resolution) {
        return Err(usage("--resolution must be in 2..=1000"));
    }
    // The slice through the best solution for the other decision axes.
    let best = prob
        .model
        .query(
            &task,
            prob.cost.as_ref(),
            &QueryParams::default()
                .search(SearchMethod::TopK { k: 1, beam: 100 })
                .keep(1),
        )
        .map_err(lib_err)?;
    let x_best = best
        .solutions
        .first()
        .map(|s| s.x.clone())
        .unwrap_or(vec![0.0; m]);
    let dom = prob.model.domain();
    let (xlo, xhi) = dom.axis(k + ax).bounds();
    let (ylo, yhi) = dom.axis(k + ay).bounds();
    let res = a.resolution;
    let mut pts = Vec::with_capacity(res * res * (k + m));
    for iy in 0..res {
        for ix in 0..res {
            pts.extend_from_slice(&task);
            let mut x = x_best.clone();
            x[ax] = xlo + (xhi - xlo) * (ix as f64 + 0.5) / res as f64;
            if m > 1 {
                x[ay] = ylo + (yhi - ylo) * (iy as f64 + 0.5) / res as f64;
            }
            pts.extend_from_slice(&x);
        }
    }
    let mut vals = vec![0.0; res * res];
    prob.cost.eval_points(&pts, &mut vals).map_err(lib_err)?;
    let (cond, cdom) = prob
        .model
        .condition(&task, Interp::Linear)
        .map_err(lib_err)?;
    let dist = TtDistribution::squared_right_orthogonal(&cond).map_err(lib_err)?;
    let mut figs = Vec::new();
    let mut counts = Vec::new();
    for &alpha in &alphas {
        let params = SampleParams::default()
            .alpha(alpha)
            .seed(a.seed)
            .spread(true);
        let s = dist
            .sample_points(&cdom, a.samples, &params)
            .map_err(lib_err)?;
        let xs: Vec<f64> = s.chunks(m).map(|r| r[ax]).collect();
        let ys: Vec<f64> = s
            .chunks(m)
            .map(|r| if m > 1 { r[ay] } else { 0.0 })
            .collect();
        let title = if task.is_empty() {
            format!("{}: alpha = {alpha}", prob.cost.label)
        } else {
            format!(
                "{}: task ({}), alpha = {alpha}",
                prob.cost.label,
                task.iter()
                    .map(|v| format!("{v}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        let mut f = Figure::new(&title, &format!("x{}", k + ax), &format!("x{}", k + ay))
            .x_range(xlo, xhi)
            .y_range(ylo, yhi);
        // Cost contours: dark = low cost (thesis figures B.1-B.5); for densities dark = high.
        let shown: Vec<f64> = if prob.cost.is_density {
            vals.clone()
        } else {
            vals.iter().map(|v| (1.0 + v.max(0.0)).ln()).collect()
        };
        f.heatmap(&shown, res, res, (xlo, xhi), (ylo, yhi), true);
        f.scatter(&xs, &ys, PALETTE[0], 1.6, "samples");
        f.scatter(
            &[x_best[ax]],
            &[if m > 1 { x_best[ay] } else { 0.0 }],
            PALETTE[3],
            4.0,
            "best",
        );
        figs.push(f);
        counts.push(s.len() / m);
    }
    let written = plot::save(&figs, 2, &a.output)?;
    for w in &written {
        outln!("wrote {}", w.display());
    }
    if a.json {
        outln!(
            "{}",
            json!({
                "files": written.iter().map(|w| w.display().to_string()).collect::<Vec<_>>(),
                "alphas": alphas,
                "samples": counts,
                "best": x_best,
            })
        );
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// tt search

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

pub fn cmd_search(a: SearchArgs) -> Result<()> {
    use tensortrain::ttgo::optima::extrema;
    use tensortrain::ttgo::search::{top_k, SearchParams};
    let m = load_model(&a.model)?;
    let continuous: Vec<bool> = m.domain.axes().iter().map(|x| !x.is_discrete()).collect();
    let sp = SearchParams::default()
        .beam(a.beam)
        .top_k(a.top_k.min(a.beam).max(1))
        .continuous(Some(continuous));
    let cand =
        |idx: &[usize], value: f64| json!({"idx": idx, "x": m.domain.point(idx), "value": value});
    let start = Instant::now();
    if a.extrema {
        let e = extrema(&m.tt, &sp).map_err(lib_err)?;
        let seconds = start.elapsed().as_secs_f64();
        outln!(
            "min P = {:.6e} at {:?}\nmax P = {:.6e} at {:?}\n({:.4} s)",
            e.min.value,
            m.domain.point(&e.min.idx),
            e.max.value,
            m.domain.point(&e.max.idx),
            seconds
        );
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
        let c = top_k(&m.tt, &sp).map_err(lib_err)?;
        let seconds = start.elapsed().as_secs_f64();
        for (i, c) in c.iter().enumerate() {
            outln!(
                "{:>3}  P = {:.6e}  x = {:?}",
                i + 1,
                c.value,
                m.domain.point(&c.idx)
            );
        }
        outln!("({:.4} s)", seconds);
        if a.json {
            outln!(
                "{}",
                json!({"candidates": c.iter().map(|c| cand(&c.idx, c.value)).collect::<Vec<_>>(), "seconds": seconds})
            );
        }
    }
    Ok(())
}
