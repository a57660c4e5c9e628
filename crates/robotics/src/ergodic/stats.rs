//! The time-averaged statistics `W(t)` as a TT in a fixed-capacity buffer (thesis 3.4,
//! Algorithm 3), and the contractions of the control loop.
//!
//! ## Layout
//! The running sum `S_n = sum_{s <= n} Phi(x_s)` (so `W = S_n / n`) is a TT whose every core
//! lives in a block of `ld x K x ld` entries, `ld` = rank cap + rounding period: entry
//! `(a, i, b)` of core `k` is at `k ld^2 K + a + ld (i + K b)`, and every entry outside the
//! active `r_{k-1} x K x r_k` block is zero. Adding the rank-1 TT `Phi(x)` then writes one new
//! slice per core (block-diagonal concatenation) without moving anything, and the right
//! unfolding of each core is a column-major matrix with leading dimension `ld`.
//!
//! ## Weighted rounding
//! The buffer holds `D (.) S` with a separable weight `D = delta_0 (x) .. (x) delta_{d-1}`,
//! `delta_i(k)^2 = (1 + k^2)^{-(d+1)/(2d)}`, so appending stays rank 1 and rounding is in the
//! `D^2`-weighted norm. By the AM-GM inequality `D_k^2 >= Lambda_k`, so the rounding error
//! of `W` measured the way the ergodic metric measures it is at most the weighted error.
//! Plain Frobenius rounding treats all frequencies alike, while the point mass `Phi(x)`
//! spreads its energy evenly over them: with a rank cap of 12 in 6-D it threw away what the
//! metric needs and the metric grew over time; weighted, it decreases like the exact
//! controller's (measured: 8.7e-5 after 20000 steps in 6-D, K = 10, 6 components).
//!
//! ## Rounding without allocation
//! Gram-matrix rounding with `ld x ld` eigendecompositions (faer's self-adjoint EVD on a
//! preallocated stack):
//! 1. right to left, `B = right(G_k) = V diag(l) V^T`-factored through `B B^T`: the new core
//!    is `diag(l)^{-1/2} V^T B` (orthonormal rows) and `V diag(l)^{1/2}` moves into core
//!    `k - 1`; directions with `l_j <= l_max (1000 eps)^2` (numerically zero) are dropped;
//! 2. left to right, with the right part orthonormal, `M = left(G_k)` through `M^T M =
//!    V diag(s^2) V^T`: keep the largest `r` singular values whose discarded tail is at most
//!    `tol ||S|| / sqrt(d - 1)`, capped at the rank cap; core `k` becomes `M V_r
//!    diag(s_r)^{-1}` and `diag(s_r) V_r^T` moves into core `k + 1`.
//!
//! The Gram route squares the condition number: singular values below about `1e-8` of the
//! largest lose relative accuracy, far below the tolerances used for `W(t)` (`1e-4` and up).

use faer::diag::DiagMut;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self_adjoint_evd, self_adjoint_evd_scratch, ComputeEigenvectors};
use faer::linalg::matmul::matmul;
use faer::reborrow::ReborrowMut;
use faer::{Accum, MatMut, MatRef, Par};
use tensortrain::TensorTrain;

/// Relative floor on the eigenvalues of a Gram matrix (squared singular values) below which a
/// direction is numerically zero: Gram eigenvalues carry absolute errors of a few `eps
/// l_max`, so singular values below about `sqrt(1000 eps) = 5e-7` of the largest are noise.
const EIG_FLOOR: f64 = 1000.0 * f64::EPSILON;

pub(crate) struct Stats {
    d: usize,
    n: usize,
    ld: usize,
    max_rank: usize,
    tol: f64,
    ranks: Vec<usize>,
    cores: Vec<f64>,
    count: usize,
    /// Per-axis weights `delta_i(k)` (axis-major, `d K`): the buffer holds `D (.) S` with
    /// `D = delta_0 (x) .. (x) delta_{d-1}`, so rounding is in the `D^2`-weighted norm.
    delta: Vec<f64>,
    scaled: Vec<f64>,
    gram: Vec<f64>,
    evec: Vec<f64>,
    eval: Vec<f64>,
    fac1: Vec<f64>,
    fac2: Vec<f64>,
    tmp: Vec<f64>,
    mem: MemBuffer,
}

impl std::fmt::Debug for Stats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Stats")
            .field("ranks", &self.ranks)
            .field("count", &self.count)
            .field("ld", &self.ld)
            .finish_non_exhaustive()
    }
}

impl Stats {
    pub(crate) fn new(
        d: usize,
        n: usize,
        max_rank: usize,
        period: usize,
        tol: f64,
        delta: Vec<f64>,
    ) -> Self {
        assert_eq!(delta.len(), d * n, "one weight per axis and basis function");
        let ld = max_rank + period;
        let blk = ld * n * ld;
        let mut ranks = vec![0; d + 1];
        ranks[0] = 1;
        ranks[d] = 1;
        let req = self_adjoint_evd_scratch::<f64>(
            ld,
            ComputeEigenvectors::Yes,
            Par::Seq,
            Default::default(),
        );
        Stats {
            d,
            n,
            ld,
            max_rank,
            tol,
            ranks,
            cores: vec![0.0; d * blk],
            count: 0,
            scaled: vec![0.0; d * n],
            delta,
            gram: vec![0.0; ld * ld],
            evec: vec![0.0; ld * ld],
            eval: vec![0.0; ld],
            fac1: vec![0.0; ld * ld],
            fac2: vec![0.0; ld * ld],
            tmp: vec![0.0; blk],
            mem: MemBuffer::new(req),
        }
    }

    pub(crate) fn ld(&self) -> usize {
        self.ld
    }
    pub(crate) fn count(&self) -> usize {
        self.count
    }
    pub(crate) fn ranks(&self) -> &[usize] {
        &self.ranks
    }
    /// Whether another rank-1 term fits without rounding.
    pub(crate) fn full(&self) -> bool {
        self.ranks[1..self.d].iter().any(|&r| r >= self.ld)
    }
    fn blk(&self) -> usize {
        self.ld * self.n * self.ld
    }
    /// Core `k` (padded block) of `D (.) S`.
    pub(crate) fn core(&self, k: usize) -> &[f64] {
        let b = self.blk();
        &self.cores[k * b..(k + 1) * b]
    }
    /// Core `k` of `D (.) S` beside `lam`, core `k` of a weights TT, for the transfers.
    pub(crate) fn pair<'a>(&'a self, k: usize, lam: tensortrain::CoreRef<'a>) -> CorePair<'a> {
        CorePair {
            s: self.core(k),
            ld: self.ld,
            n: self.n,
            rs: (self.ranks[k], self.ranks[k + 1]),
            lam,
        }
    }

    pub(crate) fn reset(&mut self) {
        self.cores.iter_mut().for_each(|v| *v = 0.0);
        self.ranks.iter_mut().for_each(|r| *r = 0);
        self.ranks[0] = 1;
        self.ranks[self.d] = 1;
        self.count = 0;
    }

    /// Add `Phi(x)` given the per-axis basis values `phi` (`d K`, axis-major).
    ///
    /// # Panics
    /// If the buffer is full (see [`Stats::full`]).
    pub(crate) fn append(&mut self, phi: &[f64]) {
        let (d, n, ld, blk) = (self.d, self.n, self.ld, self.blk());
        for (s, (p, w)) in self.scaled.iter_mut().zip(phi.iter().zip(&self.delta)) {
            *s = p * w;
        }
        let phi = &self.scaled;
        self.count += 1;
        if d == 1 {
            for i in 0..n {
                self.cores[ld * i] += phi[i];
            }
            return;
        }
        assert!(!self.full(), "statistics buffer full: round first");
        for k in 0..d {
            let a = if k == 0 { 0 } else { self.ranks[k] };
            let b = if k + 1 == d { 0 } else { self.ranks[k + 1] };
            let core = &mut self.cores[k * blk..(k + 1) * blk];
            for i in 0..n {
                core[a + ld * (i + n * b)] = phi[k * n + i];
            }
        }
        for k in 1..d {
            self.ranks[k] += 1;
        }
    }

    /// Symmetric EVD of `gram[..m*m]` (lower part) into `eval` (ascending) and `evec`.
    fn evd(&mut self, m: usize) -> bool {
        let a = MatRef::from_column_major_slice(&self.gram[..m * m], m, m);
        let u = MatMut::from_column_major_slice_mut(&mut self.evec[..m * m], m, m);
        let s = DiagMut::from_slice_mut(&mut self.eval[..m]);
        let stack = MemStack::new(&mut self.mem);
        self_adjoint_evd(a, s, Some(u), Par::Seq, stack, Default::default()).is_ok()
    }

    /// Round to relative accuracy `tol` and the rank cap (see the module docs).
    pub(crate) fn round(&mut self) {
        let d = self.d;
        if d == 1 || self.ranks[1..d].contains(&0) {
            return;
        }
        let (n, ld, blk) = (self.n, self.ld, self.blk());
        for k in (1..d).rev() {
            let (r0, r1) = (self.ranks[k], self.ranks[k + 1]);
            let m = n * r1;
            {
                let core = &self.cores[k * blk..(k + 1) * blk];
                let len = (m - 1) * ld + r0;
                let b = MatRef::from_column_major_slice_with_stride(&core[..len], r0, m, ld);
                let h = MatMut::from_column_major_slice_mut(&mut self.gram[..r0 * r0], r0, r0);
                matmul(h, Accum::Replace, b, b.transpose(), 1.0, Par::Seq);
            }
            if !self.evd(r0) {
                self.reset_keep_count();
                return;
            }
            let lmax = self.eval[r0 - 1];
            if !(lmax > 0.0 && lmax.is_finite()) {
                self.reset_keep_count();
                return;
            }
            let q = (0..r0).filter(|&j| self.eval[j] > lmax * EIG_FLOOR).count();
            for c in 0..q {
                let jc = r0 - 1 - c;
                let s = self.eval[jc].sqrt();
                for a in 0..r0 {
                    let v = self.evec[a + r0 * jc];
                    self.fac1[a + r0 * c] = v / s;
                    self.fac2[a + r0 * c] = v * s;
                }
            }
            // New core k: fac1^T B (q x m), leading dimension ld.
            {
                let core = &self.cores[k * blk..(k + 1) * blk];
                let len = (m - 1) * ld + r0;
                let b = MatRef::from_column_major_slice_with_stride(&core[..len], r0, m, ld);
                let f = MatRef::from_column_major_slice(&self.fac1[..r0 * q], r0, q);
                let lenq = (m - 1) * ld + q;
                let out = MatMut::from_column_major_slice_with_stride_mut(
                    &mut self.tmp[..lenq],
                    q,
                    m,
                    ld,
                );
                matmul(out, Accum::Replace, f.transpose(), b, 1.0, Par::Seq);
            }
            let core = &mut self.cores[k * blk..(k + 1) * blk];
            for col in 0..m {
                core[ld * col..ld * col + q].copy_from_slice(&self.tmp[ld * col..ld * col + q]);
                core[ld * col + q..ld * col + r0]
                    .iter_mut()
                    .for_each(|v| *v = 0.0);
            }
            // Core k-1: left(G_{k-1}) fac2 (p0 n x q).
            let p0 = self.ranks[k - 1];
            self.mul_left_into_tmp(k - 1, p0, r0, q);
            self.copy_cols_back(k - 1, p0, r0, q);
            self.ranks[k] = q;
        }
        let nrm2: f64 = self.core(0).iter().map(|v| v * v).sum();
        let delta2 = self.tol * self.tol * nrm2 / (d - 1) as f64;
        for k in 0..d - 1 {
            let (p0, r1) = (self.ranks[k], self.ranks[k + 1]);
            // Gram M^T M = sum_i G_i^T G_i.
            {
                let core = &self.cores[k * blk..(k + 1) * blk];
                let mut h = MatMut::from_column_major_slice_mut(&mut self.gram[..r1 * r1], r1, r1);
                for i in 0..n {
                    let off = ld * i;
                    let len = (r1 - 1) * ld * n + p0;
                    let gi = MatRef::from_column_major_slice_with_stride(
                        &core[off..off + len],
                        p0,
                        r1,
                        ld * n,
                    );
                    let acc = if i == 0 { Accum::Replace } else { Accum::Add };
                    matmul(h.rb_mut(), acc, gi.transpose(), gi, 1.0, Par::Seq);
                }
            }
            if !self.evd(r1) {
                self.reset_keep_count();
                return;
            }
            let lmax = self.eval[r1 - 1];
            if !(lmax > 0.0 && lmax.is_finite()) {
                self.reset_keep_count();
                return;
            }
            let mut r = (0..r1).filter(|&j| self.eval[j] > lmax * EIG_FLOOR).count();
            let mut tail = (0..r1 - r).map(|j| self.eval[j].max(0.0)).sum::<f64>();
            while r > 1 {
                let next = tail + self.eval[r1 - r].max(0.0);
                if next > delta2 {
                    break;
                }
                tail = next;
                r -= 1;
            }
            let r = r.min(self.max_rank).max(1);
            for c in 0..r {
                let jc = r1 - 1 - c;
                let s = self.eval[jc].max(0.0).sqrt();
                for b in 0..r1 {
                    let v = self.evec[b + r1 * jc];
                    // fac1: r1 x r (M V_r / s); fac2: r x r1 (s V_r^T).
                    self.fac1[b + r1 * c] = if s > 0.0 { v / s } else { 0.0 };
                    self.fac2[c + r * b] = v * s;
                }
            }
            // Core k: left(G_k) fac1.
            std::mem::swap(&mut self.fac1, &mut self.fac2);
            self.mul_left_into_tmp(k, p0, r1, r);
            self.copy_cols_back(k, p0, r1, r);
            std::mem::swap(&mut self.fac1, &mut self.fac2);
            // Core k+1: fac2 right(G_{k+1}).
            let s1 = self.ranks[k + 2];
            let m = n * s1;
            {
                let core = &self.cores[(k + 1) * blk..(k + 2) * blk];
                let len = (m - 1) * ld + r1;
                let b = MatRef::from_column_major_slice_with_stride(&core[..len], r1, m, ld);
                let f = MatRef::from_column_major_slice(&self.fac2[..r * r1], r, r1);
                let lenr = (m - 1) * ld + r;
                let out = MatMut::from_column_major_slice_with_stride_mut(
                    &mut self.tmp[..lenr],
                    r,
                    m,
                    ld,
                );
                matmul(out, Accum::Replace, f, b, 1.0, Par::Seq);
            }
            let core = &mut self.cores[(k + 1) * blk..(k + 2) * blk];
            for col in 0..m {
                core[ld * col..ld * col + r].copy_from_slice(&self.tmp[ld * col..ld * col + r]);
                core[ld * col + r..ld * col + r1]
                    .iter_mut()
                    .for_each(|v| *v = 0.0);
            }
            self.ranks[k + 1] = r;
        }
        tensortrain::linalg::clear_avx_upper();
    }

    /// `tmp[(a, i, c)] = sum_b G_k[a, i, b] F[b, c]` with `F = fac2` (`r x q`, leading
    /// dimension `r`), for `a < p0`.
    fn mul_left_into_tmp(&mut self, k: usize, p0: usize, r: usize, q: usize) {
        let (n, ld, blk) = (self.n, self.ld, self.blk());
        let core = &self.cores[k * blk..(k + 1) * blk];
        let tmp = &mut self.tmp;
        for c in 0..q {
            for i in 0..n {
                tmp[ld * (i + n * c)..ld * (i + n * c) + p0]
                    .iter_mut()
                    .for_each(|v| *v = 0.0);
            }
            for b in 0..r {
                let f = self.fac2[b + r * c];
                if f == 0.0 {
                    continue;
                }
                for i in 0..n {
                    let src = &core[ld * (i + n * b)..ld * (i + n * b) + p0];
                    let dst = &mut tmp[ld * (i + n * c)..ld * (i + n * c) + p0];
                    for (o, s) in dst.iter_mut().zip(src) {
                        *o += f * s;
                    }
                }
            }
        }
    }

    /// Copy the first `q` right-index slices of `tmp` into core `k` and zero slices `q..r`.
    fn copy_cols_back(&mut self, k: usize, p0: usize, r: usize, q: usize) {
        let (n, ld, blk) = (self.n, self.ld, self.blk());
        let core = &mut self.cores[k * blk..(k + 1) * blk];
        for c in 0..r {
            for i in 0..n {
                let o = ld * (i + n * c);
                if c < q {
                    core[o..o + p0].copy_from_slice(&self.tmp[o..o + p0]);
                } else {
                    core[o..o + p0].iter_mut().for_each(|v| *v = 0.0);
                }
            }
        }
    }

    fn reset_keep_count(&mut self) {
        let c = self.count;
        self.reset();
        self.count = c;
    }

    /// `S / count` as a compact TT (allocates; zero TT before the first step).
    pub(crate) fn average(&self) -> TensorTrain {
        let (d, n, ld) = (self.d, self.n, self.ld);
        if self.count == 0 || self.ranks[1..d].contains(&0) {
            return TensorTrain::zeros(&vec![n; d]).expect("valid modes");
        }
        let mut data = Vec::new();
        for k in 0..d {
            let (r0, r1) = (self.ranks[k], self.ranks[k + 1]);
            let core = self.core(k);
            let scale = if k == 0 { 1.0 / self.count as f64 } else { 1.0 };
            for b in 0..r1 {
                for i in 0..n {
                    let w = scale / self.delta[k * n + i];
                    for a in 0..r0 {
                        data.push(w * core[a + ld * (i + n * b)]);
                    }
                }
            }
        }
        TensorTrain::from_parts(vec![n; d], self.ranks.clone(), data).expect("consistent parts")
    }
}

/// Core `k` of the stored `D (.) S` (a padded block with leading dimension `ld`, active part
/// `rs.0 x n x rs.1`) beside core `k` of a weights TT `lam`: the two cores that every transfer
/// of the control step contracts together ([`Stats::pair`]).
#[derive(Clone, Copy)]
pub(crate) struct CorePair<'a> {
    s: &'a [f64],
    ld: usize,
    n: usize,
    rs: (usize, usize),
    lam: tensortrain::CoreRef<'a>,
}

impl CorePair<'_> {
    /// Left transfer, contracted with `v` on the shared mode: `out[b' + rs1 a'] = sum_j v_j
    /// sum_{a, b} x[b + rs0 a] lam[a, j, a'] S[b, j, b']`. `y` is scratch of at least
    /// `rs1 * rl0`.
    pub(crate) fn left(&self, x: &[f64], v: &[f64], y: &mut [f64], out: &mut [f64]) {
        let (s, ld, n, lam) = (self.s, self.ld, self.n, self.lam);
        let (rs0, rs1) = self.rs;
        let (rl0, rl1) = (lam.r0, lam.r1);
        out[..rs1 * rl1].iter_mut().for_each(|o| *o = 0.0);
        for j in 0..n {
            let vj = v[j];
            if vj == 0.0 {
                continue;
            }
            for a in 0..rl0 {
                let xa = &x[rs0 * a..rs0 * a + rs0];
                for bp in 0..rs1 {
                    let col = &s[ld * (j + n * bp)..ld * (j + n * bp) + rs0];
                    y[bp + rs1 * a] = dot(col, xa);
                }
            }
            for ap in 0..rl1 {
                for a in 0..rl0 {
                    let f = vj * lam.data[a + rl0 * (j + n * ap)];
                    if f == 0.0 {
                        continue;
                    }
                    let (src, dst) = (
                        &y[rs1 * a..rs1 * a + rs1],
                        &mut out[rs1 * ap..rs1 * ap + rs1],
                    );
                    for (o, s) in dst.iter_mut().zip(src) {
                        *o += f * s;
                    }
                }
            }
        }
    }

    /// Right transfer: `out[b + rs0 a] = sum_j v_j sum_{a', b'} lam[a, j, a'] S[b, j, b']
    /// r[b' + rs1 a']`. `z` is scratch of at least `rs1 * rl0`.
    pub(crate) fn right(&self, r: &[f64], v: &[f64], z: &mut [f64], out: &mut [f64]) {
        let (s, ld, n, lam) = (self.s, self.ld, self.n, self.lam);
        let (rs0, rs1) = self.rs;
        let (rl0, rl1) = (lam.r0, lam.r1);
        out[..rs0 * rl0].iter_mut().for_each(|o| *o = 0.0);
        for j in 0..n {
            let vj = v[j];
            if vj == 0.0 {
                continue;
            }
            for a in 0..rl0 {
                let za = &mut z[rs1 * a..rs1 * a + rs1];
                za.iter_mut().for_each(|o| *o = 0.0);
                for ap in 0..rl1 {
                    let f = vj * lam.data[a + rl0 * (j + n * ap)];
                    if f == 0.0 {
                        continue;
                    }
                    for (o, s) in za.iter_mut().zip(&r[rs1 * ap..rs1 * ap + rs1]) {
                        *o += f * s;
                    }
                }
            }
            for a in 0..rl0 {
                let dst = &mut out[rs0 * a..rs0 * a + rs0];
                for bp in 0..rs1 {
                    let f = z[bp + rs1 * a];
                    if f == 0.0 {
                        continue;
                    }
                    let col = &s[ld * (j + n * bp)..ld * (j + n * bp) + rs0];
                    for (o, c) in dst.iter_mut().zip(col) {
                        *o += f * c;
                    }
                }
            }
        }
    }
}

#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    // Four accumulators: vectorizes and shortens the dependency chain.
    let mut acc = [0.0; 4];
    let chunks = a.len() / 4;
    for c in 0..chunks {
        for l in 0..4 {
            acc[l] += a[4 * c + l] * b[4 * c + l];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for i in 4 * chunks..a.len() {
        s += a[i] * b[i];
    }
    s
}
