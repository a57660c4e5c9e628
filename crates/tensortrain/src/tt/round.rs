//! Rounding (TT recompression) and TT-SVD (thesis 2.7; Oseledets 2011, Algorithms 1 and 2).
//!
//! ## Rounding
//! 1. Right-to-left QR sweep: for `k = d-1 .. 1`, `right(G_k)^T = Q_k R_k` (Householder, see
//!    [`crate::linalg`]'s blocked QR), `R_k^T` is pushed into core `k - 1`, and `Q_k` is kept
//!    in factored form (never formed). Core 0 then holds `||T||` and is divided by it.
//! 2. Left-to-right SVD sweep: the working core `k` is core 0, or `M_{k-1} Q_k^T` computed as
//!    `(Q_k [M^T; 0])^T` by applying the reflectors. Its left unfolding `W` is factored as
//!    `W = Q_W R_W`, the small `R_W = U_R S V^T` by SVD, and `U = Q_W [U_R; 0]` (the first `r`
//!    columns) becomes core `k` while `M_k = S_r V_r^T` moves on. Because everything left of
//!    the bond is left-orthogonal and everything right of it right-orthogonal, the singular
//!    values are those of the bond unfolding of `T`, and the squared errors of the bonds add
//!    up: `||round(T) - T||^2 = sum_k tail_k^2`.
//!
//! The rank `r` on each bond is [`crate::linalg::truncation_rank`] with the absolute
//! threshold `tol ||T|| / sqrt(d - 1)` (here `tol / sqrt(d - 1)`, the tensor being
//! normalized), so `||round(T) - T||_F <= tol ||T||_F`. A `max_rank` cap can discard more; the
//! [`RoundReport`] then carries the actual certified error `sqrt(sum_k tail_k^2)`.
//!
//! Cost `O(d n r^3)`: per core two Householder QRs (of `(n r) x r` and `(r n) x r`
//! matrices), two applications of their `Q` and one product, all as blocked products; one SVD
//! of an `r x r` matrix. [`TensorTrain::round_with`] keeps every buffer in a
//! [`RoundWorkspace`] for repeated calls.
//!
//! ## TT-SVD
//! Sequential truncated SVDs of the unfoldings of a dense C-order tensor, with the same
//! per-bond threshold and hence the same guarantee. Peak memory is the input plus about two
//! tensors of its size (the first unfolding's SVD factors and faer's working copy).

use super::ortho::{exponent_of, max_abs, normalize_pow2, scale_pow2, with_exp, Sweep};
use super::TensorTrain;
use crate::error::{Error, Result};
use crate::linalg::householder::{transpose_into, Qr};
use crate::linalg::{clear_avx_upper, svd_thin, truncation_rank};
use faer::linalg::matmul::matmul;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, MatMut, MatRef, Par};

/// What a rounding or TT-SVD did: ranks and the certified error.
#[derive(Clone, Debug, PartialEq)]
pub struct RoundReport {
    /// Frobenius norm of the input tensor (infinite if it exceeds the range of `f64`).
    pub norm: f64,
    /// Ranks before (of the input TT; for TT-SVD the full ranks `min(prod left, prod right)`).
    pub ranks_in: Vec<usize>,
    /// Ranks of the result.
    pub ranks_out: Vec<usize>,
    /// Per bond `k` (between cores `k` and `k + 1`), the norm of the discarded singular values
    /// relative to `||T||`: `sqrt(sum_{j >= r_k} s_j^2) / ||T||`.
    pub bond_tails: Vec<f64>,
    /// Certified relative error `||result - T|| / ||T|| = sqrt(sum_k bond_tails[k]^2)` (exact
    /// in exact arithmetic; floating point adds a few `eps` times `d`).
    pub rel_error: f64,
}

impl RoundReport {
    /// Certified absolute error `rel_error * norm`.
    pub fn abs_error(&self) -> f64 {
        self.rel_error * self.norm
    }
}

fn check_round_params(tol: f64, max_rank: usize) -> Result<()> {
    if !(tol.is_finite() && tol >= 0.0) {
        return Err(Error::param(
            "tol",
            format!("must be finite and >= 0 (a relative Frobenius accuracy), got {tol}"),
        ));
    }
    if max_rank == 0 {
        return Err(Error::param("max_rank", "must be at least 1, got 0"));
    }
    Ok(())
}

/// Per-bond threshold relative to the norm, `tol / sqrt(d - 1)` (Oseledets' rule).
fn bond_tol(tol: f64, d: usize) -> f64 {
    if d <= 1 {
        tol
    } else {
        tol / ((d - 1) as f64).sqrt()
    }
}

/// Scratch memory for [`TensorTrain::round_with`]: the Householder factors of every core and
/// the working buffers. Buffers only grow, so a loop that rounds TTs of the same shape
/// allocates nothing but the result after its first call.
#[derive(Clone, Debug, Default)]
pub struct RoundWorkspace {
    /// Per core `k >= 1`, the QR of the transposed right unfolding (right-to-left sweep).
    cores: Vec<Qr>,
    /// QR of the working core in the left-to-right sweep.
    bond: Qr,
    /// Working copies of the cores during the right-to-left sweep.
    work: Vec<Vec<f64>>,
    /// Product buffers.
    y: Vec<f64>,
    z: Vec<f64>,
    r: Vec<f64>,
    /// `S V^T` carried to the next core in the left-to-right sweep.
    carry: Vec<f64>,
}

impl RoundWorkspace {
    /// An empty workspace (allocates on first use).
    pub fn new() -> Self {
        Self::default()
    }
}

impl TensorTrain {
    /// Round to relative Frobenius accuracy `tol` and at most `max_rank` on every bond:
    /// `||round(T) - T||_F <= tol ||T||_F` unless `max_rank` forces more (see
    /// [`TensorTrain::round_with_report`] for the certified error). `tol = 0` only drops
    /// exactly zero singular values; a zero tensor rounds to a rank-1 zero TT.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] if `tol` is negative or not finite or `max_rank == 0`;
    /// [`Error::Linalg`] if an SVD fails (only for non-finite cores).
    pub fn round(&self, tol: f64, max_rank: usize) -> Result<TensorTrain> {
        self.round_with_report(tol, max_rank).map(|(tt, _)| tt)
    }

    /// [`TensorTrain::round`] reusing the scratch memory in `ws` (the fast path for loops):
    /// the same result, bit for bit.
    ///
    /// # Errors
    /// As [`TensorTrain::round`].
    pub fn round_with(
        &self,
        tol: f64,
        max_rank: usize,
        ws: &mut RoundWorkspace,
    ) -> Result<TensorTrain> {
        self.round_impl(tol, max_rank, ws).map(|(tt, _)| tt)
    }

    /// [`TensorTrain::round`] that also returns what was discarded.
    ///
    /// # Errors
    /// As [`TensorTrain::round`].
    pub fn round_with_report(
        &self,
        tol: f64,
        max_rank: usize,
    ) -> Result<(TensorTrain, RoundReport)> {
        self.round_impl(tol, max_rank, &mut RoundWorkspace::new())
    }

    fn round_impl(
        &self,
        tol: f64,
        max_rank: usize,
        ws: &mut RoundWorkspace,
    ) -> Result<(TensorTrain, RoundReport)> {
        check_round_params(tol, max_rank)?;
        let d = self.ndim();
        let mut report = RoundReport {
            norm: 0.0,
            ranks_in: self.ranks.clone(),
            ranks_out: vec![],
            bond_tails: vec![0.0; d - 1],
            rel_error: 0.0,
        };
        let mut ranks = self.ranks.clone();
        let exp = right_sweep(self, &mut ranks, ws);
        let core0 = &mut ws.work[0];
        let e0 = normalize_pow2(core0);
        let exp = exp + e0;
        let nrm_scaled = core0.iter().map(|x| x * x).sum::<f64>().sqrt();
        if nrm_scaled == 0.0 {
            let zero = TensorTrain::zeros(&self.modes).expect("modes of a valid TT");
            report.ranks_out = zero.ranks.clone();
            return Ok((zero, report));
        }
        if !nrm_scaled.is_finite() {
            return Err(Error::Linalg("rounding met a non-finite core".into()));
        }
        report.norm = with_exp(nrm_scaled, exp);
        if d == 1 {
            // No bond to truncate: return the input bit for bit.
            report.ranks_out = self.ranks.clone();
            return Ok((self.clone(), report));
        }
        core0.iter_mut().for_each(|x| *x /= nrm_scaled);
        let delta = bond_tol(tol, d);
        // Output size bound: every rank is at most max_rank and its value after the sweep.
        let cap: usize = (0..d)
            .map(|k| ranks[k].min(max_rank) * self.modes[k] * ranks[k + 1].min(max_rank))
            .sum();
        let mut data = Vec::with_capacity(cap);
        let mut offsets = vec![0];
        for k in 0..d {
            left_step(self, k, &mut ranks, ws, &mut data)?;
            if k + 1 < d {
                report.bond_tails[k] =
                    truncate_bond(self.modes[k], k, &mut ranks, ws, delta, max_rank, &mut data)?;
            }
            offsets.push(data.len());
        }
        // Put the norm back: the tensor is nrm_scaled * 2^exp times the cores.
        let last = &mut data[offsets[d - 1]..];
        last.iter_mut().for_each(|x| *x *= nrm_scaled);
        scale_pow2(last, exp);
        clear_avx_upper();
        report.rel_error = report.bond_tails.iter().map(|t| t * t).sum::<f64>().sqrt();
        let tt = TensorTrain {
            modes: self.modes.clone(),
            ranks,
            offsets,
            data,
        };
        debug_assert!(tt.check_shape().is_ok());
        report.ranks_out = tt.ranks.clone();
        Ok((tt, report))
    }
}

/// Right-to-left sweep: for `k = d-1 .. 1`, factor `right(G_k)^T = Q R` (Householder, kept
/// in `ws.cores[k]`), so `right(G_k) = R^T Q^T`, and push `R^T` into core `k - 1`. Leaves the
/// working core 0 in `ws.work[0]`, updates the ranks (thin QR) and returns the power of two
/// taken out of the cores.
fn right_sweep(tt: &TensorTrain, ranks: &mut [usize], ws: &mut RoundWorkspace) -> i64 {
    let d = tt.ndim();
    ws.cores.resize_with(d, Qr::default);
    ws.work.resize_with(2, Vec::new);
    let (cur, rest) = ws.work.split_at_mut(1);
    let (cur, next) = (&mut cur[0], &mut rest[0]);
    cur.clear();
    cur.extend_from_slice(tt.core(d - 1).data);
    let mut exp = 0;
    for k in (1..d).rev() {
        let (r0, n, r1) = (ranks[k], tt.modes[k], ranks[k + 1]);
        let m = n * r1;
        exp += normalize_pow2(cur);
        let qr = &mut ws.cores[k];
        // The QR input is right(G_k)^T, `m x r0`.
        transpose_into(cur, r0, m, qr.input(m, r0));
        qr.factor();
        let kk = qr.k();
        ws.r.resize(kk * r0, 0.0);
        let mut rm = MatMut::from_column_major_slice_mut(&mut ws.r[..kk * r0], kk, r0);
        qr.r_into(rm.rb_mut());
        let (p0, p1) = (ranks[k - 1], tt.modes[k - 1]);
        next.resize(p0 * p1 * kk, 0.0);
        matmul(
            MatMut::from_column_major_slice_mut(&mut next[..p0 * p1 * kk], p0 * p1, kk),
            Accum::Replace,
            tt.core(k - 1).left(),
            rm.rb().transpose(),
            1.0,
            Par::Seq,
        );
        std::mem::swap(cur, next);
        ranks[k] = kk;
    }
    clear_avx_upper();
    exp
}

/// Form the working core `k` of the left-to-right sweep in `ws.z` (left unfolding,
/// `(r_{k-1} n_k) x r_k`): core 0 itself, or `M Q_k^T` with `M = ws.carry`
/// (`r_{k-1} x r'`, `r'` the rank after the right sweep). The last core goes into `data`.
fn left_step(
    tt: &TensorTrain,
    k: usize,
    ranks: &mut [usize],
    ws: &mut RoundWorkspace,
    data: &mut Vec<f64>,
) -> Result<()> {
    let d = tt.ndim();
    let (n, r1) = (tt.modes[k], ranks[k + 1]);
    let r0 = ranks[k];
    ws.z.clear();
    if k == 0 {
        ws.z.extend_from_slice(&ws.work[0]);
    } else {
        // carry is r0 x kk (kk = rows of R_k = ranks after the right sweep, already in ranks[k]
        // before truncation); Y = [carry^T; 0] (m x r0), Y <- Q_k Y = (carry Q_k^T)^T.
        let qr = &mut ws.cores[k];
        let m = n * r1;
        let kk = qr.k();
        ws.y.clear();
        ws.y.resize(m * r0, 0.0);
        for a in 0..r0 {
            for l in 0..kk {
                ws.y[l + m * a] = ws.carry[a + r0 * l];
            }
        }
        qr.apply_q(MatMut::from_column_major_slice_mut(&mut ws.y, m, r0));
        // Core layout: z[a + r0 j] = Y[j + m a].
        ws.z.resize(r0 * m, 0.0);
        transpose_into(&ws.y, m, r0, &mut ws.z);
    }
    if k + 1 == d {
        data.extend_from_slice(&ws.z);
    }
    Ok(())
}

/// Truncated SVD of the working core `ws.z` (`(r0 n) x r1`) as QR + SVD of the small `R`:
/// appends `U_r` (the new core `k`) to `data`, leaves `S_r V_r^T` in `ws.carry`, sets the
/// rank and returns the norm of the discarded singular values.
fn truncate_bond(
    n: usize,
    k: usize,
    ranks: &mut [usize],
    ws: &mut RoundWorkspace,
    delta: f64,
    max_rank: usize,
    data: &mut Vec<f64>,
) -> Result<f64> {
    let (r0, r1) = (ranks[k], ranks[k + 1]);
    let m = r0 * n;
    let qr = &mut ws.bond;
    qr.input(m, r1).copy_from_slice(&ws.z[..m * r1]);
    qr.factor();
    let kk = qr.k();
    ws.r.resize(kk * r1, 0.0);
    let mut rm = MatMut::from_column_major_slice_mut(&mut ws.r[..kk * r1], kk, r1);
    qr.r_into(rm.rb_mut());
    let svd = svd_thin(rm.rb())?;
    let r = truncation_rank(&svd.s, delta, max_rank);
    let tail = svd.s[r..].iter().map(|s| s * s).sum::<f64>().sqrt();
    // U = Q [U_R[:, ..r]; 0], written straight into the output.
    let start = data.len();
    data.resize(start + m * r, 0.0);
    let mut u = MatMut::from_column_major_slice_mut(&mut data[start..], m, r);
    u.rb_mut().subrows_mut(0, kk).copy_from(svd.u.subcols(0, r));
    qr.apply_q(u);
    ws.carry.clear();
    ws.carry.resize(r * r1, 0.0);
    for j in 0..r1 {
        for i in 0..r {
            ws.carry[i + r * j] = svd.s[i] * svd.v[(j, i)];
        }
    }
    ranks[k + 1] = r;
    Ok(tail)
}

/// TT-SVD of a dense C-order tensor (last index fastest) with the given modes: the result
/// satisfies `||TT - A||_F <= tol ||A||_F` (with ranks capped at `max_rank`, the error is the
/// one certified by [`tt_svd_with_report`]).
///
/// # Errors
/// [`Error::Shape`] if `data.len()` is not the product of `modes` or a mode is 0;
/// [`Error::InvalidParam`] for a bad `tol` / `max_rank` or a non-finite entry (`data`);
/// [`Error::Linalg`] if an SVD fails.
pub fn tt_svd(data: &[f64], modes: &[usize], tol: f64, max_rank: usize) -> Result<TensorTrain> {
    tt_svd_with_report(data, modes, tol, max_rank).map(|(tt, _)| tt)
}

/// [`tt_svd`] that also returns ranks and the certified error.
///
/// # Errors
/// As [`tt_svd`].
pub fn tt_svd_with_report(
    data: &[f64],
    modes: &[usize],
    tol: f64,
    max_rank: usize,
) -> Result<(TensorTrain, RoundReport)> {
    check_round_params(tol, max_rank)?;
    if modes.is_empty() {
        return Err(Error::shape("tt_svd needs at least one mode"));
    }
    if let Some(k) = modes.iter().position(|&n| n == 0) {
        return Err(Error::shape(format!("tt_svd: mode {k} has size 0")));
    }
    let numel = modes.iter().try_fold(1usize, |a, &n| a.checked_mul(n));
    if numel != Some(data.len()) {
        return Err(Error::shape(format!(
            "tt_svd: modes {modes:?} need {} entries, got {}",
            numel.map_or("more than usize::MAX".to_string(), |v| v.to_string()),
            data.len()
        )));
    }
    if let Some(p) = data.iter().position(|x| !x.is_finite()) {
        return Err(Error::param(
            "data",
            format!("entry {p} is {}; tt_svd needs finite values", data[p]),
        ));
    }
    let d = modes.len();
    let full_ranks: Vec<usize> = (0..=d)
        .map(|k| {
            let left = modes[..k].iter().fold(1usize, |a, &n| a.saturating_mul(n));
            let right = modes[k..].iter().fold(1usize, |a, &n| a.saturating_mul(n));
            left.min(right)
        })
        .collect();
    // Stable norm: scale by a power of two first.
    let mx = max_abs(data);
    let norm = if mx == 0.0 {
        0.0
    } else {
        let e = exponent_of(mx);
        let f = with_exp(1.0, -e);
        with_exp(
            data.iter().map(|x| (x * f) * (x * f)).sum::<f64>().sqrt(),
            e,
        )
    };
    let mut report = RoundReport {
        norm,
        ranks_in: full_ranks,
        ranks_out: vec![],
        bond_tails: vec![0.0; d - 1],
        rel_error: 0.0,
    };
    if norm == 0.0 || d == 1 {
        let tt = if norm == 0.0 {
            TensorTrain::zeros(modes)?
        } else {
            TensorTrain::from_parts(modes.to_vec(), vec![1, 1], data.to_vec())?
        };
        report.ranks_out = tt.ranks.clone();
        return Ok((tt, report));
    }
    let delta = bond_tol(tol, d);
    let mut ranks = vec![1usize];
    let mut cores: Vec<Vec<f64>> = Vec::with_capacity(d);
    // The working unfolding: (r n_k) x rest, column-major, row index a + r i_k.
    let mut work: Vec<f64> = Vec::new();
    let mut rest = data.len();
    for k in 0..d - 1 {
        let (r0, n) = (ranks[k], modes[k]);
        rest /= n;
        let a = if k == 0 {
            MatRef::from_row_major_slice(data, n, rest)
        } else {
            MatRef::from_column_major_slice(&work, r0 * n, rest)
        };
        let svd = svd_thin(a)?;
        let s_rel: Vec<f64> = svd.s.iter().map(|s| s / norm).collect();
        let r = truncation_rank(&s_rel, delta, max_rank);
        report.bond_tails[k] = s_rel[r..].iter().map(|s| s * s).sum::<f64>().sqrt();
        let mut core = vec![0.0; r0 * n * r];
        MatMut::from_column_major_slice_mut(&mut core, r0 * n, r).copy_from(svd.u.subcols(0, r));
        cores.push(core);
        // Next unfolding: M[b + r i, j'] = s_b V[i rest' + j', b] with rest' = rest / n_{k+1}.
        let n2 = modes[k + 1];
        let rest2 = rest / n2;
        let mut next = vec![0.0; r * rest];
        for b in 0..r {
            let sb = svd.s[b];
            let vcol = svd.v.col(b);
            for i in 0..n2 {
                for j2 in 0..rest2 {
                    next[(b + r * i) + r * n2 * j2] = sb * vcol[i * rest2 + j2];
                }
            }
        }
        clear_avx_upper();
        work = next;
        ranks.push(r);
    }
    ranks.push(1);
    cores.push(work);
    let sw = Sweep {
        modes: modes.to_vec(),
        ranks,
        cores,
        exp: 0,
    };
    let tt = sw.into_tt(d - 1);
    report.rel_error = report.bond_tails.iter().map(|t| t * t).sum::<f64>().sqrt();
    report.ranks_out = tt.ranks.clone();
    Ok((tt, report))
}
