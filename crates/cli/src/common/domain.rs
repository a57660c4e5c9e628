//! Domain arguments: `--dim D`, `--bounds LO:HI` and `--grid N` (once for every axis or once
//! per axis) as one [`DomainArgs`], `--axis KIND`, and comma-separated lists.

use super::error::{lib_err_as, usage, Flags};
use anyhow::Result;
use clap::{Args, ValueEnum};
use tensortrain::{Axis, Domain};

/// The box and the grid a function is approximated on, as `tt cross` and the TTGO commands
/// take them (`#[command(flatten)]` into a command's arguments).
#[derive(Args, Debug)]
pub struct DomainArgs {
    /// Number of variables D.
    #[arg(long, short = 'd')]
    pub dim: usize,
    /// Bounds LO:HI, once for every axis or D times, one per axis (default: the function's
    /// standard domain, or -1:1 for expressions).
    #[arg(long, allow_hyphen_values = true, value_name = "LO:HI")]
    pub bounds: Vec<String>,
    /// Grid nodes per axis, once for every axis or D times (a uniform axis includes both ends).
    #[arg(long, value_name = "N")]
    pub grid: Vec<usize>,
}

impl DomainArgs {
    /// `--dim`, checked.
    ///
    /// # Errors
    /// A usage error for `--dim 0`.
    pub fn ndim(&self) -> Result<usize> {
        if self.dim == 0 {
            return Err(usage("--dim must be at least 1"));
        }
        Ok(self.dim)
    }

    /// The node counts per axis ([`grid_sizes`]).
    ///
    /// # Errors
    /// As [`grid_sizes`].
    pub fn grid_sizes(&self, default_grid: usize) -> Result<Vec<usize>> {
        grid_sizes(self.dim, &self.grid, default_grid)
    }

    /// The domain of axes of `kind` ([`build_domain`]).
    ///
    /// # Errors
    /// As [`build_domain`].
    pub fn domain(
        &self,
        kind: AxisKindArg,
        default_bounds: &[(f64, f64)],
        default_grid: usize,
    ) -> Result<Domain> {
        build_domain(
            self.dim,
            &self.bounds,
            &self.grid,
            kind,
            default_bounds,
            default_grid,
        )
    }
}

/// The kind of grid on every axis (`--axis`).
#[derive(Copy, Clone, Debug, ValueEnum)]
pub enum AxisKindArg {
    /// Equispaced nodes including both ends.
    Uniform,
    /// Chebyshev points of the first kind.
    Chebyshev,
    /// Gauss-Legendre nodes.
    GaussLegendre,
}

/// The library's names of the domain arguments.
const DOMAIN_FLAGS: &Flags = &[("grid", "--grid"), ("bounds", "--bounds")];

/// A comma-separated list of numbers (empty items are skipped).
///
/// # Errors
/// A usage error naming `name` and the item that is not a number.
pub fn parse_list<T: std::str::FromStr>(s: &str, name: &str) -> Result<Vec<T>> {
    s.split(',')
        .filter(|t| !t.trim().is_empty())
        .map(|t| {
            t.trim()
                .parse::<T>()
                .map_err(|_| usage(format!("{name}: '{}' is not a number (in '{s}')", t.trim())))
        })
        .collect()
}

fn parse_bounds(s: &str) -> Result<(f64, f64)> {
    let (lo, hi) = s
        .split_once(':')
        .ok_or_else(|| usage(format!("--bounds expects LO:HI, got '{s}'")))?;
    let p = |v: &str| {
        v.trim()
            .parse::<f64>()
            .map_err(|_| usage(format!("--bounds: '{v}' is not a number (in '{s}')")))
    };
    let (lo, hi) = (p(lo)?, p(hi)?);
    if !(lo.is_finite() && hi.is_finite()) || lo >= hi {
        return Err(usage(format!(
            "--bounds {s}: need finite LO < HI (swap them if inverted)"
        )));
    }
    Ok((lo, hi))
}

/// As [`parse_list`], for a list that must not be empty.
///
/// # Errors
/// As [`parse_list`]; a usage error naming `name` when `s` holds no number.
pub fn parse_nonempty_list<T: std::str::FromStr>(s: &str, name: &str) -> Result<Vec<T>> {
    let v = parse_list(s, name)?;
    if v.is_empty() {
        return Err(usage(format!(
            "{name}: give at least one number, got '{s}'"
        )));
    }
    Ok(v)
}

/// Per-axis values from an option given once (all axes) or `dim` times.
fn per_axis<T: Clone>(
    vals: &[T],
    dim: usize,
    name: &str,
    default: impl Fn(usize) -> T,
) -> Result<Vec<T>> {
    match vals.len() {
        0 => Ok((0..dim).map(default).collect()),
        1 => Ok(vec![vals[0].clone(); dim]),
        n if n == dim => Ok(vals.to_vec()),
        n => Err(usage(format!(
            "{name} given {n} times: give it once (all axes) or --dim = {dim} times (one per axis)"
        ))),
    }
}

/// The node counts `--grid` gives `dim` axes (`default_grid` where it is not given).
///
/// # Errors
/// A usage error for a count below 2 or a `--grid` given neither once nor `dim` times.
pub fn grid_sizes(dim: usize, grid: &[usize], default_grid: usize) -> Result<Vec<usize>> {
    let grid = per_axis(grid, dim, "--grid", |_| default_grid)?;
    if let Some(&n) = grid.iter().find(|&&n| n < 2) {
        // One node would be a constant model that reports convergence after one evaluation.
        return Err(usage(format!(
            "--grid {n}: an axis needs at least 2 nodes (a uniform axis has a node at each \
             end of its bounds)"
        )));
    }
    Ok(grid)
}

/// The domain of `dim` axes of `kind` that `--bounds` and `--grid` describe, with
/// `default_bounds` (one per axis) and `default_grid` nodes where they are not given.
///
/// # Errors
/// Usage errors for malformed or inconsistent bounds and grids.
pub fn build_domain(
    dim: usize,
    bounds: &[String],
    grid: &[usize],
    kind: AxisKindArg,
    default_bounds: &[(f64, f64)],
    default_grid: usize,
) -> Result<Domain> {
    let parsed: Vec<(f64, f64)> = bounds
        .iter()
        .map(|s| parse_bounds(s))
        .collect::<Result<_>>()?;
    let bounds = per_axis(&parsed, dim, "--bounds", |k| default_bounds[k])?;
    let grid = grid_sizes(dim, grid, default_grid)?;
    let axes = bounds
        .iter()
        .zip(&grid)
        .map(|(&(lo, hi), &n)| match kind {
            AxisKindArg::Uniform => Axis::uniform(lo, hi, n),
            AxisKindArg::Chebyshev => Axis::chebyshev(lo, hi, n),
            AxisKindArg::GaussLegendre => Axis::gauss_legendre(lo, hi, n),
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| lib_err_as(e, DOMAIN_FLAGS))?;
    Domain::new(axes).map_err(|e| lib_err_as(e, DOMAIN_FLAGS))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::common::UsageError;

    fn usage_msg(r: Result<impl std::fmt::Debug>) -> String {
        let e = r.unwrap_err();
        assert!(e.downcast_ref::<UsageError>().is_some(), "{e}");
        e.to_string()
    }

    #[test]
    fn bounds_and_grids_once_or_per_axis() {
        let b = [String::from("0:1")];
        let d = build_domain(3, &b, &[5], AxisKindArg::Uniform, &[(-1.0, 1.0); 3], 9).unwrap();
        assert_eq!(d.modes(), vec![5; 3]);
        assert_eq!(d.axis(2).bounds(), (0.0, 1.0));
        let b: Vec<String> = ["0:1", "-2:2"].iter().map(|s| s.to_string()).collect();
        let d = build_domain(2, &b, &[], AxisKindArg::Chebyshev, &[(0.0, 1.0); 2], 7).unwrap();
        assert_eq!(d.modes(), vec![7, 7]);
        assert_eq!(d.axis(1).bounds(), (-2.0, 2.0));
        let dflt = build_domain(2, &[], &[], AxisKindArg::Uniform, &[(3.0, 4.0); 2], 4).unwrap();
        assert_eq!(dflt.axis(0).bounds(), (3.0, 4.0));
    }

    #[test]
    fn bad_bounds_grids_and_lists_are_usage_errors() {
        let one = |s: &str| vec![s.to_string()];
        let u = AxisKindArg::Uniform;
        let def = [(0.0, 1.0); 2];
        assert!(usage_msg(build_domain(2, &one("1:-1"), &[], u, &def, 4)).contains("LO < HI"));
        assert!(usage_msg(build_domain(2, &one("1"), &[], u, &def, 4)).contains("LO:HI"));
        assert!(usage_msg(build_domain(2, &one("a:1"), &[], u, &def, 4)).contains("'a'"));
        assert!(usage_msg(build_domain(2, &[], &[3, 4, 5], u, &def, 4)).contains("--grid"));
        // issue 10: one node, too many, a Gauss-Legendre rule too costly, bounds that overflow.
        assert!(usage_msg(build_domain(2, &[], &[1], u, &def, 4)).contains("--grid 1"));
        assert!(usage_msg(build_domain(2, &[], &[0, 4], u, &def, 4)).contains("--grid 0"));
        let many = usage_msg(build_domain(2, &[], &[1 << 25], u, &def, 4));
        assert!(many.contains("`--grid`"), "{many}");
        let gl = AxisKindArg::GaussLegendre;
        let gl = usage_msg(build_domain(1, &[], &[100_000], gl, &def, 4));
        assert!(
            gl.contains("`--grid`") && gl.contains("Gauss-Legendre"),
            "{gl}"
        );
        let wide = usage_msg(build_domain(1, &one("1e308:1.7e308"), &[], u, &def, 4));
        assert!(
            wide.contains("`--bounds`") && wide.contains("overflow"),
            "{wide}"
        );
        assert!(usage_msg(parse_nonempty_list::<f64>(" , ", "--alphas")).contains("--alphas"));
        assert_eq!(
            parse_list::<f64>("1, 2,,3", "--x").unwrap(),
            [1.0, 2.0, 3.0]
        );
        assert!(usage_msg(parse_list::<f64>("1,b", "--x")).contains("--x: 'b'"));
    }
}
