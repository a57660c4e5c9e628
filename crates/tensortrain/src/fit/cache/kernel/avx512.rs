//! The AVX-512 path of the fused product [`super::KrProduct`].

use super::KrProduct;
use std::arch::x86_64::*;

/// Most outputs per register tile: twice 12 accumulators for sixteen rows, two registers
/// for `U V`, two for `U` (of 32).
const TILE: usize = 12;

/// # Safety
/// AVX-512F, AVX2 and FMA must be available; the operands must satisfy the asserts of
/// [`KrProduct::run_on`].
#[target_feature(enable = "avx512f,avx2,fma")]
pub(super) unsafe fn run(k: &KrProduct<'_>, out: &mut [f64]) {
    // Balanced tiles of at most TILE outputs (10 outputs: one tile).
    let width = k.no.div_ceil(k.no.div_ceil(TILE));
    let mut o0 = 0;
    while o0 < k.no {
        let width = (k.no - o0).min(width);
        // SAFETY: forwarded from this function's contract; `o0 + width <= no`.
        unsafe {
            match width {
                12 => tile::<12>(k, out, o0),
                11 => tile::<11>(k, out, o0),
                10 => tile::<10>(k, out, o0),
                9 => tile::<9>(k, out, o0),
                8 => tile::<8>(k, out, o0),
                7 => tile::<7>(k, out, o0),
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

/// Outputs `o0..o0 + T` of every row: sixteen, then eight rows per step in registers,
/// then the last `B mod 8` rows one at a time with the same fused operations (the AVX2
/// path's operations, row by row).
///
/// # Safety
/// As [`run`], and `o0 + T <= no`.
#[allow(clippy::needless_range_loop)]
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn tile<const T: usize>(k: &KrProduct<'_>, out: &mut [f64], o0: usize) {
    let b = k.rows;
    let [sp, sq, so] = k.strides;
    let (vp, wp, op) = (k.v.as_ptr(), k.w.as_ptr(), out.as_mut_ptr());
    let full = b / 8 * 8;
    // SAFETY: rows `s..s + 8 <= B` of columns `p < np`, `q < nq` of U and V, weights at
    // `p sp + q sq + (o0 + o) so <= last < w.len()`, outputs `(o0 + o) B + s + 8 <= no B`
    // (the asserts of `KrProduct::run_on`).
    unsafe {
        let mut s = 0;
        while s + 16 <= full {
            let mut lo = [_mm512_setzero_pd(); T];
            let mut hi = [_mm512_setzero_pd(); T];
            for p in 0..k.np {
                let (u0, u1) = match k.u {
                    Some(u) => (
                        _mm512_loadu_pd(u.as_ptr().add(s + b * p)),
                        _mm512_loadu_pd(u.as_ptr().add(s + 8 + b * p)),
                    ),
                    None => (_mm512_set1_pd(1.0), _mm512_set1_pd(1.0)),
                };
                for q in 0..k.nq {
                    let x0 = _mm512_mul_pd(u0, _mm512_loadu_pd(vp.add(s + b * q)));
                    let x1 = _mm512_mul_pd(u1, _mm512_loadu_pd(vp.add(s + 8 + b * q)));
                    let wb = wp.add(p * sp + q * sq + o0 * so);
                    for o in 0..T {
                        let w = _mm512_set1_pd(*wb.add(o * so));
                        lo[o] = _mm512_fmadd_pd(x0, w, lo[o]);
                        hi[o] = _mm512_fmadd_pd(x1, w, hi[o]);
                    }
                }
            }
            for o in 0..T {
                _mm512_storeu_pd(op.add(s + b * (o0 + o)), lo[o]);
                _mm512_storeu_pd(op.add(s + 8 + b * (o0 + o)), hi[o]);
            }
            s += 16;
        }
        while s < full {
            let mut acc = [_mm512_setzero_pd(); T];
            for p in 0..k.np {
                let u = match k.u {
                    Some(u) => _mm512_loadu_pd(u.as_ptr().add(s + b * p)),
                    None => _mm512_set1_pd(1.0),
                };
                for q in 0..k.nq {
                    let x = _mm512_mul_pd(u, _mm512_loadu_pd(vp.add(s + b * q)));
                    let wb = wp.add(p * sp + q * sq + o0 * so);
                    for o in 0..T {
                        let w = _mm512_set1_pd(*wb.add(o * so));
                        acc[o] = _mm512_fmadd_pd(x, w, acc[o]);
                    }
                }
            }
            for o in 0..T {
                _mm512_storeu_pd(op.add(s + b * (o0 + o)), acc[o]);
            }
            s += 8;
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
