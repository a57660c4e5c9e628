//! Forward-mode dual numbers and the [`Real`] trait that lets one cost function run on both
//! `f64` and [`Dual`].
//!
//! A dual number `v + d ε` with `ε² = 0` carries a value and one directional derivative:
//! `f(v + d ε) = f(v) + f'(v) d ε`. Seeding coordinate `i` of `x` with `d = 1` (all others
//! `d = 0`) and evaluating `f` gives `∂f/∂x_i` in the `d` part of the result.
//!
//! Conventions at non-smooth or singular points:
//! - A derivative factor is applied only when the incoming `d` is non-zero, so `sqrt(0)`,
//!   `ln(0)` or `powf(0, 0.5)` of an *unseeded* variable give `d = 0`, not `0 * inf = NaN`.
//! - `abs` at `0` and `min`/`max` at ties take the branch of `self` (`abs'(0) = +1`).
//! - `hypot(0, 0)` has derivative 0 (a subgradient).

use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// `d * fprime`, or 0 when the direction is zero (avoids `0 * inf` for unseeded variables).
#[inline]
fn chain(d: f64, fprime: f64) -> f64 {
    if d == 0.0 {
        0.0
    } else {
        d * fprime
    }
}

/// A forward-mode dual number: value `v` and directional derivative `d`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Dual {
    /// Value.
    pub v: f64,
    /// Derivative along the seeded direction.
    pub d: f64,
}

impl Dual {
    /// A dual with value `v` and derivative `d`.
    pub const fn new(v: f64, d: f64) -> Self {
        Dual { v, d }
    }
    /// A constant (derivative 0).
    pub const fn constant(v: f64) -> Self {
        Dual { v, d: 0.0 }
    }
    /// A seeded variable (derivative 1).
    pub const fn variable(v: f64) -> Self {
        Dual { v, d: 1.0 }
    }
    /// Square root.
    pub fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        Dual::new(s, chain(self.d, 0.5 / s))
    }
    /// Exponential.
    pub fn exp(self) -> Self {
        let e = self.v.exp();
        Dual::new(e, chain(self.d, e))
    }
    /// Natural logarithm.
    pub fn ln(self) -> Self {
        Dual::new(self.v.ln(), chain(self.d, 1.0 / self.v))
    }
    /// Integer power.
    pub fn powi(self, n: i32) -> Self {
        if n == 0 {
            return Dual::constant(1.0);
        }
        Dual::new(self.v.powi(n), chain(self.d, n as f64 * self.v.powi(n - 1)))
    }
    /// Real power with a constant exponent.
    pub fn powf(self, n: f64) -> Self {
        if n == 0.0 {
            return Dual::constant(1.0);
        }
        Dual::new(self.v.powf(n), chain(self.d, n * self.v.powf(n - 1.0)))
    }
    /// Sine.
    pub fn sin(self) -> Self {
        let (s, c) = self.v.sin_cos();
        Dual::new(s, chain(self.d, c))
    }
    /// Cosine.
    pub fn cos(self) -> Self {
        let (s, c) = self.v.sin_cos();
        Dual::new(c, chain(self.d, -s))
    }
    /// Tangent.
    pub fn tan(self) -> Self {
        let t = self.v.tan();
        Dual::new(t, chain(self.d, 1.0 + t * t))
    }
    /// Hyperbolic tangent.
    pub fn tanh(self) -> Self {
        let t = self.v.tanh();
        Dual::new(t, chain(self.d, 1.0 - t * t))
    }
    /// Arctangent.
    pub fn atan(self) -> Self {
        Dual::new(self.v.atan(), chain(self.d, 1.0 / (1.0 + self.v * self.v)))
    }
    /// Four-quadrant arctangent of `self / x` (`self` is the `y` coordinate).
    pub fn atan2(self, x: Dual) -> Self {
        let r2 = x.v * x.v + self.v * self.v;
        let d = if self.d == 0.0 && x.d == 0.0 {
            0.0
        } else {
            (x.v * self.d - self.v * x.d) / r2
        };
        Dual::new(self.v.atan2(x.v), d)
    }
    /// Absolute value (derivative `+1` at 0).
    pub fn abs(self) -> Self {
        if self.v < 0.0 {
            -self
        } else {
            self
        }
    }
    /// Smaller of two (ties: `self`).
    pub fn min(self, o: Dual) -> Self {
        if o.v < self.v {
            o
        } else {
            self
        }
    }
    /// Larger of two (ties: `self`).
    pub fn max(self, o: Dual) -> Self {
        if o.v > self.v {
            o
        } else {
            self
        }
    }
    /// `sqrt(self² + o²)` without overflow (derivative 0 at the origin).
    pub fn hypot(self, o: Dual) -> Self {
        let h = self.v.hypot(o.v);
        let d = if h == 0.0 {
            0.0
        } else {
            (self.v * self.d + o.v * o.d) / h
        };
        Dual::new(h, d)
    }
}

impl Neg for Dual {
    type Output = Dual;
    #[inline]
    fn neg(self) -> Dual {
        Dual::new(-self.v, -self.d)
    }
}

impl Add for Dual {
    type Output = Dual;
    #[inline]
    fn add(self, o: Dual) -> Dual {
        Dual::new(self.v + o.v, self.d + o.d)
    }
}
impl Sub for Dual {
    type Output = Dual;
    #[inline]
    fn sub(self, o: Dual) -> Dual {
        Dual::new(self.v - o.v, self.d - o.d)
    }
}
impl Mul for Dual {
    type Output = Dual;
    #[inline]
    fn mul(self, o: Dual) -> Dual {
        Dual::new(self.v * o.v, self.d * o.v + self.v * o.d)
    }
}
impl Div for Dual {
    type Output = Dual;
    #[inline]
    fn div(self, o: Dual) -> Dual {
        let q = self.v / o.v;
        Dual::new(q, (self.d - q * o.d) / o.v)
    }
}

impl Add<f64> for Dual {
    type Output = Dual;
    #[inline]
    fn add(self, o: f64) -> Dual {
        Dual::new(self.v + o, self.d)
    }
}
impl Sub<f64> for Dual {
    type Output = Dual;
    #[inline]
    fn sub(self, o: f64) -> Dual {
        Dual::new(self.v - o, self.d)
    }
}
impl Mul<f64> for Dual {
    type Output = Dual;
    #[inline]
    fn mul(self, o: f64) -> Dual {
        Dual::new(self.v * o, self.d * o)
    }
}
impl Div<f64> for Dual {
    type Output = Dual;
    #[inline]
    fn div(self, o: f64) -> Dual {
        Dual::new(self.v / o, self.d / o)
    }
}

impl Add<Dual> for f64 {
    type Output = Dual;
    #[inline]
    fn add(self, o: Dual) -> Dual {
        Dual::new(self + o.v, o.d)
    }
}
impl Sub<Dual> for f64 {
    type Output = Dual;
    #[inline]
    fn sub(self, o: Dual) -> Dual {
        Dual::new(self - o.v, -o.d)
    }
}
impl Mul<Dual> for f64 {
    type Output = Dual;
    #[inline]
    fn mul(self, o: Dual) -> Dual {
        Dual::new(self * o.v, self * o.d)
    }
}
impl Div<Dual> for f64 {
    type Output = Dual;
    #[inline]
    fn div(self, o: Dual) -> Dual {
        let q = self / o.v;
        Dual::new(q, -q * o.d / o.v)
    }
}

macro_rules! assign_ops {
    ($($tr:ident $m:ident $op:tt),*) => {$(
        impl $tr for Dual {
            #[inline]
            fn $m(&mut self, o: Dual) {
                *self = *self $op o;
            }
        }
        impl $tr<f64> for Dual {
            #[inline]
            fn $m(&mut self, o: f64) {
                *self = *self $op o;
            }
        }
    )*};
}
assign_ops!(AddAssign add_assign +, SubAssign sub_assign -, MulAssign mul_assign *, DivAssign div_assign /);

/// A real scalar that cost functions are generic over: `f64` for plain evaluation, [`Dual`]
/// for forward-mode derivatives.
///
/// Write the cost once, `fn cost<T: Real>(x: &[T]) -> T`, and hand `cost::<f64>` and
/// `cost::<Dual>` to [`super::DualFn`]. Constants enter as `x * 2.0`, `x + 1.0` or
/// `T::from_f64(2.0) * x` (a trait bound cannot require `f64 * T`; [`Dual`] itself does
/// implement `f64 * Dual` and friends).
///
/// ```
/// use tensortrain::ttgo::local::{Dual, Real};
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
    /// Tangent.
    fn tan(self) -> Self;
    /// Hyperbolic tangent.
    fn tanh(self) -> Self;
    /// Arctangent.
    fn atan(self) -> Self;
    /// Four-quadrant arctangent of `self / x`.
    fn atan2(self, x: Self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// Smaller of two.
    fn min(self, o: Self) -> Self;
    /// Larger of two.
    fn max(self, o: Self) -> Self;
    /// `sqrt(self² + o²)`.
    fn hypot(self, o: Self) -> Self;
}

macro_rules! forward {
    ($t:ty) => {
        #[inline]
        fn sqrt(self) -> Self {
            <$t>::sqrt(self)
        }
        #[inline]
        fn exp(self) -> Self {
            <$t>::exp(self)
        }
        #[inline]
        fn ln(self) -> Self {
            <$t>::ln(self)
        }
        #[inline]
        fn powi(self, n: i32) -> Self {
            <$t>::powi(self, n)
        }
        #[inline]
        fn powf(self, n: f64) -> Self {
            <$t>::powf(self, n)
        }
        #[inline]
        fn sin(self) -> Self {
            <$t>::sin(self)
        }
        #[inline]
        fn cos(self) -> Self {
            <$t>::cos(self)
        }
        #[inline]
        fn tan(self) -> Self {
            <$t>::tan(self)
        }
        #[inline]
        fn tanh(self) -> Self {
            <$t>::tanh(self)
        }
        #[inline]
        fn atan(self) -> Self {
            <$t>::atan(self)
        }
        #[inline]
        fn atan2(self, x: Self) -> Self {
            <$t>::atan2(self, x)
        }
        #[inline]
        fn abs(self) -> Self {
            <$t>::abs(self)
        }
        #[inline]
        fn min(self, o: Self) -> Self {
            <$t>::min(self, o)
        }
        #[inline]
        fn max(self, o: Self) -> Self {
            <$t>::max(self, o)
        }
        #[inline]
        fn hypot(self, o: Self) -> Self {
            <$t>::hypot(self, o)
        }
    };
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
    forward!(f64);
}

impl Real for Dual {
    #[inline]
    fn from_f64(v: f64) -> Self {
        Dual::constant(v)
    }
    #[inline]
    fn value(self) -> f64 {
        self.v
    }
    forward!(Dual);
}
