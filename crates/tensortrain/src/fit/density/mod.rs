//! Density estimation `p = F^2 / Z` by maximum likelihood (see the module docs of
//! [`crate::fit`]), and [`Density`], a fitted density ready to evaluate and sample.

use super::local::{move_left, move_right, rank_caps, BatchWs, Featurizer};
use super::smooth::Smoothness;
use super::{
    at_cap, check_enough, check_memory, check_points, groups, orthogonalize_to_first, ranks_of,
    split, stop, FitObserver, FitParams, FitReport, FitStop, SweepRecord,
};
use crate::basis::mass_matrix;
use crate::domain::{Axis, Domain};
use crate::error::{Error, Result};
use crate::tt::Core;
use crate::TtFunction;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::ops::ControlFlow;
use std::time::Instant;

mod ascent;
mod grow;

use ascent::{ascend, normalize};
use grow::grow_along_gradient;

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
    let counts = [train.len(), val.len()];
    super::finish(
        cores,
        domain,
        "density",
        stop,
        [tr, va],
        counts,
        history,
        0,
        start,
    )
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
