//! The cross runs of a build: the density of the cost under its transform, the accuracy
//! check where the density is high with warm-started reruns, and a new scale when the cross
//! finds costs far below anything the survey saw.
//!
//! # Rescaling
//!
//! The survey sees the cost at about a thousand points; a cost that is close to its typical
//! value almost everywhere (narrow wells in many dimensions) looks almost constant there, and
//! a `beta` chosen from that scale is absurdly large. The cross evaluates the cost at orders
//! of magnitude more points: every value it requests goes through a tracker of the lowest
//! cost seen, and an observer stops the run as soon as that lowest cost makes the scale
//! `median - C_min` [`RESCALE_FACTOR`] times larger than the one `beta` was chosen from (or, for
//! `exp(-beta C^2)`, as soon as a negative cost shows up). The transform is resolved again
//! from the new minimum and the cross starts over, at most [`MAX_RESCALES`] times; the notes
//! of the report say so.

use super::check_model;
use super::survey::{polish, Survey};
use super::transform::{fmt_num, Density, Resolved, Transform};
use super::BuildParams;
use crate::cross::{cross_on_domain, CrossEvent, CrossReport, Observer, StopReason, WarmStart};
use crate::domain::Domain;
use crate::error::{Error, Result};
use crate::func::BatchFn;
use crate::tt::TensorTrain;
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Mutex;

/// The scale must grow by this factor before the transform is resolved again.
pub const RESCALE_FACTOR: f64 = 10.0;
/// Transforms resolved again at most this many times in one build.
pub const MAX_RESCALES: usize = 3;

/// What the cross runs produced.
pub(super) struct Fit {
    pub tt: TensorTrain,
    pub report: CrossReport,
    pub model_error: f64,
    pub rounds: usize,
    pub cross_evals: usize,
    pub resolved: Resolved,
    pub notes: Vec<String>,
}

/// A cost that remembers the lowest finite value it returned, and where.
struct MinTracker<'a> {
    cost: &'a dyn BatchFn,
    min_bits: AtomicU64,
    argmin: Mutex<Vec<f64>>,
}

impl MinTracker<'_> {
    fn min(&self) -> f64 {
        f64::from_bits(self.min_bits.load(Ordering::Relaxed))
    }
    fn argmin(&self) -> Vec<f64> {
        self.argmin.lock().map(|v| v.clone()).unwrap_or_default()
    }
}

impl BatchFn for MinTracker<'_> {
    fn ndim(&self) -> usize {
        self.cost.ndim()
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        self.cost.eval_points(x, out)?;
        let d = self.cost.ndim();
        let best = out
            .iter()
            .enumerate()
            .filter(|(_, v)| v.is_finite())
            .min_by(|a, b| a.1.total_cmp(b.1).then(a.0.cmp(&b.0)));
        // One batch at a time calls this (cross evaluates batches in order), so a plain
        // compare-and-store keeps the minimum; the atomic only makes the struct Sync.
        if let Some((t, &low)) = best {
            if low < self.min() {
                self.min_bits.store(low.to_bits(), Ordering::Relaxed);
                if let Ok(mut a) = self.argmin.lock() {
                    *a = x[t * d..(t + 1) * d].to_vec();
                }
            }
        }
        Ok(())
    }
}

/// Forwards events to the user's observer and stops the run when the scale moved.
struct Watcher<'a, 'o> {
    user: Option<&'o mut dyn Observer>,
    tracker: &'a MinTracker<'a>,
    /// The lowest cost below which the transform must be resolved again.
    trigger: f64,
    triggered: bool,
}

impl Observer for Watcher<'_, '_> {
    fn event(&mut self, ev: &CrossEvent<'_>) -> ControlFlow<()> {
        if self.tracker.min() < self.trigger {
            self.triggered = true;
            return ControlFlow::Break(());
        }
        match self.user.as_deref_mut() {
            Some(o) => o.event(ev),
            None => ControlFlow::Continue(()),
        }
    }
}

/// The lowest cost at which the scale that `resolved` was chosen from is outdated, or
/// `-inf` when the transform does not depend on it (a given `beta`, a custom map).
fn trigger(transform: &Transform, survey: &Survey, squared_now: bool) -> f64 {
    let auto = matches!(
        transform,
        Transform::ExpNeg { beta: None } | Transform::ExpNegSquared { beta: None }
    );
    if squared_now {
        // A negative cost breaks exp(-beta C^2) whatever beta is (rounding below 0 does not).
        return super::transform::negative_floor(survey);
    }
    if !auto {
        return f64::NEG_INFINITY;
    }
    let s = survey.median_cost - survey.min_cost;
    if s.is_finite() && s > 0.0 {
        survey.median_cost - RESCALE_FACTOR * s
    } else {
        f64::NEG_INFINITY
    }
}

/// The cross runs of [`super::TtgoModel::build`] (see the module docs).
pub(super) fn fit(
    cost: &dyn BatchFn,
    coarse: &Domain,
    params: &BuildParams,
    mut survey: Survey,
    mut observer: Option<&mut dyn Observer>,
) -> Result<Fit> {
    let d = coarse.ndim();
    let tracker = MinTracker {
        cost,
        min_bits: AtomicU64::new(f64::INFINITY.to_bits()),
        argmin: Mutex::new(Vec::new()),
    };
    let mut cross_params = params.cross.clone();
    cross_params
        .extra_validation
        .extend(survey.extra_validation.iter().cloned());
    for p in &survey.pivots {
        if !cross_params.init_pivots.contains(p) {
            cross_params.init_pivots.push(p.clone());
        }
    }
    let mut start_params = cross_params.clone();
    let mut rescales = 0;
    let mut extra_notes: Vec<String> = Vec::new();
    let mut cross_evals = 0;
    'resolve: loop {
        let (resolved, mut notes) = params.transform.resolve(&survey)?;
        notes.append(&mut extra_notes.clone());
        let density = Density::new(&tracker, resolved.clone());
        let trigger = if rescales < MAX_RESCALES {
            trigger(&params.transform, &survey, resolved.is_squared())
        } else {
            f64::NEG_INFINITY
        };
        let mut cross_params = start_params.clone();
        let mut rounds = 0;
        // The last round's result, kept while a rerun goes on from it.
        let mut previous: Option<Fit> = None;
        loop {
            rounds += 1;
            let mut watcher = Watcher {
                user: observer.as_mut().map(|o| &mut **o as &mut dyn Observer),
                tracker: &tracker,
                trigger,
                triggered: false,
            };
            let (tt, report) =
                cross_on_domain(coarse, &density, &cross_params, Some(&mut watcher))?;
            cross_evals += report.evals;
            if watcher.triggered {
                // The bottom of the well the cross stumbled on, by the local solver; it also
                // becomes a starting pivot.
                let evals = AtomicUsize::new(0);
                let (idx, low, _) = polish(cost, coarse, &tracker.argmin(), tracker.min(), &evals);
                cross_evals += evals.into_inner();
                if !start_params.init_pivots.contains(&idx) {
                    start_params.init_pivots.push(idx);
                }
                extra_notes.push(format!(
                    "the cross found costs down to {} where the survey's lowest was {}: the \
                     transform was chosen again from the new range and the cross started over",
                    fmt_num(low),
                    fmt_num(survey.min_cost)
                ));
                survey.min_cost = low;
                rescales += 1;
                continue 'resolve;
            }
            if report.sweeps == 0 && report.stop == StopReason::MaxEvals {
                // A cross that finished no sweep returns a zero TT, whose density is zero
                // everywhere: a rerun keeps the model it went on from, a first run has none,
                // and the budget is to blame, not the cost.
                if let Some(mut fit) = previous.take() {
                    fit.cross_evals = cross_evals;
                    return Ok(fit);
                }
                // No floor is quoted: the survey's seeds join the first sweep as pivots, so
                // it can need far more than one evaluation per node.
                return Err(Error::param(
                    "max_evals",
                    format!(
                        "the evaluation budget ({} evaluations) ran out before the first sweep \
                         of the cross finished, so there is no model: raise it, or leave it \
                         unlimited",
                        cross_params.max_evals
                    ),
                ));
            }
            let check = if params.check_samples == 0 || report.stop == StopReason::Observer {
                None
            } else {
                let seed = params.cross.seed.wrapping_add(rounds as u64);
                cross_evals += params.check_samples;
                Some(check_model(
                    &tt,
                    coarse,
                    &density,
                    params.check_samples,
                    seed,
                )?)
            };
            // A rerun adds pivots where the model is wrong, which helps a cross that stopped
            // short of its rank cap; one that hit the cap or the budget cannot do better.
            let capped =
                tt.max_rank() >= cross_params.max_rank || report.stop == StopReason::MaxEvals;
            let (err, idx) = match check {
                Some((err, idx))
                    if !(err <= params.tolerance || rounds >= params.max_rounds || capped) =>
                {
                    (err, idx)
                }
                other => {
                    return Ok(Fit {
                        model_error: other.map_or(f64::NAN, |c| c.0),
                        rounds,
                        cross_evals,
                        resolved,
                        notes,
                        tt,
                        report,
                    })
                }
            };
            debug_assert!(err > params.tolerance);
            // Where the model is wrong and the mass is: validate there, pivot there, and go
            // on from the pivots reached.
            for row in idx.chunks_exact(d) {
                cross_params.extra_validation.push(row.to_vec());
                if !cross_params.init_pivots.iter().any(|p| p == row) {
                    cross_params.init_pivots.push(row.to_vec());
                }
            }
            cross_params.warm_start = Some(WarmStart::Pivots(report.pivots.clone()));
            cross_params.max_evals = cross_params.max_evals.saturating_sub(report.evals).max(1);
            previous = Some(Fit {
                tt,
                report,
                model_error: err,
                rounds,
                cross_evals,
                resolved: resolved.clone(),
                notes: notes.clone(),
            });
        }
    }
}
