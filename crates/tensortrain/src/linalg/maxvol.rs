//! maxvol and rectangular maxvol (Goreinov, Oseledets, Savostyanov, Tyrtyshnikov, Zamarashkin
//! 2010; Mikhalev and Oseledets 2018). OWNED BY THE CROSS WORK: to be implemented.

use crate::error::Result;
use faer::MatRef;

/// Default stopping tolerance: stop when no coefficient exceeds `1 + tol` in modulus.
pub const DEFAULT_MAXVOL_TOL: f64 = 1.05 - 1.0;

/// Parameters of [`maxvol`] / [`rect_maxvol`].
#[derive(Clone, Debug)]
pub struct MaxvolParams {
    /// Stop when every coefficient is at most `1 + tol` in modulus.
    pub tol: f64,
    /// Iteration cap.
    pub max_iters: usize,
}

/// Rows of a tall `n x r` matrix spanning a submatrix of (locally) maximal volume.
pub fn maxvol(_a: MatRef<'_, f64>, _params: &MaxvolParams) -> Result<Vec<usize>> {
    todo!("maxvol")
}

/// Rectangular maxvol: `r <= k <= n` rows.
pub fn rect_maxvol(_a: MatRef<'_, f64>, _k: usize, _params: &MaxvolParams) -> Result<Vec<usize>> {
    todo!("rect_maxvol")
}
