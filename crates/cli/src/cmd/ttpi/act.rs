//! `tt ttpi act`: the policy's actions for a batch of states.

use super::io::{policy, read_rows, write_rows};
use crate::common::error::rob_err;
use crate::common::{outln, usage};
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `tt ttpi act`.
#[derive(Args, Debug)]
pub struct ActArgs {
    /// The policy (.ttm written by `tt ttpi train`).
    #[arg(long)]
    pub policy: PathBuf,
    /// Refuse a policy trained for another system.
    #[arg(long)]
    pub system: Option<String>,
    /// States, one per row in the system's state order (.npy or .csv; discrete values as
    /// floats).
    #[arg(long)]
    pub states: PathBuf,
    /// The actions, one row per state (.npy, or .csv by extension).
    #[arg(long, short = 'o')]
    pub output: PathBuf,
    /// Refine continuous actions between grid nodes (coordinate ascent on the advantage's
    /// cubic interpolant; never worse than the grid action by the model). Off: grid actions,
    /// as in training.
    #[arg(long)]
    pub refine_actions: bool,
}

/// Runs `tt ttpi act`.
///
/// # Errors
/// Usage errors for states of the wrong width or outside the domain.
pub fn run(a: ActArgs) -> Result<()> {
    crate::common::check_table_path(&a.output, "--output")?;
    let (mut p, sys) = policy(&a.policy, a.system.as_deref())?;
    p.set_refine(a.refine_actions);
    let ds = p.state_dim();
    let states = read_rows(&a.states, ds, "--states", "state coordinates")?;
    let (actions, _) = p.try_act_batch(&states).map_err(|e| match e {
        robotics::Error::InvalidParam { reason, .. } => usage(format!(
            "--states '{}': {reason} (system '{}': {})",
            a.states.display(),
            sys.name(),
            sys.state_names().join(", ")
        )),
        other => rob_err(other),
    })?;
    write_rows(&a.output, p.action_dim(), &actions)?;
    outln!(
        "wrote {} actions ({}) to {}",
        states.len() / ds,
        sys.action_names().join(", "),
        a.output.display()
    );
    Ok(())
}
