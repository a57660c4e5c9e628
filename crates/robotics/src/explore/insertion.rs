//! A simulated 6-D peg-in-hole insertion in the spirit of thesis 3.6.2-3.6.4.
//!
//! # Setup
//! 1. Demonstrations ([`insertion_demonstrations`]: about 200 poses, 15 mm, 10 degrees) are
//!    mapped to 6-D points `[p, Log_mu(q)]`, then by a per-axis affine map ([`UnitBox`],
//!    margin `margin`) into the unit box, where a GMM is fitted by EM (`components`
//!    components, full covariances, isotropic prior `prior_variance`; thesis: 8 and `5e-3`).
//! 2. Each trial draws a fresh grasp: one pose with the peg at the hole's entrance, generated
//!    like the demonstrations (same generator, different seed), mapped to the unit box. Its
//!    height is the trial's *surface* level `z_s` (axis 2). The *hidden insertion region* is
//!    the ball of volume `region_fraction` of the box around the same pose pushed down by half
//!    the insertion depth; the strategies know only the GMM.
//! 3. The robot is a point mass in the unit box at `speed`, starting above the surface at
//!    `(0.5, 0.5, 0.95, 0.5, 0.5, 0.5)`, under a **compliant contact**: a step that would go
//!    below `z_s` while the other five coordinates are farther than the region's radius from
//!    its centre (the peg is not aligned with the hole) is stopped at the surface and deflected
//!    by `N(0, jitter^2)` per axis, and with probability `block_prob` it sticks entirely (no
//!    motion along the surface either). Below the surface only the aligned funnel is open. The
//!    contact's random stream is seeded per trial and shared by all strategies.
//!
//! # Strategies
//! - **closed loop**: the ergodic controller reads the *actual* (perturbed) state each step;
//! - **open loop**: the ergodic trajectory is computed offline, without contact, from the
//!   start, and tracked at full speed (the controller's history is the *planned* states, so
//!   regions missed because of contact are believed visited);
//! - **GMM sampling**: tracking GMM samples in turn (strategy 2), under the same contact.
//!
//! Success: the actual state enters the region within `time_limit` (thesis: 40 s on the
//! robot; here the default is [`DEFAULT_INSERTION_TIME_LIMIT`] in unit-box time).

use super::compare::{mix, record, StrategyRecord};
use super::ergodic::{ErgodicPrepared, ErgodicStrategyParams};
use super::{
    clamp_unit, limit_speed, target_radius, SamplingStrategy, SimParams, Stepper, Strategy, Target,
};
use crate::error::{Error, Result};
use crate::gmm::{
    fit_em, insertion_demonstrations, standard_normal, DemoParams, EmParams, EmReport, Gmm, UnitBox,
};
use crate::quaternion::PoseChart;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;
use std::fmt;

/// Default time limit of one insertion trial (seconds of simulated time).
pub const DEFAULT_INSERTION_TIME_LIMIT: f64 = 200.0;

/// Parameters of [`insertion`].
#[derive(Clone, Debug)]
pub struct InsertionParams {
    /// The demonstration set (its seed is mixed with `seed`).
    pub demo: DemoParams,
    /// GMM components (thesis: 8).
    pub components: usize,
    /// Isotropic covariance prior in the unit box (thesis: `5e-3`).
    pub prior_variance: f64,
    /// Margin of the unit-box map, as a fraction of the data's extent per side.
    pub margin: f64,
    /// Trials (thesis: 20 closed loop).
    pub trials: usize,
    /// Seed.
    pub seed: u64,
    /// Speed, step and time limit.
    pub sim: SimParams,
    /// Volume of the insertion region as a fraction of the box.
    pub region_fraction: f64,
    /// Probability that a step in contact with the surface sticks entirely.
    pub block_prob: f64,
    /// Standard deviation of the compliant deflection of a step in contact, per axis.
    pub jitter: f64,
    /// Ergodic controller settings.
    pub ergodic: ErgodicStrategyParams,
}

impl Default for InsertionParams {
    /// 20 trials, 204 demonstrations, 8 components, prior `5e-3`, margin 0.2, speed 0.1,
    /// `dt` 0.01, 200 s, a region of 0.1% of the box, 30% sticking contact steps, a deflection
    /// of half a step.
    fn default() -> Self {
        let sim = SimParams {
            time_limit: DEFAULT_INSERTION_TIME_LIMIT,
            ..SimParams::default()
        };
        InsertionParams {
            demo: DemoParams::default(),
            components: 8,
            prior_variance: 5e-3,
            margin: 0.2,
            trials: 20,
            seed: 0,
            sim,
            region_fraction: 1e-3,
            block_prob: 0.3,
            jitter: 0.5 * sim.speed * sim.dt,
            ergodic: ErgodicStrategyParams::default(),
        }
    }
}

/// What [`insertion`] returns.
#[derive(Clone, Debug, Serialize)]
pub struct InsertionReport {
    /// Radius of the insertion region in the unit box.
    pub region_radius: f64,
    /// Time limit, seconds.
    pub time_limit: f64,
    /// EM iterations and final mean log-likelihood of the reference GMM.
    pub em_iters: usize,
    /// Mean log-likelihood of the demonstrations under the fitted GMM (unit-box coordinates).
    pub em_log_likelihood: f64,
    /// One record per strategy: `closed-loop`, `open-loop`, `gmm-sampling`.
    pub records: Vec<StrategyRecord>,
}

impl fmt::Display for InsertionReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "6-D insertion: region radius {:.3}, limit {} s, GMM by EM in {} iterations",
            self.region_radius, self.time_limit, self.em_iters
        )?;
        writeln!(
            f,
            "{:<14} {:>7} {:>9} {:>8} {:>14}",
            "strategy", "trials", "successes", "rate", "mean time (s)"
        )?;
        for r in &self.records {
            let mt = r.mean_time.map_or("-".to_string(), |t| format!("{t:.1}"));
            writeln!(
                f,
                "{:<14} {:>7} {:>9} {:>8.2} {:>14}",
                r.strategy, r.trials, r.successes, r.success_rate, mt
            )?;
        }
        Ok(())
    }
}

/// The reference model of the insertion: GMM in the unit box, the maps, the EM report.
#[derive(Clone, Debug)]
pub struct ReferenceModel {
    /// The GMM fitted in the unit box.
    pub gmm: Gmm,
    /// Data coordinates `[p, Log_mu(q)]` to the unit box.
    pub unit: UnitBox,
    /// Poses to data coordinates (the chart at the demonstrations' mean orientation).
    pub chart: PoseChart,
    /// What EM did.
    pub em: EmReport,
}

/// Synthesizes the demonstrations and fits the reference model (steps 1 of the module docs).
///
/// # Errors
/// Errors of the demonstration synthesizer, [`UnitBox::fit`] or [`fit_em`].
pub fn reference_model(p: &InsertionParams) -> Result<ReferenceModel> {
    let demo = insertion_demonstrations(&DemoParams {
        seed: mix(p.seed, &[p.demo.seed, 10]),
        ..p.demo
    })?;
    let unit = UnitBox::fit(&demo.points, 6, p.margin)?;
    let mut u = demo.points.clone();
    u.chunks_exact_mut(6).for_each(|x| unit.to_unit(x));
    let (gmm, rep) = fit_em(
        &u,
        6,
        p.components,
        &EmParams {
            prior_variance: p.prior_variance,
            seed: mix(p.seed, &[11]),
            ..EmParams::default()
        },
    )?;
    Ok(ReferenceModel {
        gmm,
        unit,
        chart: demo.chart,
        em: rep,
    })
}

/// Tracks a precomputed trajectory (one state per step) at full speed.
struct OpenLoop {
    plan: Vec<f64>,
    dim: usize,
    k: usize,
    dt: f64,
}

impl Strategy for OpenLoop {
    fn reset(&mut self, _start: &[f64]) {
        self.k = 0;
    }
    fn command(&mut self, state: &[f64], out: &mut [f64]) {
        let n = self.plan.len() / self.dim;
        self.k = (self.k + 1).min(n - 1);
        let wp = &self.plan[self.k * self.dim..(self.k + 1) * self.dim];
        for ((o, x), w) in out.iter_mut().zip(state).zip(wp) {
            *o = (w - x) / self.dt;
        }
    }
}

/// The contact of one trial: the surface level and the aligned funnel.
struct Contact {
    surface: f64,
    center: Vec<f64>,
    radius: f64,
}

impl Contact {
    /// True if the five non-insertion coordinates are within the funnel.
    fn aligned(&self, x: &[f64]) -> bool {
        let d2: f64 = (0..x.len())
            .filter(|&i| i != 2)
            .map(|i| (x[i] - self.center[i]).powi(2))
            .sum();
        d2 <= self.radius * self.radius
    }
}

/// One attempt under the contact model; returns the hit time.
fn run_with_contact(
    s: &mut dyn Strategy,
    start: &[f64],
    target: &Target,
    contact: &Contact,
    p: &InsertionParams,
    contact_seed: u64,
) -> Option<f64> {
    let sim = &p.sim;
    let mut rng = ChaCha8Rng::seed_from_u64(contact_seed);
    s.reset(start);
    let mut x = start.to_vec();
    let mut u = vec![0.0; x.len()];
    let mut next = vec![0.0; x.len()];
    if target.contains(&x) {
        return Some(0.0);
    }
    let steps = (sim.time_limit / sim.dt).ceil() as usize;
    for k in 0..steps {
        s.command(&x, &mut u);
        limit_speed(&mut u, sim.speed);
        for i in 0..x.len() {
            next[i] = x[i] + u[i] * sim.dt;
        }
        // Draw every step so that the stream does not depend on the strategy.
        let stick = rng.random::<f64>() < p.block_prob;
        let jitter: [f64; 6] = std::array::from_fn(|_| p.jitter * standard_normal(&mut rng));
        let below = next[2] < contact.surface && x[2] >= contact.surface;
        if below && !contact.aligned(&next) {
            if stick {
                next.copy_from_slice(&x);
            }
            next[2] = contact.surface;
            for (n, j) in next.iter_mut().zip(&jitter) {
                *n += j;
            }
            next[2] = next[2].max(contact.surface);
        }
        clamp_unit(&mut next);
        if let Some(f) = target.segment_hit(&x, &next) {
            return Some((k as f64 + f) * sim.dt);
        }
        x.copy_from_slice(&next);
    }
    None
}

/// Runs the simulated insertion (see the module docs): closed-loop ergodic, open-loop ergodic
/// and GMM sampling, `trials` each, in parallel over trials, deterministic in `seed`.
///
/// # Errors
/// [`Error::InvalidParam`] for zero trials, probabilities outside `[0, 1]`, a negative
/// jitter or a region fraction outside `(0, 1)`; errors of [`reference_model`] and of the
/// ergodic controller.
pub fn insertion(p: &InsertionParams) -> Result<InsertionReport> {
    p.sim.validate()?;
    if p.trials == 0 {
        return Err(Error::param("trials", "must be at least 1"));
    }
    if !(0.0..=1.0).contains(&p.block_prob) {
        return Err(Error::param(
            "block_prob",
            format!("must be in [0, 1], got {}", p.block_prob),
        ));
    }
    if !(p.jitter.is_finite() && p.jitter >= 0.0) {
        return Err(Error::param(
            "jitter",
            format!("must be >= 0, got {}", p.jitter),
        ));
    }
    if !(p.region_fraction > 0.0 && p.region_fraction < 1.0) {
        return Err(Error::param("region_fraction", "must be in (0, 1)"));
    }
    let ReferenceModel {
        gmm,
        unit,
        chart,
        em,
    } = reference_model(p)?;
    let radius = target_radius(6, p.region_fraction);
    let start = vec![0.5, 0.5, 0.95, 0.5, 0.5, 0.5];
    let ergodic = ErgodicPrepared::new(&gmm, &p.ergodic, p.sim.speed, p.sim.dt)?;
    // The open-loop plan: the ergodic trajectory without contact.
    let plan = {
        let mut s = ergodic.strategy()?;
        s.reset(&start);
        let steps = (p.sim.time_limit / p.sim.dt).ceil() as usize + 1;
        let mut plan = Vec::with_capacity(steps * 6);
        plan.extend_from_slice(&start);
        let mut stepper = Stepper::new(6);
        for k in 1..steps {
            stepper.step(s.as_mut(), &plan[(k - 1) * 6..k * 6], &p.sim);
            plan.extend_from_slice(&stepper.next);
        }
        plan
    };
    let rows: Vec<[Option<f64>; 3]> = (0..p.trials)
        .into_par_iter()
        .map(|t| {
            let grasp = insertion_demonstrations(&DemoParams {
                count: 1,
                inside_fraction: 1.0,
                depth: 0.0,
                seed: mix(p.seed, &[t as u64, 20]),
                ..p.demo
            })?;
            // Mapped with the demonstrations' chart and box.
            let entrance = chart.to_tangent(&grasp.poses[0]);
            let mut c = entrance.to_vec();
            c[2] -= 0.5 * p.demo.depth;
            let mut e = entrance.to_vec();
            unit.to_unit(&mut c);
            unit.to_unit(&mut e);
            clamp_unit(&mut c);
            let contact = Contact {
                surface: e[2].clamp(0.0, 1.0),
                center: c.clone(),
                radius,
            };
            let target = Target { center: c, radius };
            let cseed = mix(p.seed, &[t as u64, 21]);
            let mut closed = ergodic.strategy()?;
            let mut open = OpenLoop {
                plan: plan.clone(),
                dim: 6,
                k: 0,
                dt: p.sim.dt,
            };
            let mut sampling = SamplingStrategy::new(
                gmm.clone(),
                p.sim.speed,
                p.sim.dt,
                mix(p.seed, &[t as u64, 22]),
            );
            Ok([
                run_with_contact(closed.as_mut(), &start, &target, &contact, p, cseed),
                run_with_contact(&mut open, &start, &target, &contact, p, cseed),
                run_with_contact(&mut sampling, &start, &target, &contact, p, cseed),
            ])
        })
        .collect::<Result<_>>()?;
    let names = ["closed-loop", "open-loop", "gmm-sampling"];
    let records = (0..3)
        .map(|j| {
            record(
                names[j],
                rows.iter().map(|r| r[j]).collect(),
                p.sim.time_limit,
            )
        })
        .collect();
    Ok(InsertionReport {
        region_radius: radius,
        time_limit: p.sim.time_limit,
        em_iters: em.iters,
        em_log_likelihood: em.log_likelihood,
        records,
    })
}
