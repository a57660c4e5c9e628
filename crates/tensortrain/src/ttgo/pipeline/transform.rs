//! How a cost becomes the density that the TT approximates, with `beta` chosen from the
//! cost's observed scale and negative costs handled (see [`Transform`]).

use super::survey::Survey;
use crate::error::{Error, Result};
use crate::func::{BatchFn, MapValues};
use std::fmt;
use std::sync::Arc;

/// The density at the median cost of the survey's random points is `exp(-AUTO_BETA_LOG)`
/// of its peak when `beta` is chosen automatically: small enough that the modes stand out
/// from the bulk of the box (0.7%), large enough that the basins stay wide enough for a TT
/// of moderate rank (measured on Himmelblau with task parameters: `beta = 1` needs ranks
/// above the cap of 60 and stalls at a validation error of 0.3; `beta = 5 / median` converges).
pub const AUTO_BETA_LOG: f64 = 5.0;

/// Metadata key of the transform's kind.
pub const META_KIND: &str = "ttgo.kind";
/// Metadata key of the transform's scale.
pub const META_BETA: &str = "ttgo.beta";
/// Metadata key of the transform's offset.
pub const META_OFFSET: &str = "ttgo.offset";

/// Largest exponent the density takes: a cost below every value the survey saw can raise
/// `exp(-beta (C - C_min))` above 1, and this keeps it finite (the model then has a plateau
/// of `exp(MAX_LOG_DENSITY)` there, which the search and the local solver still find).
pub const MAX_LOG_DENSITY: f64 = 50.0;

/// How far below zero a cost may go and still count as zero for `exp(-beta C^2)`, relative
/// to the survey's median `|C|` (1 where that is 0): a cost whose minimum is exactly 0 (a
/// straight motion's path-length excess, a distance at contact) comes out as `-1e-17` or so
/// from rounding, which must not switch the transform to `exp(-beta (C - C_min))` and
/// override the user's `beta`.
pub const NEGATIVE_ROUNDING: f64 = 1e-12;

/// The cost below which [`Transform::ExpNegSquared`] switches to `exp(-beta (C - C_min))`:
/// `-NEGATIVE_ROUNDING` times the survey's median `|C|` (or 1).
pub(super) fn negative_floor(survey: &Survey) -> f64 {
    let s = survey.median_cost.abs();
    -NEGATIVE_ROUNDING * if s.is_finite() && s > 0.0 { s } else { 1.0 }
}

/// How a cost becomes an unnormalized density (monotonically non-increasing in the cost).
///
/// With `beta: None` the scale is chosen from the survey of the build (the cost at
/// uniform random points): `beta = AUTO_BETA_LOG / s` for `exp(-beta C)` and
/// `AUTO_BETA_LOG / s^2` for `exp(-beta C^2)`, with `s` the median cost minus the lowest cost
/// seen, so that the density at a typical point of the box is `exp(-AUTO_BETA_LOG)` of its
/// peak whatever the units of the cost.
#[derive(Clone)]
pub enum Transform {
    /// `P = exp(-beta C^2)`, the thesis's choice for the B.1 benchmarks. It needs `C >= 0`:
    /// for a cost that takes negative values (beyond rounding, [`NEGATIVE_ROUNDING`]) the
    /// build switches to [`Transform::ExpNeg`] and says so in [`super::BuildReport::notes`].
    ExpNegSquared {
        /// Scale `beta > 0`; `None`: from the cost's scale.
        beta: Option<f64>,
    },
    /// `P = exp(-beta (C - C_min))`, `C_min` the lowest cost the survey saw (a constant
    /// factor: it only keeps the values in range).
    ExpNeg {
        /// Scale `beta > 0`; `None`: from the cost's scale.
        beta: Option<f64>,
    },
    /// The user's own map; `name` is what model files record.
    Custom {
        /// A short description, stored in model metadata.
        name: String,
        /// The map from a cost value to a density value.
        f: Arc<dyn Fn(f64) -> f64 + Send + Sync>,
    },
}

impl fmt::Debug for Transform {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Transform::ExpNegSquared { beta } => write!(f, "ExpNegSquared {{ beta: {beta:?} }}"),
            Transform::ExpNeg { beta } => write!(f, "ExpNeg {{ beta: {beta:?} }}"),
            Transform::Custom { name, .. } => write!(f, "Custom({name})"),
        }
    }
}

impl Default for Transform {
    fn default() -> Self {
        Transform::ExpNegSquared { beta: None }
    }
}

impl Transform {
    /// Check the scale.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] (`beta`) unless it is finite and `> 0`.
    pub fn validate(&self) -> Result<()> {
        match self {
            Transform::ExpNegSquared { beta: Some(b) } | Transform::ExpNeg { beta: Some(b) }
                if !(b.is_finite() && *b > 0.0) =>
            {
                Err(Error::param(
                    "beta",
                    format!("the transform scale must be finite and > 0, got {b}"),
                ))
            }
            _ => Ok(()),
        }
    }

    /// The transform with its scale and offset fixed from the survey, and notes for the user
    /// on what was chosen and why.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] (`cost`) when the cost was not finite at any survey point.
    pub(super) fn resolve(&self, survey: &Survey) -> Result<(Resolved, Vec<String>)> {
        let mut notes = Vec::new();
        if let Transform::Custom { name, f } = self {
            return Ok((
                Resolved {
                    kind: Kind::Custom(f.clone()),
                    beta: 1.0,
                    offset: 0.0,
                    name: name.clone(),
                },
                notes,
            ));
        }
        if survey.finite == 0 {
            return Err(Error::param(
                "cost",
                format!(
                    "the cost is NaN or infinite at all {} random points of the survey: check \
                     its formula and the bounds",
                    survey.evals
                ),
            ));
        }
        let (min, median) = (survey.min_cost, survey.median_cost);
        let (mut squared, mut beta) = match self {
            Transform::ExpNegSquared { beta } => (true, *beta),
            Transform::ExpNeg { beta } => (false, *beta),
            Transform::Custom { .. } => unreachable!("handled above"),
        };
        if squared && min < negative_floor(survey) {
            notes.push(format!(
                "the cost takes negative values (down to {}): exp(-beta C^2) would peak where \
                 C = 0 instead of at the minimum, so the model uses exp(-beta (C - C_min)) \
                 (--transform exp-neg)",
                fmt_num(min)
            ));
            squared = false;
            if beta.is_some() {
                notes.push("the given beta was meant for C^2: beta is chosen again".into());
                beta = None;
            }
        }
        // exp(-beta C) only needs the shift when exp(-beta C_min) is far from 1 (it would
        // underflow or overflow); the median-based scale uses C - C_min either way.
        let scale_offset = if squared { 0.0 } else { min };
        let beta = match beta {
            Some(b) => b,
            None => {
                let s = median - scale_offset;
                if s.is_finite() && s > 0.0 {
                    let b = if squared {
                        AUTO_BETA_LOG / (s * s)
                    } else {
                        AUTO_BETA_LOG / s
                    };
                    notes.push(format!(
                        "beta = {} from the cost's scale: the density at the median cost of \
                         {} random points ({}) is exp(-{AUTO_BETA_LOG}) of its peak (set \
                         --beta to choose it)",
                        fmt_num(b),
                        survey.finite,
                        fmt_num(median)
                    ));
                    b
                } else {
                    notes.push(format!(
                        "the cost is the same ({}) at half of the random points or more, so its \
                         scale is unknown: beta = 1 (set --beta to choose it)",
                        fmt_num(median)
                    ));
                    1.0
                }
            }
        };
        let offset = if !squared && (beta * min).abs() >= 1.0 {
            min
        } else {
            0.0
        };
        let kind = if squared { Kind::Squared } else { Kind::Linear };
        let name = match (squared, offset == 0.0) {
            (true, _) => format!("exp(-{}*C^2)", fmt_num(beta)),
            (false, true) => format!("exp(-{}*C)", fmt_num(beta)),
            (false, false) if offset < 0.0 => {
                format!("exp(-{}*(C + {}))", fmt_num(beta), fmt_num(-offset))
            }
            (false, false) => format!("exp(-{}*(C - {}))", fmt_num(beta), fmt_num(offset)),
        };
        Ok((
            Resolved {
                kind,
                beta,
                offset,
                name,
            },
            notes,
        ))
    }
}

#[derive(Clone)]
enum Kind {
    Squared,
    Linear,
    Custom(Arc<dyn Fn(f64) -> f64 + Send + Sync>),
}

/// A [`Transform`] with its scale and offset fixed: what one build approximates.
#[derive(Clone)]
pub struct Resolved {
    kind: Kind,
    beta: f64,
    offset: f64,
    name: String,
}

impl fmt::Debug for Resolved {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name)
    }
}

impl Resolved {
    /// The density value of one cost value.
    #[inline]
    pub fn apply(&self, c: f64) -> f64 {
        match &self.kind {
            Kind::Squared => (-self.beta * c * c).exp(),
            Kind::Linear => (-self.beta * (c - self.offset)).min(MAX_LOG_DENSITY).exp(),
            Kind::Custom(f) => f(c),
        }
    }

    /// A one-line description (`exp(-0.04*C)`), as model files record it.
    pub fn describe(&self) -> &str {
        &self.name
    }

    /// `ln P(c)` up to a constant, for the built-in kinds (`None` for a custom map): what
    /// ratios of densities are computed from without underflow.
    pub fn log_density(&self, c: f64) -> Option<f64> {
        match self.kind {
            Kind::Squared => Some(-self.beta * c * c),
            Kind::Linear => Some(-self.beta * (c - self.offset)),
            Kind::Custom(_) => None,
        }
    }

    /// The parameters as metadata entries (`ttgo.kind`, `ttgo.beta`, `ttgo.offset`), so that a
    /// saved model can compare densities of costs ([`Resolved::from_meta`]).
    pub fn meta(&self) -> Vec<(&'static str, String)> {
        let kind = match self.kind {
            Kind::Squared => "exp-neg-squared",
            Kind::Linear => "exp-neg",
            Kind::Custom(_) => "custom",
        };
        vec![
            (META_KIND, kind.to_string()),
            (META_BETA, format!("{:e}", self.beta)),
            (META_OFFSET, format!("{:e}", self.offset)),
        ]
    }

    /// The built-in transform recorded by [`Resolved::meta`] (`None` for a custom map or a
    /// model without the entries).
    pub fn from_meta(f: &crate::model::TtFunction) -> Option<Resolved> {
        let kind = match f.meta(META_KIND)? {
            "exp-neg-squared" => Kind::Squared,
            "exp-neg" => Kind::Linear,
            _ => return None,
        };
        let beta: f64 = f.meta(META_BETA)?.parse().ok()?;
        let offset: f64 = f.meta(META_OFFSET)?.parse().ok()?;
        if !(beta.is_finite() && beta > 0.0 && offset.is_finite()) {
            return None;
        }
        Some(Resolved {
            kind,
            beta,
            offset,
            name: f.meta(super::META_TRANSFORM).unwrap_or("").to_string(),
        })
    }

    /// Whether this is `exp(-beta C^2)`.
    pub fn is_squared(&self) -> bool {
        matches!(self.kind, Kind::Squared)
    }

    /// The scale in use (1 for a custom map).
    pub fn beta(&self) -> f64 {
        self.beta
    }
}

impl crate::func::ValueMap for Resolved {
    fn map(&self, v: f64) -> f64 {
        self.apply(v)
    }
}

/// A cost seen through a [`Resolved`] transform: the density that cross approximates.
pub type Density<'a> = MapValues<&'a dyn BatchFn, Resolved>;

/// Four significant digits, without a trailing exponent for ordinary magnitudes.
pub(crate) fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || (1e-3..1e5).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).clamp(0, 8) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{v:.3e}")
    }
}
