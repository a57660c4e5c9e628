//! Parameters of [`super::minimize_box`], their validation, and what a run returns.

use crate::error::{Error, Result};
use std::fmt;

/// Default cap on iterations (accepted steps).
pub const DEFAULT_MAX_ITERS: usize = 100;
/// Default tolerance on the infinity norm of the projected gradient `x - P(x - g)`.
pub const DEFAULT_GRAD_TOL: f64 = 1e-8;
/// Default tolerance on the relative decrease of one step,
/// `(f_old - f_new) <= f_tol * max(|f_old|, |f_new|)`. About `4500 * EPS`: below it a
/// decrease is at the rounding level of `f` itself for most objectives.
pub const DEFAULT_F_TOL: f64 = 1e-12;
/// Default number of curvature pairs `(s, y)` kept by the L-BFGS memory.
pub const DEFAULT_MEMORY: usize = 7;
/// Default hard budget of objective calls (each `value` or `value_grad` call counts one).
pub const DEFAULT_MAX_EVALS: usize = 1000;

/// Parameters of [`super::minimize_box`]; validated before the first evaluation.
///
/// ```
/// use tensortrain::ttgo::local::LocalParams;
/// let p = LocalParams::default().max_iters(50).grad_tol(1e-6).memory(5);
/// assert_eq!(p.max_iters, 50);
/// assert!(p.validate().is_ok());
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct LocalParams {
    /// Largest number of iterations, i.e. accepted steps (`>= 1`).
    pub max_iters: usize,
    /// Stop when `max_i |x_i - P(x - g)_i| <= grad_tol` (finite, `>= 0`); this is zero exactly
    /// at points satisfying the first-order (KKT) conditions of the box problem.
    pub grad_tol: f64,
    /// Stop when an accepted step decreases `f` by at most `f_tol * max(|f_old|, |f_new|)`
    /// (finite, `>= 0`).
    pub f_tol: f64,
    /// Number of curvature pairs kept (`>= 1`).
    pub memory: usize,
    /// Hard budget of objective calls, the one at `x0` included (`>= 1`). A call of
    /// [`super::Objective::value`] and one of [`super::Objective::value_grad`] count one each,
    /// whatever they cost inside (a [`super::FiniteDiff`] gradient costs `2 d + 1` calls of
    /// the wrapped function).
    pub max_evals: usize,
}

impl Default for LocalParams {
    fn default() -> Self {
        LocalParams {
            max_iters: DEFAULT_MAX_ITERS,
            grad_tol: DEFAULT_GRAD_TOL,
            f_tol: DEFAULT_F_TOL,
            memory: DEFAULT_MEMORY,
            max_evals: DEFAULT_MAX_EVALS,
        }
    }
}

impl LocalParams {
    /// Check every field against its documented range.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] naming the first offending field.
    pub fn validate(&self) -> Result<()> {
        if self.max_iters == 0 {
            return Err(Error::param("max_iters", "must be >= 1"));
        }
        if !(self.grad_tol.is_finite() && self.grad_tol >= 0.0) {
            return Err(Error::param(
                "grad_tol",
                format!("must be finite and >= 0, got {}", self.grad_tol),
            ));
        }
        if !(self.f_tol.is_finite() && self.f_tol >= 0.0) {
            return Err(Error::param(
                "f_tol",
                format!("must be finite and >= 0, got {}", self.f_tol),
            ));
        }
        if self.memory == 0 {
            return Err(Error::param("memory", "must be >= 1"));
        }
        if self.max_evals == 0 {
            return Err(Error::param("max_evals", "must be >= 1"));
        }
        Ok(())
    }
}

/// Why [`super::minimize_box`] stopped. Every reason is a result, not an error: the report
/// always holds the best point found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LocalStop {
    /// The projected gradient's infinity norm fell to [`LocalParams::grad_tol`] (first-order
    /// optimal). Also returned when every variable is frozen.
    GradientTolerance,
    /// An accepted step decreased `f` by a relative amount of at most [`LocalParams::f_tol`].
    FunctionTolerance,
    /// [`LocalParams::max_iters`] steps were taken.
    MaxIters,
    /// The next objective call would have exceeded [`LocalParams::max_evals`].
    MaxEvals,
    /// Neither the quasi-Newton direction nor the projected steepest-descent direction gave
    /// sufficient decrease down to a step at the rounding level of `x` (typically: at the
    /// optimum to the accuracy of the gradient, or an inaccurate gradient).
    LineSearchFailed,
}

impl fmt::Display for LocalStop {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            LocalStop::GradientTolerance => "projected gradient below tolerance",
            LocalStop::FunctionTolerance => "relative decrease below tolerance",
            LocalStop::MaxIters => "iteration limit reached",
            LocalStop::MaxEvals => "evaluation budget exhausted",
            LocalStop::LineSearchFailed => "line search failed to decrease the objective",
        })
    }
}

/// What one run of [`super::minimize_box`] returns.
#[derive(Clone, Debug, PartialEq)]
pub struct LocalReport {
    /// Best point found (inside the box; frozen coordinates equal their bound).
    pub x: Vec<f64>,
    /// Objective value at [`LocalReport::x`].
    pub value: f64,
    /// Objective value at the start point (after clipping into the box).
    pub initial_value: f64,
    /// Accepted steps.
    pub iters: usize,
    /// Objective calls (`value` and `value_grad` count one each).
    pub evals: usize,
    /// Infinity norm of the projected gradient at the last point where the gradient was
    /// computed (the returned point, unless the run stopped on the budget mid line search).
    pub proj_grad: f64,
    /// Why the run stopped.
    pub stop: LocalStop,
}

impl fmt::Display for LocalReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "f {:.6e} -> {:.6e} in {} iterations, {} evaluations, |P grad| {:.2e}: {}",
            self.initial_value, self.value, self.iters, self.evals, self.proj_grad, self.stop
        )
    }
}

setters!(LocalParams {
    max_iters: usize,
    grad_tol: f64,
    f_tol: f64,
    memory: usize,
    max_evals: usize,
});
