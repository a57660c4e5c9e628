//! Rollouts of a policy and the evaluation protocol (success rate, return, path
//! efficiency, time per control step).
//!
//! Path efficiency (ours, where the system has a position and a goal test): the
//! straight-line distance from the start position to the position where the goal test first
//! holds, divided by the length of the path travelled until then (1 for a straight path);
//! rollouts that never reach the goal do not count.
//!
//! # Stopping
//! Evaluations and rollouts can run long (many starts, or a rollout of millions of steps).
//! A stop flag ([`EvalParams::stop`], [`rollout_stoppable`]), set from any thread (a
//! Ctrl-C handler, a deadline), ends them at the next step of each rollout with
//! [`Error::Interrupted`]; until it is set the results are the same as without one.

use super::policy::Policy;
use super::system::{check_finite, clamp_to, System};
use crate::error::{Error, Result};
use rand::SeedableRng;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

/// Parameters of [`evaluate`].
#[derive(Clone, Debug, Default)]
pub struct EvalParams<'a> {
    /// Random starts ([`System::sample_start`]).
    pub starts: usize,
    /// Steps per rollout.
    pub steps: usize,
    /// Seed of the starts (and of the perturbations).
    pub seed: u64,
    /// Disturbances applied during the rollouts (none by default).
    pub perturb: Perturbation,
    /// A stop flag: once set (from any thread), every rollout stops at its next step and the
    /// evaluation returns [`Error::Interrupted`] (`None`, the default: it runs to the end).
    pub stop: Option<&'a AtomicBool>,
}

/// Disturbances of a rollout, to test a policy's robustness (thesis 5.4.1 tested pushing
/// with added mass and external pushes on the robot; these are their simulated stand-ins).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Perturbation {
    /// Actuation noise: each step, Gaussian noise with this standard deviation, as a fraction
    /// of each continuous action axis's range, is added to the policy's action (then clamped
    /// to the axis); for pushing, pusher noise.
    pub action_noise: f64,
    /// An external push: once, a quarter into the rollout, Gaussian noise with this standard
    /// deviation, as a fraction of each continuous state axis's range, is added to the state
    /// (then clamped).
    pub kick: f64,
}

impl Perturbation {
    /// Whether it disturbs anything.
    pub fn is_none(&self) -> bool {
        self.action_noise == 0.0 && self.kick == 0.0
    }

    fn validate(&self) -> Result<()> {
        for (name, v) in [("action_noise", self.action_noise), ("kick", self.kick)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::param(
                    name,
                    format!("must be finite and >= 0, got {v}"),
                ));
            }
        }
        Ok(())
    }
}

/// A standard normal draw (Box-Muller).
fn normal(rng: &mut rand_chacha::ChaCha8Rng) -> f64 {
    use rand::Rng;
    let u: f64 = 1.0 - rng.random::<f64>();
    let v: f64 = rng.random::<f64>();
    (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
}

fn jitter(axes: &[tensortrain::Axis], x: &mut [f64], sd: f64, rng: &mut rand_chacha::ChaCha8Rng) {
    for (v, a) in x.iter_mut().zip(axes) {
        if !a.is_discrete() {
            let (lo, hi) = a.bounds();
            *v = (*v + sd * (hi - lo) * normal(rng)).clamp(lo, hi);
        }
    }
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
    rollout_perturbed(policy, sys, start, steps, &Perturbation::default(), 0)
}

/// [`rollout`] under disturbances, seeded.
///
/// # Errors
/// As [`rollout`]; [`Error::InvalidParam`] for negative or non-finite disturbances;
/// `TooLarge` (`steps`) for a trajectory beyond the memory limit.
pub fn rollout_perturbed(
    policy: &Policy,
    sys: &dyn System,
    start: &[f64],
    steps: usize,
    perturb: &Perturbation,
    seed: u64,
) -> Result<Trajectory> {
    rollout_stoppable(
        policy,
        sys,
        start,
        steps,
        perturb,
        seed,
        &AtomicBool::new(false),
    )
}

/// [`rollout_perturbed`] that ends when `stop` is set (from any thread; checked before each
/// step); until then the trajectory is the same.
///
/// # Errors
/// As [`rollout_perturbed`]; [`Error::Interrupted`], naming the step reached, once `stop`
/// is set.
pub fn rollout_stoppable(
    policy: &Policy,
    sys: &dyn System,
    start: &[f64],
    steps: usize,
    perturb: &Perturbation,
    seed: u64,
    stop: &AtomicBool,
) -> Result<Trajectory> {
    perturb.validate()?;
    policy.try_act(start)?;
    let (ds, da) = (policy.state_dim(), policy.action_dim());
    // The trajectory kept: states, actions, rewards.
    tensortrain::memory::check(
        "steps",
        tensortrain::memory::bytes(&[steps.saturating_add(1), ds + da + 1, 8]),
    )?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut ws = policy.workspace(1);
    let mut states = Vec::with_capacity((steps + 1) * ds);
    states.extend_from_slice(start);
    let mut actions = vec![0.0; steps * da];
    let mut rewards = vec![0.0; steps];
    let mut next = vec![0.0; ds];
    let mut secs = 0.0;
    for t in 0..steps {
        if stop.load(Ordering::Relaxed) {
            return Err(Error::Interrupted(format!(
                "the rollout was stopped at step {t} of {steps}"
            )));
        }
        let mut s = states[t * ds..(t + 1) * ds].to_vec();
        if perturb.kick > 0.0 && t == steps / 4 {
            jitter(sys.state_axes(), &mut s, perturb.kick, &mut rng);
            states[t * ds..(t + 1) * ds].copy_from_slice(&s);
        }
        let a = &mut actions[t * da..(t + 1) * da];
        let t0 = Instant::now();
        policy.act_with(&s, &mut ws, a);
        secs += t0.elapsed().as_secs_f64();
        if perturb.action_noise > 0.0 {
            jitter(sys.action_axes(), a, perturb.action_noise, &mut rng);
        }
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
/// [`Error::InvalidParam`] (`starts`, `steps`) for zero; `TooLarge` (`starts`, `steps`) for
/// sizes beyond the memory limit ([`tensortrain::memory`]); rollout errors.
pub fn evaluate(policy: &Policy, sys: &dyn System, params: &EvalParams) -> Result<EvalReport> {
    evaluate_with_progress(policy, sys, params, &|_| {})
}

/// [`evaluate`], calling `progress(done)` as each rollout finishes (`done` rollouts so far,
/// from any thread, in completion order); the report is the same.
///
/// # Errors
/// As [`evaluate`]; [`Error::Interrupted`] once [`EvalParams::stop`] is set, naming the
/// rollouts finished.
pub fn evaluate_with_progress(
    policy: &Policy,
    sys: &dyn System,
    params: &EvalParams,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<EvalReport> {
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
    // The starts, and one trajectory per rollout in flight (one per thread).
    tensortrain::memory::check(
        "starts",
        tensortrain::memory::bytes(&[params.starts, ds, 8]),
    )?;
    tensortrain::memory::check(
        "steps",
        tensortrain::memory::bytes(&[
            params.steps.saturating_add(1),
            ds + policy.action_dim() + 1,
            8,
            rayon::current_num_threads(),
        ]),
    )?;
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
    params.perturb.validate()?;
    let done = AtomicUsize::new(0);
    let never = AtomicBool::new(false);
    let stop = params.stop.unwrap_or(&never);
    let runs: Vec<One> = starts
        .par_chunks(ds)
        .enumerate()
        .map(|(i, s)| -> Result<One> {
            let seed = params.seed ^ (0x9e37_79b9_7f4a_7c15u64.wrapping_mul(i as u64 + 1));
            let tr = rollout_stoppable(policy, sys, s, params.steps, &params.perturb, seed, stop)?;
            let last = &tr.states[params.steps * ds..];
            progress(done.fetch_add(1, Ordering::Relaxed) + 1);
            Ok(One {
                success: sys.success(last),
                ret: tr.rewards.iter().sum(),
                eff: path_efficiency(sys, &tr.states, ds),
                secs: tr.policy_seconds,
            })
        })
        .collect::<Result<_>>()
        .map_err(|e| match e {
            Error::Interrupted(_) => Error::Interrupted(format!(
                "the evaluation was stopped after {} of {} rollouts",
                done.load(Ordering::Relaxed),
                params.starts
            )),
            other => other,
        })?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ttpi::train::joint_domain;
    use crate::ttpi::Pendulum;
    use tensortrain::{TensorTrain, TtFunction};

    fn policy() -> (Pendulum, Policy) {
        let sys = Pendulum::new();
        let (_, dom) = joint_domain(&sys, Some((9, 5))).unwrap();
        let tt = TensorTrain::random(&dom.modes(), &[3, 3], 4).unwrap();
        let p = Policy::new(TtFunction::new(tt, dom).unwrap(), 2, 4).unwrap();
        (sys, p)
    }

    #[test]
    fn perturbations_are_seeded_clamped_and_checked() {
        let (sys, p) = policy();
        let start = [0.2, -0.3];
        let calm = rollout(&p, &sys, &start, 40).unwrap();
        let pert = Perturbation {
            action_noise: 0.3,
            kick: 0.2,
        };
        let a = rollout_perturbed(&p, &sys, &start, 40, &pert, 9).unwrap();
        let b = rollout_perturbed(&p, &sys, &start, 40, &pert, 9).unwrap();
        assert_eq!(a.states, b.states);
        assert_ne!(a.states, calm.states);
        let umax = super::super::pendulum::U_MAX;
        assert!(a.actions.iter().all(|u| u.abs() <= umax));
        // The kick moves the state at step 10 away from where the dynamics put it.
        let mut next = [0.0; 2];
        sys.step_one(&a.states[18..20], &a.actions[9..10], &mut next);
        assert_ne!(&a.states[20..22], &next[..]);
        let bad = Perturbation {
            action_noise: -1.0,
            kick: 0.0,
        };
        let e = rollout_perturbed(&p, &sys, &start, 5, &bad, 0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("action_noise"), "{e}");
        // Zero disturbances are the plain rollout.
        let z = rollout_perturbed(&p, &sys, &start, 40, &Perturbation::default(), 3).unwrap();
        assert_eq!(z.states, calm.states);
    }

    #[test]
    fn progress_counts_every_rollout_once_and_leaves_the_report_unchanged() {
        let (sys, p) = policy();
        let ep = EvalParams {
            starts: 17,
            steps: 30,
            seed: 5,
            ..Default::default()
        };
        let plain = evaluate(&p, &sys, &ep).unwrap();
        let seen = std::sync::Mutex::new(Vec::new());
        let tracked =
            evaluate_with_progress(&p, &sys, &ep, &|n| seen.lock().unwrap().push(n)).unwrap();
        let mut seen = seen.into_inner().unwrap();
        seen.sort_unstable();
        assert_eq!(seen, (1..=17).collect::<Vec<_>>());
        assert_eq!(plain.success_rate, tracked.success_rate);
        assert_eq!(plain.mean_return.to_bits(), tracked.mean_return.to_bits());
    }

    #[test]
    fn a_stop_flag_ends_rollouts_and_evaluations() {
        let (sys, p) = policy();
        let start = [0.2, -0.3];
        let pert = Perturbation {
            action_noise: 0.1,
            kick: 0.1,
        };
        let go = AtomicBool::new(false);
        let a = rollout_stoppable(&p, &sys, &start, 40, &pert, 9, &go).unwrap();
        let b = rollout_perturbed(&p, &sys, &start, 40, &pert, 9).unwrap();
        assert_eq!(a.states, b.states);
        let set = AtomicBool::new(true);
        let e = rollout_stoppable(&p, &sys, &start, 40, &pert, 9, &set).unwrap_err();
        assert!(matches!(e, Error::Interrupted(_)), "{e:?}");
        assert!(e.to_string().contains("step 0 of 40"), "{e}");
        // Set by the progress of the third rollout to finish: the others stop.
        let stop = AtomicBool::new(false);
        let ep = EvalParams {
            starts: 64,
            steps: 20_000,
            seed: 5,
            stop: Some(&stop),
            ..Default::default()
        };
        let e = evaluate_with_progress(&p, &sys, &ep, &|n| {
            if n >= 3 {
                stop.store(true, Ordering::Relaxed);
            }
        })
        .unwrap_err();
        assert!(matches!(e, Error::Interrupted(_)), "{e:?}");
        assert!(e.to_string().contains("of 64 rollouts"), "{e}");
        // An unset flag changes nothing.
        let unset = AtomicBool::new(false);
        let short = EvalParams {
            starts: 9,
            steps: 30,
            seed: 5,
            ..Default::default()
        };
        let with = EvalParams {
            stop: Some(&unset),
            ..short.clone()
        };
        let (x, y) = (
            evaluate(&p, &sys, &short).unwrap(),
            evaluate(&p, &sys, &with).unwrap(),
        );
        assert_eq!(x.mean_return.to_bits(), y.mean_return.to_bits());
    }
}
