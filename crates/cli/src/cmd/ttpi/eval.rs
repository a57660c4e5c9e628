//! `tt ttpi eval`: a policy from random starts.

use super::io::policy;
use crate::common::progress;
use crate::common::{num, outln};
use anyhow::Result;
use clap::Args;
use robotics::ttpi::{evaluate_with_progress, EvalParams, Perturbation};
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
    /// Pushing only: evaluate on a slider with an added point mass, this fraction of the
    /// slider's own, at --mass-offset (the policy was trained on the nominal slider). In the
    /// quasi-static model only where the mass sits matters: it moves the centre of pressure.
    #[arg(long, default_value_t = 0.0)]
    pub added_mass: f64,
    /// Where the added mass sits, X,Y in metres in the slider frame (inside the slider,
    /// |X|, |Y| <= 0.06) [default: 0.04,0.04]; only with --added-mass.
    #[arg(long, allow_hyphen_values = true)]
    pub mass_offset: Option<String>,
    /// Print a JSON summary as the last line of stdout.
    #[arg(long)]
    pub json: bool,
    /// Refine continuous actions between grid nodes (coordinate ascent on the advantage's
    /// cubic interpolant; never worse than the grid action by the model). Off: grid actions,
    /// as in training.
    #[arg(long)]
    pub refine_actions: bool,
}

/// Where the added mass sits without `--mass-offset`.
const DEFAULT_MASS_OFFSET: &str = "0.04,0.04";

/// Runs `tt ttpi eval`.
///
/// # Errors
/// Usage errors for bad arguments; failures for unreadable policies or simulator errors.
pub fn run(a: EvalArgs) -> Result<()> {
    let (mut p, mut sys) = policy(&a.policy, a.system.as_deref())?;
    p.set_refine(a.refine_actions);
    if a.mass_offset.is_some() && a.added_mass == 0.0 {
        // It was ignored: the nominal slider has no added mass to place.
        return Err(crate::common::usage(
            "--mass-offset places the mass of --added-mass: give --added-mass too",
        ));
    }
    let offset: Vec<f64> = crate::common::parse_list(
        a.mass_offset.as_deref().unwrap_or(DEFAULT_MASS_OFFSET),
        "--mass-offset",
    )?;
    if offset.len() != 2 {
        return Err(crate::common::usage(format!(
            "--mass-offset takes X,Y (two numbers), got {} of them",
            offset.len()
        )));
    }
    if a.added_mass != 0.0 {
        if sys.name() != "pushing" {
            return Err(crate::common::usage(format!(
                "--added-mass is for pushing policies; this policy is for {}",
                sys.name()
            )));
        }
        sys = Box::new(
            robotics::ttpi::Pushing::with_added_mass(a.added_mass, [offset[0], offset[1]])
                .map_err(|e| {
                    crate::common::rob_err_as(
                        e,
                        &[
                            ("added_mass", "--added-mass"),
                            ("mass_offset", "--mass-offset"),
                        ],
                    )
                })?,
        );
    }
    let ep = EvalParams {
        starts: a.starts,
        steps: a.steps.unwrap_or(sys.eval_steps()),
        seed: a.seed,
        perturb: Perturbation {
            action_noise: a.action_noise,
            kick: a.kick,
        },
        stop: None,
    };
    let bar = progress::bar(
        ep.starts,
        "{spinner} rollout {pos}/{len} [{elapsed}, eta {eta}]",
    );
    let tick = |done: usize| bar.set_position(done as u64);
    let rep = evaluate_with_progress(&p, sys.as_ref(), &ep, &tick);
    bar.finish_and_clear();
    let rep = rep.map_err(|e| {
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
    if a.added_mass != 0.0 {
        let (cop, c) =
            robotics::ttpi::Pushing::with_added_mass(a.added_mass, [offset[0], offset[1]])
                .map(|p| p.support())
                .unwrap_or(([0.0, 0.0], 0.0));
        outln!(
            "added mass {} of the slider's at ({}, {}) m: centre of pressure ({}, {}) m, limit-surface c {} m (nominal {})",
            num(a.added_mass),
            num(offset[0]),
            num(offset[1]),
            num(cop[0]),
            num(cop[1]),
            num(c),
            num(robotics::ttpi::Pushing::new().support().1)
        );
    }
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
                "refine_actions": a.refine_actions,
                "added_mass": a.added_mass,
                "mass_offset": if a.added_mass != 0.0 { json!(offset) } else { json!(null) },
            })
        );
    }
    Ok(())
}
