//! # robotics
//!
//! Robotics applications built on the [`tensortrain`] library, using only its public API.
//!
//! - [`ergodic`]: spectral multiscale coverage (ergodic control) with TT Fourier coefficients
//!   (thesis chapter 3, Algorithms 2-3).
//! - [`quaternion`]: unit quaternions, log/exp maps on S^3, manifold means (thesis 3.4.2).
//! - [`gmm`]: the library's Gaussian mixtures, EM fitting, demonstration sets (thesis 3.6.3).
//! - [`mlp`]: a multilayer-perceptron regression baseline on candle (thesis 2.10, B.5).
//! - [`explore`]: exploration strategies and their comparison (thesis 3.6.1, Table 3.2).
//! - [`robot`]: URDF robots, forward kinematics, collision scenes and TTGO inverse kinematics
//!   (thesis 4.5, appendix B.2).
//! - [`ttgo_bench`]: TTGO against uniform initialization with the same local solver (thesis
//!   appendix B.1).

#![warn(missing_docs)]

pub mod ergodic;
mod error;
pub mod explore;
pub mod gmm;
pub mod mlp;
pub mod quaternion;
pub mod robot;
pub mod ttgo_bench;
pub mod ttpi;

pub use error::{Error, Result};
