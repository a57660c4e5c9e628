//! Benchmarks of the TTGO online query (thesis Algorithm 5), single-threaded.
//!
//! - `top_k/...`: [`top_k_with`] on a random 7-axis TT (`n = 50`, `r = 60`), beam 100,
//!   top-k 100: right-orthogonalization of a copy plus the search; `cs` is the cap on
//!   coordinate passes.
//! - `prepare/...`: [`PreparedTt::new`] alone (the orthogonalization).
//! - `search_prepared/...`: [`top_k_prepared`] alone (the beam and the coordinate pass).
//! - `condition+search/d=10,fixed=3,...`: a 10-axis model whose first 3 axes are fixed per
//!   query. `naive`: contract the prefix into the first free core here in the bench, then
//!   [`top_k_with`] on the 7-axis result (orthogonalizes per query). `prepared`: the model is
//!   prepared once offline and each query is [`top_k_conditioned`] (no orthogonalization:
//!   right orthogonality of the free cores survives fixing a prefix).
//!
//! Everything runs with a 1-thread global rayon pool. Run `cargo bench -p tensortrain --bench ttgo`.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tensortrain::ttgo::search::{
    top_k_conditioned, top_k_prepared, top_k_with, PreparedTt, SearchParams, SearchWorkspace,
};
use tensortrain::{Core, TensorTrain};

const N: usize = 50;
const R: usize = 60;
const BEAM: usize = 100;
const K: usize = 100;

/// The search is sequential by construction; a 1-thread global pool makes sure that nothing
/// it calls fans out.
fn one_thread() {
    // An error only means the global pool already exists (benches share the process).
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build_global();
}

/// The TT with the first `prefix.len()` axes fixed: `v = G_0[i_0] ... G_{p-1}[i_{p-1}]` is
/// contracted into core `p`.
fn condition_prefix(tt: &TensorTrain, prefix: &[usize]) -> TensorTrain {
    let mut v = vec![1.0];
    for (k, &i) in prefix.iter().enumerate() {
        let c = tt.core(k);
        v = (0..c.r1)
            .map(|b| (0..c.r0).map(|a| v[a] * c.at(a, i, b)).sum())
            .collect();
    }
    let p = prefix.len();
    let c = tt.core(p);
    let mut first = Core::zeros(1, c.n, c.r1);
    for b in 0..c.r1 {
        for i in 0..c.n {
            *first.at_mut(0, i, b) = (0..c.r0).map(|a| v[a] * c.at(a, i, b)).sum();
        }
    }
    let mut cores = vec![first];
    cores.extend((p + 1..tt.ndim()).map(|k| tt.core(k).to_owned()));
    TensorTrain::from_cores(cores).expect("consistent cores")
}

fn bench(c: &mut Criterion) {
    one_thread();
    {
        let d = 7;
        let tt = TensorTrain::random(&vec![N; d], &vec![R; d - 1], 1).expect("shape");
        let id = format!("d={d},n={N},r={R},beam={BEAM},k={K}");
        let mut ws = SearchWorkspace::new();
        for cs in [0, 1] {
            let params = SearchParams::default()
                .beam(BEAM)
                .top_k(K)
                .coordinate_sweeps(cs);
            c.bench_function(&format!("top_k/{id},cs={cs}"), |b| {
                b.iter(|| black_box(top_k_with(&tt, &params, &mut ws).unwrap()))
            });
        }
        c.bench_function(&format!("prepare/d={d},n={N},r={R}"), |b| {
            b.iter(|| black_box(PreparedTt::new(&tt).unwrap()))
        });
        let prepared = PreparedTt::new(&tt).unwrap();
        for cs in [0, 1] {
            let params = SearchParams::default()
                .beam(BEAM)
                .top_k(K)
                .coordinate_sweeps(cs);
            c.bench_function(&format!("search_prepared/{id},cs={cs}"), |b| {
                b.iter(|| black_box(top_k_prepared(&prepared, &params, &mut ws).unwrap()))
            });
        }

        let d = 10;
        let model = TensorTrain::random(&vec![N; d], &vec![R; d - 1], 2).expect("shape");
        let params = SearchParams::default().beam(BEAM).top_k(K);
        let queries: Vec<[usize; 3]> = (0..16)
            .map(|q| [q % N, (7 * q) % N, (13 * q) % N])
            .collect();
        let id = format!("d={d},fixed=3,n={N},r={R},beam={BEAM},k={K}");
        let mut q = 0;
        c.bench_function(&format!("condition+search/naive/{id}"), |b| {
            b.iter(|| {
                q = (q + 1) % queries.len();
                let t = condition_prefix(&model, &queries[q]);
                black_box(top_k_with(&t, &params, &mut ws).unwrap())
            })
        });
        let prepared = PreparedTt::new(&model).unwrap();
        c.bench_function(&format!("condition+search/prepared/{id}"), |b| {
            b.iter(|| {
                q = (q + 1) % queries.len();
                black_box(top_k_conditioned(&prepared, &queries[q], &params, &mut ws).unwrap())
            })
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
