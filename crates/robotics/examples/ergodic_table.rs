//! Table 3.1 timings on this machine: `cargo run --release -p tt-robotics --example ergodic_table`.
use robotics::ergodic::bench::{bench_dim, BenchSpec};
use robotics::ergodic::ErgodicParams;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dims: Vec<usize> = std::env::args()
        .nth(1)
        .map(|s| s.split(',').map(|v| v.parse().unwrap()).collect())
        .unwrap_or(vec![2, 4, 6]);
    let comps: usize = std::env::args()
        .nth(2)
        .map(|s| s.parse().unwrap())
        .unwrap_or(6);
    for d in dims {
        let r = bench_dim(&BenchSpec {
            dim: d,
            basis: 10,
            components: comps,
            seed: 1,
            steps: 2000,
            naive_steps: 20,
            params: ErgodicParams::default(),
        })?;
        println!("d={d} step median {:.3e} mean {:.3e} pre {:.3e} (coef {:.3e}) ranks c {:?} lam {:?} err {:.1e} naive {:?} metric {:.3e} params {:?}", r.step_seconds, r.step_mean_seconds, r.preprocess_seconds, r.coefficients_seconds, r.coefficient_ranks, r.weight_ranks, r.cross_error, r.naive_step_seconds, r.metric, r.parameters);
    }
    Ok(())
}
