//! `tt ik query`: solutions for one target from a trained model, re-scored and refined on
//! the true cost (online), with optional plots and a 3-D viewer.

use super::{load, FLAGS};
use crate::common::domain::parse_list;
use crate::common::error::{rob_err_as, usage};
use crate::common::output::{duration, num, outln};
use crate::common::robot::draw;
use crate::common::robot_task::DensityArg;
use anyhow::Result;
use clap::Args;
use serde_json::json;
use std::path::PathBuf;
use tensortrain::ttgo::pipeline::{QueryParams, SearchMethod};

/// Candidate generation and refinement of a query.
#[derive(Args, Debug, Clone)]
pub struct SearchArgs {
    /// Sample priority in [0, 1) of prioritized sampling (with --samples).
    #[arg(long)]
    pub alpha: Option<f64>,
    /// Number of prioritized samples (default: top-k search).
    #[arg(long)]
    pub samples: Option<usize>,
    /// Deterministic top-k search with this many candidates (the default, 100).
    #[arg(long, conflicts_with_all = ["alpha", "samples"])]
    pub top_k: Option<usize>,
    /// Do not refine the candidates with the local solver.
    #[arg(long)]
    pub no_refine: bool,
    /// Refine at most this many of the re-scored candidates, the best that lie apart
    /// (at most this many solutions come back). More finds more of a position's solution
    /// branches: on the UR10, 16 found 57% of them, 64 found 82% (docs/ROBOTICS.md).
    #[arg(long, default_value_t = tensortrain::ttgo::pipeline::DEFAULT_KEEP)]
    pub keep: usize,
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
}

impl SearchArgs {
    fn params(&self) -> Result<QueryParams> {
        if self.keep == 0 {
            return Err(usage("--keep must be at least 1"));
        }
        let mut q = QueryParams::default()
            .refine(!self.no_refine)
            .seed(self.seed)
            .density(self.density.kind())
            .explore_samples(self.explore_samples);
        q.keep = self.keep;
        if self.samples.is_some() || self.alpha.is_some() {
            let alpha = self.alpha.unwrap_or(0.9);
            if !(0.0..1.0).contains(&alpha) {
                return Err(usage(format!("--alpha must be in [0, 1), got {alpha}")));
            }
            let samples = self.samples.unwrap_or(100);
            if samples == 0 {
                return Err(usage("--samples must be at least 1"));
            }
            q = q.search(SearchMethod::Sample {
                alpha,
                samples,
                seed: self.seed,
            });
        } else if let Some(k) = self.top_k {
            if k == 0 {
                return Err(usage("--top-k must be at least 1"));
            }
            q = q.search(SearchMethod::TopK {
                k,
                beam: k.max(100),
            });
        }
        Ok(q)
    }
}

/// Arguments of `tt ik query`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct QueryArgs {
    /// A model from `tt ik train`.
    #[arg(long)]
    pub model: PathBuf,
    /// The target x,y,z (planar arms x,y), in metres.
    #[arg(long, allow_hyphen_values = true)]
    pub target: String,
    #[command(flatten)]
    pub search: SearchArgs,
    /// Answer a target outside the task box from the nearest point of the box (marked as
    /// extrapolated) instead of failing.
    #[arg(long)]
    pub extrapolate: bool,
    /// Draw the solutions with the scene (PATH.svg and PATH.png).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Write an interactive 3-D viewer of the solutions with the scene (PATH.html: one
    /// self-contained file, no network; drag to rotate, wheel to zoom).
    #[arg(long)]
    pub html: Option<PathBuf>,
    /// Print one JSON object as the last stdout line.
    #[arg(long)]
    pub json: bool,
}

/// Runs `tt ik query`.
///
/// # Errors
/// Usage errors for invalid arguments; the model's and the query's errors.
pub fn run(a: QueryArgs) -> Result<()> {
    for (p, flag) in [(&a.plot, "--plot"), (&a.html, "--html")] {
        if let Some(p) = p {
            crate::common::check_output_path(p, flag)?;
        }
    }
    let m = load(&a.model)?;
    let target: Vec<f64> = parse_list(&a.target, "--target")?;
    let params = a.search.params()?;
    let r = m
        .query(&target, &params, a.extrapolate)
        .map_err(|e| rob_err_as(e, FLAGS))?;
    let rep = &r.report;
    let query_seconds = rep.condition_seconds + rep.search_seconds + rep.rescore_seconds;
    if let Some(p) = &a.html {
        let poses: Vec<(String, Option<f64>, Vec<f64>)> = r
            .solutions
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let label = if i == 0 {
                    "best".to_string()
                } else {
                    format!("#{}", i + 1)
                };
                (label, Some(s.parts.cost), s.q.clone())
            })
            .collect();
        let title = format!(
            "IK {} (tip {}), target {}",
            m.problem.robot.name,
            m.problem.robot.tip,
            target
                .iter()
                .map(|v| num(*v))
                .collect::<Vec<_>>()
                .join(", ")
        );
        let d = crate::plot::viewer::data(&m.problem, &title, &target, &poses, &[]);
        let written = crate::plot::viewer::write(p, &d)?;
        if !a.json {
            outln!("wrote {}", written.display());
        }
    }
    if let Some(p) = &a.plot {
        let qs: Vec<Vec<f64>> = r.solutions.iter().take(8).map(|s| s.q.clone()).collect();
        let written = draw(&m.problem, &target, &qs, &[], None, p)?;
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
        let sols: Vec<_> = r
            .solutions
            .iter()
            .map(|s| {
                json!({"q": s.q, "cost": s.parts.cost, "position_error": s.parts.position_error,
                       "orientation_error": s.parts.orientation_error,
                       "clearance": if s.parts.clearance.is_finite() { json!(s.parts.clearance) } else { json!(null) },
                       "initial_q": s.initial_q, "initial_cost": s.initial_cost})
            })
            .collect();
        outln!(
            "{}",
            json!({"solutions": sols, "query_seconds": query_seconds,
                   "refine_seconds": rep.refine_seconds, "candidates": rep.candidates,
                   "extrapolated": r.extrapolated, "target": target})
        );
        return Ok(());
    }
    if r.extrapolated {
        outln!("warning: the target is outside the task box; the candidates come from the nearest point of the box (extrapolated)");
    }
    outln!(
        "{} solutions for target {:?} from {} candidates: query {} (condition + search + re-score), refine {}",
        r.solutions.len(),
        target,
        rep.candidates,
        duration(query_seconds),
        duration(rep.refine_seconds)
    );
    for (i, s) in r.solutions.iter().enumerate() {
        outln!(
            "  {:>2}. cost {}  position error {} m  orientation error {} rad  clearance {}  q = [{}]",
            i + 1,
            num(s.parts.cost),
            num(s.parts.position_error),
            num(s.parts.orientation_error),
            if s.parts.clearance.is_finite() {
                format!("{} m", num(s.parts.clearance))
            } else {
                "-".into()
            },
            s.q.iter().map(|v| num(*v)).collect::<Vec<_>>().join(", ")
        );
    }
    Ok(())
}
