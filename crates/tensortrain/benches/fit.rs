//! Benchmark of the ALS regression sweep (issue 11, thesis 2.10).
//!
//! `fit/als-sweep/d=10,n=4,r=10,N=...`: one full sweep (every core solved, left to right and
//! back: `2d - 1 = 19` local problems) of [`tensortrain::fit::regress`] at rank 10 from the
//! start (`initial_rank = max_rank = 10`), on `N` uniform samples of a smooth 10-D function in a
//! Legendre basis of 4 functions, no validation split. The rank caps of `n = 4` make the
//! ranks `1, 4, 10, ..., 10, 4, 1`, so the local problems have `P = r n r` = 16, 160, 400 (six
//! inner cores), 160, 16 weights. Each accumulates the Gram matrix `A^T A` (lower triangle,
//! `N P^2` flops) and `A^T y`; cores 0..8 are solved twice per sweep and core 9 once, so a
//! sweep costs `N (2 * 16^2 + 4 * 160^2 + 12 * 400^2 + 16^2) = 2.02e6 N` flops, the floor of
//! any exact local solve.
//!
//! `N` is 2 * 10^4 by default (criterion repeats the sweep ten times); set `TT_FIT_BENCH_N`
//! for another size (the 10^6 takes minutes per sweep on 2 cores: measure it once
//! with `tt fit --initial-rank 10 --max-rank 10 --max-sweeps 1 --validation 0`).
//!
//! Run `cargo bench -p tensortrain --bench fit`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::{Rng, SeedableRng};
use std::hint::black_box;
use std::time::Duration;
use tensortrain::basis::BasisKind;
use tensortrain::fit::{regress, FitParams};
use tensortrain::{Axis, Domain};

fn bench_sweep(c: &mut Criterion) {
    let (d, n, r) = (10, 4, 10);
    let count: usize = std::env::var("TT_FIT_BENCH_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20_000);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let x: Vec<f64> = (0..count * d)
        .map(|_| rng.random_range(-1.0..=1.0))
        .collect();
    let y: Vec<f64> = x
        .chunks(d)
        .map(|p| (p.iter().map(|v| v * v).sum::<f64>() / d as f64).exp() * (p[0] - p[9]).cos())
        .collect();
    let dom = Domain::new(vec![
        Axis::basis(BasisKind::Legendre, -1.0, 1.0, n)
            .expect("basis");
        d
    ])
    .expect("domain");
    let p = FitParams::default()
        .max_rank(r)
        .initial_rank(r)
        .max_sweeps(1)
        .validation(0.0)
        .batch(512);
    let mut g = c.benchmark_group("fit");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    g.bench_function(
        BenchmarkId::new("als-sweep", format!("d={d},n={n},r={r},N={count}")),
        |b| b.iter(|| black_box(regress(&dom, &x, &y, &p).expect("fit"))),
    );
    g.finish();
}

criterion_group!(benches, bench_sweep);
criterion_main!(benches);
