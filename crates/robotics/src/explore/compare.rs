//! The exploration comparison of Table 3.2 ([`compare`]), and the set-up it shares with the
//! curves of Figure 3.6 ([`super::curves`]).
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
use super::{default_start, target_radius, SimParams, Strategy, Target};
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

/// Parameters of [`compare`] and [`cumulative_curves`](super::cumulative_curves).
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

/// What [`compare`] and [`cumulative_curves`](super::cumulative_curves) share: the strategies that apply, the mixtures
/// prepared once, the target radius, the start, the simulation, and the `(gmm, trial)` pairs
/// with their random streams. Both draw the targets and seed the strategies here, so the
/// first attempt of every run of the curves is the trial of the comparison with that pair.
pub(crate) struct Setup<'a> {
    p: &'a CompareParams,
    pub(crate) kinds: Vec<StrategyKind>,
    pub(crate) prepared: Vec<PreparedGmm>,
    pub(crate) radius: f64,
    pub(crate) start: Vec<f64>,
    pub(crate) sim: SimParams,
    /// `(gmm, trial)` in report order `gmm * trials + trial`.
    pub(crate) pairs: Vec<(usize, usize)>,
}

impl<'a> Setup<'a> {
    pub(crate) fn new(p: &'a CompareParams) -> Result<Self> {
        let kinds = p.validate()?;
        let prepared = prepare(p, &kinds)?;
        Ok(Setup {
            radius: target_radius(p.dim, p.target_fraction),
            start: p.start(),
            sim: p.sim(),
            pairs: (0..p.gmms)
                .flat_map(|g| (0..p.trials).map(move |t| (g, t)))
                .collect(),
            p,
            kinds,
            prepared,
        })
    }

    /// The target of pair `(g, t)`, and the rest of its stream for redrawing it.
    pub(crate) fn target(&self, (g, t): (usize, usize)) -> (Target, ChaCha8Rng) {
        let prep = &self.prepared[g];
        let mut rng = ChaCha8Rng::seed_from_u64(mix(self.p.seed, &[g as u64, t as u64, 1]));
        let target = Target::sample(&prep.gmm, self.radius, &mut rng);
        (target, rng)
    }

    /// A fresh strategy `kind` for pair `(g, t)`, with that pair's seed.
    pub(crate) fn strategy(
        &self,
        kind: StrategyKind,
        (g, t): (usize, usize),
    ) -> Result<Box<dyn Strategy>> {
        let seed = mix(self.p.seed, &[g as u64, t as u64, 2]);
        make_strategy(kind, &self.prepared[g], self.p, &self.start, seed)
    }

    /// `run(pair, kind)` for every pair (in parallel) and strategy; per strategy, the results
    /// in pair order.
    pub(crate) fn per_strategy<T: Send>(
        &self,
        run: impl Fn((usize, usize), StrategyKind) -> Result<T> + Sync,
    ) -> Result<Vec<Vec<T>>> {
        let rows: Vec<Vec<T>> = self
            .pairs
            .par_iter()
            .map(|&pair| self.kinds.iter().map(|&k| run(pair, k)).collect())
            .collect::<Result<_>>()?;
        let mut columns: Vec<Vec<T>> = self.kinds.iter().map(|_| Vec::new()).collect();
        for row in rows {
            for (column, v) in columns.iter_mut().zip(row) {
                column.push(v);
            }
        }
        Ok(columns)
    }
}

/// Runs the comparison of Table 3.2 (see the module docs).
///
/// # Errors
/// [`Error::InvalidParam`] for bad parameters (dimension outside 1..=15, zero counts, a
/// non-positive speed, step or limit, a start outside the box, no applicable strategy); errors
/// of the ergodic controller's pre-processing.
pub fn compare(p: &CompareParams) -> Result<CompareReport> {
    let s = Setup::new(p)?;
    let times = s.per_strategy(|pair, kind| {
        let (target, _) = s.target(pair);
        let mut strategy = s.strategy(kind, pair)?;
        Ok(super::run_trial(
            strategy.as_mut(),
            &s.start,
            &target,
            &s.sim,
        ))
    })?;
    let records = s
        .kinds
        .iter()
        .zip(times)
        .map(|(k, times)| record(k.name(), times, p.time_limit))
        .collect();
    Ok(CompareReport {
        dim: p.dim,
        gmms: p.gmms,
        trials: p.trials,
        target_radius: s.radius,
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
