//! Density estimation `p = F^2 / Z` by maximum likelihood (see the module docs of
//! [`crate::fit`]), and [`Density`], a fitted density ready to evaluate and sample.

use super::cache::{atb_add, KrCols, KrProduct};
use super::local::{move_left, move_right, rank_caps, BatchWs, Featurizer};
use super::smooth::{CentrePenalty, Smoothness};
use super::{
    at_cap, check_enough, check_memory, check_points, groups, orthogonalize_to_first, ranks_of,
    split, stop, FitObserver, FitParams, FitReport, FitStop, SweepRecord, META_FIT_KIND,
};
use crate::basis::mass_matrix;
use crate::domain::{Axis, Domain};
use crate::error::{Error, Result};
use crate::tt::{Core, TensorTrain};
use crate::TtFunction;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::ops::ControlFlow;
use std::time::Instant;

/// Row-major inverse of the lower Cholesky factor of the symmetric positive definite
/// row-major `n x n` matrix `m`.
pub(super) fn inverse_cholesky(m: &[f64], n: usize, k: usize) -> Result<Vec<f64>> {
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let mut s = m[i * n + j];
            for p in 0..j {
                s -= l[i * n + p] * l[j * n + p];
            }
            if i == j {
                if s.is_nan() || s <= 0.0 {
                    return Err(Error::NotPositiveDefinite(format!(
                        "the Gram matrix of axis {k} (pivot {i})"
                    )));
                }
                l[i * n + i] = s.sqrt();
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
    }
    // Forward substitution, column by column of the identity.
    let mut t = vec![0.0; n * n];
    for c in 0..n {
        for i in c..n {
            let mut s = if i == c { 1.0 } else { 0.0 };
            for p in c..i {
                s -= l[i * n + p] * t[p * n + c];
            }
            t[i * n + c] = s / l[i * n + i];
        }
    }
    Ok(t)
}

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

fn normalize(v: &mut [f64]) {
    let s = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if s > 0.0 {
        v.iter_mut().for_each(|x| *x /= s);
    }
}

/// Ascent steps on core `k` (the centre, unit norm) of the mean log-likelihood, less the
/// roughness penalty `pen` if any: see the module docs.
#[allow(clippy::too_many_arguments)]
fn ascend(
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
            // sphere), with backtracking.
            let mut eta = 0.5;
            let mut ok = false;
            for _ in 0..6 {
                cand = if og.is_empty() {
                    g.iter()
                        .zip(&v)
                        .map(|(gi, vi)| gi + eta * 2.0 * (vi - gi))
                        .collect()
                } else {
                    g.iter()
                        .zip(&v)
                        .zip(&og)
                        .map(|((gi, vi), oi)| gi + eta * 2.0 * ((vi - gi) - (oi - q * gi)))
                        .collect()
                };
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

/// Maps cores on the orthonormal features `psi = T phi` to weights of the basis `phi`
/// (`W[a, i, b] = sum_j T[j, i] G[a, j, b]`).
pub(super) fn to_basis_weights(cores: &mut [Core], transform: &[Option<Vec<f64>>]) {
    for (c, t) in cores.iter_mut().zip(transform) {
        if let Some(t) = t {
            let (r0, nk, r1) = (c.r0, c.n, c.r1);
            let mut out = vec![0.0; c.data.len()];
            for b in 0..r1 {
                for i in 0..nk {
                    for a in 0..r0 {
                        out[a + r0 * (i + nk * b)] = (0..nk)
                            .map(|j| t[j * nk + i] * c.data[a + r0 * (j + nk * b)])
                            .sum();
                    }
                }
            }
            c.data = out;
        }
    }
}

/// Mean log-likelihood of the cores (centre at 0, orthonormal features) on `rows`.
fn loglik(feat: &Featurizer, cores: &[Core], x: &[f64], rows: &[usize], batch: usize) -> f64 {
    let z: f64 = cores[0].data.iter().map(|v| v * v).sum();
    let lz = z.ln();
    let s: f64 = groups(rows, batch)
        .par_iter()
        .map(|grp| {
            let mut ws = BatchWs::default();
            let mut out = vec![0.0; batch];
            let mut s = 0.0;
            for b in grp.chunks(batch) {
                ws.load(feat, x, b);
                ws.values(cores, &mut out);
                s += out[..b.len()]
                    .iter()
                    .map(|f| (f * f).ln() - lz)
                    .sum::<f64>();
            }
            s
        })
        .collect::<Vec<f64>>()
        .iter()
        .sum();
    s / rows.len() as f64
}

/// Maximum-likelihood TT density `p = F^2 / Z` of the samples `x` (row-major `N x d`) on
/// `domain`, whose axes must be basis or discrete axes (see the module docs of
/// [`crate::fit`]). The model returned has `Z = 1` up to rounding and the metadata
/// `fit.kind = density`; wrap it in [`Density`] to evaluate `p` or sample.
///
/// # Errors
/// As [`super::regress`]; [`Error::InvalidParam`] (`domain`) for a nodal axis (its
/// interpolated `F^2` has no closed-form normalizer).
pub fn fit_density(
    domain: &Domain,
    x: &[f64],
    params: &FitParams,
    observer: Option<FitObserver<'_>>,
) -> Result<(TtFunction, FitReport)> {
    fit_density_with(domain, x, params, observer, true)
}

/// [`fit_density`], with the per-core design cache allowed or not (the uncached passes
/// recompute the design blocks per pass; tests compare the two).
pub(crate) fn fit_density_with(
    domain: &Domain,
    x: &[f64],
    params: &FitParams,
    mut observer: Option<FitObserver<'_>>,
    allow_cache: bool,
) -> Result<(TtFunction, FitReport)> {
    let start = Instant::now();
    params.validate()?;
    if let Some(k) = domain
        .axes()
        .iter()
        .position(|a| !(a.is_basis() || a.is_discrete()))
    {
        return Err(Error::param(
            "domain",
            format!("density estimation needs basis or discrete axes, but axis {k} is nodal"),
        ));
    }
    let n = check_points(domain, x)?;
    let modes = domain.modes();
    let (train, val) = split(n, params.validation, params.seed);
    check_enough(&modes, params, n, train.len())?;
    check_memory(&modes, params)?;
    let d = domain.ndim();
    let mut transform = Vec::with_capacity(d);
    for (k, a) in domain.axes().iter().enumerate() {
        transform.push(match a {
            Axis::Basis(_) => Some(inverse_cholesky(&mass_matrix(a), a.len(), k)?),
            _ => None,
        });
    }
    // The constant function in the orthonormal features: psi-coefficients T int(phi).
    let mut cores: Vec<Core> = domain
        .axes()
        .iter()
        .enumerate()
        .map(|(k, a)| {
            let ints = a.weights();
            let nk = a.len();
            let mut c = Core::zeros(1, nk, 1);
            for i in 0..nk {
                c.data[i] = match &transform[k] {
                    Some(t) => (0..nk).map(|j| t[i * nk + j] * ints[j]).sum(),
                    None => ints[i],
                };
            }
            normalize(&mut c.data);
            c
        })
        .collect();
    let smooth =
        (params.smoothness > 0.0).then(|| Smoothness::new(domain, &transform, params.smoothness));
    let feat = Featurizer::new(domain, transform.clone());
    let caps = rank_caps(&modes, params.max_rank);
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    orthogonalize_to_first(&mut cores);
    for _ in 1..params.initial_rank {
        grow_along_gradient(&feat, &mut cores, &caps, x, &train, params.batch, &mut rng);
    }
    let val_rows: &[usize] = if val.is_empty() { &train } else { &val };
    let mut history = Vec::new();
    let (mut losses, mut grown) = (Vec::new(), Vec::new());
    let mut best: Option<(f64, f64, Vec<Core>)> = None;
    // One ascent on core `k` (the centre).
    let step = |cores: &mut [Core], k: usize| {
        ascend(
            &feat,
            cores,
            k,
            x,
            &train,
            params,
            smooth.as_ref(),
            allow_cache,
        );
    };
    let stop = loop {
        for k in 0..d {
            step(&mut cores, k);
            if k + 1 < d {
                move_right(&mut cores, k);
            }
        }
        for k in (1..d).rev() {
            if k + 1 < d {
                step(&mut cores, k);
            }
            move_left(&mut cores, k);
        }
        if d > 1 {
            step(&mut cores, 0);
        }
        let tr = loglik(&feat, &cores, x, &train, params.batch);
        let va = if val.is_empty() {
            tr
        } else {
            loglik(&feat, &cores, x, val_rows, params.batch)
        };
        let rec = SweepRecord {
            sweep: history.len() + 1,
            ranks: ranks_of(&cores),
            train: tr,
            validation: va,
            seconds: start.elapsed().as_secs_f64(),
        };
        if va.is_finite() && best.as_ref().is_none_or(|b| va > b.0) {
            best = Some((va, tr, cores.clone()));
        }
        losses.push(if va.is_finite() { -va } else { f64::INFINITY });
        let flow = observer
            .as_mut()
            .map_or(ControlFlow::Continue(()), |o| o(&rec));
        history.push(rec);
        let decision = stop::decide(&losses, &grown, at_cap(&cores, &caps), false, params);
        if flow.is_break() {
            break FitStop::Observer;
        }
        match decision {
            stop::Decision::Stop(s) => break s,
            stop::Decision::Grow => grown.push(grow_along_gradient(
                &feat,
                &mut cores,
                &caps,
                x,
                &train,
                params.batch,
                &mut rng,
            )),
            stop::Decision::Continue => grown.push(false),
        }
    };
    let (va, tr, mut cores) = best.ok_or_else(|| {
        Error::Linalg(
            "every sweep gave a zero density at some validation sample; widen the bounds or \
             use a larger basis"
                .into(),
        )
    })?;
    // Z = ||G_0||^2 with the centre at 0: scale to Z = 1, then map psi -> phi weights.
    normalize(&mut cores[0].data);
    to_basis_weights(&mut cores, &transform);
    let tt = TensorTrain::from_cores(cores)?;
    let mut model = TtFunction::new(tt, domain.clone())?;
    model.set_meta(META_FIT_KIND, "density")?;
    let report = FitReport {
        stop,
        sweeps: history.len(),
        ranks: model.ranks().to_vec(),
        train: tr,
        validation: va,
        n_train: train.len(),
        n_validation: val.len(),
        history,
        local_iterations: 0,
        seconds: start.elapsed().as_secs_f64(),
    };
    Ok((model, report))
}

/// A TT density `p(x) = F(x)^2 / Z` with `Z = int F^2` in closed form (eq. 2.21).
#[derive(Clone, Debug)]
pub struct Density {
    model: TtFunction,
    z: f64,
}

impl Density {
    /// The density of `F^2` for any model (fitted or not).
    ///
    /// # Errors
    /// [`Error::InvalidParam`] (`model`) if `int F^2` is not positive and finite.
    pub fn from_model(model: TtFunction) -> Result<Self> {
        let z = model.squared_integral()?;
        if !(z.is_finite() && z > 0.0) {
            return Err(Error::param(
                "model",
                format!("int F^2 = {z}: the model is not a density"),
            ));
        }
        Ok(Density { model, z })
    }

    /// The model `F`.
    pub fn model(&self) -> &TtFunction {
        &self.model
    }

    /// The normalizer `Z = int F^2`.
    pub fn normalizer(&self) -> f64 {
        self.z
    }

    /// `p(x)` at a row-major batch of points.
    ///
    /// # Errors
    /// As [`TtFunction::eval_points`].
    pub fn values(&self, x: &[f64]) -> Result<Vec<f64>> {
        let mut v = self.model.eval_points(x)?;
        v.iter_mut().for_each(|f| *f = *f * *f / self.z);
        Ok(v)
    }

    /// Mean `log p(x_s)` over a row-major batch of points.
    ///
    /// # Errors
    /// As [`TtFunction::eval_points`].
    pub fn mean_log_likelihood(&self, x: &[f64]) -> Result<f64> {
        let v = self.values(x)?;
        Ok(v.iter().map(|p| p.ln()).sum::<f64>() / v.len().max(1) as f64)
    }
}

/// Grow every bond below its cap by one channel whose right part is the direction of steepest
/// ascent of the log-likelihood among those orthogonal to the current right channels: the
/// top right singular vector of the two-site gradient `M` at the bond, projected
/// (`M (I - Q^T Q)`, `Q` the right-orthonormal rows of core `k + 1`; the centre is at core 0
/// between sweeps). The left part starts at zero (the density is unchanged), as in
/// [`super::grow`], whose random right part this replaces.
fn grow_along_gradient(
    feat: &Featurizer,
    cores: &mut [Core],
    caps: &[usize],
    x: &[f64],
    rows: &[usize],
    batch: usize,
    rng: &mut ChaCha8Rng,
) -> bool {
    let d = cores.len();
    let mut dirs: Vec<Option<Vec<f64>>> = vec![None; d.saturating_sub(1)];
    for k in 0..d.saturating_sub(1) {
        if cores[k].r1 >= caps[k] {
            continue;
        }
        let rows_m = cores[k].r0 * cores[k].n;
        let (r1, cols_m) = (cores[k].r1, cores[k + 1].n * cores[k + 1].r1);
        let view: &[Core] = cores;
        let parts: Vec<Vec<f64>> = groups(rows, batch)
            .par_iter()
            .map(|grp| {
                let mut ws = BatchWs::default();
                let mut m = vec![0.0; rows_m * cols_m];
                for b in grp.chunks(batch) {
                    ws.load(feat, x, b);
                    ws.bond_gradient_into(view, k, &mut m);
                }
                m
            })
            .collect();
        let mut m = vec![0.0; rows_m * cols_m];
        for pm in parts {
            for (o, v) in m.iter_mut().zip(&pm) {
                *o += v;
            }
        }
        // Project the columns' space onto the complement of the rows of core k + 1.
        let q = &cores[k + 1].data;
        for p in 0..rows_m {
            for a in 0..r1 {
                let dotp: f64 = (0..cols_m).map(|c| m[p + rows_m * c] * q[a + r1 * c]).sum();
                for c in 0..cols_m {
                    m[p + rows_m * c] -= dotp * q[a + r1 * c];
                }
            }
        }
        // Power iteration for the top right singular vector of the projected M.
        let mut v: Vec<f64> = (0..cols_m).map(|_| super::normal(rng)).collect();
        let mut mv = vec![0.0; rows_m];
        for _ in 0..60 {
            for (p, o) in mv.iter_mut().enumerate() {
                *o = (0..cols_m).map(|c| m[p + rows_m * c] * v[c]).sum();
            }
            for (c, o) in v.iter_mut().enumerate() {
                *o = (0..rows_m).map(|p| m[p + rows_m * c] * mv[p]).sum();
            }
            normalize(&mut v);
        }
        if v.iter().all(|x| x.is_finite()) && v.iter().any(|&x| x != 0.0) {
            dirs[k] = Some(v);
        }
    }
    let mut grown = false;
    for (k, dir) in dirs.into_iter().enumerate() {
        let r = cores[k].r1;
        if r >= caps[k] {
            continue;
        }
        let scale = 1e-2 / (r as f64 + 1.0).sqrt();
        match dir {
            Some(v) => {
                let len = (v.len() as f64).sqrt();
                let mut it = v.into_iter();
                super::local::grow_bond(cores, k, r + 1, &mut || {
                    scale * len * it.next().unwrap_or(0.0)
                });
            }
            None => super::local::grow_bond(cores, k, r + 1, &mut || scale * super::normal(rng)),
        }
        grown = true;
    }
    if grown {
        orthogonalize_to_first(cores);
    }
    grown
}
