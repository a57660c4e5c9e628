//! Gaussian mixture densities (thesis 3.6.1 and 3.6.3).
//!
//! A [`Gmm`] in `d` dimensions with `K` components is
//! `p(x) = sum_k w_k N(x; mu_k, Sigma_k)` with weights `w_k > 0` summing to 1, means `mu_k`
//! and full covariances `Sigma_k` (symmetric positive definite).
//!
//! # Layout
//! Means are stored row-major `K x d`; covariances and their lower Cholesky factors `L_k`
//! (`Sigma_k = L_k L_k^T`) row-major `K x d x d`. Batches of points are row-major `len x d`.
//!
//! # Density
//! `ln N(x; mu, Sigma) = -|z|^2 / 2 - sum_i ln L_ii - (d/2) ln(2 pi)` with `z = L^{-1}(x - mu)`
//! by forward substitution; the mixture is combined with a streaming log-sum-exp, so the
//! log-density is finite far in the tails where the density itself underflows.
//!
//! - [`Gmm::random`] draws the thesis's comparison mixtures (equal weights, isotropic, means
//!   uniform in the unit box).
//! - [`fit_em`] fits a mixture to points by expectation-maximization (k-means++ start).
//! - [`insertion_demonstrations`] synthesizes a 6-D pose demonstration set like 3.6.3.
//! - `Gmm` is a [`BatchFn`], so TT-cross can approximate its density.

mod demo;
mod em;

pub use demo::{insertion_demonstrations, DemoParams, Demonstrations, UnitBox};
pub use em::{fit_em, EmParams, EmReport, EmStop};

use crate::error::{Error, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tensortrain::func::BatchFn;

/// Tolerance on `|sum of weights - 1|` for `K` components: `4 K f32::EPSILON`, so weights that
/// were stored in single precision are accepted (and renormalized), while weights that are
/// wrong by more than about `1e-6` per component are rejected.
pub fn weight_sum_tol(components: usize) -> f64 {
    4.0 * components as f64 * f32::EPSILON as f64
}

/// A Gaussian mixture with full covariances (see the module docs).
#[derive(Clone, Debug)]
pub struct Gmm {
    dim: usize,
    weights: Vec<f64>,
    means: Vec<f64>,
    covs: Vec<f64>,
    chols: Vec<f64>,
    /// `ln w_k - sum_i ln L_ii - (d/2) ln(2 pi)` per component.
    log_consts: Vec<f64>,
}

impl Gmm {
    /// A mixture from weights, means (`K` vectors of length `d`) and covariances (`K`
    /// row-major `d x d` matrices).
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for no components, `d = 0`, a weight that is not positive and
    /// finite, weights whose sum differs from 1 by more than [`weight_sum_tol`], or non-finite
    /// means; [`Error::Shape`] for inconsistent lengths; [`Error::NotPositiveDefinite`] for a
    /// covariance that is not symmetric positive definite (the message names the component).
    pub fn new(weights: Vec<f64>, means: Vec<Vec<f64>>, covs: Vec<Vec<f64>>) -> Result<Self> {
        let k = weights.len();
        if k == 0 {
            return Err(Error::param(
                "weights",
                "a mixture needs at least one component",
            ));
        }
        if means.len() != k || covs.len() != k {
            return Err(Error::shape(format!(
                "{k} weights but {} means and {} covariances",
                means.len(),
                covs.len()
            )));
        }
        let dim = means[0].len();
        if dim == 0 {
            return Err(Error::param("means", "dimension must be at least 1"));
        }
        if let Some(w) = weights.iter().find(|w| !(w.is_finite() && **w > 0.0)) {
            return Err(Error::param(
                "weights",
                format!("each weight must be positive and finite, got {w}"),
            ));
        }
        let total: f64 = weights.iter().sum();
        if (total - 1.0).abs() > weight_sum_tol(k) {
            return Err(Error::param(
                "weights",
                format!(
                    "must sum to 1 (within {:e}), they sum to {total}",
                    weight_sum_tol(k)
                ),
            ));
        }
        let weights: Vec<f64> = weights.iter().map(|w| w / total).collect();
        let mut flat_means = Vec::with_capacity(k * dim);
        let mut flat_covs = Vec::with_capacity(k * dim * dim);
        for (c, (m, s)) in means.iter().zip(&covs).enumerate() {
            if m.len() != dim {
                return Err(Error::shape(format!(
                    "mean {c} has {} entries, mean 0 has {dim}",
                    m.len()
                )));
            }
            if m.iter().any(|v| !v.is_finite()) {
                return Err(Error::param(
                    "means",
                    format!("mean {c} is not finite: {m:?}"),
                ));
            }
            if s.len() != dim * dim {
                return Err(Error::shape(format!(
                    "covariance {c} has {} entries, a {dim} x {dim} matrix needs {}",
                    s.len(),
                    dim * dim
                )));
            }
            flat_means.extend_from_slice(m);
            flat_covs.extend_from_slice(s);
        }
        Self::from_flat(dim, weights, flat_means, flat_covs)
    }

    /// Mixture of isotropic Gaussians `N(mu_k, variance I)`.
    ///
    /// # Errors
    /// As [`Gmm::new`], and [`Error::InvalidParam`] for a variance that is not positive.
    pub fn isotropic(weights: Vec<f64>, means: Vec<Vec<f64>>, variance: f64) -> Result<Self> {
        if !(variance.is_finite() && variance > 0.0) {
            return Err(Error::param(
                "variance",
                format!("must be positive and finite, got {variance}"),
            ));
        }
        let dim = means.first().map_or(0, Vec::len);
        let covs = (0..means.len())
            .map(|_| scaled_identity(dim, variance))
            .collect();
        Self::new(weights, means, covs)
    }

    /// The thesis's comparison mixture (3.6.1): `components` equally weighted isotropic
    /// Gaussians of the given variance with means uniform in the unit box `[0, 1]^dim`.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for `dim = 0`, `components = 0` or a non-positive variance.
    pub fn random(dim: usize, components: usize, variance: f64, seed: u64) -> Result<Self> {
        if dim == 0 || components == 0 {
            return Err(Error::param(
                "dim/components",
                format!("both must be at least 1, got {dim} and {components}"),
            ));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let means = (0..components)
            .map(|_| (0..dim).map(|_| rng.random::<f64>()).collect())
            .collect();
        Self::isotropic(vec![1.0 / components as f64; components], means, variance)
    }

    /// Builds from validated flat storage (weights already summing to 1).
    pub(crate) fn from_flat(
        dim: usize,
        weights: Vec<f64>,
        means: Vec<f64>,
        covs: Vec<f64>,
    ) -> Result<Self> {
        let k = weights.len();
        let mut chols = vec![0.0; k * dim * dim];
        let mut log_consts = Vec::with_capacity(k);
        let half_log_2pi = 0.5 * (2.0 * std::f64::consts::PI).ln();
        for c in 0..k {
            let a = &covs[c * dim * dim..(c + 1) * dim * dim];
            let l = &mut chols[c * dim * dim..(c + 1) * dim * dim];
            cholesky(a, dim, l).map_err(|why| {
                Error::NotPositiveDefinite(format!("covariance of component {c}: {why}"))
            })?;
            let log_det_half: f64 = (0..dim).map(|i| l[i * dim + i].ln()).sum();
            log_consts.push(weights[c].ln() - log_det_half - dim as f64 * half_log_2pi);
        }
        Ok(Gmm {
            dim,
            weights,
            means,
            covs,
            chols,
            log_consts,
        })
    }

    /// Number of variables `d`.
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// Number of components `K`.
    pub fn components(&self) -> usize {
        self.weights.len()
    }
    /// The weights (summing to 1).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }
    /// Mean of component `k`.
    ///
    /// # Panics
    /// If `k >= self.components()`.
    pub fn mean(&self, k: usize) -> &[f64] {
        &self.means[k * self.dim..(k + 1) * self.dim]
    }
    /// Covariance of component `k`, row-major `d x d`.
    ///
    /// # Panics
    /// If `k >= self.components()`.
    pub fn covariance(&self, k: usize) -> &[f64] {
        let s = self.dim * self.dim;
        &self.covs[k * s..(k + 1) * s]
    }
    /// Lower Cholesky factor `L_k` of component `k`'s covariance, row-major `d x d`.
    ///
    /// # Panics
    /// If `k >= self.components()`.
    pub fn cholesky_factor(&self, k: usize) -> &[f64] {
        let s = self.dim * self.dim;
        &self.chols[k * s..(k + 1) * s]
    }

    /// `ln(w_k N(x; mu_k, Sigma_k))`, using `scratch` (length `>= d`) and not allocating.
    ///
    /// # Panics
    /// If `x.len() != d`, `scratch.len() < d` or `k` is out of range.
    pub fn component_log_density_with(&self, k: usize, x: &[f64], scratch: &mut [f64]) -> f64 {
        let d = self.dim;
        assert_eq!(
            x.len(),
            d,
            "point of length {} for a {d}-D mixture",
            x.len()
        );
        let mu = self.mean(k);
        let l = self.cholesky_factor(k);
        let z = &mut scratch[..d];
        let mut q = 0.0;
        for i in 0..d {
            let mut s = x[i] - mu[i];
            for j in 0..i {
                s -= l[i * d + j] * z[j];
            }
            z[i] = s / l[i * d + i];
            q += z[i] * z[i];
        }
        self.log_consts[k] - 0.5 * q
    }

    /// `ln p(x)`, using `scratch` (length `>= d`) and not allocating.
    ///
    /// # Panics
    /// If `x.len() != d` or `scratch.len() < d`.
    pub fn log_density_with(&self, x: &[f64], scratch: &mut [f64]) -> f64 {
        let mut lse = LogSumExp::new();
        for k in 0..self.components() {
            lse.add(self.component_log_density_with(k, x, scratch));
        }
        lse.value()
    }

    /// `ln p(x)`.
    ///
    /// # Panics
    /// If `x.len() != d` (see [`Gmm::try_log_density`]).
    pub fn log_density(&self, x: &[f64]) -> f64 {
        let mut scratch = vec![0.0; self.dim];
        self.log_density_with(x, &mut scratch)
    }

    /// `ln p(x)`, checked.
    ///
    /// # Errors
    /// [`Error::Shape`] if `x.len() != d`.
    pub fn try_log_density(&self, x: &[f64]) -> Result<f64> {
        self.check_point(x)?;
        Ok(self.log_density(x))
    }

    /// `p(x)`.
    ///
    /// # Panics
    /// If `x.len() != d`.
    pub fn density(&self, x: &[f64]) -> f64 {
        self.log_density(x).exp()
    }

    /// One sample, drawn with `rng`, written into `out` (length `d`): pick a component by
    /// weight, then `mu + L z` with `z` standard normal.
    ///
    /// # Panics
    /// If `out.len() != d`.
    pub fn sample_into<R: Rng + ?Sized>(&self, rng: &mut R, out: &mut [f64]) {
        let d = self.dim;
        assert_eq!(out.len(), d);
        let u: f64 = rng.random();
        let mut acc = 0.0;
        let mut k = self.components() - 1;
        for (c, w) in self.weights.iter().enumerate() {
            acc += w;
            if u < acc {
                k = c;
                break;
            }
        }
        let mut z = [0.0f64; 32];
        let mut z_heap;
        let z: &mut [f64] = if d <= z.len() {
            &mut z[..d]
        } else {
            z_heap = vec![0.0; d];
            &mut z_heap
        };
        for zi in z.iter_mut() {
            *zi = standard_normal(rng);
        }
        let (mu, l) = (self.mean(k), self.cholesky_factor(k));
        for i in 0..d {
            out[i] = mu[i] + (0..=i).map(|j| l[i * d + j] * z[j]).sum::<f64>();
        }
    }

    /// `n` samples, row-major `n x d`, deterministic in `seed`.
    pub fn sample(&self, n: usize, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut out = vec![0.0; n * self.dim];
        for row in out.chunks_exact_mut(self.dim) {
            self.sample_into(&mut rng, row);
        }
        out
    }

    fn check_point(&self, x: &[f64]) -> Result<()> {
        if x.len() != self.dim {
            return Err(Error::shape(format!(
                "point of length {} for a {}-D mixture",
                x.len(),
                self.dim
            )));
        }
        Ok(())
    }
}

impl BatchFn for Gmm {
    fn ndim(&self) -> usize {
        self.dim
    }
    /// Densities `p(x)` of a row-major batch, in parallel over chunks (each value depends only
    /// on its row, so the result does not depend on the thread count).
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> tensortrain::Result<()> {
        let d = self.dim;
        tensortrain::func::map_rows_with(
            d,
            x,
            out,
            || vec![0.0; d],
            |row, z| self.log_density_with(row, z).exp(),
        )
    }
}

/// Streaming `ln sum_i exp(a_i)`: a running maximum and a sum scaled by it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LogSumExp {
    max: f64,
    sum: f64,
}

impl LogSumExp {
    pub(crate) fn new() -> Self {
        LogSumExp {
            max: f64::NEG_INFINITY,
            sum: 0.0,
        }
    }
    pub(crate) fn add(&mut self, a: f64) {
        if a == f64::NEG_INFINITY {
            return;
        }
        if a > self.max {
            self.sum = self.sum * (self.max - a).exp() + 1.0;
            self.max = a;
        } else {
            self.sum += (a - self.max).exp();
        }
    }
    pub(crate) fn value(&self) -> f64 {
        if self.sum == 0.0 {
            f64::NEG_INFINITY
        } else {
            self.max + self.sum.ln()
        }
    }
}

/// A standard normal draw (Box-Muller; one of the pair is discarded to keep the draw count
/// per sample fixed, which keeps seeded streams easy to reason about).
pub(crate) fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    // 1 - u is in (0, 1], so the logarithm is finite.
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

pub(crate) fn scaled_identity(d: usize, s: f64) -> Vec<f64> {
    let mut m = vec![0.0; d * d];
    for i in 0..d {
        m[i * d + i] = s;
    }
    m
}

/// Lower Cholesky factor of a row-major symmetric `d x d` matrix into `l`.
///
/// Symmetry is checked to `16 EPS max|a_ij|` (a matrix assembled as `sum r x x^T` is symmetric
/// to rounding); a pivot must be positive and above `d EPS max_i a_ii` (below that the
/// factorization is rounding noise and the density would be meaningless).
pub(crate) fn cholesky(a: &[f64], d: usize, l: &mut [f64]) -> std::result::Result<(), String> {
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if !scale.is_finite() {
        return Err("has non-finite entries".into());
    }
    for i in 0..d {
        for j in 0..i {
            if (a[i * d + j] - a[j * d + i]).abs() > 16.0 * f64::EPSILON * scale {
                return Err(format!(
                    "not symmetric: entry ({i},{j}) = {} but ({j},{i}) = {}",
                    a[i * d + j],
                    a[j * d + i]
                ));
            }
        }
    }
    let max_diag = (0..d).fold(0.0f64, |m, i| m.max(a[i * d + i]));
    let floor = d as f64 * f64::EPSILON * max_diag;
    l.iter_mut().for_each(|v| *v = 0.0);
    for j in 0..d {
        let mut s = a[j * d + j];
        for k in 0..j {
            s -= l[j * d + k] * l[j * d + k];
        }
        if s.is_nan() || s <= floor {
            return Err(format!(
                "pivot {j} is {s:e} (needs to be positive, above {floor:e})"
            ));
        }
        let ljj = s.sqrt();
        l[j * d + j] = ljj;
        for i in j + 1..d {
            let mut s = a[i * d + j];
            for k in 0..j {
                s -= l[i * d + k] * l[j * d + k];
            }
            l[i * d + j] = s / ljj;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
