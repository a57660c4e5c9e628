//! Cached interfaces for the regression sweeps, and the two local solvers that use them:
//! exact normal equations and matrix-free preconditioned conjugate gradients.
//!
//! # Why
//! The on-the-fly path of [`super::als`] recomputes, for every local problem, the left and
//! right interfaces of every sample from all the other cores: `O(d r^2 n)` work per sample and
//! core, so `O(d^2 r^2 n N)` per sweep. Kept between local problems, the interfaces change
//! only at the bond the orthogonality centre crosses: one `O(r^2 n)` update per sample and
//! step, `O(d r^2 n N)` per sweep. The exact local solve then costs `N P^2` flops
//! (`P = r_{k-1} n_k r_k`) to form `A^T A`; conjugate gradients on the normal equations cost
//! `4 N P` flops per iteration instead, and converge in one to a few iterations with the
//! Kronecker preconditioner below (a sweep over `10^6` samples at rank 10 in 10-D: `2e12`
//! flops exact, about `5e10` by CG).
//!
//! # Layout
//! The rows (training rows first, then validation rows) are cut into blocks of
//! [`BLOCK`] rows; blocks are the unit of parallel work (rayon), and their partial sums are
//! added in block order, so results do not depend on the thread count. A block keeps,
//! column-major:
//! - `iface[j]` (`B x r_j`) for every bond `j` (between cores `j` and `j + 1`): the *left*
//!   interface (cores `0..=j` at the block's points) when `j` is left of the centre core `k`
//!   (`j < k`), the *right* interface (cores `j + 1..d`) when `j >= k`;
//! - `values` (`B`): the model at the block's rows, recomputed exactly by every push (below)
//!   and at the end of every sweep; the solves leave them stale;
//! - `feats[j]` (`B x n_j`): the features of every axis, computed once.
//!
//! Scratch lives per worker thread ([`Scratch`], reused across passes): the Khatri-Rao block
//! `kr[s, a + r_{k-1} i] = L[s, a] phi[s, i]` (`B x r_{k-1} n_k`) of the centre `k` is
//! rebuilt in every pass (`B r n` multiplies against the `2 B P` of a product) so that it
//! stays in the core's cache instead of streaming through memory. With the core as the
//! `r_{k-1} n_k x r_k` matrix `G` (its column-major layout, [`crate::tt`]), the model at the
//! rows is `A g = rowsum((kr G) .* R)` and the adjoint is `A^T w = kr^T (w .* R)`: two GEMMs
//! of `2 B P` flops.
//!
//! # Passes per local problem
//! Moving the centre from `k` to `k + 1` (`G_k = Q rfac`) updates the interface of bond `k`
//! (`kr Q`, one product) and gives the exact values for free (`newL_s . (R_s rfac^T)`); the
//! same pass then computes, block by block while the rows are in cache, everything the CG
//! solve of the new centre starts from: `F_L`, `F_R`, the trace of `A^T A` and the gradient
//! `A^T (y - values)` (one more product). A CG iteration then costs one pass with two
//! products (`(A^T A) dir`), except the last allowed one, which needs only the step length
//! `|A dir|^2` (one product). One CG step per local problem is therefore three products,
//! `6 N P` flops, in two passes over the rows.
//!
//! # Preconditioner
//! `A^T A = sum_s (L_s L_s^T) (x) (phi_s phi_s^T) (x) (R_s R_s^T)` (Kronecker products in the
//! core's index order). When the left part, the variable `x_k` and the right part of a sample
//! are independent (uniform or product-distributed data), its expectation factorizes:
//! `A^T A ~ F_L (x) F_phi (x) F_R / N^2` with `F_L = sum_s L_s L_s^T` and so on. The
//! preconditioner `M = F_L (x) F_phi (x) F_R / N^2 + lambda I` is inverted exactly through the
//! eigendecompositions of the three small factors. In expectation `M` is `A^T A` for such
//! data, but not sample by sample: a few rows with far larger interfaces than the rest (high
//! leverage) dominate `A^T A` along some directions, so the exact length of the first step
//! ranged from 0.1 to 1.0 times `M`'s Newton step across the local problems of one sweep on
//! uniform data (`examples/fit_sweep.rs`, `10^6` samples; 0.04 to 1.3 with `2 * 10^4`). CG therefore always takes exact step lengths; for
//! correlated data `M` is a poorer but still positive-definite preconditioner and CG takes
//! more steps.

mod cg;
mod kernel;
mod kron;
mod solver;

pub(crate) use kron::Kron;
pub use solver::{LocalSolver, AUTO_CG_MIN_WEIGHTS, DEFAULT_CG_MAX_ITERS, DEFAULT_CG_REDUCTION};

use super::local::Featurizer;
use crate::tt::Core;
use kernel::KrProduct;
use rayon::prelude::*;
use std::cell::RefCell;

/// Rows per block: large enough for the GEMMs to run at speed, small enough that a pass's
/// per-thread scratch (`B (r n + 2 r)` values) stays in the core's L2 cache.
pub(crate) const BLOCK: usize = 1024;
/// Blocks per group of the parallel reductions.
const GROUP: usize = 4;

/// One block of rows (see the module docs).
struct Block {
    rows: Vec<usize>,
    y: Vec<f64>,
    iface: Vec<Vec<f64>>,
    values: Vec<f64>,
    feats: Vec<Vec<f64>>,
}

/// Per-thread scratch of the passes (one per worker thread, reused across passes and
/// fits, so the passes do not allocate once it has grown).
#[derive(Default)]
struct Scratch {
    kr: Vec<f64>,
    t: Vec<f64>,
    u: Vec<f64>,
    v: Vec<f64>,
    w: Vec<f64>,
    out: Vec<f64>,
    norms: Vec<f64>,
    other: Vec<f64>,
    design: Vec<f64>,
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

fn with_scratch<R>(f: impl FnOnce(&mut Scratch) -> R) -> R {
    SCRATCH.with(|s| f(&mut s.borrow_mut()))
}

/// The first `len` entries of `v`, grown (never shrunk) to hold them.
fn grow(v: &mut Vec<f64>, len: usize) -> &mut [f64] {
    if v.len() < len {
        v.resize(len, 0.0);
    }
    &mut v[..len]
}

/// Length of the statistics vector of a local problem: `F_L` (`r0 x r0`), `F_R`
/// (`r1 x r1`), the trace of `A^T A`, and `A^T (y - A g)` (`r1 x r0 n`, transposed).
fn stats_len(r0: usize, r1: usize, p: usize) -> usize {
    r0 * r0 + r1 * r1 + 1 + p
}

impl Block {
    fn len(&self) -> usize {
        self.rows.len()
    }

    /// Features of every axis into `feats` (`B x n_j` each).
    fn features(&mut self, feat: &Featurizer, x: &[f64], ws: &mut Scratch) {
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
    }

    /// `kr = L .* phi` for centre `k` (`B x r0 n`, `L` = ones at `k = 0`).
    fn khatri_rao(&self, k: usize, r0: usize, n: usize, kr: &mut Vec<f64>) {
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
    fn right(&self, k: usize, d: usize, r1: usize) -> Option<&[f64]> {
        (k + 1 < d).then(|| &self.iface[k][..self.len() * r1])
    }
}

/// `t = (L .* phi) G` (`B x r1` column-major) at the block's rows for the core data `g`
/// (`r0 n x r1` column-major) at centre `k`.
fn forward(blk: &Block, k: usize, g: &[f64], [r0, n, r1]: [usize; 3], t: &mut Vec<f64>) {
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
fn contract_right(t: &[f64], right: Option<&[f64]>, b: usize, r1: usize, out: &mut [f64]) {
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
fn adjoint_into(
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
fn stats_block(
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
    // The trace of the block's A^T A: sum_s |L_s|^2 |phi_s|^2 |R_s|^2.
    let norms = grow(&mut ws.norms, b);
    norms.fill(0.0);
    col_sq_into(&blk.feats[k], b, n, norms);
    for (m, w) in [(left, r0), (right, r1)] {
        if let Some(m) = m {
            let other = grow(&mut ws.other, b);
            other.fill(0.0);
            col_sq_into(m, b, w, other);
            for (t, o) in norms.iter_mut().zip(other.iter()) {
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
fn right_interface(blk: &Block, c: &Core, k: usize, d: usize, out: &mut Vec<f64>) {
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
fn times_transpose(m: &[f64], b: usize, w: usize, f: &[f64], h: usize, out: &mut Vec<f64>) {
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
fn col_sq_into(m: &[f64], b: usize, w: usize, out: &mut [f64]) {
    for j in 0..w {
        for (o, v) in out.iter_mut().zip(&m[j * b..(j + 1) * b]) {
            *o += v * v;
        }
    }
}

/// `acc += M^T M` for the `b x w` column-major block `m`: the upper triangle of the
/// `w x w` result (the sums get [`kernel::symmetrize`]d).
fn gram_into(m: &[f64], b: usize, w: usize, acc: &mut [f64]) {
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
fn sum_in_order(parts: Vec<Vec<f64>>, len: usize) -> Vec<f64> {
    let mut out = vec![0.0; len];
    for p in parts {
        for (o, v) in out.iter_mut().zip(&p) {
            *o += v;
        }
    }
    out
}

/// The cache of one regression (see the module docs).
pub(crate) struct Cache<'a> {
    feat: &'a Featurizer,
    x: &'a [f64],
    blocks: Vec<Block>,
    /// Blocks `0..train_blocks` hold training rows, the rest validation rows.
    train_blocks: usize,
    /// `F_phi = sum_s phi_s phi_s^T` of every axis over the training rows (`n x n`).
    fphi: Vec<Vec<f64>>,
    /// The statistics ([`stats_len`]) of the next centre, computed by the last push:
    /// `(centre, vector)`.
    pending: Option<(usize, Vec<f64>)>,
    /// The Gram matrix `sum_s I_s I_s^T` over the training rows of every bond's current
    /// interface `I` (left or right), once a statistics pass has summed it; cleared when the
    /// interface is rewritten. Each interface serves two local problems (its bond's cores),
    /// so its Gram matrix is summed once instead of twice (the same bytes either way).
    grams: Vec<Option<Vec<f64>>>,
}

/// Bytes of the cache for `rows` rows: the interfaces of the bonds (ranks `bonds`), the
/// features of axes of sizes `modes`, and the per-thread scratch.
pub(crate) fn cache_bytes(rows: usize, bonds: &[usize], modes: &[usize]) -> usize {
    let rmax = bonds.iter().copied().max().unwrap_or(1);
    let nmax = modes.iter().copied().max().unwrap_or(1);
    let per_row = bonds.iter().sum::<usize>() + modes.iter().sum::<usize>() + 4;
    let scratch = BLOCK * (rmax * nmax * (rmax + 1) + 6 * rmax) * rayon::current_num_threads();
    rows.saturating_mul(per_row)
        .saturating_add(scratch)
        .saturating_mul(8)
}

impl<'a> Cache<'a> {
    /// Blocks over `train` then `val`, interfaces of `cores` with the centre at core 0.
    pub(crate) fn new(
        feat: &'a Featurizer,
        x: &'a [f64],
        y: &[f64],
        train: &[usize],
        val: &[usize],
        cores: &[Core],
    ) -> Self {
        let mk = |rows: &[usize]| -> Vec<Block> {
            rows.chunks(BLOCK)
                .map(|c| Block {
                    rows: c.to_vec(),
                    y: c.iter().map(|&r| y[r]).collect(),
                    iface: Vec::new(),
                    values: vec![0.0; c.len()],
                    feats: Vec::new(),
                })
                .collect()
        };
        let mut blocks = mk(train);
        let train_blocks = blocks.len();
        blocks.extend(mk(val));
        let mut cache = Cache {
            feat,
            x,
            blocks,
            train_blocks,
            fphi: Vec::new(),
            pending: None,
            grams: Vec::new(),
        };
        cache.rebuild(cores);
        cache.fphi = (0..cores.len())
            .map(|k| {
                let n = feat.len(k);
                let mut f = cache.reduce_train(n * n, |blk, _, acc| {
                    gram_into(&blk.feats[k], blk.len(), n, acc)
                });
                kernel::symmetrize(&mut f, n);
                f
            })
            .collect();
        cache
    }

    /// Sum over the training blocks of the vectors of length `len` that `f` adds into:
    /// groups of [`GROUP`] consecutive blocks run in parallel, each summing in block
    /// order, and the group sums are added in group order.
    fn reduce_train<F>(&self, len: usize, f: F) -> Vec<f64>
    where
        F: Fn(&Block, &mut Scratch, &mut [f64]) + Sync,
    {
        let parts: Vec<Vec<f64>> = self.blocks[..self.train_blocks]
            .par_chunks(GROUP)
            .map(|grp| {
                let mut acc = vec![0.0; len];
                with_scratch(|ws| {
                    for blk in grp {
                        f(blk, ws, &mut acc);
                    }
                });
                acc
            })
            .collect();
        sum_in_order(parts, len)
    }

    /// Recompute every right interface and the values for the centre at core 0 (after the
    /// cores changed wholesale: the start, a rank growth).
    pub(crate) fn rebuild(&mut self, cores: &[Core]) {
        let d = cores.len();
        let (feat, x) = (self.feat, self.x);
        self.blocks.par_iter_mut().for_each(|blk| {
            with_scratch(|ws| {
                if blk.feats.len() != d {
                    blk.features(feat, x, ws);
                }
                blk.iface.resize(d.saturating_sub(1), Vec::new());
                for k in (1..d).rev() {
                    right_interface(blk, &cores[k], k, d, &mut ws.out);
                    std::mem::swap(&mut blk.iface[k - 1], &mut ws.out);
                }
                values_block(blk, ws, &cores[0], 0, d);
            })
        });
        self.pending = None;
        self.grams = vec![None; d.saturating_sub(1)];
    }

    /// Recompute the values at every row from the centre core `k` (exact; training and
    /// validation blocks).
    pub(crate) fn refresh_values(&mut self, cores: &[Core], k: usize) {
        let d = cores.len();
        let c = &cores[k];
        self.blocks.par_iter_mut().for_each(|blk| {
            with_scratch(|ws| values_block(blk, ws, c, k, d));
        });
        self.pending = None;
    }

    /// After `move_right(cores, k)` with the factor `rfac` it returned (`m x r1_old`, the
    /// core was `Q rfac`): the left interface of bond `k` from the new (left-orthogonal)
    /// core `k`, the values (exact, from `Q rfac` and the old right interface of bond `k`),
    /// and, when `stats`, the statistics of the new centre `k + 1` in the same pass.
    pub(crate) fn push_left(&mut self, cores: &[Core], k: usize, rfac: &[f64], stats: bool) {
        let d = cores.len();
        let q = &cores[k];
        let (r0, n, m) = (q.r0, q.n, q.r1);
        let r1old = rfac.len() / m;
        let next = &cores[k + 1];
        let (n2, r2) = (next.n, next.r1);
        let len = if stats {
            stats_len(m, r2, m * n2 * r2)
        } else {
            0
        };
        let tb = self.train_blocks;
        self.grams[k] = None;
        let skip = self.skip(k + 1, d);
        let parts: Vec<Vec<f64>> = self
            .blocks
            .par_chunks_mut(GROUP)
            .enumerate()
            .map(|(g, grp)| {
                let mut acc = vec![0.0; len];
                with_scratch(|ws| {
                    for (i, blk) in grp.iter_mut().enumerate() {
                        let b = blk.len();
                        forward(blk, k, &q.data, [r0, n, m], &mut ws.t);
                        // V = R_k rfac^T: the old core's value at row s is newL_s . V_s.
                        times_transpose(&blk.iface[k], b, r1old, rfac, m, &mut ws.v);
                        let (t, v) = (&ws.t[..b * m], &ws.v[..b * m]);
                        blk.values.fill(0.0);
                        for a in 0..m {
                            let (ta, va) = (&t[a * b..(a + 1) * b], &v[a * b..(a + 1) * b]);
                            for ((o, x), y) in blk.values.iter_mut().zip(ta).zip(va) {
                                *o += x * y;
                            }
                        }
                        std::mem::swap(&mut blk.iface[k], &mut ws.t);
                        if stats && g * GROUP + i < tb {
                            stats_block(blk, ws, k + 1, d, m, n2, r2, &mut acc, skip);
                        }
                    }
                });
                acc
            })
            .collect();
        self.pending = stats.then(|| {
            let mut v = sum_in_order(parts, len);
            self.finish_stats(k + 1, d, m, r2, &mut v);
            (k + 1, v)
        });
    }

    /// After `move_left(cores, k)` with the factor `rfac` it returned (`m x r0_old`, the
    /// core's right unfolding was `rfac^T Q^T`): the right interface of bond `k - 1` from the
    /// new (right-orthogonal) core `k`, the values (exact, from the old left interface of
    /// bond `k - 1`), and, when `stats`, the statistics of the new centre `k - 1`.
    pub(crate) fn push_right(&mut self, cores: &[Core], k: usize, rfac: &[f64], stats: bool) {
        let d = cores.len();
        let q = &cores[k];
        let m = q.r0;
        let r0old = rfac.len() / m;
        let prev = &cores[k - 1];
        let (p0, pn) = (prev.r0, prev.n);
        let len = if stats {
            stats_len(p0, m, p0 * pn * m)
        } else {
            0
        };
        let tb = self.train_blocks;
        self.grams[k - 1] = None;
        let skip = self.skip(k - 1, d);
        let parts: Vec<Vec<f64>> = self
            .blocks
            .par_chunks_mut(GROUP)
            .enumerate()
            .map(|(g, grp)| {
                let mut acc = vec![0.0; len];
                with_scratch(|ws| {
                    for (i, blk) in grp.iter_mut().enumerate() {
                        let b = blk.len();
                        right_interface(blk, q, k, d, &mut ws.out);
                        // V = L_{k-1} rfac^T: the old core's value at row s is V_s . newR_s.
                        times_transpose(&blk.iface[k - 1], b, r0old, rfac, m, &mut ws.v);
                        for (s, val) in blk.values.iter_mut().enumerate() {
                            let mut acc_v = 0.0;
                            for a in 0..m {
                                acc_v += ws.v[s + b * a] * ws.out[s + b * a];
                            }
                            *val = acc_v;
                        }
                        std::mem::swap(&mut blk.iface[k - 1], &mut ws.out);
                        if stats && g * GROUP + i < tb {
                            stats_block(blk, ws, k - 1, d, p0, pn, m, &mut acc, skip);
                        }
                    }
                });
                acc
            })
            .collect();
        self.pending = stats.then(|| {
            let mut v = sum_in_order(parts, len);
            self.finish_stats(k - 1, d, p0, m, &mut v);
            (k - 1, v)
        });
    }

    /// The statistics of centre `k` ([`stats_len`]) from the current interfaces and
    /// values, in a pass of their own.
    fn stats(&mut self, cores: &[Core], k: usize) -> Vec<f64> {
        let d = cores.len();
        let c = &cores[k];
        let (r0, n, r1) = (c.r0, c.n, c.r1);
        let skip = self.skip(k, d);
        let mut v = self.reduce_train(stats_len(r0, r1, r0 * n * r1), |blk, ws, acc| {
            stats_block(blk, ws, k, d, r0, n, r1, acc, skip)
        });
        self.finish_stats(k, d, r0, r1, &mut v);
        v
    }

    /// Which Gram matrices of centre `k`'s bonds (left, right) are known.
    fn skip(&self, k: usize, d: usize) -> [bool; 2] {
        [
            k > 0 && self.grams[k - 1].is_some(),
            k + 1 < d && self.grams[k].is_some(),
        ]
    }

    /// Complete the statistics `v` of centre `k` with the known Gram matrices, and keep
    /// the ones it summed (symmetrized).
    fn finish_stats(&mut self, k: usize, d: usize, r0: usize, r1: usize, v: &mut [f64]) {
        let (fl, rest) = v.split_at_mut(r0 * r0);
        let fr = &mut rest[..r1 * r1];
        for (bond, f, w) in [
            (k.checked_sub(1), fl, r0),
            ((k + 1 < d).then_some(k), fr, r1),
        ] {
            let Some(bond) = bond else { continue };
            match &self.grams[bond] {
                Some(g) => f.copy_from_slice(g),
                None => {
                    kernel::symmetrize(f, w);
                    self.grams[bond] = Some(f.to_vec());
                }
            }
        }
    }

    /// `(sum (F - y)^2, sum y^2)` over the training or the validation blocks.
    pub(crate) fn sums(&self, validation: bool) -> (f64, f64) {
        let range = if validation {
            self.train_blocks..self.blocks.len()
        } else {
            0..self.train_blocks
        };
        self.blocks[range].iter().fold((0.0, 0.0), |(e, t), blk| {
            let e2: f64 = blk
                .values
                .iter()
                .zip(&blk.y)
                .map(|(v, y)| (v - y) * (v - y))
                .sum();
            let t2: f64 = blk.y.iter().map(|y| y * y).sum();
            (e + e2, t + t2)
        })
    }

    /// Number of training rows.
    fn n_train(&self) -> usize {
        self.blocks[..self.train_blocks]
            .iter()
            .map(Block::len)
            .sum()
    }
}

/// The values of the block's rows from the centre core `c` at `k`.
fn values_block(blk: &mut Block, ws: &mut Scratch, c: &Core, k: usize, d: usize) {
    let b = blk.len();
    forward(blk, k, &c.data, [c.r0, c.n, c.r1], &mut ws.t);
    let right = (k + 1 < d).then(|| &blk.iface[k][..b * c.r1]);
    contract_right(&ws.t, right, b, c.r1, &mut blk.values);
}
