//! One ALS regression sweep over `N` samples of a smooth 10-D function at rank 10 (the
//! issue-11 throughput case of `benches/fit.rs`), timed once per local solver, with the CG
//! iterations and the training error; then two more sweeps, whose time is the sweep's alone
//! (the first includes the one-time setup: split, features, interface cache): `cargo run --release -p tensortrain --example fit_sweep
//! [N]` (default `10^6`; the exact solver runs only up to `2 * 10^5` samples unless
//! `FIT_SWEEP_EXACT` is set; `FIT_SWEEP_ONLY=i` runs only the `i`-th solver: 0 the default
//! (`Auto`: well-conditioned CG solves end after one step until the fit stalls), 1 one CG
//! iteration, 2 exact, 3 at most two CG iterations, 4 CG to the default residual reduction).
//! `FIT_SWEEP_HISTORY=1` instead fits to convergence with one, at most two and the full
//! CG iterations per local problem and the default (12, 8, 5 and 8 sweeps) and prints the
//! training error and the elapsed time after every sweep: time to accuracy, not time per
//! sweep.

use rand::{Rng, SeedableRng};
use std::time::Instant;
use tensortrain::basis::BasisKind;
use tensortrain::fit::{regress, FitParams, LocalSolver};
use tensortrain::{Axis, Domain};

fn main() -> Result<(), tensortrain::Error> {
    let count: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let (d, n, r) = (10, 4, 10);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let x: Vec<f64> = (0..count * d)
        .map(|_| rng.random_range(-1.0..=1.0))
        .collect();
    let y: Vec<f64> = x
        .chunks(d)
        .map(|p| (p.iter().map(|v| v * v).sum::<f64>() / d as f64).exp() * (p[0] - p[9]).cos())
        .collect();
    let dom = Domain::new(vec![Axis::basis(BasisKind::Legendre, -1.0, 1.0, n)?; d])?;
    if std::env::var("FIT_SWEEP_HISTORY").is_ok() {
        let cg = |max_iters, reduction| LocalSolver::Cg {
            max_iters,
            reduction,
        };
        let runs = [
            ("cg, 1 iteration", cg(1, 0.5), 12),
            ("cg, at most 2 iterations", cg(2, 0.05), 8),
            ("cg (full)", LocalSolver::cg(), 5),
            ("auto (default)", LocalSolver::Auto, 8),
        ];
        for (name, solver, sweeps) in runs {
            let p = FitParams::default()
                .max_rank(r)
                .initial_rank(r)
                .max_sweeps(sweeps)
                .validation(0.0)
                .tolerance(0.0)
                .solver(solver);
            let (_, rep) = regress(&dom, &x, &y, &p)?;
            for h in &rep.history {
                println!(
                    "{name}: sweep {} at {:.2} s, train error {:.4e}",
                    h.sweep, h.seconds, h.train
                );
            }
        }
        return Ok(());
    }
    let solvers = [
        ("auto (default)", LocalSolver::Auto),
        (
            "cg, 1 iteration",
            LocalSolver::Cg {
                max_iters: 1,
                reduction: 0.5,
            },
        ),
        ("normal equations", LocalSolver::Normal),
        (
            "cg, at most 2 iterations",
            LocalSolver::Cg {
                max_iters: 2,
                reduction: 0.05,
            },
        ),
        ("cg (full: residual / 20)", LocalSolver::cg()),
    ];
    let skip_exact = count > 200_000 && std::env::var("FIT_SWEEP_EXACT").is_err();
    // FIT_SWEEP_ONLY=i runs only the i-th solver of the list (for profiling).
    let only: Option<usize> = std::env::var("FIT_SWEEP_ONLY")
        .ok()
        .and_then(|s| s.parse().ok());
    for (i, (name, solver)) in solvers.into_iter().enumerate() {
        if only.is_some_and(|o| o != i) {
            continue;
        }
        if skip_exact && solver == LocalSolver::Normal {
            println!("{name}: skipped above 2e5 samples (set FIT_SWEEP_EXACT=1)");
            continue;
        }
        let p = FitParams::default()
            .max_rank(r)
            .initial_rank(r)
            .max_sweeps(1)
            .validation(0.0)
            .solver(solver);
        let t = Instant::now();
        let (_, rep) = regress(&dom, &x, &y, &p)?;
        let one = t.elapsed().as_secs_f64();
        let (_, rep3) = regress(&dom, &x, &y, &p.clone().max_sweeps(3))?;
        let h = &rep3.history;
        println!(
            "{name}: {one:.3} s, train error {:.4e}, {} CG iterations in 19 local solves; \
             sweeps 2 and 3: {:.3} s and {:.3} s",
            rep.train,
            rep.local_iterations,
            h[1].seconds - h[0].seconds,
            h[2].seconds - h[1].seconds,
        );
    }
    Ok(())
}
