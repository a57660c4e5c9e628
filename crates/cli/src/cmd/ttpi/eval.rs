//! `tt ttpi eval`: a policy from random starts.

use super::io::policy;
use crate::common::{num, outln};
use anyhow::Result;
use clap::Args;
use robotics::ttpi::{evaluate, EvalParams, Perturbation};
use serde_json::json;
use std::path::PathBuf;

/// Arguments of `tt ttpi eval`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct EvalArgs {
    /// The policy (.ttm written by `tt ttpi train`).
    #[arg(long)]
    pub policy: PathBuf,
    /// Refuse a policy trained for another system.
    #[arg(long)]
    pub system: Option<String>,
    /// Random starts (the system's protocol: uniform over the domain for pushing and
    /// hard-move, near the bottom for the pendulum and the cart-pole).
    #[arg(long, default_value_t = 100)]
    pub starts: usize,
    /// Steps per rollout [default: the system's, 2000 for pushing, 1000 otherwise].
    #[arg(long)]
    pub steps: Option<usize>,
    /// Seed of the starts.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Actuation noise: Gaussian, per step, standard deviation as a fraction of each
    /// continuous action axis's range (pusher noise for pushing).
    #[arg(long, default_value_t = 0.0)]
    pub action_noise: f64,
    /// An external push a quarter into each rollout: Gaussian, standard deviation as a
    /// fraction of each continuous state axis's range.
    #[arg(long, default_value_t = 0.0)]
    pub kick: f64,
    /// Print a JSON summary as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `tt ttpi eval`.
///
/// # Errors
/// Usage errors for bad arguments; failures for unreadable policies or simulator errors.
pub fn run(a: EvalArgs) -> Result<()> {
    let (p, sys) = policy(&a.policy, a.system.as_deref())?;
    let ep = EvalParams {
        starts: a.starts,
        steps: a.steps.unwrap_or(sys.eval_steps()),
        seed: a.seed,
        perturb: Perturbation {
            action_noise: a.action_noise,
            kick: a.kick,
        },
    };
    let rep = evaluate(&p, sys.as_ref(), &ep).map_err(|e| {
        crate::common::rob_err_as(
            e,
            &[
                ("starts", "--starts"),
                ("steps", "--steps"),
                ("action_noise", "--action-noise"),
                ("kick", "--kick"),
            ],
        )
    })?;
    outln!("{}", sys.description());
    outln!(
        "{} starts x {} steps: success {}, mean return {}, path efficiency {}, {} s per step",
        rep.starts,
        rep.steps,
        rep.success_rate
            .map_or("undefined".into(), |s| format!("{:.1}%", 100.0 * s)),
        num(rep.mean_return),
        rep.mean_path_efficiency.map_or("undefined".into(), num),
        num(rep.seconds_per_step)
    );
    if a.json {
        outln!(
            "{}",
            json!({
                "system": sys.name(),
                "starts": rep.starts,
                "steps": rep.steps,
                "success_rate": rep.success_rate,
                "mean_return": rep.mean_return,
                "mean_path_efficiency": rep.mean_path_efficiency,
                "seconds_per_step": rep.seconds_per_step,
                "action_noise": a.action_noise,
                "kick": a.kick,
            })
        );
    }
    Ok(())
}
