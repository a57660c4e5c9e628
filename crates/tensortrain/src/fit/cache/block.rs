//! One block of rows of the cache and the per-block work of its passes (see the parent
//! module's docs for the layout).

use super::kernel::{self, KrProduct};
use crate::fit::local::Featurizer;
use crate::tt::Core;
use std::cell::RefCell;

/// One block of rows (see the module docs).
pub(super) struct Block {
    pub(super) rows: Vec<usize>,
    pub(super) y: Vec<f64>,
    pub(super) iface: Vec<Vec<f64>>,
    /// `|iface[j]_s|^2` per bond and row (for the trace of `A^T A` without a pass over the
    /// interfaces).
    pub(super) inorm: Vec<Vec<f64>>,
    pub(super) values: Vec<f64>,
    /// `A dir` at the rows for the last CG direction (training blocks), until its step
    /// length is applied to `values` ([`super::Cache`]'s `deferred`).
    pub(super) step: Vec<f64>,
    pub(super) feats: Vec<Vec<f64>>,
    /// `|phi_k(x_s)|^2` per axis and row.
    pub(super) fnorm: Vec<Vec<f64>>,
}

/// Per-thread scratch of the passes (one per worker thread, reused across passes and
/// fits, so the passes do not allocate once it has grown).
#[derive(Default)]
pub(super) struct Scratch {
    pub(super) kr: Vec<f64>,
    pub(super) t: Vec<f64>,
    pub(super) u: Vec<f64>,
    pub(super) v: Vec<f64>,
    pub(super) w: Vec<f64>,
    pub(super) out: Vec<f64>,
    pub(super) norms: Vec<f64>,
    pub(super) design: Vec<f64>,
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

pub(super) fn with_scratch<R>(f: impl FnOnce(&mut Scratch) -> R) -> R {
    SCRATCH.with(|s| f(&mut s.borrow_mut()))
}

/// The first `len` entries of `v`, grown (never shrunk) to hold them.
pub(super) fn grow(v: &mut Vec<f64>, len: usize) -> &mut [f64] {
    if v.len() < len {
        v.resize(len, 0.0);
    }
    &mut v[..len]
}

/// Length of the statistics vector of a local problem: `F_L` (`r0 x r0`), `F_R`
/// (`r1 x r1`), the trace of `A^T A`, and `A^T (y - A g)` (`r1 x r0 n`, transposed).
pub(super) fn stats_len(r0: usize, r1: usize, p: usize) -> usize {
    r0 * r0 + r1 * r1 + 1 + p
}

impl Block {
    pub(super) fn len(&self) -> usize {
        self.rows.len()
    }

    /// Features of every axis into `feats` (`B x n_j` each).
    pub(super) fn features(&mut self, feat: &Featurizer, x: &[f64], ws: &mut Scratch) {
        let (b, d) = (self.len(), feat.ndim());
        self.feats = (0..d)
            .map(|k| {
                let xs = grow(&mut ws.u, b);
                for (o, &r) in xs.iter_mut().zip(&self.rows) {
                    *o = x[r * d + k];
                }
                let mut phi = vec![0.0; b * feat.len(k)];
                feat.eval_columns(k, &ws.u[..b], &mut phi, &mut ws.w);
                phi
            })
            .collect();
        self.fnorm = (0..d)
            .map(|k| {
                let mut v = vec![0.0; b];
                col_sq_into(&self.feats[k], b, feat.len(k), &mut v);
                v
            })
            .collect();
    }

    /// `values += alpha step` (a deferred CG step; see [`Block::step`]).
    pub(super) fn apply_step(&mut self, alpha: f64) {
        for (v, s) in self.values.iter_mut().zip(&self.step) {
            *v += alpha * s;
        }
    }

    /// Recompute `inorm[j]` from the (just written) interface of bond `j`, `w` wide.
    pub(super) fn refresh_norm(&mut self, j: usize, w: usize) {
        let b = self.len();
        let v = &mut self.inorm[j];
        v.resize(b, 0.0);
        let m = &self.iface[j];
        // The first column assigns (0 + x^2 = x^2 exactly), the others add: the sums of
        // `col_sq_into` without zeroing first.
        for (o, x) in v.iter_mut().zip(&m[..b]) {
            *o = x * x;
        }
        col_sq_into(&m[b..], b, w.saturating_sub(1), v);
    }

    /// `kr = L .* phi` for centre `k` (`B x r0 n`, `L` = ones at `k = 0`).
    pub(super) fn khatri_rao(&self, k: usize, r0: usize, n: usize, kr: &mut Vec<f64>) {
        let b = self.len();
        let kr = grow(kr, b * r0 * n);
        for i in 0..n {
            let ph = &self.feats[k][i * b..(i + 1) * b];
            for a in 0..r0 {
                let dst = &mut kr[(a + r0 * i) * b..(a + r0 * i + 1) * b];
                if k == 0 {
                    dst.copy_from_slice(ph);
                } else {
                    let l = &self.iface[k - 1][a * b..(a + 1) * b];
                    for ((o, l), p) in dst.iter_mut().zip(l).zip(ph) {
                        *o = l * p;
                    }
                }
            }
        }
    }

    /// The right interface of centre `k` (`None`: ones, at the last core).
    pub(super) fn right(&self, k: usize, d: usize, r1: usize) -> Option<&[f64]> {
        (k + 1 < d).then(|| &self.iface[k][..self.len() * r1])
    }
}

/// `t = (L .* phi) G` (`B x r1` column-major) at the block's rows for the core data `g`
/// (`r0 n x r1` column-major) at centre `k`.
pub(super) fn forward(blk: &Block, k: usize, g: &[f64], [r0, n, r1]: [usize; 3], t: &mut Vec<f64>) {
    let b = blk.len();
    KrProduct {
        rows: b,
        u: (k > 0).then(|| &blk.iface[k - 1][..b * r0]),
        np: r0,
        v: &blk.feats[k],
        nq: n,
        w: g,
        strides: [1, r0, r0 * n],
        no: r1,
    }
    .run(grow(t, b * r1));
}

/// `out[s] = sum_j t[s, j] R[s, j]`: the model at the rows from `t = (L .* phi) G`.
pub(super) fn contract_right(
    t: &[f64],
    right: Option<&[f64]>,
    b: usize,
    r1: usize,
    out: &mut [f64],
) {
    let out = &mut out[..b];
    match right {
        None => out.copy_from_slice(&t[..b]),
        Some(rr) => {
            out.fill(0.0);
            for j in 0..r1 {
                let (tj, rj) = (&t[j * b..(j + 1) * b], &rr[j * b..(j + 1) * b]);
                for ((o, x), y) in out.iter_mut().zip(tj).zip(rj) {
                    *o += x * y;
                }
            }
        }
    }
}

/// `acc += (kr^T (w .* R))^T`, an `r1 x r0 n` column-major matrix (the transpose of the
/// core's layout), `kr = L .* phi` the Khatri-Rao block of centre `k` (formed in registers).
pub(super) fn adjoint_into(
    blk: &Block,
    k: usize,
    [r0, n, r1]: [usize; 3],
    right: Option<&[f64]>,
    w: &[f64],
    t: &mut Vec<f64>,
    acc: &mut [f64],
) {
    let b = blk.len();
    let t = grow(t, b * r1);
    match right {
        None => t.copy_from_slice(&w[..b]),
        Some(rr) => {
            for j in 0..r1 {
                let r = &rr[j * b..(j + 1) * b];
                for ((tv, wv), rv) in t[j * b..(j + 1) * b].iter_mut().zip(w).zip(r) {
                    *tv = wv * rv;
                }
            }
        }
    }
    let cols = kernel::KrCols {
        u: (k > 0).then(|| &blk.iface[k - 1][..b * r0]),
        np: r0,
        v: &blk.feats[k],
        nq: n,
    };
    kernel::atb_add(b, t, r1, cols, acc, false);
}

/// The block's part of the statistics of centre `k` ([`stats_len`]); the interfaces of
/// bonds `k - 1` (left) and `k` (right) and the values must be current. `skip` leaves out
/// the left and right Gram matrices (known from [`Cache::grams`]).
#[allow(clippy::too_many_arguments)]
pub(super) fn stats_block(
    blk: &Block,
    ws: &mut Scratch,
    k: usize,
    d: usize,
    r0: usize,
    n: usize,
    r1: usize,
    acc: &mut [f64],
    skip: [bool; 2],
) {
    let b = blk.len();
    let (fl, rest) = acc.split_at_mut(r0 * r0);
    let (fr, rest) = rest.split_at_mut(r1 * r1);
    let (trace, adj) = rest.split_at_mut(1);
    let left = (k > 0).then(|| &blk.iface[k - 1][..b * r0]);
    let right = blk.right(k, d, r1);
    match left {
        Some(_) if skip[0] => {}
        Some(l) => gram_into(l, b, r0, fl),
        None => fl[0] += b as f64,
    }
    match right {
        Some(_) if skip[1] => {}
        Some(r) => gram_into(r, b, r1, fr),
        None => fr[0] += b as f64,
    }
    // The trace of the block's A^T A: sum_s |L_s|^2 |phi_s|^2 |R_s|^2, from the row norms
    // kept beside the features and interfaces.
    let norms = grow(&mut ws.norms, b);
    norms.copy_from_slice(&blk.fnorm[k][..b]);
    for (bond, present) in [(k.wrapping_sub(1), left.is_some()), (k, right.is_some())] {
        if present {
            for (t, o) in norms.iter_mut().zip(&blk.inorm[bond]) {
                *t *= o;
            }
        }
    }
    trace[0] += norms.iter().sum::<f64>();
    let w = grow(&mut ws.w, b);
    for ((o, y), v) in w.iter_mut().zip(&blk.y).zip(&blk.values) {
        *o = y - v;
    }
    adjoint_into(blk, k, [r0, n, r1], right, &ws.w, &mut ws.t, adj);
}

/// The right interface of bond `k - 1` (`B x r0`) into `out`, from core `k`, the features of
/// axis `k` and the right interface of bond `k` (ones at `k = d - 1`).
pub(super) fn right_interface(blk: &Block, c: &Core, k: usize, d: usize, out: &mut Vec<f64>) {
    let b = blk.len();
    KrProduct {
        rows: b,
        u: blk.right(k, d, c.r1),
        np: c.r1,
        v: &blk.feats[k],
        nq: c.n,
        w: &c.data,
        strides: [c.r0 * c.n, c.r0, 1],
        no: c.r0,
    }
    .run(grow(out, b * c.r0));
}

/// `out = M F^T` for the `b x w` column-major `m` and the `h x w` column-major `f`
/// (`b x h`).
pub(super) fn times_transpose(
    m: &[f64],
    b: usize,
    w: usize,
    f: &[f64],
    h: usize,
    out: &mut Vec<f64>,
) {
    KrProduct {
        rows: b,
        u: None,
        np: 1,
        v: &m[..b * w],
        nq: w,
        w: f,
        strides: [0, h, 1],
        no: h,
    }
    .run(grow(out, b * h));
}

/// `out[s] += sum_j m[s, j]^2` for the `b x w` column-major block `m`.
pub(super) fn col_sq_into(m: &[f64], b: usize, w: usize, out: &mut [f64]) {
    for j in 0..w {
        for (o, v) in out.iter_mut().zip(&m[j * b..(j + 1) * b]) {
            *o += v * v;
        }
    }
}

/// `acc += M^T M` for the `b x w` column-major block `m`: the upper triangle of the
/// `w x w` result (the sums get [`kernel::symmetrize`]d).
pub(super) fn gram_into(m: &[f64], b: usize, w: usize, acc: &mut [f64]) {
    let cols = kernel::KrCols {
        u: None,
        np: 1,
        v: &m[..b * w],
        nq: w,
    };
    kernel::atb_add(b, m, w, cols, acc, true);
}

/// The sum of the per-group vectors, in group order (the same bytes on any number of
/// threads).
pub(super) fn sum_in_order(parts: Vec<Vec<f64>>, len: usize) -> Vec<f64> {
    let mut out = vec![0.0; len];
    for p in parts {
        for (o, v) in out.iter_mut().zip(&p) {
            *o += v;
        }
    }
    out
}

/// The values of the block's rows from the centre core `c` at `k`.
pub(super) fn values_block(blk: &mut Block, ws: &mut Scratch, c: &Core, k: usize, d: usize) {
    let b = blk.len();
    forward(blk, k, &c.data, [c.r0, c.n, c.r1], &mut ws.t);
    let right = (k + 1 < d).then(|| &blk.iface[k][..b * c.r1]);
    contract_right(&ws.t, right, b, c.r1, &mut blk.values);
}
