//! The AVX2 + FMA path of [`super::atb_add`].

use super::KrCols;
use std::arch::x86_64::*;

/// Register tile: `MI x NJ` outputs (12 accumulators, three `K` columns, one `X`).
const MI: usize = 4;
const NJ: usize = 3;

/// # Safety
/// AVX2 and FMA must be available; the operands as asserted by [`super::atb_add`];
/// `KR` is whether `k.u` is present.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn run<const KR: bool>(
    b: usize,
    x: &[f64],
    m: usize,
    k: KrCols<'_>,
    out: &mut [f64],
    upper: bool,
) {
    super::for_tiles(m, k.np * k.nq, upper, [MI, NJ], |t| {
        // SAFETY: forwarded; the tile `i0..i0 + mi`, `j0..j0 + nj` is in range.
        unsafe { tile::<KR>(b, x, m, k, out, t) }
    });
}

/// One tile of at most `MI x NJ` outputs; missing rows or columns of a partial tile
/// repeat the tile's first ones (same operations, results not stored).
///
/// # Safety
/// As [`run`], with `i0 + mi <= m`, `j0 + nj <= np nq`.
#[allow(clippy::needless_range_loop)]
#[target_feature(enable = "avx2,fma")]
unsafe fn tile<const KR: bool>(
    b: usize,
    x: &[f64],
    m: usize,
    k: KrCols<'_>,
    out: &mut [f64],
    [i0, mi, j0, nj]: [usize; 4],
) {
    let xc: [usize; MI] = std::array::from_fn(|t| (i0 + if t < mi { t } else { 0 }) * b);
    let col = |t: usize| j0 + if t < nj { t } else { 0 };
    let uc: [usize; NJ] = std::array::from_fn(|t| col(t) % k.np * b);
    let vc: [usize; NJ] = std::array::from_fn(|t| col(t) / k.np * b);
    let (xp, vp) = (x.as_ptr(), k.v.as_ptr());
    let up = k.u.map_or(vp, |u| u.as_ptr());
    let full = b / 4 * 4;
    // SAFETY: columns `i0 + t < m` of X, `p < np` of U and `q < nq` of V, rows `< B`.
    unsafe {
        let kcol = |j: usize, s: usize| {
            let v = _mm256_loadu_pd(vp.add(vc[j] + s));
            if KR {
                _mm256_mul_pd(_mm256_loadu_pd(up.add(uc[j] + s)), v)
            } else {
                v
            }
        };
        let mut acc = [[_mm256_setzero_pd(); NJ]; MI];
        let mut s = 0;
        while s < full {
            let kv: [__m256d; NJ] = std::array::from_fn(|j| kcol(j, s));
            for i in 0..MI {
                let xv = _mm256_loadu_pd(xp.add(xc[i] + s));
                for j in 0..NJ {
                    acc[i][j] = _mm256_fmadd_pd(xv, kv[j], acc[i][j]);
                }
            }
            s += 4;
        }
        for i in 0..mi {
            for j in 0..nj {
                let mut lanes = [0.0f64; 4];
                _mm256_storeu_pd(lanes.as_mut_ptr(), acc[i][j]);
                let mut tail = 0.0f64;
                for r in full..b {
                    let kv = if KR {
                        *up.add(uc[j] + r) * *vp.add(vc[j] + r)
                    } else {
                        *vp.add(vc[j] + r)
                    };
                    tail = (*xp.add(xc[i] + r)).mul_add(kv, tail);
                }
                out[i0 + i + m * (j0 + j)] +=
                    ((lanes[0] + lanes[1]) + (lanes[2] + lanes[3])) + tail;
            }
        }
    }
}
