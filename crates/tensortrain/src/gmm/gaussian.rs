//! One Gaussian `N(mu, Sigma)`: isotropic (`Sigma = s I`, evaluated in `O(d)` with one
//! division) or with a full covariance and its Cholesky factor (`O(d^2)`).

use super::{check_box, half_ln_2pi, standard_normal, BOX_SIGMAS};
use crate::error::{Error, Result};
use rand::Rng;
use std::borrow::Cow;

#[derive(Clone, Debug, PartialEq)]
enum Cov {
    /// `variance I`, with `sigma = sqrt(variance)`.
    Iso { variance: f64, sigma: f64 },
    /// Row-major `d x d` covariance and its lower Cholesky factor.
    Full { cov: Vec<f64>, chol: Vec<f64> },
}

/// A Gaussian density `N(mu, Sigma)` in `d` variables (see the [module docs](super)).
#[derive(Clone, Debug, PartialEq)]
pub struct Gaussian {
    mean: Vec<f64>,
    cov: Cov,
    /// `sum_i ln L_ii = ln det(Sigma) / 2`.
    half_log_det: f64,
    /// `-ln det(Sigma) / 2 - (d/2) ln(2 pi)`.
    log_norm: f64,
    bounds: Vec<(f64, f64)>,
}

impl Gaussian {
    /// Registry name ([`crate::testfns::by_name`]).
    pub const NAME: &'static str = "gaussian";

    /// `N(mean, variance I)`.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for an empty or non-finite mean or a variance that is not
    /// positive and finite.
    pub fn isotropic(mean: Vec<f64>, variance: f64) -> Result<Self> {
        check_mean(&mean)?;
        if !(variance > 0.0 && variance.is_finite()) {
            return Err(Error::param(
                "variance",
                format!("must be positive and finite, got {variance}"),
            ));
        }
        let sigma = variance.sqrt();
        let half_log_det = 0.5 * mean.len() as f64 * variance.ln();
        let bounds = mean
            .iter()
            .map(|&m| (m - BOX_SIGMAS * sigma, m + BOX_SIGMAS * sigma))
            .collect();
        Ok(Gaussian::assemble(
            mean,
            Cov::Iso { variance, sigma },
            half_log_det,
            bounds,
        ))
    }

    /// `N(mean, cov)` with `cov` a row-major `d x d` symmetric positive definite matrix.
    ///
    /// ```
    /// use tensortrain::gmm::Gaussian;
    /// let g = Gaussian::new(vec![0.0, 1.0], vec![4.0, 2.0, 2.0, 2.0])?;
    /// assert_eq!(&g.cholesky_factor()[..], &[2.0, 0.0, 1.0, 1.0]);
    /// assert!((g.half_log_det() - 2f64.ln()).abs() < 1e-15);
    /// # Ok::<(), tensortrain::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for an empty or non-finite mean; [`Error::Shape`] for a
    /// covariance that is not `d x d`; [`Error::NotPositiveDefinite`] for one that is not
    /// finite, not symmetric to `16 EPS max|Sigma_ij|`, or has a Cholesky pivot at or below
    /// `d EPS max_i Sigma_ii` (rounding noise: the density would be meaningless).
    pub fn new(mean: Vec<f64>, cov: Vec<f64>) -> Result<Self> {
        check_mean(&mean)?;
        let d = mean.len();
        if cov.len() != d * d {
            return Err(Error::shape(format!(
                "a {d}-variate covariance needs {} entries, got {}",
                d * d,
                cov.len()
            )));
        }
        let mut chol = vec![0.0; d * d];
        cholesky(&cov, d, &mut chol).map_err(Error::NotPositiveDefinite)?;
        let half_log_det = (0..d).map(|i| chol[i * d + i].ln()).sum();
        let bounds = (0..d)
            .map(|i| {
                let s = cov[i * d + i].sqrt();
                (mean[i] - BOX_SIGMAS * s, mean[i] + BOX_SIGMAS * s)
            })
            .collect();
        let cov = Cov::Full { cov, chol };
        Ok(Gaussian::assemble(mean, cov, half_log_det, bounds))
    }

    fn assemble(mean: Vec<f64>, cov: Cov, half_log_det: f64, bounds: Vec<(f64, f64)>) -> Self {
        let log_norm = -half_log_det - mean.len() as f64 * half_ln_2pi();
        Gaussian {
            mean,
            cov,
            half_log_det,
            log_norm,
            bounds,
        }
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

    /// Number of variables `d`.
    pub fn ndim(&self) -> usize {
        self.mean.len()
    }
    /// The mean `mu`.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }
    /// The common variance `s` of an isotropic Gaussian (`Sigma = s I`), `None` for a full
    /// covariance.
    pub fn variance(&self) -> Option<f64> {
        match self.cov {
            Cov::Iso { variance, .. } => Some(variance),
            Cov::Full { .. } => None,
        }
    }
    /// The covariance `Sigma`, row-major `d x d` (built for an isotropic Gaussian).
    pub fn covariance(&self) -> Cow<'_, [f64]> {
        match &self.cov {
            Cov::Iso { variance, .. } => Cow::Owned(diagonal(self.ndim(), *variance)),
            Cov::Full { cov, .. } => Cow::Borrowed(cov),
        }
    }
    /// The lower Cholesky factor `L` of the covariance (`Sigma = L L^T`), row-major `d x d`
    /// (built for an isotropic Gaussian).
    pub fn cholesky_factor(&self) -> Cow<'_, [f64]> {
        match &self.cov {
            Cov::Iso { sigma, .. } => Cow::Owned(diagonal(self.ndim(), *sigma)),
            Cov::Full { chol, .. } => Cow::Borrowed(chol),
        }
    }
    /// `ln det(Sigma) / 2`.
    pub fn half_log_det(&self) -> f64 {
        self.half_log_det
    }
    /// Exact integral over `R^d`: 1.
    pub fn integral(&self) -> f64 {
        1.0
    }
    /// The standard box: one `(lo, hi)` per variable.
    pub(crate) fn box_bounds(&self) -> &[(f64, f64)] {
        &self.bounds
    }

    /// The squared Mahalanobis distance `|z|^2`, `z = L^{-1} (x - mu)` by forward
    /// substitution into `scratch`; `|x - mu|^2 / s` for an isotropic Gaussian (`scratch`
    /// unused).
    ///
    /// # Panics
    /// If `x` or `scratch` is shorter than `d`.
    #[inline]
    pub fn mahalanobis_sq_with(&self, x: &[f64], scratch: &mut [f64]) -> f64 {
        let d = self.mean.len();
        let mu = &self.mean;
        let mut q = 0.0;
        match &self.cov {
            Cov::Iso { variance, .. } => {
                for (xi, mi) in x[..d].iter().zip(mu) {
                    q += (xi - mi) * (xi - mi);
                }
                q /= variance;
            }
            Cov::Full { chol: l, .. } => {
                let z = &mut scratch[..d];
                for i in 0..d {
                    let mut s = x[i] - mu[i];
                    for j in 0..i {
                        s -= l[i * d + j] * z[j];
                    }
                    z[i] = s / l[i * d + i];
                    q += z[i] * z[i];
                }
            }
        }
        q
    }

    /// `ln p(x) = -|z|^2 / 2 - ln det(Sigma) / 2 - (d/2) ln(2 pi)`, using `scratch` (length
    /// `>= d`) and not allocating.
    ///
    /// # Panics
    /// If `x.len() != d` or `scratch.len() < d`.
    pub fn log_density_with(&self, x: &[f64], scratch: &mut [f64]) -> f64 {
        let d = self.mean.len();
        assert_eq!(
            x.len(),
            d,
            "point of length {} for a {d}-D Gaussian",
            x.len()
        );
        self.log_norm - 0.5 * self.mahalanobis_sq_with(x, scratch)
    }

    /// `ln p(x)` (allocates scratch; see [`Gaussian::log_density_with`]).
    ///
    /// # Panics
    /// If `x.len() != d`.
    pub fn log_density(&self, x: &[f64]) -> f64 {
        self.log_density_with(x, &mut vec![0.0; self.ndim()])
    }

    /// `p(x)` (allocates scratch; use [`crate::func::BatchFn::eval_points`] for batches).
    ///
    /// # Panics
    /// If `x.len() != d`.
    pub fn density(&self, x: &[f64]) -> f64 {
        self.log_density(x).exp()
    }

    /// `p(x)`, using `scratch` (length `>= d`) and not allocating.
    ///
    /// # Panics
    /// If `x.len() != d` or `scratch.len() < d`.
    pub fn density_with(&self, x: &[f64], scratch: &mut [f64]) -> f64 {
        self.log_density_with(x, scratch).exp()
    }

    /// Maps standard-normal coordinates `z` to the point `mu + L z`, in place. For an
    /// isotropic Gaussian `mu + sqrt(s) z`: the same bits as the full form `s I` gives (the
    /// zeros of `L` add nothing), so the two forms draw the same samples from the same seed.
    ///
    /// # Panics
    /// If `z.len() != d`.
    pub fn map_standard(&self, z: &mut [f64]) {
        let d = self.mean.len();
        assert_eq!(z.len(), d, "{} coordinates for a {d}-D Gaussian", z.len());
        match &self.cov {
            Cov::Iso { sigma, .. } => {
                for (zi, mi) in z.iter_mut().zip(&self.mean) {
                    *zi = mi + sigma * *zi;
                }
            }
            Cov::Full { chol: l, .. } => {
                // Row i reads z_0..z_i only: from the last row up, nothing is read after it
                // is overwritten.
                for i in (0..d).rev() {
                    z[i] = self.mean[i] + (0..=i).map(|j| l[i * d + j] * z[j]).sum::<f64>();
                }
            }
        }
    }

    /// One sample drawn with `rng` into `out` (length `d`): `d` draws of
    /// [`standard_normal`], then [`Gaussian::map_standard`].
    ///
    /// # Panics
    /// If `out.len() != d`.
    pub fn sample_into<R: Rng + ?Sized>(&self, rng: &mut R, out: &mut [f64]) {
        for v in out.iter_mut() {
            *v = standard_normal(rng);
        }
        self.map_standard(out);
    }
}

fn check_mean(mean: &[f64]) -> Result<()> {
    if mean.is_empty() {
        return Err(Error::param("mean", "needs at least one variable"));
    }
    if let Some(i) = mean.iter().position(|m| !m.is_finite()) {
        return Err(Error::param("mean", format!("entry {i} is {}", mean[i])));
    }
    Ok(())
}

/// `s I`, row-major `d x d`.
pub(crate) fn diagonal(d: usize, s: f64) -> Vec<f64> {
    let mut m = vec![0.0; d * d];
    for i in 0..d {
        m[i * d + i] = s;
    }
    m
}

/// Lower Cholesky factor (row-major, into `l`) of a row-major symmetric `d x d` matrix `a`.
///
/// Symmetry is checked to `16 EPS max|a_ij|` (a matrix assembled as `sum r x x^T` is symmetric
/// to rounding); a pivot must be positive and above `d EPS max_i a_ii` (below that the
/// factorization is rounding noise and the density would be meaningless).
///
/// # Errors
/// A message saying which entry or pivot fails.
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
