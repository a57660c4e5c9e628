//! The TTPI iteration (thesis Algorithm 7) and the black boxes its crosses see.
//!
//! ```text
//! A_0 = cross(R(s, a))                       (V^0 = 0)
//! repeat k = 1, 2, ..
//!   pi^k(s) = argmax_a A_{k-1}(s, a)         (the beam search of super::policy)
//!   V_0 = V^{k-1};  V_j = cross(R(s, pi^k(s)) + gamma V_{j-1}(f(s, pi^k(s)))), j = 1..n_v
//!                                           (each warm-started from the previous pivots)
//!   V^k = round(V_{n_v})
//!   A_k = round(cross(R(s, a) + gamma V^k(f(s, a)) - V^k(s)))   (warm-started)
//!   delta = |V^k - V^{k-1}| / |V^{k-1}|      (TT norms over the grid)
//! ```
//!
//! # Stopping
//! After each iteration, in this order: [`TtpiStop::Converged`] when `delta <=
//! convergence`; [`TtpiStop::Observer`] when the observer breaks (or the progress callback
//! broke at the quick test, below); [`TtpiStop::MaxSeconds`] when the elapsed time (a
//! resumed run counts its earlier time) reaches `max_seconds`; [`TtpiStop::MaxIterations`]
//! after `max_iterations` iterations. Budgets are results, not errors: the last complete
//! iteration is returned and can be resumed.
//!
//! The progress callback of [`train_with_progress`] can also stop a run in the middle of an
//! iteration (Ctrl-C in a binding, a deadline): a `Break` from it ends the cross in
//! progress at its next batch of evaluations, and the run returns at once with
//! [`TtpiStop::Observer`] and the last complete iteration (the interrupted one is
//! discarded; its records are not in the history). A `Break` where the quick test is
//! announced skips the test: the iteration is complete, so it is recorded (without a test
//! result) and passed to the observer (to be checkpointed) before the run ends. A fresh
//! run stopped in its reward cross has no complete state: that is
//! [`Error::Interrupted`].
//!
//! # Progress
//! [`train_with_progress`] also reports what each iteration is doing ([`TtpiPhase`]: the
//! reward cross, each value update, the advantage cross, the quick test) with the
//! evaluations of the cross in progress, for progress displays on long iterations. A
//! callback that always returns `Continue` does not change the run (the same TTs bit for
//! bit as [`train`]).

pub use super::bellman::{AdvantageFn, BellmanFn, RewardFn};
use super::eval::{evaluate, EvalParams};
use super::params::TtpiParams;
use super::policy::Policy;
use super::system::System;
use crate::error::{Error, Result};
use std::ops::ControlFlow;
use std::time::Instant;
use tensortrain::cross::{
    CrossEvent, CrossParams, CrossReport, Observer, Pivots, StopReason, WarmStart,
};
use tensortrain::func::BatchFn;
use tensortrain::{Axis, Domain, Interp, TtFunction};

/// Why a TTPI run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TtpiStop {
    /// `delta <= convergence`.
    Converged,
    /// The iteration budget.
    MaxIterations,
    /// The wall-time budget.
    MaxSeconds,
    /// The observer asked to stop.
    Observer,
}

impl TtpiStop {
    /// The name in reports and JSON.
    pub fn name(self) -> &'static str {
        match self {
            TtpiStop::Converged => "converged",
            TtpiStop::MaxIterations => "max_iterations",
            TtpiStop::MaxSeconds => "max_seconds",
            TtpiStop::Observer => "observer",
        }
    }
}

/// What a TTPI run is doing ([`train_with_progress`], which passes it with the distinct
/// evaluations of the cross in progress so far).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TtpiPhase {
    /// The reward model's cross `A_0 = cross(R)` (a fresh run, before iteration 1).
    Reward,
    /// Value update `update` (from 1) of `updates` in iteration `iteration`.
    Value {
        /// Iteration, from 1.
        iteration: usize,
        /// Update, from 1.
        update: usize,
        /// Updates per iteration (`n_v`).
        updates: usize,
    },
    /// The advantage's cross of iteration `iteration`.
    Advantage {
        /// Iteration, from 1.
        iteration: usize,
    },
    /// The quick rollout test of iteration `iteration`'s policy (no cross: 0 evaluations).
    Test {
        /// Iteration, from 1.
        iteration: usize,
    },
}

/// The progress callback of [`train_with_progress`]: `(phase, evals)`, `Break` to stop.
type Progress<'a> = dyn FnMut(TtpiPhase, usize) -> ControlFlow<()> + 'a;

/// Forwards a cross's evaluation counts to a phase callback, and its `Break` to the cross
/// (which then stops with [`StopReason::Observer`]).
struct PhaseObserver<'a, 'p> {
    phase: TtpiPhase,
    progress: &'a mut Progress<'p>,
}

impl Observer for PhaseObserver<'_, '_> {
    fn event(&mut self, ev: &CrossEvent<'_>) -> ControlFlow<()> {
        let evals = match ev {
            CrossEvent::Sweep { evals, .. } | CrossEvent::Batch { evals, .. } => *evals,
        };
        (self.progress)(self.phase, evals)
    }
}

/// [`TtFunction::cross`] reporting its evaluations as `phase` (announced with 0 before);
/// `None` when the progress callback stopped it (at the announcement or during the cross).
fn cross_in_phase(
    f: &dyn BatchFn,
    domain: Domain,
    params: &CrossParams,
    phase: TtpiPhase,
    progress: &mut Progress<'_>,
) -> tensortrain::Result<Option<(TtFunction, CrossReport)>> {
    if progress(phase, 0).is_break() {
        return Ok(None);
    }
    let mut obs = PhaseObserver { phase, progress };
    let (tt, rep) = TtFunction::cross_observed(f, domain, params, Some(&mut obs))?;
    // Only this observer can stop the cross so.
    Ok((rep.stop != StopReason::Observer).then_some((tt, rep)))
}

/// One iteration's record.
#[derive(Clone, Debug)]
pub struct IterationRecord {
    /// Iteration number, from 1.
    pub iteration: usize,
    /// `|V^k - V^{k-1}| / |V^{k-1}|` (infinite at the first iteration).
    pub delta: f64,
    /// Ranks of the rounded value.
    pub value_ranks: Vec<usize>,
    /// Ranks of the rounded advantage.
    pub advantage_ranks: Vec<usize>,
    /// Distinct evaluations of the value crosses.
    pub value_evals: usize,
    /// Distinct evaluations of the advantage cross.
    pub advantage_evals: usize,
    /// Seconds of this iteration (the rollout test excluded).
    pub seconds: f64,
    /// Elapsed seconds of the run at the end of the iteration (earlier runs included).
    pub total_seconds: f64,
    /// Success rate of the quick rollout test of the new policy, if run and defined.
    pub test_success: Option<f64>,
}

/// Where a run is: what a checkpoint holds and a resumed run starts from.
#[derive(Clone, Debug)]
pub struct TtpiState {
    /// Completed iterations (0: only the reward model).
    pub iteration: usize,
    /// Elapsed seconds over all runs.
    pub seconds: f64,
    /// The value `V^k` (`None` at iteration 0: `V^0 = 0`).
    pub value: Option<TtFunction>,
    /// The advantage `A_k`, the policy's model.
    pub advantage: TtFunction,
    /// The final pivots of iteration `k`'s last value cross, where the next iteration's
    /// value cross starts (`None` at iteration 0, or from a checkpoint written without
    /// them: the next cross then starts from the pivots of `value` itself). Carried so that
    /// a resumed run is the uninterrupted run, bit for bit.
    pub value_pivots: Option<Pivots>,
    /// The final pivots of iteration `k`'s advantage cross (`None` at iteration 0: the
    /// first advantage cross starts from the reward model's TT), likewise.
    pub advantage_pivots: Option<Pivots>,
}

/// What a run returns.
#[derive(Clone, Debug)]
pub struct TtpiReport {
    /// Why it stopped.
    pub stop: TtpiStop,
    /// The final state (the last complete iteration).
    pub state: TtpiState,
    /// One record per iteration of this run.
    pub history: Vec<IterationRecord>,
}

/// The grid TTPI works on: the system's axes (continuous axes re-gridded to `grid` nodes
/// where given), the state axes first.
///
/// # Errors
/// [`Error::InvalidParam`] (`grid`) for a node count out of range.
pub fn joint_domain(sys: &dyn System, grid: Option<(usize, usize)>) -> Result<(Domain, Domain)> {
    let regrid = |axes: &[Axis], n: Option<usize>| -> Result<Vec<Axis>> {
        axes.iter()
            .map(|a| match (a, n) {
                (Axis::Discrete(_), _) | (_, None) => Ok(a.clone()),
                (_, Some(n)) => {
                    if n < 4 {
                        return Err(Error::param(
                            "grid",
                            format!("cubic interpolation needs at least 4 nodes per axis, got {n}"),
                        ));
                    }
                    Ok(a.with_len(n)?)
                }
            })
            .collect()
    };
    let s = regrid(sys.state_axes(), grid.map(|g| g.0))?;
    let a = regrid(sys.action_axes(), grid.map(|g| g.1))?;
    let joint = Domain::new(s.iter().chain(&a).cloned().collect())?;
    Ok((Domain::new(s)?, joint))
}

/// Run TTPI on `sys` from `start` (a checkpoint) or from scratch, calling `observer` after
/// each iteration with the record and the new state (to checkpoint, print progress, or stop
/// the run with `Break`).
///
/// # Errors
/// [`Error::InvalidParam`] for invalid parameters (before any evaluation) or a start state
/// on another grid; errors of the crosses and the system (a non-finite step names the state
/// and the action).
pub fn train(
    sys: &dyn System,
    params: &TtpiParams,
    grid: Option<(usize, usize)>,
    start: Option<TtpiState>,
    observer: &mut dyn FnMut(&IterationRecord, &TtpiState) -> ControlFlow<()>,
) -> Result<TtpiReport> {
    train_with_progress(sys, params, grid, start, observer, &mut |_, _| {
        ControlFlow::Continue(())
    })
}

/// [`train`], also calling `progress(phase, evals)` as each phase of an iteration starts
/// (`evals` 0) and as its cross evaluates (see the module docs). While it returns
/// `Continue` the run is the same; a `Break` stops the run at once with
/// [`TtpiStop::Observer`] and the last complete iteration (see the module docs' "Stopping").
///
/// # Errors
/// As [`train`]; [`Error::Interrupted`] when `progress` stops the reward cross of a fresh
/// run (`start` `None`), before any state is complete.
pub fn train_with_progress(
    sys: &dyn System,
    params: &TtpiParams,
    grid: Option<(usize, usize)>,
    start: Option<TtpiState>,
    observer: &mut dyn FnMut(&IterationRecord, &TtpiState) -> ControlFlow<()>,
    progress: &mut dyn FnMut(TtpiPhase, usize) -> ControlFlow<()>,
) -> Result<TtpiReport> {
    params.validate()?;
    let clock = Instant::now();
    let (sdom, jdom) = joint_domain(sys, grid)?;
    let ds = sdom.ndim();
    let cross_params = |tol: f64, rank: usize, kick: usize, seed: u64| {
        CrossParams::default()
            .tolerance(tol)
            .max_rank(rank)
            .kick_rank(kick.min(rank.max(16)))
            .max_sweeps(params.cross_sweeps)
            .seed(seed)
    };
    let mut state = match start {
        Some(s) => {
            if s.advantage.domain() != &jdom
                || s.value.as_ref().is_some_and(|v| v.domain() != &sdom)
            {
                return Err(Error::param(
                    "resume",
                    "the checkpoint's grids differ from this run's (same system, same grid needed)",
                ));
            }
            s
        }
        None => {
            let f = RewardFn { sys };
            let cp = cross_params(
                params.advantage_tolerance,
                params.advantage_max_rank,
                params.advantage_kick,
                params.seed,
            );
            let Some((a, _)) = cross_in_phase(&f, jdom.clone(), &cp, TtpiPhase::Reward, progress)?
            else {
                return Err(Error::Interrupted(
                    "the progress callback stopped the reward cross of a fresh TTPI run; no \
                     iteration is complete, so there is no state to return"
                        .into(),
                ));
            };
            let a = round(a, params.advantage_round, params.advantage_max_rank)?;
            TtpiState {
                iteration: 0,
                seconds: 0.0,
                value: None,
                advantage: a,
                value_pivots: None,
                advantage_pivots: None,
            }
        }
    };
    let base_seconds = state.seconds - clock.elapsed().as_secs_f64();
    let mut history = Vec::new();
    // The last complete state, after the progress callback stopped a cross of the next.
    let interrupted = |state: TtpiState, history: Vec<IterationRecord>| {
        Ok(TtpiReport {
            stop: TtpiStop::Observer,
            state,
            history,
        })
    };
    let stop = loop {
        if state.iteration >= params.max_iterations {
            break TtpiStop::MaxIterations;
        }
        let t0 = Instant::now();
        let k = state.iteration + 1;
        let policy = Policy::new(state.advantage.clone(), ds, params.beam)?;
        let mut value = state.value.clone();
        // Each value cross starts from the previous one's pivots (the last iteration's, or a
        // checkpoint's, for the first).
        let mut v_pivots = state.value_pivots.clone();
        let mut value_evals = 0;
        for j in 0..params.value_sweeps {
            let f = BellmanFn {
                sys,
                policy: &policy,
                value: value.as_ref(),
                gamma: params.gamma,
            };
            let seed = params.seed ^ ((k as u64) << 20) ^ ((j as u64) << 8) ^ 1;
            let mut cp = cross_params(
                params.value_tolerance,
                params
                    .value_max_rank
                    .saturating_mul(params.value_oversample),
                params.value_kick,
                seed,
            );
            cp.warm_start = match (&v_pivots, &value) {
                (Some(p), _) => Some(WarmStart::Pivots(p.clone())),
                (None, Some(v)) => Some(WarmStart::Tt(v.tt().clone())),
                (None, None) => None,
            };
            let phase = TtpiPhase::Value {
                iteration: k,
                update: j + 1,
                updates: params.value_sweeps,
            };
            let Some((v, rep)) = cross_in_phase(&f, sdom.clone(), &cp, phase, &mut *progress)?
            else {
                return interrupted(state, history);
            };
            value_evals += rep.evals;
            v_pivots = Some(rep.pivots);
            value = Some(v.with_interp(Interp::Cubic));
        }
        let value = round(
            value.expect("value_sweeps >= 1"),
            params.value_round,
            params.value_max_rank,
        )?;
        let f = AdvantageFn {
            sys,
            value: &value,
            gamma: params.gamma,
            ds,
        };
        let mut cp = cross_params(
            params.advantage_tolerance,
            params.advantage_max_rank,
            params.advantage_kick,
            params.seed ^ ((k as u64) << 20) ^ 2,
        );
        cp.warm_start = Some(match &state.advantage_pivots {
            Some(p) => WarmStart::Pivots(p.clone()),
            None => WarmStart::Tt(state.advantage.tt().clone()),
        });
        let phase = TtpiPhase::Advantage { iteration: k };
        let Some((a, rep)) = cross_in_phase(&f, jdom.clone(), &cp, phase, &mut *progress)? else {
            return interrupted(state, history);
        };
        let advantage_evals = rep.evals;
        let a = round(a, params.advantage_round, params.advantage_max_rank)?;
        let delta = match &state.value {
            None => f64::INFINITY,
            Some(prev) => {
                let pn = prev.tt().norm();
                let dn = value.tt().sub(prev.tt())?.norm();
                if pn > 0.0 {
                    dn / pn
                } else {
                    f64::INFINITY
                }
            }
        };
        let seconds = t0.elapsed().as_secs_f64();
        state = TtpiState {
            iteration: k,
            seconds: base_seconds + clock.elapsed().as_secs_f64(),
            value: Some(value),
            advantage: a,
            value_pivots: v_pivots,
            advantage_pivots: Some(rep.pivots),
        };
        // A Break at the test's announcement skips it; the iteration is complete, so it is
        // recorded and observed before the run stops.
        let test_break =
            params.test_starts > 0 && progress(TtpiPhase::Test { iteration: k }, 0).is_break();
        let test_success = if params.test_starts > 0 && !test_break {
            let p = Policy::new(state.advantage.clone(), ds, params.beam)?;
            let ep = EvalParams {
                starts: params.test_starts,
                steps: params.test_steps.unwrap_or(sys.eval_steps()),
                seed: params.seed ^ 0x7e57,
                ..Default::default()
            };
            evaluate(&p, sys, &ep)?.success_rate
        } else {
            None
        };
        let rec = IterationRecord {
            iteration: k,
            delta,
            value_ranks: state.value.as_ref().map_or(vec![], |v| v.ranks().to_vec()),
            advantage_ranks: state.advantage.ranks().to_vec(),
            value_evals,
            advantage_evals,
            seconds,
            total_seconds: state.seconds,
            test_success,
        };
        let flow = observer(&rec, &state);
        history.push(rec);
        if delta <= params.convergence {
            break TtpiStop::Converged;
        }
        if flow.is_break() || test_break {
            break TtpiStop::Observer;
        }
        if base_seconds + clock.elapsed().as_secs_f64() >= params.max_seconds {
            break TtpiStop::MaxSeconds;
        }
    };
    Ok(TtpiReport {
        stop,
        state,
        history,
    })
}

/// TT-round a model (relative tolerance, rank cap), keeping its domain and interpolation.
fn round(m: TtFunction, tol: f64, max_rank: usize) -> Result<TtFunction> {
    let tt = m.tt().round(tol, max_rank)?;
    Ok(m.with_tt(tt)?.with_interp(Interp::Cubic))
}

#[cfg(test)]
mod tests;
