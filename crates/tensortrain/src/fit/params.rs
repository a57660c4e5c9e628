//! Parameters of [`super::regress`] and [`super::fit_density`], validated once before any
//! work.

use super::cache::LocalSolver;
use crate::error::{Error, Result};

/// Default largest TT rank: enough for the smooth functions of 2-10 variables of thesis
/// 2.10, and small enough that the local Gram matrix `(r n r)^2` stays a few megabytes.
pub const DEFAULT_MAX_RANK: usize = 8;
/// Default ridge, relative to the mean diagonal of the local Gram matrix: far below the
/// squared noise of any real data set (its bias on an exact fit is about this relative
/// size), large enough to make an exactly singular local problem (more unknowns than
/// informative samples along some direction) solvable.
pub const DEFAULT_RIDGE: f64 = 1e-12;
/// Default share of the samples held out for validation and early stopping.
pub const DEFAULT_VALIDATION: f64 = 0.2;
/// Default limit on sweeps (one sweep updates every core twice, left to right and back).
pub const DEFAULT_MAX_SWEEPS: usize = 40;
/// Default sweeps without a new best validation score before stopping at the largest rank.
pub const DEFAULT_PATIENCE: usize = 2;
/// Default relative improvement of the validation score below which a sweep counts as
/// stagnating (and the ranks grow, or patience runs down).
pub const DEFAULT_MIN_IMPROVEMENT: f64 = 1e-3;
/// Default validation relative RMSE at which a regression stops as converged: a few hundred
/// times the rounding of an `O(1)` value, what an exact representation reaches.
pub const DEFAULT_TOLERANCE: f64 = 1e-13;
/// Default samples per mini-batch: the batch's local design block (`batch x r n r`) stays in
/// cache-friendly size and is the unit of the parallel reduction.
pub const DEFAULT_BATCH: usize = 512;
/// Default local ascent steps per core in density fitting.
pub const DEFAULT_DENSITY_STEPS: usize = 4;

/// Parameters shared by regression and density estimation.
#[derive(Clone, Debug, PartialEq)]
pub struct FitParams {
    /// Largest TT rank (>= 1); ranks start at [`FitParams::initial_rank`] and grow by one
    /// when validation stagnates.
    pub max_rank: usize,
    /// Starting rank (>= 1, <= `max_rank`).
    pub initial_rank: usize,
    /// Relative ridge `lambda / mean(diag G)` of the regression normal equations (>= 0).
    pub ridge: f64,
    /// Share of samples held out, in `[0, 0.9]`; 0 validates on the training samples.
    pub validation: f64,
    /// Most sweeps (>= 1).
    pub max_sweeps: usize,
    /// Sweeps without a new best validation score before stopping at the largest rank (>= 1).
    pub patience: usize,
    /// Relative improvement counted as progress, in `[0, 1)`.
    pub min_improvement: f64,
    /// Regression only: validation relative RMSE that stops the fit as converged (>= 0).
    pub tolerance: f64,
    /// Samples per mini-batch (>= 1).
    pub batch: usize,
    /// Density only: ascent steps per core visit (>= 1).
    pub density_steps: usize,
    /// Density only: the weight `lambda >= 0` of the roughness penalty
    /// `lambda int |grad F|^2 / int F^2 = lambda int |grad sqrt(p)|^2` subtracted from the
    /// mean log-likelihood (Good and Gaskins' penalty: a quarter of `p`'s Fisher
    /// information), in squared units of the inputs; 0 (the default) fits by maximum
    /// likelihood alone. Discrete axes are not penalized.
    pub smoothness: f64,
    /// Seed of the split and the initial cores: the same seed gives the same model bytes
    /// with any thread count.
    pub seed: u64,
    /// Regression only: how each local least-squares problem is solved (exact normal
    /// equations, or preconditioned conjugate gradients; [`LocalSolver::Auto`] picks by
    /// size).
    pub solver: LocalSolver,
}

impl Default for FitParams {
    fn default() -> Self {
        FitParams {
            max_rank: DEFAULT_MAX_RANK,
            initial_rank: 1,
            ridge: DEFAULT_RIDGE,
            validation: DEFAULT_VALIDATION,
            max_sweeps: DEFAULT_MAX_SWEEPS,
            patience: DEFAULT_PATIENCE,
            min_improvement: DEFAULT_MIN_IMPROVEMENT,
            tolerance: DEFAULT_TOLERANCE,
            batch: DEFAULT_BATCH,
            density_steps: DEFAULT_DENSITY_STEPS,
            smoothness: 0.0,
            seed: 0,
            solver: LocalSolver::Auto,
        }
    }
}

setters!(FitParams {
    max_rank: usize,
    initial_rank: usize,
    ridge: f64,
    validation: f64,
    max_sweeps: usize,
    patience: usize,
    min_improvement: f64,
    tolerance: f64,
    batch: usize,
    density_steps: usize,
    smoothness: f64,
    seed: u64,
    solver: LocalSolver,
});

impl FitParams {
    /// Check every field against its range.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] naming the first field out of range and the range.
    pub fn validate(&self) -> Result<()> {
        if self.max_rank == 0 || self.max_rank > 4096 {
            return Err(Error::param(
                "max_rank",
                format!("must be in 1..=4096, got {}", self.max_rank),
            ));
        }
        if self.initial_rank == 0 || self.initial_rank > self.max_rank {
            return Err(Error::param(
                "initial_rank",
                format!(
                    "must be in 1..=max_rank ({}), got {}",
                    self.max_rank, self.initial_rank
                ),
            ));
        }
        if !(self.ridge.is_finite() && self.ridge >= 0.0) {
            return Err(Error::param(
                "ridge",
                format!("must be finite and >= 0, got {}", self.ridge),
            ));
        }
        if !(0.0..=0.9).contains(&self.validation) {
            return Err(Error::param(
                "validation",
                format!("must be in [0, 0.9], got {}", self.validation),
            ));
        }
        if self.max_sweeps == 0 {
            return Err(Error::param("max_sweeps", "must be at least 1"));
        }
        if self.patience == 0 {
            return Err(Error::param("patience", "must be at least 1"));
        }
        if !(0.0..1.0).contains(&self.min_improvement) {
            return Err(Error::param(
                "min_improvement",
                format!("must be in [0, 1), got {}", self.min_improvement),
            ));
        }
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return Err(Error::param(
                "tolerance",
                format!("must be finite and >= 0, got {}", self.tolerance),
            ));
        }
        if self.batch == 0 {
            return Err(Error::param("batch", "must be at least 1"));
        }
        if self.density_steps == 0 {
            return Err(Error::param("density_steps", "must be at least 1"));
        }
        if !(self.smoothness.is_finite() && self.smoothness >= 0.0) {
            return Err(Error::param(
                "smoothness",
                format!("must be finite and >= 0, got {}", self.smoothness),
            ));
        }
        self.solver.validate()
    }
}
