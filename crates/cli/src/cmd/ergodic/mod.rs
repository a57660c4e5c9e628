//! `tt ergodic`: ergodic exploration with TT (thesis chapter 3), one module per nested
//! subcommand: [`run`](mod@run) a scenario and write the trajectory, the metric and plots;
//! [`bench`](mod@bench) the control step and pre-processing (Table 3.1);
//! [`compare`](mod@compare) exploration strategies (Table 3.2, Figure 3.6). They share only
//! [`params`](mod@params) (and [`crate::common`]).

mod bench;
mod compare;
mod params;
mod run;

use anyhow::Result;
use clap::{Args, Subcommand};

/// `tt ergodic` and its subcommands.
#[derive(Args, Debug)]
pub struct ErgodicArgs {
    #[command(subcommand)]
    pub command: ErgodicCommand,
}

#[derive(Subcommand, Debug)]
pub enum ErgodicCommand {
    /// Run the TT ergodic controller on a built-in Gaussian mixture or a density model; write
    /// the trajectory and the ergodic metric (CSV) and plots (SVG + PNG).
    Run(run::RunArgs),
    /// Time the control step and the pre-processing with and without TT (thesis Table 3.1).
    Bench(bench::BenchArgs),
    /// Compare ergodic, sampling-based and spiral exploration on random GMM targets (thesis
    /// Table 3.2 and Figure 3.6).
    Compare(compare::CompareArgs),
}

/// Runs `tt ergodic`.
///
/// # Errors
/// The subcommand's.
pub fn run(a: ErgodicArgs) -> Result<()> {
    match a.command {
        ErgodicCommand::Run(r) => run::run(r),
        ErgodicCommand::Bench(b) => bench::run(b),
        ErgodicCommand::Compare(c) => compare::run(c),
    }
}
