//! Timing of the three gradient adapters on 10-D Rosenbrock (ignored by default):
//! `cargo test --release -p tensortrain timing_rosenbrock -- --ignored --nocapture`.

use super::*;
use rand::{Rng, SeedableRng};
use std::time::Instant;

#[test]
#[ignore]
fn timing_rosenbrock_100_starts_10d() {
    let d = 10;
    let rows = 100;
    let (lo, hi) = (vec![-2.0; d], vec![2.0; d]);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let starts: Vec<f64> = (0..rows * d).map(|_| rng.random_range(-2.0..2.0)).collect();
    let p = LocalParams::default()
        .max_iters(1000)
        .max_evals(10_000)
        .grad_tol(1e-6);
    let analytic = rosen_obj(d);
    let dual = DualFn::new(d, rosen::<f64>, rosen::<Dual>);
    let fd = FiniteDiff::new(d, rosen::<f64>)
        .with_bounds(&lo, &hi)
        .unwrap();
    let objs: [(&str, &dyn Objective); 3] = [
        ("analytic", &analytic),
        ("dual", &dual),
        ("finite-diff", &fd),
    ];
    for (name, obj) in objs {
        let t = Instant::now();
        let seq: Vec<LocalReport> = starts
            .chunks(d)
            .map(|x0| minimize_box(obj, x0, &lo, &hi, &p).unwrap())
            .collect();
        let t_seq = t.elapsed();
        let t = Instant::now();
        let par = minimize_many(obj, &starts, &lo, &hi, &p).unwrap();
        let t_par = t.elapsed();
        assert_eq!(seq, par);
        let evals: usize = seq.iter().map(|r| r.evals).sum();
        let iters: usize = seq.iter().map(|r| r.iters).sum();
        let global = seq.iter().filter(|r| r.value < 1e-10).count();
        let converged = seq
            .iter()
            .filter(|r| r.stop == LocalStop::GradientTolerance)
            .count();
        println!(
            "{name:>12}: sequential {:8.2} ms, minimize_many {:8.2} ms ({} threads); \
             mean {:.1} iters, {:.1} evals; {converged}/{rows} grad-tol, {global}/{rows} at f < 1e-10",
            t_seq.as_secs_f64() * 1e3,
            t_par.as_secs_f64() * 1e3,
            rayon::current_num_threads(),
            iters as f64 / rows as f64,
            evals as f64 / rows as f64,
        );
    }
}
