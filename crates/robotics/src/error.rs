//! The crate's one error type.

/// Result alias used throughout the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong in this crate.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A parameter is outside its allowed range; the message names it and the range.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParam {
        /// Parameter name as the user spells it.
        name: &'static str,
        /// What is wrong and what is allowed.
        reason: String,
    },
    /// Shapes of inputs do not fit together.
    #[error("shape mismatch: {0}")]
    Shape(String),
    /// A quaternion that should be a unit quaternion is not (its norm is outside the tolerance).
    #[error("not a unit quaternion: norm {norm} differs from 1 by more than {tol:e} (normalize it first)")]
    NonUnitQuaternion {
        /// The norm of the rejected quaternion.
        norm: f64,
        /// The tolerance on `|norm - 1|`.
        tol: f64,
    },
    /// A robot description, scene or robot task that cannot be used (a malformed URDF, a
    /// joint without limits, a tip link not on the chain, a bad scene shape...); the message
    /// names the element and says how to fix it.
    #[error("{0}")]
    Robot(String),
    /// A run was stopped by its caller (a progress callback's `Break`, a stop flag) before it
    /// had a result to return: the reward cross of a fresh TTPI run
    /// ([`crate::ttpi::train_with_progress`]), an evaluation or a rollout
    /// ([`crate::ttpi::EvalParams::stop`], [`crate::ttpi::rollout_stoppable`]). The message
    /// says what was stopped and how far it got.
    #[error("interrupted: {0}")]
    Interrupted(String),
    /// The neural-network backend (candle) failed, e.g. out of memory.
    #[error("{0}")]
    Backend(String),
    /// An error from the tensor-train library.
    #[error(transparent)]
    Tt(#[from] tensortrain::Error),
}

impl Error {
    /// An [`Error::InvalidParam`].
    pub fn param(name: &'static str, reason: impl Into<String>) -> Self {
        Error::InvalidParam {
            name,
            reason: reason.into(),
        }
    }
    /// An [`Error::Robot`].
    pub fn robot(msg: impl Into<String>) -> Self {
        Error::Robot(msg.into())
    }
    /// An [`Error::Shape`].
    pub fn shape(msg: impl Into<String>) -> Self {
        Error::Shape(msg.into())
    }
}
