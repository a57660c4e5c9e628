//! TTPI policy queries on a trained pushing policy (20 iterations, the default grids):
//! `act` for one state (allocation-free path), and the best action for 10^5 states
//! (`act_batch`) against the matmul bound `batch * beam * sum_k n_k r_{k-1} r_k`
//! multiply-adds, i.e. extending every beam child by a full matrix product per action axis,
//! timed here as exactly those products (faer, the same chunks and threads).
//!
//! `cargo bench -p tt-robotics --bench ttpi`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use robotics::ttpi::policy::BATCH_CHUNK;
use robotics::ttpi::{system, train, Policy, Pushing, System, TtpiParams};
use std::hint::black_box;
use std::ops::ControlFlow;

const BATCH: usize = 100_000;

fn policy() -> (Pushing, Policy) {
    let sys = Pushing::new();
    let params = TtpiParams::for_system("pushing")
        .max_iterations(20)
        .test_starts(0);
    let rep = train(&sys, &params, None, None, &mut |_, _| {
        ControlFlow::Continue(())
    })
    .unwrap();
    let p = Policy::new(rep.state.advantage, sys.state_axes().len(), params.beam).unwrap();
    (sys, p)
}

fn states(sys: &Pushing, n: usize) -> Vec<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut s = vec![0.0; n * 6];
    for row in s.chunks_exact_mut(6) {
        for (x, a) in row.iter_mut().zip(sys.state_axes()) {
            *x = system::sample_axis(a, &mut rng);
        }
    }
    let _ = rng.random::<u8>();
    s
}

fn benches(c: &mut Criterion) {
    let (sys, p) = policy();
    let ranks = p.model().ranks().to_vec();
    let modes = p.model().modes().to_vec();
    let ds = p.state_dim();
    eprintln!(
        "pushing policy: ranks {ranks:?}, modes {modes:?}, beam {}",
        p.beam()
    );
    let mut g = c.benchmark_group("ttpi");
    g.sample_size(20);
    let one = states(&sys, 64);
    let mut ws = p.workspace(1);
    let mut a = [0.0; 3];
    let mut i = 0;
    g.bench_function("act/pushing", |b| {
        b.iter(|| {
            i = (i + 1) % 64;
            black_box(p.act_with(&one[i * 6..i * 6 + 6], &mut ws, &mut a))
        })
    });
    let mut pr = p.clone();
    pr.set_refine(true);
    let mut wr = pr.workspace(1);
    g.bench_function("act_refined/pushing", |b| {
        b.iter(|| {
            i = (i + 1) % 64;
            black_box(pr.act_with(&one[i * 6..i * 6 + 6], &mut wr, &mut a))
        })
    });
    let many = states(&sys, BATCH);
    let mut acts = vec![0.0; BATCH * 3];
    let mut vals = vec![0.0; BATCH];
    g.throughput(Throughput::Elements(BATCH as u64));
    g.sample_size(10);
    g.bench_function(format!("best_action/batch={BATCH}"), |b| {
        b.iter(|| p.act_batch(black_box(&many), &mut acts, &mut vals))
    });
    // The bound: per chunk of BATCH_CHUNK states and each action axis k, the product of the
    // (chunk * beam) x r_{k-1} beam block with the r_{k-1} x (n_k r_k) unfolding.
    let beam = p.beam();
    let mats: Vec<(Mat<f64>, Mat<f64>)> = (ds..modes.len())
        .map(|k| {
            (
                Mat::from_fn(BATCH_CHUNK * beam, ranks[k], |i, j| {
                    ((i + 3 * j) % 7) as f64
                }),
                Mat::from_fn(ranks[k], modes[k] * ranks[k + 1], |i, j| {
                    ((i * j) % 5) as f64
                }),
            )
        })
        .collect();
    let madds: usize = (ds..modes.len())
        .map(|k| BATCH * beam * modes[k] * ranks[k] * ranks[k + 1])
        .sum();
    eprintln!("matmul bound: {madds} multiply-adds for {BATCH} states");
    let bound = || {
        (0..BATCH.div_ceil(BATCH_CHUNK))
            .into_par_iter()
            .for_each_init(
                || {
                    mats.iter()
                        .map(|(l, r)| Mat::<f64>::zeros(l.nrows(), r.ncols()))
                        .collect::<Vec<_>>()
                },
                |outs, _| {
                    for ((l, r), o) in mats.iter().zip(outs.iter_mut()) {
                        matmul(
                            o.as_mut(),
                            Accum::Replace,
                            l.as_ref(),
                            r.as_ref(),
                            1.0,
                            Par::Seq,
                        );
                    }
                    black_box(&outs[0]);
                },
            )
    };
    // On a shared machine the two benchmarks below run under different loads; alternating
    // them and keeping each one's fastest round gives a ratio that load shifts disturb less.
    let (mut t_act, mut t_bound) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..7 {
        let t = std::time::Instant::now();
        p.act_batch(black_box(&many), &mut acts, &mut vals);
        t_act = t_act.min(t.elapsed().as_secs_f64());
        let t = std::time::Instant::now();
        bound();
        t_bound = t_bound.min(t.elapsed().as_secs_f64());
    }
    eprintln!(
        "interleaved, fastest of 7: best action {t_act:.3} s, matmul bound {t_bound:.3} s \
         ({:.2} G multiply-adds/s), ratio bound/ours {:.2}",
        madds as f64 / t_bound / 1e9,
        t_bound / t_act
    );
    g.bench_function(format!("matmul_bound/batch={BATCH}"), |b| b.iter(&bound));
    g.finish();
}

criterion_group!(ttpi, benches);
criterion_main!(ttpi);
