//! Vector-matrix kernels of TT evaluation, with run-time CPU-feature dispatch.
//!
//! # What is computed
//! For a core `G` of shape `(r0, n, r1)` (column-major, entry `(a, i, b)` at
//! `a + r0 * (i + n * b)`), the slice `G[:, i, :]` is an `r0 x r1` matrix whose column `b`
//! is contiguous (length `r0`) and starts at `r0 * i + stride * b`, `stride = r0 * n`. A
//! *slice product* of a row vector `v` (length `r0`) with up to four weighted slices is
//!
//! ```text
//! out[b] = sum_s sum_a (w_s v[a]) G[a, i_s, b],     b = 0..r1
//! ```
//!
//! (one slice with `w = 1` for evaluation at a multi-index, the interpolation stencil for
//! evaluation at a point). A kernel call handles `P` points that share the same slices, so
//! each loaded column serves `P` vectors.
//!
//! # Arithmetic, and why it is deterministic
//! Every output entry is accumulated in four lanes: element `a` of segment `s` goes to lane
//! `a mod 4`, in increasing `(s, a)` order, and the lanes are summed as
//! `(l0 + l1) + (l2 + l3)`. The weighted entry `w_s v[a]` is rounded once before it is
//! multiplied. This order is the same for every `P`, every column block and every position of
//! the point in a batch, so a value depends only on its own point and on the kernel path, never
//! on batching or threads. The two paths differ only in rounding: [`EvalKernel::Scalar`]
//! rounds each product, [`EvalKernel::Avx2Fma`] fuses multiply and add.
//!
//! # Dispatch
//! [`EvalKernel::detected`] tests the CPU once (cached in a `OnceLock`) and picks AVX2+FMA when
//! both are present; the build itself targets baseline x86-64, so no `-C target-cpu` is
//! needed. A given machine always picks the same path.

use std::sync::OnceLock;

/// Implementation of the evaluation kernels.
///
/// [`TensorTrain::eval_batch`](crate::TensorTrain::eval_batch) and the other evaluation entry
/// points use [`EvalKernel::detected`]; the `_kernel` variants take one explicitly, e.g. to get
/// the same bytes on machines with different CPUs ([`EvalKernel::Scalar`] runs everywhere).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EvalKernel {
    /// Portable code (SSE2 on x86-64): four lane accumulators, products rounded before the
    /// addition.
    Scalar,
    /// AVX2 with fused multiply-add, four points' columns per register block (x86-64 CPUs
    /// with `avx2` and `fma` only).
    Avx2Fma,
}

impl EvalKernel {
    /// The fastest kernel this CPU supports (detected once, then cached).
    pub fn detected() -> Self {
        static DETECTED: OnceLock<EvalKernel> = OnceLock::new();
        *DETECTED.get_or_init(|| {
            if EvalKernel::Avx2Fma.is_available() {
                EvalKernel::Avx2Fma
            } else {
                EvalKernel::Scalar
            }
        })
    }

    /// Whether this CPU can run the kernel.
    pub fn is_available(self) -> bool {
        match self {
            EvalKernel::Scalar => true,
            EvalKernel::Avx2Fma => avx2_fma_available(),
        }
    }
}

#[cfg(target_arch = "x86_64")]
fn avx2_fma_available() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

#[cfg(not(target_arch = "x86_64"))]
fn avx2_fma_available() -> bool {
    false
}

/// Entries of running vectors a chunk holds (`chunk len * max_rank`): 512 KiB per buffer,
/// so the two buffers stay in a 2 MiB L2 while each slice serves `chunk len / n` points.
const CHUNK_ENTRIES: usize = 64 * 1024;

/// Points per chunk of a batch for TTs of maximal rank `r`.
pub(crate) fn chunk_len(r: usize) -> usize {
    (CHUNK_ENTRIES / r.max(1)).clamp(64, 2048)
}

/// Reusable memory of the chunked batch evaluation.
#[derive(Default)]
pub(crate) struct BatchWs {
    /// Running vectors, one row of `max_rank` entries per point.
    pub cur: Vec<f64>,
    /// Next running vectors.
    pub nxt: Vec<f64>,
    /// Points of the chunk sorted by their group key.
    pub order: Vec<usize>,
    /// Bucket starts of the counting sort.
    pub starts: Vec<usize>,
    /// Group key of each point.
    pub keys: Vec<usize>,
}

impl BatchWs {
    /// Reset the running vectors for `m` points of width `r`: each starts as `e_0` (the
    /// boundary rank `r_0 = 1`).
    pub fn start(&mut self, m: usize, r: usize) {
        self.cur.clear();
        self.cur.resize(m * r, 0.0);
        self.nxt.resize(m * r, 0.0);
        for p in 0..m {
            self.cur[p * r] = 1.0;
        }
    }

    /// Sort `0..keys.len()` by key into `order` (stable, so deterministic); keys `< nkeys`.
    pub fn group(&mut self, nkeys: usize) {
        let m = self.keys.len();
        self.order.clear();
        if nkeys <= 4 * m + 64 {
            self.starts.clear();
            self.starts.resize(nkeys + 1, 0);
            for &k in &self.keys {
                self.starts[k + 1] += 1;
            }
            for j in 0..nkeys {
                self.starts[j + 1] += self.starts[j];
            }
            self.order.resize(m, 0);
            for (p, &k) in self.keys.iter().enumerate() {
                self.order[self.starts[k]] = p;
                self.starts[k] += 1;
            }
        } else {
            self.order.extend(0..m);
            let keys = &self.keys;
            self.order.sort_by_key(|&p| keys[p]);
        }
    }
}

/// Up to four slices `G[:, i_s, :]` of one core, weighted per point.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Slices<'a> {
    /// The core's entries.
    pub data: &'a [f64],
    /// Left rank (length of the input vectors and of each column).
    pub r0: usize,
    /// Right rank (number of outputs).
    pub r1: usize,
    /// Distance between consecutive columns of a slice, `r0 * n`.
    pub stride: usize,
    /// Offsets `r0 * i_s` of the slices; only the first `nseg` are used.
    pub offs: [usize; 4],
    /// Number of slices, 1 to 4.
    pub nseg: usize,
}

impl<'a> Slices<'a> {
    /// The single slice `i` of a core (`data` of shape `(r0, n, r1)`).
    #[inline]
    pub fn one(data: &'a [f64], r0: usize, n: usize, r1: usize, i: usize) -> Self {
        Slices {
            data,
            r0,
            r1,
            stride: r0 * n,
            offs: [r0 * i, 0, 0, 0],
            nseg: 1,
        }
    }
}

/// `out[orows[p] + b] = sum_s sum_a (w[p][s] v[vrows[p] + a]) G[a, i_s, b]` for the `P`
/// points, `b = 0..r1` (see the module docs for the order of operations). With `weighted ==
/// false` the weights are taken as 1 and not multiplied.
///
/// # Panics
/// If a slice, an input vector or an output row is out of bounds, or `kernel` is not
/// available on this CPU.
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn apply<const P: usize>(
    kernel: EvalKernel,
    sl: &Slices<'_>,
    v: &[f64],
    vrows: [usize; P],
    w: &[[f64; 4]; P],
    weighted: bool,
    out: &mut [f64],
    orows: [usize; P],
) {
    assert!((1..=4).contains(&sl.nseg), "1 to 4 slices");
    if sl.r1 == 0 {
        return;
    }
    let last_col = sl.stride * (sl.r1 - 1) + sl.r0;
    for &o in &sl.offs[..sl.nseg] {
        assert!(o + last_col <= sl.data.len(), "slice out of bounds");
    }
    for p in 0..P {
        assert!(vrows[p] + sl.r0 <= v.len(), "input vector out of bounds");
        assert!(orows[p] + sl.r1 <= out.len(), "output row out of bounds");
    }
    match kernel {
        EvalKernel::Scalar => scalar(sl, v, vrows, w, weighted, out, orows),
        #[cfg(target_arch = "x86_64")]
        EvalKernel::Avx2Fma => {
            assert!(avx2_fma_available(), "AVX2+FMA kernel on a CPU without it");
            // SAFETY: the CPU features were checked just above; every slice column, input
            // vector and output row the kernel touches was bounds-checked above.
            unsafe {
                if weighted {
                    avx2::apply::<P, true>(sl, v, vrows, w, out, orows)
                } else {
                    avx2::apply::<P, false>(sl, v, vrows, w, out, orows)
                }
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        EvalKernel::Avx2Fma => panic!("AVX2+FMA kernel on a CPU without it"),
    }
}

/// Portable path: one point and one column at a time, in the documented lane order.
fn scalar<const P: usize>(
    sl: &Slices<'_>,
    v: &[f64],
    vrows: [usize; P],
    w: &[[f64; 4]; P],
    weighted: bool,
    out: &mut [f64],
    orows: [usize; P],
) {
    let r0 = sl.r0;
    let full = r0 / 4 * 4;
    for p in 0..P {
        let x = &v[vrows[p]..vrows[p] + r0];
        for b in 0..sl.r1 {
            let mut s = [0.0f64; 4];
            for (seg, &off) in sl.offs[..sl.nseg].iter().enumerate() {
                let col = &sl.data[off + sl.stride * b..off + sl.stride * b + r0];
                let ws = w[p][seg];
                let (xc, xt) = x.split_at(full);
                let (gc, gt) = col.split_at(full);
                if weighted {
                    for (xx, gg) in xc.chunks_exact(4).zip(gc.chunks_exact(4)) {
                        for l in 0..4 {
                            s[l] += (ws * xx[l]) * gg[l];
                        }
                    }
                    for (l, (xx, gg)) in xt.iter().zip(gt).enumerate() {
                        s[l] += (ws * xx) * gg;
                    }
                } else {
                    for (xx, gg) in xc.chunks_exact(4).zip(gc.chunks_exact(4)) {
                        for l in 0..4 {
                            s[l] += xx[l] * gg[l];
                        }
                    }
                    for (l, (xx, gg)) in xt.iter().zip(gt).enumerate() {
                        s[l] += xx * gg;
                    }
                }
            }
            out[orows[p] + b] = (s[0] + s[1]) + (s[2] + s[3]);
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::Slices;
    use std::arch::x86_64::*;

    /// Sum the lanes of four accumulators: lane `c` of the result is
    /// `(acc[c][0] + acc[c][1]) + (acc[c][2] + acc[c][3])`.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn reduce4(acc: [__m256d; 4]) -> __m256d {
        // Register-only intrinsics (safe under the enabled features on current compilers).
        let t0 = _mm256_hadd_pd(acc[0], acc[1]);
        let t1 = _mm256_hadd_pd(acc[2], acc[3]);
        let lo = _mm256_permute2f128_pd::<0x20>(t0, t1);
        let hi = _mm256_permute2f128_pd::<0x31>(t0, t1);
        _mm256_add_pd(lo, hi)
    }

    /// AVX2+FMA slice product: `P` points times four columns per register block; the
    /// `r0 mod 4` trailing entries are read with masked loads into lanes `0..r0 mod 4`.
    /// A block of fewer than four columns repeats its last column and stores only the valid
    /// outputs, so every output takes the same operations. (No closures here: they would not
    /// inherit the target features on older compilers.)
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA; every column `offs[s] + stride * b + (0..r0)`,
    /// `s < nseg`, `b < r1`, must lie in `sl.data`, every `vrows[p] + (0..r0)` in `v`, and
    /// every `orows[p] + (0..r1)` in `out` (all checked by [`super::apply`]).
    // Index loops keep the register blocks explicit.
    #[allow(clippy::needless_range_loop)]
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn apply<const P: usize, const W: bool>(
        sl: &Slices<'_>,
        v: &[f64],
        vrows: [usize; P],
        w: &[[f64; 4]; P],
        out: &mut [f64],
        orows: [usize; P],
    ) {
        let r0 = sl.r0;
        let full = r0 / 4 * 4;
        let tail = r0 - full;
        let data = sl.data.as_ptr();
        let vp = v.as_ptr();
        let op = out.as_mut_ptr();
        // SAFETY: every pointer below stays in the bounds given by the function's contract
        // (columns `b + c` are clamped to `r1 - 1`); masked-off lanes are not accessed; the
        // features are the caller's contract.
        unsafe {
            // Lanes below `tail` are loaded (sign bit set).
            let mask = _mm256_setr_epi64x(
                if tail > 0 { -1 } else { 0 },
                if tail > 1 { -1 } else { 0 },
                if tail > 2 { -1 } else { 0 },
                0,
            );
            let mut b = 0;
            while b < sl.r1 {
                let nb = (sl.r1 - b).min(4);
                let mut acc = [[_mm256_setzero_pd(); 4]; P];
                for s in 0..sl.nseg {
                    let mut ws = [_mm256_setzero_pd(); P];
                    let mut x = [vp; P];
                    for p in 0..P {
                        ws[p] = _mm256_set1_pd(w[p][s]);
                        x[p] = vp.add(vrows[p]);
                    }
                    let mut g = [data; 4];
                    for (c, gc) in g.iter_mut().enumerate() {
                        *gc = data.add(sl.offs[s] + sl.stride * (b + c.min(nb - 1)));
                    }
                    let mut a = 0;
                    while a < full {
                        let gc = [
                            _mm256_loadu_pd(g[0].add(a)),
                            _mm256_loadu_pd(g[1].add(a)),
                            _mm256_loadu_pd(g[2].add(a)),
                            _mm256_loadu_pd(g[3].add(a)),
                        ];
                        for p in 0..P {
                            let mut xv = _mm256_loadu_pd(x[p].add(a));
                            if W {
                                xv = _mm256_mul_pd(ws[p], xv);
                            }
                            for c in 0..4 {
                                acc[p][c] = _mm256_fmadd_pd(xv, gc[c], acc[p][c]);
                            }
                        }
                        a += 4;
                    }
                    if tail > 0 {
                        let gc = [
                            _mm256_maskload_pd(g[0].add(a), mask),
                            _mm256_maskload_pd(g[1].add(a), mask),
                            _mm256_maskload_pd(g[2].add(a), mask),
                            _mm256_maskload_pd(g[3].add(a), mask),
                        ];
                        for p in 0..P {
                            let mut xv = _mm256_maskload_pd(x[p].add(a), mask);
                            if W {
                                xv = _mm256_mul_pd(ws[p], xv);
                            }
                            for c in 0..4 {
                                acc[p][c] = _mm256_fmadd_pd(xv, gc[c], acc[p][c]);
                            }
                        }
                    }
                }
                for p in 0..P {
                    let res = reduce4(acc[p]);
                    let dst = op.add(orows[p] + b);
                    if nb == 4 {
                        _mm256_storeu_pd(dst, res);
                    } else {
                        let mut tmp = [0.0f64; 4];
                        _mm256_storeu_pd(tmp.as_mut_ptr(), res);
                        std::ptr::copy_nonoverlapping(tmp.as_ptr(), dst, nb);
                    }
                }
                b += 4;
            }
        }
    }
}

#[cfg(test)]
mod tests;
