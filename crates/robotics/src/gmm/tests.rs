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
