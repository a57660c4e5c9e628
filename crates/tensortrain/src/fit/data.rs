//! What a fit from a table of data needs before it starts, shared by `tt fit` and the Python
//! `tensortrain.fit`: the basis of each axis from its `KIND:N` spelling ([`AxisSpec`]), the
//! domain over the data's range ([`data_domain`]), the roughness penalties that `auto`
//! tries ([`smoothness_grid`]) and a model's relative RMSE on chosen rows
//! ([`relative_rmse`]).
//!
//! Samples are row-major `N x d`, as everywhere in [`crate::fit`].

use crate::basis::BasisKind;
use crate::domain::{Axis, Domain};
use crate::error::{Error, Result};
use crate::TtFunction;

/// The share of a column's range added on each side when its bounds come from the data.
pub const DATA_PAD: f64 = 0.05;

/// The penalties `smoothness = auto` tries, in units of the squared mean half-width of the
/// basis axes ([`smoothness_grid`]).
pub const AUTO_SMOOTHNESS: [f64; 4] = [0.0, 1e-4, 1e-3, 1e-2];

/// The functions of one axis of a fit: `n` basis functions of a kind, or `k` categories.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AxisSpec {
    /// `n` functions of `kind` on the axis's bounds.
    Basis {
        /// Legendre, Chebyshev, B-spline (with its degree) or Fourier.
        kind: BasisKind,
        /// Number of functions.
        n: usize,
    },
    /// Categories `0..k` (the delta basis).
    Discrete(usize),
}

impl std::str::FromStr for AxisSpec {
    type Err = Error;

    /// `KIND:N` with `KIND` one of `legendre`, `chebyshev`, `bspline` (cubic;
    /// `bspline:N:DEGREE` for another degree), `fourier` or `discrete` (`N` categories),
    /// case-insensitive, `N >= 1`.
    fn from_str(s: &str) -> Result<Self> {
        let bad = || {
            Error::param(
                "basis",
                format!(
                    "'{s}': expected KIND:N with KIND legendre, chebyshev, bspline (or \
                     bspline:N:DEGREE), fourier or discrete, and N >= 1 functions"
                ),
            )
        };
        let parts: Vec<&str> = s.split(':').map(str::trim).collect();
        if !(2..=3).contains(&parts.len()) {
            return Err(bad());
        }
        let n: usize = parts[1].parse().map_err(|_| bad())?;
        if n == 0 {
            return Err(bad());
        }
        let kind = match (parts[0].to_ascii_lowercase().as_str(), parts.get(2)) {
            ("legendre", None) => BasisKind::Legendre,
            ("chebyshev", None) => BasisKind::Chebyshev,
            ("fourier", None) => BasisKind::Fourier,
            ("discrete", None) => return Ok(AxisSpec::Discrete(n)),
            ("bspline", None) => BasisKind::BSpline { degree: 3 },
            ("bspline", Some(d)) => BasisKind::BSpline {
                degree: d.parse().map_err(|_| bad())?,
            },
            _ => return Err(bad()),
        };
        Ok(AxisSpec::Basis { kind, n })
    }
}

impl std::fmt::Display for AxisSpec {
    /// The `KIND:N` spelling (which `str::parse` reads back).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AxisSpec::Discrete(k) => write!(f, "discrete:{k}"),
            AxisSpec::Basis {
                kind: BasisKind::BSpline { degree },
                n,
            } if *degree != 3 => write!(f, "bspline:{n}:{degree}"),
            AxisSpec::Basis { kind, n } => write!(f, "{}:{n}", kind.name()),
        }
    }
}

/// `v` once for every axis or once per axis, as `d` entries; `what` names it in the error.
fn per_axis<'a, T>(v: &'a [T], d: usize, what: &'static str) -> Result<Vec<&'a T>> {
    match v.len() {
        1 => Ok(vec![&v[0]; d]),
        n if n == d => Ok(v.iter().collect()),
        n => Err(Error::param(
            what,
            format!("{n} given for {d} axes; give one (every axis) or one per axis"),
        )),
    }
}

/// The domain of a fit to the row-major samples `x` (`d` columns): axis `k` carries
/// `specs[k]` (one spec for every axis, or one per axis) on `bounds[k]` (empty: every axis
/// from the data; one entry for every axis, or one per axis; `None` from the data), the
/// data's range padded by [`DATA_PAD`] of its width on each side where the bounds come from
/// the data. Non-finite values are skipped here (the fit rejects them with their row).
///
/// # Errors
/// [`Error::InvalidParam`]: `specs` or `bounds` of another length (`basis`, `bounds`), bounds
/// that are not finite with `LO < HI` (`bounds`), a constant column or one without finite
/// values where the bounds come from the data (`bounds`: give them), a basis the axis
/// cannot hold (`basis`, naming the axis).
pub fn data_domain(
    x: &[f64],
    d: usize,
    specs: &[AxisSpec],
    bounds: &[Option<(f64, f64)>],
) -> Result<Domain> {
    if d == 0 {
        return Err(Error::param("data", "no columns"));
    }
    if !x.len().is_multiple_of(d) {
        return Err(Error::shape(format!(
            "the samples have {} values, not a multiple of the {d} columns",
            x.len()
        )));
    }
    let specs = per_axis(specs, d, "basis")?;
    let none = [None];
    let bounds = per_axis(if bounds.is_empty() { &none } else { bounds }, d, "bounds")?;
    let mut axes = Vec::with_capacity(d);
    for k in 0..d {
        let kind = match *specs[k] {
            AxisSpec::Discrete(n) => {
                axes.push(Axis::discrete(n)?);
                continue;
            }
            AxisSpec::Basis { kind, n } => (kind, n),
        };
        let (lo, hi) = match *bounds[k] {
            Some((lo, hi)) if lo.is_finite() && hi.is_finite() && lo < hi => (lo, hi),
            Some((lo, hi)) => {
                return Err(Error::param(
                    "bounds",
                    format!("axis {k}: {lo}:{hi}; expected finite LO < HI"),
                ))
            }
            None => {
                let col = x.chunks_exact(d).map(|r| r[k]).filter(|v| v.is_finite());
                let (lo, hi) = col.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                    (l.min(v), h.max(v))
                });
                if lo == hi {
                    return Err(Error::param(
                        "bounds",
                        format!(
                            "column {k} of the data is constant ({lo}): a basis needs an \
                             interval; give `bounds` for it, or drop the column"
                        ),
                    ));
                }
                if lo > hi {
                    return Err(Error::param(
                        "bounds",
                        format!(
                            "column {k} of the data has no finite values; give `bounds` for \
                             it, or drop the column"
                        ),
                    ));
                }
                let pad = DATA_PAD * (hi - lo);
                (lo - pad, hi + pad)
            }
        };
        let axis = Axis::basis(kind.0, lo, hi, kind.1)
            .map_err(|e| Error::param("basis", format!("'{}' on axis {k}: {e}", specs[k])))?;
        axes.push(axis);
    }
    Domain::new(axes)
}

/// The penalties `smoothness = auto` fits ([`AUTO_SMOOTHNESS`] times the squared mean
/// half-width of the basis axes' bounds, so that the choice does not depend on the inputs'
/// units), the best by validation log-likelihood kept.
pub fn smoothness_grid(domain: &Domain) -> Vec<f64> {
    let widths: Vec<f64> = domain
        .axes()
        .iter()
        .filter(|a| a.is_basis())
        .map(|a| {
            let (lo, hi) = a.bounds();
            0.5 * (hi - lo)
        })
        .collect();
    let h = widths.iter().sum::<f64>() / widths.len().max(1) as f64;
    let h2 = if h > 0.0 { h * h } else { 1.0 };
    AUTO_SMOOTHNESS.iter().map(|l| l * h2).collect()
}

/// The relative RMSE `||F - y|| / ||y||` of `model` on the rows `rows` of the row-major
/// samples `x` and targets `y` (the absolute RMSE when those targets are all 0): the score
/// [`crate::fit::regress`] reports, for a model fitted another way (e.g. by Adam, whose
/// report holds mean losses).
///
/// # Errors
/// As [`TtFunction::eval_points`]; [`Error::Shape`] when `x`, `y` and the model's dimension
/// disagree or a row is out of range.
pub fn relative_rmse(model: &TtFunction, x: &[f64], y: &[f64], rows: &[usize]) -> Result<f64> {
    let d = model.ndim();
    if x.len() != y.len() * d || rows.iter().any(|&r| r >= y.len()) {
        return Err(Error::shape(format!(
            "{} values for {} targets of {d} variables, rows up to {:?}",
            x.len(),
            y.len(),
            rows.iter().max()
        )));
    }
    if rows.is_empty() {
        return Err(Error::param("rows", "no rows to score"));
    }
    let pts: Vec<f64> = rows
        .iter()
        .flat_map(|&r| x[r * d..r * d + d].iter().copied())
        .collect();
    let v = model.eval_points(&pts)?;
    let (e, t) = rows.iter().zip(&v).fold((0.0, 0.0), |(e, t), (&r, f)| {
        (e + (f - y[r]).powi(2), t + y[r] * y[r])
    });
    Ok(if t > 0.0 {
        (e / t).sqrt()
    } else {
        (e / rows.len() as f64).sqrt()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_specs_read_and_write_their_spelling() {
        for s in [
            "legendre:8",
            "chebyshev:3",
            "fourier:5",
            "bspline:12",
            "bspline:9:5",
            "discrete:4",
        ] {
            let spec: AxisSpec = s.parse().unwrap();
            assert_eq!(spec.to_string(), s);
        }
        assert_eq!(
            " BSpline : 7 : 3".parse::<AxisSpec>().unwrap(),
            AxisSpec::Basis {
                kind: BasisKind::BSpline { degree: 3 },
                n: 7
            }
        );
        for bad in [
            "",
            "legendre",
            "legendre:0",
            "legendre:x",
            "cubic:4",
            "legendre:4:2",
            "bspline:4:x",
            "a:1:2:3",
        ] {
            let e = bad.parse::<AxisSpec>().unwrap_err().to_string();
            assert!(e.contains("`basis`") && e.contains("KIND:N"), "{bad}: {e}");
        }
    }

    #[test]
    fn losses_and_solvers_read_their_spelling() {
        use crate::fit::{LocalSolver, Loss, DEFAULT_CG_REDUCTION};
        assert_eq!("l2".parse::<Loss>().unwrap(), Loss::Squared);
        assert_eq!(" L1 ".parse::<Loss>().unwrap(), Loss::Absolute);
        assert_eq!("huber:0.5".parse::<Loss>().unwrap(), Loss::Huber(0.5));
        for bad in [
            "",
            "l3",
            "huber",
            "huber:0",
            "huber:-1",
            "huber:inf",
            "huber:x",
        ] {
            let e = bad.parse::<Loss>().unwrap_err().to_string();
            assert!(
                e.contains("`loss`") && e.contains("huber:DELTA"),
                "{bad}: {e}"
            );
        }
        assert_eq!("auto".parse::<LocalSolver>().unwrap(), LocalSolver::Auto);
        assert_eq!(
            "Normal".parse::<LocalSolver>().unwrap(),
            LocalSolver::Normal
        );
        assert_eq!("cg".parse::<LocalSolver>().unwrap(), LocalSolver::cg());
        assert_eq!(
            "cg:3".parse::<LocalSolver>().unwrap(),
            LocalSolver::Cg {
                max_iters: 3,
                reduction: DEFAULT_CG_REDUCTION
            }
        );
        for bad in ["", "cg:0", "cg:x", "qr"] {
            let e = bad.parse::<LocalSolver>().unwrap_err().to_string();
            assert!(
                e.contains("`solver`") && e.contains("cg:ITERS"),
                "{bad}: {e}"
            );
        }
    }

    #[test]
    fn the_domain_pads_the_data_range_and_takes_given_bounds() {
        // Two columns: x0 in [0, 2], x1 in [-1, 3].
        let x = [0.0, -1.0, 2.0, 3.0, 1.0, 0.0];
        let leg: AxisSpec = "legendre:4".parse().unwrap();
        let dom = data_domain(&x, 2, &[leg], &[]).unwrap();
        assert_eq!(dom.axis(0).bounds(), (-0.1, 2.1));
        assert_eq!(dom.axis(1).bounds(), (-1.2, 3.2));
        assert_eq!(dom.modes(), vec![4, 4]);
        let dom = data_domain(&x, 2, &[leg, AxisSpec::Discrete(3)], &[Some((-5.0, 5.0))]).unwrap();
        assert_eq!(dom.axis(0).bounds(), (-5.0, 5.0));
        assert!(!dom.axis(1).is_basis() && dom.axis(1).len() == 3);
        let dom = data_domain(&x, 2, &[leg], &[None, Some((-4.0, 4.0))]).unwrap();
        assert_eq!(dom.axis(0).bounds(), (-0.1, 2.1));
        assert_eq!(dom.axis(1).bounds(), (-4.0, 4.0));
        // A non-finite value is skipped (the fit reports it with its row).
        let dom = data_domain(&[0.0, f64::NAN, 1.0], 1, &[leg], &[]).unwrap();
        assert_eq!(dom.axis(0).bounds(), (-0.05, 1.05));
    }

    #[test]
    fn a_bad_domain_is_an_error_naming_the_column_or_parameter() {
        let leg: AxisSpec = "legendre:4".parse().unwrap();
        let err = |x: &[f64], d, s: &[AxisSpec], b: &[Option<(f64, f64)>]| {
            data_domain(x, d, s, b).unwrap_err().to_string()
        };
        let e = err(&[1.0, 0.0, 1.0, 5.0], 2, &[leg], &[]);
        assert!(
            e.contains("column 0") && e.contains("constant") && e.contains("`bounds`"),
            "{e}"
        );
        let e = err(&[f64::NAN, f64::INFINITY], 1, &[leg], &[]);
        assert!(e.contains("no finite values"), "{e}");
        let e = err(&[0.0, 1.0], 1, &[leg], &[Some((1.0, 1.0))]);
        assert!(e.contains("axis 0") && e.contains("LO < HI"), "{e}");
        let e = err(&[0.0, 1.0], 1, &[leg], &[Some((0.0, f64::INFINITY))]);
        assert!(e.contains("LO < HI"), "{e}");
        let e = err(&[0.0, 1.0, 2.0], 3, &[leg, leg], &[]);
        assert!(
            e.contains("`basis`") && e.contains("2 given for 3 axes"),
            "{e}"
        );
        let e = err(&[0.0, 1.0, 2.0], 3, &[leg], &[None, None]);
        assert!(
            e.contains("`bounds`") && e.contains("2 given for 3 axes"),
            "{e}"
        );
        let e = err(&[0.0, 1.0, 2.0], 2, &[leg], &[]);
        assert!(e.contains("multiple of the 2 columns"), "{e}");
        // B-splines of degree 3 need at least 4 functions.
        let e = err(&[0.0, 1.0], 1, &["bspline:3".parse().unwrap()], &[]);
        assert!(e.contains("'bspline:3' on axis 0"), "{e}");
    }

    #[test]
    fn the_auto_smoothness_grid_scales_with_the_squared_half_width() {
        let leg: AxisSpec = "legendre:4".parse().unwrap();
        let dom = data_domain(&[0.0], 1, &[leg], &[Some((-3.0, 3.0))]).unwrap();
        let g = smoothness_grid(&dom);
        assert_eq!(g.len(), AUTO_SMOOTHNESS.len());
        for (a, b) in g.iter().zip(AUTO_SMOOTHNESS) {
            assert!((a - 9.0 * b).abs() <= 1e-15 * 9.0);
        }
    }

    #[test]
    fn relative_rmse_is_the_norm_of_the_residual_over_the_targets() {
        // F(x) = x on [-1, 1] in a Legendre basis: the fit reproduces it exactly.
        let leg: AxisSpec = "legendre:2".parse().unwrap();
        let x = [-1.0, -0.5, 0.25, 1.0];
        let y = [-1.0, -0.5, 0.25, 1.0];
        let dom = data_domain(&x, 1, &[leg], &[Some((-1.0, 1.0))]).unwrap();
        let p = crate::fit::FitParams::default().max_rank(1).validation(0.0);
        let (m, _) = crate::fit::regress(&dom, &x, &y, &p).unwrap();
        assert!(relative_rmse(&m, &x, &y, &[0, 1, 2, 3]).unwrap() < 1e-12);
        // Against targets 1 above the model on two rows: sqrt((1 + 1) / (0 + 0.25)).
        let y2 = [0.0, 0.5, 0.25, 1.0];
        let e = relative_rmse(&m, &x, &y2, &[0, 1]).unwrap();
        // (The fit itself is exact to the ridge's 1e-12 relative, so 1e-9 here.)
        assert!((e - (2.0f64 / 0.25).sqrt()).abs() < 1e-9, "{e}");
        // All-zero targets: the absolute RMSE.
        let z = [0.0; 4];
        let e = relative_rmse(&m, &x, &z, &[0, 3]).unwrap();
        assert!((e - 1.0).abs() < 1e-9, "{e}");
        assert!(relative_rmse(&m, &x, &y, &[4]).is_err());
        assert!(relative_rmse(&m, &x, &y, &[]).is_err());
    }
}
