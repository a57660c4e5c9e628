//! Benchmarks of the TT engine over a small `(d, n, r)` grid.
//!
//! - `eval/d=..,n=..,r=..`: a batch of 10^4 random multi-indices through `eval_batch`.
//! - `round/d=..,n=..,r=..`: round `A + B` (two random TTs of rank `r`, so rank `2r`) back to
//!   rank `r` (`tol = 0`, `max_rank = r`); `round/ws/...` the same through `round_with` and a
//!   reused `RoundWorkspace`.
//!
//! Run `cargo bench -p tensortrain --bench tt` (add `-- round/` to filter, `--quick` to smoke).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::{Rng, SeedableRng};
use std::hint::black_box;
use std::time::Duration;
use tensortrain::tt::RoundWorkspace;
use tensortrain::TensorTrain;

const GRID_D: [usize; 2] = [10, 30];
const GRID_N: [usize; 2] = [32, 64];
const GRID_R: [usize; 2] = [8, 32];
const BATCH: usize = 10_000;

fn id(d: usize, n: usize, r: usize) -> String {
    format!("d={d},n={n},r={r}")
}

fn random_tt(d: usize, n: usize, r: usize, seed: u64) -> TensorTrain {
    TensorTrain::random(&vec![n; d], &vec![r; d - 1], seed).expect("valid shape")
}

fn bench_eval(c: &mut Criterion) {
    let mut g = c.benchmark_group("eval");
    g.sample_size(10).measurement_time(Duration::from_secs(2));
    for d in GRID_D {
        for n in GRID_N {
            for r in GRID_R {
                let tt = random_tt(d, n, r, 1);
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
                let idx: Vec<usize> = (0..BATCH * d).map(|_| rng.random_range(0..n)).collect();
                let mut out = vec![0.0; BATCH];
                g.bench_function(BenchmarkId::from_parameter(id(d, n, r)), |b| {
                    b.iter(|| {
                        tt.eval_batch(black_box(&idx), &mut out);
                        black_box(out[0])
                    })
                });
            }
        }
    }
    g.finish();
}

fn bench_round(c: &mut Criterion) {
    let mut g = c.benchmark_group("round");
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    for d in GRID_D {
        for n in GRID_N {
            for r in GRID_R {
                let sum = random_tt(d, n, r, 3)
                    .add(&random_tt(d, n, r, 4))
                    .expect("same modes");
                g.bench_function(BenchmarkId::from_parameter(id(d, n, r)), |b| {
                    b.iter(|| black_box(sum.round(0.0, r).expect("valid tol")))
                });
                let mut ws = RoundWorkspace::new();
                g.bench_function(BenchmarkId::new("ws", id(d, n, r)), |b| {
                    b.iter(|| black_box(sum.round_with(0.0, r, &mut ws).expect("valid tol")))
                });
            }
        }
    }
    g.finish();
}

criterion_group!(benches, bench_eval, bench_round);
criterion_main!(benches);
