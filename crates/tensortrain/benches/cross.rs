//! Benchmarks of TT-cross.
//!
//! - `cross/d=..,n=..,r=..`: a Gaussian mixture of `r` isotropic components (sigma = 1, seeded
//!   centres in [-0.5, 0.5]^d) on a uniform `n`-point grid over [-1, 1]^d, exact TT rank <= r,
//!   to tolerance 1e-8 with the default method.
//! - `cross-method/...`: the same problem at d = 10, n = 32, r = 4 with each method.
//! - `cross-peer/...`: the three problems of the peer comparison (scripts/compare_peers.py):
//!   a 10-D Rosenbrock density, a 10-D sum of sines and a 30-D 5-component mixture.
//!
//! Run `cargo bench -p tensortrain --bench cross` (add `-- cross/` to filter).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::{Rng, SeedableRng};
use std::hint::black_box;
use std::time::Duration;
use tensortrain::cross::{cross_on_domain, CrossParams, Method};
use tensortrain::func::{BatchFn, PointFn};
use tensortrain::gmm::Gmm;
use tensortrain::Domain;

fn mixture(d: usize, r: usize, seed: u64) -> Gmm {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let means: Vec<Vec<f64>> = (0..r)
        .map(|_| (0..d).map(|_| rng.random_range(-0.5..0.5)).collect())
        .collect();
    let weights: Vec<f64> = (0..r).map(|_| rng.random_range(0.5..1.0)).collect();
    Gmm::isotropic(weights, means, 1.0).expect("valid mixture")
}

fn run(domain: &Domain, f: &dyn BatchFn, params: &CrossParams) -> usize {
    let (tt, rep) = cross_on_domain(domain, f, params, None).expect("cross runs");
    black_box(tt.max_rank()) + rep.evals
}

fn bench_grid(c: &mut Criterion) {
    let mut g = c.benchmark_group("cross");
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    for d in [10, 30] {
        for n in [32, 64] {
            for r in [2, 8] {
                let f = mixture(d, r, 3);
                let domain = Domain::uniform(d, -1.0, 1.0, n).expect("valid domain");
                let params = CrossParams::default().tolerance(1e-8);
                g.bench_function(
                    BenchmarkId::from_parameter(format!("d={d},n={n},r={r}")),
                    |b| b.iter(|| run(&domain, &f, &params)),
                );
            }
        }
    }
    g.finish();
}

fn bench_methods(c: &mut Criterion) {
    let mut g = c.benchmark_group("cross-method");
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    let f = mixture(10, 4, 5);
    let domain = Domain::uniform(10, -1.0, 1.0, 32).expect("valid domain");
    for (name, m) in [("one-site", Method::OneSite), ("two-site", Method::TwoSite)] {
        let params = CrossParams::default().tolerance(1e-8).method(m);
        g.bench_function(BenchmarkId::from_parameter(name), |b| {
            b.iter(|| run(&domain, &f, &params))
        });
    }
    g.finish();
}

fn bench_peer_problems(c: &mut Criterion) {
    let mut g = c.benchmark_group("cross-peer");
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    let rosen = PointFn::new(10, |x: &[f64]| {
        let r: f64 = (0..9)
            .map(|i| 100.0 * (x[i + 1] - x[i] * x[i]).powi(2) + (1.0 - x[i]).powi(2))
            .sum();
        (-r / 1000.0).exp()
    });
    let sines = PointFn::new(10, |x: &[f64]| {
        x.iter()
            .enumerate()
            .map(|(k, v)| ((k + 1) as f64 * v).sin())
            .sum()
    });
    let gmm = mixture(30, 5, 7);
    let pi = std::f64::consts::PI;
    let cases: [(&str, Domain, &dyn BatchFn, f64); 3] = [
        (
            "rosenbrock-density-10d",
            Domain::uniform(10, -2.0, 2.0, 64).unwrap(),
            &rosen,
            1e-4,
        ),
        (
            "sum-of-sines-10d",
            Domain::uniform(10, -pi, pi, 64).unwrap(),
            &sines,
            1e-6,
        ),
        (
            "gmm5-30d",
            Domain::uniform(30, -1.0, 1.0, 64).unwrap(),
            &gmm,
            1e-6,
        ),
    ];
    for (name, domain, f, tol) in cases.iter() {
        let params = CrossParams::default().tolerance(*tol);
        g.bench_function(BenchmarkId::from_parameter(name), |b| {
            b.iter(|| run(domain, *f, &params))
        });
    }
    g.finish();
}

criterion_group!(benches, bench_grid, bench_methods, bench_peer_problems);
criterion_main!(benches);
