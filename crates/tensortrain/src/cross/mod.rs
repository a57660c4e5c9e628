//! TT-cross approximation of black-box functions (thesis 2.1.2, 2.8).
//!
//! [`cross`] builds a TT of a function known only through evaluations at multi-indices,
//! with no rank guess: it starts from a few pivots (or [`CrossParams::init_pivots`]) and lets the
//! ranks grow until a held-out validation error is below [`CrossParams::tolerance`].
//!
//! # Algorithm
//!
//! The matrix cross of thesis 2.1.2, `P ~ P[:, J] P[I, J]^{-1} P[I, :]` with `P[I, J]` of
//! (locally) maximal volume, applied to each unfolding of the tensor in turn:
//!
//! 1. A seeded random validation set is drawn and evaluated once (see [`validation`]); its
//!    [`CrossParams::start_pivots`] points of largest `|f|` are the starting pivots unless `init_pivots` are given.
//! 2. Sweeps alternate left-to-right and right-to-left (one direction = one sweep). Left to
//!    right, at core `k`, the matrix `M = f(I_k x [n_k], C_k)` is sampled:
//!    - [`Method::TwoSite`] (DMRG-style): `C_k = [n_{k+1}] x J_{k+2}`, the whole supercore
//!      `I_k x n_k x n_{k+1} x J_{k+2}`;
//!    - [`Method::OneSite`] (maxvol cross with rank kick, as tntorch's cross): `C_k =
//!      J_{k+1}` plus `kick_rank` random suffixes.
//!
//!    A thin SVD of `M` truncated at a threshold relative to `||M||_F` reveals the rank `r'`
//!    (capped at `max_rank`), maxvol on the left factor picks `r'` rows, the new nested
//!    `I_{k+1} ⊂ I_k x [n_k]`, and the core `G_k = U U[rows]^{-1}` (fibers times inverse
//!    pivot submatrix, computed through the orthogonal factor; see [`sweep`]). The sweep's last
//!    core is the fiber `f(I_{d-1} x [n_{d-1}])`, so every sweep leaves a complete TT that
//!    interpolates `f` on its pivots. Right to left is the mirror image.
//! 3. After each sweep the TT is checked on the validation set; if not converged, the global
//!    pivot search (see [`validation`]) looks for multi-indices where the TT is far from `f`
//!    and adds them to the index sets, so that distant features get sampled.
//!
//! Every evaluation goes through [`Cached`], so repeated multi-indices (shared fibers between
//! sweeps, pivots) are free and counted as cache hits. Memory: the index sets and one sampled
//! matrix at a time, `O(d n r^2)` (`O(n^2 r^2)` for two-site), plus the cache, which grows
//! with the evaluations only.
//!
//! # Index sets
//!
//! `I_k` (`k = 0..=d`) are prefixes `(i_0, .., i_{k-1})` and `J_k` suffixes `(i_k, ..,
//! i_{d-1})`; `I_0` and `J_d` hold the empty multi-index. Sampled matrices are column-major
//! with rows `I_k x [n_k]` ordered `a + r_k i` (the left unfolding of core `k`) or `[n_k] x
//! J_{k+1}` ordered `i + n_k b` (the right unfolding).
//!
//! # Stopping
//!
//! After each sweep, in order of precedence (see [`stop`]):
//! - [`StopReason::Converged`]: relative validation error `<= tolerance`;
//! - [`StopReason::Stalled`]: the TT changed (relative, on the validation set) by less than
//!   `stall_tolerance` and the global search added no pivot;
//! - [`StopReason::MaxRank`]: two sweeps in a row at `max_rank` and the error is not below
//!   half the best before;
//! - [`StopReason::Stalled`] also when the last `stall_sweeps` sweeps did not improve the best
//!   validation error by 10%;
//! - [`StopReason::MaxSweeps`]: `max_sweeps` sweeps done;
//! - [`StopReason::Observer`]: the observer returned `Break` after a sweep;
//! - [`StopReason::MaxEvals`] (at any time): the next batch would exceed `max_evals`; it is
//!   not sent, and the last complete TT is returned (a zero TT if no sweep finished).
//!
//! # Determinism
//!
//! All random choices come from one `ChaCha8Rng` seeded with [`CrossParams::seed`]; threads
//! only evaluate independent points, so results are bit-identical for any thread count.

mod index_sets;
mod params;
mod pivots;
mod report;
pub mod stop;
pub mod sweep;
pub mod validation;

pub use params::*;
pub use pivots::Pivots;
pub use stop::SweepRecord;

use crate::domain::Domain;
use crate::error::{Error, Result};
use crate::func::{BatchFn, Cached, OnGrid, TensorFn};
use crate::linalg::MaxvolParams;
use crate::tt::TensorTrain;
use rand::SeedableRng;
use std::ops::ControlFlow;
use std::time::Instant;
use stop::{decide, StopRule};
use sweep::Engine;
use validation::Validation;

/// Which sweep scheme to run.
///
/// The default is [`Method::OneSite`], by measurement (`measure_targets` in the tests, n = 32-64
/// per axis): to equal accuracy it needed 4-19x fewer evaluations than the two-site scheme
/// (whose supercores cost `n^2 r^2` each) and ran 13-44x faster. Two-site finds ranks in fewer
/// sweeps and suits small `n`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Method {
    /// Two-site (DMRG-style) cross with SVD truncation of each supercore.
    TwoSite,
    /// One-site maxvol cross with rank kick (tntorch-style).
    #[default]
    OneSite,
}

/// Why a cross run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// Validation error below `tolerance`.
    Converged,
    /// Relative change between sweeps below its threshold.
    Stalled,
    /// Ranks reached `max_rank` and further sweeps did not help.
    MaxRank,
    /// `max_sweeps` sweeps done.
    MaxSweeps,
    /// The evaluation budget was exhausted.
    MaxEvals,
    /// The observer asked to stop.
    Observer,
}

impl StopReason {
    /// The reason's name in reports and JSON (`"converged"`, `"max_rank"`, ...): the names
    /// the command line and the Python package print, which scripts match.
    pub fn name(self) -> &'static str {
        match self {
            StopReason::Converged => "converged",
            StopReason::Stalled => "stalled",
            StopReason::MaxRank => "max_rank",
            StopReason::MaxSweeps => "max_sweeps",
            StopReason::MaxEvals => "max_evals",
            StopReason::Observer => "observer",
        }
    }
}

/// What a cross run returns besides the TT.
#[derive(Clone, Debug)]
pub struct CrossReport {
    /// Why it stopped.
    pub stop: StopReason,
    /// Sweeps done (complete ones).
    pub sweeps: usize,
    /// Distinct evaluations of the user's function (always `<= max_evals`).
    pub evals: usize,
    /// Requests served from the cache.
    pub cache_hits: usize,
    /// Final ranks `r_0..r_d`.
    pub ranks: Vec<usize>,
    /// Relative error of the returned TT on the validation set (NaN if the budget did not
    /// even allow the validation set).
    pub validation_error: f64,
    /// Wall time.
    pub seconds: f64,
    /// One record per sweep.
    pub history: Vec<SweepRecord>,
    /// The index sets at the end of the run: the warm start of a related run
    /// ([`WarmStart::Pivots`]).
    pub pivots: Pivots,
    /// Times the cache dropped old values to stay within [`CrossParams::max_memory`].
    pub cache_evictions: usize,
}

/// Typed progress events.
#[derive(Clone, Debug)]
pub enum CrossEvent<'a> {
    /// A sweep finished.
    Sweep {
        /// Sweep number, from 1.
        sweep: usize,
        /// Current ranks.
        ranks: &'a [usize],
        /// Distinct evaluations so far.
        evals: usize,
        /// Budget.
        max_evals: usize,
        /// Current validation error.
        validation_error: f64,
    },
    /// A batch of new points was evaluated (during a sweep, the validation set or the global
    /// search). Returning `Break` stops the run with [`StopReason::Observer`] and the last
    /// complete TT (a zero TT if no sweep finished).
    Batch {
        /// Sweep in progress, from 1 (0 while the validation set is evaluated).
        sweep: usize,
        /// Distinct evaluations so far.
        evals: usize,
        /// Budget.
        max_evals: usize,
    },
}

/// Receives progress events; returning `ControlFlow::Break(())` stops the run.
pub trait Observer {
    /// Called on each event.
    fn event(&mut self, ev: &CrossEvent<'_>) -> ControlFlow<()>;
}

/// Approximate `f` in TT format (see the module docs for the algorithm and stop rules).
///
/// # Errors
/// [`crate::Error::InvalidParam`] for invalid parameters (checked before any evaluation),
/// [`crate::Error::NonFinite`] naming the multi-index and point of a NaN or infinite value,
/// errors reported by `f`, and [`crate::Error::Linalg`] if an SVD fails.
///
/// # Examples
/// ```
/// use tensortrain::cross::{cross, CrossParams, StopReason};
/// use tensortrain::func::IdxFn;
/// let f = IdxFn::new(vec![16; 6], |i: &[usize]| i.iter().map(|&v| 1.0 + v as f64).product());
/// let (tt, rep) = cross(&f, &CrossParams::default().tolerance(1e-10), None).unwrap();
/// assert_eq!(rep.stop, StopReason::Converged);
/// assert_eq!(tt.max_rank(), 1);
/// ```
pub fn cross(
    f: &dyn TensorFn,
    params: &CrossParams,
    observer: Option<&mut dyn Observer>,
) -> Result<(TensorTrain, CrossReport)> {
    let modes = f.modes().to_vec();
    params.validate(&modes)?;
    let start = Instant::now();
    let d = modes.len();
    let budget = params.memory_budget();
    let mut e = Engine {
        f: Cached::with_budget(f, params.max_evals).with_memory_budget(budget / 2),
        modes: modes.clone(),
        sets: index_sets::IndexSets::from_pivots(d, &[]),
        rng: rand_chacha::ChaCha8Rng::seed_from_u64(params.seed),
        method: params.method,
        max_rank: params.max_rank,
        rank_tol: params.rank_tol(d),
        kick: params.kick_rank,
        maxvol: MaxvolParams::default(),
        observer,
        sweep: 0,
        stop_requested: false,
        max_bytes: budget / 2,
    };
    let mut history: Vec<SweepRecord> = Vec::new();
    let finish = |e: &Engine<'_, '_>, tt: TensorTrain, stop, err, history: Vec<SweepRecord>| {
        let st = e.f.stats();
        // An observer's Break during a batch reaches here as "no batch result".
        let stop = if e.stop_requested {
            StopReason::Observer
        } else {
            stop
        };
        let rep = CrossReport {
            stop,
            sweeps: history.len(),
            evals: st.evals,
            cache_hits: st.cache_hits,
            ranks: tt.ranks().to_vec(),
            validation_error: err,
            seconds: start.elapsed().as_secs_f64(),
            history,
            pivots: Pivots {
                sets: e.sets.clone(),
            },
            cache_evictions: st.evictions,
        };
        Ok((tt, rep))
    };
    let m = params.validation_size.min((params.max_evals / 2).max(1));
    let Some(val) = Validation::new(&mut e, m, &params.extra_validation)? else {
        let zero = TensorTrain::constant(&modes, 0.0)?;
        return finish(&e, zero, StopReason::MaxEvals, f64::NAN, history);
    };
    match &params.warm_start {
        Some(WarmStart::Pivots(p)) => e.sets = p.sets.clone(),
        Some(WarmStart::Tt(t)) => e.sets = Pivots::from_tt(t)?.sets,
        None => {
            let pivots = if params.init_pivots.is_empty() {
                val.top(d, params.effective_start_pivots())
            } else {
                params.init_pivots.clone()
            };
            e.sets = index_sets::IndexSets::from_pivots(d, &pivots);
        }
    }
    if params.warm_start.is_some() {
        for p in &params.init_pivots {
            e.sets.add_pivot(p);
        }
    }
    let rule = StopRule {
        tolerance: params.tolerance,
        stall_tolerance: params.stall_tolerance,
        stall_sweeps: params.stall_sweeps,
        max_rank: params.max_rank,
        max_sweeps: params.max_sweeps,
    };
    // The last complete TT (what every stop returns) and its validation error.
    let mut last = TensorTrain::constant(&modes, 0.0)?;
    let mut last_err = val.fit(&last).error;
    let mut prev: Option<Vec<f64>> = None;
    loop {
        let sweep = history.len() + 1;
        e.sweep = sweep;
        let built = if sweep % 2 == 1 {
            e.sweep_lr()?
        } else {
            e.sweep_rl()?
        };
        let Some(tt) = built else {
            return finish(&e, last, StopReason::MaxEvals, last_err, history);
        };
        debug_assert!(tt.check_invariants().is_ok());
        let fit = val.fit(&tt);
        let change = Validation::change(prev.as_deref(), &fit.preds);
        let mut added = 0;
        let mut out_of_budget = false;
        if fit.error > params.tolerance && params.search_starts > 0 && sweep < params.max_sweeps {
            match val.search(
                &mut e,
                &tt,
                &fit,
                params.search_starts,
                params.search_candidates,
                params.tolerance,
            )? {
                Some(found) => {
                    for p in &found {
                        added += usize::from(e.sets.add_pivot(p));
                    }
                }
                None => out_of_budget = true,
            }
        }
        history.push(SweepRecord {
            sweep,
            validation_error: fit.error,
            change,
            max_rank: tt.max_rank(),
            pivots_added: added,
            evals: e.f.stats().evals,
            seconds: start.elapsed().as_secs_f64(),
        });
        last_err = fit.error;
        prev = Some(fit.preds);
        last = tt;
        if out_of_budget {
            return finish(&e, last, StopReason::MaxEvals, last_err, history);
        }
        if let Some(obs) = e.observer.as_deref_mut() {
            let ev = CrossEvent::Sweep {
                sweep,
                ranks: last.ranks(),
                evals: e.f.stats().evals,
                max_evals: params.max_evals,
                validation_error: last_err,
            };
            if obs.event(&ev).is_break() {
                return finish(&e, last, StopReason::Observer, last_err, history);
            }
        }
        if let Some(stop) = decide(&history, &rule) {
            return finish(&e, last, stop, last_err, history);
        }
    }
}

/// [`cross`] of a function of points sampled on the nodes of `domain` (through [`OnGrid`]).
///
/// # Errors
/// As [`cross`], and [`crate::Error::Shape`] if `f.ndim() != domain.ndim()`.
pub fn cross_on_domain(
    domain: &Domain,
    f: &dyn BatchFn,
    params: &CrossParams,
    observer: Option<&mut dyn Observer>,
) -> Result<(TensorTrain, CrossReport)> {
    if let Some(k) = domain.axes().iter().position(|a| a.is_basis()) {
        // Cross samples values at nodes; on a basis axis the entries are weights.
        return Err(Error::param(
            "domain",
            format!(
                "axis {k} is a basis axis; TT-cross needs nodal axes (uniform, Chebyshev, \
                 ...). Fit basis models from data with tensortrain::fit"
            ),
        ));
    }
    let g = OnGrid::new(domain, f)?;
    cross(&g, params, observer)
}

#[cfg(test)]
mod tests;
