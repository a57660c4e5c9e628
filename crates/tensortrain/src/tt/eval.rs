//! Evaluation at multi-indices (thesis eq. 2.6): a chain of vector-matrix products.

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
        let (mut cur, mut nxt) = (a, b);
        cur[0] = 1.0;
        for (k, &i) in idx.iter().enumerate() {
            let c = self.core(k);
            assert!(i < c.n, "index {i} out of range for mode {k} of size {}", c.n);
            let v = &cur[..c.r0];
            for (bb, o) in nxt[..c.r1].iter_mut().enumerate() {
                let off = c.r0 * (i + c.n * bb);
                let col = &c.data[off..off + c.r0];
                *o = dot(v, col);
            }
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
        let d = self.ndim();
        assert_eq!(idx.len(), out.len() * d, "batch must be len x ndim");
        let r = self.max_rank();
        if out.len() < PAR_MIN_BATCH {
            let mut a = vec![0.0; r];
            let mut b = vec![0.0; r];
            for (row, o) in idx.chunks_exact(d).zip(out.iter_mut()) {
                *o = self.eval_with(row, &mut a, &mut b);
            }
        } else {
            out.par_chunks_mut(PAR_MIN_BATCH / 4)
                .zip(idx.par_chunks(PAR_MIN_BATCH / 4 * d))
                .for_each_init(
                    || (vec![0.0; r], vec![0.0; r]),
                    |(a, b), (o, rows)| {
                        for (row, v) in rows.chunks_exact(d).zip(o.iter_mut()) {
                            *v = self.eval_with(row, a, b);
                        }
                    },
                );
        }
    }

    /// Checked [`TensorTrain::eval_batch`] returning a new vector.
    ///
    /// # Errors
    /// [`Error::Shape`] if the batch length is not a multiple of `ndim()` or an index is out
    /// of range (the message names the row).
    pub fn try_eval_batch(&self, idx: &[usize]) -> Result<Vec<f64>> {
        let d = self.ndim();
        if idx.len() % d != 0 {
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
