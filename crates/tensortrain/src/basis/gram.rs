//! Gram ("mass") matrices, roughness matrices (Gram matrices of the derivatives) and the
//! closed-form `int F^2` of thesis eq. 2.21.

use crate::domain::{Axis, Domain};
use crate::error::{Error, Result};
use crate::tt::TensorTrain;

/// The `n x n` Gram matrix `M[i, j] = int phi_i phi_j` of an axis, row-major: exact
/// quadrature of the products on a basis axis ([`crate::basis::Basis::product_rule`]), the
/// diagonal of the axis quadrature weights on a nodal axis (the same rule as
/// [`crate::TtFunction::integral`] applies to `F^2` on the nodes), the identity on a
/// discrete axis (a sum).
pub fn mass_matrix(axis: &Axis) -> Vec<f64> {
    let n = axis.len();
    let mut m = vec![0.0; n * n];
    match axis {
        Axis::Basis(b) => product_gram(b, |x, out| b.eval_into(x, out), &mut m),
        _ => {
            for (i, w) in axis.weights().into_iter().enumerate() {
                m[i * n + i] = w;
            }
        }
    }
    m
}

/// The `n x n` roughness matrix `S[i, j] = int phi_i' phi_j'` of a basis axis, row-major,
/// by the same exact rule as [`mass_matrix`] (the products of derivatives have at most the
/// degree, or frequency, of the products of the functions), so that `int (dF/dx_k)^2` of a
/// TT is the contraction of eq. 2.21 with `S` on axis `k`. Zero on discrete axes (no
/// derivative) and on nodal axes (their interpolant's derivative is not penalized).
pub fn roughness_matrix(axis: &Axis) -> Vec<f64> {
    let n = axis.len();
    let mut m = vec![0.0; n * n];
    if let Axis::Basis(b) = axis {
        product_gram(b, |x, out| b.derivative_into(x, out), &mut m);
    }
    m
}

/// `m[i n + j] += int f_i f_j` by the basis's exact product rule, `f(x, out)` writing the
/// `n` functions at `x`.
fn product_gram(b: &crate::basis::Basis, f: impl Fn(f64, &mut [f64]), m: &mut [f64]) {
    let n = b.len();
    let (xs, ws) = b.product_rule();
    let mut v = vec![0.0; n];
    for (&x, &w) in xs.iter().zip(&ws) {
        f(x, &mut v);
        for i in 0..n {
            let wi = w * v[i];
            if wi != 0.0 {
                for j in 0..n {
                    m[i * n + j] += wi * v[j];
                }
            }
        }
    }
}

/// `int F(x)^2 dx` over the domain in closed form (eq. 2.21): the contraction of two copies
/// of the TT with the Gram matrix of every axis ([`mass_matrix`]), left to right,
/// `O(d (n^2 r^2 + n r^3))`.
///
/// # Errors
/// [`Error::Shape`] if the domain's node counts differ from the TT's modes.
pub fn squared_integral(tt: &TensorTrain, domain: &Domain) -> Result<f64> {
    if domain.modes() != tt.modes() {
        return Err(Error::shape(format!(
            "the TT has modes {:?} but the domain has {:?}",
            tt.modes(),
            domain.modes()
        )));
    }
    // e: r x r (row-major), the contraction of the first k cores.
    let mut e = vec![1.0];
    for k in 0..tt.ndim() {
        let c = tt.core(k);
        let (r0, n, r1) = (c.r0, c.n, c.r1);
        let m = mass_matrix(domain.axis(k));
        // t[a', i, b] = sum_a e[a, a'] G[a, i, b]
        let mut t = vec![0.0; r0 * n * r1];
        for b in 0..r1 {
            for i in 0..n {
                for a2 in 0..r0 {
                    let mut s = 0.0;
                    for a in 0..r0 {
                        s += e[a * r0 + a2] * c.at(a, i, b);
                    }
                    t[a2 + r0 * (i + n * b)] = s;
                }
            }
        }
        // u[a', j, b] = sum_i M[i, j] t[a', i, b]
        let mut u = vec![0.0; r0 * n * r1];
        for b in 0..r1 {
            for i in 0..n {
                for j in 0..n {
                    let mij = m[i * n + j];
                    if mij != 0.0 {
                        for a2 in 0..r0 {
                            u[a2 + r0 * (j + n * b)] += mij * t[a2 + r0 * (i + n * b)];
                        }
                    }
                }
            }
        }
        // e'[b, b'] = sum_{a', j} u[a', j, b] G[a', j, b']
        let mut next = vec![0.0; r1 * r1];
        for b in 0..r1 {
            for b2 in 0..r1 {
                let mut s = 0.0;
                for j in 0..n {
                    for a2 in 0..r0 {
                        s += u[a2 + r0 * (j + n * b)] * c.at(a2, j, b2);
                    }
                }
                next[b * r1 + b2] = s;
            }
        }
        e = next;
    }
    Ok(e[0])
}
