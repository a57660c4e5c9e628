//! Parameters of [`super::cross`], their defaults and their validation.

use super::{Method, Pivots};
use crate::error::{Error, Result};
use crate::memory;
use crate::tt::TensorTrain;

/// Default target relative validation error.
pub const DEFAULT_TOLERANCE: f64 = 1e-6;
/// Largest number of axes [`super::cross`] accepts: the nested index sets store every prefix
/// and suffix explicitly, `O(d^2 r)` integers (about 300 MB at `d = 4096`, `r = 1`).
pub const MAX_NDIM: usize = 4096;
/// Default rank cap.
pub const DEFAULT_MAX_RANK: usize = 64;
/// Default cap on sweeps (each sweep is one pass in one direction).
pub const DEFAULT_MAX_SWEEPS: usize = 40;
/// Default validation-set size.
pub const DEFAULT_VALIDATION_SIZE: usize = 256;
/// Default random extra indices per bond and sweep in the one-site method.
pub const DEFAULT_KICK_RANK: usize = 2;
/// Default stall threshold: relative change of the TT between sweeps (on the validation set)
/// below which further sweeps are deemed useless. Far below any useful tolerance, above the
/// rounding level of a TT rebuilt from the same pivots.
pub const DEFAULT_STALL_TOLERANCE: f64 = 1e-11;
/// Default stall window: stop as stalled when the best validation error of the last this
/// many sweeps is not 10% below the best before them.
pub const DEFAULT_STALL_SWEEPS: usize = 6;
/// Default number of worst points from which the global pivot search starts its local search.
pub const DEFAULT_SEARCH_STARTS: usize = 2;
/// Default number of starting pivots: the validation points of largest `|f|`. Starting from
/// several points lets the ranks reach their final size in fewer sweeps (each sweep raises a
/// rank by at most `kick_rank`) and seeds the index sets in several regions of the domain.
/// Measured on the peer-comparison problems (`docs/PERFORMANCE.md`): 10-D Rosenbrock density
/// to 2e-8 in 69k evaluations with 8 starting pivots against 97k with 1; 30-D mixture 89k
/// against 87k; a rank-2 sum of sines 11k against 3.6k. Used by [`Method::OneSite`];
/// [`Method::TwoSite`] starts from one pivot, since it can raise each rank by up to `n` per
/// sweep and its supercores cost `r^2 n^2` evaluations.
pub const DEFAULT_START_PIVOTS: usize = 8;
/// [`CrossParams::kick_rank`] may be up to `max(max_rank, MIN_KICK_CAP)`.
pub const MIN_KICK_CAP: usize = 16;
/// Default number of extra random candidates the global pivot search evaluates per sweep.
pub const DEFAULT_SEARCH_CANDIDATES: usize = 0;

/// Parameters of [`super::cross`]; validated before the first evaluation.
///
/// Build with [`Default`] and the chaining setters:
/// ```
/// use tensortrain::cross::{CrossParams, Method};
/// let p = CrossParams::default().tolerance(1e-4).max_rank(20).method(Method::OneSite).seed(7);
/// assert_eq!(p.max_rank, 20);
/// ```
#[derive(Clone, Debug)]
pub struct CrossParams {
    /// Target relative error on the held-out validation set (finite, `> 0`).
    pub tolerance: f64,
    /// Largest allowed TT rank (`>= 1`).
    pub max_rank: usize,
    /// Largest number of sweeps (`>= 1`); a sweep is one pass over the bonds in one direction.
    pub max_sweeps: usize,
    /// Hard budget of distinct function evaluations, validation set included (`>= 1`;
    /// `usize::MAX` for none).
    pub max_evals: usize,
    /// Sweep scheme.
    pub method: Method,
    /// Seed for all random choices.
    pub seed: u64,
    /// Optional initial pivots (multi-indices known to matter), each of length `d` and in range.
    /// Empty: start from the `start_pivots` validation points of largest `|f|`.
    pub init_pivots: Vec<Vec<usize>>,
    /// Extra validation multi-indices, added to the random validation set (each of length
    /// `d`, in range). Give points in the region that matters when the function is
    /// negligible almost everywhere (a peaked density): a random validation set then sees
    /// only zeros and would report convergence of the zero TT.
    pub extra_validation: Vec<Vec<usize>>,
    /// Number of starting pivots taken from the validation set when `init_pivots` is empty
    /// (`>= 1`); `None`: [`DEFAULT_START_PIVOTS`] for [`Method::OneSite`], 1 for
    /// [`Method::TwoSite`].
    pub start_pivots: Option<usize>,
    /// Size of the seeded random validation set (`>= 1`; capped at `max_evals / 2`).
    pub validation_size: usize,
    /// Random extra indices per bond and sweep ([`Method::OneSite`] only), at most
    /// `max(max_rank, `[`MIN_KICK_CAP`]`)`.
    pub kick_rank: usize,
    /// Stall threshold on the relative change between successive TTs (`>= 0`).
    pub stall_tolerance: f64,
    /// Stall window in sweeps (`>= 1`): stalled when the last `stall_sweeps` sweeps did not
    /// improve the best validation error by 10% and the search added no pivot.
    pub stall_sweeps: usize,
    /// Relative singular-value threshold for the rank of each sampled unfolding (`>= 0`);
    /// `None`: `tolerance / (2 (d - 1))`. The TT-SVD rule `tolerance / sqrt(d - 1)` bounds the
    /// error of the sampled matrices only; measured on the 10-D Rosenbrock density it left
    /// the ranks one short of the tolerance, a factor `2 sqrt(d - 1)` smaller did not.
    pub rank_tolerance: Option<f64>,
    /// Global pivot search: worst validation points from which a coordinate-wise local
    /// search starts after each unconverged sweep (0 disables the search).
    pub search_starts: usize,
    /// Global pivot search: extra random candidates evaluated per sweep.
    pub search_candidates: usize,
    /// Start from these index sets or from the skeleton of this TT instead of the
    /// validation points ([`WarmStart`]); `init_pivots`, if any, are added to them.
    pub warm_start: Option<WarmStart>,
    /// Memory budget in bytes for the run: the cache of computed values (evicted, see
    /// [`crate::func::Cached`], when it fills half of it) and every sampled matrix (checked
    /// before it is built: a matrix that does not fit is an [`Error::TooLarge`]). `None`: the
    /// process-wide [`memory::limit`].
    pub max_memory: Option<usize>,
}

/// Where a cross run starts (see [`Pivots`]).
#[derive(Clone, Debug)]
pub enum WarmStart {
    /// The final index sets of an earlier run ([`super::CrossReport::pivots`]).
    Pivots(Pivots),
    /// A TT close to the function (the result of an earlier, related run): its skeleton
    /// pivots, [`Pivots::from_tt`].
    Tt(TensorTrain),
}

impl CrossParams {
    /// The number of starting pivots in effect (see [`CrossParams::start_pivots`]).
    pub fn effective_start_pivots(&self) -> usize {
        self.start_pivots.unwrap_or(match self.method {
            Method::OneSite => DEFAULT_START_PIVOTS,
            Method::TwoSite => 1,
        })
    }
}

impl Default for CrossParams {
    fn default() -> Self {
        CrossParams {
            tolerance: DEFAULT_TOLERANCE,
            max_rank: DEFAULT_MAX_RANK,
            max_sweeps: DEFAULT_MAX_SWEEPS,
            max_evals: usize::MAX,
            method: Method::default(),
            seed: 0,
            init_pivots: Vec::new(),
            extra_validation: Vec::new(),
            start_pivots: None,
            validation_size: DEFAULT_VALIDATION_SIZE,
            kick_rank: DEFAULT_KICK_RANK,
            stall_tolerance: DEFAULT_STALL_TOLERANCE,
            stall_sweeps: DEFAULT_STALL_SWEEPS,
            rank_tolerance: None,
            search_starts: DEFAULT_SEARCH_STARTS,
            search_candidates: DEFAULT_SEARCH_CANDIDATES,
            warm_start: None,
            max_memory: None,
        }
    }
}

impl CrossParams {
    /// The memory budget in effect: [`CrossParams::max_memory`] or the process-wide limit.
    pub fn memory_budget(&self) -> usize {
        self.max_memory.unwrap_or_else(memory::limit)
    }

    /// Check every parameter against the modes of the function.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] naming the parameter and its allowed range.
    pub fn validate(&self, modes: &[usize]) -> Result<()> {
        let d = modes.len();
        if d == 0 {
            return Err(Error::shape("cross needs a function of at least one index"));
        }
        if let Some(k) = modes.iter().position(|&n| n == 0) {
            return Err(Error::shape(format!("mode {k} has size 0")));
        }
        if d > MAX_NDIM {
            return Err(Error::param(
                "dim",
                format!(
                    "cross supports up to {MAX_NDIM} axes (its index sets hold O(d^2 r) \
                     entries), got {d}"
                ),
            ));
        }
        if !(self.tolerance > 0.0 && self.tolerance.is_finite()) {
            return Err(Error::param(
                "tolerance",
                format!("must be finite and > 0, got {}", self.tolerance),
            ));
        }
        for (name, v) in [
            ("max_rank", self.max_rank),
            ("max_sweeps", self.max_sweeps),
            ("max_evals", self.max_evals),
            ("validation_size", self.validation_size),
            ("start_pivots", self.start_pivots.unwrap_or(1)),
            ("stall_sweeps", self.stall_sweeps),
        ] {
            if v == 0 {
                return Err(Error::param(name, "must be >= 1, got 0"));
            }
        }
        let max_kick = self.max_rank.max(MIN_KICK_CAP);
        if self.kick_rank > max_kick {
            return Err(Error::param(
                "kick_rank",
                format!(
                    "must be at most {max_kick} (max_rank, or {MIN_KICK_CAP} for small ranks: \
                     random columns beyond the rank cap are never kept), got {}",
                    self.kick_rank
                ),
            ));
        }
        if self.max_memory == Some(0) {
            return Err(Error::param("max_memory", "must be > 0 bytes, got 0"));
        }
        let budget = self.memory_budget();
        // The validation set: its indices, values and predictions.
        let m = self.validation_size.min((self.max_evals / 2).max(1));
        memory::check_within(
            "validation_size",
            memory::bytes(&[m.saturating_add(self.extra_validation.len()), d + 3, 8]),
            budget,
        )?;
        // The first sampled matrix: every start pivot's prefix times the largest mode times
        // as many columns (plus the kick); later matrices are checked as they are built.
        let nmax = modes.iter().copied().max().unwrap_or(1);
        let r0 = match &self.warm_start {
            Some(WarmStart::Pivots(p)) => p.left_sizes().into_iter().max().unwrap_or(1),
            Some(WarmStart::Tt(t)) => t.max_rank(),
            None => self.init_pivots.len().max(self.effective_start_pivots()),
        }
        .min(self.max_rank)
        .max(1);
        let cols = match self.method {
            Method::OneSite => r0 + self.kick_rank,
            Method::TwoSite => r0.saturating_mul(nmax),
        };
        memory::check_within(
            "grid",
            super::sweep::matrix_bytes(r0.saturating_mul(nmax), cols, d),
            budget,
        )?;
        if let Some(WarmStart::Pivots(p)) = &self.warm_start {
            p.check(modes)?;
        }
        if let Some(WarmStart::Tt(t)) = &self.warm_start {
            if t.modes() != modes {
                return Err(Error::param(
                    "warm_start",
                    format!(
                        "the starting TT has modes {:?}, the function {modes:?}",
                        t.modes()
                    ),
                ));
            }
        }
        if !(self.stall_tolerance >= 0.0 && self.stall_tolerance.is_finite()) {
            return Err(Error::param(
                "stall_tolerance",
                format!("must be finite and >= 0, got {}", self.stall_tolerance),
            ));
        }
        if let Some(t) = self.rank_tolerance {
            if !(t >= 0.0 && t.is_finite()) {
                return Err(Error::param(
                    "rank_tolerance",
                    format!("must be finite and >= 0, got {t}"),
                ));
            }
        }
        for (p, piv) in self.extra_validation.iter().enumerate() {
            if piv.len() != d || (0..d).any(|k| piv[k] >= modes[k]) {
                return Err(Error::param(
                    "extra_validation",
                    format!("point {p} ({piv:?}) must have length d = {d} and indices below the modes {modes:?}"),
                ));
            }
        }
        for (p, piv) in self.init_pivots.iter().enumerate() {
            if piv.len() != d {
                return Err(Error::param(
                    "init_pivots",
                    format!(
                        "pivot {p} has length {}, must have length d = {d}",
                        piv.len()
                    ),
                ));
            }
            if let Some(k) = (0..d).find(|&k| piv[k] >= modes[k]) {
                return Err(Error::param(
                    "init_pivots",
                    format!(
                        "pivot {p} has index {} on axis {k}, allowed 0..{}",
                        piv[k], modes[k]
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The relative singular-value threshold actually used for `d` axes.
    pub(crate) fn rank_tol(&self, d: usize) -> f64 {
        self.rank_tolerance
            .unwrap_or(self.tolerance / (2.0 * (d.max(2) - 1) as f64))
    }
}

setters!(CrossParams {
    tolerance: f64,
    max_rank: usize,
    max_sweeps: usize,
    max_evals: usize,
    method: Method,
    seed: u64,
    init_pivots: Vec<Vec<usize>>,
    extra_validation: Vec<Vec<usize>>,
    start_pivots: Option<usize>,
    validation_size: usize,
    kick_rank: usize,
    stall_tolerance: f64,
    stall_sweeps: usize,
    rank_tolerance: Option<f64>,
    search_starts: usize,
    search_candidates: usize,
    warm_start: Option<WarmStart>,
    max_memory: Option<usize>,
});
