//! The cumulative average time over repeated resets (thesis Figure 3.6): the set-up of
//! [`compare`](super::compare()), with every run making several attempts in a row.

use super::compare::{CompareParams, Setup};
use super::{Stepper, Target};
use crate::error::{Error, Result};
use serde::Serialize;

/// Parameters of [`cumulative_curves`].
#[derive(Clone, Debug)]
pub struct CurveParams {
    /// The setup (mixtures, trials, speed, limit per attempt, strategies...).
    pub base: CompareParams,
    /// Attempts per run (the x axis of Figure 3.6).
    pub attempts: usize,
    /// Redraw the target after each hit (false: the thesis's Figure 3.6, the same target).
    pub resample_target: bool,
}

/// One strategy's curve of Figure 3.6.
#[derive(Clone, Debug, Serialize)]
pub struct Curve {
    /// [`StrategyKind::name`](super::StrategyKind::name).
    pub strategy: String,
    /// `mean[c - 1]`: the mean of `T_c / c` (cumulative time to the `c`-th hit over `c`) over
    /// the runs whose first `c` attempts all hit (the thesis's "successful attempts").
    pub mean: Vec<f64>,
    /// `runs[c - 1]`: how many runs hit in each of their first `c` attempts.
    pub runs: Vec<usize>,
    /// `mean_censored[c - 1]`: the mean over *all* runs of the cumulative time of the first
    /// `c` attempts over `c`, a failed attempt counted as the time limit (no survivor bias:
    /// `mean` drops the runs with hard targets as they fail, which alone lowers it).
    pub mean_censored: Vec<f64>,
    /// Per run (in order `gmm * trials + trial`), the hit time of each attempt (`None`: the
    /// time limit passed, after which the system was put back at the start as after a hit).
    pub times: Vec<Vec<Option<f64>>>,
}

/// What [`cumulative_curves`] returns.
#[derive(Clone, Debug, Serialize)]
pub struct CurveReport {
    /// Dimension.
    pub dim: usize,
    /// Runs per strategy (`gmms * trials`).
    pub total_runs: usize,
    /// One curve per strategy that ran.
    pub curves: Vec<Curve>,
    /// Mean over runs of the straight-line time from the start to the boundary of the run's
    /// first target, `max(|c - x_0| - R, 0) / speed`: the value that the thesis says the
    /// ergodic curve converges to ("the time it takes to go from the initial state directly
    /// to the target").
    pub direct_time: f64,
}

/// The cumulative average time over repeated resets (Figure 3.6).
///
/// Each run (one per `(gmm, trial)`) resets the strategy once, then makes `attempts` attempts:
/// start at the start state, explore until the target is hit or `time_limit` passes, record
/// the time, put the system back at the start and [`Strategy::restart`](super::Strategy::restart) the
/// strategy (thesis 3.6.1: "as soon as the system reaches the boundary of the target region,
/// we re-initialize it to the initial state") and, with `resample_target`, draw a new target.
///
/// `restart` keeps what a strategy has learnt and nothing else: the ergodic controller keeps
/// its time-averaged statistics (so it knows that it never got inside the target: every
/// attempt ended on its boundary), a path strategy starts its path over and a sampler draws a
/// new sample. Keeping a path's place or a sampler's waypoint instead would send them
/// straight back to the target (the waypoint after a hit is next to the target), a memory of
/// the target that they do not have. The first attempt of every run is the trial of
/// [`compare`](super::compare()) with the same `(gmm, trial)`: `mean[0]` is
/// [`StrategyRecord::mean_time`](super::StrategyRecord::mean_time).
///
/// # Errors
/// As [`compare`](super::compare()), and [`Error::InvalidParam`] for `attempts = 0`.
pub fn cumulative_curves(p: &CurveParams) -> Result<CurveReport> {
    if p.attempts == 0 {
        return Err(Error::param("attempts", "must be at least 1"));
    }
    let b = &p.base;
    let s = Setup::new(b)?;
    let runs = s.per_strategy(|pair, kind| {
        let (mut target, mut rng) = s.target(pair);
        let mut strategy = s.strategy(kind, pair)?;
        strategy.reset(&s.start);
        let mut stepper = Stepper::new(b.dim);
        let mut state = s.start.clone();
        let mut hits = Vec::with_capacity(p.attempts);
        for c in 0..p.attempts {
            if c > 0 {
                strategy.restart(&s.start);
            }
            state.copy_from_slice(&s.start);
            hits.push(stepper.run_until_hit(
                strategy.as_mut(),
                &mut state,
                &target,
                &s.sim,
                b.time_limit,
            ));
            if p.resample_target {
                target = Target::sample(&s.prepared[pair.0].gmm, s.radius, &mut rng);
            }
        }
        Ok(hits)
    })?;
    let curves = s
        .kinds
        .iter()
        .zip(runs)
        .map(|(k, times)| {
            let (mean, runs, mean_censored) = cumulative_means(&times, b.time_limit);
            Curve {
                strategy: k.name().to_string(),
                mean,
                runs,
                mean_censored,
                times,
            }
        })
        .collect();
    let direct_time = s
        .pairs
        .iter()
        .map(|&pair| {
            let (target, _) = s.target(pair);
            (super::dist2(&target.center, &s.start).sqrt() - s.radius).max(0.0) / b.speed
        })
        .sum::<f64>()
        / s.pairs.len() as f64;
    Ok(CurveReport {
        dim: b.dim,
        total_runs: s.pairs.len(),
        curves,
        direct_time,
    })
}

/// `(mean, runs, mean_censored)` of [`Curve`] from the attempt times of every run (all of
/// the same length), summed in run order.
pub(crate) fn cumulative_means(
    times: &[Vec<Option<f64>>],
    limit: f64,
) -> (Vec<f64>, Vec<usize>, Vec<f64>) {
    let attempts = times.first().map_or(0, Vec::len);
    let mut sum = vec![0.0; attempts];
    let mut cnt = vec![0usize; attempts];
    let mut censored = vec![0.0; attempts];
    for r in times {
        let (mut total, mut all_hit) = (0.0, true);
        for (c, t) in r.iter().enumerate() {
            all_hit &= t.is_some();
            total += t.unwrap_or(limit);
            censored[c] += total / (c + 1) as f64;
            if all_hit {
                sum[c] += total / (c + 1) as f64;
                cnt[c] += 1;
            }
        }
    }
    let len = cnt.iter().take_while(|&&n| n > 0).count();
    let mean = (0..len).map(|c| sum[c] / cnt[c] as f64).collect();
    cnt.truncate(len);
    censored.iter_mut().for_each(|v| *v /= times.len() as f64);
    (mean, cnt, censored)
}
