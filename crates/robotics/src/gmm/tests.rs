use super::*;

/// Trapezoid rule over `[lo, hi]^d` with `n` nodes per axis. For a Gaussian the rule is
/// spectrally accurate once `h` is below the smallest standard deviation, so the error is
/// dominated by the mass outside the box.
fn trapezoid(g: &Gmm, lo: f64, hi: f64, n: usize) -> f64 {
    let d = g.dim();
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
    s * h.powi(d as i32)
}

fn example(d: usize) -> Gmm {
    // Two components with correlated covariances, well inside [-2, 3]^d (8+ std from the edges).
    let mut c1 = scaled_identity(d, 0.04);
    let mut c2 = scaled_identity(d, 0.09);
    if d > 1 {
        c1[1] = 0.02;
        c1[d] = 0.02;
        c2[1] = -0.03;
        c2[d] = -0.03;
    }
    Gmm::new(
        vec![0.3, 0.7],
        vec![vec![0.2; d], vec![0.6; d]],
        vec![c1, c2],
    )
    .unwrap()
}

#[test]
fn density_integrates_to_one() {
    // Smallest std ~ 0.14; h = 5/(n-1) <= 0.07 in every case; the box holds > 8 std.
    for (d, n) in [(1, 201), (2, 121), (3, 75)] {
        let g = example(d);
        let integral = trapezoid(&g, -2.0, 3.0, n);
        assert!((integral - 1.0).abs() < 1e-9, "d = {d}: {integral}");
    }
}

#[test]
fn known_values_and_tails() {
    // One standard normal in 1-D: p(0) = 1/sqrt(2 pi).
    let g = Gmm::isotropic(vec![1.0], vec![vec![0.0]], 1.0).unwrap();
    let p0 = 1.0 / (2.0 * std::f64::consts::PI).sqrt();
    assert!((g.density(&[0.0]) - p0).abs() <= 4.0 * f64::EPSILON);
    // Far in the tail the density underflows but the log-density stays exact.
    let l = g.log_density(&[100.0]);
    assert!((l - (p0.ln() - 5000.0)).abs() <= 1e-12 * 5000.0);
    let g2 = example(2);
    // BatchFn agrees with point evaluation, also in parallel chunks.
    let pts = g2.sample(1000, 3);
    let mut out = vec![0.0; 1000];
    g2.eval_points(&pts, &mut out).unwrap();
    for (o, x) in out.iter().zip(pts.chunks_exact(2)) {
        assert_eq!(*o, g2.density(x));
    }
    assert!(g2.eval_points(&pts[..3], &mut out[..1]).is_err());
}

#[test]
fn sampling_is_seeded_and_has_the_right_moments() {
    let g = example(2);
    assert_eq!(g.sample(50, 7), g.sample(50, 7));
    assert_ne!(g.sample(50, 7), g.sample(50, 8));
    let n = 40_000;
    let s = g.sample(n, 1);
    // Mixture mean 0.3 * 0.2 + 0.7 * 0.6 = 0.48; the variance of one coordinate is
    // 0.3 * 0.04 + 0.7 * 0.09 + 0.3 * 0.7 * 0.4^2 = 0.1086: 5 standard errors.
    let m: f64 = s.chunks_exact(2).map(|x| x[0]).sum::<f64>() / n as f64;
    assert!((m - 0.48).abs() < 5.0 * (0.1086 / n as f64).sqrt(), "{m}");
}

#[test]
fn random_matches_the_thesis_setup() {
    let g = Gmm::random(3, 6, 0.01, 5).unwrap();
    assert_eq!(g.components(), 6);
    for k in 0..6 {
        assert!((g.weights()[k] - 1.0 / 6.0).abs() < 1e-15);
        assert!(g.mean(k).iter().all(|v| (0.0..1.0).contains(v)));
        assert_eq!(g.covariance(k)[0], 0.01);
    }
    assert_eq!(Gmm::random(3, 6, 0.01, 5).unwrap().means, g.means);
}

#[test]
#[allow(clippy::needless_range_loop)]
fn em_recovers_a_well_separated_mixture() {
    let truth = Gmm::new(
        vec![0.2, 0.3, 0.5],
        vec![vec![0.2, 0.2], vec![0.8, 0.3], vec![0.5, 0.8]],
        vec![
            vec![0.004, 0.001, 0.001, 0.002],
            vec![0.002, 0.0, 0.0, 0.003],
            vec![0.003, -0.001, -0.001, 0.002],
        ],
    )
    .unwrap();
    let n = 6000;
    let pts = truth.sample(n, 11);
    let params = EmParams {
        seed: 2,
        ..EmParams::default()
    };
    let (fit, rep) = fit_em(&pts, 2, 3, &params).unwrap();
    assert_eq!(rep.stop, EmStop::Converged, "{rep:?}");
    // Deterministic.
    let (fit2, _) = fit_em(&pts, 2, 3, &params).unwrap();
    assert_eq!(fit.means, fit2.means);
    for k in 0..3 {
        let mu = truth.mean(k);
        let j = (0..3)
            .min_by(|&a, &b| {
                let da = (fit.mean(a)[0] - mu[0]).hypot(fit.mean(a)[1] - mu[1]);
                let db = (fit.mean(b)[0] - mu[0]).hypot(fit.mean(b)[1] - mu[1]);
                da.total_cmp(&db)
            })
            .unwrap();
        let w = truth.weights()[k];
        let nk = w * n as f64;
        // Five standard errors of a weight, a mean coordinate and a covariance entry: for
        // normal data the sample covariance has Var(s_ab) = (S_aa S_bb + S_ab^2) / n_k (for a
        // variance 2 S_aa^2 / n_k).
        assert!((fit.weights()[j] - w).abs() < 5.0 * (w * (1.0 - w) / n as f64).sqrt());
        let cov = truth.covariance(k);
        for a in 0..2 {
            let s2 = cov[a * 2 + a];
            assert!((fit.mean(j)[a] - mu[a]).abs() < 5.0 * (s2 / nk).sqrt());
            for b in 0..2 {
                let se = ((cov[a * 2 + a] * cov[b * 2 + b] + cov[a * 2 + b].powi(2)) / nk).sqrt();
                let got = fit.covariance(j)[a * 2 + b];
                assert!(
                    (got - cov[a * 2 + b]).abs() < 5.0 * se,
                    "component {k}, entry ({a}, {b}): {got} vs {}",
                    cov[a * 2 + b]
                );
            }
        }
    }
    // The fit is at least as likely as the truth (it maximizes the likelihood).
    let ll_truth = em::mean_log_likelihood(&truth, &pts);
    assert!(
        rep.log_likelihood >= ll_truth - 1e-9,
        "{} < {ll_truth}",
        rep.log_likelihood
    );
    // The reported value is the likelihood of the returned mixture.
    assert_eq!(rep.log_likelihood, em::mean_log_likelihood(&fit, &pts));
}

/// Each EM iteration (without a prior) does not lower the likelihood. The run capped at `m`
/// iterations is the first `m` iterations of the uncapped one (the same start, in the same
/// order), so the capped runs trace the iterates. A mean of `n` log-densities is rounded to
/// about `n EPS` of the mean absolute log-density; a drop beyond that is a real one.
#[test]
fn em_likelihood_never_decreases() {
    let truth = example(2);
    let n = 2000;
    let pts = truth.sample(n, 5);
    let run = |m| {
        let p = EmParams {
            max_iters: m,
            tol: 0.0,
            seed: 3,
            ..EmParams::default()
        };
        fit_em(&pts, 2, 2, &p).unwrap()
    };
    let (mut prev, mut rises) = (f64::NEG_INFINITY, 0);
    for m in 1..=40 {
        let (g, rep) = run(m);
        assert_eq!(rep.iters, m);
        let scale = pts
            .chunks_exact(2)
            .map(|x| g.log_density(x).abs())
            .sum::<f64>()
            / n as f64;
        let slack = 2.0 * n as f64 * f64::EPSILON * scale;
        assert!(
            rep.log_likelihood >= prev - slack,
            "iteration {m}: {} < {prev}",
            rep.log_likelihood
        );
        rises += usize::from(rep.log_likelihood > prev + slack);
        prev = rep.log_likelihood;
    }
    // The start (k-means++) is not the optimum: the likelihood rises for a while.
    assert!(rises >= 3, "{rises}");
}

#[test]
fn em_stops_on_the_iteration_cap_and_uses_the_prior() {
    let pts = example(2).sample(300, 4);
    let (_, rep) = fit_em(
        &pts,
        2,
        2,
        &EmParams {
            max_iters: 2,
            tol: 0.0,
            ..EmParams::default()
        },
    )
    .unwrap();
    assert_eq!((rep.iters, rep.stop), (2, EmStop::MaxIters));
    // Points on a line: singular without a prior, fine with one.
    let line: Vec<f64> = (0..100).flat_map(|i| [i as f64 / 100.0, 0.5]).collect();
    let err = fit_em(&line, 2, 1, &EmParams::default()).unwrap_err();
    assert!(matches!(err, Error::NotPositiveDefinite(_)), "{err}");
    let (g, _) = fit_em(
        &line,
        2,
        1,
        &EmParams {
            prior_variance: 5e-3,
            ..EmParams::default()
        },
    )
    .unwrap();
    assert!((g.covariance(0)[3] - 5e-3).abs() < 1e-15);
}

#[test]
fn bad_input_errors() {
    let cov = vec![1.0, 0.0, 0.0, 1.0];
    // Non-SPD, non-symmetric, weights, dimensions.
    let e = Gmm::new(
        vec![1.0],
        vec![vec![0.0, 0.0]],
        vec![vec![1.0, 2.0, 2.0, 1.0]],
    );
    assert!(matches!(e, Err(Error::NotPositiveDefinite(ref m)) if m.contains("component 0")));
    let e = Gmm::new(
        vec![1.0],
        vec![vec![0.0, 0.0]],
        vec![vec![1.0, 0.5, 0.0, 1.0]],
    );
    assert!(matches!(e, Err(Error::NotPositiveDefinite(ref m)) if m.contains("symmetric")));
    let e = Gmm::new(vec![0.5, 0.4], vec![vec![0.0; 2]; 2], vec![cov.clone(); 2]);
    assert!(e.unwrap_err().to_string().contains("sum to 0.9"));
    assert!(Gmm::new(vec![1.5, -0.5], vec![vec![0.0; 2]; 2], vec![cov.clone(); 2]).is_err());
    let e = Gmm::new(
        vec![0.5, 0.5],
        vec![vec![0.0; 2], vec![0.0; 3]],
        vec![cov.clone(); 2],
    );
    assert!(matches!(e, Err(Error::Shape(_))));
    let e = Gmm::new(vec![1.0], vec![vec![0.0; 2]], vec![vec![1.0; 3]]);
    assert!(matches!(e, Err(Error::Shape(_))));
    assert!(Gmm::new(vec![], vec![], vec![]).is_err());
    assert!(Gmm::isotropic(vec![1.0], vec![vec![0.0]], 0.0).is_err());
    assert!(Gmm::random(0, 6, 0.01, 0).is_err());
    let g = example(2);
    assert!(matches!(g.try_log_density(&[0.0; 3]), Err(Error::Shape(_))));
    // Weights stored in single precision pass and are renormalized.
    let w = (1.0f32 / 3.0) as f64;
    let g3 = Gmm::isotropic(vec![w; 3], vec![vec![0.0]; 3], 1.0).unwrap();
    assert!((g3.weights().iter().sum::<f64>() - 1.0).abs() <= 4.0 * f64::EPSILON);
    // EM input checks.
    assert!(fit_em(&[0.0; 5], 2, 1, &EmParams::default()).is_err());
    assert!(fit_em(&[0.0; 4], 2, 3, &EmParams::default()).is_err());
    assert!(fit_em(&[0.0, f64::NAN], 2, 1, &EmParams::default()).is_err());
    let bad = EmParams {
        prior_variance: -1.0,
        ..EmParams::default()
    };
    assert!(fit_em(&[0.0; 4], 2, 1, &bad).is_err());
}

#[test]
fn insertion_demonstrations_look_like_the_thesis() {
    let p = DemoParams::default();
    let demo = insertion_demonstrations(&p).unwrap();
    assert_eq!(demo.poses.len(), 204);
    assert_eq!(demo.points.len(), 204 * 6);
    assert_eq!(demo.inside.iter().filter(|b| **b).count(), 102);
    // The mean orientation is close to the hole's (10 degrees of spread, 204 samples).
    let ang = demo.chart.mean().angle_to(p.hole.orientation);
    assert!(ang < 2f64.to_radians(), "{}", ang.to_degrees());
    // Tangent coordinates are half-angles: a 10-degree spread is about 0.04 in each.
    let n = 204.0;
    let var_v: f64 = demo
        .points
        .chunks_exact(6)
        .map(|x| x[3] * x[3])
        .sum::<f64>()
        / n;
    let expect = (0.25 * 5f64.to_radians()).powi(2) / 3.0 * 4.0;
    assert!(
        var_v > 0.3 * expect && var_v < 3.0 * expect,
        "{var_v} vs {expect}"
    );
    // Fitting the thesis's model: 8 components, full covariances, isotropic prior 5e-3 in
    // the unit box.
    let b = UnitBox::fit(&demo.points, 6, 0.2).unwrap();
    let mut u = demo.points.clone();
    u.chunks_exact_mut(6).for_each(|x| b.to_unit(x));
    assert!(u.iter().all(|v| (0.0..=1.0).contains(v)));
    let (g, rep) = fit_em(
        &u,
        6,
        8,
        &EmParams {
            prior_variance: 5e-3,
            ..EmParams::default()
        },
    )
    .unwrap();
    assert_eq!(g.components(), 8);
    assert_eq!(rep.log_likelihood, em::mean_log_likelihood(&g, &u));
    // Every covariance is a weighted sample covariance (positive semi-definite) plus the
    // prior 5e-3 I, so removing all but a millionth of the prior leaves it positive definite;
    // and the eight components fit the demonstrations better than one Gaussian with the same
    // prior.
    let mut l = vec![0.0; 36];
    for k in 0..8 {
        let mut c = g.covariance(k).to_vec();
        (0..6).for_each(|i| c[i * 6 + i] -= (1.0 - 1e-6) * 5e-3);
        assert!(cholesky(&c, 6, &mut l).is_ok(), "component {k}");
    }
    let one = fit_em(
        &u,
        6,
        1,
        &EmParams {
            prior_variance: 5e-3,
            ..EmParams::default()
        },
    )
    .unwrap()
    .1;
    assert!(
        rep.log_likelihood > one.log_likelihood,
        "{} vs {}",
        rep.log_likelihood,
        one.log_likelihood
    );
    let mut x = u[..6].to_vec();
    b.from_unit(&mut x);
    for (a, c) in x.iter().zip(&demo.points[..6]) {
        assert!((a - c).abs() <= 4.0 * f64::EPSILON);
    }
    assert!(insertion_demonstrations(&DemoParams { count: 0, ..p }).is_err());
}
