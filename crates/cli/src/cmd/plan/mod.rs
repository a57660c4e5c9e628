//! `tt plan`: motion planning with TTGO over motion primitives (thesis 4.5.2-4.5.3, B.3-B.4),
//! one module per nested subcommand: [`train`](mod@train) a model (reaching a box of targets
//! from a start, or fixed start and goal), [`query`](mod@query) it (the joint trajectory as
//! .npy or CSV, points x joints, and its costs), [`eval`](mod@eval) it against uniform
//! initialization. Tasks: `reach` (a box of targets from a start), `pick-place` (a pick
//! target, then a place target, then back to the start), `fixed` (start and goal). What
//! they share is here: the model loader, the local solver's parameters of `--refine-iters`
//! and the flags that name the library's parameters in errors; `--density`, `--free-axis`
//! and `--orientation` come from [`crate::cmd::ik`].

mod eval;
mod query;
mod train;

use crate::common::error::{rob_err, usage, Flags};
use anyhow::Result;
use clap::{Args, Subcommand};
use robotics::robot::plan::PlanModel;

/// `tt plan` and its subcommands.
#[derive(Args, Debug)]
pub struct PlanArgs {
    #[command(subcommand)]
    pub command: PlanCommand,
}

#[derive(Subcommand, Debug)]
pub enum PlanCommand {
    /// Build the TTGO model of a planning problem and save it (offline).
    Train(train::TrainArgs),
    /// Plans for a target (reach), a pick and a place target (pick-place) or the fixed ends:
    /// trajectories sorted by cost.
    Query(query::QueryArgs),
    /// TTGO samples against uniform initialization with the same re-scoring and solver
    /// (3-D robots: also the authors' scoring, cost <= 0.33 over the cases either solved).
    Eval(eval::EvalArgs),
}

const FLAGS: &Flags = &[
    ("max_rank", "--max-rank"),
    ("max_evals", "--max-evals"),
    ("basis", "--basis"),
    ("steps", "--steps"),
    ("grid", "--grid"),
    ("cases", "--cases"),
    ("samples", "--samples"),
    ("count", "--samples` or `--explore-samples"),
    ("alphas", "--alphas"),
    ("refine_best", "--refine-best"),
];

/// The local solver's parameters for `--refine-iters`.
fn refine_params(iters: usize) -> Result<tensortrain::ttgo::local::LocalParams> {
    if iters == 0 {
        return Err(usage("--refine-iters must be at least 1"));
    }
    let mut p = robotics::robot::plan::plan_local_params();
    p.max_iters = iters;
    p.max_evals = iters.saturating_mul(10);
    Ok(p)
}

/// Runs `tt plan`.
///
/// # Errors
/// The subcommand's.
pub fn run(a: PlanArgs) -> Result<()> {
    match a.command {
        PlanCommand::Train(a) => train::run(a),
        PlanCommand::Query(a) => query::run(a),
        PlanCommand::Eval(a) => eval::run(a),
    }
}

fn load(path: &std::path::Path) -> Result<PlanModel> {
    PlanModel::load(path).map_err(|e| match e {
        robotics::Error::Tt(t) => anyhow::Error::new(t)
            .context(format!("cannot load the plan model '{}'", path.display())),
        e => rob_err(e),
    })
}
