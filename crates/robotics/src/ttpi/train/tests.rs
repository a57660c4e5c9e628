//! Tests of the TTPI iteration: swing-up, reproducibility, progress and its stops.

use super::*;
use crate::ttpi::{evaluate, EvalParams, Pendulum};

fn run(threads: usize, params: &TtpiParams) -> TtpiReport {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        train(&Pendulum::new(), params, None, None, &mut |_, _| {
            ControlFlow::Continue(())
        })
        .unwrap()
    })
}

#[test]
fn the_pendulum_swings_up_and_runs_are_reproducible() {
    let params = TtpiParams::for_system("pendulum")
        .max_iterations(12)
        .test_starts(0);
    let r1 = run(2, &params);
    let sys = Pendulum::new();
    let p = Policy::new(r1.state.advantage.clone(), 2, params.beam).unwrap();
    let ev = evaluate(
        &p,
        &sys,
        &EvalParams {
            starts: 20,
            steps: 1000,
            seed: 3,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(ev.success_rate.unwrap() >= 0.9, "{ev:?}");
    // Before any iteration (the greedy policy of the reward) nothing swings up.
    let p0 = TtpiParams::for_system("pendulum")
        .max_iterations(1)
        .value_sweeps(1)
        .test_starts(0);
    let r0 = run(2, &p0);
    let a0 = Policy::new(r0.state.advantage, 2, params.beam).unwrap();
    let ev0 = evaluate(
        &a0,
        &sys,
        &EvalParams {
            starts: 20,
            steps: 1000,
            seed: 3,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(ev0.success_rate.unwrap() <= 0.2, "{ev0:?}");
    // The same bytes with one thread.
    let r2 = run(1, &params);
    assert_eq!(r1.state.advantage.tt(), r2.state.advantage.tt());
    assert_eq!(r1.state.value.unwrap().tt(), r2.state.value.unwrap().tt());
}

#[test]
fn progress_reports_every_phase_in_order_and_leaves_the_run_unchanged() {
    let params = TtpiParams::for_system("pendulum")
        .max_iterations(2)
        .value_sweeps(2)
        .test_starts(2);
    let plain = run(2, &params);
    let mut phases = Vec::new();
    let observed = train_with_progress(
        &Pendulum::new(),
        &params,
        None,
        None,
        &mut |_, _| ControlFlow::Continue(()),
        &mut |ph, n| {
            phases.push((ph, n));
            ControlFlow::Continue(())
        },
    )
    .unwrap();
    assert_eq!(plain.state.advantage.tt(), observed.state.advantage.tt());
    assert_eq!(
        plain.state.value.unwrap().tt(),
        observed.state.value.unwrap().tt()
    );
    // Each phase once, in order, its evaluation counts from 0 and nondecreasing.
    let mut order: Vec<TtpiPhase> = Vec::new();
    for (i, &(ph, n)) in phases.iter().enumerate() {
        if order.last() == Some(&ph) {
            assert!(n >= phases[i - 1].1, "{:?}", &phases[i - 1..=i]);
        } else {
            assert_eq!(n, 0, "{ph:?} starts at 0 evaluations");
            order.push(ph);
        }
    }
    let mut want = vec![TtpiPhase::Reward];
    for iteration in 1..=2 {
        for update in 1..=2 {
            want.push(TtpiPhase::Value {
                iteration,
                update,
                updates: 2,
            });
        }
        want.push(TtpiPhase::Advantage { iteration });
        want.push(TtpiPhase::Test { iteration });
    }
    assert_eq!(order, want);
    assert!(phases
        .iter()
        .any(|&(p, n)| matches!(p, TtpiPhase::Advantage { .. }) && n > 0));
}

/// A run whose progress callback breaks at the first event matching `at`.
fn stopped_at(
    params: &TtpiParams,
    at: impl Fn(TtpiPhase, usize) -> bool,
) -> (Result<TtpiReport>, Vec<usize>) {
    let mut observed = Vec::new();
    let r = train_with_progress(
        &Pendulum::new(),
        params,
        Some((16, 7)),
        None,
        &mut |rec, _| {
            observed.push(rec.iteration);
            ControlFlow::Continue(())
        },
        &mut |ph, n| {
            if at(ph, n) {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        },
    );
    (r, observed)
}

#[test]
fn a_break_from_progress_returns_the_last_complete_iteration() {
    let params = TtpiParams::for_system("pendulum")
        .max_iterations(3)
        .value_sweeps(2)
        .test_starts(0);
    let one = train(
        &Pendulum::new(),
        &params.clone().max_iterations(1),
        Some((16, 7)),
        None,
        &mut |_, _| ControlFlow::Continue(()),
    )
    .unwrap();
    // In the middle of iteration 2's advantage cross: iteration 2 is discarded.
    let (r, observed) = stopped_at(&params, |ph, n| {
        ph == TtpiPhase::Advantage { iteration: 2 } && n > 0
    });
    let r = r.unwrap();
    assert_eq!(r.stop, TtpiStop::Observer);
    assert_eq!((r.state.iteration, observed), (1, vec![1]));
    assert_eq!(r.history.len(), 1);
    assert_eq!(r.state.advantage.tt(), one.state.advantage.tt());
    assert_eq!(
        r.state.value.as_ref().unwrap().tt(),
        one.state.value.as_ref().unwrap().tt()
    );
    assert_eq!(r.state.seconds, r.history[0].total_seconds);
    // At the announcement of a value update.
    let (r, _) = stopped_at(&params, |ph, _| {
        matches!(
            ph,
            TtpiPhase::Value {
                iteration: 2,
                update: 2,
                ..
            }
        )
    });
    let r = r.unwrap();
    assert_eq!((r.stop, r.state.iteration), (TtpiStop::Observer, 1));
    assert_eq!(r.state.advantage.tt(), one.state.advantage.tt());
    // In the first iteration of a fresh run: the reward model, iteration 0.
    let (r, observed) = stopped_at(&params, |ph, n| {
        matches!(ph, TtpiPhase::Value { iteration: 1, .. }) && n > 0
    });
    let r = r.unwrap();
    assert_eq!((r.stop, r.state.iteration), (TtpiStop::Observer, 0));
    assert!(r.history.is_empty() && observed.is_empty() && r.state.value.is_none());
    // In the reward cross there is no complete state.
    let (r, observed) = stopped_at(&params, |ph, n| ph == TtpiPhase::Reward && n > 0);
    let e = r.unwrap_err();
    assert!(matches!(e, Error::Interrupted(_)), "{e:?}");
    assert!(e.to_string().contains("reward cross"), "{e}");
    assert!(observed.is_empty());
}

#[test]
fn a_break_at_the_quick_test_skips_it_and_keeps_the_iteration() {
    let params = TtpiParams::for_system("pendulum")
        .max_iterations(3)
        .value_sweeps(1)
        .test_starts(2)
        .test_steps(Some(20));
    let (r, observed) = stopped_at(&params, |ph, _| ph == TtpiPhase::Test { iteration: 1 });
    let r = r.unwrap();
    assert_eq!((r.stop, r.state.iteration), (TtpiStop::Observer, 1));
    assert_eq!(observed, vec![1]);
    assert_eq!(r.history.len(), 1);
    assert_eq!(r.history[0].test_success, None);
    let one = stopped_at(&params.clone().max_iterations(1), |_, _| false)
        .0
        .unwrap();
    assert!(one.history[0].test_success.is_some());
    assert_eq!(r.state.advantage.tt(), one.state.advantage.tt());
}

#[derive(Debug)]
struct Exploding;
impl System for Exploding {
    fn name(&self) -> &'static str {
        "pendulum"
    }
    fn description(&self) -> String {
        String::new()
    }
    fn state_axes(&self) -> &[Axis] {
        Pendulum::new_static().state_axes()
    }
    fn action_axes(&self) -> &[Axis] {
        Pendulum::new_static().action_axes()
    }
    fn state_names(&self) -> Vec<String> {
        vec!["a".into(), "b".into()]
    }
    fn action_names(&self) -> Vec<String> {
        vec!["u".into()]
    }
    fn dt(&self) -> f64 {
        0.01
    }
    fn step_one(&self, s: &[f64], a: &[f64], next: &mut [f64]) -> f64 {
        next.copy_from_slice(s);
        if s[0] > 1.0 && a[0] > 0.0 {
            f64::NAN
        } else {
            0.0
        }
    }
    fn eval_steps(&self) -> usize {
        10
    }
}

#[test]
fn a_nan_from_the_simulator_names_the_state_and_action() {
    let e = train(
        &Exploding,
        &TtpiParams::default().test_starts(0),
        Some((8, 5)),
        None,
        &mut |_, _| ControlFlow::Continue(()),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("for state [") && e.contains("and action [") && e.contains("NaN"),
        "{e}"
    );
}
