use super::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

const EPS: f64 = f64::EPSILON;

/// `diag(s)` plus `c` in the two leading off-diagonal entries, row-major `d x d`.
fn cov_with(d: usize, s: f64, c: f64) -> Vec<f64> {
    let mut m = vec![0.0; d * d];
    for i in 0..d {
        m[i * d + i] = s;
    }
    if d > 1 {
        m[1] = c;
        m[d] = c;
    }
    m
}

/// Two components with correlated covariances (eigenvalues 0.02..0.12), well inside
/// `[-2, 3]^d`: the nearest face is 8 standard deviations from a mean along its axis.
fn example(d: usize) -> Gmm {
    Gmm::full(
        vec![0.3, 0.7],
        vec![vec![0.2; d], vec![0.6; d]],
        vec![cov_with(d, 0.04, 0.02), cov_with(d, 0.09, -0.03)],
    )
    .unwrap()
}

/// Upper bound on the standard normal tail `Q(t) = P(Z > t)`, `t > 0` (Mills ratio).
fn normal_tail(t: f64) -> f64 {
    (-0.5 * t * t).exp() / (t * (2.0 * PI).sqrt())
}

/// Trapezoid rule over `[lo, hi]^d` with `n` nodes per axis, and the error the rule is
/// allowed: by Poisson summation the rule misses a Gaussian of smallest covariance
/// eigenvalue `l` by at most about `2 d exp(-2 pi^2 l / h^2)` (the nearest aliases); the box
/// misses the mass outside it, at most `Q(t)` per component, axis and face, `t` the distance
/// in standard deviations; the sum of `N = n^d` values adds `N EPS` of rounding.
fn trapezoid(g: &Gmm, lo: f64, hi: f64, n: usize, min_eig: f64) -> (f64, f64) {
    let d = g.ndim();
    let h = (hi - lo) / (n - 1) as f64;
    let total = n.pow(d as u32);
    let mut x = vec![0.0; d];
    let mut s = 0.0;
    for flat in 0..total {
        let mut r = flat;
        let mut w = 1.0;
        for xj in x.iter_mut() {
            let i = r % n;
            r /= n;
            *xj = lo + i as f64 * h;
            if i == 0 || i == n - 1 {
                w *= 0.5;
            }
        }
        s += w * g.density(&x);
    }
    let aliasing = 2.0 * d as f64 * (-2.0 * PI * PI * min_eig / (h * h)).exp();
    let mut tails = 0.0;
    for (w, c) in g.weights().iter().zip(g.components()) {
        let cov = c.covariance();
        for (i, m) in c.mean().iter().enumerate() {
            let sd = cov[i * d + i].sqrt();
            tails += w * (normal_tail((m - lo) / sd) + normal_tail((hi - m) / sd));
        }
    }
    (s * h.powi(d as i32), aliasing + tails + total as f64 * EPS)
}

#[test]
fn a_normalized_mixture_integrates_to_one_on_a_grid() {
    for (d, n) in [(1, 201), (2, 121), (3, 61)] {
        let g = example(d);
        assert_eq!(g.integral(), 1.0);
        let (q, tol) = trapezoid(&g, -2.0, 3.0, n, 0.02);
        assert!(
            tol < 1e-9,
            "d = {d}: the grid should resolve the mixture, tol {tol:e}"
        );
        assert!((q - 1.0).abs() <= tol, "d = {d}: {q} (tolerance {tol:e})");
    }
}

#[test]
fn log_density_is_exact_far_in_the_tails() {
    // One standard normal in 1-D: p(0) = 1/sqrt(2 pi); at 100 the density underflows.
    let g = Gmm::isotropic(vec![1.0], vec![vec![0.0]], 1.0).unwrap();
    let p0 = 1.0 / (2.0 * PI).sqrt();
    assert!((g.density(&[0.0]) - p0).abs() <= 4.0 * EPS * p0);
    assert_eq!(g.density(&[100.0]), 0.0);
    let l = g.log_density(&[100.0]);
    assert!((l - (p0.ln() - 5000.0)).abs() <= 4.0 * EPS * 5000.0, "{l}");
    // 2-D, correlated: each term from the explicit 2 x 2 inverse, combined by hand.
    let g = example(2);
    let x = [1e3, -1e3];
    let terms: Vec<f64> = g
        .weights()
        .iter()
        .zip(g.components())
        .map(|(w, c)| {
            let (s, m) = (c.covariance(), c.mean());
            let det = s[0] * s[3] - s[1] * s[2];
            let (u, v) = (x[0] - m[0], x[1] - m[1]);
            let q = (s[3] * u * u - 2.0 * s[1] * u * v + s[0] * v * v) / det;
            w.ln() - 0.5 * det.ln() - (2.0 * PI).ln() - 0.5 * q
        })
        .collect();
    let (hi, lo) = (terms[0].max(terms[1]), terms[0].min(terms[1]));
    let want = hi + (lo - hi).exp().ln_1p();
    let got = g.log_density(&x);
    assert!(got.is_finite() && want < -1e6, "{got}");
    // Both sides are sums of a few terms of size |want|, each rounded.
    assert!(
        (got - want).abs() <= 16.0 * EPS * want.abs(),
        "{got} vs {want}"
    );
    assert_eq!(g.density(&x), 0.0);
}

#[test]
fn isotropic_and_full_forms_agree_and_draw_the_same_samples() {
    let m = vec![0.1, -0.4, 0.7];
    let iso = Gaussian::isotropic(m.clone(), 0.3).unwrap();
    let full = Gaussian::new(m, cov_with(3, 0.3, 0.0)).unwrap();
    assert_eq!(iso.covariance(), full.covariance());
    assert_eq!(iso.cholesky_factor(), full.cholesky_factor());
    assert!((iso.half_log_det() - full.half_log_det()).abs() <= 4.0 * EPS);
    let mut z = [0.0; 3];
    for x in example(3).sample(200, 9).chunks_exact(3) {
        // Both are sums of d terms of size at most |ln p|, rounded differently.
        let (a, b) = (
            iso.log_density_with(x, &mut z),
            full.log_density_with(x, &mut z),
        );
        assert!(
            (a - b).abs() <= 8.0 * 3.0 * EPS * (1.0 + a.abs()),
            "{x:?}: {a} vs {b}"
        );
    }
    // mu + sqrt(s) z and mu + L z with L = sqrt(s) I are the same bits.
    let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
    let mut ra = ChaCha8Rng::seed_from_u64(4);
    let mut rb = ChaCha8Rng::seed_from_u64(4);
    for _ in 0..200 {
        iso.sample_into(&mut ra, &mut a);
        full.sample_into(&mut rb, &mut b);
        assert_eq!(a, b);
    }
}

#[test]
fn batches_agree_with_points() {
    let g = example(2);
    let pts = g.sample(3000, 3);
    let mut out = vec![0.0; 3000];
    g.eval_points(&pts, &mut out).unwrap();
    for (o, x) in out.iter().zip(pts.chunks_exact(2)) {
        assert_eq!(*o, g.density(x));
    }
    assert!(g.eval_points(&pts[..3], &mut out[..1]).is_err());
    let c = &g.components()[1];
    let mut out = vec![0.0; 3000];
    c.eval_points(&pts, &mut out).unwrap();
    assert_eq!(out[7], c.density(&pts[14..16]));
}

/// The density sums one exponential per component; the log-density takes the log-sum-exp
/// route. Both agree with the textbook sum `sum_k w_k N(x; mu_k, Sigma_k)` to a few ulps
/// (each term carries a relative error of a few eps from its exponential).
#[test]
fn density_and_log_density_agree_with_the_sum_of_weighted_components() {
    let g = example(3);
    let total: f64 = g.weights().iter().sum();
    let pts = g.sample(500, 11);
    let mut z = vec![0.0; 3];
    for x in pts.chunks_exact(3) {
        let brute: f64 = g
            .weights()
            .iter()
            .zip(g.components())
            .map(|(w, c)| w / total * c.density(x))
            .sum();
        let p = g.density_with(x, &mut z);
        assert!((p - brute).abs() <= 16.0 * EPS * brute, "{p} vs {brute}");
        let lp = g.log_density(x);
        assert!((lp.exp() - p).abs() <= 16.0 * EPS * p * (1.0 + lp.abs()));
    }
}

#[test]
fn samples_have_the_mixture_mean_and_covariance() {
    let g = example(2);
    assert_eq!(g.sample(50, 7), g.sample(50, 7));
    assert_ne!(g.sample(50, 7), g.sample(50, 8));
    // Mixture moments: m = sum w_k mu_k, S = sum w_k (Sigma_k + (mu_k - m)(mu_k - m)^T).
    let mut m = [0.0; 2];
    for (w, c) in g.weights().iter().zip(g.components()) {
        (0..2).for_each(|a| m[a] += w * c.mean()[a]);
    }
    let mut s = [0.0; 4];
    for (w, c) in g.weights().iter().zip(g.components()) {
        let (mu, cov) = (c.mean(), c.covariance());
        for a in 0..2 {
            for b in 0..2 {
                s[a * 2 + b] += w * (cov[a * 2 + b] + (mu[a] - m[a]) * (mu[b] - m[b]));
            }
        }
    }
    let n = 40_000;
    let x = g.sample(n, 1);
    let nf = n as f64;
    let mean: Vec<f64> = (0..2)
        .map(|a| x.chunks_exact(2).map(|p| p[a]).sum::<f64>() / nf)
        .collect();
    for a in 0..2 {
        // Five standard errors of a mean.
        assert!(
            (mean[a] - m[a]).abs() < 5.0 * (s[a * 3] / nf).sqrt(),
            "mean {a}: {mean:?}"
        );
    }
    for a in 0..2 {
        for b in 0..2 {
            // The sample covariance is the mean of y = (x_a - m_a)(x_b - m_b); its standard
            // error is that of a mean of y, estimated from the same samples.
            let y: Vec<f64> = x
                .chunks_exact(2)
                .map(|p| (p[a] - mean[a]) * (p[b] - mean[b]))
                .collect();
            let ybar = y.iter().sum::<f64>() / nf;
            let var_y = y.iter().map(|v| (v - ybar).powi(2)).sum::<f64>() / (nf - 1.0);
            let se = (var_y / nf).sqrt();
            assert!(
                (ybar - s[a * 2 + b]).abs() < 5.0 * se,
                "covariance ({a}, {b}): {ybar} vs {} (se {se:e})",
                s[a * 2 + b]
            );
        }
    }
}

#[test]
fn unnormalized_weights_scale_the_density_and_the_draws() {
    let a = Gaussian::isotropic(vec![-3.0], 0.25).unwrap();
    let b = Gaussian::isotropic(vec![3.0], 0.25).unwrap();
    let g = Gmm::new(vec![1.0, 3.0], vec![a, b]).unwrap();
    assert_eq!(g.integral(), 4.0);
    let p = g.clone().normalized();
    assert_eq!(p.weights(), &[0.25, 0.75]);
    for x in [-3.0, 0.0, 2.5] {
        // exp of a log-density rounded to a few ulps of its size.
        let (u, v) = (g.density(&[x]), p.density(&[x]));
        let tol = 16.0 * EPS * (1.0 + u.ln().abs()) * u;
        assert!((u - 4.0 * v).abs() <= tol, "{x}: {u} vs {v}");
    }
    // The second component is drawn with probability 3/4: five standard errors.
    let n = 20_000;
    let right = g.sample(n, 2).iter().filter(|&&x| x > 0.0).count() as f64 / n as f64;
    assert!(
        (right - 0.75).abs() < 5.0 * (0.75 * 0.25 / n as f64).sqrt(),
        "{right}"
    );
    // Responsibilities are posterior probabilities: they sum to 1.
    let (mut r, mut z) = ([0.0; 2], [0.0; 1]);
    let lp = g.responsibilities_with(&[0.1], &mut r, &mut z);
    assert!((r[0] + r[1] - 1.0).abs() <= 4.0 * EPS);
    assert!((lp - g.log_density(&[0.1])).abs() <= 4.0 * EPS * lp.abs());
    assert_eq!(
        r[1],
        (g.component_log_density_with(1, &[0.1], &mut z) - lp).exp()
    );
}

/// The random constructors draw what their docs say, in that order (the ergodic and
/// exploration tables of the docs depend on these draws).
#[test]
fn random_mixtures_follow_their_thesis_setups_draw_for_draw() {
    let (d, k) = (3, 6);
    let g = Gmm::random_exploration(d, k, 0.01, 5).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for c in g.components() {
        for &m in c.mean() {
            assert_eq!(m, rng.random::<f64>());
        }
        assert_eq!(
            c.covariance(),
            Gaussian::isotropic(vec![0.0; d], 0.01)
                .unwrap()
                .covariance()
        );
    }
    assert!(g.weights().iter().all(|w| (w - 1.0 / 6.0).abs() <= EPS));
    assert_eq!(g, Gmm::random_exploration(d, k, 0.01, 5).unwrap());

    let g = Gmm::random_reference(d, 4, 0.005, (0.2, 0.8), 1).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for c in g.components() {
        for &m in c.mean() {
            assert_eq!(m, 0.2 + (0.8 - 0.2) * rng.random::<f64>());
        }
    }
    let w: Vec<f64> = (0..4).map(|_| 0.5 + rng.random::<f64>()).collect();
    let total: f64 = w.iter().sum();
    for (got, w) in g.weights().iter().zip(&w) {
        assert_eq!(*got, w / total);
    }
    assert!((g.integral() - 1.0).abs() <= 4.0 * EPS);
}

#[test]
fn b1_mixture_is_the_sum_of_its_bumps() {
    let g = Gmm::b1_mixture(
        &[2.0, 0.5],
        &[3.0, 10.0],
        vec![vec![0.0, 0.5], vec![1.0, -1.0]],
    )
    .unwrap();
    for x in example(2).sample(50, 5).chunks_exact(2) {
        let want = 2.0 * (-3.0 * (x[0] * x[0] + (x[1] - 0.5).powi(2))).exp()
            + 0.5 * (-10.0 * ((x[0] - 1.0).powi(2) + (x[1] + 1.0).powi(2))).exp();
        let got = g.density(x);
        assert!(
            (got - want).abs() <= 64.0 * EPS * want,
            "{x:?}: {got} vs {want}"
        );
    }
    assert!(Gmm::b1_mixture(&[1.0], &[0.0], vec![vec![0.0]]).is_err());
    assert!(Gmm::b1_mixture(&[1.0, 1.0], &[1.0], vec![vec![0.0]]).is_err());
}

#[test]
fn bad_mixture_parameters_are_errors() {
    let id = vec![1.0, 0.0, 0.0, 1.0];
    let e = Gmm::full(
        vec![1.0],
        vec![vec![0.0, 0.0]],
        vec![vec![1.0, 2.0, 2.0, 1.0]],
    );
    assert!(matches!(e, Err(Error::NotPositiveDefinite(ref m)) if m.contains("component 0")));
    let e = Gmm::full(
        vec![1.0],
        vec![vec![0.0, 0.0]],
        vec![vec![1.0, 0.5, 0.0, 1.0]],
    );
    assert!(matches!(e, Err(Error::NotPositiveDefinite(ref m)) if m.contains("symmetric")));
    let e = Gmm::full(vec![1.5, -0.5], vec![vec![0.0; 2]; 2], vec![id.clone(); 2]);
    assert!(matches!(
        e,
        Err(Error::InvalidParam {
            name: "weights",
            ..
        })
    ));
    let e = Gmm::full(vec![0.0, 0.0], vec![vec![0.0; 2]; 2], vec![id.clone(); 2]);
    assert!(matches!(
        e,
        Err(Error::InvalidParam {
            name: "weights",
            ..
        })
    ));
    let e = Gmm::full(
        vec![0.5, 0.5],
        vec![vec![0.0; 2], vec![0.0; 3]],
        vec![id.clone(); 2],
    );
    assert!(matches!(e, Err(Error::Shape(_))));
    let e = Gmm::full(vec![1.0], vec![vec![0.0; 2]], vec![vec![1.0; 3]]);
    assert!(matches!(e, Err(Error::Shape(ref m)) if m.contains("component 0")));
    assert!(Gmm::full(vec![1.0], vec![vec![0.0; 2]], vec![]).is_err());
    assert!(Gmm::full(vec![], vec![], vec![]).is_err());
    let e = Gmm::isotropic(vec![1.0], vec![vec![0.0]], 0.0);
    assert!(matches!(
        e,
        Err(Error::InvalidParam {
            name: "variance",
            ..
        })
    ));
    assert!(Gmm::isotropic(vec![1.0], vec![vec![f64::NAN]], 1.0).is_err());
    assert!(Gmm::random_exploration(0, 6, 0.01, 0).is_err());
    assert!(Gmm::random_exploration(2, 0, 0.01, 0).is_err());
    let e = Gmm::random_exploration(2, 3, -1.0, 0);
    assert!(matches!(
        e,
        Err(Error::InvalidParam {
            name: "variance",
            ..
        })
    ));
    assert!(Gmm::random_reference(2, 2, 0.01, (1.0, -1.0), 0).is_err());
    let e = Gmm::random_exploration(2, usize::MAX / 4, 0.01, 0).unwrap_err();
    assert!(matches!(e, Error::TooLarge(_)), "{e}");
    assert!(matches!(
        example(2).try_log_density(&[0.0; 3]),
        Err(Error::Shape(_))
    ));
}
