//! Marginals of TT distributions (thesis eq. 2.15-2.16 generalized to any set of axes).
//!
//! For the squared density the TT of `P^2` has slices `K_i = G_i (x) G_i` (Kronecker product,
//! index `(a, a') = a + r a'`), so `vec(V)^T K_i = vec(G_i^T V G_i)` and
//! `K_i vec(U) = vec(G_i U G_i^T)`. Leading and trailing runs of summed axes are therefore
//! `r x r` matrix recursions; only runs between two kept axes need the `r^2 x r^2` matrices
//! `W = sum_i K_i`.

use crate::error::Result;
use crate::linalg::clear_avx_upper;
use crate::tt::{Core, CoreRef, TensorTrain};
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};

/// Linear density: sum the other axes of the (normalized) TT, then round.
pub(super) fn linear_marginal(tt: &TensorTrain, kept: &[usize], tol: f64) -> Result<TensorTrain> {
    let summed: Vec<usize> = (0..tt.ndim()).filter(|k| !kept.contains(k)).collect();
    if summed.is_empty() {
        return Ok(tt.clone());
    }
    tt.sum_axes(&summed)?.round(tol, usize::MAX)
}

/// Squared density: the marginal of `T^2` over the kept axes (sorted, distinct, nonempty).
pub(super) fn squared_marginal(tt: &TensorTrain, kept: &[usize], tol: f64) -> Result<TensorTrain> {
    let d = tt.ndim();
    let first = kept[0];
    let last = *kept.last().expect("nonempty");
    // V = sum over the leading summed axes, U over the trailing ones.
    let mut v = vec![1.0];
    for k in 0..first {
        v = sandwich_left_sum(tt.core(k), &v);
    }
    let mut u = vec![1.0];
    for k in (last + 1..d).rev() {
        u = sandwich_right_sum(tt.core(k), &u);
    }
    let mut cores = Vec::with_capacity(kept.len());
    for (j, &k) in kept.iter().enumerate() {
        let c = tt.core(k);
        // Interior run between the previous kept axis and this one: P = W_a ... W_{k-1}.
        let pending = if j > 0 && kept[j - 1] + 1 < k {
            let mut p: Option<(Vec<f64>, usize)> = None;
            for a in kept[j - 1] + 1..k {
                let ca = tt.core(a);
                let w = kron_sum(ca);
                p = Some(match p {
                    None => (w, ca.r0 * ca.r0),
                    Some((p, rows)) => (mm(&p, rows, ca.r0 * ca.r0, &w, ca.r1 * ca.r1), rows),
                });
            }
            p
        } else {
            None
        };
        let right = (j + 1 == kept.len()).then_some(&u[..]);
        let core = if j == 0 {
            match right {
                None => sandwich_left(c, &v),
                Some(u) => {
                    // (1, n, 1): p_i = <G_i^T V G_i, U>.
                    let x = sandwich_left(c, &v);
                    let n = c.n;
                    let r2 = c.r1 * c.r1;
                    let data = (0..n)
                        .map(|i| (0..r2).map(|bb| x.data[i + n * bb] * u[bb]).sum())
                        .collect();
                    Core {
                        r0: 1,
                        n,
                        r1: 1,
                        data,
                    }
                }
            }
        } else {
            let base = match right {
                None => kron_core(c),
                Some(u) => sandwich_right(c, u),
            };
            match pending {
                None => base,
                Some((p, rows)) => Core {
                    r0: rows,
                    n: base.n,
                    r1: base.r1,
                    data: mm(&p, rows, base.r0, &base.data, base.n * base.r1),
                },
            }
        };
        cores.push(core);
    }
    clear_avx_upper();
    let m = TensorTrain::from_cores(cores)?;
    m.round(tol, usize::MAX)
}

/// `sum_i G_i^T V G_i` (`r1 x r1`, column-major) for `V` `r0 x r0`.
fn sandwich_left_sum(c: CoreRef<'_>, v: &[f64]) -> Vec<f64> {
    let x = sandwich_left(c, v);
    let r2 = c.r1 * c.r1;
    (0..r2)
        .map(|bb| (0..c.n).map(|i| x.data[i + c.n * bb]).sum())
        .collect()
}

/// `sum_i G_i U G_i^T` (`r0 x r0`) for `U` `r1 x r1`.
fn sandwich_right_sum(c: CoreRef<'_>, u: &[f64]) -> Vec<f64> {
    let y = sandwich_right(c, u);
    let r2 = c.r0 * c.r0;
    let mut out = vec![0.0; r2];
    for i in 0..c.n {
        for (aa, o) in out.iter_mut().enumerate() {
            *o += y.data[aa + r2 * i];
        }
    }
    out
}

/// The core `(1, n, r1^2)` with slice `i` equal to `vec(G_i^T V G_i)`.
fn sandwich_left(c: CoreRef<'_>, v: &[f64]) -> Core {
    let (r0, n, r1) = (c.r0, c.n, c.r1);
    let vm = MatRef::from_column_major_slice(v, r0, r0);
    let mut out = Core::zeros(1, n, r1 * r1);
    let mut vg = vec![0.0; r0 * r1];
    let mut x = vec![0.0; r1 * r1];
    for i in 0..n {
        let g = c.slice(i);
        let mut vgm = MatMut::from_column_major_slice_mut(&mut vg, r0, r1);
        matmul(vgm.as_mut(), Accum::Replace, vm, g, 1.0, Par::Seq);
        matmul(
            MatMut::from_column_major_slice_mut(&mut x, r1, r1),
            Accum::Replace,
            g.transpose(),
            vgm.as_ref(),
            1.0,
            Par::Seq,
        );
        for (bb, &xv) in x.iter().enumerate() {
            out.data[i + n * bb] = xv;
        }
    }
    out
}

/// The core `(r0^2, n, 1)` with slice `i` equal to `vec(G_i U G_i^T)`.
fn sandwich_right(c: CoreRef<'_>, u: &[f64]) -> Core {
    let (r0, n, r1) = (c.r0, c.n, c.r1);
    let um = MatRef::from_column_major_slice(u, r1, r1);
    let mut out = Core::zeros(r0 * r0, n, 1);
    let mut gu = vec![0.0; r0 * r1];
    let r2 = r0 * r0;
    for i in 0..n {
        let g = c.slice(i);
        let mut gum = MatMut::from_column_major_slice_mut(&mut gu, r0, r1);
        matmul(gum.as_mut(), Accum::Replace, g, um, 1.0, Par::Seq);
        matmul(
            MatMut::from_column_major_slice_mut(&mut out.data[r2 * i..r2 * (i + 1)], r0, r0),
            Accum::Replace,
            gum.as_ref(),
            g.transpose(),
            1.0,
            Par::Seq,
        );
    }
    out
}

/// The core `(r0^2, n, r1^2)` with slices `G_i (x) G_i`.
fn kron_core(c: CoreRef<'_>) -> Core {
    let (r0, n, r1) = (c.r0, c.n, c.r1);
    let mut out = Core::zeros(r0 * r0, n, r1 * r1);
    for b2 in 0..r1 {
        for b1 in 0..r1 {
            for i in 0..n {
                for a2 in 0..r0 {
                    let g2 = c.at(a2, i, b2);
                    for a1 in 0..r0 {
                        *out.at_mut(a1 + r0 * a2, i, b1 + r1 * b2) = c.at(a1, i, b1) * g2;
                    }
                }
            }
        }
    }
    out
}

/// `W = sum_i G_i (x) G_i`, `r0^2 x r1^2` column-major.
fn kron_sum(c: CoreRef<'_>) -> Vec<f64> {
    let (r0, n, r1) = (c.r0, c.n, c.r1);
    let rows = r0 * r0;
    let mut w = vec![0.0; rows * r1 * r1];
    for b2 in 0..r1 {
        for b1 in 0..r1 {
            let col = &mut w[rows * (b1 + r1 * b2)..rows * (b1 + r1 * b2 + 1)];
            for i in 0..n {
                for a2 in 0..r0 {
                    let g2 = c.at(a2, i, b2);
                    for a1 in 0..r0 {
                        col[a1 + r0 * a2] += c.at(a1, i, b1) * g2;
                    }
                }
            }
        }
    }
    w
}

/// Column-major `(m x k) (k x n)` through faer.
fn mm(a: &[f64], m: usize, k: usize, b: &[f64], n: usize) -> Vec<f64> {
    let mut out = vec![0.0; m * n];
    matmul(
        MatMut::from_column_major_slice_mut(&mut out, m, n),
        Accum::Replace,
        MatRef::from_column_major_slice(a, m, k),
        MatRef::from_column_major_slice(b, k, n),
        1.0,
        Par::Seq,
    );
    out
}
