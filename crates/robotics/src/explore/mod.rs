//! Exploration strategies and their comparison (thesis 3.6.1, Table 3.2, Figure 3.6).
//!
//! # The simulation
//! A point mass `x' = u` in the unit box `[0, 1]^d` with `|u| <= speed` (the thesis: 0.1 m/s),
//! integrated by explicit Euler with a fixed step `dt` (default [`DEFAULT_DT`] = 0.01 s, the
//! thesis's 100 Hz control rate) and clamped to the box after each step. A commanded velocity
//! faster than `speed` is scaled down to `speed` by the harness, so no strategy can cheat.
//!
//! The target is a ball of volume `fraction` (0.5%) of the box ([`target_radius`]), centred at
//! a point drawn from the reference GMM (redrawn until it lies in the box), intersected with
//! the box (the state never leaves the box, so only that part can be reached). A trial
//! succeeds when the *segment* travelled in one step meets the ball, so detection does not
//! depend on `dt`; the time of the hit is interpolated inside the step. A trial fails when
//! `time_limit` (1000 s) passes first.
//!
//! # Strategies
//! Everything that explores implements [`Strategy`]: `reset` at the start of a trial,
//! `restart` when the system is put back at the start within a run (Figure 3.6), `command` at
//! every step with the *actual* state. See [`strategies`] for sampling-based
//! exploration, the Archimedean / cylindrical spiral and the mixture of ellipsoidal spirals,
//! [`ergodic`] for the adapter over [`crate::ergodic`], [`compare()`] for Table 3.2, [`curves`] for
//! the cumulative-average curves of Figure 3.6, and [`insertion`] for the simulated 6-D insertion.

pub mod compare;
pub mod curves;
pub mod ergodic;
pub mod insertion;
pub mod strategies;

pub use compare::{compare, CompareParams, CompareReport, StrategyKind, StrategyRecord};
pub use curves::{cumulative_curves, Curve, CurveParams, CurveReport};
pub use ergodic::{ErgodicPrepared, ErgodicStrategy, ErgodicStrategyParams};
pub use strategies::{PathStrategy, SamplingStrategy};

use crate::error::{Error, Result};
use crate::gmm::Gmm;
use rand::Rng;

/// Default integration step in seconds (the thesis's controller ran at 100 Hz).
pub const DEFAULT_DT: f64 = 0.01;
/// Default speed `u_max` in box units (metres) per second.
pub const DEFAULT_SPEED: f64 = 0.1;
/// Default time limit of one trial, seconds.
pub const DEFAULT_TIME_LIMIT: f64 = 1000.0;
/// Default target volume as a fraction of the box.
pub const DEFAULT_TARGET_FRACTION: f64 = 0.005;

/// An exploration strategy: a feedback law from the observed state to a velocity command.
///
/// Two ways to start again: [`Strategy::reset`] begins a new, independent trial (everything
/// learnt is forgotten), [`Strategy::restart`] re-initializes the *system* to the start state
/// in the middle of a run (the repeated attempts of Figure 3.6), where a strategy keeps
/// only what it legitimately knows: its memory of the visited regions, not its place along a
/// plan that happened to be next to the last target.
pub trait Strategy: Send {
    /// Starts a new exploration from `start` (clears any memory of earlier trials).
    fn reset(&mut self, start: &[f64]);
    /// The system was put back at `start` after reaching the target (thesis 3.6.1, Figure
    /// 3.6). The default is [`Strategy::reset`]: a strategy without a memory of the visited
    /// regions starts its search over. The ergodic controller keeps its time-averaged
    /// statistics; the sampler keeps its random stream but drops the waypoint it was
    /// tracking.
    fn restart(&mut self, start: &[f64]) {
        self.reset(start);
    }
    /// Writes the velocity command for the observed `state` into `out` (same length).
    fn command(&mut self, state: &[f64], out: &mut [f64]);
}

/// The simulation settings shared by all strategies.
#[derive(Clone, Copy, Debug)]
pub struct SimParams {
    /// Maximal speed (box units per second).
    pub speed: f64,
    /// Euler step, seconds.
    pub dt: f64,
    /// Time limit of one attempt, seconds.
    pub time_limit: f64,
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams {
            speed: DEFAULT_SPEED,
            dt: DEFAULT_DT,
            time_limit: DEFAULT_TIME_LIMIT,
        }
    }
}

impl SimParams {
    /// Checks that all three are positive and finite and `dt <= time_limit`.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] naming the offending field.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("speed", self.speed),
            ("dt", self.dt),
            ("time_limit", self.time_limit),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::param(
                    name,
                    format!("must be positive and finite, got {v}"),
                ));
            }
        }
        if self.dt > self.time_limit {
            return Err(Error::param("dt", "must not exceed time_limit"));
        }
        Ok(())
    }
}

/// Volume of the unit ball in `d` dimensions, `pi^(d/2) / Gamma(d/2 + 1)`, by the recursion
/// `V_d = V_{d-2} 2 pi / d`.
pub fn unit_ball_volume(d: usize) -> f64 {
    match d {
        0 => 1.0,
        1 => 2.0,
        _ => unit_ball_volume(d - 2) * 2.0 * std::f64::consts::PI / d as f64,
    }
}

/// Radius of the ball whose volume is `fraction` of the unit box: `(fraction / V_d)^(1/d)`
/// (0.0399 in 2-D, 0.106 in 3-D, 0.315 in 6-D for 0.5%).
pub fn target_radius(dim: usize, fraction: f64) -> f64 {
    (fraction / unit_ball_volume(dim)).powf(1.0 / dim as f64)
}

/// A ball target, intersected with the unit box.
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    /// Centre (inside the box).
    pub center: Vec<f64>,
    /// Radius.
    pub radius: f64,
}

impl Target {
    /// Draws a centre from `gmm` until it lies in the unit box (at most 10 000 tries, then the
    /// last draw is clamped into the box).
    pub fn sample<R: Rng + ?Sized>(gmm: &Gmm, radius: f64, rng: &mut R) -> Target {
        let mut c = vec![0.0; gmm.ndim()];
        for _ in 0..10_000 {
            gmm.sample_into(rng, &mut c);
            if in_unit_box(&c) {
                break;
            }
        }
        clamp_unit(&mut c);
        Target { center: c, radius }
    }

    /// True if `x` is in the ball.
    pub fn contains(&self, x: &[f64]) -> bool {
        dist2(x, &self.center) <= self.radius * self.radius
    }

    /// The first `s in [0, 1]` at which the segment `a + s (b - a)` is in the ball, if any.
    pub fn segment_hit(&self, a: &[f64], b: &[f64]) -> Option<f64> {
        // |a - c + s e|^2 = r^2 with e = b - a: a quadratic in s.
        let (mut ee, mut fe, mut ff) = (0.0, 0.0, 0.0);
        for ((&ai, &bi), &ci) in a.iter().zip(b).zip(&self.center) {
            let e = bi - ai;
            let f = ai - ci;
            ee += e * e;
            fe += f * e;
            ff += f * f;
        }
        let r2 = self.radius * self.radius;
        if ff <= r2 {
            return Some(0.0);
        }
        if ee == 0.0 {
            return None;
        }
        let disc = fe * fe - ee * (ff - r2);
        if disc < 0.0 {
            return None;
        }
        let s = (-fe - disc.sqrt()) / ee;
        (0.0..=1.0).contains(&s).then_some(s)
    }
}

/// The thesis's start state: `(0.5, 0.5)` in 2-D, `(0.5, 0.5, 0)` in 3-D; the centre of the
/// box in other dimensions.
pub fn default_start(dim: usize) -> Vec<f64> {
    let mut s = vec![0.5; dim];
    if dim == 3 {
        s[2] = 0.0;
    }
    s
}

/// Runs one attempt from `start`: resets the strategy, then steps until the target is hit
/// (returns the interpolated time) or `sim.time_limit` passes (returns `None`).
///
/// # Panics
/// If `start.len() != target.center.len()`.
pub fn run_trial(
    strategy: &mut dyn Strategy,
    start: &[f64],
    target: &Target,
    sim: &SimParams,
) -> Option<f64> {
    strategy.reset(start);
    let mut state = start.to_vec();
    let mut scratch = Stepper::new(start.len());
    scratch.run_until_hit(strategy, &mut state, target, sim, sim.time_limit)
}

/// State buffers of one simulation (so repeated attempts do not allocate).
pub(crate) struct Stepper {
    u: Vec<f64>,
    next: Vec<f64>,
}

impl Stepper {
    pub(crate) fn new(d: usize) -> Self {
        Stepper {
            u: vec![0.0; d],
            next: vec![0.0; d],
        }
    }
    /// Steps `strategy` from `state` for at most `limit` seconds; returns the hit time.
    pub(crate) fn run_until_hit(
        &mut self,
        strategy: &mut dyn Strategy,
        state: &mut [f64],
        target: &Target,
        sim: &SimParams,
        limit: f64,
    ) -> Option<f64> {
        if target.contains(state) {
            return Some(0.0);
        }
        let steps = (limit / sim.dt).ceil() as usize;
        for k in 0..steps {
            self.step(strategy, state, sim);
            if let Some(s) = target.segment_hit(state, &self.next) {
                state.copy_from_slice(&self.next);
                return Some(((k as f64 + s) * sim.dt).min(limit));
            }
            state.copy_from_slice(&self.next);
        }
        None
    }
    /// One Euler step with the speed limit and the box clamp, into `self.next`.
    pub(crate) fn step(&mut self, strategy: &mut dyn Strategy, state: &[f64], sim: &SimParams) {
        strategy.command(state, &mut self.u);
        limit_speed(&mut self.u, sim.speed);
        for ((n, &x), &u) in self.next.iter_mut().zip(state).zip(&self.u) {
            *n = (x + u * sim.dt).clamp(0.0, 1.0);
        }
    }
}

/// Scales `u` down to norm `speed` if it is faster (a NaN command becomes zero).
pub(crate) fn limit_speed(u: &mut [f64], speed: f64) {
    let n = u.iter().map(|v| v * v).sum::<f64>().sqrt();
    if !n.is_finite() {
        u.iter_mut().for_each(|v| *v = 0.0);
    } else if n > speed {
        let s = speed / n;
        u.iter_mut().for_each(|v| *v *= s);
    }
}

pub(crate) fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

pub(crate) fn in_unit_box(x: &[f64]) -> bool {
    x.iter().all(|v| (0.0..=1.0).contains(v))
}

pub(crate) fn clamp_unit(x: &mut [f64]) {
    x.iter_mut().for_each(|v| *v = v.clamp(0.0, 1.0));
}

#[cfg(test)]
mod table_tests;
#[cfg(test)]
mod tests;
