//! The choice of local solver of the regression sweeps.

use crate::error::{Error, Result};

/// How the local least-squares problems of a regression are solved.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum LocalSolver {
    /// Exact normal equations (Cholesky) for small local problems, preconditioned conjugate
    /// gradients ([`LocalSolver::cg`]) for large ones: exact when the local problem has
    /// `P = r_{k-1} n_k r_k <= `[`AUTO_CG_MIN_WEIGHTS`] weights and its Gram matrix costs
    /// `N P^2 <= `[`AUTO_EXACT_MAX_FLOPS`] over the `N` training rows. Per sweep the exact
    /// solve costs `N P^2` flops against CG's `4 N P` per iteration (2-3 iterations on
    /// well-posed data): at a few times `10^4` rows every problem up to 128 weights is
    /// solved exactly (a few milliseconds each), at `10^6` rows only those up to 26
    /// weights, where the exact sweeps had cost 3 times the CG sweeps for the same
    /// progress (`docs/PERFORMANCE.md`).
    ///
    /// Auto's CG is inexact first: a local solve whose first step already cuts the
    /// preconditioned residual norm to 0.7 ([`AUTO_CG_EARLY_RATIO`]) ends there, the others
    /// run to the default reduction ([`LocalSolver::cg`]). On more than about `5 * 10^5`
    /// training rows the first step is judged from every eighth group of blocks (its
    /// `(A^T A) dir` scaled to all rows); the other rows then get only the one-product pass
    /// that sizes the step, so such a solve costs what one CG iteration (`cg:1`) costs, or
    /// goes on as full CG with nothing wasted. Once the fit would stop at its largest
    /// ranks for lack of progress, every CG solve runs to the default reduction, and the
    /// fit stops only when those sweeps stall too. Early sweeps need not solve exactly,
    /// each one changes every core again: at `10^6` rows of a smooth function a
    /// fixed-rank fit's early sweeps take about what `cg:1`'s take and half the full
    /// solver's, for the same accuracy per second; on ill-conditioned local problems (a
    /// rank-3 function fitted at rank 6: the first step leaves a median 1.05 of the
    /// residual) the solves are the full ones (`docs/PERFORMANCE.md`).
    #[default]
    Auto,
    /// Exact: form `A^T A` (`N P^2` flops) and factor it.
    Normal,
    /// Matrix-free preconditioned conjugate gradients on the normal equations from the
    /// current core: at most `max_iters` iterations (`4 N P` flops each), stopping when the
    /// preconditioned residual norm has dropped by `reduction` relative to the first one.
    Cg {
        /// Most iterations per local problem (>= 1).
        max_iters: usize,
        /// Relative reduction of the preconditioned residual norm that ends a local solve,
        /// in `(0, 1)`.
        reduction: f64,
    },
}

impl std::str::FromStr for LocalSolver {
    type Err = Error;

    /// `auto`, `normal`, `cg` ([`LocalSolver::cg`]) or `cg:ITERS` (at most `ITERS >= 1`
    /// iterations, the default reduction), case-insensitive.
    fn from_str(s: &str) -> Result<Self> {
        let bad = || {
            Error::param(
                "solver",
                format!("'{s}': expected auto, normal, cg or cg:ITERS with ITERS >= 1"),
            )
        };
        match s.trim().to_ascii_lowercase().as_str() {
            "auto" => Ok(LocalSolver::Auto),
            "normal" => Ok(LocalSolver::Normal),
            "cg" => Ok(LocalSolver::cg()),
            t => {
                let it: usize = t
                    .strip_prefix("cg:")
                    .ok_or_else(bad)?
                    .trim()
                    .parse()
                    .map_err(|_| bad())?;
                if it == 0 {
                    return Err(bad());
                }
                Ok(LocalSolver::Cg {
                    max_iters: it,
                    reduction: DEFAULT_CG_REDUCTION,
                })
            }
        }
    }
}

/// [`LocalSolver::Auto`] uses CG above this many weights in the local problem.
pub const AUTO_CG_MIN_WEIGHTS: usize = 128;
/// [`LocalSolver::Auto`] uses CG where forming the exact Gram matrix (`N P^2` multiply-adds
/// over `N` training rows) would cost more than this (`2^29`, about 10 ms on one core).
pub const AUTO_EXACT_MAX_FLOPS: f64 = 536_870_912.0;
/// Before the fit first stalls at its largest ranks, a [`LocalSolver::Auto`] CG solve whose
/// first step leaves at most this share of the preconditioned residual norm ends there.
pub const AUTO_CG_EARLY_RATIO: f64 = 0.7;
/// The stage of a fit under [`LocalSolver::Auto`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum AutoStage {
    /// Before the first stall at the largest ranks: CG may end early.
    Early,
    /// After it: every CG solve runs to the default reduction.
    Full,
}

/// A local solve as a sweep runs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum LocalSolve {
    /// Exact normal equations.
    Normal,
    /// Preconditioned CG: at most `max_iters` iterations, ending at the residual reduction
    /// `reduction`, or with `early = Some(e)` after the first step where that step left at
    /// most `e` of the residual norm.
    Cg {
        max_iters: usize,
        reduction: f64,
        early: Option<f64>,
    },
}

/// Default iteration cap of the CG local solver.
pub const DEFAULT_CG_MAX_ITERS: usize = 25;
/// Default residual reduction of the CG local solver: each local solve gets the residual
/// 20 times smaller than at its warm start (an inexact-Newton forcing term; the sweeps keep
/// converging to the exact ALS fixed point, each local error being a fraction of the
/// distance that remains).
pub const DEFAULT_CG_REDUCTION: f64 = 0.05;

impl LocalSolver {
    /// CG with the default cap and reduction.
    pub fn cg() -> Self {
        LocalSolver::Cg {
            max_iters: DEFAULT_CG_MAX_ITERS,
            reduction: DEFAULT_CG_REDUCTION,
        }
    }

    /// How a local problem of `p` weights over `rows` training rows is solved at `stage`.
    pub(crate) fn pick(self, p: usize, rows: usize, stage: AutoStage) -> LocalSolve {
        match self {
            LocalSolver::Auto
                if p <= AUTO_CG_MIN_WEIGHTS
                    && rows as f64 * (p * p) as f64 <= AUTO_EXACT_MAX_FLOPS =>
            {
                LocalSolve::Normal
            }
            LocalSolver::Auto => LocalSolve::Cg {
                max_iters: DEFAULT_CG_MAX_ITERS,
                reduction: DEFAULT_CG_REDUCTION,
                early: (stage == AutoStage::Early).then_some(AUTO_CG_EARLY_RATIO),
            },
            LocalSolver::Normal => LocalSolve::Normal,
            LocalSolver::Cg {
                max_iters,
                reduction,
            } => LocalSolve::Cg {
                max_iters,
                reduction,
                early: None,
            },
        }
    }

    /// Check the CG fields.
    pub(crate) fn validate(&self) -> Result<()> {
        if let LocalSolver::Cg {
            max_iters,
            reduction,
        } = *self
        {
            if max_iters == 0 {
                return Err(Error::param("solver", "CG needs at least one iteration"));
            }
            if !(reduction > 0.0 && reduction < 1.0) {
                return Err(Error::param(
                    "solver",
                    format!("the CG residual reduction must be in (0, 1), got {reduction}"),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_solves_exactly_only_where_the_gram_matrix_is_cheap() {
        // Small data: every problem up to 128 weights exactly (the results of small fits
        // do not depend on the row count).
        use AutoStage::{Early, Full};
        let cg = |early| LocalSolve::Cg {
            max_iters: DEFAULT_CG_MAX_ITERS,
            reduction: DEFAULT_CG_REDUCTION,
            early,
        };
        assert_eq!(
            LocalSolver::Auto.pick(128, 16_000, Full),
            LocalSolve::Normal
        );
        assert_eq!(LocalSolver::Auto.pick(129, 16_000, Full), cg(None));
        // 8 * 10^5 rows: 25 weights (5e8 flops) exactly, 26 (5.4e8) by CG.
        assert_eq!(
            LocalSolver::Auto.pick(25, 800_000, Full),
            LocalSolve::Normal
        );
        assert_eq!(LocalSolver::Auto.pick(26, 800_000, Full), cg(None));
        assert_eq!(LocalSolver::Auto.pick(100, 800_000, Full), cg(None));
        // The early stage lets Auto's CG end early, nothing else.
        let early = cg(Some(AUTO_CG_EARLY_RATIO));
        assert_eq!(LocalSolver::Auto.pick(100, 800_000, Early), early);
        assert_eq!(
            LocalSolver::Auto.pick(25, 800_000, Early),
            LocalSolve::Normal
        );
        // An explicit choice is kept.
        assert_eq!(
            LocalSolver::Normal.pick(400, 800_000, Early),
            LocalSolve::Normal
        );
        let one = LocalSolver::Cg {
            max_iters: 1,
            reduction: 0.5,
        };
        let one_solve = LocalSolve::Cg {
            max_iters: 1,
            reduction: 0.5,
            early: None,
        };
        assert_eq!(one.pick(4, 10, Early), one_solve);
    }
}
