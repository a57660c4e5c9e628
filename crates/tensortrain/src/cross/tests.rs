use super::*;
use crate::error::Error;
use crate::func::{FnBatch, IdxFn, PointFn};
use rand::{Rng, SeedableRng};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Relative error on an independent random test set (seed unrelated to the cross seed).
fn test_error(tt: &TensorTrain, f: &dyn TensorFn, m: usize, seed: u64) -> f64 {
    let modes = f.modes().to_vec();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_7e57);
    let idx: Vec<usize> = (0..m).flat_map(|_| modes.iter().map(|&n| rng.random_range(0..n)).collect::<Vec<_>>()).collect();
    let mut want = vec![0.0; m];
    f.eval_idx(&idx, &mut want).unwrap();
    let got = tt.try_eval_batch(&idx).unwrap();
    let num: f64 = want.iter().zip(&got).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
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
            let p = CrossParams::default().tolerance(1e-12).method(method).seed(d as u64);
            // Exact-rank fixtures: validation error at rounding level is the target.
            let tol = 1e3 * f64::EPSILON * d as f64;
            let rank1 = IdxFn::new(vec![n; d], |i: &[usize]| i.iter().map(|&v| 1.0 + 0.3 * grid(v, n)).product());
            let sum = IdxFn::new(vec![n; d], |i: &[usize]| i.iter().enumerate().map(|(k, &v)| (k as f64 + 1.0) * grid(v, n).powi(2) + grid(v, n)).sum());
            let sine = IdxFn::new(vec![n; d], |i: &[usize]| i.iter().map(|&v| grid(v, n)).sum::<f64>().sin() + 0.0);
            for (name, f, r) in [("rank1", &rank1 as &dyn TensorFn, 1usize), ("sum", &sum, 2), ("sin", &sine, 2)] {
                let (tt, rep) = cross(f, &p, None).unwrap_or_else(|e| panic!("{name}: {e}"));
                let err = test_error(&tt, f, 500, 1);
                assert!(err < tol, "{method:?} d={d} {name}: err {err:e} ({rep})");
                assert_eq!(tt.max_rank(), r, "{method:?} d={d} {name}: ranks {:?}", tt.ranks());
            }
        }
    }
}

/// 10-D Rosenbrock density on `[-2, 2]^10`.
fn rosenbrock_density(d: usize, n: usize) -> impl TensorFn {
    IdxFn::new(vec![n; d], move |i: &[usize]| {
        let x: Vec<f64> = i.iter().map(|&v| 2.0 * grid(v, n)).collect();
        let r: f64 = (0..d - 1).map(|k| 100.0 * (x[k + 1] - x[k] * x[k]).powi(2) + (1.0 - x[k]).powi(2)).sum();
        (-r / 1000.0).exp()
    })
}

fn sum_of_sines(d: usize, n: usize) -> impl TensorFn {
    IdxFn::new(vec![n; d], move |i: &[usize]| i.iter().enumerate().map(|(k, &v)| (std::f64::consts::PI * (1.0 + k as f64 * 0.1) * grid(v, n)).sin()).sum::<f64>() + 0.5)
}

fn gaussian_mixture(d: usize, n: usize, comps: usize, sigma: f64, seed: u64) -> impl TensorFn {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mus: Vec<Vec<f64>> = (0..comps).map(|_| (0..d).map(|_| rng.random::<f64>() - 0.5).collect()).collect();
    let ws: Vec<f64> = (0..comps).map(|c| 1.0 + c as f64 * 0.5).collect();
    IdxFn::new(vec![n; d], move |i: &[usize]| {
        mus.iter().zip(&ws).map(|(mu, w)| {
            let q: f64 = i.iter().zip(mu).map(|(&v, m)| (grid(v, n) - m).powi(2)).sum();
            w * (-q / (2.0 * sigma * sigma)).exp()
        }).sum()
    })
}

#[test]
#[ignore = "measurement: cargo test --release -p tensortrain measure_targets -- --ignored --nocapture"]
fn measure_targets() {
    let probs: Vec<(&str, Box<dyn TensorFn>, f64)> = vec![
        ("rosenbrock d=10 n=64", Box::new(rosenbrock_density(10, 64)), 1e-5),
        ("sum of sines d=10 n=64", Box::new(sum_of_sines(10, 64)), 1e-6),
        ("gauss mix d=30 n=32 k=5", Box::new(gaussian_mixture(30, 32, 5, 1.0, 3)), 1e-5),
    ];
    for (name, f, tol) in &probs {
        for method in methods() {
            let mut p = CrossParams::default().tolerance(*tol).method(method).max_evals(5_000_000);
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
