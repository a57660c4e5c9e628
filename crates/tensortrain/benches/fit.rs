//! Benchmark of the ALS regression sweep (issue 11, thesis 2.10).
//!
//! `fit/als-sweep-{cg,normal}/d=10,n=4,r=10,N=...`: one full fit of one sweep (every core
//! solved, left to right and back: `2d - 1 = 19` local problems, plus building the interface
//! cache and the training error) of [`tensortrain::fit::regress`] at rank 10 from the start
//! (`initial_rank = max_rank = 10`), on `N` uniform samples of a smooth 10-D function in a
//! Legendre basis of 4 functions, no validation split. The rank caps of `n = 4` make the ranks
//! `1, 4, 10, ..., 10, 4, 1`, so the local problems have `P = r n r` = 16, 160, 400 (six inner
//! cores), 160, 16 weights, `sum P = 5488` over the 19 solves.
//!
//! - `cg` (the default, [`LocalSolver::Auto`]: CG above 128 weights): a local problem costs
//!   one pass over the samples that moves the centre onto it and sums its gradient (two
//!   products, `4 N P` flops), one pass per CG iteration for `(A^T A) dir` (two products),
//!   except the last allowed iteration, which needs only `|A dir|^2` (one product): a sweep
//!   with one iteration per local problem costs `6 N sum P = 3.3e4 N` flops
//!   (`src/fit/cache/mod.rs`, "Passes per local problem").
//! - `normal` ([`LocalSolver::Normal`]): the exact normal equations, `N P^2` flops each for the
//!   lower triangle of `A^T A`: `N (2 * 16^2 + 4 * 160^2 + 12 * 400^2 + 16^2) = 2.02e6 N`.
//!
//! `N` is 2 * 10^4 by default (criterion repeats the fit ten times); set `TT_FIT_BENCH_N` for
//! another size (the 10^6: `TT_FIT_BENCH_N=1000000`, the `normal` case is then skipped
//! as it takes a minute per sweep; `examples/fit_sweep.rs` times single sweeps).
//!
//! Run `cargo bench -p tensortrain --bench fit`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::{Rng, SeedableRng};
use std::hint::black_box;
use std::time::Duration;
use tensortrain::basis::BasisKind;
use tensortrain::fit::{regress, FitParams, LocalSolver};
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
    let mut g = c.benchmark_group("fit");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    for (name, solver) in [("cg", LocalSolver::Auto), ("normal", LocalSolver::Normal)] {
        if solver == LocalSolver::Normal && count > 200_000 {
            continue;
        }
        let p = FitParams::default()
            .max_rank(r)
            .initial_rank(r)
            .max_sweeps(1)
            .validation(0.0)
            .solver(solver);
        g.bench_function(
            BenchmarkId::new(
                format!("als-sweep-{name}"),
                format!("d={d},n={n},r={r},N={count}"),
            ),
            |b| b.iter(|| black_box(regress(&dom, &x, &y, &p).expect("fit"))),
        );
    }
    g.finish();
}

criterion_group!(benches, bench_sweep);
criterion_main!(benches);
