//! The benchmark costs of thesis appendix B.1, with their task parameters, and the
//! cost-to-density transform.
//!
//! Two notes on the printed formulas. (1) B.1 prints the Rosenbrock term as
//! `(y_{2k-1} - a)^2 + b (y_{2k-1} - y_{2k}^2)^2` but states the minimizer
//! `(a, a^2, ..., a, a^2)`; only the classical form `(a - y_{2k-1})^2 + b (y_{2k} -
//! y_{2k-1}^2)^2` has that minimizer, so that is what [`Rosenbrock`] implements. (2) The
//! densities are printed both as `exp(-C)` and `exp(-C^2)`; [`NegExp`] offers both
//! (`power` 1 or 2) with a scale.

use super::{analytic, check_dim, KnownOptimum, TestFunction};
use crate::error::{Error, Result};
use crate::func::BatchFn;
use std::f64::consts::PI;

/// Paired Rosenbrock with parameters `(a, b)`, `d` even:
/// `sum_{k=1}^{d/2} (a - y_{2k-1})^2 + b (y_{2k} - y_{2k-1}^2)^2` on `[-2, 2]^d`; minimum 0
/// at `(a, a^2, ..., a, a^2)`.
#[derive(Clone, Debug)]
pub struct Rosenbrock {
    d: usize,
    a: f64,
    b: f64,
}
impl Rosenbrock {
    /// Registry name.
    pub const NAME: &'static str = "rosenbrock";
    /// Rosenbrock in an even number `d >= 2` of variables.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for odd or zero `d`, or non-finite `a`, `b`.
    pub fn new(d: usize, a: f64, b: f64) -> Result<Self> {
        check_even(Self::NAME, d, 2)?;
        if !a.is_finite() || !b.is_finite() {
            return Err(Error::param(
                "a, b",
                format!("must be finite, got ({a}, {b})"),
            ));
        }
        Ok(Rosenbrock { d, a, b })
    }
    /// Value at one point.
    pub fn value(&self, y: &[f64]) -> f64 {
        rosenbrock(self.a, self.b, y)
    }
    fn std_bounds(&self) -> Vec<(f64, f64)> {
        vec![(-2.0, 2.0); self.d]
    }
    fn known_optimum(&self) -> Option<(Vec<f64>, f64)> {
        let x = (0..self.d)
            .map(|i| if i % 2 == 0 { self.a } else { self.a * self.a })
            .collect();
        Some((x, 0.0))
    }
}
analytic!(Rosenbrock);

fn rosenbrock(a: f64, b: f64, y: &[f64]) -> f64 {
    y.chunks_exact(2)
        .map(|p| (a - p[0]).powi(2) + b * (p[1] - p[0] * p[0]).powi(2))
        .sum()
}

fn check_even(name: &'static str, d: usize, min: usize) -> Result<()> {
    check_dim(name, d, min)?;
    if d % 2 == 1 {
        return Err(Error::param(
            "dim",
            format!("`{name}` needs an even number of variables, got {d}"),
        ));
    }
    Ok(())
}

/// Rosenbrock with its task parameters as variables (thesis B.1): `x = (a, b, y_1..y_{d-2})`
/// on `[-1.5, 1.5] x [50, 150] x [-2, 2]^{d-2}`, `d - 2` even. The minimum 0 is attained on
/// the whole set `{(a, b, a, a^2, ...)}`; [`TestFunction::optimum`] reports the classical
/// `(1, 100, 1, 1, ..., 1)`.
#[derive(Clone, Debug)]
pub struct RosenbrockTask {
    d: usize,
}
impl RosenbrockTask {
    /// Registry name.
    pub const NAME: &'static str = "rosenbrock-task";
    /// Task-parameterized Rosenbrock in `d` variables (`d >= 4`, even).
    ///
    /// # Errors
    /// [`Error::InvalidParam`] otherwise.
    pub fn new(d: usize) -> Result<Self> {
        check_even(Self::NAME, d, 4)?;
        Ok(RosenbrockTask { d })
    }
    /// Value at one point.
    pub fn value(&self, x: &[f64]) -> f64 {
        rosenbrock(x[0], x[1], &x[2..])
    }
    fn std_bounds(&self) -> Vec<(f64, f64)> {
        let mut b = vec![(-1.5, 1.5), (50.0, 150.0)];
        b.resize(self.d, (-2.0, 2.0));
        b
    }
    fn known_optimum(&self) -> Option<(Vec<f64>, f64)> {
        let mut x = vec![1.0, 100.0];
        x.resize(self.d, 1.0);
        Some((x, 0.0))
    }
}
analytic!(RosenbrockTask, super::TransformKind::ExpNegSquared, {
    fn task_dims(&self) -> usize {
        2
    }
    fn global_optimum(&self) -> KnownOptimum {
        KnownOptimum::TaskDependent {
            rule: "minimum 0 at (x2, x3, ..) = (a, a^2, .., a, a^2) for the task (a, b) = (x0, x1)",
        }
    }
});

/// Himmelblau with parameters `(a, b)`: `(y_1^2 + y_2 - a)^2 + (y_1 + y_2^2 - b)^2` on
/// `[-5, 5]^2`. The classical `(a, b) = (11, 7)` has four global minima with value 0, one at
/// `(3, 2)` (reported by [`TestFunction::optimum`]); for other parameters the minimum 0 is
/// attained where both squares vanish, if anywhere, and [`TestFunction::optimum`] is `None`.
#[derive(Clone, Debug)]
pub struct Himmelblau {
    d: usize,
    a: f64,
    b: f64,
}
impl Himmelblau {
    /// Registry name.
    pub const NAME: &'static str = "himmelblau";
    /// Himmelblau (`d` must be 2).
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for `d != 2` or non-finite parameters.
    pub fn new(d: usize, a: f64, b: f64) -> Result<Self> {
        if d != 2 {
            return Err(Error::param(
                "dim",
                format!("`himmelblau` needs d = 2, got {d}"),
            ));
        }
        if !a.is_finite() || !b.is_finite() {
            return Err(Error::param(
                "a, b",
                format!("must be finite, got ({a}, {b})"),
            ));
        }
        Ok(Himmelblau { d, a, b })
    }
    /// Value at one point.
    pub fn value(&self, y: &[f64]) -> f64 {
        himmelblau(self.a, self.b, y[0], y[1])
    }
    fn std_bounds(&self) -> Vec<(f64, f64)> {
        vec![(-5.0, 5.0); 2]
    }
    fn known_optimum(&self) -> Option<(Vec<f64>, f64)> {
        (self.a == 11.0 && self.b == 7.0).then(|| (vec![3.0, 2.0], 0.0))
    }
}
analytic!(Himmelblau, super::TransformKind::ExpNeg, {
    fn global_optimum(&self) -> KnownOptimum {
        match self.known_optimum() {
            Some((x, value)) => KnownOptimum::Minimum {
                x,
                value,
                note: Some(
                    "one of four: also near (-2.805, 3.131), (-3.779, -3.283), (3.584, -1.848)",
                ),
            },
            None => KnownOptimum::Unknown,
        }
    }
});

fn himmelblau(a: f64, b: f64, y1: f64, y2: f64) -> f64 {
    (y1 * y1 + y2 - a).powi(2) + (y1 + y2 * y2 - b).powi(2)
}

/// Himmelblau with its task parameters as variables (thesis B.1): `x = (a, b, y_1, y_2)` on
/// `[0, 15]^2 x [-5, 5]^2`; minimum 0, e.g. at `(11, 7, 3, 2)`.
#[derive(Clone, Debug)]
pub struct HimmelblauTask {
    d: usize,
}
impl HimmelblauTask {
    /// Registry name.
    pub const NAME: &'static str = "himmelblau-task";
    /// Task-parameterized Himmelblau (`d` must be 4).
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for `d != 4`.
    pub fn new(d: usize) -> Result<Self> {
        if d != 4 {
            return Err(Error::param(
                "dim",
                format!("`himmelblau-task` needs d = 4, got {d}"),
            ));
        }
        Ok(HimmelblauTask { d })
    }
    /// Value at one point.
    pub fn value(&self, x: &[f64]) -> f64 {
        himmelblau(x[0], x[1], x[2], x[3])
    }
    fn std_bounds(&self) -> Vec<(f64, f64)> {
        vec![(0.0, 15.0), (0.0, 15.0), (-5.0, 5.0), (-5.0, 5.0)]
    }
    fn known_optimum(&self) -> Option<(Vec<f64>, f64)> {
        Some((vec![11.0, 7.0, 3.0, 2.0], 0.0))
    }
}
analytic!(HimmelblauTask, super::TransformKind::ExpNeg, {
    fn task_dims(&self) -> usize {
        2
    }
    fn global_optimum(&self) -> KnownOptimum {
        KnownOptimum::TaskDependent {
            rule: "minimum 0 where x2^2 + x3 = a and x2 + x3^2 = b for the task (a, b) = \
                   (x0, x1), if both can hold (up to four points; (3, 2) and three more for (11, 7))",
        }
    }
});

/// The sinusoid of thesis B.1: cost `C(x) = 1 - 0.5 (1 + sin(4 pi |x| / sqrt(d)))` on
/// `[-2, 2]^d`, density `P = 1 - C` ([`Sinusoid::density`]). The minimum 0 is attained on
/// the spheres `|x| = sqrt(d) (1/8 + m/2)`; [`TestFunction::optimum`] reports
/// `x = (1/8, ..., 1/8)`.
#[derive(Clone, Debug)]
pub struct Sinusoid {
    d: usize,
}
impl Sinusoid {
    /// Registry name.
    pub const NAME: &'static str = "sinusoid";
    /// The sinusoid in `d >= 1` variables.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for `d == 0`.
    pub fn new(d: usize) -> Result<Self> {
        check_dim(Self::NAME, d, 1)?;
        Ok(Sinusoid { d })
    }
    /// Cost at one point.
    pub fn value(&self, x: &[f64]) -> f64 {
        let r = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        1.0 - 0.5 * (1.0 + (4.0 * PI * r / (x.len() as f64).sqrt()).sin())
    }
    /// Density `P = 1 - C` at one point.
    pub fn density(&self, x: &[f64]) -> f64 {
        1.0 - self.value(x)
    }
    fn std_bounds(&self) -> Vec<(f64, f64)> {
        vec![(-2.0, 2.0); self.d]
    }
    fn known_optimum(&self) -> Option<(Vec<f64>, f64)> {
        Some((vec![0.125; self.d], 0.0))
    }
}
analytic!(Sinusoid, super::TransformKind::ExpNegSquared, {
    fn global_optimum(&self) -> KnownOptimum {
        KnownOptimum::Minimum {
            x: vec![0.125; self.d],
            value: 0.0,
            note: Some("attained on the spheres |x| = sqrt(d) (1/8 + m/2), m = 0, 1, .."),
        }
    }
});

/// The density `exp(-scale * c(x)^power)` of a cost `c` (thesis 4 and B.1), `power` 1 or 2.
/// Its maximizers are the cost's minimizers; as a [`TestFunction`] it keeps the cost's name
/// and bounds and reports no minimum (it is a density).
pub struct NegExp<F> {
    inner: crate::func::MapValues<F, NegExpMap>,
}

/// `v -> exp(-scale v^power)`.
struct NegExpMap {
    scale: f64,
    power: i32,
}

impl crate::func::ValueMap for NegExpMap {
    fn map(&self, v: f64) -> f64 {
        (-self.scale * v.powi(self.power)).exp()
    }
}
impl<F: BatchFn> NegExp<F> {
    /// Wrap `cost`.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] if `scale` is not positive and finite or `power` is not 1 or 2.
    pub fn new(cost: F, scale: f64, power: i32) -> Result<Self> {
        if !(scale > 0.0 && scale.is_finite()) {
            return Err(Error::param(
                "scale",
                format!("must be positive, got {scale}"),
            ));
        }
        if power != 1 && power != 2 {
            return Err(Error::param(
                "power",
                format!("must be 1 or 2, got {power}"),
            ));
        }
        Ok(NegExp {
            inner: crate::func::MapValues::new(cost, NegExpMap { scale, power }),
        })
    }
    /// The wrapped cost.
    pub fn cost(&self) -> &F {
        self.inner.inner()
    }
}
impl<F: BatchFn> BatchFn for NegExp<F> {
    fn ndim(&self) -> usize {
        self.inner.ndim()
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        self.inner.eval_points(x, out)
    }
}
impl<F: TestFunction> TestFunction for NegExp<F> {
    fn name(&self) -> &str {
        self.cost().name()
    }
    fn bounds(&self) -> Vec<(f64, f64)> {
        self.cost().bounds()
    }
    fn optimum(&self) -> Option<(Vec<f64>, f64)> {
        None
    }
    /// The maximum `exp(-scale c_min^power)` at the cost's minimizer, where that is known.
    fn global_optimum(&self) -> KnownOptimum {
        match self.cost().optimum() {
            Some((x, c)) => KnownOptimum::Maximum {
                x,
                value: crate::func::ValueMap::map(self.inner.map(), c),
            },
            None => KnownOptimum::Unknown,
        }
    }
    /// `exp(-scale c^power)` is a density.
    fn is_density(&self) -> bool {
        true
    }
}
