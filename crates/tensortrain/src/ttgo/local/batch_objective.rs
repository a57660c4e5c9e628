//! [`BatchObjective`]: a batched black box, minimized or maximized inside a box, as the local
//! solver's [`Objective`].

use super::fd::FiniteDiff;
use super::objective::Objective;
use super::validate_bounds;
use crate::error::{Error, Result};
use crate::func::{BatchFn, MapValues, ValueMap};

/// A [`BatchFn`] `f` seen as a cost to minimize inside the box `lower <= x <= upper`:
/// `C = f` ([`BatchObjective::minimize`]) or `C = -f` ([`BatchObjective::maximize`], for a
/// density or a reward).
///
/// It is both the cost that the TTGO pipeline approximates (as a [`BatchFn`], signed) and the
/// objective that its local solver polishes candidates with (as an [`Objective`]), so a
/// function with no derivative code (an expression, a simulator, a test function) goes
/// through the whole pipeline with one adapter:
/// - [`Objective::value`] evaluates `f` at one point (a batch of one row); an error of `f`
///   becomes NaN, which the solver treats as a failed step;
/// - [`Objective::value_grad`] differentiates by [`FiniteDiff`] restricted to the box
///   (central differences inside, second-order one-sided ones at a bound, `2 d + 1` calls),
///   so `f` is never evaluated outside it.
///
/// ```
/// use tensortrain::func::PointFn;
/// use tensortrain::ttgo::local::{minimize_box, BatchObjective, LocalParams, Objective};
/// // Maximize the density exp(-(x - 0.3)^2) on [0, 1]: the cost is its negative.
/// let f = PointFn::new(1, |x: &[f64]| (-(x[0] - 0.3).powi(2)).exp());
/// let obj = BatchObjective::maximize(f, vec![0.0], vec![1.0])?;
/// assert_eq!(obj.value(&[0.3]), -1.0);
/// let r = minimize_box(&obj, &[0.9], obj.lower(), obj.upper(), &LocalParams::default())?;
/// assert!((r.x[0] - 0.3).abs() < 1e-6);
/// # Ok::<(), tensortrain::Error>(())
/// ```
pub struct BatchObjective<F> {
    f: MapValues<F, Sign>,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

/// Multiplication by `±1`.
struct Sign(f64);

impl ValueMap for Sign {
    fn map(&self, v: f64) -> f64 {
        self.0 * v
    }
}

impl<F: BatchFn> BatchObjective<F> {
    /// The cost `C = f` on the box `[lower, upper]` (infinite entries allowed).
    ///
    /// # Errors
    /// [`Error::Shape`] if a bound does not have `f.ndim()` entries; [`Error::InvalidParam`]
    /// for a NaN bound or `lower_i > upper_i`.
    pub fn minimize(f: F, lower: Vec<f64>, upper: Vec<f64>) -> Result<Self> {
        Self::with_sign(f, 1.0, lower, upper)
    }

    /// The cost `C = -f` on the box `[lower, upper]`: minimizing it maximizes `f`.
    ///
    /// # Errors
    /// As [`BatchObjective::minimize`].
    pub fn maximize(f: F, lower: Vec<f64>, upper: Vec<f64>) -> Result<Self> {
        Self::with_sign(f, -1.0, lower, upper)
    }

    fn with_sign(f: F, sign: f64, lower: Vec<f64>, upper: Vec<f64>) -> Result<Self> {
        let d = f.ndim();
        if lower.len() != d || upper.len() != d {
            return Err(Error::shape(format!(
                "a function of {d} variables given bounds of lengths {} (lower) and {} (upper)",
                lower.len(),
                upper.len()
            )));
        }
        validate_bounds(&lower, &upper)?;
        Ok(BatchObjective {
            f: MapValues::new(f, Sign(sign)),
            lower,
            upper,
        })
    }

    /// `1.0` when minimizing `f`, `-1.0` when maximizing it (the cost is `sign * f`).
    pub fn sign(&self) -> f64 {
        self.f.map().0
    }

    /// Whether the cost is `-f`.
    pub fn is_maximized(&self) -> bool {
        self.sign() < 0.0
    }

    /// Lower bounds of the box.
    pub fn lower(&self) -> &[f64] {
        &self.lower
    }

    /// Upper bounds of the box.
    pub fn upper(&self) -> &[f64] {
        &self.upper
    }

    /// The wrapped function (unsigned).
    pub fn inner(&self) -> &F {
        self.f.inner()
    }

    /// The cost at one point, NaN if `f` fails there.
    fn point(&self, x: &[f64]) -> f64 {
        let mut out = [0.0];
        match self.f.eval_points(x, &mut out) {
            Ok(()) => out[0],
            Err(_) => f64::NAN,
        }
    }
}

impl<F: BatchFn> BatchFn for BatchObjective<F> {
    fn ndim(&self) -> usize {
        self.f.ndim()
    }
    /// The signed cost `sign * f` of every row.
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        self.f.eval_points(x, out)
    }
}

impl<F: BatchFn> Objective for BatchObjective<F> {
    fn ndim(&self) -> usize {
        self.f.ndim()
    }
    fn value(&self, x: &[f64]) -> f64 {
        self.point(x)
    }
    fn value_grad(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        // The bounds were validated by the constructor, so this cannot fail for a point of
        // the right length; a wrong length gets NaN rather than a panic.
        match FiniteDiff::new(x.len(), |y: &[f64]| self.point(y))
            .with_bounds(&self.lower, &self.upper)
        {
            Ok(fd) => fd.value_grad(x, grad),
            Err(_) => {
                grad.iter_mut().for_each(|g| *g = f64::NAN);
                f64::NAN
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::func::{FnBatch, PointFn};
    use crate::ttgo::local::{minimize_box, LocalParams};
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// `(x0 - 0.2)^2 + 3 (x1 + 0.5)^2 + x0 x1`, and its gradient.
    fn quad(x: &[f64]) -> f64 {
        (x[0] - 0.2).powi(2) + 3.0 * (x[1] + 0.5).powi(2) + x[0] * x[1]
    }
    fn quad_grad(x: &[f64]) -> [f64; 2] {
        [2.0 * (x[0] - 0.2) + x[1], 6.0 * (x[1] + 0.5) + x[0]]
    }

    #[test]
    fn values_carry_the_sign_and_gradients_match_the_formula() {
        let (lo, hi) = (vec![-1.0, -1.0], vec![1.0, 1.0]);
        let min = BatchObjective::minimize(PointFn::new(2, quad), lo.clone(), hi.clone()).unwrap();
        let max = BatchObjective::maximize(PointFn::new(2, quad), lo, hi).unwrap();
        assert_eq!((min.sign(), max.sign()), (1.0, -1.0));
        assert!(max.is_maximized() && !min.is_maximized());
        let x = [0.3, -0.7, 1.0, 1.0];
        let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
        min.eval_points(&x, &mut a).unwrap();
        max.eval_points(&x, &mut b).unwrap();
        assert_eq!(a, [quad(&x[..2]), quad(&x[2..])]);
        assert_eq!(b, [-a[0], -a[1]]);
        // Inside (central) and on the corner (one-sided): both formulas are exact for a
        // quadratic, so what is left is rounding, a few EPS (1 + |f|) / h with h = cbrt(EPS).
        for p in [[0.3, -0.7], [1.0, 1.0], [-1.0, 0.999_999_999]] {
            let mut g = [0.0; 2];
            let v = min.value_grad(&p, &mut g);
            assert_eq!(v, quad(&p));
            let tol = 64.0 * (1.0 + v.abs()) * f64::EPSILON / f64::EPSILON.cbrt();
            let want = quad_grad(&p);
            for i in 0..2 {
                assert!((g[i] - want[i]).abs() <= tol, "{p:?}: {g:?} vs {want:?}");
            }
            let mut h = [0.0; 2];
            assert_eq!(max.value_grad(&p, &mut h), -v);
            assert_eq!(h, [-g[0], -g[1]]);
        }
    }

    #[test]
    fn never_evaluates_outside_the_box_and_failures_are_nan() {
        let outside = AtomicUsize::new(0);
        let f = FnBatch::new(2, |x: &[f64], out: &mut [f64]| {
            for (o, p) in out.iter_mut().zip(x.chunks_exact(2)) {
                if p.iter().any(|v| !(0.0..=1.0).contains(v)) {
                    outside.fetch_add(1, Ordering::Relaxed);
                }
                *o = (p[0] - 2.0).powi(2) + (p[1] + 1.0).powi(2);
            }
            Ok(())
        });
        let obj = BatchObjective::minimize(f, vec![0.0; 2], vec![1.0; 2]).unwrap();
        let r = minimize_box(
            &obj,
            &[0.5, 0.5],
            obj.lower(),
            obj.upper(),
            &LocalParams::default(),
        )
        .unwrap();
        assert_eq!(r.x, vec![1.0, 0.0]);
        assert_eq!(outside.load(Ordering::Relaxed), 0);
        // A failing function: NaN, not a panic.
        let bad = FnBatch::new(1, |_: &[f64], _: &mut [f64]| {
            Err(Error::Function("no".into()))
        });
        let obj = BatchObjective::minimize(bad, vec![0.0], vec![1.0]).unwrap();
        assert!(obj.value(&[0.5]).is_nan());
        let mut g = [0.0];
        assert!(obj.value_grad(&[0.5], &mut g).is_nan());
    }

    #[test]
    fn bad_bounds_are_errors() {
        let f = || PointFn::new(2, quad);
        assert!(matches!(
            BatchObjective::minimize(f(), vec![0.0], vec![1.0, 1.0]),
            Err(Error::Shape(_))
        ));
        assert!(matches!(
            BatchObjective::minimize(f(), vec![0.0, 2.0], vec![1.0, 1.0]),
            Err(Error::InvalidParam { .. })
        ));
        assert!(matches!(
            BatchObjective::maximize(f(), vec![0.0, f64::NAN], vec![1.0, 1.0]),
            Err(Error::InvalidParam { .. })
        ));
        // Infinite bounds are allowed (every difference is then central).
        let o = BatchObjective::minimize(f(), vec![f64::NEG_INFINITY; 2], vec![f64::INFINITY; 2]);
        assert!(o.is_ok());
    }
}
