//! Ergodic control with tensor trains (thesis chapter 3, sections 3.3-3.5, Algorithms 2-3).
//!
//! Spectral multiscale coverage (SMC): a point mass moves so that the time-averaged
//! statistics of its trajectory, `W(t) = (1/t) int_0^t Phi(x(s)) ds` in a cosine basis
//! `Phi_k`, approach the Fourier coefficients `c_k` of a reference density `P`, by descending
//! the ergodic metric
//!
//! ```text
//! xi(t) = sum_k Lambda_k (W_k(t) - c_k)^2,   Lambda_k = (1 + |k|^2)^{-(d+1)/2}.
//! ```
//!
//! Every `K^d` tensor is kept in TT form, so storage and the cost of a control step grow
//! linearly in `d`:
//! - [`Basis`]: `K` cosines per axis with Neumann boundary conditions (orthonormal by
//!   default; the convention is in the [`basis`] docs);
//! - [`fourier_coefficients`]: TT-cross of `P` on a Gauss-Legendre grid, then one
//!   contraction per core with the quadrature weights and the basis (equation 3.6), with no
//!   `d`-dimensional integral; [`gmm_coefficients_dense`] and
//!   [`gmm_coefficients_diagonal`] give closed forms for Gaussian mixtures;
//! - [`weights_tt`]: `Lambda` by cross on the integer grid, rounded;
//! - [`ErgodicController`]: Algorithm 3, with an allocation-free
//!   [`ErgodicController::step`] and the exact TT metric [`ErgodicController::metric`];
//! - [`NaiveController`]: Algorithm 2 on dense arrays (tests, Table 3.1 baseline).
//!
//! ```
//! use robotics::ergodic::{fourier_coefficients, Basis, CoefficientParams, ErgodicController, ErgodicParams};
//! use tensortrain::gmm::{Gaussian, Gmm};
//!
//! let gmm = Gmm::new(vec![1.0], vec![Gaussian::isotropic(vec![0.5, 0.5], 0.01)?])?;
//! let basis = Basis::cube(2, 0.0, 1.0, 8)?;
//! let (coeffs, _) = fourier_coefficients(&gmm, &basis, &CoefficientParams::for_basis(8))?;
//! let mut ctl = ErgodicController::new(&coeffs, &ErgodicParams::default())?;
//! let traj = ctl.simulate(&[0.2, 0.3], 2000)?;
//! assert!(traj.metric.last().unwrap() < &traj.metric[0]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

// Index loops over cores, modes and ranks read best as such in these kernels.
#![allow(clippy::needless_range_loop)]

pub mod basis;
pub mod bench;
mod coeffs;
mod controller;
mod naive;
mod params;
mod stats;
#[cfg(test)]
mod tests;

pub use basis::{Basis, MAX_BASIS, MAX_NDIM, MIN_BASIS};
pub use coeffs::{
    default_nodes, dense_coefficients, fourier_coefficients, gmm_coefficients_dense,
    gmm_coefficients_diagonal, project, quadrature_domain, weight, weights_dense, weights_tt,
    CoefficientParams, CoefficientReport, Coefficients, MixtureParams, DEFAULT_WEIGHTS_TOL,
    MAX_DENSE,
};
pub use controller::{ErgodicController, ParamCounts, Trajectory};
pub use naive::NaiveController;
pub use params::{
    Dynamics, ErgodicParams, DEFAULT_DT, DEFAULT_MAX_RANK, DEFAULT_ROUND_PERIOD, DEFAULT_ROUND_TOL,
    DEFAULT_U_MAX, MAX_BUFFER_RANK,
};
