//! The [`Objective`] trait and the adapters that give a user function a gradient:
//! [`WithGradient`] (user gradient), [`DualFn`] (forward-mode dual numbers); finite
//! differences are in [`super::FiniteDiff`].

use crate::autodiff::Dual;

/// A smooth function of `ndim` real variables with its gradient, as the local solver sees it.
///
/// Implementations must be deterministic (the same `x` gives the same bits) for the solver
/// to be. Non-finite values are allowed: the solver treats them as a failed step.
pub trait Objective: Sync {
    /// Number of variables.
    fn ndim(&self) -> usize;
    /// `f(x)`.
    fn value(&self, x: &[f64]) -> f64;
    /// `f(x)`, writing `∇f(x)` into `grad` (`grad.len() == ndim`).
    fn value_grad(&self, x: &[f64], grad: &mut [f64]) -> f64;
}

impl<O: Objective + ?Sized> Objective for &O {
    fn ndim(&self) -> usize {
        (**self).ndim()
    }
    fn value(&self, x: &[f64]) -> f64 {
        (**self).value(x)
    }
    fn value_grad(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        (**self).value_grad(x, grad)
    }
}

/// A value closure `f(x)` with a gradient closure `g(x, grad)` that the user wrote.
pub struct WithGradient<F, G> {
    ndim: usize,
    f: F,
    g: G,
}

impl<F, G> WithGradient<F, G>
where
    F: Fn(&[f64]) -> f64 + Sync,
    G: Fn(&[f64], &mut [f64]) + Sync,
{
    /// Wrap `f` and its gradient `g` (which writes all `ndim` entries of its second argument).
    pub fn new(ndim: usize, f: F, g: G) -> Self {
        WithGradient { ndim, f, g }
    }
}

impl<F, G> Objective for WithGradient<F, G>
where
    F: Fn(&[f64]) -> f64 + Sync,
    G: Fn(&[f64], &mut [f64]) + Sync,
{
    fn ndim(&self) -> usize {
        self.ndim
    }
    fn value(&self, x: &[f64]) -> f64 {
        (self.f)(x)
    }
    fn value_grad(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        (self.g)(x, grad);
        (self.f)(x)
    }
}

/// Up to this many variables the dual inputs of [`DualFn::value_grad`] live on the stack
/// (1 KiB), so a call does not allocate; beyond it they are one heap vector per call.
const STACK_DUALS: usize = 64;

/// Gradient by forward-mode dual numbers: `f_dual` is evaluated `ndim` times, once per
/// coordinate seeded with derivative 1. Exact to rounding, `ndim` times the cost of `f`
/// (dual arithmetic costs about 2-3 times `f64` arithmetic).
///
/// Usually both closures come from one generic function:
/// ```
/// use tensortrain::autodiff::{Dual, Real};
/// use tensortrain::ttgo::local::{DualFn, Objective};
/// fn cost<T: Real>(x: &[T]) -> T {
///     x.iter().fold(T::from_f64(0.0), |acc, &v| acc + v.sin() * v)
/// }
/// let obj = DualFn::new(2, cost::<f64>, cost::<Dual>);
/// let mut g = [0.0; 2];
/// let f = obj.value_grad(&[0.5, 1.0], &mut g);
/// assert!((g[0] - (0.5f64.sin() + 0.5 * 0.5f64.cos())).abs() < 1e-15);
/// assert_eq!(f, cost(&[0.5, 1.0]));
/// ```
///
/// The dual inputs live on the stack for up to 64 variables (no allocation), in one vector per
/// call beyond that.
pub struct DualFn<F, G> {
    ndim: usize,
    f: F,
    f_dual: G,
}

impl<F, G> DualFn<F, G>
where
    F: Fn(&[f64]) -> f64 + Sync,
    G: Fn(&[Dual]) -> Dual + Sync,
{
    /// Wrap the `f64` version `f` and the dual version `f_dual` of the same function.
    pub fn new(ndim: usize, f: F, f_dual: G) -> Self {
        DualFn { ndim, f, f_dual }
    }

    fn passes(&self, x: &[f64], grad: &mut [f64], buf: &mut [Dual]) -> f64 {
        for (b, &v) in buf.iter_mut().zip(x) {
            *b = Dual::constant(v);
        }
        if x.is_empty() {
            return (self.f)(x);
        }
        let mut value = 0.0;
        for i in 0..x.len() {
            buf[i].d = 1.0;
            let out = (self.f_dual)(buf);
            buf[i].d = 0.0;
            grad[i] = out.d;
            if i == 0 {
                value = out.v;
            }
        }
        value
    }
}

impl<F, G> Objective for DualFn<F, G>
where
    F: Fn(&[f64]) -> f64 + Sync,
    G: Fn(&[Dual]) -> Dual + Sync,
{
    fn ndim(&self) -> usize {
        self.ndim
    }
    fn value(&self, x: &[f64]) -> f64 {
        (self.f)(x)
    }
    fn value_grad(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        if x.len() <= STACK_DUALS {
            let mut buf = [Dual::constant(0.0); STACK_DUALS];
            self.passes(x, grad, &mut buf[..x.len()])
        } else {
            self.passes(x, grad, &mut vec![Dual::constant(0.0); x.len()])
        }
    }
}
