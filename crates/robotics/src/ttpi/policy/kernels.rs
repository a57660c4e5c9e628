//! The small dense kernels of the policy search: vector-matrix sums through node-major core
//! slices and dot products, each adding its terms in a fixed order (the same bytes on
//! every run and thread count; the search compiles them for AVX2 where the CPU has it).

use tensortrain::domain::InterpWeights;

/// `out = v G(x)` through the node-major core `g` (`n` blocks of `r0 x r1`, row-major) at
/// the interpolation stencil `st`: the stencil's blocks weighted by its weights
/// ([`vecmat_into`]).
#[inline(always)]
pub(super) fn stencil_into(
    g: &[f64],
    r0: usize,
    r1: usize,
    st: &InterpWeights,
    v: &[f64],
    out: &mut [f64],
) {
    let mut blocks = [(&g[..0], 0.0); 4];
    let mut len = 0;
    for (i, wi) in st.pairs() {
        blocks[len] = (&g[i * r0 * r1..(i + 1) * r0 * r1], wi);
        len += 1;
    }
    vecmat_into(&blocks[..len], v, r1, out);
}

/// `out = sum_t sum_a (w_t v_a) B_t[a, :]` for row-major `r0 x r1` blocks `B_t` with weights
/// `w_t` (`r0 = v.len()`), the terms added to each element in the order `t`, then `a`:
/// exactly the bytes of `out = 0` followed by one axpy `out += (w_t v_a) B_t[a, :]` per
/// `(t, a)`, but with each group of up to [`VECMAT_LANES`] outputs held in registers over
/// the whole sum (one store each, where the axpys stored and reloaded every output once per
/// term).
#[inline(always)]
pub(super) fn vecmat_into(blocks: &[(&[f64], f64)], v: &[f64], r1: usize, out: &mut [f64]) {
    let mut b0 = 0;
    while b0 + VECMAT_LANES <= r1 {
        vecmat_lanes::<VECMAT_LANES>(blocks, v, r1, b0, out);
        b0 += VECMAT_LANES;
    }
    if b0 + 4 <= r1 {
        vecmat_lanes::<4>(blocks, v, r1, b0, out);
        b0 += 4;
    }
    match r1 - b0 {
        0 => {}
        1 => vecmat_lanes::<1>(blocks, v, r1, b0, out),
        2 => vecmat_lanes::<2>(blocks, v, r1, b0, out),
        3 => vecmat_lanes::<3>(blocks, v, r1, b0, out),
        _ => unreachable!("fewer than 4 outputs left"),
    }
}

/// Outputs per register group of [`vecmat_into`] (two AVX2 registers).
const VECMAT_LANES: usize = 8;

/// Outputs `b0..b0 + W` of [`vecmat_into`].
#[inline(always)]
fn vecmat_lanes<const W: usize>(
    blocks: &[(&[f64], f64)],
    v: &[f64],
    r1: usize,
    b0: usize,
    out: &mut [f64],
) {
    let mut acc = [0.0f64; W];
    for &(block, w) in blocks {
        for (row, &va) in block.chunks_exact(r1).zip(v) {
            let c = w * va;
            let row = &row[b0..b0 + W];
            for l in 0..W {
                acc[l] += c * row[l];
            }
        }
    }
    out[b0..b0 + W].copy_from_slice(&acc);
}

/// `sum_i a_i b_i` over the shorter length, with four accumulators (in a fixed order, so
/// the same bytes on every run) so that the compiler can keep several products in flight.
#[inline(always)]
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    let mut s = [0.0f64; 4];
    for (x, y) in ca.zip(cb) {
        s[0] += x[0] * y[0];
        s[1] += x[1] * y[1];
        s[2] += x[2] * y[2];
        s[3] += x[3] * y[3];
    }
    let mut t = (s[0] + s[1]) + (s[2] + s[3]);
    for (x, y) in ra.iter().zip(rb) {
        t += x * y;
    }
    t
}
