//! Gaussian densities and Gaussian mixtures with exact integrals.
//!
//! A Gaussian `N(mu, Sigma)` in `d` variables has the density
//!
//! ```text
//! p(x) = (2 pi)^(-d/2) det(Sigma)^(-1/2) exp(-|L^{-1} (x - mu)|^2 / 2),   Sigma = L L^T
//! ```
//!
//! (Cholesky factor `L`, computed here), and integrates to 1 over `R^d`. A mixture
//! `sum_j w_j N(mu_j, Sigma_j)` integrates to `sum_j w_j` over `R^d`. On a bounded box the
//! integral is smaller by the mass outside, which is below `1e-6` per component when the box
//! reaches 5 standard deviations beyond each mean on every axis (the default bounds).

use super::{check_dim, KnownOptimum, TestFunction};
use crate::error::{Error, Result};
use crate::func::{map_rows_with, BatchFn};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Default half-width of the standard box, in standard deviations per axis.
const BOX_SIGMAS: f64 = 5.0;

#[derive(Clone, Debug, PartialEq)]
enum Cov {
    /// `sigma^2 I`.
    Iso(f64),
    /// Lower Cholesky factor, row-major `d x d`.
    Chol(Vec<f64>),
}

/// A Gaussian density, isotropic or with a full covariance.
#[derive(Clone, Debug, PartialEq)]
pub struct Gaussian {
    mean: Vec<f64>,
    cov: Cov,
    /// `-(d log(2 pi) + log det Sigma) / 2`.
    log_norm: f64,
    bounds: Vec<(f64, f64)>,
}

impl Gaussian {
    /// Registry name.
    pub const NAME: &'static str = "gaussian";

    /// `N(mean, sigma^2 I)`.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for an empty or non-finite mean or a non-positive `sigma`.
    pub fn isotropic(mean: Vec<f64>, sigma: f64) -> Result<Self> {
        check_mean(&mean)?;
        if !(sigma > 0.0 && sigma.is_finite()) {
            return Err(Error::param(
                "sigma",
                format!("must be positive and finite, got {sigma}"),
            ));
        }
        let d = mean.len() as f64;
        let log_norm = -0.5 * d * (std::f64::consts::TAU.ln() + 2.0 * sigma.ln());
        let bounds = mean
            .iter()
            .map(|&m| (m - BOX_SIGMAS * sigma, m + BOX_SIGMAS * sigma))
            .collect();
        Ok(Gaussian {
            mean,
            cov: Cov::Iso(sigma),
            log_norm,
            bounds,
        })
    }

    /// `N(mean, cov)` with `cov` a row-major `d x d` symmetric positive definite matrix.
    ///
    /// # Errors
    /// [`Error::Shape`] for a wrong length; [`Error::InvalidParam`] for a non-finite,
    /// non-symmetric or not positive definite covariance.
    pub fn new(mean: Vec<f64>, cov: &[f64]) -> Result<Self> {
        check_mean(&mean)?;
        let d = mean.len();
        if cov.len() != d * d {
            return Err(Error::shape(format!(
                "a {d}-variate covariance needs {} entries, got {}",
                d * d,
                cov.len()
            )));
        }
        let l = cholesky(cov, d)?;
        let log_det: f64 = (0..d).map(|i| 2.0 * l[i * d + i].ln()).sum();
        let log_norm = -0.5 * (d as f64 * std::f64::consts::TAU.ln() + log_det);
        let bounds = (0..d)
            .map(|i| {
                let s = cov[i * d + i].sqrt();
                (mean[i] - BOX_SIGMAS * s, mean[i] + BOX_SIGMAS * s)
            })
            .collect();
        Ok(Gaussian {
            mean,
            cov: Cov::Chol(l),
            log_norm,
            bounds,
        })
    }

    /// The same density with the standard box `[lo, hi]^d` (default: 5 standard deviations
    /// around the mean on each axis).
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for non-finite or inverted bounds.
    pub fn with_bounds(mut self, lo: f64, hi: f64) -> Result<Self> {
        check_box(lo, hi)?;
        self.bounds = vec![(lo, hi); self.mean.len()];
        Ok(self)
    }

    /// The mean.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// Exact integral over `R^d`: 1.
    pub fn integral(&self) -> f64 {
        1.0
    }

    /// `log p(x)`; `scratch` must hold `d` values (used for full covariances).
    ///
    /// # Panics
    /// If `x` or `scratch` is shorter than `d`.
    pub fn log_density_with(&self, x: &[f64], scratch: &mut [f64]) -> f64 {
        let d = self.mean.len();
        let q = match &self.cov {
            Cov::Iso(s) => {
                let r2: f64 = x[..d]
                    .iter()
                    .zip(&self.mean)
                    .map(|(a, m)| (a - m) * (a - m))
                    .sum();
                r2 / (s * s)
            }
            Cov::Chol(l) => {
                // z = L^{-1} (x - mu) by forward substitution.
                let z = &mut scratch[..d];
                for i in 0..d {
                    let row = &l[i * d..i * d + i];
                    let s: f64 = row.iter().zip(&z[..i]).map(|(a, b)| a * b).sum();
                    z[i] = (x[i] - self.mean[i] - s) / l[i * d + i];
                }
                z.iter().map(|v| v * v).sum()
            }
        };
        self.log_norm - 0.5 * q
    }

    /// `p(x)` (allocates scratch; use [`BatchFn::eval_points`] for batches).
    pub fn value(&self, x: &[f64]) -> f64 {
        let mut z = vec![0.0; self.mean.len()];
        self.log_density_with(x, &mut z).exp()
    }
}

fn check_mean(mean: &[f64]) -> Result<()> {
    check_dim("gaussian", mean.len(), 1)?;
    if let Some(i) = mean.iter().position(|m| !m.is_finite()) {
        return Err(Error::param("mean", format!("entry {i} is {}", mean[i])));
    }
    Ok(())
}

fn check_box(lo: f64, hi: f64) -> Result<()> {
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(Error::param(
            "bounds",
            format!("need finite lo < hi, got [{lo}, {hi}]"),
        ));
    }
    Ok(())
}

/// Lower Cholesky factor (row-major) of a symmetric positive definite `d x d` matrix.
///
/// # Errors
/// [`Error::InvalidParam`] if the matrix is not finite, not symmetric (to `1e-12` relative)
/// or not positive definite.
pub(crate) fn cholesky(a: &[f64], d: usize) -> Result<Vec<f64>> {
    if let Some(p) = a.iter().position(|v| !v.is_finite()) {
        return Err(Error::param("cov", format!("entry {p} is {}", a[p])));
    }
    for i in 0..d {
        for j in 0..i {
            let (u, v) = (a[i * d + j], a[j * d + i]);
            if (u - v).abs() > 1e-12 * u.abs().max(v.abs()) {
                return Err(Error::param(
                    "cov",
                    format!("not symmetric: entry ({i}, {j}) = {u} but ({j}, {i}) = {v}"),
                ));
            }
        }
    }
    let mut l = vec![0.0; d * d];
    for i in 0..d {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i * d + k] * l[j * d + k]).sum();
            if i == j {
                let p = a[i * d + i] - s;
                if p.is_nan() || p <= 0.0 {
                    return Err(Error::param(
                        "cov",
                        format!("not positive definite (pivot {i} is {p})"),
                    ));
                }
                l[i * d + i] = p.sqrt();
            } else {
                l[i * d + j] = (a[i * d + j] - s) / l[j * d + j];
            }
        }
    }
    Ok(l)
}

impl BatchFn for Gaussian {
    fn ndim(&self) -> usize {
        self.mean.len()
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        let d = self.mean.len();
        map_rows_with(
            d,
            x,
            out,
            || vec![0.0; d],
            |p, z| self.log_density_with(p, z).exp(),
        )
    }
}

impl TestFunction for Gaussian {
    fn name(&self) -> &str {
        Self::NAME
    }
    fn bounds(&self) -> Vec<(f64, f64)> {
        self.bounds.clone()
    }
    /// A density has no minimum of interest: `None`.
    fn optimum(&self) -> Option<(Vec<f64>, f64)> {
        None
    }
    /// The maximum, at the mean.
    fn global_optimum(&self) -> KnownOptimum {
        KnownOptimum::Maximum {
            x: self.mean.clone(),
            value: self.value(&self.mean),
        }
    }
    /// A density: maximized.
    fn is_density(&self) -> bool {
        true
    }
}

/// A Gaussian mixture `sum_j w_j N(mu_j, Sigma_j)` (weights need not sum to 1); its
/// integral over `R^d` is `sum_j w_j` ([`Gmm::integral`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Gmm {
    weights: Vec<f64>,
    components: Vec<Gaussian>,
    bounds: Vec<(f64, f64)>,
}

impl Gmm {
    /// Registry name.
    pub const NAME: &'static str = "gmm";

    /// A mixture of `components` with nonnegative `weights`. The standard box is the union of
    /// the components' boxes.
    ///
    /// # Errors
    /// [`Error::Shape`] if lengths or dimensions differ or there are no components;
    /// [`Error::InvalidParam`] for negative or non-finite weights.
    pub fn new(weights: Vec<f64>, components: Vec<Gaussian>) -> Result<Self> {
        if components.is_empty() || weights.len() != components.len() {
            return Err(Error::shape(format!(
                "a mixture needs one weight per component and at least one component, got {} \
                 weights and {} components",
                weights.len(),
                components.len()
            )));
        }
        let d = components[0].ndim();
        if let Some(j) = components.iter().position(|c| c.ndim() != d) {
            return Err(Error::shape(format!(
                "component {j} has {} variables but component 0 has {d}",
                components[j].ndim()
            )));
        }
        if let Some(j) = weights.iter().position(|w| !(w.is_finite() && *w >= 0.0)) {
            return Err(Error::param(
                "weights",
                format!("weight {j} is {}", weights[j]),
            ));
        }
        let bounds = (0..d)
            .map(|i| {
                components
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| {
                        (lo.min(c.bounds[i].0), hi.max(c.bounds[i].1))
                    })
            })
            .collect();
        Ok(Gmm {
            weights,
            components,
            bounds,
        })
    }

    /// Isotropic components `N(mu_j, sigma^2 I)` with a common `sigma`.
    ///
    /// # Errors
    /// As [`Gmm::new`] and [`Gaussian::isotropic`].
    pub fn isotropic(weights: Vec<f64>, means: Vec<Vec<f64>>, sigma: f64) -> Result<Self> {
        let comps = means
            .into_iter()
            .map(|m| Gaussian::isotropic(m, sigma))
            .collect::<Result<Vec<_>>>()?;
        Self::new(weights, comps)
    }

    /// The thesis's unnormalized form (B.1) `sum_j alpha_j exp(-beta_j |x - a_j|^2)`, which is
    /// the mixture with `sigma_j^2 = 1 / (2 beta_j)` and `w_j = alpha_j (pi / beta_j)^(d/2)`.
    ///
    /// # Errors
    /// As [`Gmm::new`]; [`Error::InvalidParam`] for non-positive `beta_j`.
    pub fn unnormalized(alphas: &[f64], betas: &[f64], centers: Vec<Vec<f64>>) -> Result<Self> {
        if alphas.len() != centers.len() || betas.len() != centers.len() {
            return Err(Error::shape("one alpha and one beta per center are needed"));
        }
        let mut comps = Vec::with_capacity(centers.len());
        let mut weights = Vec::with_capacity(centers.len());
        for ((&a, &b), c) in alphas.iter().zip(betas).zip(centers) {
            if !(b > 0.0 && b.is_finite()) {
                return Err(Error::param("beta", format!("must be positive, got {b}")));
            }
            let d = c.len() as f64;
            weights.push(a * (std::f64::consts::PI / b).powf(0.5 * d));
            comps.push(Gaussian::isotropic(c, (0.5 / b).sqrt())?);
        }
        Self::new(weights, comps)
    }

    /// A seeded random mixture: `components` isotropic Gaussians of standard deviation
    /// `sigma` with means uniform in `[bounds.0, bounds.1]^d` and weights uniform in
    /// `[0.5, 1.5]`, normalized to sum to 1 (so the integral over `R^d` is 1).
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for `d == 0`, no components, bad `sigma` or bounds;
    /// [`Error::TooLarge`] (`components`) if the mixture would not fit [`crate::memory::limit`].
    pub fn random(
        d: usize,
        components: usize,
        sigma: f64,
        bounds: (f64, f64),
        seed: u64,
    ) -> Result<Self> {
        check_dim(Self::NAME, d, 1)?;
        if components == 0 {
            return Err(Error::param(
                "components",
                "a mixture needs at least one component",
            ));
        }
        check_box(bounds.0, bounds.1)?;
        // Per component: the mean drawn here, and in the mixture its mean, box (2 d) and
        // weight, with the vectors' headers and the covariance: about 4 d + 16 words.
        crate::memory::check(
            "components",
            crate::memory::bytes(&[components, d.saturating_mul(4).saturating_add(16), 8]),
        )?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let means: Vec<Vec<f64>> = (0..components)
            .map(|_| {
                (0..d)
                    .map(|_| bounds.0 + (bounds.1 - bounds.0) * rng.random::<f64>())
                    .collect()
            })
            .collect();
        let mut w: Vec<f64> = (0..components).map(|_| 0.5 + rng.random::<f64>()).collect();
        let total: f64 = w.iter().sum();
        w.iter_mut().for_each(|v| *v /= total);
        Self::isotropic(w, means, sigma)
    }

    /// The same mixture with the standard box `[lo, hi]^d`.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for non-finite or inverted bounds.
    pub fn with_bounds(mut self, lo: f64, hi: f64) -> Result<Self> {
        check_box(lo, hi)?;
        self.bounds = vec![(lo, hi); self.bounds.len()];
        Ok(self)
    }

    /// Exact integral over `R^d`: the sum of the weights.
    pub fn integral(&self) -> f64 {
        self.weights.iter().sum()
    }
    /// The weights.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }
    /// The components.
    pub fn components(&self) -> &[Gaussian] {
        &self.components
    }

    fn value_with(&self, x: &[f64], z: &mut [f64]) -> f64 {
        self.weights
            .iter()
            .zip(&self.components)
            .map(|(w, c)| w * c.log_density_with(x, z).exp())
            .sum()
    }

    /// Value at one point (allocates scratch; use [`BatchFn::eval_points`] for batches).
    pub fn value(&self, x: &[f64]) -> f64 {
        let mut z = vec![0.0; self.ndim()];
        self.value_with(x, &mut z)
    }
}

impl BatchFn for Gmm {
    fn ndim(&self) -> usize {
        self.bounds.len()
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        let d = self.ndim();
        map_rows_with(d, x, out, || vec![0.0; d], |p, z| self.value_with(p, z))
    }
}

impl TestFunction for Gmm {
    fn name(&self) -> &str {
        Self::NAME
    }
    fn bounds(&self) -> Vec<(f64, f64)> {
        self.bounds.clone()
    }
    /// A density has no minimum of interest: `None`.
    fn optimum(&self) -> Option<(Vec<f64>, f64)> {
        None
    }
    /// A density: maximized.
    fn is_density(&self) -> bool {
        true
    }
}
