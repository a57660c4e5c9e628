//! Parameters of TT sampling, validated before any work.

use crate::error::{Error, Result};

/// Default sample priority: `0`, exact sampling (Algorithm 1).
pub const DEFAULT_ALPHA: f64 = 0.0;
/// Default seed.
pub const DEFAULT_SEED: u64 = 0;
/// Default for spreading continuous-axis samples over their cells: off (samples are nodes).
pub const DEFAULT_SPREAD: bool = false;

/// Parameters of [`TtDistribution::sample`](super::TtDistribution::sample) and
/// [`TtDistribution::sample_points`](super::TtDistribution::sample_points).
///
/// ```
/// use tensortrain::sample::SampleParams;
/// let p = SampleParams::default().alpha(0.5).seed(7).spread(true);
/// assert!(p.validate().is_ok());
/// assert!(SampleParams::default().alpha(1.0).validate().is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleParams {
    /// Sample priority `alpha` in `[0, 1)` (thesis Algorithm 4): each conditional is
    /// replaced by `(p / max p)^(1 / (1 - alpha))`, renormalized. `0` samples the
    /// distribution exactly; values towards 1 concentrate the samples on the modes.
    pub alpha: f64,
    /// Seed of the random stream; the same seed gives the same samples for any thread count.
    pub seed: u64,
    /// For [`sample_points`](super::TtDistribution::sample_points) only: spread a
    /// continuous-axis sample uniformly over the cell of its node (between the midpoints to
    /// the neighbouring nodes; the end cells reach the axis bounds). Discrete axes are exact.
    pub spread: bool,
}

impl Default for SampleParams {
    fn default() -> Self {
        SampleParams {
            alpha: DEFAULT_ALPHA,
            seed: DEFAULT_SEED,
            spread: DEFAULT_SPREAD,
        }
    }
}

impl SampleParams {
    /// Check the parameters.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] naming `alpha` if it is NaN or outside `[0, 1)`.
    pub fn validate(&self) -> Result<()> {
        if !(self.alpha >= 0.0 && self.alpha < 1.0) {
            return Err(Error::param(
                "alpha",
                format!(
                    "the sample priority must be in [0, 1) (0 = exact sampling), got {}",
                    self.alpha
                ),
            ));
        }
        Ok(())
    }
}

setters!(SampleParams {
    alpha: f64,
    seed: u64,
    spread: bool,
});
