//! Orthogonalization, rounding, TT-SVD (thesis 2.7). OWNED BY THE ALGEBRA WORK.

use super::TensorTrain;
use crate::error::Result;

/// What a rounding did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RoundStats {
    /// Estimated relative Frobenius error bound of the truncation.
    pub rel_error_bound: f64,
}

/// Round `tt` to relative accuracy `tol` and/or `max_rank`.
pub fn round_tol_rank(_tt: &TensorTrain, _tol: f64, _max_rank: usize) -> Result<(TensorTrain, RoundStats)> {
    todo!()
}

/// TT-SVD of a dense C-order tensor.
pub fn tt_svd(_data: &[f64], _modes: &[usize], _tol: f64, _max_rank: usize) -> Result<TensorTrain> {
    todo!()
}
