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
