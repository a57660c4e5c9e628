use super::stats::Stats;
use super::*;
use crate::Error;
use tensortrain::func::{BatchFn, PointFn};
use tensortrain::gmm::Gmm;

fn unit(d: usize, k: usize) -> Basis {
    Basis::cube(d, 0.0, 1.0, k).unwrap()
}

fn tight(k: usize) -> CoefficientParams {
    let mut p = CoefficientParams::for_basis(k);
    p.cross = p.cross.tolerance(1e-11);
    p.round_tol = 1e-13;
    p
}

/// A mixture of full-covariance Gaussians well inside the unit box (means in [0.35, 0.65],
/// standard deviations <= 0.06: every face at least 5.8 sigma away, tails below 4e-9).
fn inner_mixture(d: usize) -> (Vec<f64>, Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let w = vec![0.3, 0.7];
    let means = vec![
        (0..d).map(|i| 0.35 + 0.05 * i as f64).collect::<Vec<_>>(),
        (0..d).map(|i| 0.65 - 0.04 * i as f64).collect(),
    ];
    let mut covs = Vec::new();
    for m in 0..2 {
        let mut c = vec![0.0; d * d];
        for a in 0..d {
            for b in 0..d {
                c[a * d + b] = if a == b {
                    0.0025 + 0.0005 * m as f64
                } else {
                    0.0008 * (if m == 0 { 1.0 } else { -1.0 })
                };
            }
        }
        covs.push(c);
    }
    (w, means, covs)
}

fn gmm_of(w: &[f64], means: &[Vec<f64>], covs: &[Vec<f64>]) -> Gmm {
    Gmm::full(w.to_vec(), means.to_vec(), covs.to_vec()).unwrap()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}
fn max_abs(a: &[f64]) -> f64 {
    a.iter().fold(0.0, |m, x| m.max(x.abs()))
}
/// The Frobenius norm of `a - b`.
fn frobenius_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}
fn frobenius(a: &[f64]) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[test]
fn basis_is_orthonormal_and_derivative_matches() {
    let b = Basis::new(vec![-1.0], vec![2.0], 7).unwrap();
    let dom = quadrature_domain(&b, 32).unwrap();
    let (x, w) = (dom.axis(0).nodes(), dom.axis(0).weights());
    let mut v = vec![0.0; 7];
    let mut gram = vec![0.0; 49];
    for (xj, wj) in x.iter().zip(&w) {
        b.eval_into(0, *xj, &mut v);
        for k in 0..7 {
            for l in 0..7 {
                gram[k * 7 + l] += wj * v[k] * v[l];
            }
        }
    }
    for k in 0..7 {
        for l in 0..7 {
            let want = if k == l { 1.0 } else { 0.0 };
            assert!((gram[k * 7 + l] - want).abs() < 1e-12, "gram {k} {l}");
        }
    }
    let (mut val, mut der, mut vp, mut vm) =
        (vec![0.0; 7], vec![0.0; 7], vec![0.0; 7], vec![0.0; 7]);
    let h = 1e-6;
    b.eval_with_derivative(0, 0.3, &mut val, &mut der);
    b.eval_into(0, 0.3 + h, &mut vp);
    b.eval_into(0, 0.3 - h, &mut vm);
    b.eval_into(0, 0.3, &mut v);
    for k in 0..7 {
        assert!((val[k] - v[k]).abs() < 1e-14);
        // Central difference error ~ h^2 f''' + eps / h.
        assert!(
            (der[k] - (vp[k] - vm[k]) / (2.0 * h)).abs() < 1e-7,
            "derivative {k}"
        );
    }
}

#[test]
fn tt_coefficients_equal_full_quadrature_up_to_d4() {
    for d in 1..=4 {
        let k = 5;
        let nodes = 12;
        let (w, m, c) = inner_mixture(d);
        let g = gmm_of(&w, &m, &c);
        let basis = unit(d, k);
        let mut p = tight(k);
        p.nodes = nodes;
        let (tt, rep) = fourier_coefficients(&g, &basis, &p).unwrap();
        let dense = dense_coefficients(&g, &basis, nodes).unwrap();
        let full = tt.tt().full().unwrap();
        // Same quadrature: only the cross error (1e-11 relative) separates them.
        let err = max_abs_diff(&full, &dense);
        assert!(
            err < 1e-8 * max_abs(&dense),
            "d={d}: {err}, ranks {:?}",
            rep.grid_ranks
        );
    }
}

#[test]
fn gmm_coefficients_match_closed_form() {
    for d in 2..=3 {
        let (w, m, c) = inner_mixture(d);
        let g = gmm_of(&w, &m, &c);
        let basis = unit(d, 8);
        // sigma = 0.05 needs more nodes than the default 4 K for 1e-6 quadrature accuracy.
        let mut p = tight(8);
        p.nodes = 64;
        let (tt, _) = fourier_coefficients(&g, &basis, &p).unwrap();
        let mp = MixtureParams {
            weights: &w,
            means: &m,
            covariances: &c,
        };
        let closed = gmm_coefficients_dense(&basis, &mp).unwrap();
        let full = tt.tt().full().unwrap();
        // Mass outside the box below 2 d Q(5.8) ~ 4e-8, quadrature error ~1e-12.
        let err = max_abs_diff(&full, &closed);
        assert!(err < 1e-6 * max_abs(&closed), "d={d}: {err}");
    }
    // Diagonal covariances: the rank-C TT closed form.
    let d = 4;
    let (w, m, mut c) = inner_mixture(d);
    for cv in &mut c {
        for a in 0..d {
            for b in 0..d {
                if a != b {
                    cv[a * d + b] = 0.0;
                }
            }
        }
    }
    let basis = unit(d, 6);
    let mp = MixtureParams {
        weights: &w,
        means: &m,
        covariances: &c,
    };
    let diag = gmm_coefficients_diagonal(&basis, &mp).unwrap();
    assert!(diag.tt().max_rank() <= 2);
    let dense = gmm_coefficients_dense(&basis, &mp).unwrap();
    let err = max_abs_diff(&diag.tt().full().unwrap(), &dense);
    assert!(err < 1e-12 * max_abs(&dense), "diagonal: {err}");
}

#[test]
fn weights_tt_is_low_rank_and_accurate() {
    for &(d, k) in &[(2, 10), (3, 8), (4, 6)] {
        let basis = unit(d, k);
        let tol = 1e-3;
        let tt = weights_tt(d, k, tol).unwrap();
        let dense = weights_dense(&basis).unwrap();
        let full = tt.full().unwrap();
        let (err, nrm) = (frobenius_dist(&full, &dense), frobenius(&dense));
        // Rounding to tol on top of a cross at tol / 10.
        assert!(err <= 1.2 * tol * nrm, "d={d}: {err} vs {}", tol * nrm);
        assert!(tt.max_rank() <= 6, "d={d}: ranks {:?}", tt.ranks());
    }
    assert_eq!(weight(&[0, 0, 0]), 1.0);
    assert!((weight(&[1, 2]) - 6f64.powf(-1.5)).abs() < 1e-15);
}

#[test]
fn stats_rounding_is_exact_at_full_rank_and_matches_dense_sum() {
    let (d, k) = (3, 5);
    let basis = unit(d, k);
    let mut s = Stats::new(d, k, 25, 7, 1e-13, vec![1.0; d * k]);
    let mut dense = vec![0.0; k * k * k];
    let mut phi = vec![0.0; d * k];
    let mut x = [0.1, 0.5, 0.9];
    for t in 0..60 {
        for i in 0..d {
            x[i] = (x[i] + 0.137 * (i + 1) as f64).fract();
            basis.eval_into(i, x[i], &mut phi[i * k..(i + 1) * k]);
        }
        if s.full() {
            s.round();
        }
        s.append(&phi);
        for a in 0..k {
            for b in 0..k {
                for c in 0..k {
                    dense[(a * k + b) * k + c] += phi[a] * phi[k + b] * phi[2 * k + c];
                }
            }
        }
        if t % 7 == 6 {
            s.round();
            assert!(
                s.ranks()[1] <= k && s.ranks()[2] <= k,
                "ranks {:?}",
                s.ranks()
            );
        }
    }
    let avg = s.average().full().unwrap();
    let want: Vec<f64> = dense.iter().map(|v| v / 60.0).collect();
    let err = max_abs_diff(&avg, &want);
    // Gram rounding drops directions below 5e-7 of the largest (see stats.rs).
    assert!(err < 1e-6 * max_abs(&want), "{err}");
}

#[test]
fn stats_rounding_meets_tolerance_with_a_cap() {
    // d = 4, K = 6: bond 2 can reach rank 36; rounding to tol must stay within tol ||S||
    // (up to the Gram route's accuracy) whenever the cap does not bind.
    let (d, k) = (4, 6);
    let basis = unit(d, k);
    let tol = 1e-3;
    let mut s = Stats::new(d, k, 40, 10, tol, vec![1.0; d * k]);
    let mut dense = vec![0.0; k.pow(4)];
    let mut phi = vec![0.0; d * k];
    for t in 0..30 {
        for i in 0..d {
            let x = (0.3 + 0.071 * (t * (i + 2)) as f64).fract();
            basis.eval_into(i, x, &mut phi[i * k..(i + 1) * k]);
        }
        s.append(&phi);
        let mut q = 0;
        for a in 0..k {
            for b in 0..k {
                for c in 0..k {
                    for e in 0..k {
                        dense[q] += phi[a] * phi[k + b] * phi[2 * k + c] * phi[3 * k + e];
                        q += 1;
                    }
                }
            }
        }
    }
    s.round();
    let got = s.average().full().unwrap();
    let want: Vec<f64> = dense.iter().map(|v| v / 30.0).collect();
    let (err, nrm) = (frobenius_dist(&got, &want), frobenius(&want));
    assert!(err <= 1.01 * tol * nrm, "{err} vs {}", tol * nrm);
}

fn exact_params(max_rank: usize) -> ErgodicParams {
    ErgodicParams {
        u_max: 1.0,
        dt: 0.01,
        max_rank,
        round_period: 5,
        round_tol: 1e-12,
        weights_tol: 1e-10,
        dynamics: Dynamics::FirstOrder,
    }
}

#[test]
fn tt_commands_equal_naive_commands() {
    for d in 2..=3 {
        let k = 6;
        let (w, m, c) = inner_mixture(d);
        let g = gmm_of(&w, &m, &c);
        let basis = unit(d, k);
        let (coeffs, _) = fourier_coefficients(&g, &basis, &tight(k)).unwrap();
        // Rank cap K = the largest bond rank in d <= 3: rounding is exact.
        let p = exact_params(k);
        let mut tt = ErgodicController::new(&coeffs, &p).unwrap();
        let mut naive = NaiveController::from_coefficients(&coeffs, &p).unwrap();
        let mut x: Vec<f64> = (0..d).map(|i| 0.2 + 0.1 * i as f64).collect();
        let (mut u1, mut u2) = (vec![0.0; d], vec![0.0; d]);
        let mut bmax: f64 = 0.0;
        for t in 0..400 {
            tt.step(&x, &mut u1).unwrap();
            naive.step(&x, &mut u2).unwrap();
            let gn = naive.gradient();
            let bn = gn.iter().map(|v| v * v).sum::<f64>().sqrt();
            // b is a difference of two terms of the size of the largest |b| seen; the errors
            // scale with those terms, not with |b| where they nearly cancel.
            bmax = bmax.max(bn);
            let scale = bmax;
            let err = max_abs_diff(tt.gradient(), gn);
            // Errors: weights at 1e-10, coefficient rounding at 1e-13, and the Gram rounding
            // of W (relative 1e-6 per bond, see stats.rs), amplified in b by cancellation
            // between W and c.
            assert!(err <= 1e-4 * scale, "d={d} t={t}: {err} vs |b| {scale}");
            if bn > 0.01 * bmax {
                assert!(max_abs_diff(&u1, &u2) < 1e-3, "d={d} t={t}: {u1:?} {u2:?}");
            }
            naive.advance(&mut x, &u2);
        }
        let (m1, m2) = (tt.metric(), naive.metric());
        assert!((m1 - m2).abs() <= 1e-5 * m2, "metric {m1} vs {m2}");
    }
}

fn gmm2d() -> (Gmm, Coefficients) {
    let g = Gmm::isotropic(vec![0.4, 0.6], vec![vec![0.3, 0.35], vec![0.7, 0.6]], 0.01).unwrap();
    let basis = unit(2, 10);
    let (c, _) = fourier_coefficients(&g, &basis, &CoefficientParams::for_basis(10)).unwrap();
    (g, c)
}

#[test]
fn metric_decreases_toward_zero_and_statistics_approach_the_density() {
    let (_, coeffs) = gmm2d();
    let mut ctl = ErgodicController::new(&coeffs, &ErgodicParams::default()).unwrap();
    let traj = ctl.simulate_with(&[0.5, 0.9], 20_000, 500).unwrap();
    let first = traj.metric[0];
    let last = *traj.metric.last().unwrap();
    assert!(last < 0.02 * first, "metric {first} -> {last}");
    // Decreasing over time (on a coarse scale: the metric oscillates locally).
    let q = traj.metric.len() / 4;
    assert!(traj.metric[3 * q] < traj.metric[q]);
    // Low-order coefficients of W match those of P.
    let w = ctl.statistics().full().unwrap();
    let c = coeffs.tt().full().unwrap();
    for a in 0..3 {
        for b in 0..3 {
            let q = a * 10 + b;
            assert!(
                (w[q] - c[q]).abs() < 0.05 * c[0].abs(),
                "k=({a},{b}): {} vs {}",
                w[q],
                c[q]
            );
        }
    }
    for t in 0..traj.len() {
        let s = traj.state(t);
        assert!(s.iter().all(|v| (0.0..=1.0).contains(v)));
    }
}

#[test]
fn second_order_dynamics_cover_and_stay_inside() {
    let (_, coeffs) = gmm2d();
    let p = ErgodicParams {
        u_max: 20.0,
        dynamics: Dynamics::SecondOrder { damping: 20.0 },
        ..ErgodicParams::default()
    };
    let mut ctl = ErgodicController::new(&coeffs, &p).unwrap();
    let traj = ctl
        .simulate_with(&[0.5, 0.5, 0.0, 0.0], 20_000, 500)
        .unwrap();
    assert!(
        traj.metric.last().unwrap() < &(0.05 * traj.metric[0]),
        "{:?}",
        traj.metric
    );
    for t in 0..traj.len() {
        assert!(traj.state(t)[..2].iter().all(|v| (0.0..=1.0).contains(v)));
    }
}

/// The coefficients (a TT-cross over a parallel batch evaluation of the density) and a run
/// give the same bytes in rayon pools of 1 and 2 threads.
#[test]
fn runs_are_deterministic() {
    let run = || {
        let (_, coeffs) = gmm2d();
        let mut ctl = ErgodicController::new(&coeffs, &ErgodicParams::default()).unwrap();
        let traj = ctl.simulate(&[0.1, 0.2], 500).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
        (
            bits(coeffs.tt().data()),
            bits(&traj.states),
            bits(&traj.metric),
        )
    };
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    assert_eq!(pool(1).install(run), pool(2).install(run));
}

#[test]
fn bad_input_is_an_error() {
    let basis = unit(2, 6);
    let p = CoefficientParams::for_basis(6);
    // Negative somewhere, or zero everywhere: not a density.
    let neg = PointFn::new(2, |x: &[f64]| x[0] - 0.5);
    let zero = PointFn::new(2, |_: &[f64]| 0.0);
    for f in [&neg as &dyn BatchFn, &zero] {
        let e = fourier_coefficients(f, &basis, &p).unwrap_err();
        assert!(
            matches!(
                e,
                Error::InvalidParam {
                    name: "density",
                    ..
                }
            ),
            "{e}"
        );
    }
    let nan = PointFn::new(2, |x: &[f64]| if x[0] > 0.5 { f64::NAN } else { 1.0 });
    assert!(fourier_coefficients(&nan, &basis, &p).is_err());
    let wrong_dim = PointFn::new(3, |_: &[f64]| 1.0);
    assert!(matches!(
        fourier_coefficients(&wrong_dim, &basis, &p),
        Err(Error::Shape(_))
    ));

    // Bad boxes and sizes, refused by name: (d, lo, hi, K).
    for (d, lo, hi, k, name) in [
        (0, 0.0, 1.0, 6, "dim"),
        (16, 0.0, 1.0, 6, "dim"),
        (2, 0.0, 1.0, 1, "basis"),
        (2, 0.0, 1.0, 65, "basis"),
        (2, 1.0, 1.0, 6, "bounds"),
        (2, 0.0, f64::NAN, 6, "bounds"),
    ] {
        match Basis::cube(d, lo, hi, k) {
            Err(Error::InvalidParam { name: got, .. }) => {
                assert_eq!(got, name, "{d} {lo} {hi} {k}")
            }
            other => panic!("{d} {lo} {hi} {k}: {other:?}"),
        }
    }
    assert!(Basis::cube(15, 0.0, 1.0, 6).is_ok());
    assert!(weights_tt(16, 10, 1e-3).is_err());

    let (_, coeffs) = gmm2d();
    let mut ctl = ErgodicController::new(&coeffs, &ErgodicParams::default()).unwrap();
    let mut u = [0.0; 2];
    assert!(matches!(
        ctl.step(&[0.5, 1.5], &mut u),
        Err(Error::InvalidParam { name: "state", .. })
    ));
    assert!(matches!(
        ctl.step(&[0.5, f64::NAN], &mut u),
        Err(Error::InvalidParam { name: "state", .. })
    ));
    assert!(matches!(ctl.step(&[0.5], &mut u), Err(Error::Shape(_))));
    assert!(matches!(
        ctl.step(&[0.5, 0.5], &mut [0.0; 3]),
        Err(Error::Shape(_))
    ));
    assert_eq!(ctl.steps(), 0, "nothing is updated on error");
    // Each bad parameter is refused by name.
    let bad = |edit: fn(&mut ErgodicParams)| {
        let mut p = ErgodicParams::default();
        edit(&mut p);
        p
    };
    for (name, p) in [
        ("u_max", bad(|p| p.u_max = 0.0)),
        ("dt", bad(|p| p.dt = f64::INFINITY)),
        ("dt", bad(|p| p.dt = 0.6)),
        ("max_rank", bad(|p| p.max_rank = 0)),
        ("round_period", bad(|p| p.round_period = 0)),
        ("round_tol", bad(|p| p.round_tol = 1.0)),
        ("weights_tol", bad(|p| p.weights_tol = 0.0)),
        (
            "damping",
            bad(|p| p.dynamics = Dynamics::SecondOrder { damping: -1.0 }),
        ),
    ] {
        match ErgodicController::new(&coeffs, &p) {
            Err(Error::InvalidParam { name: got, .. }) => assert_eq!(got, name, "{p:?}"),
            other => panic!("{p:?}: {other:?}"),
        }
    }
}

#[test]
fn public_types_are_send_sync() {
    fn check<T: Send + Sync>() {}
    check::<ErgodicController>();
    check::<NaiveController>();
    check::<Coefficients>();
    check::<Basis>();
}

#[test]
fn metric_decreases_in_6d_with_the_default_rank_cap() {
    // Regression: unweighted rounding of W(t) at rank 12 let the 6-D metric grow.
    let d = 6;
    let g = Gmm::random_reference(d, 4, 0.005, (0.2, 0.8), 0).unwrap();
    let basis = unit(d, 8);
    let (c, _) = fourier_coefficients(&g, &basis, &CoefficientParams::for_basis(8)).unwrap();
    let mut ctl = ErgodicController::new(&c, &ErgodicParams::default()).unwrap();
    let traj = ctl.simulate_with(&[0.5; 6], 8000, 1000).unwrap();
    let (first, last) = (traj.metric[0], *traj.metric.last().unwrap());
    assert!(last < 0.2 * first, "6-D metric {:?}", traj.metric);
}

/// Issue 10: the metric at t = 0 is that of `W = Phi(x(0))`. `simulate` records it first
/// whatever the number of steps and the recording interval (the first recorded sample used
/// to be taken after `steps / 200` steps), it equals the metric after the first step, and it
/// does not depend on what the controller has recorded since.
#[test]
fn issue10_metric_at_t0_does_not_depend_on_steps() {
    let (_, coeffs) = gmm2d();
    let start = [0.3, 0.7];
    let mut ctl = ErgodicController::new(&coeffs, &ErgodicParams::default()).unwrap();
    let short = ctl.simulate_with(&start, 10, 1).unwrap();
    ctl.reset();
    let long = ctl.simulate(&start, 4000).unwrap();
    assert_eq!((short.metric_steps[0], long.metric_steps[0]), (0, 0));
    assert_eq!(short.metric[0], long.metric[0]);
    assert_eq!(ctl.start_metric(&start).unwrap(), short.metric[0]);
    // After one step W holds Phi(x(0)) alone (scaled by D and back: a few ulps per entry of
    // the K^2 = 100 terms).
    assert_eq!(short.metric_steps[1], 1);
    let tol = 16.0 * f64::EPSILON * 100.0 * short.metric[0];
    assert!((short.metric[1] - short.metric[0]).abs() <= tol);
    // The old "start" (the sample after 4000 / 200 steps) is another number.
    assert_eq!(long.metric_steps[1], 20);
    assert!(long.metric[1] < 0.9 * long.metric[0]);
    assert!(ctl.start_metric(&[0.3]).is_err());
}
