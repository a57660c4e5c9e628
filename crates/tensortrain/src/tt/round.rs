//! Orthogonalization, rounding, TT-SVD (thesis 2.7). OWNED BY THE ALGEBRA WORK.
//! The signatures below are the contract other modules code against.

use super::TensorTrain;
use crate::error::Result;

impl TensorTrain {
    /// Round to relative Frobenius accuracy `tol` and at most `max_rank`.
    ///
    /// # Errors
    /// Invalid `tol`, or an SVD failure.
    pub fn round(&self, tol: f64, max_rank: usize) -> Result<TensorTrain> {
        let _ = (tol, max_rank);
        todo!("round")
    }
}

/// TT-SVD of a dense C-order tensor with the given modes.
///
/// # Errors
/// Shape mismatch, invalid `tol`, SVD failure.
pub fn tt_svd(data: &[f64], modes: &[usize], tol: f64, max_rank: usize) -> Result<TensorTrain> {
    let _ = (data, modes, tol, max_rank);
    todo!("tt_svd")
}
