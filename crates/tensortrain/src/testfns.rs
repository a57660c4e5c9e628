//! Analytic test functions with known structure and optima.
//!
//! Every function here is a [`BatchFn`] (row-major batches of points in, one value per row
//! out; long batches are evaluated in parallel, deterministically) with a public
//! constructor and, where known, its exact TT ranks, integral or global minimum:
//!
//! - exact low-rank fixtures ([`SeparableProduct`] rank 1, [`SumOfTerms`] rank 2,
//!   [`TrigOfSum`] rank 2), each with `ranks()` and an exact `to_tt(&Domain)`;
//! - densities with exact integrals: [`Gaussian`] (isotropic or full covariance) and the
//!   mixture [`Gmm`] (integral over `R^d` = sum of its weights), from [`crate::gmm`];
//! - the benchmark functions of thesis appendix B.1 with their task parameters:
//!   [`Rosenbrock`], [`RosenbrockTask`], [`Himmelblau`], [`HimmelblauTask`], [`Sinusoid`],
//!   and the cost-to-density transform [`NegExp`] (`exp(-scale * c(x)^power)`);
//! - the global-optimization suite on its standard domains: [`Ackley`], [`Alpine`],
//!   [`Griewank`], [`Michalewicz`], [`Rastrigin`], [`Schaffer`], [`Schwefel`], [`Qing`],
//!   [`DixonPrice`];
//! - [`GmmModes`]: the B.1-style mixture as a cost `-ln P`, with a known global optimum and
//!   five competing modes.
//!
//! [`by_name`] builds any of them by its lowercase registry name ([`NAMES`]) with default
//! parameters; this is the contract the CLI codes against. Each function also says how an
//! optimizer should see it: [`TestFunction::is_density`] (a density is maximized, as the
//! cost `-P`) and [`TestFunction::preferred_transform`] (the cost-to-density map TTGO
//! should use, a [`TransformKind`]).

mod gmm_modes;
mod lowrank;
mod suite;
mod thesis;

pub use crate::gmm::{Gaussian, Gmm};
pub use gmm_modes::GmmModes;
pub use lowrank::{SeparableProduct, SumOfTerms, TrigOfSum, UnivariateFn};
pub use suite::{
    Ackley, Alpine, DixonPrice, Griewank, Michalewicz, Qing, Rastrigin, Schaffer, Schwefel,
};
pub use thesis::{Himmelblau, HimmelblauTask, NegExp, Rosenbrock, RosenbrockTask, Sinusoid};

use crate::error::{Error, Result};
use crate::func::BatchFn;
use crate::ttgo::pipeline::Transform;
use std::sync::Arc;

/// A test function with metadata.
pub trait TestFunction: BatchFn + Send {
    /// Registry name.
    fn name(&self) -> &str;
    /// Standard domain, one `(lo, hi)` per variable.
    fn bounds(&self) -> Vec<(f64, f64)>;
    /// Known global minimizer and minimum value, if known.
    fn optimum(&self) -> Option<(Vec<f64>, f64)>;
    /// Number of leading variables that are task parameters rather than decision variables
    /// (thesis B.1): 0 unless the function says otherwise; 2 for [`RosenbrockTask`] and
    /// [`HimmelblauTask`], whose task `(a, b)` is `(x0, x1)`.
    fn task_dims(&self) -> usize {
        0
    }
    /// What is known about the global optimum, in a form to show a person: by default
    /// [`TestFunction::optimum`] as a [`KnownOptimum::Minimum`] (or
    /// [`KnownOptimum::Unknown`]); a density reports its maximum, a task-parameterized cost
    /// the rule its minimizers follow.
    fn global_optimum(&self) -> KnownOptimum {
        match self.optimum() {
            Some((x, value)) => KnownOptimum::Minimum {
                x,
                value,
                note: None,
            },
            None => KnownOptimum::Unknown,
        }
    }
    /// Whether the values are a density `P >= 0` to be maximized (an optimizer minimizes
    /// the cost `-P`) rather than a cost to be minimized. `false` unless the function says
    /// otherwise; `true` for [`Gaussian`], [`Gmm`] and [`NegExp`].
    fn is_density(&self) -> bool {
        false
    }
    /// How TTGO should turn this function's cost into a density: [`TransformKind::Negate`]
    /// for a density (its cost is `-P`), otherwise [`TransformKind::ExpNegSquared`] (the
    /// thesis's default) unless the function says otherwise ([`Himmelblau`],
    /// [`HimmelblauTask`] and [`GmmModes`] prefer [`TransformKind::ExpNeg`], as in thesis
    /// B.1: their costs grow fast and `exp(-C)` keeps the basins wide enough to sample).
    fn preferred_transform(&self) -> TransformKind {
        if self.is_density() {
            TransformKind::Negate
        } else {
            TransformKind::ExpNegSquared
        }
    }
    /// The scale `beta` to use with [`TestFunction::preferred_transform`], when the function
    /// has a natural one; `None` (the default) lets the TTGO build choose it from the cost's
    /// scale. [`GmmModes`] is `-ln` of a mixture, and `exp(-1 C)` is exactly that mixture: a
    /// sum of separable Gaussians, of TT rank at most its number of components, where any
    /// other power of the mixture has a high rank.
    fn preferred_beta(&self) -> Option<f64> {
        None
    }
}

/// What is known about a test function's global optimum ([`TestFunction::global_optimum`]).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum KnownOptimum {
    /// A cost's global minimum `value`, attained at `x`; where the minimizer is not unique,
    /// `x` is one of them and `note` says where the others are.
    Minimum {
        /// A global minimizer.
        x: Vec<f64>,
        /// The minimum.
        value: f64,
        /// Where the other minimizers are, if there are others.
        note: Option<&'static str>,
    },
    /// A density's global maximum `value`, attained at `x`.
    Maximum {
        /// The maximizer.
        x: Vec<f64>,
        /// The maximum.
        value: f64,
    },
    /// The optimum depends on the task variables ([`TestFunction::task_dims`]); `rule` says
    /// where it lies in terms of them.
    TaskDependent {
        /// The minimum and its minimizers as a function of the task, in words.
        rule: &'static str,
    },
    /// Not known in closed form (a random mixture, a fixture without a tracked optimum).
    Unknown,
}

/// A cost-to-density transform without its scale: what a [`TestFunction`] prefers, turned
/// into the pipeline's [`Transform`] by [`TransformKind::with_beta`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum TransformKind {
    /// `P = exp(-beta C^2)` ([`Transform::ExpNegSquared`]; needs `C >= 0`).
    ExpNegSquared,
    /// `P = exp(-beta C)` ([`Transform::ExpNeg`]).
    ExpNeg,
    /// `P = -C`: the function is a density and `C = -P` its cost; `beta` is not used.
    Negate,
}

impl TransformKind {
    /// The pipeline's transform with the scale `beta` (`None`: chosen from the cost's scale
    /// when a model is built; validated then).
    ///
    /// ```
    /// use tensortrain::testfns::{by_name, TestFunction, TransformKind};
    /// use tensortrain::ttgo::pipeline::Transform;
    /// let t = by_name("himmelblau", 2)?.preferred_transform().with_beta(Some(1.0));
    /// assert!(matches!(t, Transform::ExpNeg { beta: Some(b) } if b == 1.0));
    /// # Ok::<(), tensortrain::Error>(())
    /// ```
    pub fn with_beta(self, beta: Option<f64>) -> Transform {
        match self {
            TransformKind::ExpNegSquared => Transform::ExpNegSquared { beta },
            TransformKind::ExpNeg => Transform::ExpNeg { beta },
            TransformKind::Negate => Transform::Custom {
                name: "-C (the function is a density)".into(),
                f: Arc::new(|c: f64| -c),
            },
        }
    }
}

/// Names accepted by [`by_name`].
pub const NAMES: &[&str] = &[
    "ackley",
    "alpine",
    "cos-of-sum",
    "dixon-price",
    "gaussian",
    "gmm",
    "gmm-modes",
    "griewank",
    "himmelblau",
    "himmelblau-task",
    "michalewicz",
    "product",
    "qing",
    "rastrigin",
    "rosenbrock",
    "rosenbrock-task",
    "schaffer",
    "schwefel",
    "sin-of-sum",
    "sinusoid",
    "sum",
];

/// Largest number of variables [`by_name`] accepts (guards absurd user input).
pub const MAX_DIM: usize = 1 << 16;

/// Build the test function `name` in `d` variables with its default parameters.
///
/// Defaults: `rosenbrock` is the paired form with `(a, b) = (1, 100)` (even `d`);
/// `rosenbrock-task` has the task parameters `(a, b)` as its first two variables (even
/// `d >= 4`); `himmelblau` uses `(a, b) = (11, 7)` (`d = 2`); `himmelblau-task` has
/// variables `(a, b, y1, y2)` (`d = 4`); `schaffer` needs `d >= 2`; `gaussian` is the
/// standard normal density on `[-5, 5]^d`; `gmm` is `Gmm::random_reference(d, 4, 0.09, (-1, 1), 0)` on
/// `[-2, 2]^d`; `gmm-modes` is [`GmmModes`] with `beta = 25` on `[-2, 2]^d`; `product`,
/// `sum`, `sin-of-sum` and `cos-of-sum` are the
/// `standard` fixtures of [`SeparableProduct`], [`SumOfTerms`] and [`TrigOfSum`].
///
/// # Errors
/// Unknown name (the message lists [`NAMES`]) or a `d` it does not support.
pub fn by_name(name: &str, d: usize) -> Result<Box<dyn TestFunction>> {
    if d == 0 || d > MAX_DIM {
        return Err(Error::param(
            "dim",
            format!("test functions take between 1 and {MAX_DIM} variables, got {d}"),
        ));
    }
    Ok(match name {
        "ackley" => Box::new(Ackley::new(d)?),
        "alpine" => Box::new(Alpine::new(d)?),
        "cos-of-sum" => Box::new(TrigOfSum::cos_of_sum(d)?),
        "dixon-price" => Box::new(DixonPrice::new(d)?),
        "gaussian" => Box::new(Gaussian::isotropic(vec![0.0; d], 1.0)?.with_bounds(-5.0, 5.0)?),
        // Standard deviation 0.3: the variance 0.3^2 gives back 0.3 exactly.
        "gmm" => Box::new(
            Gmm::random_reference(d, 4, 0.3 * 0.3, (-1.0, 1.0), 0)?.with_bounds(-2.0, 2.0)?,
        ),
        "gmm-modes" => Box::new(GmmModes::new(d, GmmModes::DEFAULT_BETA)?),
        "griewank" => Box::new(Griewank::new(d)?),
        "himmelblau" => Box::new(Himmelblau::new(d, 11.0, 7.0)?),
        "himmelblau-task" => Box::new(HimmelblauTask::new(d)?),
        "michalewicz" => Box::new(Michalewicz::new(d)?),
        "product" => Box::new(SeparableProduct::standard(d)?),
        "qing" => Box::new(Qing::new(d)?),
        "rastrigin" => Box::new(Rastrigin::new(d)?),
        "rosenbrock" => Box::new(Rosenbrock::new(d, 1.0, 100.0)?),
        "rosenbrock-task" => Box::new(RosenbrockTask::new(d)?),
        "schaffer" => Box::new(Schaffer::new(d)?),
        "schwefel" => Box::new(Schwefel::new(d)?),
        "sin-of-sum" => Box::new(TrigOfSum::sin_of_sum(d)?),
        "sinusoid" => Box::new(Sinusoid::new(d)?),
        "sum" => Box::new(SumOfTerms::standard(d)?),
        _ => {
            return Err(Error::param(
                "function",
                format!(
                    "unknown test function `{name}`; valid names: {}",
                    NAMES.join(", ")
                ),
            ))
        }
    })
}

/// `Err` unless `d >= min`.
pub(crate) fn check_dim(name: &'static str, d: usize, min: usize) -> Result<()> {
    if d < min || d > MAX_DIM {
        return Err(Error::param(
            "dim",
            format!("`{name}` needs between {min} and {MAX_DIM} variables, got {d}"),
        ));
    }
    Ok(())
}

/// Implement [`BatchFn`] and [`TestFunction`] for a type with a field `d` and inherent
/// methods `value(&self, &[f64]) -> f64`, `std_bounds(&self) -> Vec<(f64, f64)>` and
/// `known_optimum(&self) -> Option<(Vec<f64>, f64)>`, and a constant `NAME`; a cost to
/// minimize, with the preferred transform given as a second argument (default
/// `exp(-beta C^2)`) and further trait items in braces as a third.
macro_rules! analytic {
    ($t:ty) => {
        $crate::testfns::analytic!($t, $crate::testfns::TransformKind::ExpNegSquared);
    };
    ($t:ty, $transform:expr) => {
        $crate::testfns::analytic!($t, $transform, {});
    };
    ($t:ty, $transform:expr, { $($extra:tt)* }) => {
        impl $crate::func::BatchFn for $t {
            fn ndim(&self) -> usize {
                self.d
            }
            fn eval_points(&self, x: &[f64], out: &mut [f64]) -> $crate::error::Result<()> {
                $crate::func::map_rows(self.d, x, out, |p| self.value(p))
            }
        }
        impl $crate::testfns::TestFunction for $t {
            fn name(&self) -> &str {
                Self::NAME
            }
            fn bounds(&self) -> Vec<(f64, f64)> {
                self.std_bounds()
            }
            fn optimum(&self) -> Option<(Vec<f64>, f64)> {
                self.known_optimum()
            }
            fn preferred_transform(&self) -> $crate::testfns::TransformKind {
                $transform
            }
            $($extra)*
        }
    };
}
pub(crate) use analytic;

#[cfg(test)]
mod tests;
