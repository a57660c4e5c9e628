//! Rollouts of a policy and the evaluation protocol (success rate, return, path
//! efficiency, time per control step).
//!
//! Path efficiency (ours, where the system has a position and a goal test): the
//! straight-line distance from the start position to the position where the goal test first
//! holds, divided by the length of the path travelled until then (1 for a straight path);
//! rollouts that never reach the goal do not count.

use super::policy::Policy;
use super::system::{check_finite, clamp_to, System};
use crate::error::{Error, Result};
use rand::SeedableRng;
use rayon::prelude::*;
use std::time::Instant;

/// Parameters of [`evaluate`].
#[derive(Clone, Debug)]
pub struct EvalParams {
    /// Random starts ([`System::sample_start`]).
    pub starts: usize,
    /// Steps per rollout.
    pub steps: usize,
    /// Seed of the starts.
    pub seed: u64,
}

/// What [`evaluate`] measures.
#[derive(Clone, Debug)]
pub struct EvalReport {
    /// Fraction of rollouts whose final state is a success (`None`: the system defines none).
    pub success_rate: Option<f64>,
    /// Mean over rollouts of the sum of rewards (undiscounted).
    pub mean_return: f64,
    /// Mean path efficiency over the rollouts that reached the goal (`None`: undefined for
    /// the system, or no rollout reached it).
    pub mean_path_efficiency: Option<f64>,
    /// Mean wall time of one policy query for one state on one thread, in seconds.
    pub seconds_per_step: f64,
    /// Rollouts run.
    pub starts: usize,
    /// Steps per rollout.
    pub steps: usize,
}

/// A rollout's states (`(steps + 1) x state_dim`), actions and rewards (`steps` rows).
#[derive(Clone, Debug)]
pub struct Trajectory {
    /// States, row-major, the start first.
    pub states: Vec<f64>,
    /// Actions, row-major.
    pub actions: Vec<f64>,
    /// Rewards.
    pub rewards: Vec<f64>,
    /// Seconds spent in the policy.
    pub policy_seconds: f64,
}

/// Roll the policy out from `start` for `steps` steps.
///
/// # Errors
/// [`Error::InvalidParam`] (`state`) for a start outside the policy's domain; a
/// non-finite step as an error naming the state and the action.
pub fn rollout(
    policy: &Policy,
    sys: &dyn System,
    start: &[f64],
    steps: usize,
) -> Result<Trajectory> {
    policy.try_act(start)?;
    let (ds, da) = (policy.state_dim(), policy.action_dim());
    let mut ws = policy.workspace(1);
    let mut states = Vec::with_capacity((steps + 1) * ds);
    states.extend_from_slice(start);
    let mut actions = vec![0.0; steps * da];
    let mut rewards = vec![0.0; steps];
    let mut next = vec![0.0; ds];
    let mut secs = 0.0;
    for t in 0..steps {
        let s = states[t * ds..(t + 1) * ds].to_vec();
        let a = &mut actions[t * da..(t + 1) * da];
        let t0 = Instant::now();
        policy.act_with(&s, &mut ws, a);
        secs += t0.elapsed().as_secs_f64();
        rewards[t] = sys.step_one(&s, a, &mut next);
        check_finite(sys, &s, a, &next, &rewards[t..t + 1])?;
        clamp_to(sys.state_axes(), &mut next);
        states.extend_from_slice(&next);
    }
    Ok(Trajectory {
        states,
        actions,
        rewards,
        policy_seconds: secs,
    })
}

/// Evaluate a policy from `params.starts` random starts, in parallel over starts (the same
/// numbers for any thread count, timings aside).
///
/// # Errors
/// [`Error::InvalidParam`] (`starts`, `steps`) for zero; rollout errors.
pub fn evaluate(policy: &Policy, sys: &dyn System, params: &EvalParams) -> Result<EvalReport> {
    if params.starts == 0 || params.steps == 0 {
        return Err(Error::param(
            if params.starts == 0 {
                "starts"
            } else {
                "steps"
            },
            "must be >= 1, got 0",
        ));
    }
    let ds = policy.state_dim();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(params.seed);
    let mut starts = vec![0.0; params.starts * ds];
    for s in starts.chunks_exact_mut(ds) {
        sys.sample_start(&mut rng, s);
    }
    struct One {
        success: Option<bool>,
        ret: f64,
        eff: Option<f64>,
        secs: f64,
    }
    let runs: Vec<One> = starts
        .par_chunks(ds)
        .map(|s| -> Result<One> {
            let tr = rollout(policy, sys, s, params.steps)?;
            let last = &tr.states[params.steps * ds..];
            Ok(One {
                success: sys.success(last),
                ret: tr.rewards.iter().sum(),
                eff: path_efficiency(sys, &tr.states, ds),
                secs: tr.policy_seconds,
            })
        })
        .collect::<Result<_>>()?;
    let n = runs.len() as f64;
    let success_rate = if runs.iter().all(|r| r.success.is_some()) {
        Some(runs.iter().filter(|r| r.success == Some(true)).count() as f64 / n)
    } else {
        None
    };
    let effs: Vec<f64> = runs.iter().filter_map(|r| r.eff).collect();
    Ok(EvalReport {
        success_rate,
        mean_return: runs.iter().map(|r| r.ret).sum::<f64>() / n,
        mean_path_efficiency: if effs.is_empty() {
            None
        } else {
            Some(effs.iter().sum::<f64>() / effs.len() as f64)
        },
        seconds_per_step: runs.iter().map(|r| r.secs).sum::<f64>() / (n * params.steps as f64),
        starts: params.starts,
        steps: params.steps,
    })
}

/// Path efficiency of one trajectory (see the module docs); `None` when the system has no
/// position or the goal is never reached.
pub fn path_efficiency(sys: &dyn System, states: &[f64], ds: usize) -> Option<f64> {
    let p0 = sys.position(&states[..ds])?;
    let mut len = 0.0;
    let mut prev = p0;
    for s in states.chunks_exact(ds) {
        let p = sys.position(s)?;
        len += (p[0] - prev[0]).hypot(p[1] - prev[1]);
        prev = p;
        if sys.reached(s) {
            let straight = (p[0] - p0[0]).hypot(p[1] - p0[1]);
            return Some(if len > 0.0 { straight / len } else { 1.0 });
        }
    }
    None
}
