//! The choice of local solver of the regression sweeps.

use crate::error::{Error, Result};

/// How the local least-squares problems of a regression are solved.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum LocalSolver {
    /// Exact normal equations (Cholesky) for small local problems, preconditioned conjugate
    /// gradients for large ones (`P = r_{k-1} n_k r_k > `[`AUTO_CG_MIN_WEIGHTS`]).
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

/// [`LocalSolver::Auto`] uses CG above this many weights in the local problem.
pub const AUTO_CG_MIN_WEIGHTS: usize = 128;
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

    /// The solver for a local problem of `p` weights.
    pub(crate) fn pick(self, p: usize) -> LocalSolver {
        match self {
            LocalSolver::Auto if p > AUTO_CG_MIN_WEIGHTS => LocalSolver::cg(),
            LocalSolver::Auto => LocalSolver::Normal,
            s => s,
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
