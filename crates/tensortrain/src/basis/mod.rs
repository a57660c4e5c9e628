//! Basis-function axes: a TT of *weights* on univariate bases (thesis 2.10, eq. 2.19-2.20).
//!
//! A [`Basis`] is a family of `n` functions `phi_0..phi_{n-1}` on an interval `[lo, hi]`.
//! An axis of kind [`crate::Axis::Basis`] makes mode `k` of a TT index these functions
//! instead of grid nodes, so that the same [`crate::TtFunction`] stands for
//!
//! ```text
//! F(x) = sum_{i_0..i_{d-1}} W[i_0, ..., i_{d-1}] phi^0_{i_0}(x_0) ... phi^{d-1}_{i_{d-1}}(x_{d-1})
//!      = W_0(x_0) W_1(x_1) ... W_{d-1}(x_{d-1}),     W_k(x) = sum_i phi^k_i(x) W_k[:, i, :]
//! ```
//!
//! Evaluation contracts each core with the vector `phi^k(x_k)` (`O(n_k r^2)` per core and
//! point); nodal axes (uniform, Chebyshev, ...) keep their interpolation stencil and
//! discrete axes their one-hot vector (the *delta* basis), so one domain may mix all kinds.
//!
//! # Kinds (`t = 2 (x - lo) / (hi - lo) - 1` in `[-1, 1]`, `L = hi - lo`)
//!
//! | kind | `phi_i(x)` | `int phi_i` | Gram `int phi_i phi_j` |
//! | --- | --- | --- | --- |
//! | [`BasisKind::Legendre`] | `sqrt((2i + 1) / L) P_i(t)` (orthonormal) | `sqrt(L)` for `i = 0`, else 0 | identity |
//! | [`BasisKind::Chebyshev`] | `T_i(t)` | `L / (1 - i^2)` for even `i`, else 0 | Gauss-Legendre, `n` nodes (exact) |
//! | [`BasisKind::BSpline`] | clamped B-spline of degree `p` on `n - p` equal knot spans | `(t_{i+p+1} - t_i) / (p + 1)` | Gauss-Legendre, `p + 1` nodes per span (exact) |
//! | [`BasisKind::Fourier`] | `1/sqrt(L)`, then `sqrt(2/L) cos(2 pi m u)`, `sqrt(2/L) sin(2 pi m u)`, `u = (x - lo)/L`, `m = 1, 2, ...` | `sqrt(L)` for `i = 0`, else 0 | identity |
//!
//! The Gram ("mass") matrices are computed with a quadrature rule that is exact for every
//! product `phi_i phi_j` ([`Basis::product_rule`]): `n`-point Gauss-Legendre for polynomials
//! of degree `<= 2n - 2`, `p + 1` points per knot span for splines, and the `n + 1`-point
//! periodic rectangle rule for trigonometric polynomials of frequency `<= n`. With them the
//! normalizer of `F^2` is a closed-form contraction (eq. 2.21, [`squared_integral`]).
//!
//! # What works on a model with basis axes
//!
//! Evaluation, integration ([`crate::TtFunction::integral`] uses `int phi_i`, exact),
//! conditioning on any axes ([`crate::TtFunction::condition`] contracts the core with
//! `phi(x_k)`), `int F^2` ([`squared_integral`]), saving and loading. Sampling, the top-k
//! search and the other grid algorithms act on the model *projected onto nodes*
//! ([`crate::TtFunction::projected`]: each basis axis becomes a uniform axis of
//! [`projection_nodes`] nodes whose core holds `F` at those nodes, exact there). A fitted
//! density has an exact continuous sampler as well ([`crate::fit::Density::sample`]).

mod deriv;
mod eval;
mod gram;

pub use gram::{mass_matrix, roughness_matrix, squared_integral};

pub(crate) use eval::{basis_eval_points, basis_point_with};

use crate::error::{Error, Result};

/// Highest B-spline degree (local evaluation uses fixed-size scratch of `degree + 1`).
pub const MAX_BSPLINE_DEGREE: usize = 7;

/// Largest number of functions of one basis: an axis of that size already makes dense
/// `n x n` Gram matrices and `O(n)` evaluation per coordinate expensive.
pub const MAX_BASIS_LEN: usize = 4096;

/// The family of functions of a [`Basis`] (see the module docs for the formulas).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BasisKind {
    /// Legendre polynomials, orthonormal on `[lo, hi]`.
    Legendre,
    /// Chebyshev polynomials of the first kind `T_i`.
    Chebyshev,
    /// Clamped B-splines of the given degree on equal knot spans.
    BSpline {
        /// Polynomial degree `p` (1 linear, 3 cubic), at most [`MAX_BSPLINE_DEGREE`].
        degree: usize,
    },
    /// Cosines and sines of period `hi - lo`, orthonormal.
    Fourier,
}

impl BasisKind {
    /// The name on the command line and in `tt info`.
    pub fn name(&self) -> &'static str {
        match self {
            BasisKind::Legendre => "legendre",
            BasisKind::Chebyshev => "chebyshev",
            BasisKind::BSpline { .. } => "bspline",
            BasisKind::Fourier => "fourier",
        }
    }
}

/// `n` univariate functions on `[lo, hi]` (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Basis {
    kind: BasisKind,
    lo: f64,
    hi: f64,
    n: usize,
}

impl Basis {
    /// A validated basis of `n` functions.
    ///
    /// # Errors
    /// [`Error::InvalidParam`]: non-finite or inverted bounds (`bounds`); `n` of 0 or above
    /// [`MAX_BASIS_LEN`], a B-spline degree above [`MAX_BSPLINE_DEGREE`] or `n <= degree`
    /// (`basis`).
    pub fn new(kind: BasisKind, lo: f64, hi: f64, n: usize) -> Result<Self> {
        if !(lo.is_finite() && hi.is_finite() && (hi - lo).is_finite()) {
            return Err(Error::param(
                "bounds",
                format!("basis bounds must be finite, got [{lo}, {hi}]"),
            ));
        }
        if lo >= hi {
            return Err(Error::param(
                "bounds",
                format!("lower bound must be below upper bound, got [{lo}, {hi}]"),
            ));
        }
        if n == 0 || n > MAX_BASIS_LEN {
            return Err(Error::param(
                "basis",
                format!("a basis needs between 1 and {MAX_BASIS_LEN} functions, got {n}"),
            ));
        }
        if let BasisKind::BSpline { degree } = kind {
            if degree > MAX_BSPLINE_DEGREE {
                return Err(Error::param(
                    "basis",
                    format!("B-spline degree must be at most {MAX_BSPLINE_DEGREE}, got {degree}"),
                ));
            }
            if n <= degree {
                return Err(Error::param(
                    "basis",
                    format!(
                        "B-splines of degree {degree} need at least {} functions, got {n}",
                        degree + 1
                    ),
                ));
            }
        }
        Ok(Basis { kind, lo, hi, n })
    }

    /// The kind.
    pub fn kind(&self) -> BasisKind {
        self.kind
    }
    /// Lower bound.
    pub fn lo(&self) -> f64 {
        self.lo
    }
    /// Upper bound.
    pub fn hi(&self) -> f64 {
        self.hi
    }
    /// Number of functions `n`.
    pub fn len(&self) -> usize {
        self.n
    }
    /// Always `false` (a basis has at least one function).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Nominal coordinates of the `n` functions (cell midpoints `lo + (i + 1/2) L / n`):
    /// what index-based code that knows nothing of bases shows as "the point of index `i`".
    /// The TT entries are weights, not values at these points.
    pub fn nominal_nodes(&self) -> Vec<f64> {
        let h = (self.hi - self.lo) / self.n as f64;
        (0..self.n)
            .map(|i| self.lo + (i as f64 + 0.5) * h)
            .collect()
    }

    /// Number of knot spans of a B-spline basis (`n - degree`), 1 otherwise.
    fn spans(&self) -> usize {
        match self.kind {
            BasisKind::BSpline { degree } => self.n - degree,
            _ => 1,
        }
    }

    /// Knot `j` of the clamped knot vector `t_0..t_{n+p}` (B-splines).
    fn knot(&self, degree: usize, j: usize) -> f64 {
        let s = self.spans();
        let c = j.saturating_sub(degree).min(s);
        if c == s {
            self.hi
        } else {
            self.lo + (self.hi - self.lo) * c as f64 / s as f64
        }
    }

    /// `phi_0(x)..phi_{n-1}(x)` into `out` (`out.len() >= n`; entries past `n` untouched).
    /// Points outside `[lo, hi]` are extrapolated (polynomials and Fourier series continue;
    /// B-splines use their end span).
    ///
    /// # Panics
    /// If `out` is shorter than `n`.
    #[inline]
    pub fn eval_into(&self, x: f64, out: &mut [f64]) {
        let n = self.n;
        let out = &mut out[..n];
        let l = self.hi - self.lo;
        let t = 2.0 * (x - self.lo) / l - 1.0;
        match self.kind {
            BasisKind::Legendre => {
                let (mut p0, mut p1) = (1.0, t);
                for (i, o) in out.iter_mut().enumerate() {
                    let p = if i == 0 { p0 } else { p1 };
                    *o = p * ((2 * i + 1) as f64 / l).sqrt();
                    if i >= 1 {
                        let j = i as f64;
                        let p2 = ((2.0 * j + 1.0) * t * p1 - j * p0) / (j + 1.0);
                        p0 = p1;
                        p1 = p2;
                    }
                }
            }
            BasisKind::Chebyshev => {
                let (mut p0, mut p1) = (1.0, t);
                for (i, o) in out.iter_mut().enumerate() {
                    *o = if i == 0 { p0 } else { p1 };
                    if i >= 1 {
                        let p2 = 2.0 * t * p1 - p0;
                        p0 = p1;
                        p1 = p2;
                    }
                }
            }
            BasisKind::Fourier => {
                let u = (x - self.lo) / l;
                out[0] = 1.0 / l.sqrt();
                let c = (2.0 / l).sqrt();
                let th = 2.0 * std::f64::consts::PI * u;
                for (i, o) in out.iter_mut().enumerate().skip(1) {
                    let m = i.div_ceil(2) as f64;
                    *o = if i % 2 == 1 {
                        c * (m * th).cos()
                    } else {
                        c * (m * th).sin()
                    };
                }
            }
            BasisKind::BSpline { degree } => {
                out.fill(0.0);
                let mut local = [0.0; MAX_BSPLINE_DEGREE + 1];
                let first = self.bspline_local(degree, x, &mut local);
                out[first..first + degree + 1].copy_from_slice(&local[..degree + 1]);
            }
        }
    }

    /// `phi` at every point of `xs` into the column-major `xs.len() x n` block `out`
    /// (column `i` holds `phi_i`): the values [`Basis::eval_into`] gives point by point, bit
    /// for bit, with the polynomial recurrences run a column at a time (vectorized).
    ///
    /// # Panics
    /// If `out` is shorter than `xs.len() * n`.
    pub fn eval_columns(&self, xs: &[f64], out: &mut [f64]) {
        let (b, n) = (xs.len(), self.n);
        let out = &mut out[..b * n];
        let l = self.hi - self.lo;
        let legendre = match self.kind {
            BasisKind::Legendre => true,
            BasisKind::Chebyshev => false,
            _ => {
                let mut phi = vec![0.0; n];
                for (s, &x) in xs.iter().enumerate() {
                    self.eval_into(x, &mut phi);
                    for (i, v) in phi.iter().enumerate() {
                        out[s + b * i] = *v;
                    }
                }
                return;
            }
        };
        // Unscaled polynomials first (the recurrence), then the Legendre normalization.
        for i in 0..n {
            let (done, rest) = out.split_at_mut(i * b);
            let col = &mut rest[..b];
            match i {
                0 => col.fill(1.0),
                1 => {
                    for (o, &x) in col.iter_mut().zip(xs) {
                        *o = 2.0 * (x - self.lo) / l - 1.0;
                    }
                }
                _ => {
                    let (p0, p1) = (&done[(i - 2) * b..(i - 1) * b], &done[(i - 1) * b..]);
                    let j = (i - 1) as f64;
                    for (((o, &x), &a), &c) in col.iter_mut().zip(xs).zip(p0).zip(p1) {
                        let t = 2.0 * (x - self.lo) / l - 1.0;
                        *o = if legendre {
                            ((2.0 * j + 1.0) * t * c - j * a) / (j + 1.0)
                        } else {
                            2.0 * t * c - a
                        };
                    }
                }
            }
        }
        if legendre {
            for i in 0..n {
                let w = ((2 * i + 1) as f64 / l).sqrt();
                for o in &mut out[i * b..(i + 1) * b] {
                    *o *= w;
                }
            }
        }
    }

    /// `phi(x)` as a new vector (see [`Basis::eval_into`]).
    pub fn eval(&self, x: f64) -> Vec<f64> {
        let mut v = vec![0.0; self.n];
        self.eval_into(x, &mut v);
        v
    }

    /// The `p + 1` B-splines that may be nonzero at `x` into `local[..=p]`; returns the index
    /// of the first (Cox-de Boor recursion on the span holding `x`).
    fn bspline_local(&self, p: usize, x: f64, local: &mut [f64; MAX_BSPLINE_DEGREE + 1]) -> usize {
        self.bspline_local_to(p, p, x, local)
    }

    /// [`Basis::bspline_local`] stopped at degree `depth <= p` on the knot vector of degree
    /// `p`: `local[..=depth]` holds `N_{i - depth .. i, depth}(x)`, `i` the knot span of `x`
    /// (the returned first index of degree `p` is `i - p`).
    fn bspline_local_to(
        &self,
        p: usize,
        depth: usize,
        x: f64,
        local: &mut [f64; MAX_BSPLINE_DEGREE + 1],
    ) -> usize {
        let s = self.spans();
        let u = (x - self.lo) / (self.hi - self.lo) * s as f64;
        // `as` saturates negative and NaN values to 0.
        let span = (u.floor() as usize).min(s - 1);
        let i = span + p; // knot index with t_i <= x < t_{i+1}
        let mut left = [0.0; MAX_BSPLINE_DEGREE + 1];
        let mut right = [0.0; MAX_BSPLINE_DEGREE + 1];
        local[0] = 1.0;
        for j in 1..=depth {
            left[j] = x - self.knot(p, i + 1 - j);
            right[j] = self.knot(p, i + j) - x;
            let mut saved = 0.0;
            for r in 0..j {
                let den = right[r + 1] + left[j - r];
                let tmp = if den != 0.0 { local[r] / den } else { 0.0 };
                local[r] = saved + right[r + 1] * tmp;
                saved = left[j - r] * tmp;
            }
            local[j] = saved;
        }
        span
    }

    /// `phi_i(x)` alone, without scratch memory (`O(n)` for the polynomial recurrences,
    /// `O(p^2)` for splines): for allocation-free single-point evaluation.
    ///
    /// # Panics
    /// If `i >= n`.
    pub fn value(&self, i: usize, x: f64) -> f64 {
        assert!(i < self.n, "basis function {i} out of range 0..{}", self.n);
        let l = self.hi - self.lo;
        let t = 2.0 * (x - self.lo) / l - 1.0;
        let recur = |cheb: bool| {
            let (mut p0, mut p1) = (1.0, t);
            if i == 0 {
                return 1.0;
            }
            for j in 1..i {
                let jf = j as f64;
                let p2 = if cheb {
                    2.0 * t * p1 - p0
                } else {
                    ((2.0 * jf + 1.0) * t * p1 - jf * p0) / (jf + 1.0)
                };
                p0 = p1;
                p1 = p2;
            }
            p1
        };
        match self.kind {
            BasisKind::Legendre => recur(false) * ((2 * i + 1) as f64 / l).sqrt(),
            BasisKind::Chebyshev => recur(true),
            BasisKind::Fourier => {
                if i == 0 {
                    return 1.0 / l.sqrt();
                }
                let m = i.div_ceil(2) as f64;
                let th = 2.0 * std::f64::consts::PI * (x - self.lo) / l;
                let c = (2.0 / l).sqrt();
                if i % 2 == 1 {
                    c * (m * th).cos()
                } else {
                    c * (m * th).sin()
                }
            }
            BasisKind::BSpline { degree } => {
                let mut local = [0.0; MAX_BSPLINE_DEGREE + 1];
                let first = self.bspline_local(degree, x, &mut local);
                if i >= first && i <= first + degree {
                    local[i - first]
                } else {
                    0.0
                }
            }
        }
    }

    /// `int_lo^hi phi_i(x) dx` for every `i`, in closed form (module docs).
    pub fn integrals(&self) -> Vec<f64> {
        let l = self.hi - self.lo;
        match self.kind {
            BasisKind::Legendre | BasisKind::Fourier => {
                let mut v = vec![0.0; self.n];
                v[0] = l.sqrt();
                v
            }
            BasisKind::Chebyshev => (0..self.n)
                .map(|i| {
                    if i % 2 == 1 {
                        0.0
                    } else {
                        let j = i as f64;
                        l / (1.0 - j * j)
                    }
                })
                .collect(),
            BasisKind::BSpline { degree } => (0..self.n)
                .map(|i| {
                    (self.knot(degree, i + degree + 1) - self.knot(degree, i)) / (degree + 1) as f64
                })
                .collect(),
        }
    }

    /// A quadrature rule `(nodes, weights)` on `[lo, hi]` that integrates every product
    /// `phi_i phi_j` exactly (up to rounding; see the module docs for each kind).
    pub fn product_rule(&self) -> (Vec<f64>, Vec<f64>) {
        let l = self.hi - self.lo;
        match self.kind {
            BasisKind::Legendre | BasisKind::Chebyshev => {
                let (t, w) = crate::domain::gauss_legendre(self.n);
                (
                    t.iter().map(|t| self.lo + 0.5 * l * (t + 1.0)).collect(),
                    w.iter().map(|w| 0.5 * l * w).collect(),
                )
            }
            BasisKind::Fourier => {
                let m = self.n + 1;
                let h = l / m as f64;
                ((0..m).map(|j| self.lo + j as f64 * h).collect(), vec![h; m])
            }
            BasisKind::BSpline { degree } => {
                let (t, w) = crate::domain::gauss_legendre(degree + 1);
                let s = self.spans();
                let h = l / s as f64;
                let mut xs = Vec::with_capacity(s * t.len());
                let mut ws = Vec::with_capacity(s * t.len());
                for span in 0..s {
                    let a = self.lo + span as f64 * h;
                    for (tq, wq) in t.iter().zip(&w) {
                        xs.push(a + 0.5 * h * (tq + 1.0));
                        ws.push(0.5 * h * wq);
                    }
                }
                (xs, ws)
            }
        }
    }
}

/// Number of nodes per basis axis in [`crate::TtFunction::projected`]: enough to resolve
/// every function of the basis (8 per function, so a degree-`n` polynomial or the highest
/// Fourier mode is sampled well beyond its Nyquist rate) and at least 257.
pub fn projection_nodes(basis: &Basis) -> usize {
    (8 * basis.len() + 1).max(257)
}

#[cfg(test)]
mod tests;
