//! Gradients by finite differences that never leave a box.

use super::objective::Objective;
use super::validate_bounds;
use crate::error::{Error, Result};

/// Gradient by finite differences of a value closure, `2 d + 1` calls of `f` per gradient.
///
/// Coordinate `i` uses the step `h_i = cbrt(EPS) * max(1, |x_i|)` (the step that balances
/// the `h²` truncation error against the `EPS / h` rounding error of a central difference),
/// rounded so that `x_i + h_i` is exact:
/// - central, `(f(x + h e_i) - f(x - h e_i)) / 2h`, when both points are inside the bounds;
/// - otherwise one-sided of second order toward the interior,
///   `(-3 f(x) + 4 f(x + h e_i) - f(x + 2h e_i)) / 2h` (or its mirror), with `h` shrunk to
///   half the room left when the room is less than `2 h_i`;
/// - 0 when the coordinate has no room at all (`lower == upper`: a frozen variable).
///
/// The truncation error is at most `h² max|f'''| / 6` (central) or `h² max|f'''|`
/// (one-sided). Without bounds ([`FiniteDiff::new`]) every difference is central. Give
/// [`FiniteDiff::with_bounds`] the same box as the solver when `f` is undefined outside it.
pub struct FiniteDiff<F> {
    ndim: usize,
    f: F,
    bounds: Option<(Vec<f64>, Vec<f64>)>,
}

impl<F: Fn(&[f64]) -> f64 + Sync> FiniteDiff<F> {
    /// Wrap `f`, a function of `ndim` variables, with no bounds.
    pub fn new(ndim: usize, f: F) -> Self {
        FiniteDiff {
            ndim,
            f,
            bounds: None,
        }
    }

    /// Keep every evaluation inside `[lower, upper]` (infinite entries allowed).
    ///
    /// # Errors
    /// [`Error::Shape`] if a bound's length is not `ndim`; [`Error::InvalidParam`] for a NaN
    /// bound or `lower_i > upper_i`.
    pub fn with_bounds(mut self, lower: &[f64], upper: &[f64]) -> Result<Self> {
        if lower.len() != self.ndim || upper.len() != self.ndim {
            return Err(Error::shape(format!(
                "FiniteDiff of {} variables given bounds of lengths {} and {}",
                self.ndim,
                lower.len(),
                upper.len()
            )));
        }
        validate_bounds(lower, upper)?;
        self.bounds = Some((lower.to_vec(), upper.to_vec()));
        Ok(self)
    }

    fn clamp(&self, i: usize, v: f64) -> f64 {
        match &self.bounds {
            Some((lo, hi)) => v.clamp(lo[i], hi[i]),
            None => v,
        }
    }

    fn room(&self, i: usize, xi: f64) -> (f64, f64) {
        match &self.bounds {
            Some((lo, hi)) => ((xi - lo[i]).max(0.0), (hi[i] - xi).max(0.0)),
            None => (f64::INFINITY, f64::INFINITY),
        }
    }
}

impl<F: Fn(&[f64]) -> f64 + Sync> Objective for FiniteDiff<F> {
    fn ndim(&self) -> usize {
        self.ndim
    }
    fn value(&self, x: &[f64]) -> f64 {
        (self.f)(x)
    }
    fn value_grad(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        let f0 = (self.f)(x);
        let step = f64::EPSILON.cbrt();
        let mut xt = x.to_vec();
        for i in 0..x.len() {
            let xi = x[i];
            let h = step * xi.abs().max(1.0);
            let (down, up) = self.room(i, xi);
            grad[i] = if down >= h && up >= h {
                let xp = xi + h;
                let xm = xi - h;
                xt[i] = xp;
                let fp = (self.f)(&xt);
                xt[i] = xm;
                let fm = (self.f)(&xt);
                (fp - fm) / (xp - xm)
            } else if up > 0.0 || down > 0.0 {
                // One-sided toward the side with more room, shrunk to fit two steps.
                let sign = if up >= down { 1.0 } else { -1.0 };
                let room = up.max(down);
                let h = h.min(0.5 * room);
                // Rounding may put xi + 2 hs an ulp past the bound: clamp (an ulp of error).
                let x1 = self.clamp(i, xi + sign * h);
                let hs = x1 - xi;
                let x2 = self.clamp(i, xi + 2.0 * hs);
                if hs == 0.0 {
                    // Room below one ulp: no difference can resolve the slope.
                    xt[i] = xi;
                    grad[i] = 0.0;
                    continue;
                }
                xt[i] = x1;
                let f1 = (self.f)(&xt);
                xt[i] = x2;
                let f2 = (self.f)(&xt);
                (-3.0 * f0 + 4.0 * f1 - f2) / (2.0 * hs)
            } else {
                0.0
            };
            xt[i] = xi;
        }
        f0
    }
}
