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
//! - `values` (`B`): the model at the block's rows (kept current through the solves; recomputed
//!   exactly at the end of every sweep);
//! - `feats[j]` (`B x n_j`): the features of every axis, computed once;
//! - for the centre core `k` (loaded by [`Cache::load`]): the Khatri-Rao block `kr[s, a + r_{k-1} i] = L[s, a] phi[s, i]`
//!   (`B x r_{k-1} n_k`). With the core as the `r_{k-1} n_k x r_k` matrix `G` (its
//!   column-major layout, [`crate::tt`]), the model at the rows is
//!   `A g = rowsum((kr G) .* R)` and the adjoint is `A^T w = kr^T (w .* R)`: two GEMMs of
//!   `2 B P` flops.
//!
//! # Preconditioner
//! `A^T A = sum_s (L_s L_s^T) (x) (phi_s phi_s^T) (x) (R_s R_s^T)` (Kronecker products in the
//! core's index order). When the left part, the variable `x_k` and the right part of a sample
//! are independent (uniform or product-distributed data), its expectation factorizes:
//! `A^T A ~ F_L (x) F_phi (x) F_R / N^2` with `F_L = sum_s L_s L_s^T` and so on. The
//! preconditioner `M = F_L (x) F_phi (x) F_R / N^2 + lambda I` is inverted exactly through the
//! eigendecompositions of the three small factors. For such data `M` differs from `A^T A` by
//! the sampling noise (`O(sqrt(P / N))` relative), so one CG step from the warm start (the
//! current core) already solves the local problem to that order; for correlated data it is a
//! poorer but still positive-definite preconditioner and CG takes more steps.

use super::local::Featurizer;
use crate::error::{Error, Result};
use crate::tt::Core;
use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::{Accum, Mat, MatMut, MatRef, Par, Side};
use rayon::prelude::*;

/// Rows per block: large enough for the GEMMs to run at speed, small enough that the
/// block's scratch (`B (r n + r)` values) stays in cache.
pub(crate) const BLOCK: usize = 1024;
/// Blocks per group of the parallel reductions.
const GROUP: usize = 4;

/// How the local least-squares problems of a regression are solved.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum LocalSolver {
    /// Exact normal equations (Cholesky) for small local problems, preconditioned conjugate
    /// gradients for large ones (`P = r_{k-1} n_k r_k > `[`AUTO_CG_MIN_WEIGHTS`]).
    #[default]
    Auto,
    /// Exact: form `A^T A` (`N P^2` flops) and factor it.
    Normal,
    /// Matrix-free preconditioned conjugate gradients on the normal equations from the
    /// current core: at most `max_iters` iterations (`4 N P` flops each), stopping when the
    /// preconditioned residual norm has dropped by `reduction` relative to the first one.
    Cg {
        /// Most iterations per local problem (>= 1).
        max_iters: usize,
        /// Relative reduction of the preconditioned residual norm that ends a local solve,
        /// in `(0, 1)`.
        reduction: f64,
    },
}

/// [`LocalSolver::Auto`] uses CG above this many weights in the local problem.
pub const AUTO_CG_MIN_WEIGHTS: usize = 128;
/// Default iteration cap of the CG local solver.
pub const DEFAULT_CG_MAX_ITERS: usize = 25;
/// Default residual reduction of the CG local solver: each local solve gets the residual
/// 20 times smaller than at its warm start (an inexact-Newton forcing term; the sweeps keep
/// converging to the exact ALS fixed point, each local error being a fraction of the
/// distance that remains).
pub const DEFAULT_CG_REDUCTION: f64 = 0.05;

impl LocalSolver {
    /// CG with the default cap and reduction.
    pub fn cg() -> Self {
        LocalSolver::Cg {
            max_iters: DEFAULT_CG_MAX_ITERS,
            reduction: DEFAULT_CG_REDUCTION,
        }
    }

    /// The solver for a local problem of `p` weights.
    pub(crate) fn pick(self, p: usize) -> LocalSolver {
        match self {
            LocalSolver::Auto if p > AUTO_CG_MIN_WEIGHTS => LocalSolver::cg(),
            LocalSolver::Auto => LocalSolver::Normal,
            s => s,
        }
    }

    /// Check the CG fields.
    pub(crate) fn validate(&self) -> Result<()> {
        if let LocalSolver::Cg {
            max_iters,
            reduction,
        } = *self
        {
            if max_iters == 0 {
                return Err(Error::param("solver", "CG needs at least one iteration"));
            }
            if !(reduction > 0.0 && reduction < 1.0) {
                return Err(Error::param(
                    "solver",
                    format!("the CG residual reduction must be in (0, 1), got {reduction}"),
                ));
            }
        }
        Ok(())
    }
}

/// One block of rows (see the module docs).
struct Block {
    rows: Vec<usize>,
    y: Vec<f64>,
    iface: Vec<Vec<f64>>,
    values: Vec<f64>,
    feats: Vec<Vec<f64>>,
    kr: Vec<f64>,
    t: Vec<f64>,
    ap: Vec<f64>,
    w: Vec<f64>,
    tmp: Vec<f64>,
    /// The design block `B x P` of the exact solver.
    design: Vec<f64>,
}

impl Block {
    fn len(&self) -> usize {
        self.rows.len()
    }

    /// Features of every axis into `feats` (`B x n_j` each).
    fn features(&mut self, feat: &Featurizer, x: &[f64]) {
        let (b, d) = (self.len(), feat.ndim());
        self.w.resize(feat.nmax, 0.0);
        self.tmp.resize(feat.nmax, 0.0);
        self.feats = (0..d)
            .map(|k| {
                let n = feat.len(k);
                let mut phi = vec![0.0; b * n];
                for (s, &r) in self.rows.iter().enumerate() {
                    feat.eval(k, x[r * d + k], &mut self.w, &mut self.tmp);
                    for i in 0..n {
                        phi[s + b * i] = self.w[i];
                    }
                }
                phi
            })
            .collect();
    }

    /// `kr = L .* phi` for centre `k` (`L` = ones at `k = 0`).
    fn khatri_rao(&mut self, k: usize, r0: usize, n: usize) {
        let b = self.len();
        self.kr.resize(b * r0 * n, 0.0);
        for i in 0..n {
            let ph = &self.feats[k][i * b..(i + 1) * b];
            for a in 0..r0 {
                let dst = &mut self.kr[(a + r0 * i) * b..(a + r0 * i + 1) * b];
                if k == 0 {
                    dst.copy_from_slice(ph);
                } else {
                    let l = &self.iface[k - 1][a * b..(a + 1) * b];
                    for s in 0..b {
                        dst[s] = l[s] * ph[s];
                    }
                }
            }
        }
    }

    /// `out[s] = (A g)[s]` for the core `g` (`r0 n x r1` column-major) at centre `k`.
    fn apply(&mut self, k: usize, d: usize, g: &[f64], r0n: usize, r1: usize, out: Apply) {
        let b = self.len();
        self.t.resize(b * r1, 0.0);
        // T^T = G^T kr^T (`r1 x B`, the r1 values of a row together): the faster orientation
        // of this skinny product in faer.
        matmul(
            MatMut::from_column_major_slice_mut(&mut self.t, r1, b),
            Accum::Replace,
            MatRef::from_column_major_slice(g, r0n, r1).transpose(),
            MatRef::from_column_major_slice(&self.kr, b, r0n).transpose(),
            1.0,
            Par::Seq,
        );
        let dst = match out {
            Apply::Values => &mut self.values,
            Apply::Direction => {
                self.ap.resize(b, 0.0);
                &mut self.ap
            }
        };
        if k + 1 == d {
            dst.copy_from_slice(&self.t[..b]);
        } else {
            let rr = &self.iface[k];
            for (s, (o, t)) in dst.iter_mut().zip(self.t.chunks_exact(r1)).enumerate() {
                let mut acc = 0.0;
                for (j, tv) in t.iter().enumerate() {
                    acc += tv * rr[s + b * j];
                }
                *o = acc;
            }
        }
    }

    /// `acc += (kr^T (w .* R))^T`, an `r1 x r0 n` column-major matrix (the transpose of the
    /// core's layout), `w` the residual or `A dir`.
    fn adjoint(&mut self, k: usize, d: usize, r0n: usize, r1: usize, w: Weight, acc: &mut [f64]) {
        let b = self.len();
        self.t.resize(b * r1, 0.0);
        let w: &[f64] = match w {
            Weight::Residual => {
                if self.w.len() < b {
                    self.w.resize(b, 0.0);
                }
                for ((o, y), v) in self.w.iter_mut().zip(&self.y).zip(&self.values) {
                    *o = y - v;
                }
                &self.w[..b]
            }
            Weight::Direction => &self.ap[..b],
        };
        if k + 1 == d {
            self.t[..b].copy_from_slice(w);
        } else {
            for j in 0..r1 {
                let r = &self.iface[k][j * b..(j + 1) * b];
                for ((t, wv), rv) in self.t[j * b..(j + 1) * b].iter_mut().zip(w).zip(r) {
                    *t = wv * rv;
                }
            }
        }
        // Into the transposed layout (`r1 x r0 n`, see [`Cache::solve_cg`]): the faster
        // orientation of this product in faer.
        matmul(
            MatMut::from_column_major_slice_mut(acc, r1, r0n),
            Accum::Add,
            MatRef::from_column_major_slice(&self.t, b, r1).transpose(),
            MatRef::from_column_major_slice(&self.kr, b, r0n),
            1.0,
            Par::Seq,
        );
    }
}

#[derive(Clone, Copy)]
enum Apply {
    Values,
    Direction,
}

#[derive(Clone, Copy)]
enum Weight {
    Residual,
    Direction,
}

/// The cache of one regression (see the module docs).
pub(crate) struct Cache<'a> {
    feat: &'a Featurizer,
    x: &'a [f64],
    blocks: Vec<Block>,
    /// Blocks `0..train_blocks` hold training rows, the rest validation rows.
    train_blocks: usize,
    /// The axis whose features and Khatri-Rao block are loaded (`None` after a rebuild).
    loaded: Option<usize>,
}

/// Bytes of the cache for `rows` rows: the interfaces of the bonds (ranks `bonds`), the
/// features of axes of sizes `modes`, and the per-block scratch.
pub(crate) fn cache_bytes(rows: usize, bonds: &[usize], modes: &[usize]) -> usize {
    let rmax = bonds.iter().copied().max().unwrap_or(1);
    let nmax = modes.iter().copied().max().unwrap_or(1);
    let per_row = bonds.iter().sum::<usize>() + modes.iter().sum::<usize>() + 4 + rmax;
    let scratch = BLOCK * (rmax * nmax * (rmax + 1) + 2 * rmax) * rayon::current_num_threads();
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
                    kr: Vec::new(),
                    t: Vec::new(),
                    ap: Vec::new(),
                    w: Vec::new(),
                    tmp: Vec::new(),
                    design: Vec::new(),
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
            loaded: None,
        };
        cache.rebuild(cores);
        cache
    }

    /// Recompute every right interface and the values for the centre at core 0 (after the
    /// cores changed wholesale: the start, a rank growth).
    pub(crate) fn rebuild(&mut self, cores: &[Core]) {
        let d = cores.len();
        let (feat, x) = (self.feat, self.x);
        self.blocks.par_iter_mut().for_each(|blk| {
            if blk.feats.len() != d {
                blk.features(feat, x);
            }
            blk.iface.resize(d.saturating_sub(1), Vec::new());
            for k in (1..d).rev() {
                right_update(blk, cores, k, d);
            }
            let c = &cores[0];
            blk.khatri_rao(0, c.r0, c.n);
            blk.apply(0, d, &c.data, c.r0 * c.n, c.r1, Apply::Values);
        });
        self.loaded = Some(0);
    }

    /// Load features and Khatri-Rao blocks of centre `k` (left interfaces up to `k - 1`
    /// must be current).
    pub(crate) fn load(&mut self, cores: &[Core], k: usize) {
        if self.loaded == Some(k) {
            return;
        }
        let c = &cores[k];
        self.blocks.par_iter_mut().for_each(|blk| {
            blk.khatri_rao(k, c.r0, c.n);
        });
        self.loaded = Some(k);
    }

    /// After `move_right(cores, k)`: the left interface of bond `k` from the new
    /// (left-orthogonal) core `k`; the centre becomes `k + 1`.
    pub(crate) fn push_left(&mut self, cores: &[Core], k: usize) {
        self.load(cores, k);
        let c = &cores[k];
        self.blocks.par_iter_mut().for_each(|blk| {
            let b = blk.len();
            // T^T = Q^T kr^T (the faster orientation), then transposed into the interface.
            blk.t.resize(b * c.r1, 0.0);
            matmul(
                MatMut::from_column_major_slice_mut(&mut blk.t, c.r1, b),
                Accum::Replace,
                MatRef::from_column_major_slice(&c.data, c.r0 * c.n, c.r1).transpose(),
                MatRef::from_column_major_slice(&blk.kr, b, c.r0 * c.n).transpose(),
                1.0,
                Par::Seq,
            );
            let next = &mut blk.iface[k];
            next.resize(b * c.r1, 0.0);
            for (s, t) in blk.t.chunks_exact(c.r1).enumerate() {
                for (j, v) in t.iter().enumerate() {
                    next[s + b * j] = *v;
                }
            }
        });
        self.loaded = None;
    }

    /// After `move_left(cores, k)`: the right interface of bond `k - 1` from the new
    /// (right-orthogonal) core `k`; the centre becomes `k - 1`.
    pub(crate) fn push_right(&mut self, cores: &[Core], k: usize) {
        let d = cores.len();
        self.blocks.par_iter_mut().for_each(|blk| {
            right_update(blk, cores, k, d);
        });
        self.loaded = None;
    }

    /// Recompute the values at every row from the centre core `k` (exact; training and
    /// validation blocks).
    pub(crate) fn refresh_values(&mut self, cores: &[Core], k: usize) {
        self.load(cores, k);
        let d = cores.len();
        let c = &cores[k];
        self.blocks.par_iter_mut().for_each(|blk| {
            blk.apply(k, d, &c.data, c.r0 * c.n, c.r1, Apply::Values);
        });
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

    /// Sum over the training blocks of the vectors of length `len` that `f` adds into:
    /// groups of [`GROUP`] consecutive blocks run in parallel, each summing in block
    /// order, and the group sums are added in group order (the same bytes on any number
    /// of threads).
    fn reduce<F>(&mut self, len: usize, f: F) -> Vec<f64>
    where
        F: Fn(&mut Block, &mut [f64]) + Sync,
    {
        let parts: Vec<Vec<f64>> = self.blocks[..self.train_blocks]
            .par_chunks_mut(GROUP)
            .map(|grp| {
                let mut acc = vec![0.0; len];
                for blk in grp {
                    f(blk, &mut acc);
                }
                acc
            })
            .collect();
        let mut out = vec![0.0; len];
        for p in parts {
            for (o, v) in out.iter_mut().zip(&p) {
                *o += v;
            }
        }
        out
    }

    /// Solve the local problem of centre `k` with `solver` (already picked for its size),
    /// writing the new core into `cores[k]` and keeping the values current. Returns the CG
    /// iterations (0 for the exact solve).
    pub(crate) fn solve(
        &mut self,
        cores: &mut [Core],
        k: usize,
        solver: LocalSolver,
        ridge: f64,
    ) -> Result<usize> {
        self.load(cores, k);
        match solver {
            LocalSolver::Cg {
                max_iters,
                reduction,
            } => self.solve_cg(cores, k, ridge, max_iters, reduction),
            _ => self.solve_normal(cores, k, ridge).map(|()| 0),
        }
    }

    fn solve_normal(&mut self, cores: &mut [Core], k: usize, ridge: f64) -> Result<()> {
        let d = cores.len();
        let (r0, n, r1) = (cores[k].r0, cores[k].n, cores[k].r1);
        let (r0n, p) = (r0 * n, r0 * n * r1);
        // Gram (lower triangle) and right-hand side in one vector per block.
        let sums = self.reduce(p * p + p, |blk, acc| {
            let b = blk.len();
            let mut a = std::mem::take(&mut blk.design);
            a.resize(b * p, 0.0);
            for j in 0..r1 {
                for c in 0..r0n {
                    let dst = &mut a[(c + r0n * j) * b..(c + r0n * j + 1) * b];
                    let kr = &blk.kr[c * b..(c + 1) * b];
                    if k + 1 == d {
                        dst.copy_from_slice(kr);
                    } else {
                        let r = &blk.iface[k][j * b..(j + 1) * b];
                        for s in 0..b {
                            dst[s] = kr[s] * r[s];
                        }
                    }
                }
            }
            let am = MatRef::from_column_major_slice(&a, b, p);
            let (gram, rhs) = acc.split_at_mut(p * p);
            triangular::matmul(
                MatMut::from_column_major_slice_mut(gram, p, p),
                BlockStructure::TriangularLower,
                Accum::Add,
                am.transpose(),
                BlockStructure::Rectangular,
                am,
                BlockStructure::Rectangular,
                1.0,
                Par::Seq,
            );
            matmul(
                MatMut::from_column_major_slice_mut(rhs, p, 1),
                Accum::Add,
                am.transpose(),
                MatRef::from_column_major_slice(&blk.y, b, 1),
                1.0,
                Par::Seq,
            );
            blk.design = a;
        });
        let g = super::als::solve_ridge(&sums[..p * p], &sums[p * p..], p, ridge)?;
        cores[k].data.copy_from_slice(&g);
        let c = &cores[k];
        self.blocks.par_iter_mut().for_each(|blk| {
            blk.apply(k, d, &c.data, r0n, r1, Apply::Values);
        });
        Ok(())
    }

    fn solve_cg(
        &mut self,
        cores: &mut [Core],
        k: usize,
        ridge: f64,
        max_iters: usize,
        reduction: f64,
    ) -> Result<usize> {
        let d = cores.len();
        let (r0, n, r1) = (cores[k].r0, cores[k].n, cores[k].r1);
        let (r0n, p) = (r0 * n, r0 * n * r1);
        // One pass: the Kronecker factors F_L, F_phi, F_R, the mean diagonal of A^T A, and
        // A^T (y - A x) (the values are A x).
        let sizes = r0 * r0 + n * n + r1 * r1 + 1;
        let f = self.reduce(sizes + p, |blk, acc| {
            let b = blk.len();
            let (fl, rest) = acc.split_at_mut(r0 * r0);
            let (fp, rest) = rest.split_at_mut(n * n);
            let (fr, rest) = rest.split_at_mut(r1 * r1);
            let (diag, res) = rest.split_at_mut(1);
            let phi = &blk.feats[k];
            if k == 0 {
                fl[0] += b as f64;
            } else {
                gram_into(&blk.iface[k - 1], b, r0, fl);
            }
            gram_into(phi, b, n, fp);
            if k + 1 == d {
                fr[0] += b as f64;
            } else {
                gram_into(&blk.iface[k], b, r1, fr);
            }
            // |L_s|^2 |phi_s|^2 |R_s|^2, column by column (into the scratch `ap`).
            let mut norms = std::mem::take(&mut blk.ap);
            norms.clear();
            norms.resize(b, 0.0);
            col_sq_into(phi, b, n, &mut norms);
            let mut other = std::mem::take(&mut blk.tmp);
            for m in [k.checked_sub(1), (k + 1 < d).then_some(k)]
                .into_iter()
                .flatten()
            {
                let w = if m + 1 == k { r0 } else { r1 };
                other.clear();
                other.resize(b, 0.0);
                col_sq_into(&blk.iface[m], b, w, &mut other);
                for (t, o) in norms.iter_mut().zip(&other) {
                    *t *= o;
                }
            }
            diag[0] += norms.iter().sum::<f64>();
            blk.ap = norms;
            blk.tmp = other;
            blk.adjoint(k, d, r0n, r1, Weight::Residual, res);
        });
        let nt = self.n_train().max(1) as f64;
        let mean_diag = f[sizes - 1] / p as f64;
        let lambda = ridge * if mean_diag > 0.0 { mean_diag } else { 1.0 };
        let pre = Kron::new(
            &f[..r0 * r0],
            &f[r0 * r0..r0 * r0 + n * n],
            &f[r0 * r0 + n * n..sizes - 1],
            [r0, n, r1],
            1.0 / (nt * nt),
            lambda,
        )?;
        let mut xk = cores[k].data.clone();
        let mut res = untranspose(&f[sizes..], r1, r0n);
        for (r, x) in res.iter_mut().zip(&xk) {
            *r -= lambda * x;
        }
        let mut z = pre.apply(&res);
        let mut rz = dot(&res, &z);
        let rz0 = rz;
        let mut dir = z.clone();
        let mut iters = 0;
        while iters < max_iters && rz > 0.0 && rz > reduction * reduction * rz0 {
            // q = (A^T A + lambda I) dir; the blocks keep A dir for the values.
            let qt = self.reduce(p, |blk, acc| {
                blk.apply(k, d, &dir, r0n, r1, Apply::Direction);
                blk.adjoint(k, d, r0n, r1, Weight::Direction, acc);
            });
            let mut q = untranspose(&qt, r1, r0n);
            for (qv, dv) in q.iter_mut().zip(&dir) {
                *qv += lambda * dv;
            }
            let pq = dot(&dir, &q);
            if pq.is_nan() || pq <= 0.0 {
                break;
            }
            let alpha = rz / pq;
            for i in 0..p {
                xk[i] += alpha * dir[i];
                res[i] -= alpha * q[i];
            }
            self.blocks[..self.train_blocks]
                .par_iter_mut()
                .for_each(|blk| {
                    for (v, a) in blk.values.iter_mut().zip(&blk.ap) {
                        *v += alpha * a;
                    }
                });
            iters += 1;
            z = pre.apply(&res);
            let rz_new = dot(&res, &z);
            let beta = rz_new / rz;
            rz = rz_new;
            for i in 0..p {
                dir[i] = z[i] + beta * dir[i];
            }
        }
        if xk.iter().any(|v| !v.is_finite()) {
            return Err(Error::Linalg(format!(
                "conjugate gradients on the {p}-weight local problem of core {k} diverged; \
                 use the exact solver (LocalSolver::Normal) or a positive ridge"
            )));
        }
        cores[k].data.copy_from_slice(&xk);
        Ok(iters)
    }
}

/// The right interface of bond `k - 1` from core `k`, the features of axis `k` and the right
/// interface of bond `k` (ones at `k = d - 1`).
fn right_update(blk: &mut Block, cores: &[Core], k: usize, d: usize) {
    let b = blk.len();
    let c = &cores[k];
    let r0n = c.r0 * c.n;
    // U = R G^T: B x (r0 n).
    let mut u = std::mem::take(&mut blk.kr);
    u.resize(b * r0n, 0.0);
    if k + 1 == d {
        for col in 0..r0n {
            u[col * b..(col + 1) * b].fill(c.data[col]);
        }
    } else {
        matmul(
            MatMut::from_column_major_slice_mut(&mut u, b, r0n),
            Accum::Replace,
            MatRef::from_column_major_slice(&blk.iface[k], b, c.r1),
            MatRef::from_column_major_slice(&c.data, r0n, c.r1).transpose(),
            1.0,
            Par::Seq,
        );
    }
    let mut next = std::mem::take(&mut blk.iface[k - 1]);
    next.clear();
    next.resize(b * c.r0, 0.0);
    for i in 0..c.n {
        let ph = &blk.feats[k][i * b..(i + 1) * b];
        for a in 0..c.r0 {
            let src = &u[(a + c.r0 * i) * b..(a + c.r0 * i + 1) * b];
            let dst = &mut next[a * b..(a + 1) * b];
            for s in 0..b {
                dst[s] += src[s] * ph[s];
            }
        }
    }
    blk.iface[k - 1] = next;
    blk.kr = u;
}

/// `out[s] += sum_j m[s, j]^2` for the `b x w` column-major block `m`.
fn col_sq_into(m: &[f64], b: usize, w: usize, out: &mut [f64]) {
    for j in 0..w {
        for (o, v) in out.iter_mut().zip(&m[j * b..(j + 1) * b]) {
            *o += v * v;
        }
    }
}

/// `acc += M^T M` for the `b x w` column-major block `m` (full `w x w`).
fn gram_into(m: &[f64], b: usize, w: usize, acc: &mut [f64]) {
    matmul(
        MatMut::from_column_major_slice_mut(acc, w, w),
        Accum::Add,
        MatRef::from_column_major_slice(&m[..b * w], b, w).transpose(),
        MatRef::from_column_major_slice(&m[..b * w], b, w),
        1.0,
        Par::Seq,
    );
}

/// The `m x n` column-major `a` as its `n x m` transpose (column-major).
fn untranspose(a: &[f64], m: usize, n: usize) -> Vec<f64> {
    let mut out = vec![0.0; m * n];
    for j in 0..n {
        for i in 0..m {
            out[j + n * i] = a[i + m * j];
        }
    }
    out
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `(scale F_L (x) F_phi (x) F_R + lambda I)^{-1}` through the factors' eigendecompositions.
pub(crate) struct Kron {
    dims: [usize; 3],
    /// Eigenvectors, column-major `m x m`, per mode.
    u: [Vec<f64>; 3],
    /// `1 / (scale l_a m_i r_b + lambda)` in the core's index order.
    inv: Vec<f64>,
}

impl Kron {
    pub(crate) fn new(
        fl: &[f64],
        fp: &[f64],
        fr: &[f64],
        dims: [usize; 3],
        scale: f64,
        lambda: f64,
    ) -> Result<Kron> {
        let mut u: [Vec<f64>; 3] = Default::default();
        let mut ev: [Vec<f64>; 3] = Default::default();
        for (m, f) in [fl, fp, fr].into_iter().enumerate() {
            let w = dims[m];
            let mat = Mat::<f64>::from_fn(w, w, |i, j| f[i + w * j]);
            let e = mat.self_adjoint_eigen(Side::Lower).map_err(|e| {
                Error::Linalg(format!(
                    "eigendecomposition of a preconditioner factor: {e:?}"
                ))
            })?;
            u[m] = (0..w * w).map(|t| e.U()[(t % w, t / w)]).collect();
            ev[m] = (0..w).map(|i| e.S()[i].max(0.0)).collect();
        }
        crate::linalg::clear_avx_upper();
        let [r0, n, r1] = dims;
        let mut inv = vec![0.0; r0 * n * r1];
        let top = ev
            .iter()
            .map(|e| e.iter().cloned().fold(0.0, f64::max))
            .product::<f64>()
            * scale;
        // Guard a zero direction (an unused basis function, a zero interface column):
        // eigenvalues below 1e-14 of the largest count as 1e-14 of it.
        let floor = (top * 1e-14).max(f64::MIN_POSITIVE);
        for b in 0..r1 {
            for i in 0..n {
                for a in 0..r0 {
                    let v = scale * ev[0][a] * ev[1][i] * ev[2][b] + lambda;
                    inv[a + r0 * (i + n * b)] = 1.0 / v.max(floor);
                }
            }
        }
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
