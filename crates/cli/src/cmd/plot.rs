//! `tt plot`: TTGO samples over the cost contours of a 2-D slice, one panel per sample
//! priority (PNG + SVG).

use crate::common::problem::{model_grid_flag, parse_task, setup, ProblemArgs};
use crate::common::{
    lib_err, lib_err_as, num, outln, parse_list, parse_nonempty_list, usage, Flags,
};
use crate::plot::{self, Color, Figure, Marker, MarkerStyle, Shading};
use anyhow::Result;
use clap::Args;
use serde_json::json;
use std::path::PathBuf;
use tensortrain::func::BatchFn;
use tensortrain::memory;
use tensortrain::sample::{DensityKind, SampleParams};
use tensortrain::ttgo::pipeline::{QueryParams, SearchMethod};
use tensortrain::Interp;

/// The samples' colour: warm, to stand out on the blue low-cost regions where they gather.
const SAMPLES: Color = Color(240, 100, 10);

/// The best solution's colour (a star with a black outline).
const BEST: Color = Color(255, 215, 0);

/// Arguments of `tt plot`.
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
    /// Contour resolution per axis (2..=1000; all panels together must stay below a million
    /// contour cells and sample dots, what the PNG renderer accepts).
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

/// The library's names of the sampling parameters and the flags that set them.
const FLAGS: &Flags = &[("count", "--samples"), ("alpha", "--alphas")];

/// Most shapes the PNG renderer accepts in one SVG (usvg refuses more than a million
/// elements).
const MAX_SHAPES: usize = 1_000_000;

/// Shapes of the axes, ticks, labels and legend of one panel, about.
const PANEL_SHAPES: usize = 100;

/// Checks `--resolution` and that the figure stays within [`MAX_SHAPES`]: per panel (one per
/// alpha) a cell per contour pixel and a dot per sample.
fn check_figure(a: &PlotArgs, panels: usize) -> Result<()> {
    if !(2..=1000).contains(&a.resolution) {
        return Err(usage("--resolution must be in 2..=1000"));
    }
    let per_panel = (a.resolution * a.resolution)
        .saturating_add(a.samples)
        .saturating_add(PANEL_SHAPES);
    let shapes = per_panel.saturating_mul(panels);
    if shapes > MAX_SHAPES {
        return Err(usage(format!(
            "{panels} panel{} (--alphas) of {}^2 contour cells (--resolution) and {} samples \
             (--samples) are {shapes} shapes, more than the {MAX_SHAPES} the PNG renderer \
             accepts: lower --resolution, --samples or the number of --alphas",
            if panels == 1 { "" } else { "s" },
            a.resolution,
            a.samples
        )));
    }
    Ok(())
}

/// Runs `tt plot`.
///
/// # Errors
/// Usage errors for bad arguments; the build's, the sampling's and the files' errors.
pub fn run(a: PlotArgs) -> Result<()> {
    crate::common::check_output_path(&a.output, "--output")?;
    let task = parse_task(&a.task, a.problem.task_dims)?;
    let alphas: Vec<f64> = parse_nonempty_list(&a.alphas, "--alphas")?;
    for &alpha in &alphas {
        SampleParams::default()
            .alpha(alpha)
            .validate()
            .map_err(|e| lib_err_as(e, FLAGS))?;
    }
    if a.samples == 0 {
        return Err(usage("--samples must be at least 1"));
    }
    // Per sample: its multi-index and point, the two coordinates drawn, and their marks in
    // the SVG and PNG (about 10 words).
    memory::check(
        "--samples",
        memory::bytes(&[
            a.samples,
            a.problem.domain.dim.saturating_mul(2).saturating_add(10),
            8,
        ]),
    )
    .map_err(lib_err)?;
    check_figure(&a, alphas.len())?;
    let axes: Vec<f64> = parse_list(&a.axes, "--axes")?;
    let prob = setup(&a.problem, a.json)?;
    let flags = [FLAGS, &[("grid", model_grid_flag(&a.problem))]].concat();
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
    // The slice through the best solution for the other decision axes.
    let best = prob
        .model
        .query(
            &task,
            &prob.cost,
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
    let cond = prob
        .model
        .condition(&task, Interp::Linear)
        .map_err(lib_err)?;
    let cdom = cond.domain().clone();
    let dist = cond.distribution(DensityKind::Squared).map_err(lib_err)?;
    let mut figs = Vec::new();
    let mut counts = Vec::new();
    for &alpha in &alphas {
        let params = SampleParams::default()
            .alpha(alpha)
            .seed(a.seed)
            .spread(true);
        let s = dist
            .sample_points(&cdom, a.samples, &params)
            .map_err(|e| lib_err_as(e, &flags))?;
        let xs: Vec<f64> = s.chunks(m).map(|r| r[ax]).collect();
        let ys: Vec<f64> = s
            .chunks(m)
            .map(|r| if m > 1 { r[ay] } else { 0.0 })
            .collect();
        let alpha_text = format!("alpha = {}", num(alpha));
        let title = if task.is_empty() {
            format!("{}: {alpha_text}", prob.label)
        } else {
            let t: Vec<String> = task.iter().map(|&v| num(v)).collect();
            format!("{}: task ({}), {alpha_text}", prob.label, t.join(", "))
        };
        let mut f = Figure::new(&title, &format!("x{}", k + ax), &format!("x{}", k + ay))
            .size(600.0, 470.0)
            .x_range(xlo, xhi)
            .y_range(ylo, yhi);
        // One convention in every plot: dark where the density is high (low cost, as in
        // thesis figures B.1-B.5, or a high value of a density).
        if prob.is_density {
            let dens: Vec<f64> = vals.iter().map(|v| -v).collect();
            f.heatmap(
                &dens,
                res,
                res,
                (xlo, xhi),
                (ylo, yhi),
                Shading::density("density (dark: high)"),
            );
        } else {
            f.heatmap(
                &vals,
                res,
                res,
                (xlo, xhi),
                (ylo, yhi),
                Shading::cost("cost, log scale (dark: low)"),
            );
        }
        f.scatter(&xs, &ys, SAMPLES, 1.7, &format!("{} samples", s.len() / m));
        f.markers(
            &[x_best[ax]],
            &[if m > 1 { x_best[ay] } else { 0.0 }],
            MarkerStyle::highlight(Marker::Star, BEST),
            "best solution",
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
