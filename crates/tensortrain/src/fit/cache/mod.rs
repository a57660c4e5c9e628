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
//! flops exact, `3.3e10` by CG with one iteration per local problem).
//!
//! # Layout
//! The rows (training rows first, then validation rows) are cut into blocks of
//! [`BLOCK`] rows; blocks are the unit of parallel work (rayon), and their partial sums are
//! added in block order, so results do not depend on the thread count. A block keeps,
//! column-major:
//! - `iface[j]` (`B x r_j`) for every bond `j` (between cores `j` and `j + 1`): the *left*
//!   interface (cores `0..=j` at the block's points) when `j` is left of the centre core `k`
//!   (`j < k`), the *right* interface (cores `j + 1..d`) when `j >= k`;
//! - `values` (`B`): the model at the block's rows, recomputed exactly at the end of every
//!   sweep; between, the training rows' values follow the cores (below), the validation
//!   rows' wait for that refresh;
//! - `step` (`B`, training blocks): `A dir` of the last CG direction, whose step is added to
//!   `values` by the next pass;
//! - `feats[j]` (`B x n_j`): the features of every axis, computed once.
//!
//! Scratch lives per worker thread (`block::Scratch`, reused across passes). With the core
//! as the `r_{k-1} n_k x r_k` matrix `G` (its column-major layout, [`crate::tt`]) and the
//! Khatri-Rao block `kr[s, a + r_{k-1} i] = L[s, a] phi[s, i]` (`B x r_{k-1} n_k`) of the
//! centre `k`, the model at the rows is `A g = rowsum((kr G) .* R)` and the adjoint is
//! `A^T w = kr^T (w .* R)`: two products of `2 B P` flops, run by the fused kernels of
//! `kernel.rs`, which form each entry of `kr` in a register and never store the block
//! (storing it per block cost a memory stream of `B r n` values per pass and a GEMM packing
//! copy; faer's GEMMs also ran these skinny shapes at about half the kernels' rate). The
//! exact solver still builds `kr` (and the `B x P` design block) per block.
//!
//! # Passes per local problem
//! Moving the centre from `k` to `k + 1` (`G_k = Q rfac`) updates the interface of bond `k`
//! (`kr Q`, one product). The training rows' values are already those of the moved cores: a
//! CG solve adds `alpha A dir` for each of its steps (the `A dir` it computes for the step
//! length, kept per row, added by the next pass); only after an exact solve does the push
//! recompute them (`newL_s . (R_s rfac^T)`, `2 B r^2` flops). The same pass then computes, block by block while the rows are in cache, everything the CG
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

mod block;
pub(crate) mod cg;
mod kernel;
mod kron;
mod solver;

pub(in crate::fit) use kernel::{atb_add, KrCols, KrProduct};
pub(crate) use kron::Kron;
pub(crate) use solver::{AutoStage, LocalSolve};
pub use solver::{
    LocalSolver, AUTO_CG_EARLY_RATIO, AUTO_CG_MIN_WEIGHTS, AUTO_EXACT_MAX_FLOPS,
    DEFAULT_CG_MAX_ITERS, DEFAULT_CG_REDUCTION,
};

use super::local::Featurizer;
use crate::tt::Core;
use block::{
    contract_right, forward, gram_into, right_interface, stats_block, stats_len, sum_in_order,
    times_transpose, values_block, with_scratch, Block, Scratch,
};
use rayon::prelude::*;

/// Rows per block: large enough for the kernels to run at speed, small enough that a pass's
/// per-thread scratch (`B (r n + 2 r)` values) stays in the core's L2 cache.
pub(crate) const BLOCK: usize = 1024;
/// Blocks per group of the parallel reductions.
const GROUP: usize = 4;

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
    /// Whether the training blocks' values are those of the current cores once `deferred`
    /// is applied: true after a CG solve (which adds `alpha A dir` as it goes), a push or a
    /// refresh; false after an exact solve (the next push recomputes them).
    values_current: bool,
    /// A CG step length whose `alpha A dir` (each training block's `step`) is still to be
    /// added to the values, by the next pass over the blocks.
    deferred: Option<f64>,
}

/// Bytes of the cache for `rows` rows: the interfaces of the bonds (ranks `bonds`), the
/// features of axes of sizes `modes`, and the per-thread scratch.
pub(crate) fn cache_bytes(rows: usize, bonds: &[usize], modes: &[usize]) -> usize {
    let rmax = bonds.iter().copied().max().unwrap_or(1);
    let nmax = modes.iter().copied().max().unwrap_or(1);
    // Interfaces and their row norms, features and theirs, y, values, the CG step, row index.
    let per_row = bonds.iter().sum::<usize>() + modes.iter().sum::<usize>() + 2 * modes.len() + 5;
    let scratch = BLOCK * (rmax * nmax * (rmax + 1) + 6 * rmax) * rayon::current_num_threads();
    rows.saturating_mul(per_row)
        .saturating_add(scratch)
        .saturating_mul(8)
}

/// The worker threads' scratch is released with the cache: it grows to a pass's largest
/// blocks (the exact solver's `B x P` design block among them), which a long-running
/// program should not keep after the fit.
impl Drop for Cache<'_> {
    fn drop(&mut self) {
        rayon::broadcast(|_| with_scratch(|ws| *ws = Scratch::default()));
    }
}

/// Values of scratch the current pool's threads hold (for tests).
#[cfg(test)]
pub(crate) fn scratch_held() -> usize {
    rayon::broadcast(|_| {
        with_scratch(|ws| {
            [
                &ws.kr, &ws.t, &ws.u, &ws.v, &ws.w, &ws.out, &ws.norms, &ws.design,
            ]
            .iter()
            .map(|v| v.capacity())
            .sum::<usize>()
        })
    })
    .into_iter()
    .sum()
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
                    inorm: Vec::new(),
                    values: vec![0.0; c.len()],
                    step: Vec::new(),
                    feats: Vec::new(),
                    fnorm: Vec::new(),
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
            values_current: true,
            deferred: None,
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
                blk.inorm.resize(d.saturating_sub(1), Vec::new());
                for k in (1..d).rev() {
                    right_interface(blk, &cores[k], k, d, &mut ws.out);
                    std::mem::swap(&mut blk.iface[k - 1], &mut ws.out);
                    blk.refresh_norm(k - 1, cores[k].r0);
                }
                values_block(blk, ws, &cores[0], 0, d);
            })
        });
        self.pending = None;
        self.grams = vec![None; d.saturating_sub(1)];
        self.values_current = true;
        self.deferred = None;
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
        self.values_current = true;
        self.deferred = None;
    }

    /// After `move_right(cores, k)` with the factor `rfac` it returned (`m x r1_old`, the
    /// core was `Q rfac`): the left interface of bond `k` from the new (left-orthogonal)
    /// core `k`, the training rows' values (after an exact solve: from `Q rfac` and the old
    /// right interface of bond `k`; after a CG solve: its deferred step), and, when `stats`, the statistics of the new centre `k + 1` in the same pass.
    pub(crate) fn push_left(&mut self, cores: &[Core], k: usize, rfac: &[f64], stats: bool) {
        let d = cores.len();
        let q = &cores[k];
        let (r0, n, m) = (q.r0, q.n, q.r1);
        let r1old = rfac.len() / m;
        let next = &cores[k + 1];
        self.grams[k] = None;
        self.push_pass(
            k + 1,
            d,
            [m, next.n, next.r1],
            stats,
            |blk, ws, recompute| {
                let b = blk.len();
                forward(blk, k, &q.data, [r0, n, m], &mut ws.t);
                if recompute {
                    // V = R_k rfac^T: the old core's value at row s is newL_s . V_s.
                    times_transpose(&blk.iface[k], b, r1old, rfac, m, &mut ws.v);
                    contract_right(&ws.t, Some(&ws.v[..b * m]), b, m, &mut blk.values);
                }
                std::mem::swap(&mut blk.iface[k], &mut ws.t);
                blk.refresh_norm(k, m);
            },
        );
    }

    /// After `move_left(cores, k)` with the factor `rfac` it returned (`m x r0_old`, the
    /// core's right unfolding was `rfac^T Q^T`): the right interface of bond `k - 1` from the
    /// new (right-orthogonal) core `k`, the training rows' values (after an exact solve: from
    /// the old left interface of bond `k - 1`; after a CG solve: its deferred step), and, when
    /// `stats`, the statistics of the new centre `k - 1`.
    pub(crate) fn push_right(&mut self, cores: &[Core], k: usize, rfac: &[f64], stats: bool) {
        let d = cores.len();
        let q = &cores[k];
        let m = q.r0;
        let r0old = rfac.len() / m;
        let prev = &cores[k - 1];
        self.grams[k - 1] = None;
        self.push_pass(
            k - 1,
            d,
            [prev.r0, prev.n, m],
            stats,
            |blk, ws, recompute| {
                let b = blk.len();
                right_interface(blk, q, k, d, &mut ws.out);
                if recompute {
                    // V = L_{k-1} rfac^T: the old core's value at row s is V_s . newR_s.
                    times_transpose(&blk.iface[k - 1], b, r0old, rfac, m, &mut ws.v);
                    contract_right(&ws.out, Some(&ws.v[..b * m]), b, m, &mut blk.values);
                }
                std::mem::swap(&mut blk.iface[k - 1], &mut ws.out);
                blk.refresh_norm(k - 1, m);
            },
        );
    }

    /// One pass of a push over every block: `update` rewrites the block's moved interface
    /// and, when told to, recomputes its values (training blocks after an exact solve; after
    /// a CG solve their values are brought up to date by the deferred step instead, and the
    /// validation blocks' values wait for [`Cache::refresh_values`] at the end of the sweep);
    /// then, when `stats`, the training blocks add the statistics of the new centre (ranks
    /// and mode `dims`) in the same pass; they become [`Cache::pending`].
    fn push_pass<F>(&mut self, centre: usize, d: usize, dims: [usize; 3], stats: bool, update: F)
    where
        F: Fn(&mut Block, &mut Scratch, bool) + Sync,
    {
        let recompute = !self.values_current;
        let deferred = self.deferred.take();
        self.values_current = true;
        let [r0, n, r1] = dims;
        let len = if stats {
            stats_len(r0, r1, r0 * n * r1)
        } else {
            0
        };
        let tb = self.train_blocks;
        let skip = self.skip(centre, d);
        let parts: Vec<Vec<f64>> = self
            .blocks
            .par_chunks_mut(GROUP)
            .enumerate()
            .map(|(g, grp)| {
                let mut acc = vec![0.0; len];
                with_scratch(|ws| {
                    for (i, blk) in grp.iter_mut().enumerate() {
                        let train = g * GROUP + i < tb;
                        update(blk, ws, recompute && train);
                        if train {
                            if let Some(alpha) = deferred {
                                blk.apply_step(alpha);
                            }
                        }
                        if stats && train {
                            stats_block(blk, ws, centre, d, r0, n, r1, &mut acc, skip);
                        }
                    }
                });
                acc
            })
            .collect();
        self.pending = stats.then(|| {
            let mut v = sum_in_order(parts, len);
            self.finish_stats(centre, d, r0, r1, &mut v);
            (centre, v)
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
