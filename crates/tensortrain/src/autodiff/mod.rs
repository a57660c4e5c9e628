//! Forward-mode automatic differentiation: the dual number [`Dual`] and the [`Real`] trait
//! that lets one function run on both `f64` and [`Dual`].
//!
//! A dual number `v + d ε` with `ε² = 0` carries a value and one directional derivative:
//! `f(v + d ε) = f(v) + f'(v) d ε`. Seeding coordinate `i` of `x` with `d = 1` (all others
//! `d = 0`) and evaluating `f` gives `∂f/∂x_i` in the `d` part of the result; `n` such passes
//! give a gradient, or a column of a Jacobian each (a forward kinematics map written over
//! [`Real`] yields its Jacobian this way). The local solver's
//! [`DualFn`](crate::ttgo::local::DualFn) is such a gradient.
//!
//! ```
//! use tensortrain::autodiff::{Dual, Real};
//! // End point of a planar two-link arm with unit links.
//! fn tip<T: Real>(q: &[T]) -> [T; 2] {
//!     let (s0, c0) = q[0].sin_cos();
//!     let (s01, c01) = (q[0] + q[1]).sin_cos();
//!     [c0 + c01, s0 + s01]
//! }
//! let q = [0.3, 0.9];
//! // Column 1 of the Jacobian: seed q1.
//! let col = tip(&[Dual::constant(q[0]), Dual::variable(q[1])]);
//! assert_eq!(col[0].v, tip(&q)[0]); // the values are the f64 ones, bit for bit
//! assert!((col[0].d + (q[0] + q[1]).sin()).abs() <= f64::EPSILON);
//! assert!((col[1].d - (q[0] + q[1]).cos()).abs() <= f64::EPSILON);
//! ```
//!
//! # Values
//!
//! The value part of every [`Dual`] function is the `f64` function of the value part, the
//! same bits as std gives; `f64` implements [`Real`] by calling std. So a cost written over
//! [`Real`] returns the same value on both types.
//!
//! # Derivatives at non-smooth or singular points
//!
//! - A derivative factor is applied only when the incoming `d` is non-zero, so `sqrt(0)`,
//!   `ln(0)`, `powf(0, 0.5)` or `asin(1)` of an *unseeded* variable give `d = 0`, not
//!   `0 * inf = NaN`. A seeded one gets the true one-sided limit: `sqrt'(0) = +inf`,
//!   `asin'(±1) = +inf`, `acos'(±1) = -inf` (the values `0`, `±π/2`, `0` or `π` stay finite;
//!   clamp into a strictly smaller interval first where an infinite derivative would hurt).
//!   Outside `[-1, 1]` `asin` and `acos` are NaN, value and derivative alike.
//! - `min`, `max`: the derivative of the operand chosen; a tie chooses the first operand
//!   (`self`). As `f64::min` and `f64::max`, a NaN operand loses to a number.
//! - `clamp(lo, hi)`: the derivative of `self` on the closed interval `[lo, hi]` (bounds
//!   included), 0 outside it.
//! - `abs`: `abs'(0) = +1` (for `+0` and `-0`); `signum`: derivative 0 everywhere.
//! - `hypot(0, 0)` and `atan2(0, 0)`: derivative 0 (a subgradient of `hypot`; `atan2` is not
//!   continuous at the origin).
//! - `powi(0)` and `powf(0.0)` are the constant 1, as `f64` defines `x^0 = 1` for every `x`.

/// The math methods of [`Real`], each forwarded to the inherent method of the same name of
/// `$ty` (`f64`'s, or [`Dual`]'s with its derivative rules): the one list of them that the
/// implementations share.
macro_rules! forward_real_methods {
    ($ty:ident) => {
        forward_real_methods! {@ $ty;
            sqrt() -> Self;
            exp() -> Self;
            ln() -> Self;
            powi(n: i32) -> Self;
            powf(n: f64) -> Self;
            sin() -> Self;
            cos() -> Self;
            sin_cos() -> (Self, Self);
            tan() -> Self;
            tanh() -> Self;
            asin() -> Self;
            acos() -> Self;
            atan() -> Self;
            atan2(x: Self) -> Self;
            abs() -> Self;
            signum() -> Self;
            min(o: Self) -> Self;
            max(o: Self) -> Self;
            clamp(lo: f64, hi: f64) -> Self;
            hypot(o: Self) -> Self;
        }
    };
    (@ $ty:ident; $($name:ident($($arg:ident: $t:ty),*) -> $out:ty;)*) => {$(
        #[inline]
        fn $name(self, $($arg: $t),*) -> $out {
            $ty::$name(self, $($arg),*)
        }
    )*};
}

mod dual;
#[cfg(test)]
mod tests;

pub use dual::Dual;

use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// A real scalar that functions are generic over: `f64` for plain evaluation, [`Dual`] for
/// forward-mode derivatives (see the [module docs](self) for the derivative conventions).
///
/// Write the function once, `fn cost<T: Real>(x: &[T]) -> T`, and hand `cost::<f64>` and
/// `cost::<Dual>` to [`DualFn`](crate::ttgo::local::DualFn). Constants enter as `x * 2.0`,
/// `x + 1.0` or `T::from_f64(2.0) * x` (a trait bound cannot require `f64 * T`; [`Dual`]
/// itself does implement `f64 * Dual` and friends).
///
/// ```
/// use tensortrain::autodiff::{Dual, Real};
/// fn rosen<T: Real>(x: &[T]) -> T {
///     let a = T::from_f64(1.0) - x[0];
///     let b = x[1] - x[0] * x[0];
///     a * a + b * b * 100.0
/// }
/// let g0 = rosen(&[Dual::variable(0.5), Dual::constant(1.0)]).d;
/// // d/dx0 = -2 (1 - x0) - 400 x0 (x1 - x0^2)
/// assert!((g0 - (-1.0 - 200.0 * 0.75)).abs() < 1e-12);
/// ```
pub trait Real:
    Copy
    + Send
    + Sync
    + PartialEq
    + std::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + AddAssign<f64>
    + SubAssign<f64>
    + MulAssign<f64>
    + DivAssign<f64>
{
    /// A constant.
    fn from_f64(v: f64) -> Self;
    /// The value (drops any derivative).
    fn value(self) -> f64;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Exponential.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// Integer power.
    fn powi(self, n: i32) -> Self;
    /// Real power with a constant exponent.
    fn powf(self, n: f64) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// `(sin, cos)`, computed together.
    fn sin_cos(self) -> (Self, Self);
    /// Tangent.
    fn tan(self) -> Self;
    /// Hyperbolic tangent.
    fn tanh(self) -> Self;
    /// Arcsine, in `[-π/2, π/2]`; NaN outside `[-1, 1]`.
    fn asin(self) -> Self;
    /// Arccosine, in `[0, π]`; NaN outside `[-1, 1]`.
    fn acos(self) -> Self;
    /// Arctangent, in `(-π/2, π/2)`.
    fn atan(self) -> Self;
    /// Four-quadrant arctangent of `self / x` (`self` is the `y` coordinate), in `[-π, π]`.
    fn atan2(self, x: Self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// `1` for `+0` and positive numbers, `-1` for `-0` and negative numbers, NaN for NaN.
    fn signum(self) -> Self;
    /// Smaller of two (a tie gives `self`; a NaN operand loses to a number).
    fn min(self, o: Self) -> Self;
    /// Larger of two (a tie gives `self`; a NaN operand loses to a number).
    fn max(self, o: Self) -> Self;
    /// `self` restricted to `[lo, hi]`.
    ///
    /// # Panics
    /// If `lo > hi` or a bound is NaN (as `f64::clamp`).
    fn clamp(self, lo: f64, hi: f64) -> Self;
    /// `sqrt(self² + o²)` without overflow.
    fn hypot(self, o: Self) -> Self;
}

impl Real for f64 {
    #[inline]
    fn from_f64(v: f64) -> Self {
        v
    }
    #[inline]
    fn value(self) -> f64 {
        self
    }
    forward_real_methods!(f64);
}
