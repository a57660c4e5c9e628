//! `tt ik`: inverse kinematics with TTGO (thesis 4.5.1), one module per nested subcommand:
//! [`train`](mod@train) a model over a task box (offline), [`query`](mod@query) it for a
//! target (online), [`eval`](mod@eval) it on random reachable targets against uniform
//! initialization (Table 4.1's protocol). What they share is here: the model loader and the
//! flags that name the library's parameters in errors; what they share with `tt plan` is in
//! [`crate::common::robot_task`].

mod eval;
mod query;
mod train;

use crate::common::error::{rob_err, Flags};
use anyhow::Result;
use clap::{Args, Subcommand};
use robotics::robot::pipeline::IkModel;

/// `tt ik` and its subcommands.
#[derive(Args, Debug)]
pub struct IkArgs {
    #[command(subcommand)]
    pub command: IkCommand,
}

#[derive(Subcommand, Debug)]
pub enum IkCommand {
    /// Build the TTGO model of an IK problem over a box of targets and save it (offline).
    Train(train::TrainArgs),
    /// Solutions for one target from a trained model: candidates from the model, re-scored
    /// and refined on the true cost, distinct, sorted by cost (online).
    Query(query::QueryArgs),
    /// Table 4.1's protocol: random reachable targets, TTGO samples for each alpha against
    /// uniform initialization with the same re-scoring and solver (3-D robots: also the
    /// authors' scoring, cost <= 0.33 over the targets either method solved).
    Eval(eval::EvalArgs),
}

const FLAGS: &Flags = &[
    ("max_rank", "--max-rank"),
    ("max_evals", "--max-evals"),
    ("tolerance", "--tol"),
    ("fine_nodes", "--fine-grid"),
    ("grid", "--grid"),
    ("cases", "--cases"),
    ("samples", "--samples"),
    ("count", "--samples` or `--explore-samples"),
    ("alphas", "--alphas"),
    ("refine_best", "--refine-best"),
    ("threshold", "--threshold"),
    ("weights", "--weights"),
    ("betas", "--betas"),
    ("margin", "--margin"),
];

/// Runs `tt ik`.
///
/// # Errors
/// The subcommand's.
pub fn run(a: IkArgs) -> Result<()> {
    match a.command {
        IkCommand::Train(a) => train::run(a),
        IkCommand::Query(a) => query::run(a),
        IkCommand::Eval(a) => eval::run(a),
    }
}

fn load(path: &std::path::Path) -> Result<IkModel> {
    IkModel::load(path).map_err(|e| match e {
        robotics::Error::Tt(t) => {
            anyhow::Error::new(t).context(format!("cannot load the IK model '{}'", path.display()))
        }
        e => rob_err(e),
    })
}
