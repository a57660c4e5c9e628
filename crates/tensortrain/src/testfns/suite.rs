//! The global-optimization suite on its standard domains, with known minima.
//!
//! Indices in the formulas are 1-based (`i = 1..d`), as in the literature (Jamil and Yang,
//! "A literature survey of benchmark functions for global optimization problems", 2013;
//! Surjanovic and Bingham's Virtual Library of Simulation Experiments).

use super::{analytic, check_dim};
use crate::error::Result;
use std::f64::consts::{E, PI};

/// Ackley: `-20 exp(-0.2 sqrt(mean x_i^2)) - exp(mean cos(2 pi x_i)) + 20 + e` on
/// `[-32.768, 32.768]^d`; minimum 0 at the origin.
#[derive(Clone, Debug)]
pub struct Ackley {
    d: usize,
}
impl Ackley {
    /// Registry name.
    pub const NAME: &'static str = "ackley";
    /// Ackley in `d >= 1` variables.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParam`] for `d == 0`.
    pub fn new(d: usize) -> Result<Self> {
        check_dim(Self::NAME, d, 1)?;
        Ok(Ackley { d })
    }
    /// Value at one point.
    pub fn value(&self, x: &[f64]) -> f64 {
        let n = x.len() as f64;
        let s2 = x.iter().map(|v| v * v).sum::<f64>() / n;
        let sc = x.iter().map(|v| (2.0 * PI * v).cos()).sum::<f64>() / n;
        -20.0 * (-0.2 * s2.sqrt()).exp() - sc.exp() + 20.0 + E
    }
    fn std_bounds(&self) -> Vec<(f64, f64)> {
        vec![(-32.768, 32.768); self.d]
    }
    fn known_optimum(&self) -> Option<(Vec<f64>, f64)> {
        Some((vec![0.0; self.d], 0.0))
    }
}
analytic!(Ackley);

/// Alpine no. 1: `sum |x_i sin(x_i) + 0.1 x_i|` on `[-10, 10]^d`; minimum 0 at the origin.
#[derive(Clone, Debug)]
pub struct Alpine {
    d: usize,
}
impl Alpine {
    /// Registry name.
    pub const NAME: &'static str = "alpine";
    /// Alpine no. 1 in `d >= 1` variables.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParam`] for `d == 0`.
    pub fn new(d: usize) -> Result<Self> {
        check_dim(Self::NAME, d, 1)?;
        Ok(Alpine { d })
    }
    /// Value at one point.
    pub fn value(&self, x: &[f64]) -> f64 {
        x.iter().map(|v| (v * v.sin() + 0.1 * v).abs()).sum()
    }
    fn std_bounds(&self) -> Vec<(f64, f64)> {
        vec![(-10.0, 10.0); self.d]
    }
    fn known_optimum(&self) -> Option<(Vec<f64>, f64)> {
        Some((vec![0.0; self.d], 0.0))
    }
}
analytic!(Alpine);

/// Griewank: `1 + sum x_i^2 / 4000 - prod cos(x_i / sqrt(i))` on `[-600, 600]^d`; minimum 0
/// at the origin.
#[derive(Clone, Debug)]
pub struct Griewank {
    d: usize,
}
impl Griewank {
    /// Registry name.
    pub const NAME: &'static str = "griewank";
    /// Griewank in `d >= 1` variables.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParam`] for `d == 0`.
    pub fn new(d: usize) -> Result<Self> {
        check_dim(Self::NAME, d, 1)?;
        Ok(Griewank { d })
    }
    /// Value at one point.
    pub fn value(&self, x: &[f64]) -> f64 {
        let s: f64 = x.iter().map(|v| v * v).sum::<f64>() / 4000.0;
        let p: f64 = x
            .iter()
            .enumerate()
            .map(|(i, v)| (v / ((i + 1) as f64).sqrt()).cos())
            .product();
        1.0 + s - p
    }
    fn std_bounds(&self) -> Vec<(f64, f64)> {
        vec![(-600.0, 600.0); self.d]
    }
    fn known_optimum(&self) -> Option<(Vec<f64>, f64)> {
        Some((vec![0.0; self.d], 0.0))
    }
}
analytic!(Griewank);

/// Michalewicz with steepness `m = 10`: `-sum sin(x_i) sin(i x_i^2 / pi)^(2m)` on
/// `[0, pi]^d`.
///
/// Published minima: `d = 2`: -1.8013 at (2.20, 1.57); `d = 5`: -4.687658; `d = 10`:
/// -9.66015. The function is a sum of univariate terms, so its global minimum is the sum of
/// the minima of the terms; [`Michalewicz::known_minimum`] computes it for any `d` up to
/// [`Michalewicz::MAX_OPT_DIM`] by a bracketed golden-section search of each term (between
/// consecutive zeros of `sin(i x^2 / pi)` the term has one well), reproducing the
/// published values.
#[derive(Clone, Debug)]
pub struct Michalewicz {
    d: usize,
}
impl Michalewicz {
    /// Registry name.
    pub const NAME: &'static str = "michalewicz";
    /// Steepness exponent `m`.
    pub const M: i32 = 10;
    /// Largest `d` for which [`TestFunction::optimum`](super::TestFunction::optimum) computes
    /// the minimum (the cost grows like `d^2`).
    pub const MAX_OPT_DIM: usize = 256;
    /// Michalewicz in `d >= 1` variables.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParam`] for `d == 0`.
    pub fn new(d: usize) -> Result<Self> {
        check_dim(Self::NAME, d, 1)?;
        Ok(Michalewicz { d })
    }
    fn term(i: usize, x: f64) -> f64 {
        -x.sin() * ((i as f64) * x * x / PI).sin().powi(2 * Self::M)
    }
    /// Value at one point.
    pub fn value(&self, x: &[f64]) -> f64 {
        x.iter()
            .enumerate()
            .map(|(i, &v)| Self::term(i + 1, v))
            .sum()
    }
    /// Global minimizer and minimum, computed coordinate by coordinate (see the type docs).
    pub fn known_minimum(&self) -> (Vec<f64>, f64) {
        let x: Vec<f64> = (1..=self.d).map(min_term).collect();
        let v = self.value(&x);
        (x, v)
    }
    fn std_bounds(&self) -> Vec<(f64, f64)> {
        vec![(0.0, PI); self.d]
    }
    fn known_optimum(&self) -> Option<(Vec<f64>, f64)> {
        (self.d <= Self::MAX_OPT_DIM).then(|| self.known_minimum())
    }
}
analytic!(Michalewicz);

/// Minimizer on `[0, pi]` of the `i`-th Michalewicz term.
fn min_term(i: usize) -> f64 {
    let f = |x: f64| Michalewicz::term(i, x);
    let mut best = (f64::INFINITY, 0.0);
    // Wells: i x^2 / pi in [k pi, (k + 1) pi], i.e. x in [pi sqrt(k / i), pi sqrt((k + 1) / i)].
    for k in 0..i {
        let a = PI * (k as f64 / i as f64).sqrt();
        let b = (PI * ((k + 1) as f64 / i as f64).sqrt()).min(PI);
        // Coarse scan, then golden section around the best sample.
        const S: usize = 32;
        let h = (b - a) / S as f64;
        let (j, _) =
            (0..=S)
                .map(|j| (j, f(a + h * j as f64)))
                .fold(
                    (0, f64::INFINITY),
                    |acc, (j, v)| if v < acc.1 { (j, v) } else { acc },
                );
        let lo = a + h * (j.saturating_sub(1)) as f64;
        let hi = (a + h * (j + 1) as f64).min(b);
        let (x, v) = crate::ttgo::local::golden_section(f, lo, hi, 200);
        if v < best.0 {
            best = (v, x);
        }
    }
    best.1
}

/// Rastrigin: `10 d + sum (x_i^2 - 10 cos(2 pi x_i))` on `[-5.12, 5.12]^d`; minimum 0 at the
/// origin.
#[derive(Clone, Debug)]
pub struct Rastrigin {
    d: usize,
}
impl Rastrigin {
    /// Registry name.
    pub const NAME: &'static str = "rastrigin";
    /// Rastrigin in `d >= 1` variables.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParam`] for `d == 0`.
    pub fn new(d: usize) -> Result<Self> {
        check_dim(Self::NAME, d, 1)?;
        Ok(Rastrigin { d })
    }
    /// Value at one point.
    pub fn value(&self, x: &[f64]) -> f64 {
        10.0 * x.len() as f64
            + x.iter()
                .map(|v| v * v - 10.0 * (2.0 * PI * v).cos())
                .sum::<f64>()
    }
    fn std_bounds(&self) -> Vec<(f64, f64)> {
        vec![(-5.12, 5.12); self.d]
    }
    fn known_optimum(&self) -> Option<(Vec<f64>, f64)> {
        Some((vec![0.0; self.d], 0.0))
    }
}
analytic!(Rastrigin);

/// Generalized Schaffer N.2: the sum over consecutive pairs of the 2-D Schaffer N.2
/// function `s(u, v) = 0.5 + (sin^2(u^2 - v^2) - 0.5) / (1 + 0.001 (u^2 + v^2))^2`,
/// `sum_{i=1}^{d-1} s(x_i, x_{i+1})`, on `[-100, 100]^d` (`d >= 2`; `d = 2` is the classical
/// function). Each term is `>= 0` with equality only at `u = v = 0`: minimum 0 at the origin.
#[derive(Clone, Debug)]
pub struct Schaffer {
    d: usize,
}
impl Schaffer {
    /// Registry name.
    pub const NAME: &'static str = "schaffer";
    /// Schaffer N.2 in `d >= 2` variables.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParam`] for `d < 2`.
    pub fn new(d: usize) -> Result<Self> {
        check_dim(Self::NAME, d, 2)?;
        Ok(Schaffer { d })
    }
    /// Value at one point.
    pub fn value(&self, x: &[f64]) -> f64 {
        x.windows(2)
            .map(|w| {
                let (u2, v2) = (w[0] * w[0], w[1] * w[1]);
                let den = 1.0 + 0.001 * (u2 + v2);
                0.5 + ((u2 - v2).sin().powi(2) - 0.5) / (den * den)
            })
            .sum()
    }
    fn std_bounds(&self) -> Vec<(f64, f64)> {
        vec![(-100.0, 100.0); self.d]
    }
    fn known_optimum(&self) -> Option<(Vec<f64>, f64)> {
        Some((vec![0.0; self.d], 0.0))
    }
}
analytic!(Schaffer);

/// Schwefel (2.26): `c d - sum x_i sin(sqrt(|x_i|))` on `[-500, 500]^d`, minimum 0 at
/// `x_i = x*` with `x* = 420.9687...` the maximizer of `x sin(sqrt(x))` and
/// `c = x* sin(sqrt(x*)) = 418.9829...` (the literature rounds `c` to 418.9829; here both are
/// computed to full precision by Newton's method, so the minimum is 0 to rounding).
#[derive(Clone, Debug)]
pub struct Schwefel {
    d: usize,
    x_star: f64,
    c: f64,
}
impl Schwefel {
    /// Registry name.
    pub const NAME: &'static str = "schwefel";
    /// Schwefel in `d >= 1` variables.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParam`] for `d == 0`.
    pub fn new(d: usize) -> Result<Self> {
        check_dim(Self::NAME, d, 1)?;
        let (x_star, c) = schwefel_constants();
        Ok(Schwefel { d, x_star, c })
    }
    /// `(x*, c)`: the minimizing coordinate and the per-variable offset.
    pub fn constants(&self) -> (f64, f64) {
        (self.x_star, self.c)
    }
    /// Value at one point.
    pub fn value(&self, x: &[f64]) -> f64 {
        self.c * x.len() as f64 - x.iter().map(|v| v * v.abs().sqrt().sin()).sum::<f64>()
    }
    fn std_bounds(&self) -> Vec<(f64, f64)> {
        vec![(-500.0, 500.0); self.d]
    }
    fn known_optimum(&self) -> Option<(Vec<f64>, f64)> {
        Some((vec![self.x_star; self.d], 0.0))
    }
}
analytic!(Schwefel);

/// Root of `d/dx [x sin(sqrt x)] = sin(s) + (s / 2) cos(s)` (`s = sqrt x`) near 420.97, and
/// the maximum value there.
fn schwefel_constants() -> (f64, f64) {
    // In s: g(s) = sin s + s cos s / 2 = 0, g'(s) = 1.5 cos s - s sin s / 2.
    let mut s = 420.9687f64.sqrt();
    for _ in 0..50 {
        let g = s.sin() + 0.5 * s * s.cos();
        let dg = 1.5 * s.cos() - 0.5 * s * s.sin();
        let ds = g / dg;
        s -= ds;
        if ds.abs() <= f64::EPSILON * s {
            break;
        }
    }
    let x = s * s;
    (x, x * x.sqrt().sin())
}

/// Qing: `sum (x_i^2 - i)^2` on `[-500, 500]^d`; minimum 0 at `x_i = +-sqrt(i)`.
#[derive(Clone, Debug)]
pub struct Qing {
    d: usize,
}
impl Qing {
    /// Registry name.
    pub const NAME: &'static str = "qing";
    /// Qing in `d >= 1` variables.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParam`] for `d == 0`.
    pub fn new(d: usize) -> Result<Self> {
        check_dim(Self::NAME, d, 1)?;
        Ok(Qing { d })
    }
    /// Value at one point.
    pub fn value(&self, x: &[f64]) -> f64 {
        x.iter()
            .enumerate()
            .map(|(i, v)| (v * v - (i + 1) as f64).powi(2))
            .sum()
    }
    fn std_bounds(&self) -> Vec<(f64, f64)> {
        vec![(-500.0, 500.0); self.d]
    }
    fn known_optimum(&self) -> Option<(Vec<f64>, f64)> {
        Some(((1..=self.d).map(|i| (i as f64).sqrt()).collect(), 0.0))
    }
}
analytic!(Qing);

/// Dixon-Price: `(x_1 - 1)^2 + sum_{i=2}^d i (2 x_i^2 - x_{i-1})^2` on `[-10, 10]^d`;
/// minimum 0 at `x_i = 2^(-(2^i - 2) / 2^i)`.
#[derive(Clone, Debug)]
pub struct DixonPrice {
    d: usize,
}
impl DixonPrice {
    /// Registry name.
    pub const NAME: &'static str = "dixon-price";
    /// Dixon-Price in `d >= 1` variables.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParam`] for `d == 0`.
    pub fn new(d: usize) -> Result<Self> {
        check_dim(Self::NAME, d, 1)?;
        Ok(DixonPrice { d })
    }
    /// Value at one point.
    pub fn value(&self, x: &[f64]) -> f64 {
        let first = (x[0] - 1.0).powi(2);
        first
            + x.windows(2)
                .enumerate()
                .map(|(j, w)| (j + 2) as f64 * (2.0 * w[1] * w[1] - w[0]).powi(2))
                .sum::<f64>()
    }
    fn std_bounds(&self) -> Vec<(f64, f64)> {
        vec![(-10.0, 10.0); self.d]
    }
    fn known_optimum(&self) -> Option<(Vec<f64>, f64)> {
        // (2^i - 2) / 2^i = 1 - 2^(1 - i), computed without forming 2^i.
        let x = (1..=self.d)
            .map(|i| 2f64.powf(-(1.0 - 2f64.powi(1 - i as i32))))
            .collect();
        Some((x, 0.0))
    }
}
analytic!(DixonPrice);
