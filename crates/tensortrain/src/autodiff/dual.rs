//! The forward-mode dual number [`Dual`]: its elementary functions (with the derivative
//! conventions of the [module docs](super)) and its arithmetic with itself and with `f64`.

use super::Real;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// `d * fprime`, or 0 when the direction is zero (avoids `0 * inf = NaN` for an unseeded
/// variable at a singular point).
#[inline]
fn chain(d: f64, fprime: f64) -> f64 {
    if d == 0.0 {
        0.0
    } else {
        d * fprime
    }
}

/// A forward-mode dual number `v + d ε` (`ε² = 0`): a value `v` and the derivative `d` of
/// that value along one seeded direction.
///
/// ```
/// use tensortrain::autodiff::Dual;
/// // d/dx atan2(x, 1 - x) at x = 0.25: (1 - x + x) / ((1 - x)^2 + x^2) = 1 / 0.625.
/// let x = Dual::variable(0.25);
/// let y = x.atan2(1.0 - x);
/// assert_eq!(y.v, 0.25f64.atan2(0.75));
/// assert!((y.d - 1.6).abs() <= 4.0 * f64::EPSILON);
/// ```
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
    /// Square root; `sqrt'(0) = +inf`.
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
    /// Integer power, `n x^(n-1)` (`powi(0)` is the constant 1, as `f64::powi(x, 0) = 1`).
    pub fn powi(self, n: i32) -> Self {
        if n == 0 {
            return Dual::constant(1.0);
        }
        // `n - 1` overflows only for `i32::MIN`, where the real power takes over.
        let below = match n.checked_sub(1) {
            Some(m) => self.v.powi(m),
            None => self.v.powf(n as f64 - 1.0),
        };
        Dual::new(self.v.powi(n), chain(self.d, n as f64 * below))
    }
    /// Real power with a constant exponent (`powf(0.0)` is the constant 1).
    pub fn powf(self, n: f64) -> Self {
        if n == 0.0 {
            return Dual::constant(1.0);
        }
        Dual::new(self.v.powf(n), chain(self.d, n * self.v.powf(n - 1.0)))
    }
    /// Sine.
    pub fn sin(self) -> Self {
        self.sin_cos().0
    }
    /// Cosine.
    pub fn cos(self) -> Self {
        self.sin_cos().1
    }
    /// Sine and cosine together (one `f64::sin_cos` for both values and both derivatives).
    pub fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.v.sin_cos();
        (
            Dual::new(s, chain(self.d, c)),
            Dual::new(c, chain(self.d, -s)),
        )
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
    /// Arcsine, `1 / sqrt(1 - x²)`: `+inf` at `x = ±1` (the value `±π/2` stays finite), NaN
    /// for `|x| > 1` (as the value).
    pub fn asin(self) -> Self {
        Dual::new(
            self.v.asin(),
            chain(self.d, 1.0 / one_minus_sq(self.v).sqrt()),
        )
    }
    /// Arccosine, `-1 / sqrt(1 - x²)`: `-inf` at `x = ±1` (the value `0` or `π` stays
    /// finite), NaN for `|x| > 1` (as the value).
    pub fn acos(self) -> Self {
        Dual::new(
            self.v.acos(),
            chain(self.d, -1.0 / one_minus_sq(self.v).sqrt()),
        )
    }
    /// Arctangent, `1 / (1 + x²)`.
    pub fn atan(self) -> Self {
        Dual::new(self.v.atan(), chain(self.d, 1.0 / (1.0 + self.v * self.v)))
    }
    /// Four-quadrant arctangent of `self / x` (`self` is the `y` coordinate):
    /// `(x dy - y dx) / (x² + y²)`, and 0 at the origin (where `atan2` is not continuous).
    pub fn atan2(self, x: Dual) -> Self {
        let r2 = x.v * x.v + self.v * self.v;
        let d = if (self.d == 0.0 && x.d == 0.0) || r2 == 0.0 {
            0.0
        } else {
            (x.v * self.d - self.v * x.d) / r2
        };
        Dual::new(self.v.atan2(x.v), d)
    }
    /// Absolute value; `abs'(0) = +1` (for `+0` and `-0` alike).
    pub fn abs(self) -> Self {
        let d = if self.v < 0.0 { -self.d } else { self.d };
        Dual::new(self.v.abs(), d)
    }
    /// Sign as `f64::signum` gives it (`±1`, NaN for NaN), with derivative 0 everywhere (the
    /// jump at 0 has no finite derivative).
    pub fn signum(self) -> Self {
        Dual::constant(self.v.signum())
    }
    /// Smaller of two, with the derivative of the one chosen; a tie chooses `self`. As
    /// `f64::min`, a NaN operand loses to a number.
    pub fn min(self, o: Dual) -> Self {
        if o.v < self.v || self.v.is_nan() {
            o
        } else {
            self
        }
    }
    /// Larger of two, with the derivative of the one chosen; a tie chooses `self`. As
    /// `f64::max`, a NaN operand loses to a number.
    pub fn max(self, o: Dual) -> Self {
        if o.v > self.v || self.v.is_nan() {
            o
        } else {
            self
        }
    }
    /// `self` restricted to `[lo, hi]`: the value of `f64::clamp`, the derivative of `self`
    /// on the closed interval (bounds included) and 0 outside it.
    ///
    /// # Panics
    /// If `lo > hi` or a bound is NaN (as `f64::clamp`).
    pub fn clamp(self, lo: f64, hi: f64) -> Self {
        let v = self.v.clamp(lo, hi);
        if self.v < lo || self.v > hi {
            Dual::constant(v)
        } else {
            Dual::new(v, self.d)
        }
    }
    /// `sqrt(self² + o²)` without overflow, `(x dx + y dy) / hypot`; 0 at the origin (a
    /// subgradient).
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

/// `1 - x²` as `(1 - x)(1 + x)`: exact cancellation near `|x| = 1`, where `1 - x * x` would
/// lose the digits that `asin'` and `acos'` need.
#[inline]
fn one_minus_sq(x: f64) -> f64 {
    (1.0 - x) * (1.0 + x)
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

impl Real for Dual {
    #[inline]
    fn from_f64(v: f64) -> Self {
        Dual::constant(v)
    }
    #[inline]
    fn value(self) -> f64 {
        self.v
    }
    forward_real_methods!(Dual);
}
