//! Orthogonalization of TT cores by QR sweeps (thesis 2.7; Oseledets 2011, section 3).
//!
//! Core `k` is *left-orthogonal* when its left unfolding `(r_{k-1} n_k) x r_k` has orthonormal
//! columns, and *right-orthogonal* when its right unfolding `r_{k-1} x (n_k r_k)` has
//! orthonormal rows. A left sweep factors `left(G_k) = Q R`, keeps `Q` as the new core and
//! pushes `R` into the next core (`G_{k+1} <- R G_{k+1}`); a right sweep does the mirror image
//! with `right(G_k) = L Q` (computed as the QR of the transpose). The represented tensor does
//! not change (up to rounding), and a rank shrinks to `min(r_{k-1} n_k, r_k)` when the thin
//! factor is narrower than the core.
//!
//! ## Scale tracking
//! Before each QR the working core is multiplied by an exact power of two that brings its
//! largest entry into `[1, 2)`; the exponents are summed and put back into the one
//! non-orthogonal core at the end. The partial products carried by a sweep can therefore
//! exceed the range of `f64` (cores of size `1e200` and `1e-200` side by side) without
//! overflowing, as long as the final tensor is representable.

use super::TensorTrain;
use crate::error::{Error, Result};
use crate::linalg::clear_avx_upper;
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};

/// `2^e` for `e` in the normal range `-1022..=1023`, built from its bit pattern (exact).
#[inline]
fn pow2(e: i64) -> f64 {
    debug_assert!((-1022..=1023).contains(&e));
    f64::from_bits(((e + 1023) as u64) << 52)
}

/// The exponent `e` with `2^e <= x < 2^(e+1)` for finite `x > 0` (clamped to normal range).
#[inline]
pub(crate) fn exponent_of(x: f64) -> i64 {
    (x.log2().floor() as i64).clamp(-1022, 1023)
}

/// Largest absolute entry.
#[inline]
pub(crate) fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Multiply `v` by `2^e` in exact power-of-two steps. The steps move every magnitude
/// monotonically towards its final value, so no intermediate overflows unless the result does.
pub(crate) fn scale_pow2(v: &mut [f64], mut e: i64) {
    while e != 0 {
        let step = e.clamp(-1000, 1000);
        let f = pow2(step);
        v.iter_mut().for_each(|x| *x *= f);
        e -= step;
    }
}

/// `m 2^e`, saturating to infinity or zero outside the range of `f64`.
pub(crate) fn with_exp(m: f64, e: i64) -> f64 {
    let mut v = [m];
    scale_pow2(&mut v, e);
    v[0]
}

/// Bring the largest entry of `v` into `[1, 2)` by a power of two; returns the exponent `e`
/// removed (`v_old = v_new 2^e`). Zero or non-finite data is left alone (returns 0).
pub(crate) fn normalize_pow2(v: &mut [f64]) -> i64 {
    let m = max_abs(v);
    if m == 0.0 || !m.is_finite() {
        return 0;
    }
    let e = exponent_of(m);
    scale_pow2(v, -e);
    e
}

/// Cores under a sweep: one owned column-major buffer per core, so ranks can change freely.
pub(crate) struct Sweep {
    pub(crate) modes: Vec<usize>,
    pub(crate) ranks: Vec<usize>,
    pub(crate) cores: Vec<Vec<f64>>,
    /// The tensor is `2^exp` times what the cores hold.
    pub(crate) exp: i64,
}

impl Sweep {
    pub(crate) fn from_tt(tt: &TensorTrain) -> Self {
        let cores = (0..tt.ndim()).map(|k| tt.core(k).data.to_vec()).collect();
        Sweep {
            modes: tt.modes.clone(),
            ranks: tt.ranks.clone(),
            cores,
            exp: 0,
        }
    }

    /// Assemble the TT, putting the tracked scale back into core `k`.
    pub(crate) fn into_tt(mut self, k: usize) -> TensorTrain {
        scale_pow2(&mut self.cores[k], self.exp);
        let mut offsets = Vec::with_capacity(self.modes.len() + 1);
        let total: usize = self.cores.iter().map(Vec::len).sum();
        let mut data = Vec::with_capacity(total);
        for c in &self.cores {
            offsets.push(data.len());
            data.extend_from_slice(c);
        }
        offsets.push(data.len());
        let tt = TensorTrain {
            modes: self.modes,
            ranks: self.ranks,
            offsets,
            data,
        };
        debug_assert!(tt.check_shape().is_ok());
        tt
    }

    fn shape(&self, k: usize) -> (usize, usize, usize) {
        (self.ranks[k], self.modes[k], self.ranks[k + 1])
    }

    /// Scale core `k` by a power of two so its largest entry is in `[1, 2)`.
    pub(crate) fn normalize_core(&mut self, k: usize) {
        self.exp += normalize_pow2(&mut self.cores[k]);
    }

    /// Make core `k < d - 1` left-orthogonal, pushing the `R` factor into core `k + 1`.
    pub(crate) fn step_left(&mut self, k: usize) {
        self.normalize_core(k);
        let (r0, n, r1) = self.shape(k);
        let a = MatRef::from_column_major_slice(&self.cores[k], r0 * n, r1);
        let qr = a.qr();
        let q = qr.compute_thin_Q();
        let r = qr.thin_R();
        let kk = q.ncols();
        let mut core = vec![0.0; r0 * n * kk];
        MatMut::from_column_major_slice_mut(&mut core, r0 * n, kk).copy_from(&q);
        let (n2, r2) = (self.modes[k + 1], self.ranks[k + 2]);
        let b = MatRef::from_column_major_slice(&self.cores[k + 1], r1, n2 * r2);
        let mut next = vec![0.0; kk * n2 * r2];
        matmul(
            MatMut::from_column_major_slice_mut(&mut next, kk, n2 * r2),
            Accum::Replace,
            r,
            b,
            1.0,
            Par::Seq,
        );
        clear_avx_upper();
        self.cores[k] = core;
        self.cores[k + 1] = next;
        self.ranks[k + 1] = kk;
    }

    /// Make core `k >= 1` right-orthogonal, pushing the `L` factor into core `k - 1`.
    pub(crate) fn step_right(&mut self, k: usize) {
        self.normalize_core(k);
        let (r0, n, r1) = self.shape(k);
        let b = MatRef::from_column_major_slice(&self.cores[k], r0, n * r1);
        // right(G) = L Q with L = R^T, Q^T from the thin QR of right(G)^T.
        let qr = b.transpose().qr();
        let q = qr.compute_thin_Q();
        let r = qr.thin_R();
        let kk = q.ncols();
        let mut core = vec![0.0; kk * n * r1];
        MatMut::from_column_major_slice_mut(&mut core, kk, n * r1).copy_from(q.transpose());
        let (p0, p1) = (self.ranks[k - 1], self.modes[k - 1]);
        let a = MatRef::from_column_major_slice(&self.cores[k - 1], p0 * p1, r0);
        let mut prev = vec![0.0; p0 * p1 * kk];
        matmul(
            MatMut::from_column_major_slice_mut(&mut prev, p0 * p1, kk),
            Accum::Replace,
            a,
            r.transpose(),
            1.0,
            Par::Seq,
        );
        clear_avx_upper();
        self.cores[k] = core;
        self.cores[k - 1] = prev;
        self.ranks[k] = kk;
    }
}

impl TensorTrain {
    /// Left-orthogonalize: cores `0..d-1` become left-orthogonal (their left unfoldings have
    /// orthonormal columns) and the last core carries the norm. The tensor is unchanged up to
    /// rounding; ranks may shrink to `min(r_{k-1} n_k, r_k)` (thin QR).
    pub fn orthogonalize_left(&mut self) {
        let d = self.ndim();
        self.orthogonalize_to(d - 1);
    }

    /// Right-orthogonalize: cores `1..d` become right-orthogonal (their right unfoldings have
    /// orthonormal rows) and core 0 carries the norm.
    pub fn orthogonalize_right(&mut self) {
        self.orthogonalize_to(0);
    }

    /// Orthogonalize around core `k`: cores before `k` left-orthogonal, cores after `k`
    /// right-orthogonal; core `k` then holds all of the norm (`||T|| = ||G_k||_F`).
    ///
    /// # Panics
    /// If `k >= ndim()`; see [`TensorTrain::try_orthogonalize_to`].
    pub fn orthogonalize_to(&mut self, k: usize) {
        let d = self.ndim();
        assert!(k < d, "orthogonality centre {k} out of range for d = {d}");
        let mut sw = Sweep::from_tt(self);
        for j in 0..k {
            sw.step_left(j);
        }
        for j in (k + 1..d).rev() {
            sw.step_right(j);
        }
        *self = sw.into_tt(k);
    }

    /// Checked [`TensorTrain::orthogonalize_to`].
    ///
    /// # Errors
    /// [`Error::InvalidParam`] if `k >= ndim()`.
    pub fn try_orthogonalize_to(&mut self, k: usize) -> Result<()> {
        if k >= self.ndim() {
            return Err(Error::param(
                "k",
                format!(
                    "orthogonality centre must be in 0..{}, got {k}",
                    self.ndim()
                ),
            ));
        }
        self.orthogonalize_to(k);
        Ok(())
    }

    /// Whether core `k` is left-orthogonal: `max |left(G_k)^T left(G_k) - I| <= tol`.
    /// Out-of-range `k` gives `false`.
    pub fn is_left_orthogonal(&self, k: usize, tol: f64) -> bool {
        if k >= self.ndim() {
            return false;
        }
        let a = self.core(k).left();
        gram_is_identity((a.transpose() * a).as_ref(), tol)
    }

    /// Whether core `k` is right-orthogonal: `max |right(G_k) right(G_k)^T - I| <= tol`.
    /// Out-of-range `k` gives `false`.
    pub fn is_right_orthogonal(&self, k: usize, tol: f64) -> bool {
        if k >= self.ndim() {
            return false;
        }
        let b = self.core(k).right();
        gram_is_identity((b * b.transpose()).as_ref(), tol)
    }
}

fn gram_is_identity(g: MatRef<'_, f64>, tol: f64) -> bool {
    let ok = (0..g.ncols()).all(|j| {
        (0..g.nrows()).all(|i| {
            let target = if i == j { 1.0 } else { 0.0 };
            (g[(i, j)] - target).abs() <= tol
        })
    });
    clear_avx_upper();
    ok
}
