//! `tt plan query`: plans from a trained model for a target (reach), a pick and a place
//! target (pick-place) or the fixed ends, sorted by cost; the best trajectory as .npy or
//! CSV, with optional plots and a 3-D viewer.

use super::{load, refine_params, FLAGS};
use crate::common::domain::parse_list;
use crate::common::error::{rob_err_as, usage};
use crate::common::output::{duration, num, outln, write_table};
use crate::common::robot::draw;
use crate::common::robot_task::DensityArg;
use anyhow::Result;
use clap::Args;
use serde_json::json;
use std::path::PathBuf;
use tensortrain::ttgo::pipeline::{QueryParams, SearchMethod};

/// Arguments of `tt plan query`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct QueryArgs {
    /// A model from `tt plan train`.
    #[arg(long)]
    pub model: PathBuf,
    /// The target (reaching models: x,y,z, or x,y for planar arms); pick-and-place models:
    /// the pick target then the place target, x1,y1,z1,x2,y2,z2 (planar: x1,y1,x2,y2).
    #[arg(long, allow_hyphen_values = true)]
    pub target: Option<String>,
    /// Sample priority of prioritized sampling (with --samples; default: top-k search).
    #[arg(long)]
    pub alpha: Option<f64>,
    /// Number of prioritized samples.
    #[arg(long)]
    pub samples: Option<usize>,
    /// Seed of the samples.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The distribution prioritized samples are drawn from (with --samples).
    #[arg(long, value_enum, default_value_t = DensityArg::Squared)]
    pub density: DensityArg,
    /// Samples of the model at alpha 0 (from the --density distribution) added to the
    /// candidates: they reach every mode with mass; 0 for the fastest query.
    #[arg(long, default_value_t = tensortrain::ttgo::pipeline::DEFAULT_EXPLORE_SAMPLES)]
    pub explore_samples: usize,
    /// Refine at most this many of the re-scored candidates, the best that lie apart (at
    /// most this many plans come back); fewer: a faster query.
    #[arg(long, default_value_t = tensortrain::ttgo::pipeline::DEFAULT_KEEP)]
    pub keep: usize,
    /// Iteration cap of each plan's refinement (the local solver; ten evaluations per
    /// iteration at most). Larger: slower queries, lower costs on long plans.
    #[arg(long, default_value_t = robotics::robot::plan::PLAN_REFINE_ITERS)]
    pub refine_iters: usize,
    /// Write the best trajectory here: .csv, or .npy (points x joints).
    #[arg(long)]
    pub output: Option<PathBuf>,
    /// Draw the best motion (poses along it, the start, the end) with the scene (PATH.svg
    /// and PATH.png).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Write an interactive 3-D viewer of the best motion with the scene (PATH.html: one
    /// self-contained file, no network; play or scrub the motion, drag to rotate).
    #[arg(long)]
    pub html: Option<PathBuf>,
    /// Print one JSON object as the last stdout line.
    #[arg(long)]
    pub json: bool,
}

/// Runs `tt plan query`.
///
/// # Errors
/// Usage errors for invalid arguments; the model's, the query's and the output files' errors.
pub fn run(a: QueryArgs) -> Result<()> {
    if let Some(out) = &a.output {
        crate::common::check_table_path(out, "--output")?;
    }
    for (p, flag) in [(&a.plot, "--plot"), (&a.html, "--html")] {
        if let Some(p) = p {
            crate::common::check_output_path(p, flag)?;
        }
    }
    let m = load(&a.model)?;
    let target: Vec<f64> = match &a.target {
        Some(t) => parse_list(t, "--target")?,
        None => vec![],
    };
    if a.keep == 0 {
        return Err(usage("--keep must be at least 1"));
    }
    if a.samples == Some(0) {
        return Err(usage("--samples must be at least 1"));
    }
    let mut qp = QueryParams::default()
        .seed(a.seed)
        .density(a.density.kind())
        .explore_samples(a.explore_samples)
        .local(refine_params(a.refine_iters)?);
    qp.keep = a.keep;
    if a.samples.is_some() || a.alpha.is_some() {
        let alpha = a.alpha.unwrap_or(0.9);
        if !(0.0..1.0).contains(&alpha) {
            return Err(usage(format!("--alpha must be in [0, 1), got {alpha}")));
        }
        qp = qp.search(SearchMethod::Sample {
            alpha,
            samples: a.samples.unwrap_or(100),
            seed: a.seed,
        });
    }
    let (plans, rep) = m.query(&target, &qp).map_err(|e| rob_err_as(e, FLAGS))?;
    let n = m.problem.ik.robot.dof();
    if let (Some(path), Some(best)) = (&a.output, plans.first()) {
        let rows = best.trajectory.len() / n;
        write_table(
            path,
            n,
            &best.trajectory,
            |v| format!("{v:e}"),
            || tensortrain::io::npy::write_npy_f64(path, &[rows, n], &best.trajectory),
        )?;
    }
    if let (Some(path), Some(best)) = (&a.html, plans.first()) {
        let poses: Vec<Vec<f64>> = best.trajectory.chunks(n).map(<[f64]>::to_vec).collect();
        let mut ends: Vec<(String, Option<f64>, Vec<f64>)> = best.x[..m.problem.task.targets() * n]
            .chunks(n)
            .zip(["pick", "place"].iter().chain(std::iter::repeat(&"end")))
            .map(|(q, name)| (name.to_string(), None, q.to_vec()))
            .collect();
        match ends.len() {
            0 => ends.push(("end".into(), None, poses[poses.len() - 1].clone())),
            1 => ends[0].0 = "end".into(),
            _ => {}
        }
        ends.push(("start".into(), None, poses[0].clone()));
        let title = format!(
            "{} plan, {} (cost {})",
            m.problem.ik.robot.name,
            m.problem.task.name(),
            num(best.parts.cost)
        );
        let d = crate::plot::viewer::data(&m.problem.ik, &title, &target, &ends, &poses);
        let written = crate::plot::viewer::write(path, &d)?;
        if !a.json {
            outln!("wrote {}", written.display());
        }
    }
    if let (Some(path), Some(best)) = (&a.plot, plans.first()) {
        let poses: Vec<Vec<f64>> = best.trajectory.chunks(n).map(<[f64]>::to_vec).collect();
        // The decided configurations, then the start.
        let mut ends: Vec<Vec<f64>> = best.x[..m.problem.task.targets() * n]
            .chunks(n)
            .map(<[f64]>::to_vec)
            .collect();
        if ends.is_empty() {
            ends.push(poses[poses.len() - 1].clone());
        }
        ends.push(poses[0].clone());
        let names: &[&str] = match ends.len() {
            3 => &["pick", "place", "start"],
            _ => &["end", "start"],
        };
        let ghosts: Vec<Vec<f64>> = poses.iter().step_by(3).cloned().collect();
        let written = draw(
            &m.problem.ik,
            &target,
            &ends,
            &ghosts,
            Some(("planned motion (grey: poses along it)", names)),
            path,
        )?;
        if !a.json {
            outln!(
                "wrote {}",
                written
                    .iter()
                    .map(|w| w.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }
    if a.json {
        let ps: Vec<_> = plans
            .iter()
            .map(|p| {
                let configs: Vec<&[f64]> =
                    p.x[..m.problem.task.targets() * n].chunks(n).collect();
                json!({"cost": p.parts.cost, "position_error": p.parts.position_error,
                       "configurations": configs,
                       "obstacle": p.parts.obstacle, "control": p.parts.control,
                       "clearance": if p.clearance.is_finite() { json!(p.clearance) } else { json!(null) },
                       "points": p.trajectory.len() / n})
            })
            .collect();
        outln!(
            "{}",
            json!({"plans": ps, "query_seconds": rep.condition_seconds + rep.search_seconds + rep.rescore_seconds,
                   "refine_seconds": rep.refine_seconds, "output": a.output})
        );
        return Ok(());
    }
    outln!(
        "{} plans from {} candidates (refine {}):",
        plans.len(),
        rep.candidates,
        duration(rep.refine_seconds)
    );
    for (i, p) in plans.iter().take(10).enumerate() {
        outln!(
            "  {:>2}. cost {}  position error {} m  obstacle {}  control {}  clearance {}",
            i + 1,
            num(p.parts.cost),
            num(p.parts.position_error),
            num(p.parts.obstacle),
            num(p.parts.control),
            if p.clearance.is_finite() {
                format!("{} m", num(p.clearance))
            } else {
                "-".into()
            }
        );
    }
    if let Some(p) = &a.output {
        outln!("wrote the best trajectory to {}", p.display());
    }
    Ok(())
}
