//! Benchmarks of the TT engine over a small `(d, n, r)` grid.
//!
//! - `eval/d=..,n=..,r=..`: a batch of 10^4 random multi-indices through `eval_batch`
//!   (`2 d r^2` flops a point).
//! - `eval_points/{linear,cubic}/d=..,n=..,r=..`: a batch of 10^4 uniform random points of
//!   `[-1, 1]^d` through `eval_points` (stencils of 2 and 4 nodes).
//! - `avx_transition/{kernel}/{cold,after_qr,after_qr_cleared}/..`: 2000 single-point
//!   evaluations on the calling thread, timed alone, after nothing, after a faer QR, and after
//!   a faer QR followed by `linalg::clear_avx_upper`.
//! - `round/d=..,n=..,r=..`: round `A + B` (two random TTs of rank `r`, so rank `2r`) back to
//!   rank `r` (`tol = 0`, `max_rank = r`); `round/ws/...` the same through `round_with` and a
//!   reused `RoundWorkspace`.
//!
//! Run `cargo bench -p tensortrain --bench tt` (add `-- round/` to filter, `--quick` to smoke).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::{Rng, SeedableRng};
use std::hint::black_box;
use std::time::{Duration, Instant};
use tensortrain::tt::{EvalKernel, RoundWorkspace};
use tensortrain::{Domain, Interp, TensorTrain};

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

/// Grid of the `eval` and `eval_points` groups: `n = 64`, `r` up to 64.
const EVAL_D: [usize; 2] = [10, 30];
const EVAL_N: usize = 64;
const EVAL_R: [usize; 3] = [8, 32, 64];

fn bench_eval(c: &mut Criterion) {
    let mut g = c.benchmark_group("eval");
    g.sample_size(10).measurement_time(Duration::from_secs(2));
    let n = EVAL_N;
    for d in EVAL_D {
        for r in EVAL_R {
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
    g.finish();
}

fn bench_eval_points(c: &mut Criterion) {
    let mut g = c.benchmark_group("eval_points");
    g.sample_size(10).measurement_time(Duration::from_secs(2));
    let n = EVAL_N;
    for d in EVAL_D {
        let dom = Domain::uniform(d, -1.0, 1.0, n).expect("valid axes");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let x: Vec<f64> = (0..BATCH * d)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        for r in EVAL_R {
            let tt = random_tt(d, n, r, 1);
            for (name, interp) in [("linear", Interp::Linear), ("cubic", Interp::Cubic)] {
                let bid = format!("{name}/{}", id(d, n, r));
                g.bench_function(BenchmarkId::from_parameter(bid), |b| {
                    b.iter(|| black_box(tt.eval_points(&dom, black_box(&x), interp).unwrap()))
                });
            }
        }
    }
    g.finish();
}

/// Scalar (SSE2) evaluation on the calling thread right after a faer QR, with and without
/// clearing the AVX upper state first; only the evaluation is timed. `cold` runs no faer.
fn bench_avx_transition(c: &mut Criterion) {
    let mut g = c.benchmark_group("avx_transition");
    g.sample_size(10).measurement_time(Duration::from_secs(2));
    let (d, n, r) = (10, 64, 32);
    let tt = random_tt(d, n, r, 1);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    let pts = 2000;
    let idx: Vec<usize> = (0..pts * d).map(|_| rng.random_range(0..n)).collect();
    let a = faer::Mat::<f64>::from_fn(200, 200, |i, j| ((i * 7 + j * 13) % 17) as f64 - 8.0);
    for kernel in [EvalKernel::Scalar, EvalKernel::Avx2Fma] {
        if !kernel.is_available() {
            continue;
        }
        for mode in ["cold", "after_qr", "after_qr_cleared"] {
            let bid = format!("{kernel:?}/{mode}/{}", id(d, n, r));
            g.bench_function(BenchmarkId::from_parameter(bid), |b| {
                b.iter_custom(|iters| {
                    let mut total = Duration::ZERO;
                    let (mut u, mut v) = (vec![0.0; r], vec![0.0; r]);
                    for _ in 0..iters {
                        if mode != "cold" {
                            black_box(a.qr());
                        }
                        if mode == "after_qr_cleared" {
                            tensortrain::linalg::clear_avx_upper();
                        }
                        let t = Instant::now();
                        let mut s = 0.0;
                        for row in idx.chunks_exact(d) {
                            s += tt.eval_with_kernel(kernel, black_box(row), &mut u, &mut v);
                        }
                        total += t.elapsed();
                        black_box(s);
                    }
                    total
                })
            });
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

criterion_group!(
    benches,
    bench_eval,
    bench_eval_points,
    bench_avx_transition,
    bench_round
);
criterion_main!(benches);
