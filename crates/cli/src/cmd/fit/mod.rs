//! `tt fit`: fit a TT-basis model to data (thesis 2.10): regression of the last column on
//! the others, or with `--density` a density `p = F^2 / Z` of the rows.

use crate::common::progress::bar;
use crate::common::{
    duration, lib_err, lib_err_as, num, outln, read_table, save_model, usage, Flags,
};
use anyhow::{Context, Result};
use clap::Args;
use serde_json::json;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;
use tensortrain::fit::{
    data_domain, fit_density, holdout, regress_loss, regress_observed, relative_rmse,
    smoothness_grid, AdamParams, AxisSpec, FitParams, FitReport, LocalSolver, Loss, SweepRecord,
    DEFAULT_MAX_RANK,
};
use tensortrain::func::expr::Expr;
use tensortrain::{Domain, TtFunction};

mod figures;

use figures::{figures, truth_error};

/// Arguments of `tt fit`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct FitArgs {
    /// Data: a float64 .npy (or .csv) of shape (N, d + 1) with the targets in the last column,
    /// or (N, d) with --density.
    #[arg(long)]
    pub data: PathBuf,
    /// Fit a density p = F^2 / Z of the rows (maximum likelihood) instead of a regression.
    #[arg(long)]
    pub density: bool,
    /// Basis per axis as KIND:N (N functions), KIND one of legendre, chebyshev, bspline
    /// (cubic; bspline:N:DEGREE for another degree), fourier, discrete (N categories 0..N-1).
    /// Given once it applies to every axis, or once per axis.
    #[arg(long, required = true)]
    pub basis: Vec<String>,
    /// Bounds LO:HI of the inputs, once for every axis or once per axis [default: the data's
    /// range padded by 5% on each side].
    #[arg(long, allow_hyphen_values = true)]
    pub bounds: Vec<String>,
    /// Largest TT rank (ranks start at --initial-rank and grow while validation improves).
    #[arg(long, default_value_t = DEFAULT_MAX_RANK)]
    pub max_rank: usize,
    /// Starting rank (ranks then grow by one while validation improves, up to --max-rank).
    #[arg(long, default_value_t = 1)]
    pub initial_rank: usize,
    /// Seed of the validation split and the initial cores (same seed, same model bytes).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Share of the rows held out for validation and early stopping (0 validates on the
    /// training rows).
    #[arg(long, default_value_t = tensortrain::fit::DEFAULT_VALIDATION)]
    pub validation: f64,
    /// Relative ridge of the least-squares problems (regression).
    #[arg(long, default_value_t = tensortrain::fit::DEFAULT_RIDGE)]
    pub ridge: f64,
    /// Density only: weight LAMBDA >= 0 of the roughness penalty LAMBDA * int |grad sqrt p|^2
    /// subtracted from the mean log-likelihood (in squared units of the inputs), or `auto`:
    /// fit with LAMBDA = 0, 1e-4, 1e-3 and 1e-2 times the squared mean half-width of the
    /// bounds and keep the best validation log-likelihood (the JSON's `smoothness` says
    /// which). 0 fits by maximum likelihood alone.
    #[arg(long, default_value = "0")]
    pub smoothness: String,
    /// Regression loss: l2 (least squares by ALS), or huber:DELTA or l1, fitted by Adam
    /// from the least-squares model at --max-rank (robust to outliers).
    #[arg(long, default_value = "l2")]
    pub loss: String,
    /// With --loss huber|l1: Adam's epoch limit [default: 200, or as many epochs as 4000
    /// mini-batch steps take where the data are few batches; given, the limit as is].
    #[arg(long)]
    pub epochs: Option<usize>,
    /// With --loss huber|l1: Adam's learning rate, relative to the targets' RMS (Adam runs
    /// on y / rms(y)) [default: 2e-3].
    #[arg(long)]
    pub learning_rate: Option<f64>,
    /// Most sweeps.
    #[arg(long, default_value_t = tensortrain::fit::DEFAULT_MAX_SWEEPS)]
    pub max_sweeps: usize,
    /// Rows per mini-batch.
    #[arg(long, default_value_t = tensortrain::fit::DEFAULT_BATCH)]
    pub batch: usize,
    /// Local least-squares solver of the regression: auto (exact normal equations for
    /// local problems of up to 128 weights whose Gram matrix costs at most 5.4e8 flops,
    /// i.e. up to 26 weights at 10^6 rows; conjugate gradients otherwise, ending a
    /// well-conditioned solve after its first step until the fit first stalls at its
    /// largest ranks, then to a 20-fold residual reduction), normal, or
    /// cg or cg:ITERS (preconditioned conjugate gradients, at most ITERS per local problem).
    /// On large data auto, cg:1 and cg:2 are about equally fast to a given accuracy (10^6
    /// samples, rank 10, 10-D: 0.7-0.9 s per early auto sweep, 0.5-0.8 s per cg:1 sweep on
    /// 2 cores; docs/PERFORMANCE.md).
    #[arg(long, default_value = "auto")]
    pub solver: String,
    /// Also plot the learning curves (training and validation score by sweep) and the model:
    /// for one input variable over the data; for more, the fitted against the observed
    /// values on the validation rows (regression), 1-D slices through the data's median
    /// along up to four variables, and a 2-D slice over the first two (with the data for
    /// two variables). Writes PATH.svg and PATH.png.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// The true function, when known (an expression of x0, x1, ... as in `tt cross --expr`;
    /// with --density, the true density): the plots draw it beside the model on the slices,
    /// and the JSON adds `truth_error`, the relative RMSE of the model against it on 10^4
    /// uniform points of the bounds.
    #[arg(long)]
    pub truth: Option<String>,
    /// Output model file (.ttm).
    #[arg(long, short = 'o')]
    pub output: PathBuf,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

/// The library's names of the fit parameters and the flags that set them.
const FLAGS: &Flags = &[
    ("epochs", "--epochs"),
    ("learning_rate", "--learning-rate"),
    ("basis", "--basis"),
    ("bounds", "--bounds"),
    ("data", "--data"),
    ("max_rank", "--max-rank"),
    ("initial_rank", "--initial-rank"),
    ("validation", "--validation"),
    ("ridge", "--ridge"),
    ("max_sweeps", "--max-sweeps"),
    ("batch", "--batch"),
    ("samples", "--data"),
];

/// `--data`: a float64 table `(rows, cols, row-major data)` ([`read_table`]: `.npy`, or
/// `.csv` / whitespace-separated text); every problem with the file is the user's input, so
/// a usage error. A 1-D `.npy` is one column.
pub fn read_data(path: &Path) -> Result<(usize, usize, Vec<f64>)> {
    let (shape, data) = read_table(path, "--data")?;
    let (rows, cols) = match shape[..] {
        [n] => (n, 1),
        [r, c] => (r, c),
        _ => {
            return Err(usage(format!(
                "--data '{}' is not a 1-D or 2-D table",
                path.display()
            )))
        }
    };
    if cols == 0 || data.is_empty() {
        return Err(usage(format!("--data '{}' holds no rows", path.display())));
    }
    Ok((rows, cols, data))
}

/// The penalties `--smoothness` asks for: one number, or the `auto` grid
/// ([`smoothness_grid`]).
fn parse_smoothness(s: &str, dom: &Domain) -> Result<Vec<f64>> {
    if s.trim() == "auto" {
        return Ok(smoothness_grid(dom));
    }
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(vec![v]),
        _ => Err(usage(format!(
            "--smoothness '{s}': expected a number >= 0 or auto"
        ))),
    }
}

/// A library parse error of `flag`'s value as the usage error `FLAG 'VALUE': expected ...`.
fn flag_err(flag: &str) -> impl Fn(tensortrain::Error) -> anyhow::Error + '_ {
    move |e| match e {
        tensortrain::Error::InvalidParam { reason, .. } => usage(format!("{flag} {reason}")),
        e => lib_err(e),
    }
}

/// `--loss`: `None` for least squares (ALS), else the loss Adam minimizes.
fn parse_loss(s: &str) -> Result<Option<Loss>> {
    match s.parse::<Loss>().map_err(flag_err("--loss"))? {
        Loss::Squared => Ok(None),
        l => Ok(Some(l)),
    }
}

/// `--solver`: auto, normal, cg or cg:ITERS.
fn parse_solver(s: &str) -> Result<LocalSolver> {
    s.parse::<LocalSolver>().map_err(flag_err("--solver"))
}

fn parse_bounds(s: &str) -> Result<(f64, f64)> {
    let bad = || {
        usage(format!(
            "--bounds '{s}': expected LO:HI with finite LO < HI"
        ))
    };
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    let (lo, hi): (f64, f64) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(bad());
    }
    Ok((lo, hi))
}

/// The domain of the inputs ([`data_domain`]): column `k` of `x` (row-major, `d` columns)
/// on `--basis` `k` with `--bounds` `k` or the padded data range.
fn domain(a: &FitArgs, x: &[f64], d: usize) -> Result<Domain> {
    for (flag, n) in [("--basis", a.basis.len()), ("--bounds", a.bounds.len())] {
        if n > 1 && n != d {
            return Err(usage(format!(
                "{flag} is given {n} times; give it once (every axis) or once per axis ({d})"
            )));
        }
    }
    let specs = a
        .basis
        .iter()
        .map(|s| s.parse::<AxisSpec>().map_err(flag_err("--basis")))
        .collect::<Result<Vec<_>>>()?;
    let bounds = a
        .bounds
        .iter()
        .map(|b| parse_bounds(b).map(Some))
        .collect::<Result<Vec<_>>>()?;
    data_domain(x, d, &specs, &bounds).map_err(|e| lib_err_as(e, FLAGS))
}

/// Runs `tt fit`.
///
/// # Errors
/// Usage errors for bad arguments or data (the message names the row, the column or the
/// flag); the files' errors.
pub fn run(a: FitArgs) -> Result<()> {
    let (rows, cols, data) = read_data(&a.data)?;
    let d = if a.density {
        cols
    } else {
        cols.saturating_sub(1)
    };
    if d == 0 {
        return Err(usage(format!(
            "--data '{}' has 1 column: a regression needs (N, d + 1) with the targets last \
             (or give --density for a density of one variable)",
            a.data.display()
        )));
    }
    let (x, y): (Vec<f64>, Vec<f64>) = if a.density {
        (data, Vec::new())
    } else {
        let mut x = Vec::with_capacity(rows * d);
        let mut y = Vec::with_capacity(rows);
        for r in data.chunks_exact(cols) {
            x.extend_from_slice(&r[..d]);
            y.push(r[d]);
        }
        (x, y)
    };
    let dom = domain(&a, &x, d)?;
    let solver = parse_solver(&a.solver)?;
    let truth = a
        .truth
        .as_deref()
        .map(|src| Expr::parse(src, d).map_err(|e| usage(format!("--truth: {e}"))))
        .transpose()?;
    let params = FitParams::default()
        .solver(solver)
        .max_rank(a.max_rank)
        .initial_rank(a.initial_rank)
        .seed(a.seed)
        .validation(a.validation)
        .ridge(a.ridge)
        .max_sweeps(a.max_sweeps)
        .batch(a.batch);
    let progress = bar(
        a.max_sweeps,
        "{spinner} sweep {pos}/{len} {wide_msg} [{elapsed}]",
    );
    let unit = if a.density { "log-likelihood" } else { "error" };
    let mut observe = |r: &SweepRecord| {
        progress.set_position(r.sweep as u64);
        progress.set_message(format!(
            "ranks {:?}, validation {unit} {}",
            r.ranks,
            num(r.validation)
        ));
        ControlFlow::Continue(())
    };
    let loss = parse_loss(&a.loss)?;
    if a.density && loss.is_some() {
        return Err(usage(
            "--loss applies to regressions; drop it with --density",
        ));
    }
    if loss.is_none() && (a.epochs.is_some() || a.learning_rate.is_some()) {
        return Err(usage(
            "--epochs and --learning-rate set the Adam fit of --loss huber:DELTA or l1; \
             least squares (l2) and densities are fitted by sweeps (--max-sweeps)",
        ));
    }
    let smoothness = parse_smoothness(&a.smoothness, &dom)?;
    if !a.density && smoothness.iter().any(|&l| l > 0.0) {
        return Err(usage(
            "--smoothness applies to density fits only; use --ridge for a regression",
        ));
    }
    let start = Instant::now();
    let mut chosen_smoothness = smoothness[0];
    let fitted = if a.density {
        let mut best: Option<(TtFunction, FitReport)> = None;
        for &lambda in &smoothness {
            let p = params.clone().smoothness(lambda);
            let (m, r) =
                fit_density(&dom, &x, &p, Some(&mut observe)).map_err(|e| lib_err_as(e, FLAGS))?;
            if best.as_ref().is_none_or(|b| r.validation > b.1.validation) {
                chosen_smoothness = lambda;
                best = Some((m, r));
            }
        }
        Ok(best.expect("at least one penalty"))
    } else if let Some(loss) = loss {
        let d = AdamParams::default();
        let adam = AdamParams {
            loss,
            epochs: a.epochs.unwrap_or(d.epochs),
            min_steps: if a.epochs.is_some() { 0 } else { d.min_steps },
            learning_rate: a.learning_rate.unwrap_or(d.learning_rate),
            ..d
        };
        regress_loss(&dom, &x, &y, &params, &adam)
    } else {
        regress_observed(&dom, &x, &y, &params, Some(&mut observe))
    };
    progress.finish_and_clear();
    let (model, mut report) = fitted.map_err(|e| lib_err_as(e, FLAGS))?;
    // An Adam fit reports mean losses; the contract's scores are relative RMSE on the split.
    let mut losses = None;
    if loss.is_some() {
        losses = Some((report.train, report.validation));
        let (train, val) = holdout(rows, a.validation, a.seed);
        let val = if val.is_empty() { train.clone() } else { val };
        let score = |idx: &[usize]| relative_rmse(&model, &x, &y, idx).map_err(lib_err);
        report.train = score(&train)?;
        report.validation = score(&val)?;
    }
    let seconds = start.elapsed().as_secs_f64();
    save_model(&model, &a.output)
        .with_context(|| format!("cannot write '{}'", a.output.display()))?;
    outln!(
        "fitted a {} of {} variables to {} rows in {}: {} sweeps ({}), ranks {:?}, \
         train {unit} {}, validation {unit} {}; wrote {}",
        if a.density { "density" } else { "regression" },
        d,
        rows,
        duration(seconds),
        report.sweeps,
        report.stop.name(),
        report.ranks,
        num(report.train),
        num(report.validation),
        a.output.display()
    );
    if let Some(path) = &a.plot {
        let figs = figures(&a, &report, &model, &x, &y, d, truth.as_ref())?;
        for written in crate::plot::save(&figs, figs.len().min(3), path)? {
            outln!("wrote {}", written.display());
        }
    }
    if a.json {
        let history: Vec<_> = report
            .history
            .iter()
            .map(|h| {
                json!({"sweep": h.sweep, "ranks": h.ranks, "train": h.train,
                            "validation": h.validation, "seconds": h.seconds})
            })
            .collect();
        let mut obj = json!({
            "kind": if a.density { "density" } else { "regression" },
            "ndim": d,
            "rows": rows,
            "n_train": report.n_train,
            "n_validation": report.n_validation,
            "ranks": report.ranks,
            "sweeps": report.sweeps,
            "local_iterations": report.local_iterations,
            "stop": report.stop.name(),
            "seconds": seconds,
            "history": history,
            "output": a.output.display().to_string(),
        });
        let (tk, vk) = if a.density {
            ("train_loglik", "validation_loglik")
        } else {
            ("train_error", "validation_error")
        };
        if a.density {
            obj["smoothness"] = json!(chosen_smoothness);
        }
        obj[tk] = json!(report.train);
        obj[vk] = json!(report.validation);
        if let Some(t) = &truth {
            obj["truth_error"] = json!(truth_error(&model, t, a.seed)?);
        }
        if let Some((tl, vl)) = losses {
            obj["loss"] = json!(a.loss);
            obj["train_loss"] = json!(tl);
            obj["validation_loss"] = json!(vl);
        }
        outln!("{obj}");
    }
    Ok(())
}
