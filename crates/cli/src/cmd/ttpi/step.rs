//! `tt ttpi step`: one simulator step of a built-in system.

use super::io::{read_rows, system, write_rows};
use crate::common::error::rob_err;
use crate::common::{outln, usage};
use anyhow::Result;
use clap::Args;
use robotics::ttpi::step_checked;
use std::path::PathBuf;

/// Arguments of `tt ttpi step`.
#[derive(Args, Debug)]
pub struct StepArgs {
    /// The system: pendulum, cartpole, pushing, hard-move, catch-point, point-mass-velocity, point-mass-acceleration or pivoting.
    #[arg(long)]
    pub system: String,
    /// Actuators of hard-move [default: 8].
    #[arg(long)]
    pub actuators: Option<usize>,
    /// States, one per row (.npy or .csv).
    #[arg(long)]
    pub states: PathBuf,
    /// Actions, one per row, as many as states (.npy or .csv).
    #[arg(long)]
    pub actions: PathBuf,
    /// The next states (.npy, or .csv by extension).
    #[arg(long, short = 'o')]
    pub output: PathBuf,
    /// The rewards, one per row (.npy, or .csv by extension).
    #[arg(long)]
    pub rewards: Option<PathBuf>,
}

/// Runs `tt ttpi step`.
///
/// # Errors
/// Usage errors for rows of the wrong width, counts that differ or values outside the
/// domain; a failure for a non-finite result.
pub fn run(a: StepArgs) -> Result<()> {
    crate::common::check_table_path(&a.output, "--output")?;
    if let Some(r) = &a.rewards {
        crate::common::check_table_path(r, "--rewards")?;
    }
    let sys = system(&a.system, a.actuators)?;
    let (ds, da) = (sys.state_axes().len(), sys.action_axes().len());
    let s = read_rows(&a.states, ds, "--states", "state coordinates")?;
    let u = read_rows(&a.actions, da, "--actions", "action coordinates")?;
    if s.len() / ds != u.len() / da {
        return Err(usage(format!(
            "--states has {} rows but --actions has {}",
            s.len() / ds,
            u.len() / da
        )));
    }
    let (next, rewards) = step_checked(sys.as_ref(), &s, &u).map_err(|e| match e {
        robotics::Error::InvalidParam { name, reason } => usage(format!("--{name}: {reason}")),
        other => rob_err(other),
    })?;
    write_rows(&a.output, ds, &next)?;
    if let Some(r) = &a.rewards {
        write_rows(r, 1, &rewards)?;
    }
    outln!(
        "{}: {} steps of {} s; wrote {}{}",
        sys.name(),
        rewards.len(),
        sys.dt(),
        a.output.display(),
        a.rewards
            .as_ref()
            .map_or(String::new(), |r| format!(" and {}", r.display()))
    );
    Ok(())
}
