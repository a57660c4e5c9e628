//! Dense linear algebra: thin wrappers over faer (sequential; parallelism lives in the outer
//! loops of the TT algorithms), the truncation rule shared by rounding and cross, and maxvol.
//!
//! All matrices are `faer::Mat<f64>` / `MatRef` in column-major order. faer is built without
//! its own rayon backend: on tall-skinny TT unfoldings its sequential kernels were the
//! fastest measured here.

pub(crate) mod householder;
mod maxvol;

pub use maxvol::{
    maxvol, maxvol_coeffs, rect_maxvol, MaxvolParams, DEFAULT_MAXVOL_ITERS, DEFAULT_MAXVOL_TOL,
};

use crate::error::{Error, Result};
use faer::{Mat, MatRef};

/// Thin QR `A = Q R` of an `m x n` matrix: `Q` is `m x k`, `R` is `k x n`, `k = min(m, n)`.
pub fn qr_thin(a: MatRef<'_, f64>) -> (Mat<f64>, Mat<f64>) {
    let qr = a.qr();
    let q = qr.compute_thin_Q();
    let r = qr.thin_R().to_owned();
    clear_avx_upper();
    (q, r)
}

/// Thin SVD `A = U diag(s) V^T` with `s` nonincreasing, `U: m x k`, `V: n x k`, `k = min(m, n)`.
pub struct Svd {
    /// Left singular vectors, `m x k`.
    pub u: Mat<f64>,
    /// Singular values, nonincreasing, length `k`.
    pub s: Vec<f64>,
    /// Right singular vectors, `n x k`.
    pub v: Mat<f64>,
}

/// Thin SVD with fallbacks: faer's SVD; on a convergence failure, the SVD of the transpose;
/// then QR followed by the SVD of `R`; finally the eigendecomposition of the Gram matrix
/// (accurate to about `sqrt(eps) * s_max` in the small singular values, enough for
/// truncation decisions).
///
/// # Errors
/// [`Error::Linalg`] if every fallback fails (in practice only for non-finite input).
pub fn svd_thin(a: MatRef<'_, f64>) -> Result<Svd> {
    let (m, n) = (a.nrows(), a.ncols());
    if m == 0 || n == 0 {
        return Ok(Svd {
            u: Mat::zeros(m, 0),
            s: vec![],
            v: Mat::zeros(n, 0),
        });
    }
    if let Some(bad) = (0..n).find(|&j| (0..m).any(|i| !a[(i, j)].is_finite())) {
        return Err(Error::Linalg(format!(
            "SVD input holds a non-finite entry in column {bad}"
        )));
    }
    let out = svd_direct(a)
        .or_else(|| {
            svd_direct(a.transpose()).map(|s| Svd {
                u: s.v,
                s: s.s,
                v: s.u,
            })
        })
        .or_else(|| svd_via_qr(a))
        .or_else(|| svd_via_gram(a));
    clear_avx_upper();
    out.ok_or_else(|| Error::Linalg(format!("SVD of a {m} x {n} matrix failed to converge")))
}

fn svd_direct(a: MatRef<'_, f64>) -> Option<Svd> {
    let svd = a.thin_svd().ok()?;
    let s: Vec<f64> = (0..svd.S().dim()).map(|i| svd.S()[i]).collect();
    Some(Svd {
        u: svd.U().to_owned(),
        s,
        v: svd.V().to_owned(),
    })
}

fn svd_via_qr(a: MatRef<'_, f64>) -> Option<Svd> {
    if a.nrows() < a.ncols() {
        let t = svd_via_qr(a.transpose())?;
        return Some(Svd {
            u: t.v,
            s: t.s,
            v: t.u,
        });
    }
    let (q, r) = qr_thin(a);
    let inner = svd_direct(r.as_ref()).or_else(|| svd_via_gram(r.as_ref()))?;
    Some(Svd {
        u: &q * &inner.u,
        s: inner.s,
        v: inner.v,
    })
}

fn svd_via_gram(a: MatRef<'_, f64>) -> Option<Svd> {
    // A^T A = V S^2 V^T, U = A V S^{-1} (columns with tiny s are completed arbitrarily
    // orthogonally via QR).
    let n = a.ncols();
    let g = a.transpose() * a;
    let evd = g.self_adjoint_eigen(faer::Side::Lower).ok()?;
    let k = a.nrows().min(n);
    let mut order: Vec<usize> = (0..n).collect();
    let vals: Vec<f64> = (0..n).map(|i| evd.S()[i].max(0.0)).collect();
    order.sort_by(|&i, &j| vals[j].total_cmp(&vals[i]));
    let mut v = Mat::zeros(n, k);
    let mut s = Vec::with_capacity(k);
    for (c, &j) in order.iter().take(k).enumerate() {
        s.push(vals[j].sqrt());
        for i in 0..n {
            v[(i, c)] = evd.U()[(i, j)];
        }
    }
    let av = a * &v;
    let (u, _) = qr_thin(av.as_ref());
    // Fix signs so that U^T A V has a nonnegative diagonal.
    let mut u = u;
    for c in 0..k {
        let d: f64 = (0..a.nrows()).map(|i| u[(i, c)] * av[(i, c)]).sum();
        if d < 0.0 {
            for i in 0..a.nrows() {
                u[(i, c)] = -u[(i, c)];
            }
        }
    }
    Some(Svd { u, s, v })
}

/// The smallest rank `r` with `sqrt(sum_{j >= r} s_j^2) <= abs_tol`, capped at `max_rank` and
/// at least 1 (for nonempty `s`). This is the Oseledets truncation rule: applying it on each
/// of the `d - 1` bonds with `abs_tol = tol * ||T|| / sqrt(d - 1)` bounds the total Frobenius
/// error by `tol * ||T||`.
pub fn truncation_rank(s: &[f64], abs_tol: f64, max_rank: usize) -> usize {
    if s.is_empty() {
        return 0;
    }
    let mut tail = 0.0f64;
    let mut r = s.len();
    // Walk from the smallest singular value upwards while the discarded tail stays in budget.
    let budget = abs_tol.max(0.0).powi(2);
    while r > 1 {
        let next = tail + s[r - 1] * s[r - 1];
        if next > budget {
            break;
        }
        tail = next;
        r -= 1;
    }
    r.min(max_rank.max(1))
}

/// Clear the upper halves of the AVX registers after a faer call. faer's kernels leave them
/// dirty, and scalar SSE code on the same thread then paid a transition penalty (measured
/// about 3x on plain f64 loops here). A no-op on other targets or without AVX.
#[inline]
pub fn clear_avx_upper() {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the feature was detected at run time just above.
            unsafe { zeroupper() }
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn zeroupper() {
    std::arch::x86_64::_mm256_zeroupper();
}

#[cfg(test)]
mod tests;
