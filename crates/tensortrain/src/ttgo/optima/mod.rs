//! Optima of arbitrary TTs (thesis 4.3.3) and normalization to a positive range (4.3.4).
//!
//! The search of [`super::search`] finds maxima of `|P|`. For a TT `P` of either sign:
//!
//! 1. `x_a = argmax |P|` by the search on `P`;
//! 2. `x_b = argmax |P - P(x_a)|` by the search on the shifted TT `P - P(x_a)` (TT algebra,
//!    [`TensorTrain::add_scalar`], inner ranks grow by 1). If `P(x_a) >= 0` it is the
//!    maximum (`|P| <= P(x_a)`), so `P - P(x_a) <= 0` everywhere and its largest magnitude
//!    sits at the minimum of `P`: `x_b` is the minimizer. If `P(x_a) < 0`, symmetrically
//!    `x_a` is the minimizer and `x_b` the maximizer;
//! 3. the minimum and maximum are the smaller and the larger of `P(x_a)`, `P(x_b)`.
//!
//! Both steps are exact when the search is (a beam covering all prefixes), and otherwise as
//! good as the search. [`normalize`] then maps `P` affinely so its extrema become `[lo, hi]`:
//!
//! ```text
//! P_hat = lo + (P - p_min) (hi - lo) / (p_max - p_min),
//! ```
//!
//! which is nonnegative everywhere (when the extrema are the true ones) once `lo >= 0`: the
//! form in which TTGO searches arbitrary objectives.
//!
//! ```
//! use tensortrain::ttgo::optima::{extrema, normalize};
//! use tensortrain::ttgo::search::SearchParams;
//! use tensortrain::TensorTrain;
//! let tt = TensorTrain::rank1(&[vec![1.0, -3.0, 2.0], vec![1.0, 0.5]]).unwrap();
//! let e = extrema(&tt, &SearchParams::default())?;
//! assert_eq!((e.min.idx.clone(), e.min.value), (vec![1, 0], -3.0));
//! assert_eq!((e.max.idx.clone(), e.max.value), (vec![2, 0], 2.0));
//! let n = normalize(&tt, &e, 1.0, 2.0)?;
//! assert!((n.eval(&[1, 0]) - 1.0).abs() < 1e-12 && (n.eval(&[2, 0]) - 2.0).abs() < 1e-12);
//! # Ok::<(), tensortrain::Error>(())
//! ```

use super::search::{top_k, Candidate, SearchParams};
use crate::error::{Error, Result};
use crate::TensorTrain;

/// The minimum and the maximum of a TT found by [`extrema`].
#[derive(Clone, Debug, PartialEq)]
pub struct Extrema {
    /// Multi-index and value of the smallest entry found.
    pub min: Candidate,
    /// Multi-index and value of the largest entry found.
    pub max: Candidate,
}

/// `argmax |P|` (thesis 4.3.2): the best candidate of [`top_k`] with `params.top_k` ignored
/// (one candidate), its value re-evaluated on `tt` itself.
///
/// # Errors
/// As [`top_k`].
pub fn argmax_abs(tt: &TensorTrain, params: &SearchParams) -> Result<Candidate> {
    let p = params.clone().top_k(1);
    let best = top_k(tt, &p)?
        .into_iter()
        .next()
        .ok_or_else(|| Error::Linalg("the search returned no candidate".into()))?;
    let value = tt.eval(&best.idx);
    Ok(Candidate {
        idx: best.idx,
        value,
    })
}

/// Minimum and maximum of `P` by two searches (thesis 4.3.3, see the module docs); values are
/// evaluated on `tt`.
///
/// # Errors
/// As [`top_k`].
pub fn extrema(tt: &TensorTrain, params: &SearchParams) -> Result<Extrema> {
    let a = argmax_abs(tt, params)?;
    let shifted = tt.add_scalar(-a.value);
    let b = argmax_abs(&shifted, params)?;
    let b = Candidate {
        value: tt.eval(&b.idx),
        idx: b.idx,
    };
    let (min, max) = if b.value < a.value { (b, a) } else { (a, b) };
    Ok(Extrema { min, max })
}

/// The affine image `lo + (P - p_min) (hi - lo) / (p_max - p_min)` of `tt` (thesis 4.3.4),
/// built with TT algebra (inner ranks grow by 1): it equals `lo` at `extrema.min.idx` and
/// `hi` at `extrema.max.idx`, up to rounding.
///
/// # Errors
/// [`Error::InvalidParam`] naming `lo`/`hi` unless both are finite with `hi > lo`, or
/// naming `extrema` if its values are not finite or `p_max <= p_min` (a constant TT, or
/// extrema from another TT).
pub fn normalize(tt: &TensorTrain, extrema: &Extrema, lo: f64, hi: f64) -> Result<TensorTrain> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Err(Error::param(
            "lo, hi",
            format!("need finite bounds with hi > lo, got lo = {lo}, hi = {hi}"),
        ));
    }
    let (pmin, pmax) = (extrema.min.value, extrema.max.value);
    if !(pmin.is_finite() && pmax.is_finite()) {
        return Err(Error::param(
            "extrema",
            format!("values must be finite, got min {pmin}, max {pmax}"),
        ));
    }
    if pmax <= pmin {
        return Err(Error::param(
            "extrema",
            format!(
                "need p_max > p_min, got p_min = {pmin}, p_max = {pmax}: the tensor train is \
                 constant (nothing to normalize) or the extrema belong to another one"
            ),
        ));
    }
    let s = (hi - lo) / (pmax - pmin);
    if !s.is_finite() {
        return Err(Error::param(
            "lo, hi",
            format!("the scale (hi - lo) / (p_max - p_min) = {s} is not finite"),
        ));
    }
    Ok(tt.scale(s).add_scalar(lo - s * pmin))
}

#[cfg(test)]
mod tests;
