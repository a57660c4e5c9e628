//! Point evaluation of a TT on a domain with basis axes: the running row vector is
//! multiplied by `W_k(x_k) = sum_i w_i W_k[:, i, :]`, where `w = phi(x_k)` on a basis axis
//! and the interpolation stencil on a nodal axis.

use crate::domain::{axis_stencil, Axis, Domain, Interp};
use crate::tt::TensorTrain;
use rayon::prelude::*;

/// Points per parallel chunk (each chunk has its own scratch).
const CHUNK: usize = 256;

/// Scratch for one chunk: the weights of one coordinate and two running vectors.
#[derive(Default)]
struct Ws {
    w: Vec<f64>,
    cur: Vec<f64>,
    nxt: Vec<f64>,
}

/// `nxt = cur^T W_k(w)`: `nxt[b] = sum_i w_i sum_a cur[a] G[a, i, b]`, skipping zero weights.
#[inline]
fn step(data: &[f64], r0: usize, n: usize, r1: usize, w: &[f64], cur: &[f64], nxt: &mut [f64]) {
    for (b, o) in nxt[..r1].iter_mut().enumerate() {
        let mut s = 0.0;
        for (i, &wi) in w[..n].iter().enumerate() {
            if wi != 0.0 {
                let col = &data[r0 * (i + n * b)..r0 * (i + n * b) + r0];
                s += wi * crate::tt::eval::dot(&cur[..r0], col);
            }
        }
        *o = s;
    }
}

/// The weights of coordinate `x` on `axis` into `w[..n]` (dense).
#[inline]
fn weights(axis: &Axis, nodes: &[f64], x: f64, interp: Interp, w: &mut [f64]) {
    match axis {
        Axis::Basis(b) => b.eval_into(x, w),
        _ => {
            w[..nodes.len()].fill(0.0);
            for (i, v) in axis_stencil(axis, nodes, x, interp).pairs() {
                w[i] += v;
            }
        }
    }
}

fn point(tt: &TensorTrain, domain: &Domain, p: &[f64], interp: Interp, ws: &mut Ws) -> f64 {
    let r = tt.max_rank();
    let nmax = tt.modes().iter().copied().max().unwrap_or(1);
    ws.w.resize(nmax, 0.0);
    ws.cur.resize(r, 0.0);
    ws.nxt.resize(r, 0.0);
    ws.cur[0] = 1.0;
    for (k, &xk) in p.iter().enumerate() {
        let c = tt.core(k);
        weights(domain.axis(k), domain.nodes(k), xk, interp, &mut ws.w);
        step(c.data, c.r0, c.n, c.r1, &ws.w, &ws.cur, &mut ws.nxt);
        std::mem::swap(&mut ws.cur, &mut ws.nxt);
    }
    ws.cur[0]
}

/// Values at checked points (`x` row-major `out.len() x ndim`), chunks in parallel; each
/// value depends only on its own point, so the bytes do not depend on the thread count.
pub(crate) fn basis_eval_points(
    tt: &TensorTrain,
    domain: &Domain,
    x: &[f64],
    interp: Interp,
    out: &mut [f64],
) {
    let d = tt.ndim();
    if out.len() < CHUNK {
        let mut ws = Ws::default();
        for (o, p) in out.iter_mut().zip(x.chunks_exact(d)) {
            *o = point(tt, domain, p, interp, &mut ws);
        }
    } else {
        out.par_chunks_mut(CHUNK)
            .zip(x.par_chunks(CHUNK * d))
            .for_each_init(Ws::default, |ws, (o, xs)| {
                for (o, p) in o.iter_mut().zip(xs.chunks_exact(d)) {
                    *o = point(tt, domain, p, interp, ws);
                }
            });
    }
}

/// One point with caller scratch `a`, `b` (length `>= max_rank`), no allocation: basis
/// functions are evaluated one at a time ([`crate::basis::Basis::value`], `O(n)` each for
/// the polynomial kinds), nodal axes through their stencil.
pub(crate) fn basis_point_with(
    tt: &TensorTrain,
    domain: &Domain,
    x: &[f64],
    interp: Interp,
    a: &mut [f64],
    b: &mut [f64],
) -> f64 {
    let (mut cur, mut nxt) = (a, b);
    cur[0] = 1.0;
    for (k, &xk) in x.iter().enumerate() {
        let c = tt.core(k);
        let (r0, n, r1) = (c.r0, c.n, c.r1);
        nxt[..r1].fill(0.0);
        let mut add = |i: usize, wi: f64| {
            if wi != 0.0 {
                for (bb, o) in nxt[..r1].iter_mut().enumerate() {
                    let col = &c.data[r0 * (i + n * bb)..r0 * (i + n * bb) + r0];
                    *o += wi * crate::tt::eval::dot(&cur[..r0], col);
                }
            }
        };
        match domain.axis(k) {
            Axis::Basis(basis) => {
                for i in 0..n {
                    add(i, basis.value(i, xk));
                }
            }
            axis => {
                for (i, wi) in axis_stencil(axis, domain.nodes(k), xk, interp).pairs() {
                    add(i, wi);
                }
            }
        }
        std::mem::swap(&mut cur, &mut nxt);
    }
    cur[0]
}
