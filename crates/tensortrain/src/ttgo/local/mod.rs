//! Bounded local refinement (thesis 4.4): the gradient-based solver that polishes each
//! candidate of the TT search inside the box `lower <= x <= upper`, with the task variables
//! frozen.
//!
//! - [`minimize_box`] (one start) and [`minimize_many`] (many starts, in parallel).
//! - [`Objective`]: value and gradient. Adapters: [`WithGradient`] (your gradient),
//!   [`DualFn`] (forward-mode [`Dual`] numbers from [`crate::autodiff`]; write the cost
//!   once, generic over [`Real`]), [`FiniteDiff`] (finite differences that stay inside the
//!   box), [`BatchObjective`] (a batched black box, minimized or maximized, with those
//!   differences).
//!
//! # Method
//!
//! A projected L-BFGS method in the style of Bertsekas's projected Newton method (a simpler
//! relative of L-BFGS-B: no generalized Cauchy point, no subspace minimization). At the
//! iterate `x` with gradient `g`:
//!
//! 1. The *projected gradient* `w = x - P(x - g)` (`P` clips into the box) is zero exactly at
//!    first-order (KKT) points; its infinity norm is the convergence measure.
//! 2. A coordinate is *eps-active* when it lies within `eps = min(|w|_inf, 1e-3 s_i)` of a
//!    bound and its gradient pushes it outward (`s_i` the box width, or `max(1, |x_i|)` on a
//!    half-infinite axis). On the other (*free*) coordinates the direction is the
//!    L-BFGS two-loop recursion restricted to those coordinates (curvature pairs whose
//!    restricted `s'y` is not positive are skipped); on eps-active coordinates it is scaled
//!    steepest descent `-gamma g_i`, so the direction is always a descent direction.
//!    Without curvature pairs, `gamma = 1 / max(1, |g|_2)` (a first step of length at most 1);
//!    afterwards `gamma = s'y / y'y` of the newest pair.
//! 3. Projected backtracking line search on the path `x(a) = P(x + a d)`, `a = 1, ...`,
//!    accepting the Armijo condition `f(x(a)) <= f(x) + 1e-4 g'(x(a) - x)`; steps shrink by
//!    safeguarded quadratic interpolation (factor in `[0.1, 0.5]`), by 10 after a non-finite
//!    value. The first trial calls `value_grad`, later trials `value` only (then `value_grad`
//!    once at the accepted point). If the quasi-Newton direction fails, the memory is cleared
//!    and projected steepest descent is tried before giving up.
//! 4. The pair `s = x_new - x`, `y = g_new - g` is stored when `s'y > EPS y'y` (the
//!    curvature condition; otherwise it is skipped), keeping the newest [`LocalParams::memory`].
//!
//! Iterates stay inside the box; the objective is never called outside it.
//!
//! # Stopping rules
//!
//! Checked in this order ([`LocalStop`]; none is an error, the report holds the best point):
//! - [`LocalStop::GradientTolerance`]: `|x - P(x - g)|_inf <= grad_tol`, checked at `x0` too
//!   and after every step.
//! - [`LocalStop::FunctionTolerance`]: the last accepted step decreased `f` by at most
//!   `f_tol * max(|f_old|, |f_new|)` (purely relative, so objectives whose minimum is 0 keep
//!   converging; a step with no decrease at all, possible at the rounding level of `f`,
//!   always stops here).
//! - [`LocalStop::MaxIters`]: `max_iters` accepted steps.
//! - [`LocalStop::LineSearchFailed`]: no sufficient decrease, along the quasi-Newton
//!   direction or projected steepest descent, before the step reaches the rounding level of
//!   `x` (`EPS * max(1, |x_i|)` in every coordinate).
//! - [`LocalStop::MaxEvals`]: the next objective call would exceed `max_evals` (which is a
//!   hard budget: a run never makes more calls).
//!
//! Accuracy: Armijo sees a decrease only above the rounding level `EPS |f|` of `f`, so the
//! gradient can be driven down to about `sqrt(2 lambda_max EPS |f|)` (`lambda_max` the
//! Hessian's largest eigenvalue), not further; a `grad_tol` below that ends on
//! `FunctionTolerance` instead.
//!
//! # Frozen variables
//!
//! A coordinate with `lower[i] == upper[i]` is frozen: it equals that bound throughout, its
//! gradient entry is ignored (set to 0), and it never enters the curvature pairs. This is how
//! the TTGO pipeline freezes the task variables: pass `lower[i] = upper[i] = task value`.
//!
//! # Input conventions
//!
//! `x0` is clipped into the box (candidates from a TT grid may sit an ulp outside it); a
//! non-finite `x0` entry is an error. Infinite bounds are allowed (`-inf` below, `+inf`
//! above). A non-finite value or gradient at the clipped `x0` is an error; later non-finite
//! values count as a failed trial step (the line search backtracks).
//!
//! ```
//! use tensortrain::ttgo::local::{minimize_box, LocalParams, LocalStop, WithGradient};
//! // min (x0 - 2)^2 + (x1 + 1)^2 on [0, 1] x [-5, 5], with x2 frozen at 0.5.
//! let obj = WithGradient::new(
//!     3,
//!     |x: &[f64]| (x[0] - 2.0).powi(2) + (x[1] + 1.0).powi(2) + x[2],
//!     |x: &[f64], g: &mut [f64]| {
//!         g[0] = 2.0 * (x[0] - 2.0);
//!         g[1] = 2.0 * (x[1] + 1.0);
//!         g[2] = 1.0;
//!     },
//! );
//! let lo = [0.0, -5.0, 0.5];
//! let hi = [1.0, 5.0, 0.5];
//! let r = minimize_box(&obj, &[0.5, 3.0, 0.5], &lo, &hi, &LocalParams::default())?;
//! assert_eq!(r.stop, LocalStop::GradientTolerance);
//! assert_eq!(r.x[0], 1.0); // active upper bound
//! assert!((r.x[1] + 1.0).abs() < 1e-8);
//! assert_eq!(r.x[2], 0.5); // frozen
//! # Ok::<(), tensortrain::Error>(())
//! ```

mod batch_objective;
mod fd;
mod golden;
mod lbfgsb;
mod objective;
mod params;
#[cfg(test)]
mod tests;

/// Forward-mode dual numbers moved to [`crate::autodiff`]; these names stay here for one
/// release so that code written against `ttgo::local` keeps compiling.
pub use crate::autodiff::{Dual, Real};
pub use batch_objective::BatchObjective;
pub use fd::FiniteDiff;
pub use golden::golden_section;
pub use objective::{DualFn, Objective, WithGradient};
pub use params::{
    LocalParams, LocalReport, LocalStop, DEFAULT_F_TOL, DEFAULT_GRAD_TOL, DEFAULT_MAX_EVALS,
    DEFAULT_MAX_ITERS, DEFAULT_MEMORY,
};

use crate::error::{Error, Result};
use rayon::prelude::*;

/// Check `lower`/`upper` entrywise: no NaN, `lower_i <= upper_i`, `lower_i < +inf`,
/// `upper_i > -inf`.
pub(crate) fn validate_bounds(lower: &[f64], upper: &[f64]) -> Result<()> {
    for (i, (&l, &h)) in lower.iter().zip(upper).enumerate() {
        if l.is_nan() || l == f64::INFINITY {
            return Err(Error::param(
                "lower",
                format!("lower[{i}] = {l}; must be a number below +inf"),
            ));
        }
        if h.is_nan() || h == f64::NEG_INFINITY {
            return Err(Error::param(
                "upper",
                format!("upper[{i}] = {h}; must be a number above -inf"),
            ));
        }
        if l > h {
            return Err(Error::param(
                "lower",
                format!("lower[{i}] = {l} > upper[{i}] = {h}"),
            ));
        }
    }
    Ok(())
}

/// Everything that can be checked before the first evaluation, x0 aside.
fn validate(d: usize, lower: &[f64], upper: &[f64], params: &LocalParams) -> Result<()> {
    params.validate()?;
    if lower.len() != d || upper.len() != d {
        return Err(Error::shape(format!(
            "objective of {d} variables given bounds of lengths {} (lower) and {} (upper)",
            lower.len(),
            upper.len()
        )));
    }
    validate_bounds(lower, upper)
}

/// `x0` clipped into the box, or an error for a non-finite entry.
fn clip_start(x0: &[f64], lower: &[f64], upper: &[f64]) -> Result<Vec<f64>> {
    if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
        return Err(Error::param(
            "x0",
            format!("x0[{i}] = {}; the start point must be finite", x0[i]),
        ));
    }
    Ok(x0
        .iter()
        .zip(lower.iter().zip(upper))
        .map(|(&v, (&l, &h))| v.clamp(l, h))
        .collect())
}

/// Minimize `obj` over the box `lower <= x <= upper` from `x0`, by projected L-BFGS (see the
/// [module docs](self) for the method, the stopping rules and frozen variables).
///
/// `x0` is clipped into the box. Coordinates with `lower[i] == upper[i]` stay fixed.
///
/// # Errors
/// Before any evaluation: [`Error::InvalidParam`] for invalid `params`, a NaN bound,
/// `lower[i] > upper[i]`, or a non-finite `x0` entry; [`Error::Shape`] when `x0`, `lower` or
/// `upper` does not have `obj.ndim()` entries. After the first evaluation:
/// [`Error::Function`] when the value or gradient at the (clipped) `x0` is not finite; the
/// message prints `x0`.
pub fn minimize_box(
    obj: &dyn Objective,
    x0: &[f64],
    lower: &[f64],
    upper: &[f64],
    params: &LocalParams,
) -> Result<LocalReport> {
    let d = obj.ndim();
    validate(d, lower, upper, params)?;
    if x0.len() != d {
        return Err(Error::shape(format!(
            "objective of {d} variables given a start point of length {}",
            x0.len()
        )));
    }
    let x = clip_start(x0, lower, upper)?;
    lbfgsb::run(obj, x, lower, upper, params)
}

/// [`minimize_box`] from each row of `starts` (row-major, `rows x obj.ndim()`), in parallel
/// with rayon. Each run is independent and deterministic, so the reports (in row order) are
/// the same bits as sequential calls, with any number of threads.
///
/// # Errors
/// As [`minimize_box`], checked for every row before any evaluation (a non-finite objective
/// at a start is reported for the first such row); [`Error::Shape`] when `obj.ndim() == 0`
/// or `starts.len()` is not a multiple of it.
pub fn minimize_many(
    obj: &dyn Objective,
    starts: &[f64],
    lower: &[f64],
    upper: &[f64],
    params: &LocalParams,
) -> Result<Vec<LocalReport>> {
    let d = obj.ndim();
    validate(d, lower, upper, params)?;
    if d == 0 || !starts.len().is_multiple_of(d) {
        return Err(Error::shape(format!(
            "starts of length {} is not a whole number of rows of {d} variables",
            starts.len()
        )));
    }
    let clipped = starts
        .chunks(d)
        .map(|x0| clip_start(x0, lower, upper))
        .collect::<Result<Vec<_>>>()?;
    let reports: Vec<Result<LocalReport>> = clipped
        .into_par_iter()
        .map(|x| lbfgsb::run(obj, x, lower, upper, params))
        .collect();
    reports.into_iter().collect()
}
