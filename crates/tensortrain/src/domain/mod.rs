//! Domains: products of axes that map grid indices to coordinates (thesis 2.3, 2.5.1).
//!
//! An [`Axis`] is one of
//! - [`Axis::Uniform`]: `n` equispaced nodes including both ends `lo` and `hi`;
//! - [`Axis::Chebyshev`]: `n` Chebyshev points of the first kind mapped to `[lo, hi]`,
//!   in increasing order;
//! - [`Axis::GaussLegendre`]: `n` Gauss-Legendre nodes on `[lo, hi]`, increasing, with
//!   quadrature weights (see [`gauss_legendre`]; at most [`MAX_GAUSS_LEGENDRE_NODES`]);
//! - [`Axis::Points`]: explicit strictly increasing nodes;
//! - [`Axis::Discrete`]: `k` unordered categories `0..k` (never interpolated; the *delta*
//!   basis of a data-driven model);
//! - [`Axis::Basis`]: `n` basis functions on `[lo, hi]` ([`crate::basis`]): the mode indexes
//!   the functions, the TT holds weights, and evaluation contracts the core with `phi(x)`.
//!
//! Index 0 maps to the smallest coordinate on every continuous axis. A [`Domain`] is the
//! product of its axes, in order. Continuous evaluation interpolates TT cores along each
//! continuous axis ([`Interp`]), and discrete axes are taken exactly.

pub(crate) mod interp;
mod quadrature;
mod refine;

pub use interp::{axis_stencil, Interp, InterpWeights};
pub use quadrature::gauss_legendre;

pub use crate::basis::{Basis, BasisKind};
use crate::error::{Error, Result};
use crate::memory;

/// Largest number of nodes on one axis (guards absurd sizes from user input).
pub const MAX_AXIS_NODES: usize = 1 << 24;

/// Largest number of nodes on a Gauss-Legendre axis: its rule costs `O(n^2)` to compute
/// ([`gauss_legendre`]; about half a second at this size, a minute at 10^5 nodes, and its
/// accuracy is documented up to several thousand nodes).
pub const MAX_GAUSS_LEGENDRE_NODES: usize = 1 << 13;

/// One axis of a [`Domain`].
#[derive(Clone, Debug, PartialEq)]
pub enum Axis {
    /// `n >= 2` equispaced nodes from `lo` to `hi` inclusive (`n = 1` gives the midpoint).
    Uniform {
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
        /// Number of nodes.
        n: usize,
    },
    /// Chebyshev points of the first kind on `[lo, hi]`, increasing.
    Chebyshev {
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
        /// Number of nodes.
        n: usize,
    },
    /// Gauss-Legendre nodes on `[lo, hi]`, increasing (at most [`MAX_GAUSS_LEGENDRE_NODES`]).
    GaussLegendre {
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
        /// Number of nodes.
        n: usize,
    },
    /// Explicit strictly increasing finite nodes.
    Points(Vec<f64>),
    /// `k` categories, `0..k`.
    Discrete(usize),
    /// `n` basis functions on `[lo, hi]` (see [`crate::basis`]); the TT entries along this
    /// axis are weights, not values at nodes.
    Basis(Basis),
}

impl Axis {
    /// Uniform axis, validated.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for non-finite, empty or inverted bounds, or a bad node count.
    pub fn uniform(lo: f64, hi: f64, n: usize) -> Result<Self> {
        let a = Axis::Uniform { lo, hi, n };
        a.validate()?;
        Ok(a)
    }
    /// Chebyshev axis, validated.
    ///
    /// # Errors
    /// As [`Axis::uniform`].
    pub fn chebyshev(lo: f64, hi: f64, n: usize) -> Result<Self> {
        let a = Axis::Chebyshev { lo, hi, n };
        a.validate()?;
        Ok(a)
    }
    /// Gauss-Legendre axis, validated.
    ///
    /// # Errors
    /// As [`Axis::uniform`].
    pub fn gauss_legendre(lo: f64, hi: f64, n: usize) -> Result<Self> {
        let a = Axis::GaussLegendre { lo, hi, n };
        a.validate()?;
        Ok(a)
    }
    /// Explicit nodes, validated (finite, strictly increasing, nonempty).
    ///
    /// # Errors
    /// [`Error::InvalidParam`] naming the first bad node.
    pub fn points(nodes: Vec<f64>) -> Result<Self> {
        let a = Axis::Points(nodes);
        a.validate()?;
        Ok(a)
    }
    /// Discrete axis with `k >= 1` categories.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] if `k == 0` or absurdly large.
    pub fn discrete(k: usize) -> Result<Self> {
        let a = Axis::Discrete(k);
        a.validate()?;
        Ok(a)
    }

    /// Basis axis of `n` functions, validated ([`Basis::new`]).
    ///
    /// # Errors
    /// As [`Basis::new`].
    pub fn basis(kind: BasisKind, lo: f64, hi: f64, n: usize) -> Result<Self> {
        Ok(Axis::Basis(Basis::new(kind, lo, hi, n)?))
    }

    /// `true` for [`Axis::Basis`].
    pub fn is_basis(&self) -> bool {
        matches!(self, Axis::Basis(_))
    }

    /// Check the axis.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] naming what is wrong.
    pub fn validate(&self) -> Result<()> {
        let check_n = |n: usize| {
            if n == 0 || n > MAX_AXIS_NODES {
                Err(Error::param(
                    "grid",
                    format!("an axis needs between 1 and {MAX_AXIS_NODES} nodes, got {n}"),
                ))
            } else {
                Ok(())
            }
        };
        match self {
            Axis::Uniform { lo, hi, n }
            | Axis::Chebyshev { lo, hi, n }
            | Axis::GaussLegendre { lo, hi, n } => {
                check_n(*n)?;
                if matches!(self, Axis::GaussLegendre { .. }) && *n > MAX_GAUSS_LEGENDRE_NODES {
                    return Err(Error::param(
                        "grid",
                        format!(
                            "a Gauss-Legendre axis takes at most {MAX_GAUSS_LEGENDRE_NODES} \
                             nodes (its rule costs O(n^2) to compute), got {n}; use a uniform \
                             or Chebyshev axis for finer grids"
                        ),
                    ));
                }
                if !lo.is_finite() || !hi.is_finite() {
                    return Err(Error::param(
                        "bounds",
                        format!("bounds must be finite, got [{lo}, {hi}]"),
                    ));
                }
                if lo >= hi {
                    return Err(Error::param(
                        "bounds",
                        format!("lower bound must be below upper bound, got [{lo}, {hi}]"),
                    ));
                }
                // The nodes are computed from `lo + hi` and `(hi - lo) i`: both must be finite.
                if !((hi - lo) * (*n as f64)).is_finite() || !(lo + hi).is_finite() {
                    return Err(Error::param(
                        "bounds",
                        format!(
                            "[{lo}, {hi}] is too wide for {n} nodes: the node coordinates \
                             overflow f64"
                        ),
                    ));
                }
                Ok(())
            }
            Axis::Points(p) => {
                check_n(p.len())?;
                if let Some(i) = p.iter().position(|v| !v.is_finite()) {
                    return Err(Error::param("points", format!("node {i} is {}", p[i])));
                }
                if let Some(i) = p.windows(2).position(|w| w[0] >= w[1]) {
                    return Err(Error::param(
                        "points",
                        format!(
                            "nodes must be strictly increasing, but node {} = {} >= node {} = {}",
                            i,
                            p[i],
                            i + 1,
                            p[i + 1]
                        ),
                    ));
                }
                Ok(())
            }
            Axis::Discrete(k) => check_n(*k),
            Axis::Basis(b) => Basis::new(b.kind(), b.lo(), b.hi(), b.len()).map(|_| ()),
        }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        match self {
            Axis::Uniform { n, .. } | Axis::Chebyshev { n, .. } | Axis::GaussLegendre { n, .. } => {
                *n
            }
            Axis::Points(p) => p.len(),
            Axis::Discrete(k) => *k,
            Axis::Basis(b) => b.len(),
        }
    }

    /// `true` if the axis has no nodes (never true for a validated axis).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `true` for [`Axis::Discrete`].
    pub fn is_discrete(&self) -> bool {
        matches!(self, Axis::Discrete(_))
    }

    /// `(lo, hi)`: the interval the axis covers (for discrete axes `(0, k - 1)`).
    pub fn bounds(&self) -> (f64, f64) {
        match self {
            Axis::Uniform { lo, hi, .. }
            | Axis::Chebyshev { lo, hi, .. }
            | Axis::GaussLegendre { lo, hi, .. } => (*lo, *hi),
            Axis::Points(p) => (p[0], p[p.len() - 1]),
            Axis::Discrete(k) => (0.0, (*k as f64) - 1.0),
            Axis::Basis(b) => (b.lo(), b.hi()),
        }
    }

    /// Coordinate of node `i`.
    ///
    /// # Panics
    /// If `i >= len()`.
    pub fn node(&self, i: usize) -> f64 {
        let n = self.len();
        assert!(i < n, "node {i} out of range for an axis of {n} nodes");
        match self {
            Axis::Uniform { lo, hi, n } => {
                if *n == 1 {
                    0.5 * (lo + hi)
                } else if i == n - 1 {
                    *hi
                } else {
                    lo + (hi - lo) * (i as f64) / ((n - 1) as f64)
                }
            }
            Axis::Chebyshev { lo, hi, n } => {
                // Increasing order: t_i = -cos((2i + 1) pi / (2n)).
                let t = -(((2 * i + 1) as f64) * std::f64::consts::PI / (2 * n) as f64).cos();
                0.5 * (lo + hi) + 0.5 * (hi - lo) * t
            }
            Axis::GaussLegendre { lo, hi, n } => {
                let rule = quadrature::gauss_legendre_rule(*n);
                0.5 * (lo + hi) + 0.5 * (hi - lo) * rule.0[i]
            }
            Axis::Points(p) => p[i],
            Axis::Discrete(_) => i as f64,
            Axis::Basis(b) => b.nominal_nodes()[i],
        }
    }

    /// All node coordinates, increasing (discrete: `0, 1, ..., k - 1`; basis: the nominal
    /// coordinates of [`Basis::nominal_nodes`], which carry no values).
    pub fn nodes(&self) -> Vec<f64> {
        match self {
            Axis::Basis(b) => b.nominal_nodes(),
            Axis::GaussLegendre { lo, hi, n } => {
                let rule = quadrature::gauss_legendre_rule(*n);
                rule.0
                    .iter()
                    .map(|t| 0.5 * (lo + hi) + 0.5 * (hi - lo) * t)
                    .collect()
            }
            _ => (0..self.len()).map(|i| self.node(i)).collect(),
        }
    }

    /// Quadrature weights for integrating over the axis: Gauss-Legendre weights, trapezoid
    /// weights for other continuous axes, ones for discrete axes (a sum), and the exact
    /// integrals `int phi_i` on basis axes ([`Basis::integrals`]).
    pub fn weights(&self) -> Vec<f64> {
        match self {
            Axis::Basis(b) => b.integrals(),
            Axis::GaussLegendre { lo, hi, n } => {
                let rule = quadrature::gauss_legendre_rule(*n);
                rule.1.iter().map(|w| 0.5 * (hi - lo) * w).collect()
            }
            Axis::Discrete(k) => vec![1.0; *k],
            _ => {
                let x = self.nodes();
                let n = x.len();
                if n == 1 {
                    let (lo, hi) = self.bounds();
                    return vec![(hi - lo).max(0.0)];
                }
                let mut w = vec![0.0; n];
                for i in 0..n - 1 {
                    let h = 0.5 * (x[i + 1] - x[i]);
                    w[i] += h;
                    w[i + 1] += h;
                }
                w
            }
        }
    }

    /// The same kind of axis with `n` nodes (discrete and explicit axes cannot be refined; a
    /// basis axis gets `n` functions, which does not carry the weights over).
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for discrete or explicit axes, or a bad `n`.
    pub fn with_len(&self, n: usize) -> Result<Self> {
        let a = match self {
            Axis::Uniform { lo, hi, .. } => Axis::Uniform {
                lo: *lo,
                hi: *hi,
                n,
            },
            Axis::Chebyshev { lo, hi, .. } => Axis::Chebyshev {
                lo: *lo,
                hi: *hi,
                n,
            },
            Axis::GaussLegendre { lo, hi, .. } => Axis::GaussLegendre {
                lo: *lo,
                hi: *hi,
                n,
            },
            Axis::Basis(b) => Axis::Basis(Basis::new(b.kind(), b.lo(), b.hi(), n)?),
            Axis::Points(_) | Axis::Discrete(_) => {
                return Err(Error::param(
                    "grid",
                    "explicit-point and discrete axes cannot be resized",
                ))
            }
        };
        a.validate()?;
        Ok(a)
    }
}

/// A product of axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Domain {
    axes: Vec<Axis>,
    /// Cached node coordinates per axis (index -> coordinate is then a table look-up).
    nodes: Vec<Vec<f64>>,
}

impl Domain {
    /// A domain from validated axes.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] if there are no axes or an axis is invalid; [`Error::TooLarge`]
    /// (`grid`) if the node coordinates it keeps (8 bytes per node) exceed
    /// [`memory::limit`].
    pub fn new(axes: Vec<Axis>) -> Result<Self> {
        if axes.is_empty() {
            return Err(Error::param("dim", "a domain needs at least one axis"));
        }
        for a in &axes {
            a.validate()?;
        }
        let total = axes.iter().fold(0usize, |t, a| t.saturating_add(a.len()));
        memory::check("grid", memory::bytes(&[total, std::mem::size_of::<f64>()]))?;
        let nodes = axes.iter().map(Axis::nodes).collect();
        Ok(Domain { axes, nodes })
    }

    /// `d` uniform axes on the same interval with the same node count.
    ///
    /// # Errors
    /// As [`Axis::uniform`].
    pub fn uniform(d: usize, lo: f64, hi: f64, n: usize) -> Result<Self> {
        Self::new(vec![Axis::uniform(lo, hi, n)?; d])
    }

    /// Number of axes.
    pub fn ndim(&self) -> usize {
        self.axes.len()
    }
    /// The axes.
    pub fn axes(&self) -> &[Axis] {
        &self.axes
    }
    /// Axis `k`.
    pub fn axis(&self, k: usize) -> &Axis {
        &self.axes[k]
    }
    /// Node counts, one per axis (the TT modes).
    pub fn modes(&self) -> Vec<usize> {
        self.axes.iter().map(Axis::len).collect()
    }
    /// Node coordinates of axis `k`.
    pub fn nodes(&self, k: usize) -> &[f64] {
        &self.nodes[k]
    }
    /// Whether some axis is a [`Axis::Basis`].
    pub fn has_basis(&self) -> bool {
        self.axes.iter().any(Axis::is_basis)
    }

    /// Write the point of multi-index `idx` into `x`.
    ///
    /// # Panics
    /// On length mismatch or out-of-range index.
    #[inline]
    pub fn point_into(&self, idx: &[usize], x: &mut [f64]) {
        for ((xk, &i), nodes) in x.iter_mut().zip(idx).zip(&self.nodes) {
            *xk = nodes[i];
        }
    }

    /// The point of multi-index `idx`.
    pub fn point(&self, idx: &[usize]) -> Vec<f64> {
        let mut x = vec![0.0; self.ndim()];
        self.point_into(idx, &mut x);
        x
    }

    /// Check that `x` lies in the domain (within `[lo, hi]` on continuous axes; an integer
    /// category on discrete axes).
    ///
    /// # Errors
    /// [`Error::Shape`] for a point of the wrong length; [`Error::OutOfDomain`] naming the
    /// axis and the value.
    pub fn check_point(&self, x: &[f64]) -> Result<()> {
        if x.len() != self.ndim() {
            return Err(Error::shape(format!(
                "point of length {} given to a domain with {} axes",
                x.len(),
                self.ndim()
            )));
        }
        for (k, (&v, a)) in x.iter().zip(&self.axes).enumerate() {
            check_coord(a, k, v)?;
        }
        Ok(())
    }
}

/// Check one coordinate against its axis: within `[lo, hi]` on continuous axes, an integer
/// category on discrete axes.
pub(crate) fn check_coord(axis: &Axis, k: usize, v: f64) -> Result<()> {
    let (lo, hi) = axis.bounds();
    let ok = match axis {
        Axis::Discrete(_) => v >= 0.0 && v <= hi && v.fract() == 0.0,
        _ => v.is_finite() && v >= lo && v <= hi,
    };
    if ok {
        Ok(())
    } else if v.is_nan() {
        Err(Error::OutOfDomain(format!(
            "the coordinate on axis {k} is NaN (not a number)"
        )))
    } else {
        Err(Error::OutOfDomain(format!(
            "coordinate {} on axis {k} is outside [{lo}, {hi}]{}",
            fmt_value(v),
            if axis.is_discrete() {
                " or not an integer category"
            } else {
                ""
            }
        )))
    }
}

/// A value for a message: as Rust writes it (shortest round-trip digits), but in
/// scientific notation from `1e16` on, so that `1e300` is not 301 digits.
pub fn fmt_value(v: f64) -> String {
    if v.is_finite() && v.abs() >= 1e16 {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

#[cfg(test)]
mod tests;
