//! The two local solvers on the cache: exact normal equations and preconditioned CG.

use super::block::{
    adjoint_into, contract_right, forward, grow, stats_len, sum_in_order, with_scratch,
};
use super::{kernel, Cache, Kron, LocalSolve, GROUP};
use crate::error::{Error, Result};
use crate::tt::Core;
use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;

impl Cache<'_> {
    /// Solve the local problem of centre `k` with `solver` (already picked for its size),
    /// writing the new core into `cores[k]`. CG carries the training rows' values along (its
    /// last step is added by the next pass); after the exact solve the next push (or
    /// [`Cache::refresh_values`]) recomputes them. Returns the CG iterations (0 for the exact
    /// solve).
    pub(crate) fn solve(
        &mut self,
        cores: &mut [Core],
        k: usize,
        solver: LocalSolve,
        ridge: f64,
    ) -> Result<usize> {
        match solver {
            LocalSolve::Cg {
                max_iters,
                reduction,
                early,
            } => self.solve_cg(cores, k, ridge, max_iters, reduction, early),
            LocalSolve::Normal => {
                self.pending = None;
                debug_assert!(self.deferred.is_none(), "a CG step left unapplied");
                self.values_current = false;
                self.deferred = None;
                self.solve_normal(cores, k, ridge).map(|()| 0)
            }
        }
    }

    fn solve_normal(&mut self, cores: &mut [Core], k: usize, ridge: f64) -> Result<()> {
        let d = cores.len();
        let (r0, n, r1) = (cores[k].r0, cores[k].n, cores[k].r1);
        let (r0n, p) = (r0 * n, r0 * n * r1);
        // Gram (lower triangle) and right-hand side in one vector per group.
        let sums = self.reduce_train(p * p + p, |blk, ws, acc| {
            let b = blk.len();
            blk.khatri_rao(k, r0, n, &mut ws.kr);
            let a = grow(&mut ws.design, b * p);
            let right = blk.right(k, d, r1);
            for j in 0..r1 {
                for c in 0..r0n {
                    let dst = &mut a[(c + r0n * j) * b..(c + r0n * j + 1) * b];
                    let kr = &ws.kr[c * b..(c + 1) * b];
                    match right {
                        None => dst.copy_from_slice(kr),
                        Some(rr) => {
                            let r = &rr[j * b..(j + 1) * b];
                            for ((o, x), y) in dst.iter_mut().zip(kr).zip(r) {
                                *o = x * y;
                            }
                        }
                    }
                }
            }
            let am = MatRef::from_column_major_slice(a, b, p);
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
        });
        let g = super::super::als::solve_ridge(&sums[..p * p], &sums[p * p..], p, ridge)?;
        cores[k].data.copy_from_slice(&g);
        Ok(())
    }

    /// One pass over the training blocks for the CG direction `dir`, or over the groups of
    /// blocks `part` selects: each block adds the step `deferred` to its values, keeps
    /// `A dir` as its `step`, and with `adjoint` adds `A^T (A dir)` (the sum is
    /// `(A^T A) dir` transposed, `r1 x r0 n`; empty without). Returns that sum, `|A dir|^2`
    /// and the number of rows passed.
    fn direction_pass(
        &mut self,
        cores: &[Core],
        k: usize,
        dir: &[f64],
        adjoint: bool,
        deferred: Option<f64>,
        part: Part,
    ) -> (Vec<f64>, f64, usize) {
        let d = cores.len();
        let (r0, n, r1) = (cores[k].r0, cores[k].n, cores[k].r1);
        let len = if adjoint { r0 * n * r1 + 2 } else { 2 };
        let tb = self.train_blocks;
        let parts: Vec<Vec<f64>> = self.blocks[..tb]
            .par_chunks_mut(GROUP)
            .enumerate()
            .filter(|(g, _)| part.selects(*g))
            .map(|(_, grp)| {
                let mut acc = vec![0.0; len];
                with_scratch(|ws| {
                    for blk in grp {
                        if let Some(alpha) = deferred {
                            blk.apply_step(alpha);
                        }
                        let b = blk.len();
                        forward(blk, k, dir, [r0, n, r1], &mut ws.t);
                        let mut ad = std::mem::take(&mut blk.step);
                        let right = blk.right(k, d, r1);
                        contract_right(&ws.t, right, b, r1, grow(&mut ad, b));
                        if adjoint {
                            adjoint_into(blk, k, [r0, n, r1], right, &ad, &mut ws.t, &mut acc[2..]);
                        }
                        acc[0] += ad[..b].iter().map(|v| v * v).sum::<f64>();
                        acc[1] += b as f64;
                        blk.step = ad;
                    }
                });
                acc
            })
            .collect();
        let mut sum = sum_in_order(parts, len);
        let (sq, rows) = (sum[0], sum[1] as usize);
        sum.drain(..2);
        (sum, sq, rows)
    }

    fn solve_cg(
        &mut self,
        cores: &mut [Core],
        k: usize,
        ridge: f64,
        max_iters: usize,
        reduction: f64,
        early: Option<f64>,
    ) -> Result<usize> {
        let (r0, n, r1) = (cores[k].r0, cores[k].n, cores[k].r1);
        let (r0n, p) = (r0 * n, r0 * n * r1);
        let len = stats_len(r0, r1, p);
        // The Kronecker factors, the trace of A^T A and A^T (y - A x): from the push that
        // made `k` the centre, or a pass of their own.
        let mut f = match self.pending.take() {
            Some((c, v)) if c == k && v.len() == len => v,
            _ => self.stats(cores, k),
        };
        kernel::symmetrize(&mut f[..r0 * r0], r0);
        kernel::symmetrize(&mut f[r0 * r0..r0 * r0 + r1 * r1], r1);
        let (fl, rest) = f.split_at(r0 * r0);
        let (fr, rest) = rest.split_at(r1 * r1);
        let (trace, adj) = rest.split_at(1);
        let nt = self.n_train().max(1) as f64;
        let mean_diag = trace[0] / p as f64;
        let lambda = ridge * if mean_diag > 0.0 { mean_diag } else { 1.0 };
        let pre = Kron::new(fl, &self.fphi[k], fr, [r0, n, r1], 1.0 / (nt * nt), lambda)?;
        let mut xk = cores[k].data.clone();
        let mut res = super::kron::untranspose(adj, r1, r0n);
        for (r, x) in res.iter_mut().zip(&xk) {
            *r -= lambda * x;
        }
        let mut z = pre.apply(&res);
        let mut rz = dot(&res, &z);
        let rz0 = rz;
        let mut dir = z.clone();
        let mut iters = 0;
        while iters < max_iters && rz > 0.0 && rz > reduction * reduction * rz0 {
            let dd = dot(&dir, &dir);
            let deferred = self.deferred.take();
            // The last allowed step needs only its length, from
            // `dir^T (A^T A + lambda I) dir = |A dir|^2 + lambda |dir|^2` (one product pass);
            // earlier steps need `(A^T A) dir` itself for the next residual (two). With
            // `early`, a first step that leaves at most `e` of the residual norm is the last:
            // on many rows that is judged from a sample of them (`early_first_step`), and the
            // other rows then get the one-product pass only.
            let (pq, q) = if iters + 1 == max_iters {
                let (_, sq, _) = self.direction_pass(cores, k, &dir, false, deferred, Part::All);
                (sq + lambda * dd, None)
            } else if let (0, Some(e), true) = (iters, early, self.sampled_first_step()) {
                self.early_first_step(cores, k, &dir, deferred, [lambda, dd, rz, e], &pre, &res)
            } else {
                let (q, _, _) = self.direction_pass(cores, k, &dir, true, deferred, Part::All);
                let mut q = super::kron::untranspose(&q, r1, r0n);
                for (qv, dv) in q.iter_mut().zip(&dir) {
                    *qv += lambda * dv;
                }
                (dot(&dir, &q), Some(q))
            };
            if pq.is_nan() || pq <= 0.0 {
                break;
            }
            let alpha = rz / pq;
            for (x, dv) in xk.iter_mut().zip(&dir) {
                *x += alpha * dv;
            }
            // The values follow the core: `alpha A dir`, added by the next pass.
            self.deferred = Some(alpha);
            iters += 1;
            let Some(q) = q else { break };
            for (r, qv) in res.iter_mut().zip(&q) {
                *r -= alpha * qv;
            }
            z = pre.apply(&res);
            let rz_new = dot(&res, &z);
            if iters == 1 && early.is_some_and(|e| rz_new <= e * e * rz0) {
                break;
            }
            let beta = rz_new / rz;
            rz = rz_new;
            for (dv, zv) in dir.iter_mut().zip(&z) {
                *dv = zv + beta * *dv;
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

    /// Whether an early first CG step is judged from a sample of the rows: only where the
    /// sample alone has [`EARLY_SAMPLE_MIN_GROUPS`] groups of blocks.
    fn sampled_first_step(&self) -> bool {
        self.train_blocks.div_ceil(GROUP) >= EARLY_SAMPLE_EVERY * EARLY_SAMPLE_MIN_GROUPS
    }

    /// The first step of an early-ending CG solve on many rows: `(A^T A) dir` over the
    /// sample of rows [`Part::Sample`], scaled to all rows, gives the step length and the
    /// residual after the step; where that leaves at most `e` of the residual norm, the
    /// other rows get the one-product pass (`|A dir|^2`, for the exact step length) and the
    /// solve ends; otherwise they get the two-product pass and CG goes on with the exact
    /// `(A^T A) dir`. Returns `dir^T (A^T A + lambda I) dir` and, when CG goes on,
    /// `(A^T A + lambda I) dir`. The array is `[lambda, |dir|^2, rz, e]`.
    #[allow(clippy::too_many_arguments)]
    fn early_first_step(
        &mut self,
        cores: &[Core],
        k: usize,
        dir: &[f64],
        deferred: Option<f64>,
        [lambda, dd, rz, e]: [f64; 4],
        pre: &Kron,
        res: &[f64],
    ) -> (f64, Option<Vec<f64>>) {
        let (r0, n, r1) = (cores[k].r0, cores[k].n, cores[k].r1);
        let r0n = r0 * n;
        let (qs, sqs, rows) = self.direction_pass(cores, k, dir, true, deferred, Part::Sample);
        let scale = self.n_train() as f64 / rows.max(1) as f64;
        let alpha = rz / (scale * sqs + lambda * dd);
        let qs = super::kron::untranspose(&qs, r1, r0n);
        let after: Vec<f64> = res
            .iter()
            .zip(&qs)
            .zip(dir)
            .map(|((r, q), dv)| r - alpha * (scale * q + lambda * dv))
            .collect();
        let rz_after = dot(&after, &pre.apply(&after));
        #[cfg(test)]
        SAMPLED_FIRST_STEPS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        if rz_after <= e * e * rz {
            let (_, sqr, _) = self.direction_pass(cores, k, dir, false, deferred, Part::Rest);
            return (sqs + sqr + lambda * dd, None);
        }
        let (qr, _, _) = self.direction_pass(cores, k, dir, true, deferred, Part::Rest);
        let qr = super::kron::untranspose(&qr, r1, r0n);
        let q: Vec<f64> = qs
            .iter()
            .zip(&qr)
            .zip(dir)
            .map(|((a, b), dv)| a + b + lambda * dv)
            .collect();
        (dot(dir, &q), Some(q))
    }
}

/// First CG steps judged from a sample of the rows, over the process (for tests).
#[cfg(test)]
pub(crate) static SAMPLED_FIRST_STEPS: std::sync::atomic::AtomicUsize =
    std::sync::atomic::AtomicUsize::new(0);

/// Every this many groups of blocks one is in the sample that judges an early first CG step.
const EARLY_SAMPLE_EVERY: usize = 8;
/// Fewest groups in that sample (16 groups of 4 blocks: 65536 rows); with fewer rows the
/// first step is judged on all of them.
const EARLY_SAMPLE_MIN_GROUPS: usize = 16;

/// Which groups of training blocks a pass visits.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Part {
    All,
    /// Every [`EARLY_SAMPLE_EVERY`]-th group.
    Sample,
    /// The others.
    Rest,
}

impl Part {
    fn selects(self, group: usize) -> bool {
        match self {
            Part::All => true,
            Part::Sample => group.is_multiple_of(EARLY_SAMPLE_EVERY),
            Part::Rest => !group.is_multiple_of(EARLY_SAMPLE_EVERY),
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
