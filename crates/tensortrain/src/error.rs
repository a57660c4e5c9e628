//! The library's one error type.
//!
//! Running out of an evaluation budget during cross approximation is *not* an error: it is a
//! [`crate::cross::StopReason`]. Errors are for input that cannot be used (bad parameters,
//! mismatched shapes, non-finite function values, unreadable files) and for numerical
//! breakdowns that no fallback could repair.

use std::fmt;

/// Result alias used throughout the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong in this crate.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A parameter is outside its allowed range; the message names the parameter and the range.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParam {
        /// Parameter name as the user spells it.
        name: &'static str,
        /// What is wrong and what is allowed.
        reason: String,
    },
    /// Shapes of inputs do not fit together (modes, ranks, batch sizes, axes).
    #[error("shape mismatch: {0}")]
    Shape(String),
    /// The user's function returned NaN or an infinite value.
    #[error("the function returned {value} at multi-index {idx:?}{}; TT methods need finite values (clamp, or transform the function, e.g. log/exp)", PointSuffix(.x))]
    NonFinite {
        /// Multi-index where the value was produced.
        idx: Vec<usize>,
        /// Corresponding point, when the function lives on a domain.
        x: Option<Vec<f64>>,
        /// The offending value.
        value: f64,
    },
    /// The user's function reported an error of its own.
    #[error("the function failed: {0}")]
    Function(String),
    /// A matrix that must be symmetric positive definite (a covariance) is not; the message
    /// names the matrix and the entry or pivot that fails.
    #[error("not symmetric positive definite: {0}")]
    NotPositiveDefinite(String),
    /// A dense linear-algebra routine failed even after its fallbacks.
    #[error("linear algebra failure: {0}")]
    Linalg(String),
    /// A model file is malformed, truncated, corrupt or of an unsupported version.
    #[error("model file: {0}")]
    Format(String),
    /// An operating-system I/O error.
    #[error("i/o: {0}")]
    Io(#[from] std::io::Error),
    /// A point lies outside the domain, or a coordinate is not a number.
    #[error("outside the domain: {0}")]
    OutOfDomain(String),
    /// A computation would need more memory than allowed.
    #[error("too large: {0}")]
    TooLarge(String),
    /// A source string is not a valid expression ([`crate::func::expr`]); the message shows
    /// the source with a caret under the offending character.
    #[error("invalid expression: {0}")]
    Expr(#[from] crate::func::expr::ParseError),
}

struct PointSuffix<'a>(&'a Option<Vec<f64>>);

impl fmt::Display for PointSuffix<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(x) => write!(f, " (point {x:?})"),
            None => Ok(()),
        }
    }
}

impl Error {
    /// Shorthand for [`Error::InvalidParam`].
    pub fn param(name: &'static str, reason: impl Into<String>) -> Self {
        Error::InvalidParam {
            name,
            reason: reason.into(),
        }
    }

    /// Shorthand for [`Error::Shape`].
    pub fn shape(msg: impl Into<String>) -> Self {
        Error::Shape(msg.into())
    }
}
