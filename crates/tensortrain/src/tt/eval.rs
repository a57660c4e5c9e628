//! Evaluation at multi-indices (thesis eq. 2.6): a chain of vector-matrix products,
//! `P(i) = G_0[:, i_0, :] G_1[:, i_1, :] ... G_{d-1}[:, i_{d-1}, :]`, `2 r_{k-1} r_k` flops
//! per core.
//!
//! A batch is evaluated core by core in chunks of points: at core `k` the chunk's points are
//! grouped by `i_k` (counting sort), so each slice is loaded once per group and the kernel
//! ([`super::kernels`]) multiplies it with up to two running vectors per pass. The arithmetic
//! of each value does not depend on the grouping, the chunking or the threads.

use super::kernels::{apply, chunk_len, BatchWs, EvalKernel, Slices};
use super::TensorTrain;
use crate::error::{Error, Result};
use rayon::prelude::*;

/// Batches at least this long are split across rayon threads.
const PAR_MIN_BATCH: usize = 256;
impl TensorTrain {
    /// Value at one multi-index.
    ///
    /// # Panics
    /// If `idx.len() != ndim()` or an index is out of range; see [`TensorTrain::try_eval`].
    pub fn eval(&self, idx: &[usize]) -> f64 {
        let r = self.max_rank();
        let mut a = vec![0.0; r];
        let mut b = vec![0.0; r];
        self.eval_with(idx, &mut a, &mut b)
    }

    /// Value at one multi-index, checking the input.
    ///
    /// # Errors
    /// [`Error::Shape`] if `idx` has the wrong length or an index is out of range.
    pub fn try_eval(&self, idx: &[usize]) -> Result<f64> {
        self.check_idx(idx, 0)?;
        Ok(self.eval(idx))
    }

    /// Value at one multi-index using caller-provided scratch of length `>= max_rank()`
    /// (no allocation).
    ///
    /// # Panics
    /// On bad indices or short scratch.
    #[inline]
    pub fn eval_with(&self, idx: &[usize], a: &mut [f64], b: &mut [f64]) -> f64 {
        assert_eq!(idx.len(), self.ndim(), "multi-index length must equal ndim");
        self.eval_with_kernel(EvalKernel::detected(), idx, a, b)
    }

    /// [`TensorTrain::eval_with`] with an explicit kernel.
    ///
    /// # Panics
    /// On bad indices, short scratch, or a kernel this CPU cannot run.
    pub fn eval_with_kernel(
        &self,
        kernel: EvalKernel,
        idx: &[usize],
        a: &mut [f64],
        b: &mut [f64],
    ) -> f64 {
        assert_eq!(idx.len(), self.ndim(), "multi-index length must equal ndim");
        let (mut cur, mut nxt) = (a, b);
        cur[0] = 1.0;
        for (k, &i) in idx.iter().enumerate() {
            let c = self.core(k);
            assert!(
                i < c.n,
                "index {i} out of range for mode {k} of size {}",
                c.n
            );
            let sl = Slices::one(c.data, c.r0, c.n, c.r1, i);
            apply::<1>(kernel, &sl, cur, [0], &[[1.0; 4]], false, nxt, [0]);
            std::mem::swap(&mut cur, &mut nxt);
        }
        cur[0]
    }

    /// Values at a row-major batch of multi-indices (`idx.len() == out.len() * ndim()`),
    /// parallel over the batch for long batches. Results do not depend on the thread count.
    ///
    /// # Panics
    /// On bad shapes or indices; see [`TensorTrain::try_eval_batch`].
    pub fn eval_batch(&self, idx: &[usize], out: &mut [f64]) {
        self.eval_batch_kernel(EvalKernel::detected(), idx, out);
    }

    /// [`TensorTrain::eval_batch`] with an explicit kernel ([`EvalKernel::Scalar`] gives the
    /// same bytes on every machine).
    ///
    /// # Panics
    /// On bad shapes or indices, or a kernel this CPU cannot run.
    pub fn eval_batch_kernel(&self, kernel: EvalKernel, idx: &[usize], out: &mut [f64]) {
        let d = self.ndim();
        assert_eq!(idx.len(), out.len() * d, "batch must be len x ndim");
        assert!(kernel.is_available(), "kernel {kernel:?} not available");
        let ch = chunk_len(self.max_rank());
        if out.len() < PAR_MIN_BATCH {
            let mut ws = BatchWs::default();
            for (o, rows) in out.chunks_mut(ch).zip(idx.chunks(ch * d)) {
                self.eval_chunk(kernel, rows, o, &mut ws);
            }
        } else {
            out.par_chunks_mut(ch)
                .zip(idx.par_chunks(ch * d))
                .for_each_init(BatchWs::default, |ws, (o, rows)| {
                    self.eval_chunk(kernel, rows, o, ws)
                });
        }
    }

    /// One chunk of a batch, core by core, grouping the points by their index at each core.
    fn eval_chunk(&self, kernel: EvalKernel, rows: &[usize], out: &mut [f64], ws: &mut BatchWs) {
        let (d, m, r) = (self.ndim(), out.len(), self.max_rank());
        ws.start(m, r);
        for k in 0..d {
            let c = self.core(k);
            ws.keys.clear();
            for (p, row) in rows.chunks_exact(d).enumerate() {
                let i = row[k];
                assert!(
                    i < c.n,
                    "row {p}: index {i} out of range for mode {k} of size {}",
                    c.n
                );
                ws.keys.push(i);
            }
            apply_indices(kernel, ws, c.data, c.r0, c.n, c.r1, r);
        }
        for (p, o) in out.iter_mut().enumerate() {
            *o = ws.cur[p * r];
        }
    }

    /// Checked [`TensorTrain::eval_batch`] returning a new vector.
    ///
    /// # Errors
    /// [`Error::Shape`] if the batch length is not a multiple of `ndim()` or an index is out
    /// of range (the message names the row).
    pub fn try_eval_batch(&self, idx: &[usize]) -> Result<Vec<f64>> {
        let d = self.ndim();
        if !idx.len().is_multiple_of(d) {
            return Err(Error::shape(format!(
                "a batch of multi-indices must have a multiple of ndim = {d} entries, got {}",
                idx.len()
            )));
        }
        for (r, row) in idx.chunks_exact(d).enumerate() {
            self.check_idx(row, r)?;
        }
        let mut out = vec![0.0; idx.len() / d];
        self.eval_batch(idx, &mut out);
        Ok(out)
    }

    pub(crate) fn check_idx(&self, idx: &[usize], row: usize) -> Result<()> {
        if idx.len() != self.ndim() {
            return Err(Error::shape(format!(
                "multi-index of length {} given to a TT with ndim = {}",
                idx.len(),
                self.ndim()
            )));
        }
        for (k, (&i, &n)) in idx.iter().zip(self.modes()).enumerate() {
            if i >= n {
                return Err(Error::shape(format!(
                    "row {row}: index {i} on axis {k} is out of range 0..{n}"
                )));
            }
        }
        Ok(())
    }
}

/// Dot product with four accumulators (lets the compiler vectorize; fixed order, so it is
/// deterministic).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut s = [0.0f64; 4];
    let chunks = n / 4;
    for c in 0..chunks {
        for l in 0..4 {
            s[l] += a[4 * c + l] * b[4 * c + l];
        }
    }
    let mut tail = 0.0;
    for j in 4 * chunks..n {
        tail += a[j] * b[j];
    }
    (s[0] + s[1]) + (s[2] + s[3]) + tail
}

/// Advance the running rows of `ws` (width `r`) through one core `(r0, n, r1)`: row `p` by
/// the slice `ws.keys[p]` (set by the caller), pairing rows with the same index (one kernel
/// call for two rows). Shared by batch evaluation and batch conditioning.
pub(crate) fn apply_indices(
    kernel: EvalKernel,
    ws: &mut BatchWs,
    data: &[f64],
    r0: usize,
    n: usize,
    r1: usize,
    r: usize,
) {
    let m = ws.keys.len();
    ws.group(n);
    let (order, keys) = (&ws.order, &ws.keys);
    let (cur, nxt) = (&ws.cur, &mut ws.nxt);
    let mut q = 0;
    while q < m {
        let i = keys[order[q]];
        let sl = Slices::one(data, r0, n, r1, i);
        if q + 1 < m && keys[order[q + 1]] == i {
            let rows2 = [order[q] * r, order[q + 1] * r];
            apply::<2>(kernel, &sl, cur, rows2, &[[1.0; 4]; 2], false, nxt, rows2);
            q += 2;
        } else {
            let rows1 = [order[q] * r];
            apply::<1>(kernel, &sl, cur, rows1, &[[1.0; 4]], false, nxt, rows1);
            q += 1;
        }
    }
    std::mem::swap(&mut ws.cur, &mut ws.nxt);
}
