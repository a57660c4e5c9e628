use super::*;
use crate::Error;

/// Two components with correlated covariances, the second one more spread.
fn example(d: usize) -> Gmm {
    let cov = |s: f64, c: f64| {
        let mut m = vec![0.0; d * d];
        (0..d).for_each(|i| m[i * d + i] = s);
        if d > 1 {
            m[1] = c;
            m[d] = c;
        }
        m
    };
    Gmm::full(
        vec![0.3, 0.7],
        vec![vec![0.2; d], vec![0.6; d]],
        vec![cov(0.04, 0.02), cov(0.09, -0.03)],
    )
    .unwrap()
}

#[test]
#[allow(clippy::needless_range_loop)]
fn em_recovers_a_well_separated_mixture() {
    let truth = Gmm::full(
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
    assert_eq!(fit, fit2);
    let mean = |g: &Gmm, k: usize| g.components()[k].mean().to_vec();
    for k in 0..3 {
        let mu = mean(&truth, k);
        let j = (0..3)
            .min_by(|&a, &b| {
                let da = (mean(&fit, a)[0] - mu[0]).hypot(mean(&fit, a)[1] - mu[1]);
                let db = (mean(&fit, b)[0] - mu[0]).hypot(mean(&fit, b)[1] - mu[1]);
                da.total_cmp(&db)
            })
            .unwrap();
        let w = truth.weights()[k];
        let nk = w * n as f64;
        // Five standard errors of a weight, a mean coordinate and a covariance entry: for
        // normal data the sample covariance has Var(s_ab) = (S_aa S_bb + S_ab^2) / n_k (for a
        // variance 2 S_aa^2 / n_k).
        assert!((fit.weights()[j] - w).abs() < 5.0 * (w * (1.0 - w) / n as f64).sqrt());
        let cov = truth.components()[k].covariance();
        for a in 0..2 {
            let s2 = cov[a * 2 + a];
            assert!((mean(&fit, j)[a] - mu[a]).abs() < 5.0 * (s2 / nk).sqrt());
            for b in 0..2 {
                let se = ((cov[a * 2 + a] * cov[b * 2 + b] + cov[a * 2 + b].powi(2)) / nk).sqrt();
                let got = fit.components()[j].covariance()[a * 2 + b];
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
    let hint = matches!(&err, Error::Tt(tensortrain::Error::NotPositiveDefinite(m))
        if m.contains("prior_variance"));
    assert!(hint, "{err}");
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
    assert!((g.components()[0].covariance()[3] - 5e-3).abs() < 1e-15);
}

#[test]
fn bad_em_input_errors() {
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
    assert_eq!(g.components().len(), 8);
    assert_eq!(rep.log_likelihood, em::mean_log_likelihood(&g, &u));
    // Every covariance is a weighted sample covariance (positive semi-definite) plus the
    // prior 5e-3 I, so removing all but a millionth of the prior leaves it positive definite;
    // and the eight components fit the demonstrations better than one Gaussian with the same
    // prior.
    for (k, comp) in g.components().iter().enumerate() {
        let mut c = comp.covariance().into_owned();
        (0..6).for_each(|i| c[i * 6 + i] -= (1.0 - 1e-6) * 5e-3);
        assert!(Gaussian::new(vec![0.0; 6], c).is_ok(), "component {k}");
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

/// The well-separated 3-component 2-D mixture of the EM test.
fn three_blobs() -> Gmm {
    Gmm::full(
        vec![0.2, 0.3, 0.5],
        vec![vec![0.2, 0.2], vec![0.8, 0.3], vec![0.5, 0.8]],
        vec![
            vec![0.004, 0.001, 0.001, 0.002],
            vec![0.002, 0.0, 0.0, 0.003],
            vec![0.003, -0.001, -0.001, 0.002],
        ],
    )
    .unwrap()
}

#[test]
fn vb_lower_bound_never_decreases() {
    let pts = example(3).sample(1500, 4);
    for prior in [WeightPrior::DirichletProcess, WeightPrior::Dirichlet] {
        let params = VbParams {
            weight_prior: prior,
            seed: 5,
            ..VbParams::default()
        };
        let (_, rep) = fit_vb(&pts, 3, 6, &params).unwrap();
        assert!(
            rep.iters > 3,
            "{prior:?}: too few iterations to test, {rep:?}"
        );
        let h = &rep.elbo_history;
        for i in 1..h.len() {
            // Rounding of sums over the n points and K D^2 matrix entries.
            let tol = 1e-12 * h[i].abs().max(1500.0);
            assert!(
                h[i] >= h[i - 1] - tol,
                "{prior:?}: step {i}: {} -> {}",
                h[i - 1],
                h[i]
            );
        }
        assert_eq!(rep.elbo, *h.last().unwrap());
    }
}

#[test]
#[allow(clippy::needless_range_loop)]
fn vb_prunes_an_upper_bound_of_six_to_three_components() {
    let truth = three_blobs();
    let n = 6000;
    let pts = truth.sample(n, 11);
    let params = VbParams {
        seed: 3,
        ..VbParams::default()
    };
    let (fit, rep) = fit_vb(&pts, 2, 6, &params).unwrap();
    assert_eq!(rep.stop, VbStop::Converged, "{rep:?}");
    let (fit2, rep2) = fit_vb(&pts, 2, 6, &params).unwrap();
    assert_eq!(fit, fit2);
    assert_eq!(rep.elbo_history, rep2.elbo_history);
    let mut w = fit.weights().to_vec();
    w.sort_by(|a, b| b.total_cmp(a));
    assert!(w[..3].iter().sum::<f64>() >= 0.97, "weights {w:?}");
    for k in 0..3 {
        let mu = truth.components()[k].mean();
        let cov = truth.components()[k].covariance();
        let j = (0..6)
            .min_by(|&a, &b| {
                let d = |c: usize| {
                    let m = fit.components()[c].mean();
                    (m[0] - mu[0]).hypot(m[1] - mu[1])
                };
                d(a).total_cmp(&d(b))
            })
            .unwrap();
        let nk = truth.weights()[k] * n as f64;
        // Five standard errors of a mean coordinate, sqrt(Sigma_aa / n_k); the prior's pull
        // towards the data mean, b0 / (b0 + n_k) times a distance below 1, is far smaller.
        for a in 0..2 {
            let se = (cov[a * 2 + a] / nk).sqrt();
            let got = fit.components()[j].mean()[a];
            assert!(
                (got - mu[a]).abs() <= 5.0 * se,
                "component {k} axis {a}: {got} vs {}",
                mu[a]
            );
        }
        // Five standard errors of a weight, sqrt(w (1 - w) / n).
        let wk = truth.weights()[k];
        let se = (wk * (1.0 - wk) / n as f64).sqrt();
        assert!(
            (fit.weights()[j] - wk).abs() <= 5.0 * se,
            "weight {k}: {}",
            fit.weights()[j]
        );
    }
    assert_eq!(rep.effective_components, 3, "{:?}", rep.counts);
}

#[test]
fn vb_single_component_bound_is_the_normal_wishart_evidence() {
    // With K = 1 and the Dirichlet prior, q is the exact posterior, so the bound equals the
    // log marginal likelihood ln p(X) = -N D/2 ln pi + ln Gamma_D(nu_N/2) - ln Gamma_D(nu0/2)
    // + nu0/2 ln|W0^-1| - nu_N/2 ln|W_N^-1| + D/2 ln(b0/b_N) (Murphy 2007, eq. 266).
    let d = 3;
    let pts = example(d).sample(400, 8);
    let n = pts.len() / d;
    let cov_prior = vec![0.5, 0.1, 0.0, 0.1, 0.4, 0.05, 0.0, 0.05, 0.3];
    let m0 = vec![0.1, -0.2, 0.3];
    let (b0, nu0) = (2.0, 5.0);
    let params = VbParams {
        weight_prior: WeightPrior::Dirichlet,
        mean_prior: Some(m0.clone()),
        covariance_prior: Some(cov_prior.clone()),
        mean_precision: b0,
        degrees_of_freedom: Some(nu0),
        reg_covar: 0.0,
        ..VbParams::default()
    };
    let (fit, rep) = fit_vb(&pts, d, 1, &params).unwrap();
    // Closed form.
    let mean: Vec<f64> = (0..d)
        .map(|j| pts.iter().skip(j).step_by(d).sum::<f64>() / n as f64)
        .collect();
    let mut wn = cov_prior.clone();
    let shrink = b0 * n as f64 / (b0 + n as f64);
    for x in pts.chunks_exact(d) {
        for a in 0..d {
            for b in 0..d {
                wn[a * d + b] += (x[a] - mean[a]) * (x[b] - mean[b]);
            }
        }
    }
    for a in 0..d {
        for b in 0..d {
            wn[a * d + b] += shrink * (mean[a] - m0[a]) * (mean[b] - m0[b]);
        }
    }
    let ln_det = |m: &[f64]| {
        Gaussian::new(vec![0.0; d], m.to_vec())
            .unwrap()
            .half_log_det()
            * 2.0
    };
    let ln_gamma_d = |a: f64| {
        (d * (d - 1)) as f64 / 4.0 * std::f64::consts::PI.ln()
            + (1..=d)
                .map(|i| super::special::ln_gamma(a + (1.0 - i as f64) / 2.0))
                .sum::<f64>()
    };
    let nun = nu0 + n as f64;
    let evidence = -((n * d) as f64) / 2.0 * std::f64::consts::PI.ln() + ln_gamma_d(nun / 2.0)
        - ln_gamma_d(nu0 / 2.0)
        + nu0 / 2.0 * ln_det(&cov_prior)
        - nun / 2.0 * ln_det(&wn)
        + d as f64 / 2.0 * (b0 / (b0 + n as f64)).ln();
    // Sums of n terms of size |ln p| / n each, and ln Gamma of arguments near n/2.
    let tol = 1e-10 * evidence.abs();
    assert!(
        (rep.elbo - evidence).abs() <= tol,
        "{} vs {evidence}",
        rep.elbo
    );
    // One iteration is exact; the second only confirms it.
    assert_eq!(rep.stop, VbStop::Converged);
    assert!(rep.iters <= 2, "{rep:?}");
    assert_eq!(fit.weights(), &[1.0]);
}

#[test]
fn vb_rejects_bad_input() {
    let pts = three_blobs().sample(50, 1);
    let ok = VbParams::default();
    let is_param = |r: crate::Result<(Gmm, VbReport)>, name: &str| match r {
        Err(Error::InvalidParam { name: n, .. }) => assert_eq!(n, name),
        other => panic!("expected an invalid `{name}`, got {other:?}"),
    };
    let mut nan = pts.clone();
    nan[7] = f64::NAN;
    is_param(fit_vb(&nan, 2, 3, &ok), "points");
    is_param(fit_vb(&pts[..2], 2, 1, &ok), "points");
    is_param(fit_vb(&pts[..8], 2, 5, &ok), "points");
    is_param(fit_vb(&pts, 2, 0, &ok), "components");
    is_param(fit_vb(&pts, 0, 1, &ok), "dim");
    assert!(matches!(fit_vb(&pts[..5], 2, 1, &ok), Err(Error::Shape(_))));
    let bad = |f: fn(&mut VbParams), name: &str| {
        let mut p = VbParams::default();
        f(&mut p);
        is_param(fit_vb(&pts, 2, 3, &p), name);
    };
    bad(|p| p.max_iters = 0, "max_iters");
    bad(|p| p.tol = f64::NAN, "tol");
    bad(
        |p| p.weight_concentration = Some(0.0),
        "weight_concentration",
    );
    bad(|p| p.mean_precision = -1.0, "mean_precision");
    bad(|p| p.degrees_of_freedom = Some(1.0), "degrees_of_freedom");
    bad(|p| p.reg_covar = -1e-3, "reg_covar");
    // Constant data and no ridge: the covariance prior is singular.
    let constant = vec![0.5; 40];
    let p = VbParams {
        reg_covar: 0.0,
        ..VbParams::default()
    };
    assert!(matches!(
        fit_vb(&constant, 2, 2, &p),
        Err(Error::Tt(tensortrain::Error::NotPositiveDefinite(_)))
    ));
    // With the default ridge it runs.
    assert!(fit_vb(&constant, 2, 2, &ok).is_ok());
}
