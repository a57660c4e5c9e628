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

    /// One pass over the training blocks for the CG direction `dir`: each block adds the
    /// deferred step to its values, keeps `A dir` as its `step`, and adds either
    /// `A^T (A dir)` (`adjoint`; the sum is `(A^T A) dir` transposed, `r1 x r0 n`) or
    /// `|A dir|^2` (a vector of one).
    fn direction_pass(&mut self, cores: &[Core], k: usize, dir: &[f64], adjoint: bool) -> Vec<f64> {
        let d = cores.len();
        let (r0, n, r1) = (cores[k].r0, cores[k].n, cores[k].r1);
        let len = if adjoint { r0 * n * r1 } else { 1 };
        let deferred = self.deferred.take();
        let tb = self.train_blocks;
        let parts: Vec<Vec<f64>> = self.blocks[..tb]
            .par_chunks_mut(GROUP)
            .map(|grp| {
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
                            adjoint_into(blk, k, [r0, n, r1], right, &ad, &mut ws.t, &mut acc);
                        } else {
                            acc[0] += ad[..b].iter().map(|v| v * v).sum::<f64>();
                        }
                        blk.step = ad;
                    }
                });
                acc
            })
            .collect();
        sum_in_order(parts, len)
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
            // The last allowed step needs only its length, from
            // `dir^T (A^T A + lambda I) dir = |A dir|^2 + lambda |dir|^2` (one product pass);
            // earlier steps need `(A^T A) dir` itself for the next residual (two).
            // With `early`, a first iteration that left at most `e` of the residual norm
            // makes the second one the last.
            let early_end = iters == 1 && early.is_some_and(|e| rz <= e * e * rz0);
            let last = iters + 1 == max_iters || early_end;
            let (pq, q) = if last {
                (
                    self.direction_pass(cores, k, &dir, false)[0] + lambda * dd,
                    None,
                )
            } else {
                let mut q =
                    super::kron::untranspose(&self.direction_pass(cores, k, &dir, true), r1, r0n);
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
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
