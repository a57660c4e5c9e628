//! The AVX2 + FMA path of the fused product [`super::KrProduct`].

use super::KrProduct;
use std::arch::x86_64::*;

/// Outputs per register tile (twice 6 accumulators for eight rows, two registers for
/// `U V`, one for `U`, one for the weight).
const TILE: usize = 6;

/// # Safety
/// AVX2 and FMA must be available; the operands must satisfy the asserts of
/// [`KrProduct::run`].
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn run(k: &KrProduct<'_>, out: &mut [f64]) {
    // Balanced tiles of at most TILE outputs (10 outputs: two of 5, not 6 + 4).
    let width = k.no.div_ceil(k.no.div_ceil(TILE));
    let mut o0 = 0;
    while o0 < k.no {
        let width = (k.no - o0).min(width);
        // SAFETY: forwarded from this function's contract; `o0 + width <= no`.
        unsafe {
            match width {
                6 => tile::<6>(k, out, o0),
                5 => tile::<5>(k, out, o0),
                4 => tile::<4>(k, out, o0),
                3 => tile::<3>(k, out, o0),
                2 => tile::<2>(k, out, o0),
                _ => tile::<1>(k, out, o0),
            }
        }
        o0 += width;
    }
}

/// Outputs `o0..o0 + T` of every row: four rows per step in registers, then the last
/// `B mod 4` rows one at a time with the same fused operations.
///
/// # Safety
/// As [`run`], and `o0 + T <= no`.
#[allow(clippy::needless_range_loop)]
#[target_feature(enable = "avx2,fma")]
unsafe fn tile<const T: usize>(k: &KrProduct<'_>, out: &mut [f64], o0: usize) {
    let b = k.rows;
    let [sp, sq, so] = k.strides;
    let (vp, wp, op) = (k.v.as_ptr(), k.w.as_ptr(), out.as_mut_ptr());
    let full = b / 4 * 4;
    // SAFETY: rows `s..s + 4 <= B` of columns `p < np`, `q < nq` of U and V, weights at
    // `p sp + q sq + (o0 + o) so <= last < w.len()`, outputs `(o0 + o) B + s + 4 <= no B`
    // (the asserts of `KrProduct::run`).
    unsafe {
        let mut s = 0;
        // Eight rows per step: each broadcast weight serves two registers.
        while s + 8 <= full {
            let mut lo = [_mm256_setzero_pd(); T];
            let mut hi = [_mm256_setzero_pd(); T];
            for p in 0..k.np {
                let (u0, u1) = match k.u {
                    Some(u) => (
                        _mm256_loadu_pd(u.as_ptr().add(s + b * p)),
                        _mm256_loadu_pd(u.as_ptr().add(s + 4 + b * p)),
                    ),
                    None => (_mm256_set1_pd(1.0), _mm256_set1_pd(1.0)),
                };
                for q in 0..k.nq {
                    let x0 = _mm256_mul_pd(u0, _mm256_loadu_pd(vp.add(s + b * q)));
                    let x1 = _mm256_mul_pd(u1, _mm256_loadu_pd(vp.add(s + 4 + b * q)));
                    let wb = wp.add(p * sp + q * sq + o0 * so);
                    for o in 0..T {
                        let w = _mm256_broadcast_sd(&*wb.add(o * so));
                        lo[o] = _mm256_fmadd_pd(x0, w, lo[o]);
                        hi[o] = _mm256_fmadd_pd(x1, w, hi[o]);
                    }
                }
            }
            for o in 0..T {
                _mm256_storeu_pd(op.add(s + b * (o0 + o)), lo[o]);
                _mm256_storeu_pd(op.add(s + 4 + b * (o0 + o)), hi[o]);
            }
            s += 8;
        }
        while s < full {
            let mut acc = [_mm256_setzero_pd(); T];
            for p in 0..k.np {
                let u = match k.u {
                    Some(u) => _mm256_loadu_pd(u.as_ptr().add(s + b * p)),
                    None => _mm256_set1_pd(1.0),
                };
                for q in 0..k.nq {
                    let x = _mm256_mul_pd(u, _mm256_loadu_pd(vp.add(s + b * q)));
                    let wb = wp.add(p * sp + q * sq + o0 * so);
                    for o in 0..T {
                        let w = _mm256_broadcast_sd(&*wb.add(o * so));
                        acc[o] = _mm256_fmadd_pd(x, w, acc[o]);
                    }
                }
            }
            for o in 0..T {
                _mm256_storeu_pd(op.add(s + b * (o0 + o)), acc[o]);
            }
            s += 4;
        }
        while s < b {
            let mut acc = [0.0f64; T];
            for p in 0..k.np {
                let u = match k.u {
                    Some(u) => *u.get_unchecked(s + b * p),
                    None => 1.0,
                };
                for q in 0..k.nq {
                    let x = u * *vp.add(s + b * q);
                    let wb = wp.add(p * sp + q * sq + o0 * so);
                    for o in 0..T {
                        acc[o] = x.mul_add(*wb.add(o * so), acc[o]);
                    }
                }
            }
            for o in 0..T {
                *op.add(s + b * (o0 + o)) = acc[o];
            }
            s += 1;
        }
    }
}
