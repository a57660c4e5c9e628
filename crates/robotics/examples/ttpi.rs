//! TTPI on a built-in system (default: the pendulum swing-up): a few iterations, then the
//! success rate from 20 random starts.
//! `cargo run --release -p tt-robotics --example ttpi [ITERATIONS] [SYSTEM]`.

use robotics::ttpi::{evaluate, system_by_name, train, EvalParams, Policy, TtpiParams};
use std::ops::ControlFlow;

fn main() -> Result<(), robotics::Error> {
    let iters = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    let name = std::env::args().nth(2).unwrap_or_else(|| "pendulum".into());
    let sys = system_by_name(&name, None)?;
    let sys = sys.as_ref();
    let params = TtpiParams::for_system(&name)
        .max_iterations(iters)
        .test_starts(10);
    let report = train(sys, &params, None, None, &mut |r, _| {
        println!(
            "iteration {:3}: delta {:.2e}, V ranks {:?}, A ranks {:?}, evals {} + {}, {:.2} s, test success {:?}",
            r.iteration, r.delta, r.value_ranks, r.advantage_ranks, r.value_evals, r.advantage_evals, r.seconds, r.test_success
        );
        ControlFlow::Continue(())
    })?;
    let policy = Policy::new(report.state.advantage, sys.state_axes().len(), params.beam)?;
    let ev = evaluate(
        &policy,
        sys,
        &EvalParams {
            starts: 20,
            steps: sys.eval_steps(),
            seed: 1,
            ..Default::default()
        },
    )?;
    println!("stop {:?}; {ev:?}", report.stop);
    Ok(())
}
