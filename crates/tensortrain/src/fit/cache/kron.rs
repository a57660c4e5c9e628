//! The Kronecker preconditioner of the CG local solver (see the parent module's docs).

use crate::error::{Error, Result};
use faer::{Mat, Side};

/// `(scale F_L (x) F_phi (x) F_R + lambda I)^{-1}` through the factors' eigendecompositions.
pub(crate) struct Kron {
    dims: [usize; 3],
    /// Eigenvectors, column-major `m x m`, per mode.
    u: [Vec<f64>; 3],
    /// `1 / (scale l_a m_i r_b + lambda)` in the core's index order.
    inv: Vec<f64>,
}

/// Eigenvectors (column-major) and eigenvalues of the symmetric `w x w` matrix `f`.
fn eigen(f: &[f64], w: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    let mat = Mat::<f64>::from_fn(w, w, |i, j| f[i + w * j]);
    let e = mat
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| Error::Linalg(format!("eigendecomposition of a Kronecker factor: {e:?}")))?;
    let u = (0..w * w).map(|t| e.U()[(t % w, t / w)]).collect();
    let ev = (0..w).map(|i| e.S()[i]).collect();
    Ok((u, ev))
}

/// The eigenvectors and (clamped at 0) eigenvalues of the three factors.
type Factors = ([Vec<f64>; 3], [Vec<f64>; 3]);

fn factors(fs: [&[f64]; 3], dims: [usize; 3]) -> Result<Factors> {
    let mut u: [Vec<f64>; 3] = Default::default();
    let mut ev: [Vec<f64>; 3] = Default::default();
    for (m, f) in fs.into_iter().enumerate() {
        let (um, e) = eigen(f, dims[m])?;
        u[m] = um;
        ev[m] = e.into_iter().map(|v| v.max(0.0)).collect();
    }
    crate::linalg::clear_avx_upper();
    Ok((u, ev))
}

/// `f(l_a, m_i, r_b)` for every index of the core layout `a + r0 (i + n b)`.
fn over_eigenvalues(
    [r0, n, r1]: [usize; 3],
    ev: &[Vec<f64>; 3],
    f: impl Fn(f64, f64, f64) -> f64,
) -> Vec<f64> {
    let mut out = vec![0.0; r0 * n * r1];
    for b in 0..r1 {
        for i in 0..n {
            for a in 0..r0 {
                out[a + r0 * (i + n * b)] = f(ev[0][a], ev[1][i], ev[2][b]);
            }
        }
    }
    out
}

impl Kron {
    /// `(mu I + lambda (F_L (+) F_phi (+) F_R))^{-1}` for the Kronecker sum
    /// `F_L (x) I (x) I + I (x) F_phi (x) I + I (x) I (x) F_R` of three symmetric positive
    /// semi-definite factors (`mu > 0`, `lambda >= 0`).
    pub(crate) fn sum(
        fl: &[f64],
        fp: &[f64],
        fr: &[f64],
        dims: [usize; 3],
        mu: f64,
        lambda: f64,
    ) -> Result<Kron> {
        let (u, ev) = factors([fl, fp, fr], dims)?;
        let inv = over_eigenvalues(dims, &ev, |l, m, r| 1.0 / (mu + lambda * (l + m + r)));
        Ok(Kron { dims, u, inv })
    }

    pub(crate) fn new(
        fl: &[f64],
        fp: &[f64],
        fr: &[f64],
        dims: [usize; 3],
        scale: f64,
        lambda: f64,
    ) -> Result<Kron> {
        let (u, ev) = factors([fl, fp, fr], dims)?;
        let top = ev
            .iter()
            .map(|e| e.iter().cloned().fold(0.0, f64::max))
            .product::<f64>()
            * scale;
        // Guard a zero direction (an unused basis function, a zero interface column):
        // eigenvalues below 1e-14 of the largest count as 1e-14 of it.
        let floor = (top * 1e-14).max(f64::MIN_POSITIVE);
        let inv = over_eigenvalues(dims, &ev, |l, m, r| {
            1.0 / (scale * l * m * r + lambda).max(floor)
        });
        Ok(Kron { dims, u, inv })
    }

    /// `M^{-1} v`.
    pub(crate) fn apply(&self, v: &[f64]) -> Vec<f64> {
        let mut t = self.transform(v, true);
        for (x, s) in t.iter_mut().zip(&self.inv) {
            *x *= s;
        }
        self.transform(&t, false)
    }

    /// Multiply every mode by `U^T` (`forward`) or `U`.
    fn transform(&self, v: &[f64], forward: bool) -> Vec<f64> {
        let [r0, n, r1] = self.dims;
        let mut cur = v.to_vec();
        let mut next = vec![0.0; cur.len()];
        // Mode sizes and strides in the index a + r0 (i + n b).
        let modes = [(r0, 1), (n, r0), (r1, r0 * n)];
        for (m, &(w, stride)) in modes.iter().enumerate() {
            let u = &self.u[m];
            next.fill(0.0);
            for (idx, out) in next.iter_mut().enumerate() {
                let j = (idx / stride) % w;
                let base = idx - j * stride;
                let mut acc = 0.0;
                for l in 0..w {
                    // forward: (U^T v)_j = sum_l U[l, j] v_l; back: (U v)_j = sum_l U[j, l] v_l.
                    let c = if forward { u[l + w * j] } else { u[j + w * l] };
                    acc += c * cur[base + l * stride];
                }
                *out = acc;
            }
            std::mem::swap(&mut cur, &mut next);
        }
        cur
    }
}

/// The `m x n` column-major `a` as its `n x m` transpose (column-major).
pub(super) fn untranspose(a: &[f64], m: usize, n: usize) -> Vec<f64> {
    let mut out = vec![0.0; m * n];
    for j in 0..n {
        for i in 0..m {
            out[j + n * i] = a[i + m * j];
        }
    }
    out
}
