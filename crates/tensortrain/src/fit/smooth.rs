//! The roughness penalty of density fits ([`super::FitParams::smoothness`]): `lambda
//! int |grad F|^2 / int F^2 = lambda int |grad sqrt(p)|^2`, Good and Gaskins' penalized
//! likelihood for `p = F^2 / Z`.
//!
//! With the centre `k`'s interfaces orthonormal in `L2` and the features orthonormal
//! (`psi = T phi`), `F = sum g[a, i, b] l_a psi_i r_b` and the penalty is the quadratic form
//! of the centre's weights `g` (unit norm, so `int F^2 = 1`)
//!
//! ```text
//! int |grad F|^2 = g^T Omega g,   Omega = E_L (x) I (x) I + I (x) D_k (x) I + I (x) I (x) E_R
//! ```
//!
//! with `D_k = T S_k T^T` the roughness matrix of axis `k` ([`roughness_matrix`]) in the
//! orthonormal features and `E_L[a, a'] = sum_{j < k} int d_j l_a d_j l_a'` the roughness
//! of the left interface functions, built core by core, `E' = Q^T (E (x) I + I (x) D) Q`
//! (likewise `E_R` from the right). Applying `Omega` costs `O(r^2 n (2 r + n))`, nothing
//! beside the likelihood's pass over the samples.

use super::cache::Kron;
use crate::basis::roughness_matrix;
use crate::domain::Domain;
use crate::tt::Core;

/// The roughness penalty `lambda int |grad F|^2` of the centre (see this module's docs):
/// with the centre's interfaces orthonormal in `L2` and the
/// features orthonormal, it is the quadratic form `g^T Omega g` of the centre's weights,
/// `Omega = E_L (x) I (x) I + I (x) D_k (x) I + I (x) I (x) E_R`: `D_k` the roughness matrix
/// of axis `k` in the orthonormal features, `E_L` (`E_R`) the roughness of the left
/// (right) interface functions, summed over their axes.
pub(super) struct Smoothness {
    pub(super) lambda: f64,
    /// `D_k = T S_k T^T` per axis (row-major `n x n`); zero on discrete axes.
    d: Vec<Vec<f64>>,
}

impl Smoothness {
    pub(super) fn new(domain: &Domain, transform: &[Option<Vec<f64>>], lambda: f64) -> Self {
        let d = domain
            .axes()
            .iter()
            .zip(transform)
            .map(|(a, t)| {
                let n = a.len();
                let s = roughness_matrix(a);
                match t {
                    // D = T S T^T.
                    Some(t) => {
                        let mut ts = vec![0.0; n * n];
                        for i in 0..n {
                            for m in 0..n {
                                ts[i * n + m] = (0..n).map(|j| t[i * n + j] * s[j * n + m]).sum();
                            }
                        }
                        let mut out = vec![0.0; n * n];
                        for i in 0..n {
                            for l in 0..n {
                                out[i * n + l] = (0..n).map(|m| ts[i * n + m] * t[l * n + m]).sum();
                            }
                        }
                        out
                    }
                    None => s,
                }
            })
            .collect();
        Smoothness { lambda, d }
    }

    /// The roughness matrix (row-major) of the interface functions on the left of core
    /// `k` (`cores[..k]` left-orthonormal); `[0]` at `k = 0`.
    fn left(&self, cores: &[Core], k: usize) -> Vec<f64> {
        let mut e = vec![0.0];
        for (c, dm) in cores[..k].iter().zip(&self.d) {
            let (r0, n, r1) = (c.r0, c.n, c.r1);
            // h[a, i, b] = sum_a' e[a, a'] Q[a', i, b] + sum_i' D[i, i'] Q[a, i', b]
            let mut h = vec![0.0; r0 * n * r1];
            apply_sum(&e, dm, None, [r0, n, r1], &c.data, &mut h);
            let mut next = vec![0.0; r1 * r1];
            for b in 0..r1 {
                for b2 in 0..r1 {
                    let (cb, hb) = (&c.data[r0 * n * b..r0 * n * (b + 1)], &h[r0 * n * b2..]);
                    next[b * r1 + b2] = cb.iter().zip(hb).map(|(x, y)| x * y).sum();
                }
            }
            e = next;
        }
        e
    }

    /// As [`Smoothness::left`], for the interface functions on the right of core `k`
    /// (`cores[k + 1..]` right-orthonormal).
    fn right(&self, cores: &[Core], k: usize) -> Vec<f64> {
        let mut e = vec![0.0];
        for (c, dm) in cores[k + 1..].iter().zip(&self.d[k + 1..]).rev() {
            let (r0, n, r1) = (c.r0, c.n, c.r1);
            let mut h = vec![0.0; r0 * n * r1];
            apply_sum(&[], dm, Some(&e), [r0, n, r1], &c.data, &mut h);
            let mut next = vec![0.0; r0 * r0];
            for a in 0..r0 {
                for a2 in 0..r0 {
                    let mut s = 0.0;
                    for col in 0..n * r1 {
                        s += c.data[a + r0 * col] * h[a2 + r0 * col];
                    }
                    next[a * r0 + a2] = s;
                }
            }
            e = next;
        }
        e
    }
}

/// `out = (E_L (x) I (x) I + I (x) D (x) I + I (x) I (x) E_R) g` for the core layout
/// `g[a + r0 (i + n b)]`; an empty `el` (or `er = None`) leaves that term out.
pub(super) fn apply_sum(
    el: &[f64],
    dm: &[f64],
    er: Option<&[f64]>,
    [r0, n, r1]: [usize; 3],
    g: &[f64],
    out: &mut [f64],
) {
    let at = |a: usize, i: usize, b: usize| g[a + r0 * (i + n * b)];
    for b in 0..r1 {
        for i in 0..n {
            for a in 0..r0 {
                let mut s = 0.0;
                if !el.is_empty() {
                    for a2 in 0..r0 {
                        s += el[a * r0 + a2] * at(a2, i, b);
                    }
                }
                for i2 in 0..n {
                    s += dm[i * n + i2] * at(a, i2, b);
                }
                if let Some(er) = er {
                    for b2 in 0..r1 {
                        s += er[b * r1 + b2] * at(a, i, b2);
                    }
                }
                out[a + r0 * (i + n * b)] = s;
            }
        }
    }
}

/// The penalty of centre `k`: `lambda` and the interface roughness `E_L`, `E_R`.
pub(super) struct CentrePenalty<'a> {
    pub(super) lambda: f64,
    el: Vec<f64>,
    er: Vec<f64>,
    dk: &'a [f64],
    shape: [usize; 3],
}

impl<'a> CentrePenalty<'a> {
    pub(super) fn new(sm: &'a Smoothness, cores: &[Core], k: usize) -> Self {
        let c = &cores[k];
        CentrePenalty {
            lambda: sm.lambda,
            el: sm.left(cores, k),
            er: sm.right(cores, k),
            dk: &sm.d[k],
            shape: [c.r0, c.n, c.r1],
        }
    }

    /// `(mu I + lambda Omega)^{-1} v` (a Kronecker sum: exact through the eigenvectors of
    /// `E_L`, `D_k` and `E_R`), or `None` if an eigendecomposition fails.
    pub(super) fn solve_shifted(&self, v: &[f64], mu: f64) -> Option<Vec<f64>> {
        Kron::sum(&self.el, self.dk, &self.er, self.shape, mu, self.lambda)
            .ok()
            .map(|k| k.apply(v))
    }

    /// `(g^T Omega g, Omega g)`.
    pub(super) fn omega(&self, g: &[f64]) -> (f64, Vec<f64>) {
        let mut out = vec![0.0; g.len()];
        apply_sum(&self.el, self.dk, Some(&self.er), self.shape, g, &mut out);
        let q = g.iter().zip(&out).map(|(a, b)| a * b).sum();
        (q, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basis::{mass_matrix, BasisKind};
    use crate::domain::Axis;
    use crate::fit::density::{inverse_cholesky, to_basis_weights};
    use crate::fit::local::{move_left, move_right};
    use crate::fit::{fit_density, FitParams};
    use crate::tt::TensorTrain;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// `(int F^2, int |grad F|^2)` of a small TT of basis weights from its dense tensor:
    /// `W^T (X_0 (x) ... (x) X_{d-1}) W` with `X_j = S_j` on one axis, `M` on the others.
    fn dense_roughness(tt: &TensorTrain, dom: &Domain) -> (f64, f64) {
        let w = tt.full().unwrap();
        let modes = dom.modes();
        let d = modes.len();
        let mass: Vec<Vec<f64>> = dom.axes().iter().map(mass_matrix).collect();
        let rough: Vec<Vec<f64>> = dom.axes().iter().map(roughness_matrix).collect();
        let index = |mut f: usize| {
            let mut ix = vec![0; d];
            for k in (0..d).rev() {
                ix[k] = f % modes[k];
                f /= modes[k];
            }
            ix
        };
        let (mut z, mut g) = (0.0, 0.0);
        for (p, wp) in w.iter().enumerate() {
            let ip = index(p);
            for (q, wq) in w.iter().enumerate() {
                let iq = index(q);
                let m = |k: usize| mass[k][ip[k] * modes[k] + iq[k]];
                z += wp * wq * (0..d).map(m).product::<f64>();
                for j in 0..d {
                    let s = rough[j][ip[j] * modes[j] + iq[j]];
                    g += wp * wq * s * (0..d).filter(|&k| k != j).map(m).product::<f64>();
                }
            }
        }
        (z, g)
    }

    #[test]
    fn the_centre_quadratic_form_is_the_roughness_of_f() {
        let dom = Domain::new(vec![
            Axis::basis(BasisKind::BSpline { degree: 3 }, -1.0, 2.0, 6).unwrap(),
            Axis::discrete(3).unwrap(),
            Axis::basis(BasisKind::Legendre, 0.0, 1.5, 5).unwrap(),
            Axis::basis(BasisKind::Fourier, -0.5, 0.5, 5).unwrap(),
        ])
        .unwrap();
        let transform: Vec<Option<Vec<f64>>> = dom
            .axes()
            .iter()
            .enumerate()
            .map(|(k, a)| {
                a.is_basis()
                    .then(|| inverse_cholesky(&mass_matrix(a), a.len(), k).unwrap())
            })
            .collect();
        let sm = Smoothness::new(&dom, &transform, 1.0);
        let random = TensorTrain::random(&dom.modes(), &[3, 2, 3], 7).unwrap();
        for k in 0..dom.ndim() {
            let mut cores = random.cores();
            for j in (k + 1..cores.len()).rev() {
                move_left(&mut cores, j);
            }
            for j in 0..k {
                move_right(&mut cores, j);
            }
            let g = cores[k].data.clone();
            let (q, og) = CentrePenalty::new(&sm, &cores, k).omega(&g);
            let norm2: f64 = g.iter().map(|v| v * v).sum();
            let qg: f64 = g.iter().zip(&og).map(|(a, b)| a * b).sum();
            assert!((q - qg).abs() <= 1e-13 * q, "{q} vs {qg}");
            to_basis_weights(&mut cores, &transform);
            let (z, rough) = dense_roughness(&TensorTrain::from_cores(cores).unwrap(), &dom);
            // Orthonormal interfaces and features: int F^2 = |g|^2.
            assert!((z - norm2).abs() <= 1e-12 * z, "k={k}: {z} vs {norm2}");
            assert!((rough - q).abs() <= 1e-11 * rough, "k={k}: {rough} vs {q}");
        }
    }

    /// Samples of a mixture of two narrow bumps on `[0, 1]^2`.
    fn bumps(n: usize, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut x = Vec::with_capacity(2 * n);
        while x.len() < 2 * n {
            let c = if rng.random::<f64>() < 0.5 { 0.3 } else { 0.7 };
            let p: [f64; 2] = [
                c + 0.06 * crate::fit::normal(&mut rng),
                c + 0.06 * crate::fit::normal(&mut rng),
            ];
            if p.iter().all(|v| (0.0..=1.0).contains(v)) {
                x.extend(p);
            }
        }
        x
    }

    #[test]
    fn the_penalty_smooths_the_fit_and_a_huge_one_gives_the_uniform_density() {
        let dom = Domain::new(vec![
            Axis::basis(BasisKind::Legendre, 0.0, 1.0, 10).unwrap();
            2
        ])
        .unwrap();
        let x = bumps(1500, 3);
        let mut last = f64::INFINITY;
        for lambda in [0.0, 1e-3, 1e-2] {
            let p = FitParams::default().max_rank(3).smoothness(lambda);
            let (m, rep) = fit_density(&dom, &x, &p, None).unwrap();
            let (z, rough) = dense_roughness(m.tt(), &dom);
            let fisher = rough / z;
            assert!(
                fisher < last,
                "lambda {lambda}: {fisher} after {last} ({rep})"
            );
            last = fisher;
        }
        // lambda = 1e4: F is constant to about 1/lambda, p uniform on the unit square.
        let p = FitParams::default().max_rank(2).smoothness(1e4);
        let (m, rep) = fit_density(&dom, &x, &p, None).unwrap();
        assert!(rep.validation.abs() < 1e-2, "{rep}");
        let (z, rough) = dense_roughness(m.tt(), &dom);
        assert!(rough / z < 1e-2, "{}", rough / z);
    }
}
