//! `tt ttpi`: policy iteration with tensor trains (thesis chapter 5, Algorithm 7), one module
//! per nested subcommand: [`train`](mod@train) a policy (checkpointed, resumable),
//! [`eval`](mod@eval) it from random starts, [`act`](mod@act) on a batch of states,
//! [`step`](mod@step) a system's simulator, [`rollout`](mod@rollout) one trajectory with
//! plots. They share only [`io`](mod@io) (and [`crate::common`]).

mod act;
mod eval;
mod io;
mod rollout;
mod step;
mod train;

use anyhow::Result;
use clap::{Args, Subcommand};

/// `tt ttpi` and its subcommands.
#[derive(Args, Debug)]
pub struct TtpiArgs {
    #[command(subcommand)]
    pub command: TtpiCommand,
}

#[derive(Subcommand, Debug)]
pub enum TtpiCommand {
    /// Train a policy on a built-in system (pendulum, cartpole, pushing, hard-move, catch-point, point-mass-velocity, point-mass-acceleration, pivoting); checkpoints after
    /// each iteration, --resume continues.
    Train(train::TrainArgs),
    /// Success rate, return, path efficiency and time per step of a policy from random starts.
    Eval(eval::EvalArgs),
    /// The policy's actions for a batch of states (.npy or .csv rows).
    Act(act::ActArgs),
    /// One simulator step of a built-in system for a batch of states and actions.
    Step(step::StepArgs),
    /// One rollout of a policy: trajectory CSV and .npy files and plots (SVG + PNG).
    Rollout(rollout::RolloutArgs),
}

/// Runs `tt ttpi`.
///
/// # Errors
/// The subcommand's.
pub fn run(a: TtpiArgs) -> Result<()> {
    match a.command {
        TtpiCommand::Train(x) => train::run(x),
        TtpiCommand::Eval(x) => eval::run(x),
        TtpiCommand::Act(x) => act::run(x),
        TtpiCommand::Step(x) => step::run(x),
        TtpiCommand::Rollout(x) => rollout::run(x),
    }
}
