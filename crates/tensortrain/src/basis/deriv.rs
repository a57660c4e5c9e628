//! First derivatives of the basis functions, for roughness penalties
//! ([`super::roughness_matrix`]).
//!
//! Polynomials differentiate their three-term recurrences (`P'_{j+1} = ((2j + 1)(P_j +
//! t P'_j) - j P'_{j-1}) / (j + 1)`, `T'_{j+1} = 2 T_j + 2 t T'_j - T'_{j-1}`, times
//! `dt/dx = 2 / L`); Fourier functions differentiate term by term; a B-spline of degree `p`
//! differentiates into the two of degree `p - 1` on the same knot vector,
//! `N'_{m,p} = p (N_{m,p-1} / (t_{m+p} - t_m) - N_{m+1,p-1} / (t_{m+p+1} - t_{m+1}))`
//! (a term with a zero knot gap is zero), so the derivative is exact, and zero for degree 0.

use super::{Basis, BasisKind, MAX_BSPLINE_DEGREE};

impl Basis {
    /// `phi'_0(x)..phi'_{n-1}(x)` (derivatives in `x`) into `out` (`out.len() >= n`). At a
    /// B-spline knot the derivative is the one of the span on the right (the span
    /// [`Basis::eval_into`] uses), at `hi` the one of the last span.
    ///
    /// # Panics
    /// If `out` is shorter than `n`.
    pub fn derivative_into(&self, x: f64, out: &mut [f64]) {
        let n = self.n;
        let out = &mut out[..n];
        let l = self.hi - self.lo;
        let t = 2.0 * (x - self.lo) / l - 1.0;
        let dt = 2.0 / l;
        match self.kind {
            BasisKind::Legendre | BasisKind::Chebyshev => {
                let legendre = self.kind == BasisKind::Legendre;
                // (p0, p1) = (P_{j-1}, P_j) and (d0, d1) their derivatives in t.
                let (mut p0, mut p1, mut d0, mut d1) = (1.0, t, 0.0, 1.0);
                for (i, o) in out.iter_mut().enumerate() {
                    let d = match i {
                        0 => 0.0,
                        1 => 1.0,
                        _ => {
                            let j = (i - 1) as f64;
                            let (p2, d2) = if legendre {
                                (
                                    ((2.0 * j + 1.0) * t * p1 - j * p0) / (j + 1.0),
                                    ((2.0 * j + 1.0) * (p1 + t * d1) - j * d0) / (j + 1.0),
                                )
                            } else {
                                (2.0 * t * p1 - p0, 2.0 * p1 + 2.0 * t * d1 - d0)
                            };
                            (p0, p1, d0, d1) = (p1, p2, d1, d2);
                            d2
                        }
                    };
                    let scale = if legendre {
                        ((2 * i + 1) as f64 / l).sqrt()
                    } else {
                        1.0
                    };
                    *o = scale * d * dt;
                }
            }
            BasisKind::Fourier => {
                let u = (x - self.lo) / l;
                out[0] = 0.0;
                let c = (2.0 / l).sqrt();
                let th = 2.0 * std::f64::consts::PI * u;
                let dth = 2.0 * std::f64::consts::PI / l;
                for (i, o) in out.iter_mut().enumerate().skip(1) {
                    let m = i.div_ceil(2) as f64;
                    *o = if i % 2 == 1 {
                        -c * m * dth * (m * th).sin()
                    } else {
                        c * m * dth * (m * th).cos()
                    };
                }
            }
            BasisKind::BSpline { degree: p } => {
                out.fill(0.0);
                if p == 0 {
                    return;
                }
                let mut local = [0.0; MAX_BSPLINE_DEGREE + 1];
                let first = self.bspline_local_to(p, p - 1, x, &mut local);
                // local[r] = N_{first + 1 + r, p - 1}, r = 0..p.
                let lower = |m: usize| -> f64 {
                    if m > first && m <= first + p {
                        local[m - first - 1]
                    } else {
                        0.0
                    }
                };
                let pf = p as f64;
                for (m, o) in out.iter_mut().enumerate().skip(first).take(p + 1) {
                    let g0 = self.knot(p, m + p) - self.knot(p, m);
                    let g1 = self.knot(p, m + p + 1) - self.knot(p, m + 1);
                    let a = if g0 > 0.0 { lower(m) / g0 } else { 0.0 };
                    let b = if g1 > 0.0 { lower(m + 1) / g1 } else { 0.0 };
                    *o = pf * (a - b);
                }
            }
        }
    }
}
