//! Coordinate-wise improvement of candidates: each axis in turn moves to the exact best index
//! with the other axes fixed.
//!
//! For a candidate `x` and axis `k`, `P(x_0..x_{k-1}, i, x_{k+1}..) = L_k G_k[i] R_k` for all
//! `i` at once, with the left state `L_k = G_0[x_0] ... G_{k-1}[x_{k-1}]` and the right state
//! `R_k = G_{k+1}[x_{k+1}] ... G_{d-1}[x_{d-1}]`. The candidates advance through the axes in
//! lockstep so that `L_k G_k` for all of them is one matrix product (`K x r_{k-1}` times the
//! right unfolding), `O(K n r^2)` per axis; the right states are recomputed per pass,
//! `O(K d r^2)`. A move needs a strictly larger `|P|`, so no pass makes a candidate worse and
//! the passes terminate.

use super::prepared::PreparedTt;
use super::SearchWorkspace;
use crate::linalg::clear_avx_upper;
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};

/// Improve the `kc` candidates in `idx` (row-major, `d - start` per row) over axes
/// `start..d` from the left state `left`, with at most `passes` passes. Returns their values
/// in the stored cores' scale in `vals`.
pub(crate) fn improve(
    p: &PreparedTt,
    start: usize,
    left: &[f64],
    idx: &mut [usize],
    vals: &mut Vec<f64>,
    passes: usize,
    ws: &mut SearchWorkspace,
) {
    let tt = p.tt();
    let d = tt.ndim();
    let dfree = d - start;
    let kc = idx.len() / dfree;
    let ranks = tt.ranks();
    // Right states, per axis k the block (kc x r_{k+1}) column-major, at offsets rt_off[k].
    let mut rt_off = Vec::with_capacity(dfree + 1);
    let mut tot = 0;
    for k in start..d {
        rt_off.push(tot);
        tot += kc * ranks[k + 1];
    }
    ws.c_right.resize(tot, 0.0);
    let rmax = tt.max_rank();
    ws.c_tmp.resize(2 * rmax, 0.0);
    for _ in 0..passes {
        // Right states, from the last axis down: R_{d-1} = [1], R_{k} = G_{k+1}[x] R_{k+1}.
        for l in 0..kc {
            let row = &idx[l * dfree..(l + 1) * dfree];
            let (cur, nxt) = ws.c_tmp.split_at_mut(rmax);
            cur[0] = 1.0;
            ws.c_right[rt_off[dfree - 1] + l] = 1.0;
            for k in (start + 1..d).rev() {
                let c = tt.core(k);
                let i = row[k - start];
                let out = &mut nxt[..c.r0];
                out.fill(0.0);
                for (bb, &w) in cur[..c.r1].iter().enumerate() {
                    let col = &c.data[c.r0 * (i + c.n * bb)..c.r0 * (i + c.n * bb) + c.r0];
                    for (o, g) in out.iter_mut().zip(col) {
                        *o += g * w;
                    }
                }
                let base = rt_off[k - 1 - start];
                for (a, &v) in out.iter().enumerate() {
                    ws.c_right[base + l + kc * a] = v;
                }
                cur[..c.r0].copy_from_slice(out);
            }
        }
        // Left states, (kc x r_k) column-major, all starting from `left`.
        ws.c_left.clear();
        for &v in left {
            ws.c_left.extend(std::iter::repeat_n(v, kc));
        }
        let mut moved = false;
        for k in start..d {
            let c = tt.core(k);
            let (r0, n, r1) = (c.r0, c.n, c.r1);
            ws.c_z.resize(kc * n * r1, 0.0);
            matmul(
                MatMut::from_column_major_slice_mut(&mut ws.c_z, kc, n * r1),
                Accum::Replace,
                MatRef::from_column_major_slice(&ws.c_left, kc, r0),
                c.right(),
                1.0,
                Par::Seq,
            );
            clear_avx_upper();
            // val[l + kc i] = sum_b Z[l, i + n b] R[l, b].
            ws.c_val.clear();
            ws.c_val.resize(kc * n, 0.0);
            let rt = &ws.c_right[rt_off[k - start]..rt_off[k - start] + kc * r1];
            for bb in 0..r1 {
                let zb = &ws.c_z[kc * n * bb..kc * n * (bb + 1)];
                let rb = &rt[kc * bb..kc * (bb + 1)];
                for (vi, zi) in ws.c_val.chunks_exact_mut(kc).zip(zb.chunks_exact(kc)) {
                    for ((v, z), r) in vi.iter_mut().zip(zi).zip(rb) {
                        *v += z * r;
                    }
                }
            }
            ws.c_left.clear();
            ws.c_left.resize(kc * r1, 0.0);
            for l in 0..kc {
                let cur = idx[l * dfree + k - start];
                let mut best = cur;
                let mut bv = ws.c_val[l + kc * cur].abs();
                for i in 0..n {
                    let v = ws.c_val[l + kc * i].abs();
                    if v > bv {
                        bv = v;
                        best = i;
                    }
                }
                if best != cur {
                    moved = true;
                    idx[l * dfree + k - start] = best;
                }
                for bb in 0..r1 {
                    ws.c_left[l + kc * bb] = ws.c_z[l + kc * (best + n * bb)];
                }
            }
        }
        // After the last axis the left states are the values.
        vals.clear();
        vals.extend_from_slice(&ws.c_left[..kc]);
        if !moved {
            break;
        }
    }
}
