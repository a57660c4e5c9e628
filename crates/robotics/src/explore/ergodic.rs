//! Strategy 1: ergodic exploration, an adapter over [`crate::ergodic`].
//!
//! PLACEHOLDER until the controller is merged.

use super::Strategy;
use crate::error::{Error, Result};
use crate::gmm::Gmm;

/// Settings of the ergodic controller used as an exploration strategy.
#[derive(Clone, Debug, Default)]
pub struct ErgodicStrategyParams {}

/// Per-mixture pre-processing of the ergodic controller (Fourier coefficients).
pub struct ErgodicPrepared {}

impl ErgodicPrepared {
    /// Pre-processes `gmm`.
    ///
    /// # Errors
    /// Always, for now.
    pub fn new(_gmm: &Gmm, _p: &ErgodicStrategyParams, _speed: f64, _dt: f64) -> Result<Self> {
        Err(Error::param(
            "strategies",
            "the ergodic controller is not available yet",
        ))
    }
    /// A fresh controller as a strategy.
    ///
    /// # Errors
    /// Controller errors.
    pub fn strategy(&self) -> Result<Box<dyn Strategy>> {
        Err(Error::param(
            "strategies",
            "the ergodic controller is not available yet",
        ))
    }
}
