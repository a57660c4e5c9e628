//! # tensortrain
//!
//! Tensor-train (TT) methods for robotics, after Shetty, *Robot Learning using Tensor
//! Networks* (EPFL 2024), chapter 2: a [`TensorTrain`] type with evaluation and algebra,
//! orthogonalization and rounding, TT-SVD, continuous domains with interpolation of cores,
//! cross approximation of black-box functions, and versioned model files.
//!
//! ## Tour
//!
//! ```
//! use tensortrain::{TensorTrain, Domain};
//!
//! // A rank-1 TT: the outer product of three vectors.
//! let tt = TensorTrain::rank1(&[vec![1.0, 2.0], vec![3.0, 4.0], vec![5.0, 6.0]]).unwrap();
//! assert_eq!(tt.eval(&[1, 0, 1]), 2.0 * 3.0 * 6.0);
//!
//! // A domain of 3 uniform axes with 11 nodes on [-1, 1].
//! let dom = Domain::uniform(3, -1.0, 1.0, 11).unwrap();
//! assert_eq!(dom.point(&[0, 5, 10]), vec![-1.0, 0.0, 1.0]);
//! ```
//!
//! Cross approximation of a black-box function on a domain, then evaluation between nodes:
//!
//! ```
//! use tensortrain::cross::{cross_on_domain, CrossParams};
//! use tensortrain::func::PointFn;
//! use tensortrain::{Domain, Interp};
//!
//! let domain = Domain::uniform(8, -1.0, 1.0, 64)?;
//! let f = PointFn::new(8, |x: &[f64]| (-x.iter().map(|v| v * v).sum::<f64>()).exp());
//! let (tt, report) = cross_on_domain(&domain, &f, &CrossParams::default(), None)?;
//! assert_eq!(tt.max_rank(), 1);
//! assert!(report.validation_error < 1e-6);
//! let v = tt.eval_points(&domain, &[0.0; 8], Interp::Cubic)?[0];
//! assert!((v - 1.0).abs() < 1e-3);
//! # Ok::<(), tensortrain::Error>(())
//! ```
//!
//! ## Layout of the crate
//! - [`tt`]: storage, evaluation, algebra, orthogonalization, rounding, TT-SVD.
//! - [`linalg`]: faer wrappers, truncation rule, maxvol.
//! - [`domain`]: axes, nodes and weights, interpolation, refinement.
//! - [`func`]: the batched black-box traits and their adapters; [`func::expr`], the
//!   expression language (`"exp(-(x0^2 + x1^2))"`) parsed and evaluated in batches.
//! - [`cross`]: TT-cross approximation.
//! - [`gmm`]: Gaussian densities and mixtures (full or isotropic covariances, log-sum-exp
//!   log-densities, sampling, the thesis's random mixtures).
//! - [`sample`]: TT distributions: marginals, sampling, conditioning.
//! - [`ttgo`]: global optimization over a TT: top-k search, optima, local refinement, pipeline.
//! - [`model`]: [`TtFunction`], a TT on its domain: the one model type (evaluate, integrate,
//!   condition, search, sample, save).
//! - [`autodiff`]: forward-mode dual numbers and the [`autodiff::Real`] scalar trait, for
//!   gradients and Jacobians of functions written once over `f64` and [`autodiff::Dual`].
//! - [`io`]: model files and `.npz` exchange.
//! - [`memory`]: the memory limit that user-sized allocations are checked against.
//! - [`testfns`]: analytic test functions with known structure and optima.
//!
//! Unit tests sit in a `tests` child of the module they test, in every crate of the
//! workspace: an inline `mod tests { .. }` when short, else `tests.rs` beside the module
//! (`foo.rs` + `foo/tests.rs`, `foo/mod.rs` + `foo/tests.rs`), split into `foo/tests/mod.rs`
//! plus topic files when it outgrows one file. Helpers shared by tests are in `test_util`.

#![warn(missing_docs)]

/// Chaining setters for a parameter struct: `setters!(CrossParams { tolerance: f64, ... })`
/// writes `pub fn tolerance(mut self, v: f64) -> Self` for each field, documented as a link
/// to the field (whose docs say what it means and what it allows; `validate` checks it).
macro_rules! setters {
    ($ty:ident { $($name:ident: $t:ty),* $(,)? }) => {
        impl $ty {
            $(
                #[doc = concat!("Sets [`", stringify!($ty), "::", stringify!($name), "`].")]
                #[must_use]
                pub fn $name(mut self, v: $t) -> Self {
                    self.$name = v;
                    self
                }
            )*
        }
    };
}

pub mod autodiff;
pub mod basis;
pub mod cross;
pub mod domain;
mod error;
pub mod fit;
pub mod func;
pub mod gmm;
pub mod io;
pub mod linalg;
pub mod memory;
pub mod model;
pub mod sample;
#[cfg(test)]
mod test_util;
pub mod testfns;
pub mod tt;
pub mod ttgo;

pub use domain::{Axis, Domain, Interp};
pub use error::{Error, Result};
pub use model::TtFunction;
pub use tt::{Core, CoreRef, TensorTrain};

#[cfg(test)]
mod send_sync {
    fn assert_send_sync<T: Send + Sync>() {}
    #[test]
    fn public_types_are_send_sync() {
        assert_send_sync::<crate::TensorTrain>();
        assert_send_sync::<crate::Domain>();
        assert_send_sync::<crate::TtFunction>();
        assert_send_sync::<crate::Error>();
        assert_send_sync::<crate::func::expr::Expr>();
        assert_send_sync::<crate::testfns::GmmModes>();
        assert_send_sync::<crate::gmm::Gmm>();
        assert_send_sync::<crate::ttgo::local::BatchObjective<crate::func::expr::Expr>>();
    }
}
