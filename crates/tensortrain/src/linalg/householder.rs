//! Blocked Householder QR for tall-skinny column-major matrices, with a caller-owned
//! factor that is reused across calls (no allocation once its buffers have grown).
//!
//! ## Storage
//! After [`Qr::factor`] on an `m x c` matrix `A` (column-major, leading dimension `m`), the
//! upper triangle holds `R` (`k x c`, `k = min(m, c)`) and column `j` below the diagonal holds
//! the essential part of the Householder vector `v_j` (implicit leading 1), as in LAPACK's
//! `geqrf`: `A = Q R` with `Q = H_0 H_1 ... H_{k-1}`, `H_j = I - tau_j v_j v_j^T`. Reflectors
//! are grouped in panels of [`PANEL`] columns; each panel keeps the upper triangular `T` of its
//! compact WY form `H_{j0} ... H_{j0+b-1} = I - V T V^T`, so applying `Q` costs two products
//! (faer's gemm) per panel instead of `b` rank-one passes.
//!
//! ## Why not faer's QR
//! faer computes every reflector norm with an overflow-safe three-accumulator pass that
//! dominated rounding at small ranks (a third of the run time for `(r n) x r` cores with
//! `r <= 32`), and its explicit `Q` costs as much as the factorization. Here norms are plain
//! sums of squares, which are accurate whenever the sum lies in `[1e-280, inf)`; outside that
//! range a power-of-two scaled pass takes over, so the factorization stays backward stable
//! (`||A - Q R|| <= c m eps ||A||`) for any finite input. Panel updates process four columns per
//! pass over a reflector (AVX2 + FMA when the CPU has them, detected at run time).

use faer::linalg::matmul::matmul;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, MatMut, MatRef, Par};

/// Columns per panel of the blocked factorization.
pub(crate) const PANEL: usize = 16;

/// Plain sums of squares at least this large are accurate (subnormal terms are negligible).
const SAFE_SUMSQ: f64 = 1e-280;

/// Columns of norm below this are left alone (identity reflector): `1 / (alpha - beta)` would
/// overflow, and the entries dropped from `R` are below `1e-300` in absolute value.
const NEGLIGIBLE: f64 = 1e-300;

#[inline]
fn fast_path() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Euclidean norm of `x`, overflow and underflow safe.
fn norm2(x: &[f64]) -> f64 {
    let s = sumsq(x);
    if s.is_finite() && s >= SAFE_SUMSQ {
        return s.sqrt();
    }
    let m = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    // Scale by an exact power of two near 1 / m.
    let e = m.log2().floor() as i32;
    let f = 2f64.powi(-e);
    let s: f64 = x.iter().map(|v| (v * f) * (v * f)).sum();
    s.sqrt() / f
}

/// Column-major `rows x cols` `src` transposed into column-major `cols x rows` `dst`
/// (`dst[j + cols i] = src[i + rows j]`), in cache-sized tiles.
pub(crate) fn transpose_into(src: &[f64], rows: usize, cols: usize, dst: &mut [f64]) {
    const TILE: usize = 32;
    assert!(src.len() >= rows * cols && dst.len() >= rows * cols);
    let (sp, dp) = (src.as_ptr(), dst.as_mut_ptr());
    let mut j0 = 0;
    while j0 < cols {
        let j1 = (j0 + TILE).min(cols);
        let mut i0 = 0;
        while i0 < rows {
            let i1 = (i0 + TILE).min(rows);
            // The inner loop runs along the side whose other buffer has the smaller stride:
            // a large power-of-two stride in the inner loop thrashes the cache sets.
            if rows < cols {
                for i in i0..i1 {
                    for j in j0..j1 {
                        // SAFETY: i < rows and j < cols; both buffers hold rows * cols entries.
                        unsafe { *dp.add(j + cols * i) = *sp.add(i + rows * j) };
                    }
                }
            } else {
                for j in j0..j1 {
                    for i in i0..i1 {
                        // SAFETY: as above.
                        unsafe { *dp.add(j + cols * i) = *sp.add(i + rows * j) };
                    }
                }
            }
            i0 = i1;
        }
        j0 = j1;
    }
}

fn sumsq(x: &[f64]) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if fast_path() {
        // SAFETY: avx2 and fma were detected at run time.
        return unsafe { avx::sumsq(x) };
    }
    let mut acc = [0.0f64; 4];
    let mut ch = x.chunks_exact(4);
    for c in &mut ch {
        for q in 0..4 {
            acc[q] += c[q] * c[q];
        }
    }
    let tail: f64 = ch.remainder().iter().map(|v| v * v).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// Apply `H = I - tau v v^T` (`v = [1; vt]`) to `ncols` column segments of length
/// `1 + vt.len()`: segment `l` starts at `y[l * ld]`.
fn reflect(vt: &[f64], tau: f64, y: &mut [f64], ld: usize, ncols: usize) {
    if ncols == 0 || tau == 0.0 {
        return;
    }
    let len = vt.len();
    assert!(y.len() >= (ncols - 1) * ld + 1 + len);
    #[cfg(target_arch = "x86_64")]
    if fast_path() {
        // SAFETY: features detected; bounds asserted above.
        unsafe { avx::reflect(vt.as_ptr(), len, tau, y.as_mut_ptr(), ld, ncols) };
        return;
    }
    for l in 0..ncols {
        let seg = &mut y[l * ld..l * ld + 1 + len];
        let (head, tail) = seg.split_first_mut().expect("nonempty");
        let dot: f64 = vt.iter().zip(tail.iter()).map(|(a, b)| a * b).sum();
        let w = tau * (*head + dot);
        *head -= w;
        tail.iter_mut().zip(vt).for_each(|(t, v)| *t -= w * v);
    }
}

/// Unblocked Householder QR of the `rows x cols` block of `a` whose entry `(i, j)` is
/// `a[off + i + j * ld]`; `tau` gets `min(rows, cols)` coefficients.
fn panel_qr(a: &mut [f64], ld: usize, off: usize, rows: usize, cols: usize, tau: &mut [f64]) {
    for (j, tj) in tau.iter_mut().enumerate().take(rows.min(cols)) {
        let start = off + j * ld + j;
        let (left, right) = a.split_at_mut(start + rows - j);
        let (alpha, tail) = left[start..].split_first_mut().expect("j < rows");
        let tn = norm2(tail);
        let norm = alpha.hypot(tn);
        if tn == 0.0 || norm.is_nan() || norm < NEGLIGIBLE {
            *tj = 0.0;
            continue;
        }
        let beta = -norm.copysign(*alpha);
        *tj = (beta - *alpha) / beta;
        let s = 1.0 / (*alpha - beta);
        tail.iter_mut().for_each(|x| *x *= s);
        *alpha = beta;
        if j + 1 < cols {
            // Column j + 1 of the block, row j, lies ld - (rows - j) entries past `right`.
            let skip = ld - (rows - j);
            reflect(tail, *tj, &mut right[skip..], ld, cols - j - 1);
        }
    }
}

/// A Householder QR factorization with its buffers; see the module docs.
#[derive(Clone, Debug, Default)]
pub(crate) struct Qr {
    m: usize,
    c: usize,
    a: Vec<f64>,
    tau: Vec<f64>,
    /// `PANEL x k`: the `T` factor of panel `p` in columns `p PANEL ..`, leading dim `PANEL`.
    t: Vec<f64>,
    /// Scratch for the products of [`Qr::apply_q`] and the trailing updates.
    w: Vec<f64>,
}

impl Qr {
    /// Start an `m x c` factorization: returns the column-major buffer to fill with `A`.
    pub(crate) fn input(&mut self, m: usize, c: usize) -> &mut [f64] {
        self.m = m;
        self.c = c;
        self.a.resize(m * c, 0.0);
        &mut self.a[..m * c]
    }

    /// `k = min(m, c)`, the number of reflectors and the rows of `R`.
    pub(crate) fn k(&self) -> usize {
        self.m.min(self.c)
    }

    /// Factor the matrix given to [`Qr::input`] in place.
    pub(crate) fn factor(&mut self) {
        let (m, c, k) = (self.m, self.c, self.k());
        self.tau.resize(k, 0.0);
        self.t.resize(PANEL * k, 0.0);
        let mut j0 = 0;
        while j0 < k {
            let b = PANEL.min(k - j0);
            panel_qr(
                &mut self.a,
                m,
                j0 * m + j0,
                m - j0,
                b,
                &mut self.tau[j0..j0 + b],
            );
            self.build_t(j0, b);
            if j0 + b < c {
                let (fac, rest) = self.a.split_at_mut((j0 + b) * m);
                let y = MatMut::from_column_major_slice_with_stride_mut(
                    &mut rest[j0..],
                    m - j0,
                    c - j0 - b,
                    m,
                );
                let t = &self.t[j0 * PANEL..];
                apply_block(fac, m, j0, b, t, true, y, &mut self.w);
            }
            j0 += b;
        }
    }

    /// `T` of the panel at `j0` with `b` reflectors: `T_jj = tau_j`,
    /// `T[..j, j] = -tau_j T[..j, ..j] V[:, ..j]^T v_j` (LAPACK `larft`, forward, columnwise).
    fn build_t(&mut self, j0: usize, b: usize) {
        let m = self.m;
        let t = &mut self.t[j0 * PANEL..(j0 + b) * PANEL];
        t.fill(0.0);
        // G = V^T V: the rows below the panel's triangle by one product, the rest by hand.
        let mut g = [0.0f64; PANEL * PANEL];
        let below = m - j0 - b;
        if below > 0 {
            let v2 = MatRef::from_column_major_slice_with_stride(
                &self.a[j0 * m + j0 + b..],
                below,
                b,
                m,
            );
            matmul(
                MatMut::from_column_major_slice_mut(&mut g[..b * b], b, b),
                Accum::Replace,
                v2.transpose(),
                v2,
                1.0,
                Par::Seq,
            );
        }
        let v1 = |q: usize, i: usize| self.a[(j0 + i) * m + j0 + q];
        for j in 0..b {
            let tau = self.tau[j0 + j];
            if tau == 0.0 {
                continue;
            }
            // g_i = v_i^T v_j for i < j; inside the triangle v_i is 1 at row i, v_j 1 at row j.
            let mut gj = [0.0f64; PANEL];
            for (i, gi) in gj.iter_mut().enumerate().take(j) {
                let inner: f64 = (j + 1..b).map(|q| v1(q, i) * v1(q, j)).sum();
                *gi = g[i + b * j] + v1(j, i) + inner;
            }
            let g = gj;
            for i in 0..j {
                let s: f64 = (i..j).map(|l| t[i + l * PANEL] * g[l]).sum();
                t[i + j * PANEL] = -tau * s;
            }
            t[j + j * PANEL] = tau;
        }
    }

    /// Copy `R` (`k x c`, upper trapezoidal) into `out`, zeros below the diagonal.
    pub(crate) fn r_into(&self, mut out: MatMut<'_, f64>) {
        let (m, c, k) = (self.m, self.c, self.k());
        assert!(out.nrows() == k && out.ncols() == c);
        for j in 0..c {
            for i in 0..k {
                out[(i, j)] = if i <= j { self.a[i + j * m] } else { 0.0 };
            }
        }
    }

    /// `Y <- Q Y` for an `m x p` matrix `y`.
    pub(crate) fn apply_q(&mut self, mut y: MatMut<'_, f64>) {
        let (m, k) = (self.m, self.k());
        assert_eq!(y.nrows(), m);
        let mut j0 = (k.saturating_sub(1) / PANEL) * PANEL;
        loop {
            if j0 < k {
                let b = PANEL.min(k - j0);
                let t = &self.t[j0 * PANEL..];
                let yp = y.rb_mut().subrows_mut(j0, m - j0);
                apply_block(&self.a, m, j0, b, t, false, yp, &mut self.w);
            }
            if j0 == 0 {
                break;
            }
            j0 -= PANEL;
        }
    }
}

/// `Y <- (I - V T V^T) Y` (or with `T^T` when `transpose`), `V` the `b` reflectors of the
/// panel at `j0` (rows `j0..m` of the factored `a`), `Y` the matching `(m - j0) x p` rows.
#[allow(clippy::too_many_arguments)]
fn apply_block(
    a: &[f64],
    m: usize,
    j0: usize,
    b: usize,
    t: &[f64],
    transpose: bool,
    mut y: MatMut<'_, f64>,
    w: &mut Vec<f64>,
) {
    let p = y.ncols();
    if p == 0 {
        return;
    }
    // V1: the unit lower triangle (b x b) made explicit; V2: the rows below, a view.
    let need = b * b + 2 * b * p;
    if w.len() < need {
        w.resize(need, 0.0);
    }
    let (v1, rest) = w.split_at_mut(b * b);
    let (w1, w2) = rest.split_at_mut(b * p);
    for j in 0..b {
        for i in 0..b {
            v1[i + j * b] = match i.cmp(&j) {
                std::cmp::Ordering::Less => 0.0,
                std::cmp::Ordering::Equal => 1.0,
                std::cmp::Ordering::Greater => a[(j0 + j) * m + j0 + i],
            };
        }
    }
    let v1 = MatRef::from_column_major_slice(v1, b, b);
    let v2 = MatRef::from_column_major_slice_with_stride(&a[j0 * m + j0 + b..], m - j0 - b, b, m);
    let t = MatRef::from_column_major_slice_with_stride(t, b, b, PANEL);
    let op_t = if transpose { t.transpose() } else { t };
    let mut w1 = MatMut::from_column_major_slice_mut(&mut w1[..b * p], b, p);
    let mut w2 = MatMut::from_column_major_slice_mut(&mut w2[..b * p], b, p);
    let (mut y1, mut y2) = y.rb_mut().split_at_row_mut(b);
    matmul(
        w1.rb_mut(),
        Accum::Replace,
        v1.transpose(),
        y1.rb(),
        1.0,
        Par::Seq,
    );
    matmul(
        w1.rb_mut(),
        Accum::Add,
        v2.transpose(),
        y2.rb(),
        1.0,
        Par::Seq,
    );
    matmul(w2.rb_mut(), Accum::Replace, op_t, w1.rb(), 1.0, Par::Seq);
    matmul(y1.rb_mut(), Accum::Add, v1, w2.rb(), -1.0, Par::Seq);
    matmul(y2.rb_mut(), Accum::Add, v2, w2.rb(), -1.0, Par::Seq);
}

#[cfg(target_arch = "x86_64")]
mod avx {
    use std::arch::x86_64::*;

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn hsum(v: __m256d) -> f64 {
        let lo = _mm256_castpd256_pd128(v);
        let hi = _mm256_extractf128_pd(v, 1);
        let s = _mm_add_pd(lo, hi);
        let h = _mm_unpackhi_pd(s, s);
        _mm_cvtsd_f64(_mm_add_sd(s, h))
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn sumsq(x: &[f64]) -> f64 {
        let p = x.as_ptr();
        let n = x.len();
        let (mut a0, mut a1) = (_mm256_setzero_pd(), _mm256_setzero_pd());
        let mut i = 0;
        while i + 8 <= n {
            let u = _mm256_loadu_pd(p.add(i));
            let v = _mm256_loadu_pd(p.add(i + 4));
            a0 = _mm256_fmadd_pd(u, u, a0);
            a1 = _mm256_fmadd_pd(v, v, a1);
            i += 8;
        }
        let mut s = hsum(_mm256_add_pd(a0, a1));
        while i < n {
            s += *p.add(i) * *p.add(i);
            i += 1;
        }
        s
    }

    /// See `super::reflect`; `y` points at the head of the first segment.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn reflect(
        v: *const f64,
        len: usize,
        tau: f64,
        y: *mut f64,
        ld: usize,
        ncols: usize,
    ) {
        let mut l = 0;
        while l + 4 <= ncols {
            let c = [
                y.add(l * ld),
                y.add((l + 1) * ld),
                y.add((l + 2) * ld),
                y.add((l + 3) * ld),
            ];
            let mut a = [_mm256_setzero_pd(); 4];
            let mut b = [_mm256_setzero_pd(); 4];
            let mut i = 0;
            while i + 8 <= len {
                let v0 = _mm256_loadu_pd(v.add(i));
                let v1 = _mm256_loadu_pd(v.add(i + 4));
                for q in 0..4 {
                    a[q] = _mm256_fmadd_pd(v0, _mm256_loadu_pd(c[q].add(1 + i)), a[q]);
                    b[q] = _mm256_fmadd_pd(v1, _mm256_loadu_pd(c[q].add(5 + i)), b[q]);
                }
                i += 8;
            }
            let mut w = [0.0f64; 4];
            for q in 0..4 {
                let mut s = hsum(_mm256_add_pd(a[q], b[q]));
                for t in i..len {
                    s += *v.add(t) * *c[q].add(1 + t);
                }
                w[q] = tau * (*c[q] + s);
                *c[q] -= w[q];
            }
            let wv = [
                _mm256_set1_pd(w[0]),
                _mm256_set1_pd(w[1]),
                _mm256_set1_pd(w[2]),
                _mm256_set1_pd(w[3]),
            ];
            let mut i = 0;
            while i + 4 <= len {
                let vv = _mm256_loadu_pd(v.add(i));
                for q in 0..4 {
                    let p = c[q].add(1 + i);
                    _mm256_storeu_pd(p, _mm256_fnmadd_pd(wv[q], vv, _mm256_loadu_pd(p)));
                }
                i += 4;
            }
            for t in i..len {
                for q in 0..4 {
                    *c[q].add(1 + t) -= w[q] * *v.add(t);
                }
            }
            l += 4;
        }
        while l < ncols {
            let c = y.add(l * ld);
            let (mut a0, mut a1) = (_mm256_setzero_pd(), _mm256_setzero_pd());
            let mut i = 0;
            while i + 8 <= len {
                a0 = _mm256_fmadd_pd(_mm256_loadu_pd(v.add(i)), _mm256_loadu_pd(c.add(1 + i)), a0);
                a1 = _mm256_fmadd_pd(
                    _mm256_loadu_pd(v.add(i + 4)),
                    _mm256_loadu_pd(c.add(5 + i)),
                    a1,
                );
                i += 8;
            }
            let mut s = hsum(_mm256_add_pd(a0, a1));
            for t in i..len {
                s += *v.add(t) * *c.add(1 + t);
            }
            let w = tau * (*c + s);
            *c -= w;
            let wv = _mm256_set1_pd(w);
            let mut i = 0;
            while i + 4 <= len {
                let p = c.add(1 + i);
                _mm256_storeu_pd(
                    p,
                    _mm256_fnmadd_pd(wv, _mm256_loadu_pd(v.add(i)), _mm256_loadu_pd(p)),
                );
                i += 4;
            }
            for t in i..len {
                *c.add(1 + t) -= w * *v.add(t);
            }
            l += 1;
        }
    }
}

#[cfg(test)]
mod tests;
