//! Exact sampling of a TT density `p = F^2 / Z` on basis and discrete axes (thesis
//! Algorithm 1 with continuous conditionals).
//!
//! With `Q_k` the contraction of cores `k+1..d-1` with the Gram matrices of their axes
//! (`Q_{d-1} = 1`, `Q_{k-1} = sum_ij M_k[i, j] G_k[:, i, :] Q_k G_k[:, j, :]^T`), the marginal
//! density of `x_0..x_k` is `l_k(x)^T Q_k l_k(x)`, `l_k` the product of cores `0..k` at `x`.
//! So given `x_0..x_{k-1}` (row vector `l`), the conditional density of `x_k` is the
//! quadratic form `q(t) = phi(t)^T H phi(t)`, `H[i, j] = u_i^T Q_k u_j`, `u_i = l G_k[:, i, :]`:
//! a categorical law `H[i, i]` on a discrete axis, and on a basis axis a 1-D density drawn
//! by inversion of its CDF: panel masses by a quadrature rule that is exact for `q`
//! (Gauss-Legendre of `n` points on 8 panels for polynomials, `p + 1` points per knot span
//! for splines; 16 points on each of `n + 1` panels for Fourier series, whose error there
//! is below `1e-15` relative), then bisection inside the chosen panel to `4 eps` of its
//! width. The draws are exact up to that rounding.

use super::Density;
use crate::basis::{mass_matrix, Basis, BasisKind};
use crate::domain::Axis;
use crate::error::{Error, Result};
use crate::memory;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Samples per independently seeded chunk (thread-count independent streams).
const CHUNK: usize = 256;

/// Panel breakpoints and the Gauss-Legendre rule `(t, w)` on `[-1, 1]` per panel.
fn panels(b: &Basis) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let (np, order) = match b.kind() {
        BasisKind::Legendre | BasisKind::Chebyshev => (8, b.len()),
        BasisKind::BSpline { degree } => (b.len() - degree, degree + 1),
        BasisKind::Fourier => (b.len() + 1, 16),
    };
    let h = (b.hi() - b.lo()) / np as f64;
    let mut br: Vec<f64> = (0..np).map(|j| b.lo() + j as f64 * h).collect();
    br.push(b.hi());
    let (t, w) = crate::domain::gauss_legendre(order);
    (br, t, w)
}

/// Per-axis precomputation for the conditionals.
struct AxisRule {
    breaks: Vec<f64>,
    t: Vec<f64>,
    w: Vec<f64>,
}

/// `phi^T H phi` with scratch `phi`.
#[inline]
fn quad_form(b: &Basis, h: &[f64], x: f64, phi: &mut [f64]) -> f64 {
    let n = b.len();
    b.eval_into(x, phi);
    let mut s = 0.0;
    for i in 0..n {
        if phi[i] != 0.0 {
            let row = &h[i * n..i * n + n];
            s += phi[i] * row.iter().zip(&phi[..n]).map(|(a, c)| a * c).sum::<f64>();
        }
    }
    s
}

/// `int_a^x q` by the panel rule mapped to `[a, x]` (exact for `q` when `[a, x]` lies in one
/// panel).
fn partial(b: &Basis, h: &[f64], r: &AxisRule, a: f64, x: f64, phi: &mut [f64]) -> f64 {
    let half = 0.5 * (x - a);
    r.t.iter()
        .zip(&r.w)
        .map(|(t, w)| w * quad_form(b, h, a + half * (t + 1.0), phi))
        .sum::<f64>()
        * half
}

/// One draw of `q(t) ∝ phi^T H phi` on the basis's interval, with uniform `u`.
fn draw_1d(
    b: &Basis,
    h: &[f64],
    r: &AxisRule,
    u: f64,
    masses: &mut Vec<f64>,
    phi: &mut [f64],
) -> f64 {
    masses.clear();
    let mut total = 0.0;
    for j in 0..r.breaks.len() - 1 {
        let m = partial(b, h, r, r.breaks[j], r.breaks[j + 1], phi).max(0.0);
        total += m;
        masses.push(total);
    }
    let target = u * total;
    let j = masses
        .iter()
        .position(|&c| c > target)
        .unwrap_or(masses.len() - 1);
    let before = if j == 0 { 0.0 } else { masses[j - 1] };
    let need = target - before;
    let (mut lo, mut hi) = (r.breaks[j], r.breaks[j + 1]);
    let a = lo;
    let tol = 4.0 * f64::EPSILON * (hi - lo).abs().max(hi.abs());
    for _ in 0..200 {
        if hi - lo <= tol {
            break;
        }
        let mid = 0.5 * (lo + hi);
        if partial(b, h, r, a, mid, phi) < need {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

impl Density {
    /// `count` exact samples of `p` (row-major `count x ndim`), deterministic for `seed`
    /// whatever the thread count (see the module docs of this file for the method).
    ///
    /// # Errors
    /// [`Error::InvalidParam`] (`model`) if an axis is neither a basis nor a discrete axis
    /// (sample such models with [`crate::TtFunction::sample`]); [`Error::TooLarge`] (`count`)
    /// beyond the memory limit.
    pub fn sample(&self, count: usize, seed: u64) -> Result<Vec<f64>> {
        let m = self.model();
        let d = m.ndim();
        if let Some(k) = m
            .domain()
            .axes()
            .iter()
            .position(|a| !(a.is_basis() || a.is_discrete()))
        {
            return Err(Error::param(
                "model",
                format!(
                    "axis {k} is nodal; exact density sampling needs basis or discrete axes \
                     (use TtFunction::sample)"
                ),
            ));
        }
        memory::check("count", memory::bytes(&[count, d, 8]))?;
        let tt = m.tt();
        // Q_k, row-major r_k x r_k.
        let mut q: Vec<Vec<f64>> = vec![Vec::new(); d];
        q[d - 1] = vec![1.0];
        for k in (1..d).rev() {
            let c = tt.core(k);
            let (r0, n, r1) = (c.r0, c.n, c.r1);
            let mk = mass_matrix(m.domain().axis(k));
            let qk = &q[k];
            // t[a, j, b'] = sum_b G[a, j, b] Q[b, b']
            let mut t = vec![0.0; r0 * n * r1];
            for b2 in 0..r1 {
                for j in 0..n {
                    for a in 0..r0 {
                        t[a + r0 * (j + n * b2)] =
                            (0..r1).map(|b| c.at(a, j, b) * qk[b * r1 + b2]).sum();
                    }
                }
            }
            let mut out = vec![0.0; r0 * r0];
            for i in 0..n {
                for j in 0..n {
                    let mij = mk[i * n + j];
                    if mij == 0.0 {
                        continue;
                    }
                    for a in 0..r0 {
                        for a2 in 0..r0 {
                            let s: f64 = (0..r1)
                                .map(|b2| c.at(a, i, b2) * t[a2 + r0 * (j + n * b2)])
                                .sum();
                            out[a * r0 + a2] += mij * s;
                        }
                    }
                }
            }
            q[k - 1] = out;
        }
        let rules: Vec<Option<AxisRule>> = m
            .domain()
            .axes()
            .iter()
            .map(|a| match a {
                Axis::Basis(b) => {
                    let (breaks, t, w) = panels(b);
                    Some(AxisRule { breaks, t, w })
                }
                _ => None,
            })
            .collect();
        let mut x = vec![0.0; count * d];
        x.par_chunks_mut(CHUNK * d)
            .enumerate()
            .for_each(|(chunk, xs)| {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                rng.set_stream(chunk as u64);
                let nmax = tt.modes().iter().copied().max().unwrap_or(1);
                let rmax = tt.max_rank();
                let (mut u, mut qu, mut h) = (
                    vec![0.0; nmax * rmax],
                    vec![0.0; nmax * rmax],
                    vec![0.0; nmax * nmax],
                );
                let (mut l, mut phi, mut masses) = (vec![0.0; rmax], vec![0.0; nmax], Vec::new());
                for row in xs.chunks_exact_mut(d) {
                    l[0] = 1.0;
                    for k in 0..d {
                        let c = tt.core(k);
                        let (r0, n, r1) = (c.r0, c.n, c.r1);
                        // u_i = l G[:, i, :], qu_i = Q u_i, H = u^T Q u.
                        for i in 0..n {
                            for b in 0..r1 {
                                u[i * r1 + b] = (0..r0).map(|a| l[a] * c.at(a, i, b)).sum();
                            }
                            for b in 0..r1 {
                                qu[i * r1 + b] =
                                    (0..r1).map(|b2| q[k][b * r1 + b2] * u[i * r1 + b2]).sum();
                            }
                        }
                        for i in 0..n {
                            for j in 0..n {
                                h[i * n + j] =
                                    (0..r1).map(|b| u[i * r1 + b] * qu[j * r1 + b]).sum();
                            }
                        }
                        let v: f64 = rng.random();
                        let axis = m.domain().axis(k);
                        match (axis, &rules[k]) {
                            (Axis::Basis(bs), Some(rule)) => {
                                let t = draw_1d(bs, &h[..n * n], rule, v, &mut masses, &mut phi);
                                row[k] = t;
                                bs.eval_into(t, &mut phi);
                            }
                            _ => {
                                let total: f64 = (0..n).map(|i| h[i * n + i].max(0.0)).sum();
                                let mut acc = 0.0;
                                let mut cat = n - 1;
                                for i in 0..n {
                                    acc += h[i * n + i].max(0.0);
                                    if acc > v * total {
                                        cat = i;
                                        break;
                                    }
                                }
                                row[k] = cat as f64;
                                phi[..n].fill(0.0);
                                phi[cat] = 1.0;
                            }
                        }
                        // l <- sum_i phi_i u_i, rescaled (the scale cancels in H).
                        let mut norm = 0.0;
                        for b in 0..r1 {
                            let s: f64 = (0..n).map(|i| phi[i] * u[i * r1 + b]).sum();
                            l[b] = s;
                            norm += s * s;
                        }
                        let norm = norm.sqrt();
                        if norm > 0.0 {
                            l[..r1].iter_mut().for_each(|v| *v /= norm);
                        }
                    }
                }
            });
        Ok(x)
    }
}
