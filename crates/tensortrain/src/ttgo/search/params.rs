//! Parameters of [`super::top_k`], their defaults and their validation.

use crate::error::{Error, Result};

/// Default beam width `N`: partial candidates kept per axis (thesis Algorithm 5 uses 100 in
/// its experiments).
pub const DEFAULT_BEAM: usize = 100;
/// Default number of candidates returned.
pub const DEFAULT_TOP_K: usize = 1;
/// Default number of beam sweeps `n_sweeps` of Algorithm 5.
pub const DEFAULT_SWEEPS: usize = 1;
/// Default weight `epsilon` of a child that is not a local peak of its conditional mass
/// (Algorithm 5 line 8).
pub const DEFAULT_PEAK_EPSILON: f64 = 1e-3;
/// Default cap on coordinate-wise passes over the axes per returned candidate.
pub const DEFAULT_COORDINATE_SWEEPS: usize = 1;

/// Parameters of the deterministic top-k search ([`super::top_k`]); validated before any
/// work by [`SearchParams::validate`].
///
/// ```
/// use tensortrain::ttgo::search::SearchParams;
/// let p = SearchParams::default().beam(200).top_k(10).continuous(Some(vec![true, false]));
/// assert!(p.validate(2).is_ok());
/// assert!(p.validate(3).is_err()); // `continuous` has the wrong length
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct SearchParams {
    /// Beam width `N >= 1`: partial candidates kept after each axis.
    pub beam: usize,
    /// Number `K` of distinct candidates returned, `1..=beam`.
    pub top_k: usize,
    /// Beam sweeps `n_sweeps >= 1` (Algorithm 5): sweep `s >= 1` fixes the first `s` axes to
    /// the best candidate found so far and runs the beam again over the remaining axes.
    /// Values above `ndim` act as `ndim`.
    pub sweeps: usize,
    /// Weight `epsilon` in `(0, 1]` of a child that is not a strict local peak of the
    /// conditional mass along its (continuous) axis; `1` disables the peak priority.
    pub peak_epsilon: f64,
    /// Per axis: `true` applies the local-peak priority (a continuous axis, where neighbouring
    /// indices are neighbouring points), `false` ranks by mass alone (a discrete axis).
    /// `None`: every axis is continuous.
    pub continuous: Option<Vec<bool>>,
    /// Cap on coordinate-wise passes over the axes applied to each returned candidate (each
    /// axis in turn moves to the exact best index with the others fixed); `0` disables them.
    /// Passes stop early once no candidate moves.
    pub coordinate_sweeps: usize,
}

impl Default for SearchParams {
    fn default() -> Self {
        SearchParams {
            beam: DEFAULT_BEAM,
            top_k: DEFAULT_TOP_K,
            sweeps: DEFAULT_SWEEPS,
            peak_epsilon: DEFAULT_PEAK_EPSILON,
            continuous: None,
            coordinate_sweeps: DEFAULT_COORDINATE_SWEEPS,
        }
    }
}

impl SearchParams {
    /// Whether axis `k` gets the local-peak priority.
    pub(crate) fn is_continuous(&self, k: usize) -> bool {
        self.continuous.as_ref().is_none_or(|c| c[k])
    }

    /// Check every parameter for a TT of `ndim` axes.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] naming the parameter and its allowed range.
    pub fn validate(&self, ndim: usize) -> Result<()> {
        if self.beam == 0 {
            return Err(Error::param("beam", "must be >= 1, got 0"));
        }
        if self.top_k == 0 || self.top_k > self.beam {
            return Err(Error::param(
                "top_k",
                format!(
                    "must be in 1..=beam (beam = {}), got {}",
                    self.beam, self.top_k
                ),
            ));
        }
        if self.sweeps == 0 {
            return Err(Error::param("sweeps", "must be >= 1, got 0"));
        }
        if !(self.peak_epsilon > 0.0 && self.peak_epsilon <= 1.0) {
            return Err(Error::param(
                "peak_epsilon",
                format!("must be in (0, 1], got {}", self.peak_epsilon),
            ));
        }
        if let Some(c) = &self.continuous {
            if c.len() != ndim {
                return Err(Error::param(
                    "continuous",
                    format!("needs one flag per axis ({ndim}), got {} flags", c.len()),
                ));
            }
        }
        Ok(())
    }
}

setters!(SearchParams {
    beam: usize,
    top_k: usize,
    sweeps: usize,
    peak_epsilon: f64,
    continuous: Option<Vec<bool>>,
    coordinate_sweeps: usize,
});
