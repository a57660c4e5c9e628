use super::*;
use crate::basis::BasisKind;
use crate::domain::Axis;
use crate::tt::TensorTrain;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `n` uniform points on the domain's box (discrete axes: uniform categories).
fn points(domain: &Domain, n: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x = Vec::with_capacity(n * domain.ndim());
    for _ in 0..n {
        for a in domain.axes() {
            let (lo, hi) = a.bounds();
            x.push(if a.is_discrete() {
                rng.random_range(0..a.len()) as f64
            } else {
                rng.random_range(lo..=hi)
            });
        }
    }
    x
}

/// Exact-recovery fixture: a random TT of weights with inner ranks `ranks` on `domain`.
fn target(domain: &Domain, ranks: &[usize], seed: u64) -> TtFunction {
    let tt = TensorTrain::random(&domain.modes(), ranks, seed).unwrap();
    TtFunction::new(tt, domain.clone()).unwrap()
}

/// The relative error that ALS through the normal equations can reach on exact data:
/// solving `A^T A g = A^T y` loses `eps * cond(A)^2`; with orthogonal interface cores and an
/// orthonormal (or well-conditioned) basis on uniform samples `cond(A) <~ 30` per local
/// problem, so `1e3 eps`, and the sweeps add one such error per core: `1e3 * d * eps`.
fn exact_tol(d: usize) -> f64 {
    1e3 * d as f64 * f64::EPSILON
}

#[test]
fn recovers_a_function_in_the_span_to_machine_precision() {
    for kind in [BasisKind::Legendre, BasisKind::BSpline { degree: 2 }] {
        let dom = Domain::new(vec![Axis::basis(kind, -1.0, 2.0, 5).unwrap(); 4]).unwrap();
        let f = target(&dom, &[3, 3, 3], 11);
        let x = points(&dom, 3000, 1);
        let y = f.eval_points(&x).unwrap();
        // ALS converges linearly here (about a factor 2 per sweep from rank 3 on), so give
        // it room: the stop must be the tolerance, not the sweep limit.
        let p = FitParams::default()
            .max_rank(3)
            .ridge(0.0)
            .seed(5)
            .max_sweeps(100);
        let (g, rep) = regress(&dom, &x, &y, &p).unwrap();
        assert_eq!(rep.stop, FitStop::Converged, "{kind:?}: {rep}");
        assert!(rep.validation < exact_tol(4), "{kind:?}: {rep}");
        assert_eq!(g.ranks(), &[1, 3, 3, 3, 1]);
        // Off the samples too: the weights themselves are recovered.
        let xt = points(&dom, 200, 2);
        let (a, b) = (g.eval_points(&xt).unwrap(), f.eval_points(&xt).unwrap());
        let num: f64 = a.iter().zip(&b).map(|(u, v)| (u - v).powi(2)).sum();
        let den: f64 = b.iter().map(|v| v * v).sum();
        assert!((num / den).sqrt() < 10.0 * exact_tol(4), "{kind:?}");
    }
}

#[test]
fn a_rank_too_small_cannot_reach_the_tolerance() {
    let dom = Domain::new(vec![
        Axis::basis(BasisKind::Chebyshev, 0.0, 1.0, 4).unwrap();
        3
    ])
    .unwrap();
    let f = target(&dom, &[3, 3], 3);
    let x = points(&dom, 1500, 4);
    let y = f.eval_points(&x).unwrap();
    let (_, rep) = regress(&dom, &x, &y, &FitParams::default().max_rank(2)).unwrap();
    assert_eq!(rep.stop, FitStop::NoImprovement, "{rep}");
    assert!(rep.validation > 1e-3, "{rep}");
    // ...and the ranks grew from 1 to the cap on the way.
    assert_eq!(rep.history[0].ranks, vec![1, 1, 1, 1]);
    assert_eq!(rep.ranks, vec![1, 2, 2, 1]);
}

#[test]
fn discrete_axis_acts_as_a_category_in_regression() {
    // y = a different polynomial of x for each of 3 categories: rank 3, exact.
    let dom = Domain::new(vec![
        Axis::discrete(3).unwrap(),
        Axis::basis(BasisKind::Legendre, 0.0, 1.0, 4).unwrap(),
    ])
    .unwrap();
    let x = points(&dom, 600, 9);
    let f = |c: f64, t: f64| match c as usize {
        0 => 1.0 + t,
        1 => t * t * t - 2.0,
        _ => 3.0 * t * t,
    };
    let y: Vec<f64> = x.chunks(2).map(|p| f(p[0], p[1])).collect();
    let (g, rep) = regress(&dom, &x, &y, &FitParams::default().max_rank(3).ridge(0.0)).unwrap();
    assert!(rep.validation < exact_tol(2), "{rep}");
    for c in 0..3 {
        let v = g.eval_points(&[c as f64, 0.3]).unwrap()[0];
        assert!((v - f(c as f64, 0.3)).abs() < 1e-11);
    }
}

#[test]
fn same_seed_same_bytes_with_one_and_two_threads() {
    let dom = Domain::new(vec![
        Axis::basis(BasisKind::Fourier, 0.0, 1.0, 5).unwrap();
        3
    ])
    .unwrap();
    let x = points(&dom, 9000, 7);
    let y: Vec<f64> = x
        .chunks(3)
        .map(|p| (6.0 * p[0]).sin() * p[1] + (p[2] - 0.5).powi(2))
        .collect();
    let p = FitParams::default()
        .max_rank(3)
        .seed(42)
        .batch(128)
        .max_sweeps(3);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| regress(&dom, &x, &y, &p).unwrap().0.to_bytes())
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn bad_data_is_named() {
    let dom = Domain::new(vec![
        Axis::basis(BasisKind::Legendre, 0.0, 1.0, 4).unwrap();
        2
    ])
    .unwrap();
    let mut x = points(&dom, 400, 1);
    let y = vec![1.0; 400];
    x[2 * 17 + 1] = f64::NAN;
    let e = regress(&dom, &x, &y, &FitParams::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("row 17, column 1"), "{e}");
    x[2 * 17 + 1] = 1.5;
    let e = regress(&dom, &x, &y, &FitParams::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("row 17") && e.contains("outside"), "{e}");
    let x = points(&dom, 10, 1);
    let e = regress(&dom, &x, &y[..10], &FitParams::default().max_rank(4))
        .unwrap_err()
        .to_string();
    // Modes 4, 4 at rank 4: the largest core has 1 * 4 * 4 = 16 weights; 16 / 0.8 = 20.
    assert!(e.contains("at least 20 samples"), "{e}");
    let e = regress(&dom, &x, &y[..9], &FitParams::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("10 samples but 9 targets"), "{e}");
}

/// Rejection sampling of `p0(t) = 105 t^4 (1 - t)^2` (max 2.305 at 2/3) and inverse-CDF
/// sampling of `p1(t) = 3 t^2` on `[0, 1]`: the product density `(F0 F1)^2` with
/// `F0 = sqrt(105) t^2 (1 - t)`, `F1 = sqrt(3) t`, rank 1 and in a Legendre basis of 4.
fn product_samples(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x = Vec::with_capacity(2 * n);
    while x.len() < 2 * n {
        let t: f64 = rng.random();
        if rng.random::<f64>() * 2.31 <= 105.0 * t.powi(4) * (1.0 - t).powi(2) {
            x.push(t);
            x.push(rng.random::<f64>().cbrt());
        }
    }
    x
}

#[test]
fn maximum_likelihood_on_a_product_density_recovers_its_marginals() {
    let n = 4000;
    let x = product_samples(n, 3);
    let dom = Domain::new(vec![
        Axis::basis(BasisKind::Legendre, 0.0, 1.0, 4).unwrap();
        2
    ])
    .unwrap();
    let (m, rep) = fit_density(&dom, &x, &FitParams::default().max_rank(2), None).unwrap();
    let dens = Density::from_model(m).unwrap();
    assert!((dens.normalizer() - 1.0).abs() < 1e-12);
    // Moments of the fitted density by a 20 x 20 Gauss-Legendre rule (exact: degree <= 13).
    let (t, w) = crate::domain::gauss_legendre(20);
    let (mut m0, mut m1, mut s0, mut s1, mut tot) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (a, wa) in t.iter().zip(&w) {
        for (b, wb) in t.iter().zip(&w) {
            let (u, v) = (0.5 * (a + 1.0), 0.5 * (b + 1.0));
            let p = dens.values(&[u, v]).unwrap()[0] * 0.25 * wa * wb;
            tot += p;
            m0 += u * p;
            m1 += v * p;
            s0 += u * u * p;
            s1 += v * v * p;
        }
    }
    assert!((tot - 1.0).abs() < 1e-12, "{tot}");
    // True means 5/8 and 3/4, variances 0.026042 and 0.0375: 5 standard errors sqrt(var/N).
    for (got, want, var) in [(m0, 0.625, 0.026042), (m1, 0.75, 0.0375)] {
        let se = (var / n as f64).sqrt();
        assert!((got - want).abs() < 5.0 * se, "{got} vs {want} ({rep})");
    }
    for (got, want) in [(s0 - m0 * m0, 0.026042), (s1 - m1 * m1, 0.0375)] {
        // The variance of a sample variance is about 2 var^2 / N for these light tails.
        assert!(
            (got - want).abs() < 5.0 * want * (2.0 / n as f64).sqrt(),
            "{got} vs {want}"
        );
    }
    // The held-out log-likelihood is close to the true density's on fresh samples.
    let xt = product_samples(2000, 99);
    let truth: f64 = xt
        .chunks(2)
        .map(|p| (105.0 * p[0].powi(4) * (1.0 - p[0]).powi(2) * 3.0 * p[1] * p[1]).ln())
        .sum::<f64>()
        / 2000.0;
    let fitted = dens.mean_log_likelihood(&xt).unwrap();
    assert!(fitted > truth - 0.05, "{fitted} vs {truth}");
}

#[test]
fn discrete_axis_acts_as_a_categorical_variable_in_density_fits() {
    // Category c with probabilities (0.2, 0.5, 0.3), x uniform on [0, 1], independent.
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let n = 3000;
    let mut x = Vec::new();
    let mut counts = [0usize; 3];
    for _ in 0..n {
        let u: f64 = rng.random();
        let c = if u < 0.2 {
            0
        } else if u < 0.7 {
            1
        } else {
            2
        };
        x.push(c as f64);
        x.push(rng.random::<f64>());
    }
    let dom = Domain::new(vec![
        Axis::discrete(3).unwrap(),
        Axis::basis(BasisKind::Legendre, 0.0, 1.0, 3).unwrap(),
    ])
    .unwrap();
    let p = FitParams::default().max_rank(1).validation(0.0);
    let (m, _) = fit_density(&dom, &x, &p, None).unwrap();
    for r in x.chunks(2) {
        counts[r[0] as usize] += 1;
    }
    // The marginal of the category: int F^2(c, x) dx. For a rank-1 model the maximum
    // likelihood category probabilities are the empirical frequencies exactly.
    let marg = Density::from_model(m.clone()).unwrap();
    for (c, &count) in counts.iter().enumerate() {
        let cond = m.condition_idx(&[(0, c)]).unwrap();
        let pc = cond.squared_integral().unwrap() / marg.normalizer();
        let freq = count as f64 / n as f64;
        assert!((pc - freq).abs() < 1e-6, "category {c}: {pc} vs {freq}");
    }
}

#[test]
fn exact_sampling_matches_the_density_moments_and_is_deterministic() {
    // A fitted-like density on [Discrete(2), B-spline, Fourier]: a random rank-2 TT.
    let dom = Domain::new(vec![
        Axis::discrete(2).unwrap(),
        Axis::basis(BasisKind::BSpline { degree: 2 }, 0.0, 1.0, 5).unwrap(),
        Axis::basis(BasisKind::Fourier, -1.0, 1.0, 5).unwrap(),
    ])
    .unwrap();
    let f = target(&dom, &[2, 2], 4);
    let dens = Density::from_model(f.clone()).unwrap();
    let n = 20000;
    let xs = dens.sample(n, 8).unwrap();
    assert_eq!(xs, dens.sample(n, 8).unwrap());
    // Category probabilities and the moments of x1, x2 by exact quadrature of p.
    let rule = |b: &crate::basis::Basis| {
        // 4 panels per span of 20 Gauss-Legendre points: exact for these pieces.
        let (t, w) = crate::domain::gauss_legendre(20);
        let panels = 4 * (b.len() + 1);
        let h = (b.hi() - b.lo()) / panels as f64;
        let mut out = Vec::new();
        for p in 0..panels {
            for (tq, wq) in t.iter().zip(&w) {
                out.push((b.lo() + p as f64 * h + 0.5 * h * (tq + 1.0), 0.5 * h * wq));
            }
        }
        out
    };
    let (b1, b2) = match (dom.axis(1), dom.axis(2)) {
        (Axis::Basis(a), Axis::Basis(b)) => (*a, *b),
        _ => unreachable!(),
    };
    let (r1, r2) = (rule(&b1), rule(&b2));
    let mut pts = Vec::new();
    let mut wts = Vec::new();
    for c in 0..2 {
        for &(u, wu) in &r1 {
            for &(v, wv) in &r2 {
                pts.extend([c as f64, u, v]);
                wts.push(wu * wv);
            }
        }
    }
    let p = dens.values(&pts).unwrap();
    let mass: f64 = p.iter().zip(&wts).map(|(a, b)| a * b).sum();
    assert!((mass - 1.0).abs() < 1e-10, "{mass}");
    let moment = |g: &dyn Fn(&[f64]) -> f64| -> f64 {
        pts.chunks(3)
            .zip(p.iter().zip(&wts))
            .map(|(x, (pv, w))| g(x) * pv * w)
            .sum()
    };
    let emp = |g: &dyn Fn(&[f64]) -> f64| -> f64 { xs.chunks(3).map(g).sum::<f64>() / n as f64 };
    type Stat<'a> = &'a dyn Fn(&[f64]) -> f64;
    let stats: [Stat; 4] = [&|x| x[0], &|x| x[1], &|x| x[2], &|x| x[1] * x[2]];
    for g in stats {
        let (want, got) = (moment(g), emp(g));
        let var = moment(&|x| g(x) * g(x)) - want * want;
        // 5 standard errors of a mean of n independent draws.
        assert!(
            (got - want).abs() < 5.0 * (var / n as f64).sqrt(),
            "{got} vs {want}"
        );
    }
}

#[test]
fn a_density_conditions_like_any_tt_distribution() {
    // p(x0, x1) = F^2 / Z on two basis axes; conditioning F on x0 = a gives the density
    // p(x1 | x0 = a) = F(a, x1)^2 / int F(a, t)^2 dt.
    let dom = Domain::new(vec![
        Axis::basis(BasisKind::Chebyshev, -1.0, 1.0, 5).unwrap(),
        Axis::basis(BasisKind::BSpline { degree: 3 }, 0.0, 2.0, 6).unwrap(),
    ])
    .unwrap();
    let f = target(&dom, &[3], 6);
    let a = 0.3;
    let cond = Density::from_model(f.condition(&[(0, a)]).unwrap()).unwrap();
    // The normalizer by a 3 x 40-point Gauss-Legendre rule per knot span (exact).
    let (t, w) = crate::domain::gauss_legendre(40);
    let mut z = 0.0;
    for span in 0..3 {
        for (tq, wq) in t.iter().zip(&w) {
            let u = span as f64 * 2.0 / 3.0 + (tq + 1.0) / 3.0;
            z += wq / 3.0 * f.eval_points(&[a, u]).unwrap()[0].powi(2);
        }
    }
    for u in [0.1, 0.77, 1.9] {
        let want = f.eval_points(&[a, u]).unwrap()[0].powi(2) / z;
        let got = cond.values(&[u]).unwrap()[0];
        assert!((got - want).abs() < 1e-12 * (1.0 + want), "{got} vs {want}");
    }
    // ...and its samples stay in the conditioned axis's bounds.
    assert!(cond
        .sample(100, 1)
        .unwrap()
        .iter()
        .all(|&v| (0.0..=2.0).contains(&v)));
}

/// The outlier problem of the robust-loss tests: `y = f(x)` in the span of a rank-2
/// Legendre model on `[-1, 1]^2`, with 5% of the 2000 rows shifted by +20; `(domain, x, y,
/// params, test points, f at them)`.
fn outlier_problem() -> (Domain, Vec<f64>, Vec<f64>, FitParams, Vec<f64>, Vec<f64>) {
    let dom = Domain::new(vec![
        Axis::basis(BasisKind::Legendre, -1.0, 1.0, 3).unwrap();
        2
    ])
    .unwrap();
    let x = points(&dom, 2000, 13);
    let f = |p: &[f64]| p[0] * p[1] + 0.5 * p[1] * p[1];
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let y: Vec<f64> = x
        .chunks(2)
        .map(|p| {
            f(p) + if rng.random::<f64>() < 0.05 {
                20.0
            } else {
                0.0
            }
        })
        .collect();
    let p = FitParams::default().max_rank(2).seed(1);
    let xt = points(&dom, 500, 14);
    let truth: Vec<f64> = xt.chunks(2).map(f).collect();
    (dom, x, y, p, xt, truth)
}

#[test]
fn a_robust_loss_resists_outliers_that_spoil_least_squares() {
    let (dom, x, y, p, xt, truth) = outlier_problem();
    let err = |m: &TtFunction| {
        let v = m.eval_points(&xt).unwrap();
        let e: f64 = v.iter().zip(&truth).map(|(a, b)| (a - b).powi(2)).sum();
        let t: f64 = truth.iter().map(|b| b * b).sum();
        (e / t).sqrt()
    };
    let (ls, _) = regress(&dom, &x, &y, &p).unwrap();
    let adam = AdamParams {
        loss: Loss::Huber(0.1),
        learning_rate: 1e-2,
        ..AdamParams::default()
    };
    let (rob, rep) = regress_loss(&dom, &x, &y, &p, &adam).unwrap();
    let (e_ls, e_rob) = (err(&ls), err(&rob));
    // Least squares absorbs the mean outlier shift (about 0.05 * 20 = 1, against an RMS
    // of f near 0.4); the Huber fit must be several times closer to f.
    assert!(e_ls > 1.0, "least squares {e_ls}");
    assert!(
        e_rob < e_ls / 5.0,
        "huber {e_rob} vs least squares {e_ls} ({rep})"
    );
    let again = regress_loss(&dom, &x, &y, &p, &adam).unwrap().0;
    assert_eq!(again.to_bytes(), rob.to_bytes());
}

#[test]
fn a_robust_fit_does_not_depend_on_the_targets_units() {
    // As above, with the default learning rate: Adam runs on y / rms(y), so the defaults
    // suffice, and scaling the targets (and the Huber threshold) by 1000 scales the model
    // and the losses (by 1000^2 for Huber) and nothing else.
    let (dom, x, y, p, xt, truth) = outlier_problem();
    let adam = |d: f64| AdamParams {
        loss: Loss::Huber(d),
        ..AdamParams::default()
    };
    let (m1, r1) = regress_loss(&dom, &x, &y, &p, &adam(0.1)).unwrap();
    let v1 = m1.eval_points(&xt).unwrap();
    let e: f64 = v1.iter().zip(&truth).map(|(a, b)| (a - b).powi(2)).sum();
    let t: f64 = truth.iter().map(|b| b * b).sum();
    // Least squares is off by more than 1 (relative) on these data (the test above).
    assert!(
        (e / t).sqrt() < 0.1,
        "huber at the defaults: {}",
        (e / t).sqrt()
    );
    let y1000: Vec<f64> = y.iter().map(|v| 1000.0 * v).collect();
    let (m2, r2) = regress_loss(&dom, &x, &y1000, &p, &adam(100.0)).unwrap();
    let v2 = m2.eval_points(&xt).unwrap();
    // The same arithmetic up to the rounding of y / s (one ulp per target) through the
    // least-squares start and the epochs: 1e-9 relative.
    for (a, b) in v1.iter().zip(&v2) {
        assert!(
            (1000.0 * a - b).abs() <= 1e-9 * (1.0 + b.abs()),
            "{a} vs {b}"
        );
    }
    assert_eq!(r1.sweeps, r2.sweeps);
    // The budget: `epochs`, or `ceil(min_steps / batches)` epochs where that is more (1600
    // training rows are 4 batches of 512; patience 10 cannot stop these runs).
    let budget = |epochs, min_steps| AdamParams {
        epochs,
        min_steps,
        ..adam(0.1)
    };
    let sweeps = |a: &AdamParams| regress_loss(&dom, &x, &y, &p, a).unwrap().1.sweeps;
    assert_eq!(sweeps(&budget(3, 0)), 3);
    assert_eq!(sweeps(&budget(3, 40)), 10);
    assert_eq!(sweeps(&budget(3, 8)), 3);
    assert!(
        (r2.validation / r1.validation - 1e6).abs() < 1e-3,
        "{} {}",
        r1.validation,
        r2.validation
    );
}

/// A smooth 4-D target that no low rank represents exactly, on a Legendre basis.
fn smooth_problem(n_samples: usize) -> (Domain, Vec<f64>, Vec<f64>) {
    let dom = Domain::new(vec![
        Axis::basis(BasisKind::Legendre, -1.0, 1.0, 6).unwrap();
        4
    ])
    .unwrap();
    let x = points(&dom, n_samples, 3);
    let y = x
        .chunks(4)
        .map(|p| (p[0] * p[1] + 0.5 * p[2]).sin() * (1.0 + p[3] * p[3]).recip())
        .collect();
    (dom, x, y)
}

fn max_rel_diff(a: &TtFunction, b: &TtFunction, x: &[f64]) -> f64 {
    let (u, v) = (a.eval_points(x).unwrap(), b.eval_points(x).unwrap());
    let scale = v.iter().fold(0.0f64, |m, t| m.max(t.abs()));
    u.iter()
        .zip(&v)
        .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()))
        / scale
}

#[test]
fn cached_sweeps_match_the_per_batch_normal_equations() {
    // Rank 5 from the start, so the inner local problems have 150 weights (CG under Auto).
    let (dom, x, y) = smooth_problem(4000);
    let base = FitParams::default()
        .max_rank(5)
        .initial_rank(5)
        .max_sweeps(2)
        .seed(9);
    let xt = points(&dom, 300, 4);
    let (slow, _) = als::regress_with(
        &dom,
        &x,
        &y,
        &base.clone().solver(LocalSolver::Normal),
        None,
        false,
    )
    .unwrap();
    let (fast, rep) = regress(&dom, &x, &y, &base.clone().solver(LocalSolver::Normal)).unwrap();
    assert_eq!(rep.local_iterations, 0);
    // The same normal equations summed in another order: rounding apart, the same model.
    let d = max_rel_diff(&fast, &slow, &xt);
    assert!(d < 1e-9, "cached exact solves differ by {d:e}");
    // CG run to a tiny residual solves the same local problems.
    let tight = LocalSolver::Cg {
        max_iters: 400,
        reduction: 1e-12,
    };
    let (cg, rep) = regress(&dom, &x, &y, &base.clone().solver(tight)).unwrap();
    assert!(rep.local_iterations > 0);
    let d = max_rel_diff(&cg, &slow, &xt);
    assert!(d < 1e-7, "tight CG differs from the exact solves by {d:e}");
    // The default CG (residual / 20 per local problem) converges to the exact sweeps'
    // fixed point: after 8 sweeps both are at the same training error (the validation error
    // of 150 weights on 3200 samples is noisier than that).
    let eight = base.max_sweeps(8).validation(0.0);
    let (_, rep_cg) = regress(&dom, &x, &y, &eight.clone().solver(LocalSolver::cg())).unwrap();
    let (_, rep_ex) = regress(&dom, &x, &y, &eight.clone().solver(LocalSolver::Normal)).unwrap();
    assert!(
        rep_cg.train < 1.05 * rep_ex.train,
        "CG {rep_cg} against exact {rep_ex}"
    );
    // One CG step per local problem (its length from the curvature alone, without the
    // residual update) is a descent method on the same problems: more sweeps, same point.
    let one = LocalSolver::Cg {
        max_iters: 1,
        reduction: 0.5,
    };
    let (_, rep_one) = regress(&dom, &x, &y, &eight.max_sweeps(40).solver(one)).unwrap();
    assert_eq!(rep_one.local_iterations, 40 * 7, "{rep_one}");
    assert!(
        rep_one.train < 1.05 * rep_ex.train,
        "one CG step per local problem {rep_one} against exact {rep_ex}"
    );
}

#[test]
fn auto_ends_cheap_solves_early_and_stops_at_the_full_solvers_accuracy() {
    // 150-weight inner problems: CG under Auto. Its early stage ends the well-conditioned
    // solves after their first step, so it spends fewer iterations than the full CG over
    // the same sweeps, and lands on the same fixed point.
    let (dom, x, y) = smooth_problem(4000);
    let base = FitParams::default()
        .max_rank(5)
        .initial_rank(5)
        .seed(9)
        .validation(0.0);
    let fixed = base.clone().max_sweeps(8).tolerance(0.0);
    let (_, auto) = regress(&dom, &x, &y, &fixed.clone().solver(LocalSolver::Auto)).unwrap();
    let (_, full) = regress(&dom, &x, &y, &fixed.clone().solver(LocalSolver::cg())).unwrap();
    let (_, exact) = regress(&dom, &x, &y, &fixed.solver(LocalSolver::Normal)).unwrap();
    assert!(
        auto.local_iterations < full.local_iterations,
        "auto {} against full CG {} iterations",
        auto.local_iterations,
        full.local_iterations
    );
    assert!(auto.train < 1.05 * exact.train, "{auto} against {exact}");
    // Left to stop by itself, Auto runs its last sweeps at full CG accuracy: its error is
    // the full solver's (both at the exact sweeps' fixed point, to 1%).
    let free = base.max_sweeps(1000).patience(2);
    let (_, auto) = regress(&dom, &x, &y, &free.clone().solver(LocalSolver::Auto)).unwrap();
    let (_, full) = regress(&dom, &x, &y, &free.solver(LocalSolver::cg())).unwrap();
    assert_eq!(auto.stop, FitStop::NoImprovement, "{auto}");
    assert!(auto.train < 1.01 * full.train, "{auto} against {full}");
}

#[test]
fn auto_judges_early_first_steps_on_a_row_sample_of_large_data() {
    // 530000 rows (518 blocks of 1024): Auto's early first CG steps are judged from every
    // eighth group of blocks. The fit is the same bytes with one and two threads, and over
    // the same sweeps it spends fewer CG iterations than full CG for the same error.
    use super::cache::cg::SAMPLED_FIRST_STEPS;
    use std::sync::atomic::Ordering;
    let (dom, x, y) = smooth_problem(530_000);
    let fixed = FitParams::default()
        .max_rank(5)
        .initial_rank(5)
        .seed(9)
        .validation(0.0)
        .max_sweeps(3)
        .tolerance(0.0);
    let before = SAMPLED_FIRST_STEPS.load(Ordering::Relaxed);
    let run = |threads, p: &FitParams| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| regress(&dom, &x, &y, p).unwrap())
    };
    let (one, auto) = run(1, &fixed);
    assert!(SAMPLED_FIRST_STEPS.load(Ordering::Relaxed) > before);
    let (two, _) = run(2, &fixed);
    assert_eq!(one.to_bytes(), two.to_bytes());
    let (_, full) = run(2, &fixed.clone().solver(LocalSolver::cg()));
    assert!(
        auto.local_iterations < full.local_iterations,
        "auto {} against full CG {} iterations",
        auto.local_iterations,
        full.local_iterations
    );
    // After three sweeps both are at the same error (6.043e-3 against 6.044e-3).
    assert!(auto.train < 1.01 * full.train, "{auto} against {full}");
}

#[test]
fn auto_keeps_full_cg_solves_on_ill_conditioned_local_problems() {
    // `sum_i x_i x_{i+1}` has TT rank 3 in a Legendre basis; fitted at rank 6 the local
    // problems are ill-conditioned (one CG step barely reduces the residual), where two
    // steps per solve converge far more slowly than full CG. Auto's ratio test keeps those
    // solves full, so after the same sweeps it is as far as full CG, not as a flat cap.
    let d = 6;
    let dom = Domain::new(vec![
        Axis::basis(BasisKind::Legendre, -1.0, 1.0, 8).unwrap();
        d
    ])
    .unwrap();
    let x = points(&dom, 6000, 7);
    let y: Vec<f64> = x
        .chunks(d)
        .map(|p| p.windows(2).map(|w| w[0] * w[1]).sum())
        .collect();
    let p = FitParams::default()
        .max_rank(6)
        .initial_rank(6)
        .seed(3)
        .validation(0.0)
        .tolerance(0.0)
        .max_sweeps(20);
    let run = |s: LocalSolver| regress(&dom, &x, &y, &p.clone().solver(s)).unwrap().1;
    let (auto, full) = (run(LocalSolver::Auto), run(LocalSolver::cg()));
    let two = run(LocalSolver::Cg {
        max_iters: 2,
        reduction: DEFAULT_CG_REDUCTION,
    });
    assert!(auto.train < 10.0 * full.train, "{auto} against {full}");
    assert!(
        two.train > 100.0 * full.train,
        "the flat cap {two} against {full}"
    );
}

#[test]
fn cg_recovers_a_function_in_the_span_to_machine_precision() {
    let dom = Domain::new(vec![
        Axis::basis(BasisKind::Legendre, -1.0, 2.0, 5).unwrap();
        4
    ])
    .unwrap();
    let f = target(&dom, &[3, 3, 3], 11);
    let x = points(&dom, 3000, 1);
    let y = f.eval_points(&x).unwrap();
    let p = FitParams::default()
        .max_rank(3)
        .ridge(0.0)
        .seed(5)
        .max_sweeps(100)
        .solver(LocalSolver::cg());
    let (g, rep) = regress(&dom, &x, &y, &p).unwrap();
    assert_eq!(rep.stop, FitStop::Converged, "{rep}");
    assert!(rep.validation < exact_tol(4), "{rep}");
    assert!(rep.local_iterations > 0);
    let xt = points(&dom, 200, 2);
    assert!(max_rel_diff(&g, &f, &xt) < 1e3 * exact_tol(4));
}

#[test]
fn cg_fits_are_the_same_bytes_with_one_and_two_threads() {
    let (dom, x, y) = smooth_problem(9000);
    let p = FitParams::default()
        .max_rank(4)
        .seed(42)
        .max_sweeps(3)
        .solver(LocalSolver::cg());
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| regress(&dom, &x, &y, &p).unwrap().0.to_bytes())
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn a_fit_releases_the_threads_scratch() {
    let (dom, x, y) = smooth_problem(3000);
    let p = FitParams::default()
        .max_rank(4)
        .max_sweeps(2)
        .solver(LocalSolver::Normal);
    // A pool of its own: no other test's fit runs on these threads.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let held = pool.install(|| {
        regress(&dom, &x, &y, &p).unwrap();
        cache::scratch_held()
    });
    assert_eq!(held, 0);
}

#[test]
fn the_kronecker_preconditioner_inverts_its_matrix() {
    let dims = [2usize, 3, 4];
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    // Random SPD factors F = B B^T + I.
    let spd = |w: usize, rng: &mut ChaCha8Rng| {
        let b: Vec<f64> = (0..w * w).map(|_| rng.random_range(-1.0..1.0)).collect();
        let mut f = vec![0.0; w * w];
        for i in 0..w {
            for j in 0..w {
                f[i + w * j] = (0..w).map(|l| b[i + w * l] * b[j + w * l]).sum::<f64>()
                    + if i == j { 1.0 } else { 0.0 };
            }
        }
        f
    };
    let fs: Vec<Vec<f64>> = dims.iter().map(|&w| spd(w, &mut rng)).collect();
    let (scale, lambda) = (0.7, 0.3);
    let pre = cache::Kron::new(&fs[0], &fs[1], &fs[2], dims, scale, lambda).unwrap();
    let [r0, n, r1] = dims;
    let p = r0 * n * r1;
    let idx = |a: usize, i: usize, b: usize| a + r0 * (i + n * b);
    // M v for a random v, then M^{-1} (M v) must give v back.
    let v: Vec<f64> = (0..p).map(|_| rng.random_range(-1.0..1.0)).collect();
    let mut mv = vec![0.0; p];
    for b in 0..r1 {
        for i in 0..n {
            for a in 0..r0 {
                let mut acc = lambda * v[idx(a, i, b)];
                for bb in 0..r1 {
                    for ii in 0..n {
                        for aa in 0..r0 {
                            acc += scale
                                * fs[0][a + r0 * aa]
                                * fs[1][i + n * ii]
                                * fs[2][b + r1 * bb]
                                * v[idx(aa, ii, bb)];
                        }
                    }
                }
                mv[idx(a, i, b)] = acc;
            }
        }
    }
    let back = pre.apply(&mv);
    for (u, w) in back.iter().zip(&v) {
        assert!((u - w).abs() < 1e-12, "{u} vs {w}");
    }
}

#[test]
fn the_density_design_cache_changes_no_byte_of_the_fit() {
    // A curved 3-D density (the cached design blocks and the per-pass ones feed the same
    // arithmetic), B-splines with the roughness penalty, ranks grown over the sweeps.
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let n = 1500;
    let mut x = Vec::with_capacity(3 * n);
    for _ in 0..n {
        let t: f64 = rng.random_range(-0.8..0.8);
        let u: f64 = rng.random_range(-0.1..0.1);
        x.extend([t, t * t - 0.3 + u, rng.random_range(-0.9..0.9) * t.abs()]);
    }
    let dom = Domain::new(vec![
        Axis::basis(
            BasisKind::BSpline { degree: 3 },
            -1.0,
            1.0,
            9
        )
        .unwrap();
        3
    ])
    .unwrap();
    let p = FitParams::default()
        .max_rank(4)
        .max_sweeps(8)
        .smoothness(1e-3)
        .seed(3);
    let (a, ra) = super::density::fit_density_with(&dom, &x, &p, None, true).unwrap();
    let (b, rb) = super::density::fit_density_with(&dom, &x, &p, None, false).unwrap();
    assert!(ra.history.len() >= 4 && ra.ranks.iter().any(|&r| r > 1));
    assert_eq!(ra.history.len(), rb.history.len());
    for (h, g) in ra.history.iter().zip(&rb.history) {
        assert_eq!(h.train.to_bits(), g.train.to_bits());
        assert_eq!(h.validation.to_bits(), g.validation.to_bits());
    }
    let pts = &x[..300];
    let (va, vb) = (a.eval_points(pts).unwrap(), b.eval_points(pts).unwrap());
    assert!(va.iter().zip(&vb).all(|(u, v)| u.to_bits() == v.to_bits()));
}

#[test]
#[allow(clippy::needless_range_loop)]
fn the_bond_gradient_is_the_brute_force_sum() {
    // M[(a, i), (j, c)] = sum_s L_a(s) phi_{k,i}(s) phi_{k+1,j}(s) R_c(s) / F(s) at both bonds
    // of a random 3-D TT (ranks 1, 2, 3, 1), against explicit contractions point by point.
    use super::local::{BatchWs, Featurizer};
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let dom = Domain::new(vec![
        Axis::basis(BasisKind::Legendre, 0.0, 1.0, 3).unwrap();
        3
    ])
    .unwrap();
    let ranks = [1, 2, 3, 1];
    let cores: Vec<Core> = (0..3)
        .map(|k| {
            let mut c = Core::zeros(ranks[k], 3, ranks[k + 1]);
            c.data
                .iter_mut()
                .for_each(|v| *v = rng.random_range(0.5..1.5));
            c
        })
        .collect();
    let n = 40;
    let x: Vec<f64> = (0..3 * n).map(|_| rng.random::<f64>()).collect();
    let rows: Vec<usize> = (0..n).collect();
    let feat = Featurizer::new(&dom, vec![None; 3]);
    let phi = |k: usize, s: usize| {
        let (mut out, mut tmp) = (vec![0.0; 3], vec![0.0; 3]);
        feat.eval(k, x[3 * s + k], &mut out, &mut tmp);
        out
    };
    // Row vector times core k at the point's features: the next left interface.
    let step = |l: &[f64], k: usize, s: usize| -> Vec<f64> {
        let c = &cores[k];
        let f = phi(k, s);
        (0..c.r1)
            .map(|b| {
                let mut t = 0.0;
                for i in 0..c.n {
                    for a in 0..c.r0 {
                        t += l[a] * f[i] * c.data[a + c.r0 * (i + c.n * b)];
                    }
                }
                t
            })
            .collect()
    };
    for k in 0..2 {
        let mut ws = BatchWs::default();
        ws.load(&feat, &x, &rows);
        let (r0, r2) = (ranks[k], ranks[k + 2]);
        let (rows_m, cols_m) = (r0 * 3, 3 * r2);
        let mut m = vec![0.0; rows_m * cols_m];
        ws.bond_gradient_into(&cores, k, &mut m);
        let mut want = vec![0.0; rows_m * cols_m];
        for s in 0..n {
            let mut l = vec![1.0];
            for j in 0..k {
                l = step(&l, j, s);
            }
            let mut full = l.clone();
            for j in k..3 {
                full = step(&full, j, s);
            }
            let f = full[0];
            // Right interface of core k + 1 (ones at the last core).
            let r: Vec<f64> = if k + 2 < 3 {
                let c = &cores[2];
                let p = phi(2, s);
                (0..c.r0)
                    .map(|a| (0..c.n).map(|i| c.data[a + c.r0 * i] * p[i]).sum())
                    .collect()
            } else {
                vec![1.0]
            };
            let (pk, pk1) = (phi(k, s), phi(k + 1, s));
            for a in 0..r0 {
                for i in 0..3 {
                    for j in 0..3 {
                        for c in 0..r2 {
                            want[a + r0 * i + rows_m * (j + 3 * c)] +=
                                l[a] * pk[i] * pk1[j] * r[c] / f;
                        }
                    }
                }
            }
        }
        for (g, w) in m.iter().zip(&want) {
            assert!(
                (g - w).abs() <= 1e-12 * w.abs().max(1.0),
                "bond {k}: {g} vs {w}"
            );
        }
    }
}
