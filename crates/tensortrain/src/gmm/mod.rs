//! Gaussian densities and Gaussian mixtures: the one mixture type of the workspace, used by
//! the test functions, the reference densities of ergodic control, the exploration mixtures
//! and the EM fits of the robotics crate.
//!
//! A [`Gaussian`] `N(mu, Sigma)` in `d` variables has the density
//!
//! ```text
//! ln p(x) = -|z|^2 / 2 - sum_i ln L_ii - (d/2) ln(2 pi),   z = L^{-1} (x - mu),   Sigma = L L^T
//! ```
//!
//! (lower Cholesky factor `L`, computed by the constructor; `z` by forward substitution) and
//! integrates to 1 over `R^d`. An isotropic one (`Sigma = s I`) keeps only `s`, and `|z|^2 =
//! |x - mu|^2 / s` costs `O(d)` and one division.
//!
//! A [`Gmm`] is `p(x) = sum_k w_k N(x; mu_k, Sigma_k)` with weights `w_k >= 0`. They need not
//! sum to 1: the integral over `R^d` is `sum_k w_k` ([`Gmm::integral`]; [`Gmm::normalized`]
//! divides them by it). `ln p` combines the terms `ln w_k + ln N_k(x)` by a streaming
//! log-sum-exp, so it stays finite far in the tails where `p` itself underflows to 0; `p` is
//! its exponential.
//!
//! # Constructors
//! - [`Gmm::new`] from components, [`Gmm::full`] from means and covariances,
//!   [`Gmm::isotropic`] with a common variance;
//! - [`Gmm::b1_mixture`]: thesis appendix B.1's `sum_j alpha_j exp(-beta_j |x - a_j|^2)`;
//! - [`Gmm::random_reference`]: the random reference densities of thesis Table 3.1 (ergodic
//!   control, 3.5): random weights, isotropic components, means uniform in a box;
//! - [`Gmm::random_exploration`]: the random mixtures of thesis 3.6.1 (Table 3.2, Figure
//!   3.6): equal weights, components of covariance `s I`, means uniform in the unit box.
//!
//! Fitting a mixture to data by EM and the demonstration set of thesis 3.6.3 are in the
//! robotics crate (`robotics::gmm`), on top of this type.
//!
//! # Layout and determinism
//! Means and points are `d`-vectors, covariances and Cholesky factors row-major `d x d`,
//! batches row-major `len x d`. Every evaluation runs in a fixed order, so a value depends
//! only on its point (and a batch not on the thread count); [`Gmm::sample`] depends only on
//! its seed. Each [`Gaussian`] has a standard box, 5 standard deviations around the mean on
//! each axis (mass outside below `1e-6`), and a mixture the union of its components' boxes:
//! the domain a [`crate::testfns::TestFunction`] reports.
//!
//! # Examples
//! ```
//! use tensortrain::gmm::{Gaussian, Gmm};
//!
//! let g = Gmm::new(
//!     vec![0.3, 0.7],
//!     vec![
//!         Gaussian::isotropic(vec![0.0, 0.0], 0.01)?,
//!         Gaussian::new(vec![1.0, 1.0], vec![0.04, 0.01, 0.01, 0.02])?,
//!     ],
//! )?;
//! assert!((g.integral() - 1.0).abs() < 1e-15);
//! // Far in the tails the density underflows, its logarithm does not.
//! assert_eq!(g.density(&[100.0, -100.0]), 0.0);
//! assert!(g.log_density(&[100.0, -100.0]).is_finite());
//! let x = g.sample(1000, 7);
//! assert_eq!(x.len(), 2000);
//! # Ok::<(), tensortrain::Error>(())
//! ```

mod gaussian;
mod mixture;

pub use gaussian::Gaussian;
pub use mixture::Gmm;

use crate::error::{Error, Result};
use crate::func::{map_rows_with, BatchFn};
use crate::testfns::{KnownOptimum, TestFunction};
use rand::Rng;

/// Half-width of a component's standard box, in standard deviations per axis.
const BOX_SIGMAS: f64 = 5.0;

/// `ln(2 pi) / 2`.
pub(crate) fn half_ln_2pi() -> f64 {
    0.5 * (2.0 * std::f64::consts::PI).ln()
}

/// `BatchFn` (the density of each row, in parallel with one scratch vector per task) and
/// `TestFunction` (a density, maximized, on its standard box) for a type with `ndim`,
/// `density_with` and `box_bounds`; further `TestFunction` items in braces.
macro_rules! density_fn {
    ($t:ty { $($extra:tt)* }) => {
        impl BatchFn for $t {
            fn ndim(&self) -> usize {
                <$t>::ndim(self)
            }
            fn eval_points(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
                let d = <$t>::ndim(self);
                map_rows_with(d, x, out, || vec![0.0; d], |p, z| self.density_with(p, z))
            }
        }
        impl TestFunction for $t {
            fn name(&self) -> &str {
                Self::NAME
            }
            fn bounds(&self) -> Vec<(f64, f64)> {
                self.box_bounds().to_vec()
            }
            /// A density has no minimum of interest: `None`.
            fn optimum(&self) -> Option<(Vec<f64>, f64)> {
                None
            }
            /// A density: maximized.
            fn is_density(&self) -> bool {
                true
            }
            $($extra)*
        }
    };
}

density_fn!(Gaussian {
    /// The maximum, at the mean.
    fn global_optimum(&self) -> KnownOptimum {
        KnownOptimum::Maximum {
            x: self.mean().to_vec(),
            value: self.density(self.mean()),
        }
    }
});

density_fn!(Gmm {});

/// The error `e` of component `k`, saying so.
pub(crate) fn in_component(k: usize, e: Error) -> Error {
    match e {
        Error::InvalidParam { name, reason } => Error::InvalidParam {
            name,
            reason: format!("component {k}: {reason}"),
        },
        Error::Shape(m) => Error::Shape(format!("component {k}: {m}")),
        Error::NotPositiveDefinite(m) => {
            Error::NotPositiveDefinite(format!("covariance of component {k}: {m}"))
        }
        other => other,
    }
}

pub(crate) fn check_box(lo: f64, hi: f64) -> Result<()> {
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(Error::param(
            "bounds",
            format!("need finite lo < hi, got [{lo}, {hi}]"),
        ));
    }
    Ok(())
}

/// Sizes of a random mixture, checked before anything is drawn.
pub(crate) fn check_random(d: usize, components: usize) -> Result<()> {
    if d == 0 {
        return Err(Error::param("dim", "a mixture needs at least one variable"));
    }
    if components == 0 {
        return Err(Error::param(
            "components",
            "a mixture needs at least one component",
        ));
    }
    // Per component: its mean, box (2 d) and the drawn mean before it moves in, with the
    // vectors' headers, weight and constants: about 4 d + 16 words.
    crate::memory::check(
        "components",
        crate::memory::bytes(&[components, d.saturating_mul(4).saturating_add(16), 8]),
    )
}

/// Streaming `ln sum_i exp(a_i)`: a running maximum and a sum scaled by it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LogSumExp {
    max: f64,
    sum: f64,
}

impl LogSumExp {
    pub(crate) fn new() -> Self {
        LogSumExp {
            max: f64::NEG_INFINITY,
            sum: 0.0,
        }
    }
    #[inline]
    pub(crate) fn add(&mut self, a: f64) {
        if a == f64::NEG_INFINITY {
            return;
        }
        if a > self.max {
            // An empty sum needs no rescaling (the same value, one exponential less).
            self.sum = if self.sum == 0.0 {
                1.0
            } else {
                self.sum * (self.max - a).exp() + 1.0
            };
            self.max = a;
        } else {
            self.sum += (a - self.max).exp();
        }
    }
    pub(crate) fn value(&self) -> f64 {
        if self.sum == 0.0 {
            f64::NEG_INFINITY
        } else {
            self.max + self.sum.ln()
        }
    }
}

/// A standard normal draw by Box-Muller from two uniform draws (the second variate of the
/// pair is discarded, so every call takes exactly two draws and seeded streams stay easy to
/// reason about).
pub fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    // 1 - u is in (0, 1], so the logarithm is finite.
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

#[cfg(test)]
mod tests;
