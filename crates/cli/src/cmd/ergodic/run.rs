//! `tt ergodic run`: the TT ergodic controller on a built-in Gaussian mixture or a density
//! model; writes the trajectory and the ergodic metric (CSV) and plots (SVG + PNG).

use super::params::{params, StatsArgs, FLAGS};
use crate::common::{
    count, count_as, duration, lib_err, load_model, num, progress, rob_err_as, usage,
};
use crate::plot::{self, Figure, Marker, MarkerStyle, Shading, Stroke, PALETTE, WHITE};
use anyhow::{Context, Result};
use clap::Args;
use robotics::ergodic::{fourier_coefficients, Basis, CoefficientParams, ErgodicController};
use serde_json::json;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;
use tensortrain::func::{BatchFn, FnBatch};
use tensortrain::gmm::Gmm;
use tensortrain::memory;
use tensortrain::Interp;

/// Arguments of `tt ergodic run`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct RunArgs {
    /// Dimension of the built-in scenario (a random isotropic Gaussian mixture on [0, 1]^d).
    #[arg(long, short = 'd', default_value_t = 2)]
    pub dim: usize,
    /// Components of the built-in mixture.
    #[arg(long, default_value_t = 4)]
    pub components: usize,
    /// Variance of each component of the built-in mixture.
    #[arg(long, default_value_t = 0.01)]
    pub variance: f64,
    /// Density model (.ttm or .npz, values >= 0) instead of the built-in mixture; its domain
    /// is the exploration box, evaluated with linear interpolation.
    #[arg(long, conflicts_with_all = ["dim", "components", "variance"])]
    pub model: Option<PathBuf>,
    /// Basis functions per axis K.
    #[arg(long, default_value_t = 10)]
    pub basis: usize,
    /// Control steps.
    #[arg(long, default_value_t = 10_000)]
    pub steps: usize,
    /// Time step in seconds.
    #[arg(long, default_value_t = 0.01)]
    pub dt: f64,
    /// Maximal speed (or acceleration with --second-order).
    #[arg(long, default_value_t = 1.0)]
    pub u_max: f64,
    /// Acceleration-controlled point mass with this damping (per second).
    #[arg(long, value_name = "DAMPING")]
    pub second_order: Option<f64>,
    #[command(flatten)]
    pub stats: StatsArgs,
    /// Start position, comma-separated (default: the centre of the box).
    #[arg(long, value_delimiter = ',')]
    pub start: Vec<f64>,
    /// Seed of the built-in mixture.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output prefix: PREFIX_trajectory.csv, PREFIX_metric.csv and the plots.
    #[arg(long, short = 'o', default_value = "ergodic")]
    pub out: PathBuf,
    /// Do not draw plots.
    #[arg(long)]
    pub no_plot: bool,
    /// Print a JSON summary as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

/// Bytes per step of `tt ergodic run` in `d` dimensions with `sl` state coordinates: the
/// state kept for the files and plots, its line of the trajectory CSV (up to 24 characters
/// per number), and with plots the trajectory's coordinates and marks in each panel.
fn bytes_per_step(d: usize, sl: usize, plot: bool) -> usize {
    let panels = (d / 2).max(1);
    8 * sl + 24 * (sl + 2) + if plot { 40 * panels } else { 0 }
}

fn with_suffix(prefix: &Path, suffix: &str) -> PathBuf {
    let name = prefix
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "ergodic".into());
    prefix.with_file_name(format!("{name}_{suffix}"))
}

/// Runs `tt ergodic run`.
///
/// # Errors
/// Usage errors for bad arguments; the model file's, the controller's and the output files'
/// errors.
pub fn run(a: RunArgs) -> Result<()> {
    crate::common::check_output_path(&a.out, "--out")?;
    if a.steps == 0 {
        return Err(usage("--steps must be at least 1"));
    }
    let t0 = Instant::now();
    // The density and its box.
    let (density, basis): (Box<dyn BatchFn>, Basis) = match &a.model {
        Some(path) => {
            let model = load_model(path)?;
            // Its negative values are clamped to zero below, so a policy or a value (an
            // advantage or a return, mostly negative) would pass as some density.
            if let Some(sys) = model.meta(robotics::ttpi::policy::META_SYSTEM) {
                return Err(usage(format!(
                    "--model '{}' is a policy or value of `tt ttpi train` (system '{sys}'), not \
                     a density: give a model of a density (values >= 0)",
                    path.display()
                )));
            }
            let d = model.domain().ndim();
            let (lo, hi): (Vec<f64>, Vec<f64>) =
                model.domain().axes().iter().map(|ax| ax.bounds()).unzip();
            let basis = Basis::new(lo, hi, a.basis).map_err(|e| rob_err_as(e, FLAGS))?;
            let f = FnBatch::new(d, move |x: &[f64], out: &mut [f64]| {
                let v = model.tt().eval_points(model.domain(), x, Interp::Linear)?;
                // Interpolation can undershoot a little below zero next to zeros.
                for (o, v) in out.iter_mut().zip(v) {
                    *o = v.max(0.0);
                }
                Ok(())
            });
            (Box::new(f), basis)
        }
        None => {
            if !(a.variance > 0.0 && a.variance.is_finite()) {
                return Err(usage(format!(
                    "--variance must be positive, got {}",
                    a.variance
                )));
            }
            let basis = Basis::cube(a.dim, 0.0, 1.0, a.basis).map_err(|e| rob_err_as(e, FLAGS))?;
            let g = Gmm::random_reference(a.dim, a.components, a.variance, (0.2, 0.8), a.seed)
                .map_err(|e| rob_err_as(e.into(), FLAGS))?;
            (Box::new(g), basis)
        }
    };
    let d = basis.ndim();
    let p = params(a.u_max, a.dt, &a.stats, a.second_order);
    let sl = p.state_len(d);
    memory::check(
        "--steps",
        memory::bytes(&[a.steps.saturating_add(1), bytes_per_step(d, sl, !a.no_plot)]),
    )
    .map_err(lib_err)?;
    let (coeffs, rep) = fourier_coefficients(
        density.as_ref(),
        &basis,
        &CoefficientParams::for_basis(a.basis),
    )
    .map_err(|e| rob_err_as(e, FLAGS))?;
    let mut ctl = ErgodicController::new(&coeffs, &p).map_err(|e| rob_err_as(e, FLAGS))?;
    let pre = t0.elapsed().as_secs_f64();
    let mut x: Vec<f64> = if a.start.is_empty() {
        (0..d)
            .map(|i| 0.5 * (basis.lo()[i] + basis.hi()[i]))
            .collect()
    } else if a.start.len() == d {
        a.start.clone()
    } else {
        return Err(usage(format!(
            "--start has {} numbers, the box has {d} dimensions",
            a.start.len()
        )));
    };
    x.resize(sl, 0.0);
    let mut u = vec![0.0; d];
    let bar = progress::bar(a.steps, "{spinner} step {pos}/{len} {wide_msg} [{elapsed}]");
    let every = (a.steps / 200).max(1);
    let mut states = Vec::with_capacity((a.steps + 1) * x.len());
    states.extend_from_slice(&x);
    // The metric at t = 0 (W = Phi(x(0))), so that the start value does not depend on the
    // recording interval, which depends on --steps.
    let (mut msteps, mut metric) = (
        vec![0],
        vec![ctl.start_metric(&x).map_err(|e| rob_err_as(e, FLAGS))?],
    );
    let t1 = Instant::now();
    let mut step_time = 0.0;
    for t in 1..=a.steps {
        let s = Instant::now();
        ctl.step(&x, &mut u).map_err(|e| rob_err_as(e, FLAGS))?;
        step_time += s.elapsed().as_secs_f64();
        ctl.advance(&mut x, &u);
        states.extend_from_slice(&x);
        if t % every == 0 || t == a.steps {
            let m = ctl.metric();
            msteps.push(t);
            metric.push(m);
            bar.set_position(t as u64);
            bar.set_message(format!("ergodic metric {}", num(m)));
        }
    }
    bar.finish_and_clear();
    let run_seconds = t1.elapsed().as_secs_f64();
    // Files.
    let sl = x.len();
    let traj_path = with_suffix(&a.out, "trajectory.csv");
    let mut s = String::from("step,t");
    for i in 0..d {
        s.push_str(&format!(",x{i}"));
    }
    if sl > d {
        for i in 0..d {
            s.push_str(&format!(",v{i}"));
        }
    }
    s.push('\n');
    for (t, row) in states.chunks(sl).enumerate() {
        s.push_str(&format!("{t},{}", t as f64 * a.dt));
        for v in row {
            s.push_str(&format!(",{v}"));
        }
        s.push('\n');
    }
    std::fs::write(&traj_path, s)
        .with_context(|| format!("cannot write {}", traj_path.display()))?;
    let metric_path = with_suffix(&a.out, "metric.csv");
    let mut s = String::from("step,t,metric\n");
    for (t, m) in msteps.iter().zip(&metric) {
        s.push_str(&format!("{t},{},{m}\n", *t as f64 * a.dt));
    }
    std::fs::write(&metric_path, s)
        .with_context(|| format!("cannot write {}", metric_path.display()))?;
    let mut written = vec![traj_path, metric_path];
    if !a.no_plot {
        written.extend(plot_run(
            &a.out,
            density.as_ref(),
            &basis,
            &states,
            sl,
            &msteps,
            &metric,
            a.dt,
        )?);
    }
    let last = *metric.last().unwrap_or(&f64::NAN);
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "ergodic run: d = {d}, K = {} basis functions per axis, {} of {} ({} of simulated time)",
        a.basis,
        count(a.steps, "step"),
        duration(a.dt),
        duration(a.steps as f64 * a.dt)
    )?;
    writeln!(
        out,
        "  coefficients: ranks {:?} from {}; pre-processing {}",
        coeffs.tt().ranks(),
        count_as(rep.evals, "density evaluation", "density evaluations"),
        duration(pre)
    )?;
    writeln!(
        out,
        "  ergodic metric: {} at t = 0 -> {}; mean control step {}",
        num(metric.first().copied().unwrap_or(f64::NAN)),
        num(last),
        duration(step_time / a.steps.max(1) as f64)
    )?;
    for w in &written {
        writeln!(out, "  wrote {}", w.display())?;
    }
    if a.json {
        let j = json!({
            "dim": d,
            "basis": a.basis,
            "steps": a.steps,
            "dt": a.dt,
            "u_max": a.u_max,
            "coefficient_ranks": coeffs.tt().ranks(),
            "density_evals": rep.evals,
            "preprocess_seconds": pre,
            "run_seconds": run_seconds,
            "step_mean_seconds": step_time / a.steps.max(1) as f64,
            "metric_first": metric.first(),
            "metric_last": last,
            "final_state": &x,
            "files": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        });
        writeln!(out, "{j}")?;
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn plot_run(
    prefix: &Path,
    density: &dyn BatchFn,
    basis: &Basis,
    states: &[f64],
    sl: usize,
    msteps: &[usize],
    metric: &[f64],
    dt: f64,
) -> Result<Vec<PathBuf>> {
    let d = basis.ndim();
    let (lo, hi) = (basis.lo(), basis.hi());
    let mut figs = Vec::new();
    // One panel per pair of axes (0,1), (2,3), ...; the density underneath in 2-D.
    let pairs: Vec<(usize, usize)> = if d == 1 {
        vec![(0, 0)]
    } else {
        (0..d / 2).map(|p| (2 * p, 2 * p + 1)).collect()
    };
    for &(i, j) in &pairs {
        let title = if d == 1 {
            "trajectory over time".to_string()
        } else if d == 2 {
            "trajectory over the target density".to_string()
        } else {
            format!("trajectory, axes {i} and {j}")
        };
        let y_label = if d == 1 {
            "time step".to_string()
        } else {
            format!("x{j}")
        };
        let mut f = Figure::new(&title, &format!("x{i}"), &y_label)
            .size(560.0, 470.0)
            .x_range(lo[i], hi[i]);
        if d == 2 {
            let n = 100;
            let mut pts = Vec::with_capacity(n * n * 2);
            for iy in 0..n {
                for ix in 0..n {
                    pts.push(lo[0] + (hi[0] - lo[0]) * (ix as f64 + 0.5) / n as f64);
                    pts.push(lo[1] + (hi[1] - lo[1]) * (iy as f64 + 0.5) / n as f64);
                }
            }
            let mut vals = vec![0.0; n * n];
            density.eval_points(&pts, &mut vals)?;
            f.heatmap(
                &vals,
                n,
                n,
                (lo[0], hi[0]),
                (lo[1], hi[1]),
                Shading::density("target density (dark: high)"),
            );
        }
        let xs: Vec<f64> = states.chunks(sl).map(|r| r[i]).collect();
        let ys: Vec<f64> = if d == 1 {
            (0..xs.len()).map(|t| t as f64).collect()
        } else {
            states.chunks(sl).map(|r| r[j]).collect()
        };
        let f = if d == 1 { f } else { f.y_range(lo[j], hi[j]) };
        let mut f = f;
        f.line_styled(
            &xs,
            &ys,
            // Thin over the density, so that it shows through; bolder on blank axes.
            Stroke {
                width: if d == 2 { 0.6 } else { 1.0 },
                opacity: if d == 2 { 0.6 } else { 0.9 },
                ..Stroke::solid(PALETTE[3])
            },
            "trajectory",
        );
        f.markers(
            &xs[..1],
            &ys[..1],
            MarkerStyle::highlight(Marker::Diamond, WHITE),
            "start",
        );
        figs.push(f);
    }
    let mut written = plot::save(&figs, figs.len().min(3), &with_suffix(prefix, "trajectory"))?;
    let ts: Vec<f64> = msteps.iter().map(|&t| t as f64 * dt).collect();
    let mut f = Figure::new(
        "ergodic metric of the TT controller",
        "time (s)",
        "ergodic metric",
    )
    .size(560.0, 420.0)
    .log_y(true);
    f.line(&ts, metric, PALETTE[0], "");
    written.extend(plot::save(&[f], 1, &with_suffix(prefix, "metric"))?);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::common::testing::parse;

    /// Issue 10: the reported start value is the metric at t = 0, whatever `--steps` is (it
    /// was the first recorded sample, taken after `steps / 200` steps).
    #[test]
    fn issue10_run_start_metric_does_not_depend_on_steps() {
        let dir = std::env::temp_dir().join(format!("tt-ergodic-run-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let first_row = |steps: &str| {
            let out = dir.join(format!("s{steps}"));
            run(parse(&[
                "--steps",
                steps,
                "--no-plot",
                "--out",
                out.to_str().unwrap(),
            ]))
            .unwrap();
            let csv = std::fs::read_to_string(with_suffix(&out, "metric.csv")).unwrap();
            let row: Vec<String> = csv
                .lines()
                .nth(1)
                .unwrap()
                .split(',')
                .map(String::from)
                .collect();
            row
        };
        let (short, long) = (first_row("50"), first_row("2000"));
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!((short[0].as_str(), short[1].as_str()), ("0", "0"));
        assert_eq!(short, long);
    }
}
