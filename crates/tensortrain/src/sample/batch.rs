//! [`ConditionedBatch`]: one TT conditioned on many rows of values, sharing the free cores.
//!
//! # Layout
//! With free axes `f_0 < ... < f_{m-1}`, a row's conditioned TT is
//!
//! ```text
//! T_l[y] = pre_l G_{f_0}[:, y_0, :] M_{l,0} G_{f_1}[:, y_1, :] ... G_{f_{m-1}}[:, y_{m-1}, :] suf_l
//! ```
//!
//! - `pre_l` (length `r_{f_0}`): the product of the interpolated slices of the leading run of
//!   fixed axes (`[1]` when axis 0 is free); all rows form a `rows x r` row-major matrix;
//! - `suf_l` (length `r_{f_{m-1}+1}`): the product of the trailing run, an `r x rows`
//!   column-major matrix (same memory: one contiguous vector per row);
//! - `M_{l,j}` (`r_in x r_out`, column-major): the product of the run of fixed axes between
//!   free axes `f_j` and `f_{j+1}` (identity, not stored, when they are neighbours); all rows
//!   form a `rows x (r_in r_out)` block.
//!
//! Building costs `O(rows (L r^2 + I r^3))` for `L` fixed axes in leading and trailing runs
//! and `I` in interior runs; evaluating one free multi-index per row costs
//! `O(rows m r^2)` (plus `r_in r_out` per interior run), in parallel over rows.

use super::condition::{check_domain, check_fixed_axes, stencil_at};
use crate::domain::{Domain, InterpWeights};
use crate::error::{Error, Result};
use crate::tt::kernels::{apply, Slices};
use crate::tt::{Core, EvalKernel, TensorTrain, MAX_FULL_ENTRIES};
use crate::Interp;
use rayon::prelude::*;

/// Rows per parallel task.
const ROW_CHUNK: usize = 256;

/// A run of fixed axes between two free ones, for all rows.
#[derive(Clone, Debug)]
struct Block {
    r_in: usize,
    r_out: usize,
    /// `rows x (r_in r_out)`: row `l`'s column-major `r_in x r_out` matrix at `l r_in r_out`.
    data: Vec<f64>,
}

/// A TT conditioned on a batch of values of the same axes (see the module docs).
#[derive(Clone, Debug)]
pub struct ConditionedBatch {
    rows: usize,
    free: Vec<usize>,
    cores: Vec<Core>,
    domain: Domain,
    /// `(r, rows x r row-major)`, absent when axis 0 is free.
    prefix: Option<(usize, Vec<f64>)>,
    /// `gaps[j]`: the run between free axes `j` and `j + 1`.
    gaps: Vec<Option<Block>>,
    /// `(r, r x rows column-major)`, absent when the last axis is free.
    suffix: Option<(usize, Vec<f64>)>,
    max_rank: usize,
}

impl ConditionedBatch {
    /// Condition `tt` on every row of `values` (row-major `rows x axes.len()`, column `j`
    /// holding values of axis `axes[j]`; axes in any order), interpolating continuous axes
    /// with `interp` as [`TensorTrain::eval_points`] does.
    ///
    /// # Errors
    /// [`Error::Shape`] if the domain does not match the TT, `axes` is empty, has an axis out
    /// of range or twice, or covers every axis, `values.len()` is not a multiple of
    /// `axes.len()`, or a value is outside its axis (the message names the row, axis, value
    /// and bounds); [`Error::TooLarge`] if the interior blocks would exceed
    /// [`MAX_FULL_ENTRIES`] entries.
    pub fn new(
        tt: &TensorTrain,
        domain: &Domain,
        axes: &[usize],
        values: &[f64],
        interp: Interp,
    ) -> Result<Self> {
        check_domain(tt, domain)?;
        if axes.is_empty() {
            return Err(Error::shape(
                "conditioning: no fixed axes given (use the TT itself)",
            ));
        }
        check_fixed_axes(tt.ndim(), axes.iter().copied())?;
        let nf = axes.len();
        if values.len() % nf != 0 {
            return Err(Error::shape(format!(
                "conditioning: values must be rows x {nf} (one column per fixed axis), got {} \
                 values",
                values.len()
            )));
        }
        let rows = values.len() / nf;
        let d = tt.ndim();
        // `col[k]`: the column of axis k in `values`, for fixed axes.
        let mut col = vec![None; d];
        for (j, &k) in axes.iter().enumerate() {
            col[k] = Some(j);
        }
        // Stencils, rows x d (only fixed axes filled), validated up front.
        let mut st = vec![InterpWeights::default(); rows * d];
        for (l, vals) in values.chunks_exact(nf).enumerate() {
            for (j, &k) in axes.iter().enumerate() {
                st[l * d + k] = nonzero(stencil_at(domain, k, vals[j], interp, Some(l))?);
            }
        }
        let free: Vec<usize> = (0..d).filter(|&k| col[k].is_none()).collect();
        let (first, last) = (free[0], *free.last().expect("some axis is free"));
        let interior: usize = free
            .windows(2)
            .filter(|w| w[1] > w[0] + 1)
            .map(|w| tt.ranks()[w[0] + 1] * tt.ranks()[w[1]])
            .sum();
        if interior.saturating_mul(rows) > MAX_FULL_ENTRIES {
            return Err(Error::TooLarge(format!(
                "the interior blocks of {rows} rows need {} entries (limit {MAX_FULL_ENTRIES}); \
                 split the batch",
                interior.saturating_mul(rows)
            )));
        }
        let kernel = EvalKernel::detected();
        let prefix = (first > 0).then(|| {
            let r = tt.ranks()[first];
            let mut data = vec![0.0; rows * r];
            data.par_chunks_mut(ROW_CHUNK * r)
                .enumerate()
                .for_each(|(c, out)| {
                    let (mut a, mut b) = (vec![0.0; tt.max_rank()], vec![0.0; tt.max_rank()]);
                    for (q, o) in out.chunks_exact_mut(r).enumerate() {
                        let l = c * ROW_CHUNK + q;
                        a[0] = 1.0;
                        for k in 0..first {
                            let cr = tt.core(k);
                            let s = &st[l * d + k];
                            apply::<1>(kernel, &slices(cr, s), &a, [0], &[s.w], true, &mut b, [0]);
                            std::mem::swap(&mut a, &mut b);
                        }
                        o.copy_from_slice(&a[..r]);
                    }
                });
            (r, data)
        });
        let suffix = (last + 1 < d).then(|| {
            let r = tt.ranks()[last + 1];
            let mut data = vec![0.0; rows * r];
            data.par_chunks_mut(ROW_CHUNK * r)
                .enumerate()
                .for_each(|(c, out)| {
                    for (q, o) in out.chunks_exact_mut(r).enumerate() {
                        let l = c * ROW_CHUNK + q;
                        let mut u = vec![1.0];
                        for k in (last + 1..d).rev() {
                            u = slice_times_vec(tt, k, &st[l * d + k], &u);
                        }
                        o.copy_from_slice(&u);
                    }
                });
            (r, data)
        });
        let mut gaps = Vec::with_capacity(free.len());
        for w in free.windows(2) {
            if w[1] == w[0] + 1 {
                gaps.push(None);
                continue;
            }
            let (r_in, r_out) = (tt.ranks()[w[0] + 1], tt.ranks()[w[1]]);
            let mut data = vec![0.0; rows * r_in * r_out];
            data.par_chunks_mut(r_in * r_out)
                .enumerate()
                .for_each(|(l, out)| {
                    let mut m = weighted_slice(tt, w[0] + 1, &st[l * d + w[0] + 1]);
                    for k in w[0] + 2..w[1] {
                        let wk = weighted_slice(tt, k, &st[l * d + k]);
                        let c = tt.core(k);
                        m = small_mm(&m, r_in, c.r0, &wk, c.r1);
                    }
                    out.copy_from_slice(&m);
                });
            gaps.push(Some(Block { r_in, r_out, data }));
        }
        gaps.push(None);
        let cores = free.iter().map(|&k| tt.core(k).to_owned()).collect();
        let dom = Domain::new(free.iter().map(|&k| domain.axis(k).clone()).collect())?;
        Ok(ConditionedBatch {
            rows,
            free,
            cores,
            domain: dom,
            prefix,
            gaps,
            suffix,
            max_rank: tt.max_rank(),
        })
    }

    /// Number of rows (conditioning values).
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// The free axes, increasing (axes of the original TT).
    pub fn free_axes(&self) -> &[usize] {
        &self.free
    }
    /// The domain of the free axes.
    pub fn domain(&self) -> &Domain {
        &self.domain
    }

    /// The conditioned TT of one row (over the free axes, in order).
    ///
    /// # Errors
    /// [`Error::Shape`] if `row >= rows()`.
    pub fn row_tt(&self, row: usize) -> Result<TensorTrain> {
        self.check_row(row)?;
        let m = self.cores.len();
        let mut cores = self.cores.clone();
        for (j, gap) in self.gaps.iter().enumerate() {
            if let Some(b) = gap {
                let c = &cores[j];
                let blk = &b.data[row * b.r_in * b.r_out..(row + 1) * b.r_in * b.r_out];
                cores[j] = Core {
                    r0: c.r0,
                    n: c.n,
                    r1: b.r_out,
                    data: small_mm(&c.data, c.r0 * c.n, c.r1, blk, b.r_out),
                };
            }
        }
        if let Some((r, data)) = &self.prefix {
            let c = &cores[0];
            let p = &data[row * r..(row + 1) * r];
            cores[0] = Core {
                r0: 1,
                n: c.n,
                r1: c.r1,
                data: small_mm(p, 1, *r, &c.data, c.n * c.r1),
            };
        }
        if let Some((r, data)) = &self.suffix {
            let c = &cores[m - 1];
            let s = &data[row * r..(row + 1) * r];
            cores[m - 1] = Core {
                r0: c.r0,
                n: c.n,
                r1: 1,
                data: small_mm(&c.data, c.r0 * c.n, *r, s, 1),
            };
        }
        TensorTrain::from_cores(cores)
    }

    /// The value of every row's conditioned TT at its own free multi-index (`idx` row-major
    /// `rows x free_axes().len()`), in parallel over rows.
    ///
    /// # Errors
    /// [`Error::Shape`] for a wrong length or an index out of range (naming the row).
    pub fn eval(&self, idx: &[usize]) -> Result<Vec<f64>> {
        let m = self.free.len();
        if idx.len() != self.rows * m {
            return Err(Error::shape(format!(
                "eval needs rows x free axes = {} x {m} indices, got {}",
                self.rows,
                idx.len()
            )));
        }
        for (l, row) in idx.chunks_exact(m).enumerate() {
            self.check_idx(row, l)?;
        }
        let kernel = EvalKernel::detected();
        let mut out = vec![0.0; self.rows];
        out.par_chunks_mut(ROW_CHUNK)
            .zip(idx.par_chunks(ROW_CHUNK * m))
            .enumerate()
            .for_each(|(c, (o, ix))| {
                let (mut a, mut b) = (vec![0.0; self.max_rank], vec![0.0; self.max_rank]);
                for (q, (v, row)) in o.iter_mut().zip(ix.chunks_exact(m)).enumerate() {
                    *v = self.eval_unchecked(kernel, c * ROW_CHUNK + q, row, &mut a, &mut b);
                }
            });
        Ok(out)
    }

    /// The value of row `row`'s conditioned TT at the free multi-index `idx`.
    ///
    /// # Errors
    /// [`Error::Shape`] for a bad row, a wrong length or an index out of range.
    pub fn eval_row(&self, row: usize, idx: &[usize]) -> Result<f64> {
        self.check_row(row)?;
        self.check_idx(idx, row)?;
        let (mut a, mut b) = (vec![0.0; self.max_rank], vec![0.0; self.max_rank]);
        Ok(self.eval_unchecked(EvalKernel::detected(), row, idx, &mut a, &mut b))
    }

    fn check_row(&self, row: usize) -> Result<()> {
        if row >= self.rows {
            return Err(Error::shape(format!(
                "row {row} out of range for a batch of {} rows",
                self.rows
            )));
        }
        Ok(())
    }

    fn check_idx(&self, idx: &[usize], row: usize) -> Result<()> {
        if idx.len() != self.free.len() {
            return Err(Error::shape(format!(
                "row {row}: a free multi-index has {} entries, got {}",
                self.free.len(),
                idx.len()
            )));
        }
        for (j, (&i, c)) in idx.iter().zip(&self.cores).enumerate() {
            if i >= c.n {
                return Err(Error::shape(format!(
                    "row {row}: index {i} on free axis {} is out of range 0..{}",
                    self.free[j], c.n
                )));
            }
        }
        Ok(())
    }

    fn eval_unchecked(
        &self,
        kernel: EvalKernel,
        row: usize,
        idx: &[usize],
        a: &mut Vec<f64>,
        b: &mut Vec<f64>,
    ) -> f64 {
        match &self.prefix {
            Some((r, data)) => a[..*r].copy_from_slice(&data[row * r..(row + 1) * r]),
            None => a[0] = 1.0,
        }
        for (j, (c, &i)) in self.cores.iter().zip(idx).enumerate() {
            let sl = Slices::one(&c.data, c.r0, c.n, c.r1, i);
            apply::<1>(kernel, &sl, a, [0], &[[1.0; 4]], false, b, [0]);
            std::mem::swap(a, b);
            if let Some(g) = &self.gaps[j] {
                let sz = g.r_in * g.r_out;
                let blk = &g.data[row * sz..(row + 1) * sz];
                let sl = Slices::one(blk, g.r_in, 1, g.r_out, 0);
                apply::<1>(kernel, &sl, a, [0], &[[1.0; 4]], false, b, [0]);
                std::mem::swap(a, b);
            }
        }
        match &self.suffix {
            Some((r, data)) => {
                let s = &data[row * r..(row + 1) * r];
                a[..*r].iter().zip(s).map(|(x, y)| x * y).sum()
            }
            None => a[0],
        }
    }
}

/// The stencil without zero weights (as [`TensorTrain::eval_points`] applies it).
fn nonzero(st: InterpWeights) -> InterpWeights {
    let mut out = InterpWeights::default();
    for (i, w) in st.pairs() {
        if w != 0.0 {
            out.idx[out.len] = i;
            out.w[out.len] = w;
            out.len += 1;
        }
    }
    if out.len == 0 {
        out.idx[0] = st.idx[0];
        out.len = 1;
    }
    out
}

/// The slices of a core that a stencil combines.
fn slices<'a>(c: crate::tt::CoreRef<'a>, st: &InterpWeights) -> Slices<'a> {
    let mut sl = Slices::one(c.data, c.r0, c.n, c.r1, st.idx[0]);
    for l in 1..st.len {
        sl.offs[l] = c.r0 * st.idx[l];
    }
    sl.nseg = st.len;
    sl
}

/// `sum_s w_s G_k[:, i_s, :]`, column-major `r0 x r1`.
fn weighted_slice(tt: &TensorTrain, k: usize, st: &InterpWeights) -> Vec<f64> {
    let c = tt.core(k);
    let mut out = vec![0.0; c.r0 * c.r1];
    for (i, w) in st.pairs() {
        for b in 0..c.r1 {
            let off = c.r0 * (i + c.n * b);
            for (o, g) in out[c.r0 * b..c.r0 * (b + 1)]
                .iter_mut()
                .zip(&c.data[off..off + c.r0])
            {
                *o += w * g;
            }
        }
    }
    out
}

/// `(sum_s w_s G_k[:, i_s, :]) u`.
fn slice_times_vec(tt: &TensorTrain, k: usize, st: &InterpWeights, u: &[f64]) -> Vec<f64> {
    let c = tt.core(k);
    let mut out = vec![0.0; c.r0];
    for (i, w) in st.pairs() {
        for (b, &ub) in u.iter().enumerate() {
            let f = w * ub;
            let off = c.r0 * (i + c.n * b);
            for (o, g) in out.iter_mut().zip(&c.data[off..off + c.r0]) {
                *o += f * g;
            }
        }
    }
    out
}

/// Column-major `(m x k) (k x n)` with plain loops (small blocks, no faer state switch).
fn small_mm(a: &[f64], m: usize, k: usize, b: &[f64], n: usize) -> Vec<f64> {
    let mut out = vec![0.0; m * n];
    for j in 0..n {
        let oc = &mut out[m * j..m * (j + 1)];
        for l in 0..k {
            let blj = b[l + k * j];
            for (o, alj) in oc.iter_mut().zip(&a[m * l..m * (l + 1)]) {
                *o += alj * blj;
            }
        }
    }
    out
}
