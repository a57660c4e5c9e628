//! The cosine basis with Neumann boundary conditions on a box (thesis 3.3).
//!
//! On axis `i` with bounds `[lo_i, hi_i]` (length `L_i = hi_i - lo_i`) the `K` functions are
//!
//! ```text
//! phi_k(x) = cos(k pi (x - lo_i) / L_i) / h_k,   k = 0..K-1,
//! ```
//!
//! whose derivatives vanish at both ends (Neumann). With `normalized = true` (the default)
//! `h_0 = sqrt(L_i)` and `h_k = sqrt(L_i / 2)` for `k >= 1`, so the functions are orthonormal
//! in `L^2([lo_i, hi_i])` and the `d`-dimensional products `Phi_k(x) = prod_i phi_{k_i}(x_i)`
//! are orthonormal on the box; with `normalized = false`, `h_k = 1` (the thesis's plain
//! cosines, for which `Phi_0 = 1` and the coefficient of a probability density at `k = 0` is
//! 1).

use crate::{Error, Result};
use std::f64::consts::PI;

/// Largest number of dimensions supported by the ergodic controller.
pub const MAX_NDIM: usize = 15;
/// Smallest number of basis functions per axis.
pub const MIN_BASIS: usize = 2;
/// Largest number of basis functions per axis.
pub const MAX_BASIS: usize = 64;

/// A tensor-product cosine basis on a box: `K` functions per axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Basis {
    lo: Vec<f64>,
    hi: Vec<f64>,
    size: usize,
    normalized: bool,
}

impl Basis {
    /// `size` orthonormal cosine functions per axis on the box `[lo_i, hi_i]`.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] if the dimension is outside `1..=`[`MAX_NDIM`], `size` is
    /// outside [`MIN_BASIS`]`..=`[`MAX_BASIS`], or a bound is not finite or `lo_i >= hi_i`;
    /// [`Error::Shape`] if `lo` and `hi` differ in length.
    pub fn new(lo: Vec<f64>, hi: Vec<f64>, size: usize) -> Result<Self> {
        Self::with_normalization(lo, hi, size, true)
    }

    /// `size` functions per axis on `[lo, hi]^d`.
    ///
    /// # Errors
    /// As [`Basis::new`].
    pub fn cube(d: usize, lo: f64, hi: f64, size: usize) -> Result<Self> {
        Self::new(vec![lo; d], vec![hi; d], size)
    }

    /// As [`Basis::new`], choosing orthonormal (`true`) or plain cosines (`false`).
    ///
    /// # Errors
    /// As [`Basis::new`].
    pub fn with_normalization(
        lo: Vec<f64>,
        hi: Vec<f64>,
        size: usize,
        normalized: bool,
    ) -> Result<Self> {
        if lo.len() != hi.len() {
            return Err(Error::shape(format!(
                "basis bounds: {} lower and {} upper bounds",
                lo.len(),
                hi.len()
            )));
        }
        check_ndim(lo.len())?;
        if !(MIN_BASIS..=MAX_BASIS).contains(&size) {
            return Err(Error::param(
                "basis",
                format!("must be in {MIN_BASIS}..={MAX_BASIS} functions per axis, got {size}"),
            ));
        }
        for (i, (&a, &b)) in lo.iter().zip(&hi).enumerate() {
            if !(a.is_finite() && b.is_finite() && a < b) {
                return Err(Error::param(
                    "bounds",
                    format!("axis {i}: need finite lo < hi, got [{a}, {b}]"),
                ));
            }
        }
        Ok(Basis {
            lo,
            hi,
            size,
            normalized,
        })
    }

    /// Number of dimensions `d`.
    pub fn ndim(&self) -> usize {
        self.lo.len()
    }
    /// Number of functions per axis `K`.
    pub fn size(&self) -> usize {
        self.size
    }
    /// Lower bounds of the box.
    pub fn lo(&self) -> &[f64] {
        &self.lo
    }
    /// Upper bounds of the box.
    pub fn hi(&self) -> &[f64] {
        &self.hi
    }
    /// Whether the functions are orthonormal (see the module docs).
    pub fn is_normalized(&self) -> bool {
        self.normalized
    }
    /// Volume of the box.
    pub fn volume(&self) -> f64 {
        self.lo.iter().zip(&self.hi).map(|(a, b)| b - a).product()
    }

    /// The normalization `1 / h_k` of function `k` on axis `axis`.
    pub fn scale(&self, axis: usize, k: usize) -> f64 {
        if !self.normalized {
            return 1.0;
        }
        let l = self.hi[axis] - self.lo[axis];
        if k == 0 {
            1.0 / l.sqrt()
        } else {
            (2.0 / l).sqrt()
        }
    }

    /// Frequency `k pi / L` of function `k` on axis `axis`.
    pub fn frequency(&self, axis: usize, k: usize) -> f64 {
        k as f64 * PI / (self.hi[axis] - self.lo[axis])
    }

    /// `out[k] = phi_k(x)` on axis `axis` (cosines by the Chebyshev recurrence
    /// `cos((k+1) t) = 2 cos t cos(k t) - cos((k-1) t)`: one `cos` per call).
    ///
    /// # Panics
    /// If `out.len() != size()` or `axis >= ndim()`.
    pub fn eval_into(&self, axis: usize, x: f64, out: &mut [f64]) {
        assert_eq!(out.len(), self.size, "basis output length");
        let t = PI * (x - self.lo[axis]) / (self.hi[axis] - self.lo[axis]);
        let c = t.cos();
        let (mut prev, mut cur) = (c, 1.0);
        for (k, o) in out.iter_mut().enumerate() {
            *o = cur * self.scale(axis, k);
            let next = 2.0 * c * cur - prev;
            prev = cur;
            cur = next;
        }
    }

    /// `val[k] = phi_k(x)` and `der[k] = phi_k'(x)` on axis `axis`, with
    /// `phi_k'(x) = -(k pi / L) sin(k t) / h_k` (sines by the same recurrence).
    ///
    /// # Panics
    /// If a slice length differs from `size()` or `axis >= ndim()`.
    pub fn eval_with_derivative(&self, axis: usize, x: f64, val: &mut [f64], der: &mut [f64]) {
        assert_eq!(val.len(), self.size, "basis output length");
        assert_eq!(der.len(), self.size, "basis derivative length");
        let t = PI * (x - self.lo[axis]) / (self.hi[axis] - self.lo[axis]);
        let (s, c) = t.sin_cos();
        // cos(k t) and sin(k t) by rotation (stable for the small K used here).
        let (mut ck, mut sk) = (1.0, 0.0);
        for k in 0..self.size {
            let h = self.scale(axis, k);
            val[k] = ck * h;
            der[k] = -self.frequency(axis, k) * sk * h;
            let (cn, sn) = (ck * c - sk * s, sk * c + ck * s);
            ck = cn;
            sk = sn;
        }
    }

    /// [`Basis::eval_with_derivative`] on every axis at the point `x` (its first `ndim()`
    /// coordinates): axis `i` fills `val[i K..(i + 1) K]` and `der[i K..(i + 1) K]`.
    ///
    /// # Panics
    /// If `val` or `der` is not `ndim() * size()` long or `x` is shorter than `ndim()`.
    pub fn eval_point_with_derivative(&self, x: &[f64], val: &mut [f64], der: &mut [f64]) {
        let (d, n) = (self.ndim(), self.size);
        assert_eq!(val.len(), d * n, "basis output length");
        assert_eq!(der.len(), d * n, "basis derivative length");
        for (i, (v, g)) in val
            .chunks_exact_mut(n)
            .zip(der.chunks_exact_mut(n))
            .enumerate()
        {
            self.eval_with_derivative(i, x[i], v, g);
        }
    }

    /// Check a state: length `ndim()`, finite and inside the box.
    ///
    /// # Errors
    /// [`Error::Shape`] for a wrong length, [`Error::InvalidParam`] (`state`) for a non-finite
    /// coordinate or one outside `[lo_i, hi_i]`.
    pub fn check_point(&self, x: &[f64]) -> Result<()> {
        if x.len() != self.ndim() {
            return Err(Error::shape(format!(
                "state has {} coordinates, the domain has {} dimensions",
                x.len(),
                self.ndim()
            )));
        }
        for (i, &v) in x.iter().enumerate() {
            if !v.is_finite() {
                return Err(Error::param("state", format!("coordinate {i} is {v}")));
            }
            if v < self.lo[i] || v > self.hi[i] {
                return Err(Error::param(
                    "state",
                    format!(
                        "coordinate {i} = {v} is outside the domain [{}, {}]",
                        self.lo[i], self.hi[i]
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Check the number of dimensions against `1..=`[`MAX_NDIM`].
///
/// # Errors
/// [`Error::InvalidParam`] (`dim`) otherwise.
pub fn check_ndim(d: usize) -> Result<()> {
    if (1..=MAX_NDIM).contains(&d) {
        Ok(())
    } else {
        Err(Error::param(
            "dim",
            format!("ergodic control supports 1..={MAX_NDIM} dimensions, got {d}"),
        ))
    }
}
