//! Benchmarks of TT sampling and batched conditioning.
//!
//! - `sample/{squared,linear}/d=30,n=64,r=20`: 10^4 exact samples of a `TensorTrain::random`
//!   TT (`2 N d n r^2` flops for the squared density: one `m x r` by `r x n r` product per
//!   chunk and axis); `sample/prioritized/...` the same with `alpha = 0.5`.
//! - `distribution/squared/d=30,n=64,r=20`: building the distribution (right orthogonalization).
//! - `condition_batch/{prefix,scattered}/d=10,n=50,r=60`: `ConditionedBatch::new` on 10^5
//!   rows of 3 fixed axes (axes 0,1,2 or 0,4,9; linear interpolation), then `eval` of one free
//!   multi-index per row.
//!
//! Run `cargo bench -p tensortrain --bench sample` (`-- sample/` to filter).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::{Rng, SeedableRng};
use std::hint::black_box;
use std::time::Duration;
use tensortrain::sample::{ConditionedBatch, SampleParams, TtDistribution};
use tensortrain::{Domain, Interp, TensorTrain};

fn bench_sample(c: &mut Criterion) {
    let (d, n, r, count) = (30, 64, 20, 10_000);
    let tt = TensorTrain::random(&vec![n; d], &vec![r; d - 1], 1).expect("valid shape");
    let id = format!("d={d},n={n},r={r}");
    let mut g = c.benchmark_group("sample");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    let sq = TtDistribution::squared(&tt).expect("distribution");
    let abs = TensorTrain::from_cores(
        tt.cores()
            .into_iter()
            .map(|mut c| {
                c.data.iter_mut().for_each(|v| *v = v.abs());
                c
            })
            .collect(),
    )
    .expect("valid cores");
    let lin = TtDistribution::linear(&abs).expect("distribution");
    let exact = SampleParams::default().seed(3);
    g.bench_function(BenchmarkId::new("squared", &id), |b| {
        b.iter(|| black_box(sq.sample(count, &exact).expect("samples")))
    });
    g.bench_function(BenchmarkId::new("prioritized", &id), |b| {
        let p = exact.alpha(0.5);
        b.iter(|| black_box(sq.sample(count, &p).expect("samples")))
    });
    g.bench_function(BenchmarkId::new("linear", &id), |b| {
        b.iter(|| black_box(lin.sample(count, &exact).expect("samples")))
    });
    g.finish();
    let mut g = c.benchmark_group("distribution");
    g.sample_size(10).measurement_time(Duration::from_secs(2));
    g.bench_function(BenchmarkId::new("squared", &id), |b| {
        b.iter(|| black_box(TtDistribution::squared(&tt).expect("distribution")))
    });
    g.finish();
}

fn bench_condition_batch(c: &mut Criterion) {
    let (d, n, r, rows) = (10, 50, 60, 100_000);
    let tt = TensorTrain::random(&vec![n; d], &vec![r; d - 1], 2).expect("valid shape");
    let dom = Domain::uniform(d, -1.0, 1.0, n).expect("domain");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    let mut g = c.benchmark_group("condition_batch");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    for (name, axes) in [("prefix", [0usize, 1, 2]), ("scattered", [0, 4, 9])] {
        let values: Vec<f64> = (0..rows * 3).map(|_| rng.random_range(-1.0..1.0)).collect();
        let idx: Vec<usize> = (0..rows * (d - 3))
            .map(|_| rng.random_range(0..n))
            .collect();
        let id = format!("{name}/d={d},n={n},r={r}");
        g.bench_function(BenchmarkId::new("new", &id), |b| {
            b.iter(|| {
                black_box(
                    ConditionedBatch::new(&tt, &dom, &axes, &values, Interp::Linear)
                        .expect("batch"),
                )
            })
        });
        let batch =
            ConditionedBatch::new(&tt, &dom, &axes, &values, Interp::Linear).expect("batch");
        g.bench_function(BenchmarkId::new("eval", &id), |b| {
            b.iter(|| black_box(batch.eval(&idx).expect("values")))
        });
    }
    g.finish();
}

criterion_group!(benches, bench_sample, bench_condition_batch);
criterion_main!(benches);
