//! Counting, caching and finiteness checking around a [`TensorFn`].
//! OWNED BY THE CROSS WORK: to be implemented.

use super::TensorFn;

/// Evaluation statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EvalStats {
    /// Distinct multi-indices sent to the user's function.
    pub evals: usize,
    /// Requests served from the cache.
    pub cache_hits: usize,
}

/// A caching, counting, budgeted wrapper around a [`TensorFn`].
pub struct Cached<'a, F: ?Sized> {
    _f: &'a F,
}

impl<'a, F: TensorFn + ?Sized> Cached<'a, F> {
    /// Wrap `f`.
    pub fn new(f: &'a F) -> Self {
        Cached { _f: f }
    }
}
