//! The mixture [`Gmm`]: weights and components, log-sum-exp evaluation, sampling and the
//! thesis's random mixtures.

use super::gaussian::diagonal;
use super::{check_box, check_random, half_ln_2pi, in_component, Gaussian, LogSumExp};
use crate::error::{Error, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A Gaussian mixture `sum_k w_k N(mu_k, Sigma_k)` (see the [module docs](super)).
#[derive(Clone, Debug, PartialEq)]
pub struct Gmm {
    weights: Vec<f64>,
    components: Vec<Gaussian>,
    /// `ln w_k - ln det(Sigma_k) / 2 - (d/2) ln(2 pi)` per component.
    log_consts: Vec<f64>,
    /// `w_0 + .. + w_k`, in that order.
    cumulative: Vec<f64>,
    /// What a uniform draw in `[0, 1)` is multiplied by to pick a component: the total weight,
    /// or 1 where the total is 1 to rounding (then the draw is used as it is).
    draw_scale: f64,
    bounds: Vec<(f64, f64)>,
}

impl Gmm {
    /// Registry name ([`crate::testfns::by_name`]).
    pub const NAME: &'static str = "gmm";

    /// A mixture of `components` with nonnegative `weights` (integral: their sum). The
    /// standard box is the union of the components' boxes.
    ///
    /// # Errors
    /// [`Error::Shape`] if there are no components, the lengths differ or the components'
    /// dimensions differ; [`Error::InvalidParam`] for a negative or non-finite weight or
    /// weights that are all zero.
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
        if let Some(k) = components.iter().position(|c| c.ndim() != d) {
            return Err(Error::shape(format!(
                "component {k} has {} variables but component 0 has {d}",
                components[k].ndim()
            )));
        }
        if let Some(k) = weights.iter().position(|w| !(w.is_finite() && *w >= 0.0)) {
            return Err(Error::param(
                "weights",
                format!(
                    "weight {k} is {}; weights must be finite and >= 0",
                    weights[k]
                ),
            ));
        }
        let mut cumulative = Vec::with_capacity(weights.len());
        let mut acc = 0.0;
        for w in &weights {
            acc += w;
            cumulative.push(acc);
        }
        if acc <= 0.0 {
            return Err(Error::param(
                "weights",
                "at least one weight must be positive",
            ));
        }
        let draw_scale = if (acc - 1.0).abs() <= weights.len() as f64 * f64::EPSILON {
            1.0
        } else {
            acc
        };
        let log_consts = weights
            .iter()
            .zip(&components)
            .map(|(w, c)| w.ln() - c.half_log_det() - d as f64 * half_ln_2pi())
            .collect();
        let bounds = (0..d)
            .map(|i| {
                components
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| {
                        (lo.min(c.box_bounds()[i].0), hi.max(c.box_bounds()[i].1))
                    })
            })
            .collect();
        Ok(Gmm {
            weights,
            components,
            log_consts,
            cumulative,
            draw_scale,
            bounds,
        })
    }

    /// Components `N(means[k], covariances[k])` (row-major `d x d` each).
    ///
    /// # Errors
    /// As [`Gmm::new`] and [`Gaussian::new`], the message naming the component
    /// ([`Error::NotPositiveDefinite`] for a covariance that is not symmetric positive
    /// definite).
    pub fn full(
        weights: Vec<f64>,
        means: Vec<Vec<f64>>,
        covariances: Vec<Vec<f64>>,
    ) -> Result<Self> {
        if means.len() != covariances.len() {
            return Err(Error::shape(format!(
                "{} means but {} covariances",
                means.len(),
                covariances.len()
            )));
        }
        let comps = means
            .into_iter()
            .zip(covariances)
            .enumerate()
            .map(|(k, (m, c))| Gaussian::new(m, c).map_err(|e| in_component(k, e)))
            .collect::<Result<Vec<_>>>()?;
        Self::new(weights, comps)
    }

    /// Isotropic components `N(means[k], variance I)` with a common variance.
    ///
    /// # Errors
    /// As [`Gmm::new`] and [`Gaussian::isotropic`].
    pub fn isotropic(weights: Vec<f64>, means: Vec<Vec<f64>>, variance: f64) -> Result<Self> {
        let comps = means
            .into_iter()
            .enumerate()
            .map(|(k, m)| Gaussian::isotropic(m, variance).map_err(|e| in_component(k, e)))
            .collect::<Result<Vec<_>>>()?;
        Self::new(weights, comps)
    }

    /// The mixture of Gaussians of thesis appendix B.1, `sum_j alpha_j exp(-beta_j |x -
    /// a_j|^2)`: components of variance `1 / (2 beta_j)` with weights
    /// `alpha_j (pi / beta_j)^(d/2)`.
    ///
    /// # Errors
    /// As [`Gmm::new`]; [`Error::InvalidParam`] for a `beta_j` that is not positive and
    /// finite.
    pub fn b1_mixture(alphas: &[f64], betas: &[f64], centers: Vec<Vec<f64>>) -> Result<Self> {
        if alphas.len() != centers.len() || betas.len() != centers.len() {
            return Err(Error::shape(format!(
                "one alpha and one beta per center are needed: {} alphas, {} betas, {} centers",
                alphas.len(),
                betas.len(),
                centers.len()
            )));
        }
        let mut comps = Vec::with_capacity(centers.len());
        let mut weights = Vec::with_capacity(centers.len());
        for (k, ((&a, &b), c)) in alphas.iter().zip(betas).zip(centers).enumerate() {
            if !(b > 0.0 && b.is_finite()) {
                return Err(Error::param(
                    "beta",
                    format!("beta {k} must be positive and finite, got {b}"),
                ));
            }
            let d = c.len() as f64;
            weights.push(a * (std::f64::consts::PI / b).powf(0.5 * d));
            comps.push(Gaussian::isotropic(c, 0.5 / b).map_err(|e| in_component(k, e))?);
        }
        Self::new(weights, comps)
    }

    /// A seeded random reference density as in thesis Table 3.1 (ergodic control, section
    /// 3.5; there variance 0.005, and ours with means in `[0.2, 0.8]^d`): `components`
    /// isotropic Gaussians of the given variance, means uniform in `[bounds.0, bounds.1]^d`
    /// (drawn first, component by component), weights uniform in `[0.5, 1.5]` (drawn next)
    /// divided by their sum.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for `d = 0`, no components, a bad variance or bounds;
    /// [`Error::TooLarge`] (`components`) if the mixture would not fit
    /// [`crate::memory::limit`].
    pub fn random_reference(
        d: usize,
        components: usize,
        variance: f64,
        bounds: (f64, f64),
        seed: u64,
    ) -> Result<Self> {
        check_random(d, components)?;
        check_box(bounds.0, bounds.1)?;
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
        Self::isotropic(w, means, variance)
    }

    /// A seeded random mixture of thesis 3.6.1 (Table 3.2, Figure 3.6; there 6 components of
    /// variance 0.01): `components` equally weighted Gaussians of covariance `variance I`
    /// with means uniform in the unit box `[0, 1]^d`, drawn component by component. The
    /// components are stored in the full form (`d` is small in these experiments), which is
    /// the arithmetic the exploration tables and figures of the docs were computed with.
    ///
    /// # Errors
    /// As [`Gmm::random_reference`].
    pub fn random_exploration(
        d: usize,
        components: usize,
        variance: f64,
        seed: u64,
    ) -> Result<Self> {
        check_random(d, components)?;
        if !(variance > 0.0 && variance.is_finite()) {
            return Err(Error::param(
                "variance",
                format!("must be positive and finite, got {variance}"),
            ));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let means: Vec<Vec<f64>> = (0..components)
            .map(|_| (0..d).map(|_| rng.random::<f64>()).collect())
            .collect();
        let covs = vec![diagonal(d, variance); components];
        Ok(Self::full(vec![1.0 / components as f64; components], means, covs)?.normalized())
    }

    /// The same mixture with the weights divided by their sum (a probability density).
    #[must_use]
    pub fn normalized(self) -> Self {
        let total: f64 = self.weights.iter().sum();
        let weights = self.weights.iter().map(|w| w / total).collect();
        let bounds = self.bounds;
        Self::new(weights, self.components)
            .map(|g| Gmm { bounds, ..g })
            .expect("dividing valid weights by their positive sum keeps them valid")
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

    /// Number of variables `d`.
    pub fn ndim(&self) -> usize {
        self.bounds.len()
    }
    /// The weights `w_k`.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }
    /// The components `N(mu_k, Sigma_k)`.
    pub fn components(&self) -> &[Gaussian] {
        &self.components
    }
    /// Exact integral over `R^d`: the sum of the weights.
    pub fn integral(&self) -> f64 {
        self.cumulative[self.cumulative.len() - 1]
    }

    /// `ln(w_k N(x; mu_k, Sigma_k))`, using `scratch` (length `>= d`) and not allocating.
    ///
    /// # Panics
    /// If `x.len() != d`, `scratch.len() < d` or `k` is out of range.
    pub fn component_log_density_with(&self, k: usize, x: &[f64], scratch: &mut [f64]) -> f64 {
        self.check_len(x);
        self.term(k, x, scratch)
    }

    #[inline]
    fn term(&self, k: usize, x: &[f64], scratch: &mut [f64]) -> f64 {
        self.log_consts[k] - 0.5 * self.components[k].mahalanobis_sq_with(x, scratch)
    }

    /// `ln p(x)`, using `scratch` (length `>= d`) and not allocating.
    ///
    /// # Panics
    /// If `x.len() != d` or `scratch.len() < d`.
    pub fn log_density_with(&self, x: &[f64], scratch: &mut [f64]) -> f64 {
        self.check_len(x);
        let mut lse = LogSumExp::new();
        for k in 0..self.components.len() {
            lse.add(self.term(k, x, scratch));
        }
        lse.value()
    }

    /// The posterior probabilities of the components at `x`,
    /// `r_k = w_k N(x; mu_k, Sigma_k) / p(x)`, written into `resp` (length `K`); returns
    /// `ln p(x)`. Computed in log space (the E-step of EM), using `scratch` (length `>= d`).
    ///
    /// # Panics
    /// If `x.len() != d`, `resp.len() != K` or `scratch.len() < d`.
    pub fn responsibilities_with(&self, x: &[f64], resp: &mut [f64], scratch: &mut [f64]) -> f64 {
        self.check_len(x);
        assert_eq!(
            resp.len(),
            self.components.len(),
            "one responsibility per component"
        );
        let mut lse = LogSumExp::new();
        for (k, r) in resp.iter_mut().enumerate() {
            *r = self.term(k, x, scratch);
            lse.add(*r);
        }
        let total = lse.value();
        resp.iter_mut().for_each(|v| *v = (*v - total).exp());
        total
    }

    /// `ln p(x)` (allocates scratch; see [`Gmm::log_density_with`]).
    ///
    /// # Panics
    /// If `x.len() != d` (see [`Gmm::try_log_density`]).
    pub fn log_density(&self, x: &[f64]) -> f64 {
        self.log_density_with(x, &mut vec![0.0; self.ndim()])
    }

    /// `ln p(x)`, checked.
    ///
    /// # Errors
    /// [`Error::Shape`] if `x.len() != d`.
    pub fn try_log_density(&self, x: &[f64]) -> Result<f64> {
        if x.len() != self.ndim() {
            return Err(Error::shape(format!(
                "point of length {} for a {}-D mixture",
                x.len(),
                self.ndim()
            )));
        }
        Ok(self.log_density(x))
    }

    /// `p(x)` (allocates scratch; use [`crate::func::BatchFn::eval_points`] for batches).
    ///
    /// # Panics
    /// If `x.len() != d`.
    pub fn density(&self, x: &[f64]) -> f64 {
        self.density_with(x, &mut vec![0.0; self.ndim()])
    }

    /// `p(x) = sum_k exp(ln w_k + ln N(x; mu_k, Sigma_k))`, using `scratch` (length `>= d`)
    /// and not allocating: one exponential per component, the cost of the evaluations inside
    /// a cross. Where every term underflows the value is 0, which is the density to double
    /// precision; [`Gmm::log_density_with`] keeps the logarithm finite there.
    ///
    /// # Panics
    /// If `x.len() != d` or `scratch.len() < d`.
    pub fn density_with(&self, x: &[f64], scratch: &mut [f64]) -> f64 {
        self.check_len(x);
        (0..self.components.len())
            .map(|k| self.term(k, x, scratch).exp())
            .sum()
    }

    /// One sample drawn with `rng` into `out` (length `d`): a uniform draw `u` picks the
    /// first component whose cumulative weight exceeds `u` times the total weight, then
    /// [`Gaussian::sample_into`] draws from it (`1 + d` draws in all).
    ///
    /// # Panics
    /// If `out.len() != d`.
    pub fn sample_into<R: Rng + ?Sized>(&self, rng: &mut R, out: &mut [f64]) {
        self.check_len(out);
        let u = rng.random::<f64>() * self.draw_scale;
        let k = self
            .cumulative
            .iter()
            .position(|&c| u < c)
            .unwrap_or(self.components.len() - 1);
        self.components[k].sample_into(rng, out);
    }

    /// `n` samples, row-major `n x d`, deterministic in `seed`.
    ///
    /// # Panics
    /// If `n * d` overflows `usize`.
    pub fn sample(&self, n: usize, seed: u64) -> Vec<f64> {
        let d = self.ndim();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut out = vec![0.0; n.checked_mul(d).expect("n * d overflows usize")];
        for row in out.chunks_exact_mut(d) {
            self.sample_into(&mut rng, row);
        }
        out
    }

    /// The standard box, one `(lo, hi)` per variable.
    pub(super) fn box_bounds(&self) -> &[(f64, f64)] {
        &self.bounds
    }

    fn check_len(&self, x: &[f64]) {
        let d = self.ndim();
        assert_eq!(
            x.len(),
            d,
            "point of length {} for a {d}-D mixture",
            x.len()
        );
    }
}
