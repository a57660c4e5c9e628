use super::*;
use crate::error::Error;
use crate::func::{IdxFn, PointFn};
use rand::{Rng, SeedableRng};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Relative error on an independent random test set (seed unrelated to the cross seed).
fn test_error(tt: &TensorTrain, f: &dyn TensorFn, m: usize, seed: u64) -> f64 {
    let modes = f.modes().to_vec();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_7e57);
    let idx: Vec<usize> = (0..m)
        .flat_map(|_| {
            modes
                .iter()
                .map(|&n| rng.random_range(0..n))
                .collect::<Vec<_>>()
        })
        .collect();
    let mut want = vec![0.0; m];
    f.eval_idx(&idx, &mut want).unwrap();
    let got = tt.try_eval_batch(&idx).unwrap();
    let num: f64 = want
        .iter()
        .zip(&got)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt();
    let den: f64 = want.iter().map(|a| a * a).sum::<f64>().sqrt();
    num / den
}

fn grid(i: usize, n: usize) -> f64 {
    -1.0 + 2.0 * i as f64 / (n - 1) as f64
}

fn methods() -> [Method; 2] {
    [Method::TwoSite, Method::OneSite]
}

#[test]
fn exact_rank_fixtures() {
    for method in methods() {
        for d in [5usize, 10, 20] {
            let n = 8;
            let p = CrossParams::default()
                .tolerance(1e-12)
                .method(method)
                .seed(d as u64);
            // Exact-rank fixtures: validation error at rounding level is the target.
            let tol = 1e3 * f64::EPSILON * d as f64;
            let rank1 = IdxFn::new(vec![n; d], |i: &[usize]| {
                i.iter().map(|&v| 1.0 + 0.3 * grid(v, n)).product()
            });
            let sum = IdxFn::new(vec![n; d], |i: &[usize]| {
                i.iter()
                    .enumerate()
                    .map(|(k, &v)| (k as f64 + 1.0) * grid(v, n).powi(2) + grid(v, n))
                    .sum()
            });
            let sine = IdxFn::new(vec![n; d], |i: &[usize]| {
                i.iter().map(|&v| grid(v, n)).sum::<f64>().sin() + 0.0
            });
            for (name, f, r) in [
                ("rank1", &rank1 as &dyn TensorFn, 1usize),
                ("sum", &sum, 2),
                ("sin", &sine, 2),
            ] {
                let (tt, rep) = cross(f, &p, None).unwrap_or_else(|e| panic!("{name}: {e}"));
                let err = test_error(&tt, f, 500, 1);
                assert!(err < tol, "{method:?} d={d} {name}: err {err:e} ({rep})");
                assert_eq!(
                    tt.max_rank(),
                    r,
                    "{method:?} d={d} {name}: ranks {:?}",
                    tt.ranks()
                );
            }
        }
    }
}

/// 10-D Rosenbrock density on `[-2, 2]^10`.
fn rosenbrock_density(d: usize, n: usize) -> impl TensorFn {
    IdxFn::new(vec![n; d], move |i: &[usize]| {
        let x: Vec<f64> = i.iter().map(|&v| 2.0 * grid(v, n)).collect();
        let r: f64 = (0..d - 1)
            .map(|k| 100.0 * (x[k + 1] - x[k] * x[k]).powi(2) + (1.0 - x[k]).powi(2))
            .sum();
        (-r / 1000.0).exp()
    })
}

fn sum_of_sines(d: usize, n: usize) -> impl TensorFn {
    IdxFn::new(vec![n; d], move |i: &[usize]| {
        i.iter()
            .enumerate()
            .map(|(k, &v)| (std::f64::consts::PI * (1.0 + k as f64 * 0.1) * grid(v, n)).sin())
            .sum::<f64>()
            + 0.5
    })
}

fn gaussian_mixture(d: usize, n: usize, comps: usize, sigma: f64, seed: u64) -> impl TensorFn {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mus: Vec<Vec<f64>> = (0..comps)
        .map(|_| (0..d).map(|_| rng.random::<f64>() - 0.5).collect())
        .collect();
    let ws: Vec<f64> = (0..comps).map(|c| 1.0 + c as f64 * 0.5).collect();
    IdxFn::new(vec![n; d], move |i: &[usize]| {
        mus.iter()
            .zip(&ws)
            .map(|(mu, w)| {
                let q: f64 = i
                    .iter()
                    .zip(mu)
                    .map(|(&v, m)| (grid(v, n) - m).powi(2))
                    .sum();
                w * (-q / (2.0 * sigma * sigma)).exp()
            })
            .sum()
    })
}

#[test]
#[ignore = "measurement: cargo test --release -p tensortrain measure_targets -- --ignored --nocapture"]
fn measure_targets() {
    let probs: Vec<(&str, Box<dyn TensorFn>, f64)> = vec![
        (
            "rosenbrock d=10 n=64",
            Box::new(rosenbrock_density(10, 64)),
            1e-5,
        ),
        (
            "sum of sines d=10 n=64",
            Box::new(sum_of_sines(10, 64)),
            1e-6,
        ),
        (
            "gauss mix d=30 n=32 k=5",
            Box::new(gaussian_mixture(30, 32, 5, 1.0, 3)),
            1e-5,
        ),
    ];
    for (name, f, tol) in &probs {
        for method in methods() {
            let mut p = CrossParams::default()
                .tolerance(*tol)
                .method(method)
                .max_evals(5_000_000);
            if let Ok(v) = std::env::var("RANK_FACTOR") {
                p.rank_tolerance = Some(tol * v.parse::<f64>().unwrap());
            }
            if let Ok(v) = std::env::var("KICK") {
                p.kick_rank = v.parse().unwrap();
            }
            if method == Method::TwoSite && std::env::var("SKIP2").is_ok() {
                continue;
            }
            let (tt, rep) = cross(f.as_ref(), &p, None).unwrap();
            let err = test_error(&tt, f.as_ref(), 2000, 9);
            println!("{name:26} {method:?}: stop={:?} sweeps={} evals={} hits={} rmax={} val={:.2e} test={:.2e} s={:.3}",
                rep.stop, rep.sweeps, rep.evals, rep.cache_hits, tt.max_rank(), rep.validation_error, err, rep.seconds);
        }
    }
}

fn ackley(d: usize, n: usize) -> impl TensorFn {
    IdxFn::new(vec![n; d], move |i: &[usize]| {
        let x: Vec<f64> = i.iter().map(|&v| 2.0 * grid(v, n)).collect();
        let s2 = x.iter().map(|v| v * v).sum::<f64>() / d as f64;
        let sc = x
            .iter()
            .map(|v| (std::f64::consts::TAU * v).cos())
            .sum::<f64>()
            / d as f64;
        -20.0 * (-0.2 * s2.sqrt()).exp() - sc.exp() + 20.0 + std::f64::consts::E
    })
}

/// The validation set (256 points) estimates the error with a sampling spread of tens of
/// percent, so the independent test error is allowed twice the tolerance.
const TEST_SLACK: f64 = 2.0;

#[test]
fn reaches_tolerance_on_smooth_functions() {
    let cases: Vec<(&str, Box<dyn TensorFn>, f64)> = vec![
        (
            "rosenbrock 10-D",
            Box::new(rosenbrock_density(10, 32)),
            1e-5,
        ),
        (
            "gauss mix 10-D",
            Box::new(gaussian_mixture(10, 32, 5, 0.5, 1)),
            1e-6,
        ),
        (
            "gauss mix 30-D",
            Box::new(gaussian_mixture(30, 32, 5, 1.0, 2)),
            1e-5,
        ),
        ("ackley 10-D", Box::new(ackley(10, 32)), 1e-3),
    ];
    for (name, f, tol) in &cases {
        let p = CrossParams::default().tolerance(*tol).seed(5);
        let (tt, rep) = cross(f.as_ref(), &p, None).unwrap();
        let err = test_error(&tt, f.as_ref(), 1000, 17);
        assert_eq!(rep.stop, StopReason::Converged, "{name}: {rep}");
        assert!(err < TEST_SLACK * tol, "{name}: test error {err:e} ({rep})");
    }
}

#[test]
fn two_site_reaches_tolerance() {
    let f = rosenbrock_density(6, 16);
    let p = CrossParams::default()
        .tolerance(1e-6)
        .method(Method::TwoSite);
    let (tt, rep) = cross(&f, &p, None).unwrap();
    assert_eq!(rep.stop, StopReason::Converged, "{rep}");
    assert!(test_error(&tt, &f, 1000, 3) < TEST_SLACK * 1e-6);
}

fn rank2(d: usize, n: usize) -> impl TensorFn {
    IdxFn::new(vec![n; d], move |i: &[usize]| {
        i.iter().map(|&v| grid(v, n)).sum::<f64>().sin()
    })
}

#[test]
fn stop_converged() {
    let (_, rep) = cross(&rank2(6, 8), &CrossParams::default().tolerance(1e-10), None).unwrap();
    assert_eq!(rep.stop, StopReason::Converged);
    assert!(rep.validation_error <= 1e-10);
}

#[test]
fn stop_stalled() {
    // Exact rank 2: the TT stops changing at rounding level, far above this tolerance.
    let p = CrossParams::default().tolerance(1e-300).search_starts(0);
    let (_, rep) = cross(&rank2(6, 8), &p, None).unwrap();
    assert_eq!(rep.stop, StopReason::Stalled, "{rep}");
}

#[test]
fn stop_max_rank() {
    let p = CrossParams::default().tolerance(1e-12).max_rank(2);
    let (tt, rep) = cross(&ackley(6, 16), &p, None).unwrap();
    assert_eq!(rep.stop, StopReason::MaxRank, "{rep}");
    assert!(tt.max_rank() <= 2);
}

#[test]
fn stop_max_sweeps() {
    let p = CrossParams::default().tolerance(1e-12).max_sweeps(1);
    let (_, rep) = cross(&ackley(6, 16), &p, None).unwrap();
    assert_eq!((rep.stop, rep.sweeps), (StopReason::MaxSweeps, 1));
}

#[test]
fn stop_max_evals_returns_last_tt() {
    let p = CrossParams::default().tolerance(1e-12).max_evals(12_000);
    let f = ackley(6, 16);
    let (tt, rep) = cross(&f, &p, None).unwrap();
    assert_eq!(rep.stop, StopReason::MaxEvals, "{rep}");
    assert!(rep.evals <= 12_000);
    assert!(rep.sweeps >= 1, "a TT was built before the budget ran out");
    assert!(test_error(&tt, &f, 500, 1) < 0.1);
}

#[test]
fn stop_observer() {
    struct StopAt(usize, usize);
    impl Observer for StopAt {
        fn event(&mut self, ev: &CrossEvent<'_>) -> ControlFlow<()> {
            let CrossEvent::Sweep { sweep, .. } = ev else {
                return ControlFlow::Continue(());
            };
            self.1 += 1;
            if *sweep >= self.0 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        }
    }
    let mut obs = StopAt(2, 0);
    let p = CrossParams::default().tolerance(1e-12);
    let (_, rep) = cross(&ackley(6, 16), &p, Some(&mut obs)).unwrap();
    assert_eq!((rep.stop, rep.sweeps, obs.1), (StopReason::Observer, 2, 2));
}

#[test]
fn observer_sees_batches_and_can_stop_mid_sweep() {
    // Stops at the first batch event past 2000 evaluations, inside the first sweep.
    struct StopAfter {
        limit: usize,
        batches: usize,
        last_evals: usize,
    }
    impl Observer for StopAfter {
        fn event(&mut self, ev: &CrossEvent<'_>) -> ControlFlow<()> {
            match ev {
                CrossEvent::Batch {
                    evals, max_evals, ..
                } => {
                    assert!(*evals >= self.last_evals, "evaluations only grow");
                    assert_eq!(*max_evals, usize::MAX);
                    self.batches += 1;
                    self.last_evals = *evals;
                    if *evals > self.limit {
                        return ControlFlow::Break(());
                    }
                }
                CrossEvent::Sweep { .. } => panic!("no sweep should finish"),
            }
            ControlFlow::Continue(())
        }
    }
    let mut obs = StopAfter {
        limit: 2000,
        batches: 0,
        last_evals: 0,
    };
    let p = CrossParams::default().tolerance(1e-12);
    let (tt, rep) = cross(&ackley(8, 32), &p, Some(&mut obs)).unwrap();
    assert_eq!(rep.stop, StopReason::Observer, "{rep}");
    assert_eq!(rep.sweeps, 0);
    assert!(obs.batches >= 2);
    assert_eq!(
        rep.evals, obs.last_evals,
        "nothing evaluated after the stop"
    );
    assert_eq!(tt.max_rank(), 1, "no sweep finished: the zero TT");
}

#[test]
fn counts_every_evaluation_and_cache_hit() {
    let calls = AtomicUsize::new(0);
    let f = IdxFn::new(vec![10; 5], |i: &[usize]| {
        calls.fetch_add(1, Ordering::Relaxed);
        i.iter().map(|&v| v as f64).sum::<f64>().cos()
    });
    let mut c = Cached::new(&f);
    let mut out = [0.0; 2];
    assert!(c.eval(&[1, 2, 3, 4, 5, 1, 2, 3, 4, 5], &mut out).unwrap());
    assert!(c.eval(&[1, 2, 3, 4, 5, 0, 0, 0, 0, 0], &mut out).unwrap());
    assert_eq!(
        calls.load(Ordering::Relaxed),
        2,
        "the repeated index is evaluated once"
    );
    assert_eq!(
        c.stats(),
        crate::func::EvalStats {
            evals: 2,
            cache_hits: 2,
            evictions: 0
        }
    );
    calls.store(0, Ordering::Relaxed);
    let (_, rep) = cross(&f, &CrossParams::default().tolerance(1e-8), None).unwrap();
    assert_eq!(calls.load(Ordering::Relaxed), rep.evals);
    assert!(rep.cache_hits > 0);
}

#[test]
fn budget_stops_before_a_batch() {
    let f = IdxFn::new(vec![4; 2], |i: &[usize]| i[0] as f64);
    let mut c = Cached::with_budget(&f, 3);
    let mut out = [0.0; 4];
    assert!(!c.eval(&[0, 0, 0, 1, 1, 0, 1, 1], &mut out).unwrap());
    assert_eq!(c.stats().evals, 0);
    assert!(c.eval(&[0, 0, 0, 1, 1, 0], &mut out[..3]).unwrap());
    assert_eq!(c.remaining(), 0);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(32))]
    #[test]
    fn evals_never_exceed_budget(budget in 1usize..20_000, two in proptest::bool::ANY) {
        let calls = AtomicUsize::new(0);
        let f = IdxFn::new(vec![12; 6], |i: &[usize]| {
            calls.fetch_add(1, Ordering::Relaxed);
            let x: f64 = i.iter().map(|&v| grid(v, 12)).sum();
            (x * x).sin() + 1.0
        });
        let method = if two { Method::TwoSite } else { Method::OneSite };
        let p = CrossParams::default().tolerance(1e-12).max_evals(budget).method(method);
        let (tt, rep) = cross(&f, &p, None).unwrap();
        proptest::prop_assert!(rep.evals <= budget);
        proptest::prop_assert_eq!(rep.evals, calls.load(Ordering::Relaxed));
        proptest::prop_assert_eq!(tt.ndim(), 6);
    }
}

#[test]
fn non_finite_names_index_and_point() {
    let dom = Domain::uniform(3, 0.0, 1.0, 11).unwrap();
    let f = PointFn::new(3, |x: &[f64]| {
        if x[0] > 0.75 && x[2] < 0.25 {
            f64::NAN
        } else {
            x[0] + x[1]
        }
    });
    let err = cross_on_domain(&dom, &f, &CrossParams::default(), None).unwrap_err();
    match &err {
        Error::NonFinite { idx, x, value } => {
            assert!(value.is_nan());
            let x = x.as_ref().expect("point on a domain");
            assert_eq!(x, &dom.point(idx));
            assert!(x[0] > 0.75 && x[2] < 0.25);
        }
        e => panic!("wrong error {e}"),
    }
    assert!(err.to_string().contains("multi-index"));
}

fn bits(tt: &TensorTrain) -> Vec<u64> {
    crate::test_util::bits(tt.data())
}

#[test]
fn deterministic_with_and_without_threads() {
    for method in methods() {
        let f = gaussian_mixture(8, 16, 3, 0.5, 4);
        let p = CrossParams::default()
            .tolerance(1e-7)
            .seed(42)
            .method(method);
        let (a, ra) = crate::test_util::in_pool(1, || cross(&f, &p, None)).unwrap();
        let (b, _) = crate::test_util::in_pool(1, || cross(&f, &p, None)).unwrap();
        let (c, rc) = crate::test_util::in_pool(2, || cross(&f, &p, None)).unwrap();
        assert_eq!(bits(&a), bits(&b));
        assert_eq!(bits(&a), bits(&c));
        assert_eq!((ra.evals, ra.cache_hits), (rc.evals, rc.cache_hits));
        let (d, _) = cross(&f, &p.clone().seed(43), None).unwrap();
        assert_ne!(bits(&a), bits(&d), "the seed matters");
    }
}

#[test]
fn bad_params_are_named() {
    let calls = AtomicUsize::new(0);
    let f = IdxFn::new(vec![4; 3], |_: &[usize]| {
        calls.fetch_add(1, Ordering::Relaxed);
        1.0
    });
    let d = CrossParams::default();
    let cases: Vec<(CrossParams, &str)> = vec![
        (d.clone().tolerance(0.0), "tolerance"),
        (d.clone().tolerance(f64::NAN), "tolerance"),
        (d.clone().tolerance(f64::INFINITY), "tolerance"),
        (d.clone().max_rank(0), "max_rank"),
        (d.clone().max_sweeps(0), "max_sweeps"),
        (d.clone().max_evals(0), "max_evals"),
        (d.clone().validation_size(0), "validation_size"),
        (d.clone().init_pivots(vec![vec![0, 0]]), "init_pivots"),
        (d.clone().init_pivots(vec![vec![0, 4, 0]]), "init_pivots"),
        (d.clone().rank_tolerance(Some(-1.0)), "rank_tolerance"),
    ];
    for (p, want) in cases {
        match cross(&f, &p, None) {
            Err(Error::InvalidParam { name, reason }) => {
                assert_eq!(name, want);
                assert!(!reason.is_empty());
            }
            other => panic!("{want}: expected an error, got {:?}", other.map(|r| r.1)),
        }
    }
    assert_eq!(
        calls.load(Ordering::Relaxed),
        0,
        "validated before any evaluation"
    );
    let wide = IdxFn::new(vec![2; MAX_NDIM + 1], |_: &[usize]| 1.0);
    match cross(&wide, &d, None) {
        Err(Error::InvalidParam { name, .. }) => assert_eq!(name, "dim"),
        other => panic!(
            "expected an error for absurd d, got {:?}",
            other.map(|r| r.1)
        ),
    }
}

#[test]
fn init_pivots_are_used() {
    let f = rank2(5, 8);
    let p = CrossParams::default()
        .tolerance(1e-10)
        .init_pivots(vec![vec![1, 2, 3, 4, 5], vec![7, 7, 7, 7, 7]]);
    let (tt, rep) = cross(&f, &p, None).unwrap();
    assert_eq!(rep.stop, StopReason::Converged);
    assert!(test_error(&tt, &f, 300, 2) < 1e-10);
}

#[test]
fn global_search_finds_second_peak() {
    let (d, n) = (8, 64);
    let c1: Vec<usize> = vec![10; d];
    let c2: Vec<usize> = vec![50; d];
    let sigma = 0.2;
    let (a, b) = (c1.clone(), c2.clone());
    let f = IdxFn::new(vec![n; d], move |i: &[usize]| {
        let q = |c: &[usize]| {
            i.iter()
                .zip(c)
                .map(|(&v, &m)| (grid(v, n) - grid(m, n)).powi(2))
                .sum::<f64>()
        };
        (-q(&a) / (2.0 * sigma * sigma)).exp() + (-q(&b) / (2.0 * sigma * sigma)).exp()
    });
    let base = CrossParams::default()
        .tolerance(1e-6)
        .max_sweeps(8)
        .init_pivots(vec![c1.clone()]);
    let (plain, _) = cross(&f, &base.clone().search_starts(0), None).unwrap();
    assert!((plain.eval(&c1) - 1.0).abs() < 1e-6);
    assert!(
        plain.eval(&c2).abs() < 0.1,
        "plain cross should miss the far peak: {}",
        plain.eval(&c2)
    );
    // The default search settings must find it.
    let (found, rep) = cross(&f, &base, None).unwrap();
    assert!((found.eval(&c1) - 1.0).abs() < 1e-3, "{}", found.eval(&c1));
    assert!(
        (found.eval(&c2) - 1.0).abs() < 1e-3,
        "{} ({rep})",
        found.eval(&c2)
    );
}

#[test]
fn one_dimensional_and_tiny_modes() {
    let f = IdxFn::new(vec![7], |i: &[usize]| (i[0] as f64).exp());
    let (tt, rep) = cross(&f, &CrossParams::default().tolerance(1e-12), None).unwrap();
    assert_eq!(rep.stop, StopReason::Converged);
    assert!((tt.eval(&[6]) - 6f64.exp()).abs() < 1e-9);
    let g = IdxFn::new(vec![1, 2, 1, 3], |i: &[usize]| 1.0 + (i[1] * i[3]) as f64);
    let (tt, _) = cross(&g, &CrossParams::default().tolerance(1e-12), None).unwrap();
    assert!((tt.eval(&[0, 1, 0, 2]) - 3.0).abs() < 1e-12);
}

#[test]
fn public_types_are_send_sync() {
    fn check<T: Send + Sync>() {}
    check::<CrossParams>();
    check::<CrossReport>();
    check::<StopReason>();
}

mod warm;
