//! TT-cross approximation of black-box functions (thesis 2.1.2, 2.8).
//!
//! OWNED BY THE CROSS WORK. The public API below is the contract the CLI codes against:
//! keep these names and signatures (fields may be added).

use crate::error::Result;
use crate::func::TensorFn;
use crate::tt::TensorTrain;
use std::ops::ControlFlow;

/// Which sweep scheme to run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Method {
    /// Two-site (DMRG-style) cross with SVD truncation of each supercore.
    #[default]
    TwoSite,
    /// One-site maxvol cross with rank kick (tntorch-style).
    OneSite,
}

/// Parameters of [`cross`]; validated before the first evaluation.
#[derive(Clone, Debug)]
pub struct CrossParams {
    /// Target relative error on the held-out validation set.
    pub tolerance: f64,
    /// Largest allowed TT rank.
    pub max_rank: usize,
    /// Largest number of sweeps.
    pub max_sweeps: usize,
    /// Hard budget of distinct function evaluations (`usize::MAX` for none).
    pub max_evals: usize,
    /// Sweep scheme.
    pub method: Method,
    /// Seed for all random choices.
    pub seed: u64,
    /// Optional initial pivots (multi-indices known to matter).
    pub init_pivots: Vec<Vec<usize>>,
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

/// What a cross run returns besides the TT.
#[derive(Clone, Debug)]
pub struct CrossReport {
    /// Why it stopped.
    pub stop: StopReason,
    /// Sweeps done.
    pub sweeps: usize,
    /// Distinct evaluations of the user's function.
    pub evals: usize,
    /// Requests served from the cache.
    pub cache_hits: usize,
    /// Final ranks `r_0..r_d`.
    pub ranks: Vec<usize>,
    /// Relative error on the validation set at the end.
    pub validation_error: f64,
    /// Wall time.
    pub seconds: f64,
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
}

/// Receives progress events; returning `ControlFlow::Break(())` stops the run.
pub trait Observer {
    /// Called on each event.
    fn event(&mut self, ev: &CrossEvent<'_>) -> ControlFlow<()>;
}

/// Approximate `f` in TT format.
///
/// # Errors
/// Invalid parameters, non-finite function values, or errors from `f`.
pub fn cross(
    f: &dyn TensorFn,
    params: &CrossParams,
    observer: Option<&mut dyn Observer>,
) -> Result<(TensorTrain, CrossReport)> {
    let _ = (f, params, observer);
    todo!("cross")
}
