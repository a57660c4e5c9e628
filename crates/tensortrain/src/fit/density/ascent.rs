//! The ascent on one core of a density fit: its design blocks ([`Design`]) and the
//! fixed-point/gradient steps of the penalized mean log-likelihood ([`ascend`]).

use super::super::cache::{atb_add, KrCols, KrProduct};
use super::super::local::{BatchWs, Featurizer};
use super::super::smooth::{CentrePenalty, Smoothness};
use super::super::{groups, FitParams};
use crate::tt::Core;
use rayon::prelude::*;

/// The design blocks of core `k` over `rows`: one `m x P` column-major block per mini-batch
/// of [`groups`], the same for every ascent step on `k` (only the centre changes), so they
/// are formed once per core and sweep when they fit in [`DESIGN_CACHE_FRACTION`] of the
/// memory limit, and per pass otherwise.
struct Design<'a> {
    feat: &'a Featurizer,
    cores: &'a [Core],
    k: usize,
    x: &'a [f64],
    rows: &'a [usize],
    batch: usize,
    /// Per group, its batches' blocks (empty when not cached).
    blocks: Vec<Vec<Vec<f64>>>,
}

/// Share of the memory limit the cached design blocks of one core may take.
const DESIGN_CACHE_FRACTION: usize = 4;

impl<'a> Design<'a> {
    fn new(
        feat: &'a Featurizer,
        cores: &'a [Core],
        k: usize,
        x: &'a [f64],
        rows: &'a [usize],
        batch: usize,
        allow_cache: bool,
    ) -> Self {
        let c = &cores[k];
        let p = c.r0 * c.n * c.r1;
        let bytes = rows.len().saturating_mul(p).saturating_mul(8);
        let blocks = if allow_cache && bytes <= crate::memory::limit() / DESIGN_CACHE_FRACTION {
            groups(rows, batch)
                .par_iter()
                .map(|grp| {
                    let mut ws = BatchWs::default();
                    grp.chunks(batch)
                        .map(|b| {
                            ws.load(feat, x, b);
                            ws.design(cores, k);
                            ws.a[..b.len() * p].to_vec()
                        })
                        .collect()
                })
                .collect()
        } else {
            Vec::new()
        };
        Design {
            feat,
            cores,
            k,
            x,
            rows,
            batch,
            blocks,
        }
    }

    /// `mean_s log (A_s . g)^2` and, when `want_grad`, `mean_s A_s / (A_s . g)`.
    fn pass(&self, g: &[f64], want_grad: bool) -> (f64, Vec<f64>) {
        let p = g.len();
        let batch = self.batch;
        // Per mini-batch: `c = A g` and `A^T (1 / c)` by the cache's fused products.
        let one = |a: &[f64], m: usize, c: &mut [f64], ll: &mut f64, v: &mut [f64]| {
            let c = &mut c[..m];
            KrProduct {
                rows: m,
                u: None,
                np: 1,
                v: a,
                nq: p,
                w: g,
                strides: [0, 1, 0],
                no: 1,
            }
            .run(c);
            for &cv in c.iter() {
                *ll += (cv * cv).ln();
            }
            if want_grad {
                // 1 / (A_s . g) once per row, not once per row and weight.
                c.iter_mut().for_each(|cv| *cv = 1.0 / *cv);
                let inv = KrCols {
                    u: None,
                    np: 1,
                    v: c,
                    nq: 1,
                };
                atb_add(m, a, p, inv, v, false);
            }
        };
        let gs = groups(self.rows, batch);
        let parts: Vec<(f64, Vec<f64>)> = gs
            .par_iter()
            .enumerate()
            .map(|(gi, grp)| {
                let mut ll = 0.0;
                let mut v = vec![0.0; if want_grad { p } else { 0 }];
                let mut c = vec![0.0; batch];
                match self.blocks.get(gi) {
                    Some(blocks) => {
                        for (b, a) in grp.chunks(batch).zip(blocks) {
                            one(a, b.len(), &mut c, &mut ll, &mut v);
                        }
                    }
                    None => {
                        let mut ws = BatchWs::default();
                        for b in grp.chunks(batch) {
                            ws.load(self.feat, self.x, b);
                            ws.design(self.cores, self.k);
                            one(&ws.a, b.len(), &mut c, &mut ll, &mut v);
                        }
                    }
                }
                (ll, v)
            })
            .collect();
        let n = self.rows.len() as f64;
        let mut ll = 0.0;
        let mut v = vec![0.0; if want_grad { p } else { 0 }];
        for (l, pv) in parts {
            ll += l;
            for (t, x) in v.iter_mut().zip(&pv) {
                *t += x;
            }
        }
        v.iter_mut().for_each(|t| *t /= n);
        (ll / n, v)
    }
}

pub(super) fn normalize(v: &mut [f64]) {
    let s = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if s > 0.0 {
        v.iter_mut().for_each(|x| *x /= s);
    }
}

/// Ascent steps on core `k` (the centre, unit norm) of the mean log-likelihood, less the
/// roughness penalty `pen` if any: see the module docs.
#[allow(clippy::too_many_arguments)]
pub(super) fn ascend(
    feat: &Featurizer,
    cores: &mut [Core],
    k: usize,
    x: &[f64],
    rows: &[usize],
    p: &FitParams,
    sm: Option<&Smoothness>,
    allow_cache: bool,
) {
    normalize(&mut cores[k].data);
    let pen = sm.map(|sm| CentrePenalty::new(sm, cores, k));
    // The objective and, with a penalty, `(lambda Omega g, lambda g^T Omega g)`.
    let penalty = |g: &[f64]| -> (f64, Vec<f64>) {
        match &pen {
            Some(pen) => {
                let (q, mut og) = pen.omega(g);
                og.iter_mut().for_each(|v| *v *= pen.lambda);
                (pen.lambda * q, og)
            }
            None => (0.0, Vec::new()),
        }
    };
    let mut g = cores[k].data.clone();
    // The design of core `k` does not depend on core `k` itself: formed once for all steps.
    let design = Design::new(feat, cores, k, x, rows, p.batch, allow_cache);
    let (ll, mut v) = design.pass(&g, true);
    let (mut q, mut og) = penalty(&g);
    let mut obj = ll - q;
    if !obj.is_finite() {
        return;
    }
    for _ in 0..p.density_steps {
        // The fixed point of the stationarity condition `v = (mu I + lambda Omega) g`,
        // `mu = 1 - lambda g^T Omega g` (from `g . v = 1`), solved for `g` with the current
        // `mu` (kept at least 1/2): the penalty damps the rough components of `v`.
        let mut cand: Vec<f64> = match &pen {
            None => v.clone(),
            Some(pen) => pen
                .solve_shifted(&v, (1.0 - q).max(0.5))
                .unwrap_or_else(|| v.iter().zip(&og).map(|(a, b)| a - b).collect()),
        };
        normalize(&mut cand);
        let score = |c: &[f64]| design.pass(c, false).0 - penalty(c).0;
        let mut oc = score(&cand);
        if oc.is_nan() || oc <= obj {
            // Projected gradient 2 (v - g) - 2 lambda (Omega g - q g) (g . v = 1 on the
            // sphere), with backtracking. A training sample near a zero of F (`A_s . g`
            // tiny) makes `v` huge and the objective's curvature along it steep: there the
            // step must shrink far below the first tries, down to a change of `g` at
            // rounding level (a fixed number of tries had left such fits stuck at rank 1).
            let dir: Vec<f64> = if og.is_empty() {
                g.iter().zip(&v).map(|(gi, vi)| 2.0 * (vi - gi)).collect()
            } else {
                g.iter()
                    .zip(&v)
                    .zip(&og)
                    .map(|((gi, vi), oi)| 2.0 * ((vi - gi) - (oi - q * gi)))
                    .collect()
            };
            let dn = dir.iter().map(|x| x * x).sum::<f64>().sqrt();
            let mut eta = 0.5;
            let mut ok = false;
            // (At most 40 tries, `0.25^40 ~ 1e-24`; none when the direction is not finite.)
            for _ in 0..40 {
                if !dn.is_finite() || eta * dn <= 1e-12 {
                    break;
                }
                cand = g.iter().zip(&dir).map(|(gi, di)| gi + eta * di).collect();
                normalize(&mut cand);
                oc = score(&cand);
                if oc > obj {
                    ok = true;
                    break;
                }
                eta *= 0.25;
            }
            if !ok {
                break;
            }
        }
        let gain = oc - obj;
        g = cand;
        let r = design.pass(&g, true);
        v = r.1;
        (q, og) = penalty(&g);
        obj = r.0 - q;
        if gain < 1e-12 * obj.abs().max(1.0) {
            break;
        }
    }
    cores[k].data.copy_from_slice(&g);
}

#[cfg(test)]
mod tests {
    use super::super::inverse_cholesky;
    use super::*;
    use crate::basis::{mass_matrix, BasisKind};
    use crate::domain::{Axis, Domain};
    use rand::{Rng, SeedableRng};

    #[test]
    fn ascent_moves_off_a_zero_of_f_at_a_training_sample() {
        // F = sum g_i psi_i(x) (orthonormal Legendre features) on 400 uniform samples, the
        // start made to vanish (1e-9) at sample 0: log F^2 = -41 there, and the gradient
        // `mean psi_s / F(x_s)` is about 10^6 times the others along `psi_0`, so only a step
        // far below the first tries can improve the objective. The ascent must find it.
        let axis = Axis::basis(BasisKind::Legendre, -1.0, 1.0, 8).unwrap();
        let dom = Domain::new(vec![axis.clone()]).unwrap();
        let t = inverse_cholesky(&mass_matrix(&axis), 8, 0).unwrap();
        let feat = Featurizer::new(&dom, vec![Some(t)]);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let x: Vec<f64> = (0..400).map(|_| rng.random_range(-1.0..=1.0)).collect();
        let rows: Vec<usize> = (0..400).collect();
        let mut core = Core::zeros(1, 8, 1);
        for (i, v) in core.data.iter_mut().enumerate() {
            *v = if i == 0 {
                1.0
            } else {
                0.3 * super::super::super::normal(&mut rng)
            };
        }
        let mut cores = vec![core];
        // psi at sample 0: the design row of the 1-core TT.
        let mut ws = BatchWs::default();
        ws.load(&feat, &x, &rows[..1]);
        ws.design(&cores, 0);
        let psi0 = ws.a[..8].to_vec();
        let f0: f64 = psi0.iter().zip(&cores[0].data).map(|(a, b)| a * b).sum();
        let n0: f64 = psi0.iter().map(|a| a * a).sum();
        for (g, p) in cores[0].data.iter_mut().zip(&psi0) {
            *g -= (f0 - 1e-9) / n0 * p;
        }
        normalize(&mut cores[0].data);
        let p = FitParams::default().batch(64).density_steps(1);
        let objective = |cores: &[Core]| {
            Design::new(&feat, cores, 0, &x, &rows, 64, false)
                .pass(&cores[0].data, false)
                .0
        };
        let before = objective(&cores);
        ascend(&feat, &mut cores, 0, &x, &rows, &p, None, false);
        let after = objective(&cores);
        assert!(after > before + 0.05, "{before} -> {after}");
    }
}
