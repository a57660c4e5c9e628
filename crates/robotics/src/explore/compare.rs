//! The exploration comparison: Table 3.2 ([`compare`]) and Figure 3.6 ([`cumulative_curves`]).
//!
//! For `gmms` random mixtures ([`Gmm::random_exploration`]: `components` equally weighted
//! isotropic Gaussians of variance `variance`, means uniform in the box) and `trials` targets per
//! mixture, every strategy runs one attempt from the same start. The `(gmm, trial)` pairs run
//! in parallel with rayon; every random stream is seeded from `(seed, gmm, trial)`, so the
//! report is the same with any number of threads.
//!
//! Success rate = successes / trials (a fraction in `[0, 1]`); mean time = the mean of the
//! hit times over the *successful* trials only (as in the thesis's Table 3.2), `None` when
//! none succeeded; `mean_time_censored` also counts every failure as `time_limit` (a lower
//! bound on the true mean that does not favour strategies that fail on hard targets).

use super::ergodic::{ErgodicPrepared, ErgodicStrategyParams};
use super::strategies::{coverage_pitch, PathStrategy, SamplingStrategy, DEFAULT_SPIRAL_STDS};
use super::{default_start, target_radius, SimParams, Stepper, Strategy, Target};
use crate::error::{Error, Result};
use crate::gmm::Gmm;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;
use std::fmt;

/// The strategies of thesis 3.6.1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum StrategyKind {
    /// Strategy 1: ergodic exploration with the TT controller.
    Ergodic,
    /// Strategy 2: tracking GMM samples in turn.
    Sampling,
    /// Strategy 3: Archimedean (2-D) / cylindrical (3-D) spiral.
    Spiral,
    /// Strategy 4: a mixture of ellipsoidal spirals, one per component.
    EllipsoidalSpirals,
}

impl StrategyKind {
    /// All four, in the thesis's order.
    pub const ALL: [StrategyKind; 4] = [
        StrategyKind::Ergodic,
        StrategyKind::Sampling,
        StrategyKind::Spiral,
        StrategyKind::EllipsoidalSpirals,
    ];
    /// Short name used in tables and JSON.
    pub fn name(self) -> &'static str {
        match self {
            StrategyKind::Ergodic => "ergodic",
            StrategyKind::Sampling => "sampling",
            StrategyKind::Spiral => "spiral",
            StrategyKind::EllipsoidalSpirals => "ellipsoidal-spirals",
        }
    }
    /// Whether the strategy exists in `dim` dimensions (spirals only in 2-D and 3-D).
    pub fn applies(self, dim: usize) -> bool {
        match self {
            StrategyKind::Spiral | StrategyKind::EllipsoidalSpirals => dim == 2 || dim == 3,
            _ => true,
        }
    }
}

/// Parameters of [`compare`] and [`cumulative_curves`].
#[derive(Clone, Debug)]
pub struct CompareParams {
    /// Dimension of the box (1..=15).
    pub dim: usize,
    /// Number of random mixtures (thesis: 10).
    pub gmms: usize,
    /// Targets per mixture (thesis: 10).
    pub trials: usize,
    /// Seed of everything random.
    pub seed: u64,
    /// Time limit of one attempt, seconds (thesis: 1000).
    pub time_limit: f64,
    /// Speed (thesis: 0.1).
    pub speed: f64,
    /// Euler step, seconds.
    pub dt: f64,
    /// Components per mixture (thesis: 6).
    pub components: usize,
    /// Variance of each component (thesis: 0.01).
    pub variance: f64,
    /// Target volume as a fraction of the box (thesis: 0.005).
    pub target_fraction: f64,
    /// Strategies to run; those that do not apply in `dim` are skipped.
    pub strategies: Vec<StrategyKind>,
    /// Start state; `None` for [`default_start`].
    pub start: Option<Vec<f64>>,
    /// Settings of the ergodic controller.
    pub ergodic: ErgodicStrategyParams,
    /// The target radius that the spirals' pitch is chosen for, as a multiple of the true
    /// radius ([`coverage_pitch`]): 1 tunes them to the target (what the thesis calls
    /// "optimally choosing the spiral parameters"); 0.5 and 2 misjudge it by a factor of two
    /// (a denser, slower sweep; a sparser one with gaps wider than the target).
    pub spiral_radius_factor: f64,
}

impl CompareParams {
    /// The thesis's setup in `dim` dimensions (10 x 10, 1000 s, speed 0.1, 6 components of
    /// variance 0.01, 0.5% targets, all strategies that apply).
    pub fn thesis(dim: usize) -> Self {
        CompareParams {
            dim,
            gmms: 10,
            trials: 10,
            seed: 0,
            time_limit: super::DEFAULT_TIME_LIMIT,
            speed: super::DEFAULT_SPEED,
            dt: super::DEFAULT_DT,
            components: 6,
            variance: 0.01,
            target_fraction: super::DEFAULT_TARGET_FRACTION,
            strategies: StrategyKind::ALL.to_vec(),
            start: None,
            ergodic: ErgodicStrategyParams::default(),
            spiral_radius_factor: 1.0,
        }
    }
    fn sim(&self) -> SimParams {
        SimParams {
            speed: self.speed,
            dt: self.dt,
            time_limit: self.time_limit,
        }
    }
    fn validate(&self) -> Result<Vec<StrategyKind>> {
        if !(1..=15).contains(&self.dim) {
            return Err(Error::param(
                "dim",
                format!("must be in 1..=15, got {}", self.dim),
            ));
        }
        if self.gmms == 0 || self.trials == 0 {
            return Err(Error::param("gmms/trials", "both must be at least 1"));
        }
        if !(self.target_fraction > 0.0 && self.target_fraction < 1.0) {
            return Err(Error::param(
                "target_fraction",
                format!("must be in (0, 1), got {}", self.target_fraction),
            ));
        }
        self.sim().validate()?;
        let f = self.spiral_radius_factor;
        if !(f.is_finite() && f > 0.0) {
            return Err(Error::param(
                "spiral_radius_factor",
                format!("must be positive and finite, got {f}"),
            ));
        }
        if let Some(s) = &self.start {
            if s.len() != self.dim || !super::in_unit_box(s) {
                return Err(Error::param(
                    "start",
                    format!("must be a point of the {}-D unit box, got {s:?}", self.dim),
                ));
            }
        }
        let kinds: Vec<StrategyKind> = self
            .strategies
            .iter()
            .copied()
            .filter(|k| k.applies(self.dim))
            .collect();
        if kinds.is_empty() {
            return Err(Error::param(
                "strategies",
                "none of them applies in this dimension",
            ));
        }
        let spirals = kinds
            .iter()
            .any(|k| matches!(k, StrategyKind::Spiral | StrategyKind::EllipsoidalSpirals));
        if spirals {
            // A path of the unit box at spacing `pitch / 2` along turns `pitch` apart holds
            // about `2 / pitch^d` waypoints (a mixture of ellipsoidal spirals about as many);
            // refuse before allocating them per trial.
            let pitch = self.spiral_pitch();
            let points = 2.0 / pitch.powi(self.dim as i32);
            if points > MAX_PATH_POINTS {
                return Err(Error::param(
                    "spiral_radius_factor",
                    format!(
                        "a spiral pitch of {pitch:.3e} needs about {points:.1e} waypoints, \
                         more than {MAX_PATH_POINTS:.0e}: raise spiral_radius_factor or \
                         target_fraction"
                    ),
                ));
            }
        }
        Ok(kinds)
    }
    /// The spirals' turn spacing: [`coverage_pitch`] for `spiral_radius_factor` times the
    /// target radius.
    pub fn spiral_pitch(&self) -> f64 {
        coverage_pitch(
            self.dim,
            self.spiral_radius_factor * target_radius(self.dim, self.target_fraction),
        )
    }
    fn start(&self) -> Vec<f64> {
        self.start
            .clone()
            .unwrap_or_else(|| default_start(self.dim))
    }
}

/// Most waypoints a spiral may have, estimated as `2 / pitch^d` (`3 * 8` bytes each in 3-D:
/// 24 MB per trial at the cap; the thesis's setups need under 10^4).
pub const MAX_PATH_POINTS: f64 = 1e6;

/// One strategy's row of Table 3.2.
#[derive(Clone, Debug, Serialize)]
pub struct StrategyRecord {
    /// [`StrategyKind::name`].
    pub strategy: String,
    /// Trials run (`gmms * trials`).
    pub trials: usize,
    /// Trials that reached the target.
    pub successes: usize,
    /// `successes / trials`.
    pub success_rate: f64,
    /// Mean time to the target over the successful trials (seconds), `None` if none.
    pub mean_time: Option<f64>,
    /// Mean time with failures counted as the time limit.
    pub mean_time_censored: f64,
    /// Hit time per `(gmm, trial)` in order `gmm * trials + trial` (`None`: not reached).
    pub times: Vec<Option<f64>>,
}

/// What [`compare`] returns.
#[derive(Clone, Debug, Serialize)]
pub struct CompareReport {
    /// Dimension.
    pub dim: usize,
    /// Mixtures.
    pub gmms: usize,
    /// Trials per mixture.
    pub trials: usize,
    /// Target radius used.
    pub target_radius: f64,
    /// Time limit, seconds.
    pub time_limit: f64,
    /// One record per strategy that ran.
    pub records: Vec<StrategyRecord>,
}

impl fmt::Display for CompareReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}-D: {} GMMs x {} trials, target radius {:.4}, limit {} s",
            self.dim, self.gmms, self.trials, self.target_radius, self.time_limit
        )?;
        writeln!(
            f,
            "{:<22} {:>7} {:>9} {:>8} {:>14} {:>14}",
            "strategy", "trials", "successes", "rate", "mean time (s)", "censored (s)"
        )?;
        for r in &self.records {
            let mt = r.mean_time.map_or("-".to_string(), |t| format!("{t:.1}"));
            writeln!(
                f,
                "{:<22} {:>7} {:>9} {:>8.2} {:>14} {:>14.1}",
                r.strategy, r.trials, r.successes, r.success_rate, mt, r.mean_time_censored
            )?;
        }
        Ok(())
    }
}

/// A 64-bit mix of a seed and indices (SplitMix64 finalizer), so nearby indices get unrelated
/// streams.
pub(crate) fn mix(seed: u64, parts: &[u64]) -> u64 {
    let mut z = seed;
    for &p in parts {
        z = z.wrapping_add(p.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
    }
    z
}

/// Everything a strategy needs that is computed once per mixture.
pub(crate) struct PreparedGmm {
    pub(crate) gmm: Gmm,
    ergodic: Option<ErgodicPrepared>,
}

fn prepare(p: &CompareParams, kinds: &[StrategyKind]) -> Result<Vec<PreparedGmm>> {
    (0..p.gmms)
        .into_par_iter()
        .map(|g| {
            let gmm =
                Gmm::random_exploration(p.dim, p.components, p.variance, mix(p.seed, &[g as u64]))?;
            let ergodic = if kinds.contains(&StrategyKind::Ergodic) {
                Some(ErgodicPrepared::new(&gmm, &p.ergodic, p.speed, p.dt)?)
            } else {
                None
            };
            Ok(PreparedGmm { gmm, ergodic })
        })
        .collect()
}

fn make_strategy(
    kind: StrategyKind,
    prep: &PreparedGmm,
    p: &CompareParams,
    start: &[f64],
    seed: u64,
) -> Result<Box<dyn Strategy>> {
    let pitch = p.spiral_pitch();
    let none = || Error::param("strategies", format!("{} does not apply here", kind.name()));
    Ok(match kind {
        StrategyKind::Ergodic => prep.ergodic.as_ref().ok_or_else(none)?.strategy()?,
        StrategyKind::Sampling => {
            Box::new(SamplingStrategy::new(prep.gmm.clone(), p.speed, p.dt, seed))
        }
        StrategyKind::Spiral => {
            Box::new(PathStrategy::spiral(start, pitch, p.speed, p.dt).ok_or_else(none)?)
        }
        StrategyKind::EllipsoidalSpirals => Box::new(
            PathStrategy::ellipsoidal_spirals(&prep.gmm, pitch, DEFAULT_SPIRAL_STDS, p.speed, p.dt)
                .ok_or_else(none)?,
        ),
    })
}

/// Runs the comparison of Table 3.2 (see the module docs).
///
/// # Errors
/// [`Error::InvalidParam`] for bad parameters (dimension outside 1..=15, zero counts, a
/// non-positive speed, step or limit, a start outside the box, no applicable strategy); errors
/// of the ergodic controller's pre-processing.
pub fn compare(p: &CompareParams) -> Result<CompareReport> {
    let kinds = p.validate()?;
    let prepared = prepare(p, &kinds)?;
    let radius = target_radius(p.dim, p.target_fraction);
    let start = p.start();
    let sim = p.sim();
    let pairs: Vec<(usize, usize)> = (0..p.gmms)
        .flat_map(|g| (0..p.trials).map(move |t| (g, t)))
        .collect();
    let rows: Vec<Vec<Option<f64>>> = pairs
        .par_iter()
        .map(|&(g, t)| {
            let prep = &prepared[g];
            let mut rng = ChaCha8Rng::seed_from_u64(mix(p.seed, &[g as u64, t as u64, 1]));
            let target = Target::sample(&prep.gmm, radius, &mut rng);
            let seed = mix(p.seed, &[g as u64, t as u64, 2]);
            kinds
                .iter()
                .map(|&k| {
                    let mut s = make_strategy(k, prep, p, &start, seed)?;
                    Ok(super::run_trial(s.as_mut(), &start, &target, &sim))
                })
                .collect::<Result<Vec<_>>>()
        })
        .collect::<Result<_>>()?;
    let records = kinds
        .iter()
        .enumerate()
        .map(|(j, k)| {
            let times: Vec<Option<f64>> = rows.iter().map(|r| r[j]).collect();
            record(k.name(), times, p.time_limit)
        })
        .collect();
    Ok(CompareReport {
        dim: p.dim,
        gmms: p.gmms,
        trials: p.trials,
        target_radius: radius,
        time_limit: p.time_limit,
        records,
    })
}

pub(crate) fn record(name: &str, times: Vec<Option<f64>>, limit: f64) -> StrategyRecord {
    let ok: Vec<f64> = times.iter().flatten().copied().collect();
    let n = times.len();
    StrategyRecord {
        strategy: name.to_string(),
        trials: n,
        successes: ok.len(),
        success_rate: ok.len() as f64 / n as f64,
        mean_time: (!ok.is_empty()).then(|| ok.iter().sum::<f64>() / ok.len() as f64),
        mean_time_censored: times.iter().map(|t| t.unwrap_or(limit)).sum::<f64>() / n as f64,
        times,
    }
}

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
    /// [`StrategyKind::name`].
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
/// the time, put the system back at the start and [`Strategy::restart`] the
/// strategy (thesis 3.6.1: "as soon as the system reaches the boundary of the target region,
/// we re-initialize it to the initial state") and, with `resample_target`, draw a new target.
///
/// `restart` keeps what a strategy has learnt and nothing else: the ergodic controller keeps
/// its time-averaged statistics (so it knows that it never got inside the target: every
/// attempt ended on its boundary), a path strategy starts its path over and a sampler draws a
/// new sample. Keeping a path's place or a sampler's waypoint instead would send them
/// straight back to the target (the waypoint after a hit is next to the target), a memory of
/// the target that they do not have. The first attempt of every run is the trial of
/// [`compare`] with the same `(gmm, trial)`: `mean[0]` is [`StrategyRecord::mean_time`].
///
/// # Errors
/// As [`compare`], and [`Error::InvalidParam`] for `attempts = 0`.
pub fn cumulative_curves(p: &CurveParams) -> Result<CurveReport> {
    if p.attempts == 0 {
        return Err(Error::param("attempts", "must be at least 1"));
    }
    let b = &p.base;
    let kinds = b.validate()?;
    let prepared = prepare(b, &kinds)?;
    let radius = target_radius(b.dim, b.target_fraction);
    let start = b.start();
    let sim = b.sim();
    let pairs: Vec<(usize, usize)> = (0..b.gmms)
        .flat_map(|g| (0..b.trials).map(move |t| (g, t)))
        .collect();
    let runs: Vec<Vec<Vec<Option<f64>>>> = pairs
        .par_iter()
        .map(|&(g, t)| {
            let prep = &prepared[g];
            let seed = mix(b.seed, &[g as u64, t as u64, 2]);
            kinds
                .iter()
                .map(|&k| {
                    let mut rng = ChaCha8Rng::seed_from_u64(mix(b.seed, &[g as u64, t as u64, 1]));
                    let mut target = Target::sample(&prep.gmm, radius, &mut rng);
                    let mut s = make_strategy(k, prep, b, &start, seed)?;
                    s.reset(&start);
                    let mut stepper = Stepper::new(b.dim);
                    let mut state = start.clone();
                    let mut hits = Vec::with_capacity(p.attempts);
                    for c in 0..p.attempts {
                        if c > 0 {
                            s.restart(&start);
                        }
                        state.copy_from_slice(&start);
                        hits.push(stepper.run_until_hit(
                            s.as_mut(),
                            &mut state,
                            &target,
                            &sim,
                            b.time_limit,
                        ));
                        if p.resample_target {
                            target = Target::sample(&prep.gmm, radius, &mut rng);
                        }
                    }
                    Ok(hits)
                })
                .collect::<Result<Vec<_>>>()
        })
        .collect::<Result<_>>()?;
    let curves = kinds
        .iter()
        .enumerate()
        .map(|(j, k)| {
            let times: Vec<Vec<Option<f64>>> = runs.iter().map(|r| r[j].clone()).collect();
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
    let direct_time = pairs
        .iter()
        .map(|&(g, t)| {
            let mut rng = ChaCha8Rng::seed_from_u64(mix(b.seed, &[g as u64, t as u64, 1]));
            let target = Target::sample(&prepared[g].gmm, radius, &mut rng);
            (super::dist2(&target.center, &start).sqrt() - radius).max(0.0) / b.speed
        })
        .sum::<f64>()
        / pairs.len() as f64;
    Ok(CurveReport {
        dim: b.dim,
        total_runs: pairs.len(),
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
