//! Algebra in TT format (thesis 2.6; Oseledets 2011, section 4).
//!
//! With `P` and `Q` of the same modes and slices `P_k[:, i, :]`, `Q_k[:, i, :]`:
//! - scaling `c P` multiplies core 0 by `c` (ranks unchanged);
//! - the sum `P + Q` (eq. 2.10) has block slices `[P_0 Q_0]` (first core), `diag(P_k, Q_k)`
//!   (inner cores) and `[P_{d-1}; Q_{d-1}]` (last core): ranks add;
//! - the Hadamard product `P * Q` has slices `P_k[:, i, :] (x) Q_k[:, i, :]` (Kronecker
//!   product, row index `a_P r^Q + a_Q`): ranks multiply;
//! - the inner product `<P, Q> = sum_idx P[idx] Q[idx]` is the contraction
//!   `M_k = sum_i P_k[:, i, :]^T M_{k-1} Q_k[:, i, :]`, `O(d n r^3)` work, no dense tensor;
//! - a weighted sum along axis `k`, `sum_i w_i T[.., i, ..]`, replaces core `k` by the matrix
//!   `W_k = sum_i w_i G_k[:, i, :]`, which merges into a neighbouring core; summing or
//!   integrating every axis gives the product `W_0 W_1 ... W_{d-1}` (mean: eq. 2.11).
//!
//! Sums along axes and quadrature live in `reduce.rs`.
//!
//! Scalar reductions rescale their running vector or matrix by exact powers of two after each
//! core and keep the exponent aside, so intermediate products neither overflow nor underflow;
//! only a final value outside the range of `f64` saturates. [`TensorTrain::norm`] goes through
//! a QR sweep instead of eq. 2.13: the Gram recursion squares the tensor (overflowing for norms
//! above `1e154`) and loses half the digits of small norms such as `||round(T) - T||`.

use super::ortho::{normalize_pow2, with_exp};
use super::{Core, TensorTrain};
use crate::error::{Error, Result};
use crate::linalg::clear_avx_upper;
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};

impl TensorTrain {
    /// The zero tensor as a TT with all ranks 1 and every core entry 0.
    ///
    /// # Errors
    /// [`Error::Shape`] if `modes` is empty or holds a 0.
    pub fn zeros(modes: &[usize]) -> Result<TensorTrain> {
        let cores = modes.iter().map(|&n| Core::zeros(1, n, 1)).collect();
        TensorTrain::from_cores(cores)
    }

    /// The TT `c T` (core 0 scaled; ranks unchanged).
    pub fn scale(&self, c: f64) -> TensorTrain {
        let mut out = self.clone();
        out.scale_in_place(c);
        out
    }

    /// Multiply the tensor by `c` in place (core 0 scaled).
    pub fn scale_in_place(&mut self, c: f64) {
        let end = self.offsets[1];
        self.data[..end].iter_mut().for_each(|x| *x *= c);
    }

    fn check_same_modes(&self, other: &TensorTrain, op: &str) -> Result<()> {
        if self.modes != other.modes {
            return Err(Error::shape(format!(
                "{op} needs equal modes, got {:?} and {:?}",
                self.modes, other.modes
            )));
        }
        Ok(())
    }

    /// The sum `T + other` (eq. 2.10); inner ranks add.
    ///
    /// # Errors
    /// [`Error::Shape`] if the modes differ.
    pub fn add(&self, other: &TensorTrain) -> Result<TensorTrain> {
        self.check_same_modes(other, "add")?;
        Ok(self.add_scaled(other, 1.0))
    }

    /// The difference `T - other`; inner ranks add.
    ///
    /// # Errors
    /// [`Error::Shape`] if the modes differ.
    pub fn sub(&self, other: &TensorTrain) -> Result<TensorTrain> {
        self.check_same_modes(other, "sub")?;
        Ok(self.add_scaled(other, -1.0))
    }

    /// `self + alpha * other` as block cores; modes must agree (checked by callers).
    fn add_scaled(&self, other: &TensorTrain, alpha: f64) -> TensorTrain {
        let d = self.ndim();
        let mut ranks = Vec::with_capacity(d + 1);
        ranks.push(1);
        for k in 1..d {
            ranks.push(self.ranks[k] + other.ranks[k]);
        }
        ranks.push(1);
        let mut offsets = Vec::with_capacity(d + 1);
        let mut off = 0;
        for k in 0..d {
            offsets.push(off);
            off += ranks[k] * self.modes[k] * ranks[k + 1];
        }
        offsets.push(off);
        let mut data = vec![0.0; off];
        for k in 0..d {
            let (s0, n, s1) = (ranks[k], self.modes[k], ranks[k + 1]);
            let out = &mut data[offsets[k]..offsets[k + 1]];
            let p = self.core(k);
            let q = other.core(k);
            // Q's block sits below/right of P's, except along a boundary rank of 1.
            let row_off = if k == 0 { 0 } else { p.r0 };
            let col_off = if k == d - 1 { 0 } else { p.r1 };
            // `alpha` scales Q once, in core 0.
            let f = if k == 0 { alpha } else { 1.0 };
            for b in 0..p.r1 {
                for i in 0..n {
                    for a in 0..p.r0 {
                        out[a + s0 * (i + n * b)] += p.at(a, i, b);
                    }
                }
            }
            for b in 0..q.r1 {
                for i in 0..n {
                    for a in 0..q.r0 {
                        out[(a + row_off) + s0 * (i + n * (b + col_off))] += f * q.at(a, i, b);
                    }
                }
            }
            debug_assert_eq!(out.len(), s0 * n * s1);
        }
        TensorTrain {
            modes: self.modes.clone(),
            ranks,
            offsets,
            data,
        }
    }

    /// The Hadamard (entrywise) product; slices are Kronecker products, inner ranks multiply.
    ///
    /// # Errors
    /// [`Error::Shape`] if the modes differ.
    pub fn hadamard(&self, other: &TensorTrain) -> Result<TensorTrain> {
        self.check_same_modes(other, "hadamard")?;
        let d = self.ndim();
        let ranks: Vec<usize> = (0..=d).map(|k| self.ranks[k] * other.ranks[k]).collect();
        let mut offsets = Vec::with_capacity(d + 1);
        let mut data = Vec::with_capacity(
            (0..d)
                .map(|k| ranks[k] * self.modes[k] * ranks[k + 1])
                .sum(),
        );
        for k in 0..d {
            offsets.push(data.len());
            let (p, q) = (self.core(k), other.core(k));
            for bp in 0..p.r1 {
                for bq in 0..q.r1 {
                    for i in 0..p.n {
                        for ap in 0..p.r0 {
                            let x = p.at(ap, i, bp);
                            data.extend((0..q.r0).map(|aq| x * q.at(aq, i, bq)));
                        }
                    }
                }
            }
        }
        offsets.push(data.len());
        Ok(TensorTrain {
            modes: self.modes.clone(),
            ranks,
            offsets,
            data,
        })
    }

    /// The TT `T + c` (a constant added to every entry); inner ranks grow by 1.
    pub fn add_scalar(&self, c: f64) -> TensorTrain {
        let ones = TensorTrain::constant(&self.modes, 1.0).expect("modes of a valid TT are valid");
        self.add_scaled(&ones, c)
    }

    /// The inner product `<T, other> = sum_idx T[idx] other[idx]`, by the `O(d n r^3)`
    /// contraction `M_k = sum_i P_k[:, i, :]^T M_{k-1} Q_k[:, i, :]` (no dense tensor). `M`
    /// is rescaled by powers of two after each core, so only a final value beyond the range
    /// of `f64` saturates to infinity.
    ///
    /// # Errors
    /// [`Error::Shape`] if the modes differ.
    pub fn dot(&self, other: &TensorTrain) -> Result<f64> {
        self.check_same_modes(other, "dot")?;
        let mut m = vec![1.0];
        let mut exp = 0i64;
        for k in 0..self.ndim() {
            let (p, q) = (self.core(k), other.core(k));
            // W = M Q_k as an (r0p, n, r1q) core; then M' = left(P_k)^T left(W).
            let mut w = vec![0.0; p.r0 * q.n * q.r1];
            matmul(
                MatMut::from_column_major_slice_mut(&mut w, p.r0, q.n * q.r1),
                Accum::Replace,
                MatRef::from_column_major_slice(&m, p.r0, q.r0),
                q.right(),
                1.0,
                Par::Seq,
            );
            let wl = MatRef::from_column_major_slice(&w, p.r0 * p.n, q.r1);
            let mut next = vec![0.0; p.r1 * q.r1];
            matmul(
                MatMut::from_column_major_slice_mut(&mut next, p.r1, q.r1),
                Accum::Replace,
                p.left().transpose(),
                wl,
                1.0,
                Par::Seq,
            );
            exp += normalize_pow2(&mut next);
            m = next;
        }
        clear_avx_upper();
        Ok(with_exp(m[0], exp))
    }

    /// Frobenius norm `||T||_F`, computed stably by a left QR sweep on a copy (only the `R`
    /// factors are formed): `||T|| = ||R_{d-2} G_{d-1}||_F` with orthonormal factors dropped.
    /// Exponents are tracked apart, so a TT whose norm is `1e200` (whose square overflows)
    /// gives the right finite value; accuracy is a few ulps times `d` relative to the norm.
    pub fn norm(&self) -> f64 {
        let (m, e) = self.norm_scaled();
        with_exp(m, e)
    }

    /// Natural logarithm of the Frobenius norm, finite even where the norm itself would
    /// overflow or underflow `f64` (`-inf` for the zero tensor).
    pub fn log_norm(&self) -> f64 {
        let (m, e) = self.norm_scaled();
        m.ln() + e as f64 * std::f64::consts::LN_2
    }

    /// `(m, e)` with `||T|| = m 2^e`, `m` of order 1 (or 0).
    fn norm_scaled(&self) -> (f64, i64) {
        let d = self.ndim();
        let mut exp = 0i64;
        // `cur` is the current working core (R_{k-1} G_k) as (r', n_k, r_k), column-major.
        let mut cur: Vec<f64> = self.core(0).data.to_vec();
        let mut r_prev = 1usize;
        for k in 0..d - 1 {
            exp += normalize_pow2(&mut cur);
            let (n, r1) = (self.modes[k], self.ranks[k + 1]);
            let a = MatRef::from_column_major_slice(&cur, r_prev * n, r1);
            let qr = a.qr();
            let r = qr.thin_R();
            let next_core = self.core(k + 1);
            let mut next = vec![0.0; r.nrows() * next_core.n * next_core.r1];
            matmul(
                MatMut::from_column_major_slice_mut(
                    &mut next,
                    r.nrows(),
                    next_core.n * next_core.r1,
                ),
                Accum::Replace,
                r,
                next_core.right(),
                1.0,
                Par::Seq,
            );
            r_prev = r.nrows();
            cur = next;
        }
        clear_avx_upper();
        exp += normalize_pow2(&mut cur);
        let sq: f64 = cur.iter().map(|x| x * x).sum();
        (sq.sqrt(), exp)
    }
}
