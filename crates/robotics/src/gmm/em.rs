//! Expectation-maximization for Gaussian mixtures with full covariances (thesis 3.6.3).
//!
//! Start: k-means++ centres (the first uniformly at random, each next one with probability
//! proportional to the squared distance to the nearest chosen centre), then one M-step from
//! the hard assignment to the nearest centre. Iteration: the E-step computes responsibilities
//! `r_ik = w_k N(x_i; mu_k, Sigma_k) / p(x_i)` in log space with log-sum-exp; the M-step sets
//! `N_k = sum_i r_ik`, `w_k = N_k / n`, `mu_k = sum_i r_ik x_i / N_k` and
//! `Sigma_k = sum_i r_ik (x_i - mu_k)(x_i - mu_k)^T / N_k + prior_variance I` (the small
//! isotropic prior keeps covariances positive definite when a component collapses).
//!
//! Stops ([`EmStop`]): the mean log-likelihood changes by at most `tol * max(1, |ll|)`
//! (`Converged`), or `max_iters` iterations ran (`MaxIters`, a result, not an error).
//! Everything runs sequentially in a fixed order: the same seed gives the same bytes.

use super::{Gaussian, Gmm};
use crate::error::{Error, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Default iteration cap of [`fit_em`].
pub const DEFAULT_EM_MAX_ITERS: usize = 500;
/// Default relative tolerance on the change of the mean log-likelihood.
pub const DEFAULT_EM_TOL: f64 = 1e-10;

/// Parameters of [`fit_em`].
#[derive(Clone, Copy, Debug)]
pub struct EmParams {
    /// Iteration cap (at least 1).
    pub max_iters: usize,
    /// Stop when the mean log-likelihood changes by at most `tol * max(1, |ll|)`.
    pub tol: f64,
    /// Variance of the isotropic prior added to every covariance (`>= 0`; the thesis uses
    /// `5e-3` in the unit box).
    pub prior_variance: f64,
    /// Seed of the k-means++ start.
    pub seed: u64,
}

impl Default for EmParams {
    fn default() -> Self {
        EmParams {
            max_iters: DEFAULT_EM_MAX_ITERS,
            tol: DEFAULT_EM_TOL,
            prior_variance: 0.0,
            seed: 0,
        }
    }
}

/// Why [`fit_em`] stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EmStop {
    /// The log-likelihood stopped changing.
    Converged,
    /// The iteration cap was reached.
    MaxIters,
}

/// What [`fit_em`] did.
#[derive(Clone, Debug)]
pub struct EmReport {
    /// Iterations (E-step + M-step pairs) run.
    pub iters: usize,
    /// Mean log-likelihood `(1/n) sum_i ln p(x_i)` of the returned mixture.
    pub log_likelihood: f64,
    /// Why it stopped.
    pub stop: EmStop,
}

/// Fits a `components`-component mixture to `points` (row-major `n x dim`) by EM.
///
/// # Errors
/// [`Error::Shape`] if `points.len()` is not a multiple of `dim`; [`Error::InvalidParam`] for
/// `dim = 0`, `components = 0`, fewer points than components, non-finite points, or bad
/// `params` (zero `max_iters`, negative `tol` or `prior_variance`);
/// [`tensortrain::Error::NotPositiveDefinite`] (in [`Error::Tt`]) if a covariance becomes
/// singular (use a positive `prior_variance`).
pub fn fit_em(
    points: &[f64],
    dim: usize,
    components: usize,
    params: &EmParams,
) -> Result<(Gmm, EmReport)> {
    if dim == 0 {
        return Err(Error::param("dim", "must be at least 1"));
    }
    if !points.len().is_multiple_of(dim) {
        return Err(Error::shape(format!(
            "{} numbers are not a whole number of {dim}-D points",
            points.len()
        )));
    }
    let n = points.len() / dim;
    if components == 0 || components > n {
        return Err(Error::param(
            "components",
            format!("must be in 1..={n} (the number of points), got {components}"),
        ));
    }
    if let Some(v) = points.iter().find(|v| !v.is_finite()) {
        return Err(Error::param(
            "points",
            format!("all must be finite, found {v}"),
        ));
    }
    if params.max_iters == 0 {
        return Err(Error::param("max_iters", "must be at least 1"));
    }
    if !(params.tol >= 0.0 && params.tol.is_finite()) {
        return Err(Error::param(
            "tol",
            format!("must be finite and >= 0, got {}", params.tol),
        ));
    }
    if !(params.prior_variance >= 0.0 && params.prior_variance.is_finite()) {
        return Err(Error::param(
            "prior_variance",
            format!("must be finite and >= 0, got {}", params.prior_variance),
        ));
    }
    let k = components;
    // Hard responsibilities from k-means++ centres.
    let centres = kmeans_pp(points, dim, k, params.seed);
    let mut resp = vec![0.0; n * k];
    for i in 0..n {
        let x = &points[i * dim..(i + 1) * dim];
        let best = (0..k)
            .map(|c| (c, dist2(x, &centres[c * dim..(c + 1) * dim])))
            .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a })
            .0;
        resp[i * k + best] = 1.0;
    }
    let mut gmm = m_step(points, dim, k, &resp, params.prior_variance)?;
    let mut ll_old = f64::NEG_INFINITY;
    let mut report = EmReport {
        iters: 0,
        log_likelihood: f64::NEG_INFINITY,
        stop: EmStop::MaxIters,
    };
    let mut scratch = vec![0.0; dim];
    while report.iters < params.max_iters {
        // E-step.
        let mut ll = 0.0;
        for i in 0..n {
            let x = &points[i * dim..(i + 1) * dim];
            ll += gmm.responsibilities_with(x, &mut resp[i * k..(i + 1) * k], &mut scratch);
        }
        ll /= n as f64;
        report.iters += 1;
        report.log_likelihood = ll;
        if (ll - ll_old).abs() <= params.tol * ll.abs().max(1.0) {
            report.stop = EmStop::Converged;
            break;
        }
        ll_old = ll;
        gmm = m_step(points, dim, k, &resp, params.prior_variance)?;
    }
    if report.stop == EmStop::MaxIters {
        report.log_likelihood = mean_log_likelihood(&gmm, points);
    }
    Ok((gmm, report))
}

/// `(1/n) sum_i ln p(x_i)` for row-major points.
pub(crate) fn mean_log_likelihood(gmm: &Gmm, points: &[f64]) -> f64 {
    let d = gmm.ndim();
    let mut scratch = vec![0.0; d];
    let n = points.len() / d;
    points
        .chunks_exact(d)
        .map(|x| gmm.log_density_with(x, &mut scratch))
        .sum::<f64>()
        / n as f64
}

fn m_step(points: &[f64], dim: usize, k: usize, resp: &[f64], prior: f64) -> Result<Gmm> {
    let n = points.len() / dim;
    // A component with (numerically) no responsibility keeps a tiny weight and the global
    // statistics, so that it can be revived instead of producing NaN.
    let floor = f64::EPSILON * n as f64;
    let global_mean = weighted_mean(points, dim, |_| 1.0);
    let global_cov = weighted_cov(points, dim, &global_mean, |_| 1.0, n as f64, prior);
    let mut weights = Vec::with_capacity(k);
    let mut comps = Vec::with_capacity(k);
    for c in 0..k {
        let nk: f64 = (0..n).map(|i| resp[i * k + c]).sum();
        let (w, mu, cov) = if nk <= floor {
            (floor / n as f64, global_mean.clone(), global_cov.clone())
        } else {
            let mu = weighted_mean(points, dim, |i| resp[i * k + c]);
            let cov = weighted_cov(points, dim, &mu, |i| resp[i * k + c], nk, prior);
            (nk / n as f64, mu, cov)
        };
        weights.push(w);
        comps.push(Gaussian::new(mu, cov).map_err(|e| match e {
            // The EM-specific hint.
            tensortrain::Error::NotPositiveDefinite(why) => {
                Error::Tt(tensortrain::Error::NotPositiveDefinite(format!(
                    "EM covariance of component {c}: {why}; use a positive prior_variance"
                )))
            }
            other => other.into(),
        })?);
    }
    let total: f64 = weights.iter().sum();
    weights.iter_mut().for_each(|w| *w /= total);
    Ok(Gmm::new(weights, comps)?)
}

fn weighted_mean(points: &[f64], dim: usize, w: impl Fn(usize) -> f64) -> Vec<f64> {
    let mut mu = vec![0.0; dim];
    let mut total = 0.0;
    for (i, x) in points.chunks_exact(dim).enumerate() {
        let wi = w(i);
        total += wi;
        for j in 0..dim {
            mu[j] += wi * x[j];
        }
    }
    mu.iter_mut().for_each(|v| *v /= total);
    mu
}

fn weighted_cov(
    points: &[f64],
    dim: usize,
    mu: &[f64],
    w: impl Fn(usize) -> f64,
    total: f64,
    prior: f64,
) -> Vec<f64> {
    let mut cov = vec![0.0; dim * dim];
    for (i, x) in points.chunks_exact(dim).enumerate() {
        let wi = w(i);
        for a in 0..dim {
            let da = wi * (x[a] - mu[a]);
            for b in 0..=a {
                cov[a * dim + b] += da * (x[b] - mu[b]);
            }
        }
    }
    for a in 0..dim {
        for b in 0..=a {
            let v = cov[a * dim + b] / total;
            cov[a * dim + b] = v;
            cov[b * dim + a] = v;
        }
        cov[a * dim + a] += prior;
    }
    cov
}

pub(crate) fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// k-means++ centres (row-major `k x dim`).
pub(crate) fn kmeans_pp(points: &[f64], dim: usize, k: usize, seed: u64) -> Vec<f64> {
    let n = points.len() / dim;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut centres = Vec::with_capacity(k * dim);
    let first = rng.random_range(0..n);
    centres.extend_from_slice(&points[first * dim..(first + 1) * dim]);
    let mut d2: Vec<f64> = points
        .chunks_exact(dim)
        .map(|x| dist2(x, &centres[..dim]))
        .collect();
    for _ in 1..k {
        let total: f64 = d2.iter().sum();
        let pick = if total > 0.0 {
            let u = rng.random::<f64>() * total;
            let mut acc = 0.0;
            let mut pick = n - 1;
            for (i, v) in d2.iter().enumerate() {
                acc += v;
                if u < acc {
                    pick = i;
                    break;
                }
            }
            pick
        } else {
            rng.random_range(0..n)
        };
        let c = points[pick * dim..(pick + 1) * dim].to_vec();
        for (i, x) in points.chunks_exact(dim).enumerate() {
            d2[i] = d2[i].min(dist2(x, &c));
        }
        centres.extend_from_slice(&c);
    }
    centres
}
