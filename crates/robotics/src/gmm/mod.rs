//! Gaussian mixtures for exploration (thesis 3.6.1 and 3.6.3): the library's mixture type,
//! fitted to data by EM, and the synthetic demonstrations of the insertion task.
//!
//! - [`Gmm`] and [`Gaussian`] are [`tensortrain::gmm`]'s (full or isotropic covariances,
//!   log-sum-exp log-densities, sampling, a [`tensortrain::func::BatchFn`], so that TT-cross
//!   can approximate the density); [`Gmm::random_exploration`] draws the thesis's comparison
//!   mixtures (equal weights, isotropic, means uniform in the unit box).
//! - [`fit_em`] fits a mixture to points by expectation-maximization (k-means++ start).
//! - [`fit_vb`] fits a variational Bayesian mixture (Dirichlet or Dirichlet-process weights,
//!   Normal-Wishart means and precisions) given an upper bound on the number of components;
//!   [`vb`] documents the model, the updates and the lower bound.
//! - [`insertion_demonstrations`] synthesizes a 6-D pose demonstration set like 3.6.3, and
//!   [`UnitBox`] maps it into the unit box.

mod demo;
mod em;
mod spd;
mod special;
pub mod vb;

pub use demo::{insertion_demonstrations, DemoParams, Demonstrations, UnitBox};
pub use em::{fit_em, EmParams, EmReport, EmStop};
pub use tensortrain::gmm::{standard_normal, Gaussian, Gmm};
pub use vb::{
    fit_vb, VbParams, VbReport, VbStop, WeightPrior, DEFAULT_MEAN_PRECISION, DEFAULT_REG_COVAR,
    DEFAULT_VB_MAX_ITERS, DEFAULT_VB_TOL,
};

#[cfg(test)]
mod tests;
