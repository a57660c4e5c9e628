//! Variational Bayesian Gaussian mixtures with full covariances (mean-field VI; Bishop,
//! *Pattern Recognition and Machine Learning*, 10.2; thesis B.5, where scikit-learn's
//! `BayesianGaussianMixture` plays this part).
//!
//! # Model
//!
//! Points `x_n` (`n = 1..N`, row-major `N x D`), `K` components (an upper bound: the weights
//! of unneeded components shrink towards 0):
//! - weights `pi`: a symmetric Dirichlet `Dir(a0, .., a0)` ([`WeightPrior::Dirichlet`]) or a
//!   truncated Dirichlet-process stick-breaking prior, `pi_k = v_k prod_{j<k} (1 - v_j)` with
//!   `v_k ~ Beta(1, a0)` ([`WeightPrior::DirichletProcess`], the default, as scikit-learn's);
//!   `a0` is [`VbParams::weight_concentration`] (default `1/K`);
//! - means and precisions: Normal-Wishart, `mu_k | Lambda_k ~ N(m0, (b0 Lambda_k)^-1)`,
//!   `Lambda_k ~ Wishart(W0, nu0)` with `m0` the data mean, `b0 = 1`, `nu0 = D` and
//!   `W0^-1` the data covariance (unbiased, `1/(N-1)`) plus `reg_covar I` (all overridable in
//!   [`VbParams`]; these are scikit-learn's defaults, except that its `reg_covar` goes into
//!   every component's scatter, which is not a coordinate-ascent step, and ours into the prior,
//!   which keeps the lower bound monotone).
//!
//! # Algorithm
//!
//! The factorized posterior `q(Z) q(pi) prod_k q(mu_k, Lambda_k)` is improved by coordinate
//! ascent. Start: k-means++ centres (as [`super::fit_em`]) and the hard assignment of each
//! point to its nearest centre as responsibilities `r_nk`. Each iteration:
//! 1. *M-step* (Bishop 10.51-10.63): `N_k = sum_n r_nk`, `xbar_k`, scatter
//!    `N_k S_k = sum_n r_nk (x_n - xbar_k)(x_n - xbar_k)^T`; `b_k = b0 + N_k`,
//!    `m_k = (b0 m0 + N_k xbar_k) / b_k`, `nu_k = nu0 + N_k`,
//!    `W_k^-1 = W0^-1 + N_k S_k + b0 N_k / (b0 + N_k) (xbar_k - m0)(xbar_k - m0)^T`; Dirichlet
//!    `a_k = a0 + N_k`, or Beta sticks `(1 + N_k, a0 + sum_{j>k} N_j)`.
//! 2. the evidence lower bound `L(q)` (Bishop 10.70-10.77, all terms, constants included;
//!    for the stick-breaking prior the weight terms are `-sum_k KL(q(v_k) || p(v_k))`);
//! 3. *E-step* (10.46-10.49): `ln rho_nk = E[ln pi_k] + E[ln |Lambda_k|] / 2 - D/2 ln(2 pi)
//!    - D / (2 b_k) - nu_k/2 (x_n - m_k)^T W_k (x_n - m_k)`, normalized by log-sum-exp.
//!
//! Each step maximizes `L` over one factor, so the sequence of bounds never decreases (to
//! rounding). With `K = 1` and the Dirichlet prior the posterior is exact and `L` is the log
//! marginal likelihood of the Normal-Wishart model (a test checks this).
//!
//! # Stops ([`VbStop`])
//! - `Converged`: the bound per point changed by at most [`VbParams::tol`] between two
//!   iterations;
//! - `MaxIters`: [`VbParams::max_iters`] iterations ran (a result, not an error).
//!
//! The returned [`Gmm`] holds the posterior means: weights `E[pi_k]` (normalized), means
//! `m_k` and covariances `W_k^-1 / nu_k` (`E[Lambda_k]^-1`; what scikit-learn reports as
//! `covariances_`). Everything runs sequentially in a fixed order: the same seed gives the
//! same bytes.

use super::em::{dist2, kmeans_pp};
use super::spd::{
    cholesky, ln_det_chol, quad_form, scatter, spd_inverse, symmetrize, trace_product,
    weighted_mean,
};
use super::special::{digamma, kl_beta, ln_dirichlet_norm, ln_wishart_norm};
use super::{Gaussian, Gmm};
use crate::error::{Error, Result};

/// Default iteration cap of [`fit_vb`].
pub const DEFAULT_VB_MAX_ITERS: usize = 500;
/// Default tolerance on the change of the lower bound per point (nats).
pub const DEFAULT_VB_TOL: f64 = 1e-6;
/// Default precision factor `b0` of the mean prior (scikit-learn's `mean_precision_prior`).
pub const DEFAULT_MEAN_PRECISION: f64 = 1.0;
/// Default ridge added to the covariance prior `W0^-1` (scikit-learn's `reg_covar`).
pub const DEFAULT_REG_COVAR: f64 = 1e-6;

/// Prior of the mixture weights.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum WeightPrior {
    /// Truncated stick-breaking (Dirichlet process) prior, scikit-learn's default.
    #[default]
    DirichletProcess,
    /// Symmetric Dirichlet distribution.
    Dirichlet,
}

/// Parameters of [`fit_vb`] (see the [module docs](self) for the model).
#[derive(Clone, Debug)]
pub struct VbParams {
    /// Iteration cap (at least 1).
    pub max_iters: usize,
    /// Stop when the lower bound per point changes by at most `tol` (finite, `>= 0`).
    pub tol: f64,
    /// Prior of the weights.
    pub weight_prior: WeightPrior,
    /// Concentration `a0 > 0` of the weight prior; `None`: `1/K`.
    pub weight_concentration: Option<f64>,
    /// Precision factor `b0 > 0` of the mean prior.
    pub mean_precision: f64,
    /// Mean prior `m0` (length `D`); `None`: the data mean.
    pub mean_prior: Option<Vec<f64>>,
    /// Wishart degrees of freedom `nu0 > D - 1`; `None`: `D`.
    pub degrees_of_freedom: Option<f64>,
    /// Covariance prior `W0^-1` (row-major `D x D`, symmetric positive definite); `None`: the
    /// data covariance. [`VbParams::reg_covar`] is added to its diagonal in both cases.
    pub covariance_prior: Option<Vec<f64>>,
    /// Ridge `>= 0` added to the diagonal of the covariance prior.
    pub reg_covar: f64,
    /// Seed of the k-means++ start.
    pub seed: u64,
}

impl Default for VbParams {
    fn default() -> Self {
        VbParams {
            max_iters: DEFAULT_VB_MAX_ITERS,
            tol: DEFAULT_VB_TOL,
            weight_prior: WeightPrior::default(),
            weight_concentration: None,
            mean_precision: DEFAULT_MEAN_PRECISION,
            mean_prior: None,
            degrees_of_freedom: None,
            covariance_prior: None,
            reg_covar: DEFAULT_REG_COVAR,
            seed: 0,
        }
    }
}

/// Why [`fit_vb`] stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VbStop {
    /// The lower bound stopped changing.
    Converged,
    /// The iteration cap was reached.
    MaxIters,
}

/// What [`fit_vb`] did.
#[derive(Clone, Debug)]
pub struct VbReport {
    /// Iterations (M-step, bound, E-step) run.
    pub iters: usize,
    /// The evidence lower bound of the returned posterior (nats, whole data set).
    pub elbo: f64,
    /// The bound after each iteration's M-step, in order (never decreasing, to rounding).
    pub elbo_history: Vec<f64>,
    /// Why it stopped.
    pub stop: VbStop,
    /// Expected number of points per component, `N_k = sum_n r_nk`.
    pub counts: Vec<f64>,
    /// Components holding at least one point's worth of responsibility (`N_k >= 1`).
    pub effective_components: usize,
}

/// Fits a variational Bayesian mixture of at most `components` Gaussians to `points`
/// (row-major `n x dim`); see the [module docs](self).
///
/// # Errors
/// [`Error::Shape`] if `points.len()` is not a multiple of `dim` or a prior has the wrong
/// length; [`Error::InvalidParam`] for `dim = 0`, `components = 0`, fewer than
/// `max(2, components)` points, non-finite points, or bad `params` (the message names the
/// parameter); [`tensortrain::Error::NotPositiveDefinite`] (in [`Error::Tt`]) if the
/// covariance prior is not positive definite (constant data: raise `reg_covar`).
pub fn fit_vb(
    points: &[f64],
    dim: usize,
    components: usize,
    params: &VbParams,
) -> Result<(Gmm, VbReport)> {
    let n = check_data(points, dim, components)?;
    let prior = Prior::new(points, dim, components, params)?;
    let k = components;
    let centres = kmeans_pp(points, dim, k, params.seed);
    let mut resp = vec![0.0; n * k];
    for (i, x) in points.chunks_exact(dim).enumerate() {
        let best = (0..k)
            .map(|c| (c, dist2(x, &centres[c * dim..(c + 1) * dim])))
            .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a })
            .0;
        resp[i * k + best] = 1.0;
    }
    // Sum of r ln r of the current responsibilities (0 for the hard start).
    let mut neg_entropy = 0.0;
    let mut history = Vec::new();
    let mut stop = VbStop::MaxIters;
    let mut post;
    loop {
        post = Posterior::m_step(points, &resp, &prior)?;
        let elbo = post.elbo(&prior) - neg_entropy;
        history.push(elbo);
        if let [.., a, b] = history[..] {
            if (b - a).abs() <= params.tol * n as f64 {
                stop = VbStop::Converged;
                break;
            }
        }
        if history.len() >= params.max_iters {
            break;
        }
        neg_entropy = post.e_step(points, &mut resp);
    }
    let gmm = post.mixture(&prior)?;
    let report = VbReport {
        iters: history.len(),
        elbo: *history.last().expect("at least one iteration"),
        elbo_history: history,
        stop,
        effective_components: post.counts.iter().filter(|&&c| c >= 1.0).count(),
        counts: post.counts,
    };
    Ok((gmm, report))
}

fn check_data(points: &[f64], dim: usize, components: usize) -> Result<usize> {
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
    if components == 0 {
        return Err(Error::param("components", "must be at least 1, got 0"));
    }
    if n < components.max(2) {
        return Err(Error::param(
            "points",
            format!(
                "need at least max(2, components) = {} points, got {n}",
                components.max(2)
            ),
        ));
    }
    if let Some(v) = points.iter().find(|v| !v.is_finite()) {
        return Err(Error::param(
            "points",
            format!("all must be finite, found {v}"),
        ));
    }
    Ok(n)
}

/// The validated prior and its derived constants.
struct Prior {
    d: usize,
    k: usize,
    weights: WeightPrior,
    a0: f64,
    b0: f64,
    m0: Vec<f64>,
    nu0: f64,
    /// `W0^-1`, row-major.
    w0inv: Vec<f64>,
    /// `ln B(W0, nu0)`, the Wishart normalizer.
    ln_b0: f64,
}

impl Prior {
    fn new(points: &[f64], d: usize, k: usize, p: &VbParams) -> Result<Self> {
        let n = points.len() / d;
        if p.max_iters == 0 {
            return Err(Error::param("max_iters", "must be at least 1"));
        }
        let positive = |name: &'static str, v: f64| {
            if v > 0.0 && v.is_finite() {
                Ok(v)
            } else {
                Err(Error::param(
                    name,
                    format!("must be positive and finite, got {v}"),
                ))
            }
        };
        if !(p.tol >= 0.0 && p.tol.is_finite()) {
            return Err(Error::param(
                "tol",
                format!("must be finite and >= 0, got {}", p.tol),
            ));
        }
        if !(p.reg_covar >= 0.0 && p.reg_covar.is_finite()) {
            return Err(Error::param(
                "reg_covar",
                format!("must be finite and >= 0, got {}", p.reg_covar),
            ));
        }
        let a0 = positive(
            "weight_concentration",
            p.weight_concentration.unwrap_or(1.0 / k as f64),
        )?;
        let b0 = positive("mean_precision", p.mean_precision)?;
        let nu0 = p.degrees_of_freedom.unwrap_or(d as f64);
        if !(nu0 > d as f64 - 1.0 && nu0.is_finite()) {
            return Err(Error::param(
                "degrees_of_freedom",
                format!("must be finite and > dim - 1 = {}, got {nu0}", d - 1),
            ));
        }
        let mean: Vec<f64> = (0..d)
            .map(|j| points.iter().skip(j).step_by(d).sum::<f64>() / n as f64)
            .collect();
        let m0 = match &p.mean_prior {
            None => mean.clone(),
            Some(m) if m.len() != d => {
                return Err(Error::shape(format!(
                    "mean_prior has {} entries for {d}-D points",
                    m.len()
                )))
            }
            Some(m) if m.iter().any(|v| !v.is_finite()) => {
                return Err(Error::param("mean_prior", "all entries must be finite"))
            }
            Some(m) => m.clone(),
        };
        let mut w0inv = match &p.covariance_prior {
            None => {
                let mut c = scatter(points, d, &mean, |_| 1.0);
                c.iter_mut().for_each(|v| *v /= (n - 1) as f64);
                c
            }
            Some(c) if c.len() != d * d => {
                return Err(Error::shape(format!(
                    "covariance_prior has {} entries, a {d}-D one needs {}",
                    c.len(),
                    d * d
                )))
            }
            Some(c) => c.clone(),
        };
        for j in 0..d {
            w0inv[j * d + j] += p.reg_covar;
        }
        let chol = cholesky(&w0inv, d).map_err(|why| {
            Error::Tt(tensortrain::Error::NotPositiveDefinite(format!(
                "VB covariance prior: {why}; raise reg_covar (constant or collinear data?)"
            )))
        })?;
        let ln_b0 = ln_wishart_norm(ln_det_chol(&chol, d), nu0, d);
        Ok(Prior {
            d,
            k,
            weights: p.weight_prior,
            a0,
            b0,
            m0,
            nu0,
            w0inv,
            ln_b0,
        })
    }
}

/// The variational posterior of the parameters and the statistics it was built from.
struct Posterior {
    counts: Vec<f64>,
    /// `xbar_k`, row-major `K x D` (the prior mean where `N_k = 0`).
    xbar: Vec<f64>,
    /// `N_k S_k`, `K` row-major `D x D` blocks.
    scatter: Vec<f64>,
    beta: Vec<f64>,
    m: Vec<f64>,
    nu: Vec<f64>,
    /// `W_k^-1`, `K` blocks.
    winv: Vec<f64>,
    /// Lower Cholesky factors of `W_k^-1`.
    chol: Vec<f64>,
    /// `ln |W_k^-1|`.
    ln_det_winv: Vec<f64>,
    /// Weight posterior: Dirichlet `a_k` in `.0`, or Beta sticks `(g1_k, g2_k)`.
    sticks: Vec<(f64, f64)>,
    e_ln_pi: Vec<f64>,
    e_ln_lambda: Vec<f64>,
}

impl Posterior {
    fn m_step(points: &[f64], resp: &[f64], p: &Prior) -> Result<Self> {
        let (d, k) = (p.d, p.k);
        let mut post = Posterior {
            counts: vec![0.0; k],
            xbar: vec![0.0; k * d],
            scatter: vec![0.0; k * d * d],
            beta: vec![0.0; k],
            m: vec![0.0; k * d],
            nu: vec![0.0; k],
            winv: vec![0.0; k * d * d],
            chol: vec![0.0; k * d * d],
            ln_det_winv: vec![0.0; k],
            sticks: vec![(0.0, 0.0); k],
            e_ln_pi: vec![0.0; k],
            e_ln_lambda: vec![0.0; k],
        };
        for c in 0..k {
            let w = |i: usize| resp[i * k + c];
            let nk: f64 = (0..points.len() / d).map(w).sum();
            post.counts[c] = nk;
            let xbar = if nk > 0.0 {
                weighted_mean(points, d, w, nk)
            } else {
                p.m0.clone()
            };
            let s = if nk > 0.0 {
                scatter(points, d, &xbar, w)
            } else {
                vec![0.0; d * d]
            };
            let beta = p.b0 + nk;
            let shrink = p.b0 * nk / beta;
            let mut winv = p.w0inv.clone();
            for a in 0..d {
                let da = xbar[a] - p.m0[a];
                for b in 0..d {
                    winv[a * d + b] += s[a * d + b] + shrink * da * (xbar[b] - p.m0[b]);
                }
            }
            symmetrize(&mut winv, d);
            let chol = cholesky(&winv, d).map_err(|why| {
                Error::Tt(tensortrain::Error::NotPositiveDefinite(format!(
                    "VB posterior scale of component {c}: {why}"
                )))
            })?;
            let nu = p.nu0 + nk;
            let ln_det = ln_det_chol(&chol, d);
            post.e_ln_lambda[c] = (1..=d)
                .map(|i| digamma(0.5 * (nu + 1.0 - i as f64)))
                .sum::<f64>()
                + d as f64 * std::f64::consts::LN_2
                - ln_det;
            for ((m, m0), x) in post.m[c * d..(c + 1) * d].iter_mut().zip(&p.m0).zip(&xbar) {
                *m = (p.b0 * m0 + nk * x) / beta;
            }
            post.xbar[c * d..(c + 1) * d].copy_from_slice(&xbar);
            post.scatter[c * d * d..(c + 1) * d * d].copy_from_slice(&s);
            post.winv[c * d * d..(c + 1) * d * d].copy_from_slice(&winv);
            post.chol[c * d * d..(c + 1) * d * d].copy_from_slice(&chol);
            post.beta[c] = beta;
            post.nu[c] = nu;
            post.ln_det_winv[c] = ln_det;
        }
        match p.weights {
            WeightPrior::Dirichlet => {
                let total: f64 = post.counts.iter().map(|n| p.a0 + n).sum();
                for c in 0..k {
                    let a = p.a0 + post.counts[c];
                    post.sticks[c] = (a, 0.0);
                    post.e_ln_pi[c] = digamma(a) - digamma(total);
                }
            }
            WeightPrior::DirichletProcess => {
                let mut rest: f64 = post.counts.iter().sum();
                let mut ln_remaining = 0.0;
                for c in 0..k {
                    rest -= post.counts[c];
                    let (g1, g2) = (1.0 + post.counts[c], p.a0 + rest.max(0.0));
                    let psi = digamma(g1 + g2);
                    post.sticks[c] = (g1, g2);
                    post.e_ln_pi[c] = digamma(g1) - psi + ln_remaining;
                    ln_remaining += digamma(g2) - psi;
                }
            }
        }
        Ok(post)
    }

    /// The lower bound without the `- sum r ln r` term (Bishop 10.70-10.77).
    fn elbo(&self, p: &Prior) -> f64 {
        let (d, k) = (p.d, p.k);
        let df = d as f64;
        let ln_2pi = (2.0 * std::f64::consts::PI).ln();
        let mut total = 0.0;
        for c in 0..k {
            let (nk, beta, nu) = (self.counts[c], self.beta[c], self.nu[c]);
            let w = spd_inverse(&self.chol[c * d * d..(c + 1) * d * d], d);
            let mean = &self.m[c * d..(c + 1) * d];
            let e_ln_lambda = self.e_ln_lambda[c];
            // 10.71: E[ln p(X | Z, mu, Lambda)].
            let dx: Vec<f64> = (0..d).map(|j| self.xbar[c * d + j] - mean[j]).collect();
            total += 0.5
                * (nk * (e_ln_lambda - df / beta - df * ln_2pi)
                    - nu * trace_product(&self.scatter[c * d * d..(c + 1) * d * d], &w)
                    - nu * nk * quad_form(&w, &dx, d));
            // 10.72: E[ln p(Z | pi)].
            total += nk * self.e_ln_pi[c];
            // 10.74: E[ln p(mu, Lambda)].
            let dm: Vec<f64> = (0..d).map(|j| mean[j] - p.m0[j]).collect();
            total += 0.5
                * (df * (p.b0 / (2.0 * std::f64::consts::PI)).ln() + e_ln_lambda
                    - df * p.b0 / beta
                    - p.b0 * nu * quad_form(&w, &dm, d))
                + p.ln_b0
                + 0.5 * (p.nu0 - df - 1.0) * e_ln_lambda
                - 0.5 * nu * trace_product(&p.w0inv, &w);
            // 10.77: - E[ln q(mu, Lambda)], with the Wishart entropy H.
            let ln_b = ln_wishart_norm(self.ln_det_winv[c], nu, d);
            let entropy = -ln_b - 0.5 * (nu - df - 1.0) * e_ln_lambda + 0.5 * nu * df;
            total -= 0.5 * e_ln_lambda + 0.5 * df * (beta / (2.0 * std::f64::consts::PI)).ln()
                - 0.5 * df
                - entropy;
        }
        // 10.73 and 10.76: E[ln p(pi)] - E[ln q(pi)].
        total += match p.weights {
            WeightPrior::Dirichlet => {
                let a: Vec<f64> = self.sticks.iter().map(|s| s.0).collect();
                ln_dirichlet_norm(&vec![p.a0; k]) - ln_dirichlet_norm(&a)
                    + (0..k).map(|c| (p.a0 - a[c]) * self.e_ln_pi[c]).sum::<f64>()
            }
            WeightPrior::DirichletProcess => -self
                .sticks
                .iter()
                .map(|&(g1, g2)| kl_beta(g1, g2, 1.0, p.a0))
                .sum::<f64>(),
        };
        total
    }

    /// Responsibilities from the current posterior, into `resp`; returns `sum r ln r`.
    fn e_step(&self, points: &[f64], resp: &mut [f64]) -> f64 {
        let k = self.counts.len();
        let d = points.len() / (resp.len() / k);
        let df = d as f64;
        let ln_2pi = (2.0 * std::f64::consts::PI).ln();
        let consts: Vec<f64> = (0..k)
            .map(|c| {
                self.e_ln_pi[c] + 0.5 * self.e_ln_lambda[c]
                    - 0.5 * df * ln_2pi
                    - 0.5 * df / self.beta[c]
            })
            .collect();
        let mut y = vec![0.0; d];
        let mut neg_entropy = 0.0;
        for (x, r) in points.chunks_exact(d).zip(resp.chunks_exact_mut(k)) {
            let mut max = f64::NEG_INFINITY;
            for c in 0..k {
                let l = &self.chol[c * d * d..(c + 1) * d * d];
                let mean = &self.m[c * d..(c + 1) * d];
                // y = L^-1 (x - m), so that |y|^2 = (x - m)^T W (x - m).
                let mut q = 0.0;
                for a in 0..d {
                    let mut v = x[a] - mean[a];
                    for b in 0..a {
                        v -= l[a * d + b] * y[b];
                    }
                    y[a] = v / l[a * d + a];
                    q += y[a] * y[a];
                }
                r[c] = consts[c] - 0.5 * self.nu[c] * q;
                max = max.max(r[c]);
            }
            let lse = max + r.iter().map(|v| (v - max).exp()).sum::<f64>().ln();
            for v in r.iter_mut() {
                let ln_r = *v - lse;
                *v = ln_r.exp();
                if *v > 0.0 {
                    neg_entropy += *v * ln_r;
                }
            }
        }
        neg_entropy
    }

    /// The posterior-mean mixture.
    fn mixture(&self, p: &Prior) -> Result<Gmm> {
        let (d, k) = (p.d, p.k);
        let mut weights: Vec<f64> = match p.weights {
            WeightPrior::Dirichlet => self.sticks.iter().map(|s| s.0).collect(),
            WeightPrior::DirichletProcess => {
                let mut left = 1.0;
                self.sticks
                    .iter()
                    .map(|&(g1, g2)| {
                        let w = left * g1 / (g1 + g2);
                        left *= g2 / (g1 + g2);
                        w
                    })
                    .collect()
            }
        };
        let total: f64 = weights.iter().sum();
        weights.iter_mut().for_each(|w| *w /= total);
        let comps = (0..k)
            .map(|c| {
                let mut cov = self.winv[c * d * d..(c + 1) * d * d].to_vec();
                cov.iter_mut().for_each(|v| *v /= self.nu[c]);
                Gaussian::new(self.m[c * d..(c + 1) * d].to_vec(), cov).map_err(Error::from)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Gmm::new(weights, comps)?)
    }
}
