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
//!   form a `rows x (r_in r_out)` block. Blocks are materialized up to [`MAX_BLOCK_ENTRIES`]
//!   entries in all; beyond that a run keeps each row's interpolation stencils and applies
//!   the weighted slices during evaluation (`O(rows * 4 r^2)` memory-free work per fixed axis).
//!
//! Building costs `O(rows (L r^2 + I r^3))` for `L` fixed axes in leading and trailing runs
//! and `I` in interior runs; evaluating one free multi-index per row costs
//! `O(rows m r^2)` (plus `r_in r_out` per interior run), in parallel over rows.

use super::condition::{check_domain, check_fixed_axes, stencil_at};
use crate::domain::interp::{apply_stencils, nonzero};
use crate::domain::{Domain, InterpWeights};
use crate::error::{Error, Result};
use crate::tt::eval::apply_indices;
use crate::tt::kernels::{apply, BatchWs, Slices};
use crate::tt::{matmul_cm, Core, EvalKernel, TensorTrain};
use crate::Interp;
use rayon::prelude::*;

/// Rows per parallel task.
const ROW_CHUNK: usize = 256;

/// Interior blocks are materialized while they need at most this many entries in all
/// (`2^24`, 128 MiB); larger runs keep each row's stencils and apply them during evaluation.
pub const MAX_BLOCK_ENTRIES: usize = 1 << 24;

/// A run of fixed axes between two free ones, for all rows.
#[derive(Clone, Debug)]
enum Gap {
    /// The free axes are neighbours.
    None,
    /// `rows x (r_in r_out)`: row `l`'s column-major `r_in x r_out` matrix at `l r_in r_out`.
    Dense {
        r_in: usize,
        r_out: usize,
        data: Vec<f64>,
    },
    /// The run's cores and each row's stencils (`rows x cores.len()`), applied lazily.
    Lazy {
        cores: Vec<Core>,
        stencils: Vec<InterpWeights>,
    },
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
    /// `gaps[j]`: the run between free axes `j` and `j + 1` (`Gap::None` after the last).
    gaps: Vec<Gap>,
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
    /// and bounds).
    pub fn new(
        tt: &TensorTrain,
        domain: &Domain,
        axes: &[usize],
        values: &[f64],
        interp: Interp,
    ) -> Result<Self> {
        Self::with_block_budget(tt, domain, axes, values, interp, MAX_BLOCK_ENTRIES)
    }

    /// [`ConditionedBatch::new`] materializing interior blocks within `budget` entries.
    pub(super) fn with_block_budget(
        tt: &TensorTrain,
        domain: &Domain,
        axes: &[usize],
        values: &[f64],
        interp: Interp,
        budget: usize,
    ) -> Result<Self> {
        check_domain(tt, domain)?;
        if axes.is_empty() {
            return Err(Error::shape(
                "conditioning: no fixed axes given (use the TT itself)",
            ));
        }
        check_fixed_axes(tt.ndim(), axes.iter().copied())?;
        let nf = axes.len();
        if !values.len().is_multiple_of(nf) {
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
        // Stencils, rows x nf like `values`, validated up front.
        let mut st = Vec::with_capacity(rows * nf);
        for (l, vals) in values.chunks_exact(nf).enumerate() {
            for (&k, &v) in axes.iter().zip(vals) {
                st.push(nonzero(stencil_at(domain, k, v, interp, Some(l))?));
            }
        }
        let at = |l: usize, k: usize| &st[l * nf + col[k].expect("a fixed axis")];
        let free: Vec<usize> = (0..d).filter(|&k| col[k].is_none()).collect();
        let (first, last) = (free[0], *free.last().expect("some axis is free"));
        let kernel = EvalKernel::detected();
        let prefix = (first > 0).then(|| {
            let (r, rm) = (tt.ranks()[first], tt.max_rank());
            let mut data = vec![0.0; rows * r];
            data.par_chunks_mut(ROW_CHUNK * r)
                .enumerate()
                .for_each_init(ChunkWs::default, |cws, (c, out)| {
                    let m = out.len() / r;
                    cws.ws.start(m, rm);
                    for k in 0..first {
                        cws.st.clear();
                        cws.st.extend((0..m).map(|p| *at(c * ROW_CHUNK + p, k)));
                        let cr = tt.core(k);
                        apply_stencils(
                            kernel,
                            &mut cws.ws,
                            &cws.st,
                            cr.data,
                            cr.r0,
                            cr.n,
                            cr.r1,
                            rm,
                        );
                    }
                    for (p, o) in out.chunks_exact_mut(r).enumerate() {
                        o.copy_from_slice(&cws.ws.cur[p * rm..p * rm + r]);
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
                            u = slice_times_vec(tt, k, at(l, k), &u);
                        }
                        o.copy_from_slice(&u);
                    }
                });
            (r, data)
        });
        let mut gaps = Vec::with_capacity(free.len());
        let mut budget = budget;
        for w in free.windows(2) {
            let run = w[0] + 1..w[1];
            if run.is_empty() {
                gaps.push(Gap::None);
                continue;
            }
            let cores: Vec<Core> = run.clone().map(|k| tt.core(k).to_owned()).collect();
            let stencils: Vec<InterpWeights> = (0..rows)
                .flat_map(|l| run.clone().map(move |k| (l, k)))
                .map(|(l, k)| *at(l, k))
                .collect();
            let (r_in, r_out) = (tt.ranks()[w[0] + 1], tt.ranks()[w[1]]);
            let size = rows.saturating_mul(r_in * r_out);
            if size > budget {
                gaps.push(Gap::Lazy { cores, stencils });
                continue;
            }
            budget -= size;
            let len = cores.len();
            let mut data = vec![0.0; size];
            data.par_chunks_mut(r_in * r_out)
                .enumerate()
                .for_each(|(l, out)| {
                    out.copy_from_slice(&run_block(&cores, &stencils[l * len..(l + 1) * len]))
                });
            gaps.push(Gap::Dense { r_in, r_out, data });
        }
        gaps.push(Gap::None);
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
            let (r_out, owned);
            let blk: &[f64] = match gap {
                Gap::None => continue,
                Gap::Dense {
                    r_in,
                    r_out: ro,
                    data,
                } => {
                    r_out = *ro;
                    &data[row * r_in * ro..(row + 1) * r_in * ro]
                }
                Gap::Lazy {
                    cores: fc,
                    stencils,
                } => {
                    let len = fc.len();
                    r_out = fc[len - 1].r1;
                    owned = run_block(fc, &stencils[row * len..(row + 1) * len]);
                    &owned
                }
            };
            let c = &cores[j];
            cores[j] = Core {
                r0: c.r0,
                n: c.n,
                r1: r_out,
                data: matmul_cm(&c.data, c.r0 * c.n, c.r1, blk, r_out),
            };
        }
        if let Some((r, data)) = &self.prefix {
            let c = &cores[0];
            let p = &data[row * r..(row + 1) * r];
            cores[0] = Core {
                r0: 1,
                n: c.n,
                r1: c.r1,
                data: matmul_cm(p, 1, *r, &c.data, c.n * c.r1),
            };
        }
        if let Some((r, data)) = &self.suffix {
            let c = &cores[m - 1];
            let s = &data[row * r..(row + 1) * r];
            cores[m - 1] = Core {
                r0: c.r0,
                n: c.n,
                r1: 1,
                data: matmul_cm(&c.data, c.r0 * c.n, *r, s, 1),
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
            .for_each_init(ChunkWs::default, |ws, (c, (o, ix))| {
                self.eval_chunk(kernel, c * ROW_CHUNK, ix, o, ws)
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
        let mut out = [0.0];
        self.eval_chunk(
            EvalKernel::detected(),
            row,
            idx,
            &mut out,
            &mut ChunkWs::default(),
        );
        Ok(out[0])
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

    /// Rows `row0..row0 + out.len()` at their free multi-indices `idx`, free core by free
    /// core, grouping the rows by their index so that pairs share slice loads (as
    /// [`TensorTrain::eval_batch`] does). Each value depends only on its own row.
    fn eval_chunk(
        &self,
        kernel: EvalKernel,
        row0: usize,
        idx: &[usize],
        out: &mut [f64],
        cws: &mut ChunkWs,
    ) {
        let (m, r, nf) = (out.len(), self.max_rank, self.free.len());
        let ws = &mut cws.ws;
        ws.start(m, r);
        if let Some((rp, data)) = &self.prefix {
            for p in 0..m {
                let l = row0 + p;
                ws.cur[p * r..p * r + rp].copy_from_slice(&data[l * rp..(l + 1) * rp]);
            }
        }
        for (j, c) in self.cores.iter().enumerate() {
            let ws = &mut cws.ws;
            ws.keys.clear();
            ws.keys.extend((0..m).map(|p| idx[p * nf + j]));
            apply_indices(kernel, ws, &c.data, c.r0, c.n, c.r1, r);
            let ws = &mut cws.ws;
            match &self.gaps[j] {
                Gap::None => {}
                Gap::Dense { r_in, r_out, data } => {
                    let sz = r_in * r_out;
                    for p in 0..m {
                        let l = row0 + p;
                        let sl = Slices::one(&data[l * sz..(l + 1) * sz], *r_in, 1, *r_out, 0);
                        let rows1 = [p * r];
                        apply::<1>(
                            kernel,
                            &sl,
                            &ws.cur,
                            rows1,
                            &[[1.0; 4]],
                            false,
                            &mut ws.nxt,
                            rows1,
                        );
                    }
                    std::mem::swap(&mut ws.cur, &mut ws.nxt);
                }
                Gap::Lazy { cores, stencils } => {
                    let len = cores.len();
                    for (t, fc) in cores.iter().enumerate() {
                        cws.st.clear();
                        cws.st
                            .extend((0..m).map(|p| stencils[(row0 + p) * len + t]));
                        apply_stencils(
                            kernel,
                            &mut cws.ws,
                            &cws.st,
                            &fc.data,
                            fc.r0,
                            fc.n,
                            fc.r1,
                            r,
                        );
                    }
                }
            }
        }
        let ws = &cws.ws;
        for (p, o) in out.iter_mut().enumerate() {
            *o = match &self.suffix {
                Some((rs, data)) => {
                    let l = row0 + p;
                    let s = &data[l * rs..(l + 1) * rs];
                    ws.cur[p * r..p * r + rs]
                        .iter()
                        .zip(s)
                        .map(|(x, y)| x * y)
                        .sum()
                }
                None => ws.cur[p * r],
            };
        }
    }
}

/// Scratch of one chunk of rows.
#[derive(Default)]
struct ChunkWs {
    ws: BatchWs,
    /// The chunk's stencils on the current axis.
    st: Vec<InterpWeights>,
}

/// The product `W_a ... W_b` of one row's interpolated slices over a run of fixed cores,
/// column-major `r_in x r_out`.
fn run_block(cores: &[Core], stencils: &[InterpWeights]) -> Vec<f64> {
    let r_in = cores[0].r0;
    let mut m = weighted_slice(&cores[0], &stencils[0]);
    for (c, st) in cores.iter().zip(stencils).skip(1) {
        m = matmul_cm(&m, r_in, c.r0, &weighted_slice(c, st), c.r1);
    }
    m
}

/// `sum_s w_s G_k[:, i_s, :]`, column-major `r0 x r1`.
fn weighted_slice(c: &Core, st: &InterpWeights) -> Vec<f64> {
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
