//! Ergodic control (thesis Table 3.1): one control step with and without TT, and the
//! pre-processing (cross + coefficients + weights), for K = 10 and Gaussian mixtures of
//! 2, 4 and 6 components of variance 0.005.
//!
//! `cargo bench -p tt-robotics --bench ergodic`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use robotics::ergodic::{
    fourier_coefficients, Basis, CoefficientParams, ErgodicController, ErgodicParams,
    NaiveController,
};
use std::hint::black_box;
use tensortrain::gmm::Gmm;

const K: usize = 10;

fn setup(d: usize, c: usize) -> (Gmm, Basis, CoefficientParams) {
    let g = Gmm::random_reference(d, c, 0.005, (0.2, 0.8), 1).unwrap();
    let basis = Basis::cube(d, 0.0, 1.0, K).unwrap();
    let mut p = CoefficientParams::for_basis(K);
    p.cross = p.cross.tolerance(1e-3);
    p.round_tol = 1e-3;
    (g, basis, p)
}

fn step(c: &mut Criterion) {
    let mut group = c.benchmark_group("ergodic_step");
    for &d in &[2usize, 4, 6, 8, 10] {
        for &comps in &[2usize, 6] {
            let (g, basis, p) = setup(d, comps);
            let (coeffs, _) = fourier_coefficients(&g, &basis, &p).unwrap();
            let params = ErgodicParams::default();
            let mut ctl = ErgodicController::new(&coeffs, &params).unwrap();
            let mut x = vec![0.5; d];
            let mut u = vec![0.0; d];
            for _ in 0..200 {
                ctl.step(&x, &mut u).unwrap();
                ctl.advance(&mut x, &u);
            }
            group.bench_function(
                BenchmarkId::new("tt", format!("d={d},K={K},c={comps}")),
                |b| {
                    b.iter(|| {
                        ctl.step(black_box(&x), &mut u).unwrap();
                        ctl.advance(&mut x, &u);
                    })
                },
            );
            if d <= 4 {
                let mut naive = NaiveController::from_coefficients(&coeffs, &params).unwrap();
                let mut y = vec![0.5; d];
                group.bench_function(
                    BenchmarkId::new("naive", format!("d={d},K={K},c={comps}")),
                    |b| {
                        b.iter(|| {
                            naive.step(black_box(&y), &mut u).unwrap();
                            naive.advance(&mut y, &u);
                        })
                    },
                );
            }
        }
    }
    group.finish();
}

fn preprocess(c: &mut Criterion) {
    let mut group = c.benchmark_group("ergodic_preprocess");
    group.sample_size(10);
    for &d in &[2usize, 6, 10] {
        for &comps in &[2usize, 4, 6] {
            let (g, basis, p) = setup(d, comps);
            group.bench_function(
                BenchmarkId::new("tt", format!("d={d},K={K},c={comps}")),
                |b| {
                    b.iter(|| {
                        let (coeffs, _) = fourier_coefficients(&g, &basis, &p).unwrap();
                        ErgodicController::new(&coeffs, &ErgodicParams::default()).unwrap()
                    })
                },
            );
        }
    }
    group.finish();
}

criterion_group!(benches, step, preprocess);
criterion_main!(benches);
