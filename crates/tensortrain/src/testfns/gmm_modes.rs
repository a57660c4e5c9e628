//! [`GmmModes`]: the Gaussian mixture of thesis appendix B.1 as a cost, with a known global
//! optimum and competing modes.

use super::{analytic, check_dim, TransformKind};
use crate::error::{Error, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Largest number of components (the heaviest one and five competitors).
const COMPONENTS: usize = 6;
/// Weights of the components, heaviest first.
const WEIGHTS: [f64; COMPONENTS] = [1.0, 0.9, 0.8, 0.7, 0.6, 0.5];
/// Smallest distance between two centers: the other components contribute less than
/// `exp(-beta 1.5^2)` at a center (about `1e-25` with the default `beta`), so the minimum
/// and the modes are where the centers are.
const MIN_SEPARATION: f64 = 1.5;
/// Seed of the centers' positions (fixed: the function is a registry fixture).
const SEED: u64 = 7;
/// Candidate centers drawn before giving up (low `d` has room for fewer than six).
const MAX_TRIES: usize = 100_000;

/// The B.1-style Gaussian mixture with a known global optimum and competing modes, as a
/// cost:
///
/// `C(x) = -ln sum_j alpha_j exp(-beta |x - a_j|^2)` on `[-2, 2]^d`
///
/// with up to 6 components: the heaviest (`alpha = 1`) at `(0.5, ..., 0.5)` and five lighter
/// ones (`alpha = 0.9, 0.8, .., 0.5`) at seeded positions in `[-1.5, 1.5]^d`, at least 1.5
/// apart from every other center (low dimensions have room for fewer: 4 in 2-D, 2 in 1-D). With the transform
/// `exp(-C)` ([`TransformKind::ExpNeg`], its [`TestFunction::preferred_transform`]) the
/// density is exactly the mixture. The global minimum `C = 0` (to `f64` precision) is at the
/// heaviest center, because the other components contribute below `exp(-beta 1.5^2)` there;
/// the competing modes have `C ~ -ln(alpha_j)` (0.105 .. 0.69). Unlike the mixture itself,
/// the cost has useful gradients far from the centers, which the pivot seeding of the TTGO
/// build needs in high dimension.
///
/// Registered as `gmm-modes` with `beta = 25` ([`super::by_name`]).
///
/// ```
/// use tensortrain::testfns::{by_name, TestFunction};
/// let f = by_name("gmm-modes", 4)?;
/// let (x, min) = f.optimum().unwrap();
/// assert_eq!(x, vec![0.5; 4]);
/// assert!(min.abs() < 1e-15);
/// assert_eq!(f.bounds(), vec![(-2.0, 2.0); 4]);
/// # Ok::<(), tensortrain::Error>(())
/// ```
///
/// [`TestFunction::preferred_transform`]: super::TestFunction::preferred_transform
#[derive(Clone, Debug)]
pub struct GmmModes {
    d: usize,
    beta: f64,
    log_alpha: Vec<f64>,
    centers: Vec<Vec<f64>>,
}

impl GmmModes {
    /// Registry name.
    pub const NAME: &'static str = "gmm-modes";
    /// The `beta` of the registered function.
    pub const DEFAULT_BETA: f64 = 25.0;

    /// The mixture in `d` variables with the precision `beta` of every component.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for `d` outside `1..=MAX_DIM` or `beta` not positive and
    /// finite.
    pub fn new(d: usize, beta: f64) -> Result<Self> {
        check_dim(Self::NAME, d, 1)?;
        if !(beta.is_finite() && beta > 0.0) {
            return Err(Error::param(
                "beta",
                format!("must be positive and finite, got {beta}"),
            ));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(SEED);
        let mut centers = vec![vec![0.5; d]];
        let mut tries = 0;
        while centers.len() < COMPONENTS && tries < MAX_TRIES {
            tries += 1;
            let c: Vec<f64> = (0..d).map(|_| rng.random_range(-1.5..1.5)).collect();
            let far = centers
                .iter()
                .all(|o| sq_dist(o, &c) >= MIN_SEPARATION * MIN_SEPARATION);
            if far {
                centers.push(c);
            }
        }
        let log_alpha = WEIGHTS[..centers.len()].iter().map(|a| a.ln()).collect();
        Ok(GmmModes {
            d,
            beta,
            log_alpha,
            centers,
        })
    }

    /// The centers `a_j`, heaviest first (the first is the global minimizer).
    pub fn centers(&self) -> &[Vec<f64>] {
        &self.centers
    }

    /// The weights `alpha_j`, in the order of [`GmmModes::centers`].
    pub fn weights(&self) -> Vec<f64> {
        self.log_alpha.iter().map(|la| la.exp()).collect()
    }

    /// Value at one point (a log-sum-exp, stable far from every center).
    pub fn value(&self, x: &[f64]) -> f64 {
        let mut terms = [0.0; COMPONENTS];
        let n = self.centers.len();
        for ((t, c), la) in terms.iter_mut().zip(&self.centers).zip(&self.log_alpha) {
            *t = la - self.beta * sq_dist(c, x);
        }
        let m = terms[..n].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        -(m + terms[..n].iter().map(|t| (t - m).exp()).sum::<f64>().ln())
    }

    fn std_bounds(&self) -> Vec<(f64, f64)> {
        vec![(-2.0, 2.0); self.d]
    }

    /// The heaviest center and the value there (0 up to the other components' `1e-25`).
    fn known_optimum(&self) -> Option<(Vec<f64>, f64)> {
        let x = self.centers[0].clone();
        // `+ 0.0` turns the -0 of -(0 + ln 1) into 0.
        let v = self.value(&x) + 0.0;
        Some((x, v))
    }
}
analytic!(GmmModes, TransformKind::ExpNeg, {
    fn preferred_beta(&self) -> Option<f64> {
        Some(1.0)
    }
});

fn sq_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(u, v)| (u - v) * (u - v)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::func::BatchFn;
    use crate::testfns::by_name;

    /// The gradient of the log-sum-exp: `2 beta sum_j w_j (x - a_j)` with the softmax
    /// weights `w_j` of the terms.
    fn gradient(f: &GmmModes, x: &[f64]) -> Vec<f64> {
        let terms: Vec<f64> = f
            .centers
            .iter()
            .zip(&f.log_alpha)
            .map(|(c, la)| la - f.beta * sq_dist(c, x))
            .collect();
        let m = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let z: f64 = terms.iter().map(|t| (t - m).exp()).sum();
        let mut g = vec![0.0; x.len()];
        for (c, t) in f.centers.iter().zip(&terms) {
            let w = (t - m).exp() / z;
            for (gi, (xi, ci)) in g.iter_mut().zip(x.iter().zip(c)) {
                *gi += 2.0 * f.beta * w * (xi - ci);
            }
        }
        g
    }

    #[test]
    fn registered_with_its_known_optimum_and_competing_modes() {
        for d in [1, 2, 5, 10] {
            let f = by_name("gmm-modes", d).unwrap();
            assert_eq!(f.name(), "gmm-modes");
            assert_eq!(f.bounds(), vec![(-2.0, 2.0); d]);
            assert!(!f.is_density());
            assert_eq!(f.preferred_transform(), TransformKind::ExpNeg);
            let (x, min) = f.optimum().unwrap();
            assert_eq!(x, vec![0.5; d]);
            // The other components add at most 5 exp(-25 * 1.5^2) ~ 1e-24 to the sum.
            assert!(min.abs() <= 6.0 * (-25.0f64 * 2.25).exp(), "d={d}: {min}");
            let g = GmmModes::new(d, GmmModes::DEFAULT_BETA).unwrap();
            // Room for all six components from d = 5 on.
            let want = match d {
                1 => 2,
                2 => 4,
                _ => 6,
            };
            assert_eq!(g.centers().len(), want, "d={d}");
            // Each competing mode sits at its center with C = -ln(alpha_j).
            for (c, w) in g.centers().iter().zip(g.weights()).skip(1) {
                let v = g.value(c);
                assert!((v + w.ln()).abs() < 1e-12, "d={d}: C(a_j) = {v}, alpha {w}");
                assert!(v > min + 0.1);
            }
            for (a, b) in g.centers().iter().zip(g.centers().iter().skip(1)) {
                assert!(sq_dist(a, b) >= MIN_SEPARATION * MIN_SEPARATION);
            }
        }
    }

    #[test]
    fn gradient_vanishes_at_the_optimum_and_is_useful_far_away() {
        let d = 6;
        let f = GmmModes::new(d, GmmModes::DEFAULT_BETA).unwrap();
        let g0 = gradient(&f, &vec![0.5; d]);
        assert!(g0.iter().all(|g| g.abs() < 1e-20), "{g0:?}");
        // Far from every center the cost is about beta * (distance to the nearest)^2, and
        // the gradient points away from it with norm about 2 beta * distance.
        let x = vec![-2.0; d];
        let g = gradient(&f, &x);
        let norm = g.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!(norm > 2.0 * f.beta, "{norm}");
        // Central differences agree with the analytic gradient, on points of the box.
        let h = f64::EPSILON.cbrt();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..20 {
            let x: Vec<f64> = (0..d).map(|_| rng.random_range(-2.0..2.0)).collect();
            let g = gradient(&f, &x);
            let scale = 1.0 + g.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for i in 0..d {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[i] += h;
                xm[i] -= h;
                let fd = (f.value(&xp) - f.value(&xm)) / (2.0 * h);
                // Truncation h^2 |C'''| / 6 with |C'''| ~ (2 beta)^2 |x - a|, plus rounding.
                let tol = 1e-5 * scale * f.beta;
                assert!((fd - g[i]).abs() <= tol, "{x:?} axis {i}: {fd} vs {}", g[i]);
            }
        }
    }

    #[test]
    fn batches_equal_points_and_bad_parameters_are_errors() {
        let f = GmmModes::new(3, 25.0).unwrap();
        let x = [0.5, 0.5, 0.5, -1.0, 0.0, 1.0];
        let mut out = [0.0; 2];
        f.eval_points(&x, &mut out).unwrap();
        assert_eq!(out, [f.value(&x[..3]), f.value(&x[3..])]);
        assert!(GmmModes::new(0, 25.0).is_err());
        assert!(GmmModes::new(2, 0.0).is_err());
        assert!(GmmModes::new(2, f64::NAN).is_err());
    }
}
