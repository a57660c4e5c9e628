//! Pivots in the report, warm starts, and the memory budget.

use super::super::*;
use crate::error::Error;
use crate::func::IdxFn;

/// A sum of `c` Gaussian bumps on a `d`-axis grid of `n` nodes in [-1, 1]: rank <= c,
/// centres shifted by `shift` (a related function for a warm start).
fn bumps(d: usize, n: usize, c: usize, shift: f64) -> IdxFn<impl Fn(&[usize]) -> f64 + Sync> {
    IdxFn::new(vec![n; d], move |i: &[usize]| {
        (0..c)
            .map(|j| {
                let r2: f64 = i
                    .iter()
                    .enumerate()
                    .map(|(k, &v)| {
                        let x = -1.0 + 2.0 * v as f64 / (n - 1) as f64;
                        let cx = ((j * 7 + k * 3 + j * k) % 13) as f64 / 13.0 * 1.6 - 0.8 + shift;
                        (x - cx).powi(2)
                    })
                    .sum();
                (1.0 + j as f64) * (-r2 / 0.15).exp()
            })
            .sum()
    })
}

#[test]
fn the_report_carries_pivots_within_the_grid() {
    let f = bumps(5, 20, 4, 0.0);
    let (tt, rep) = cross(&f, &CrossParams::default().tolerance(1e-8), None).unwrap();
    let p = &rep.pivots;
    assert_eq!(p.ndim(), 5);
    for k in 1..5 {
        assert!(!p.left(k).is_empty() && !p.right(k).is_empty());
        assert!(p
            .left(k)
            .iter()
            .all(|q| q.len() == k && q.iter().all(|&i| i < 20)));
        assert!(p
            .right(k)
            .iter()
            .all(|q| q.len() == 5 - k && q.iter().all(|&i| i < 20)));
    }
    // The last sweep is right to left or left to right; either way one side has the ranks.
    let ranks = &tt.ranks()[1..5];
    let right: Vec<usize> = (1..5).map(|k| p.right(k).len()).collect();
    assert!(p.left_sizes() == ranks || right == ranks, "{ranks:?}");
}

#[test]
fn pivots_from_an_exact_rank_tt_have_its_ranks_and_restart_cross_exactly() {
    let tt = TensorTrain::random(&[6, 7, 5, 6], &[3, 4, 2], 11).unwrap();
    let p = Pivots::from_tt(&tt).unwrap();
    assert_eq!(p.left_sizes(), vec![3, 4, 2]);
    let f = IdxFn::new(vec![6, 7, 5, 6], |i: &[usize]| tt.eval(i));
    let params = CrossParams::default()
        .tolerance(1e-12)
        .warm_start(Some(WarmStart::Pivots(p)));
    let (got, rep) = cross(&f, &params, None).unwrap();
    assert_eq!(rep.stop, StopReason::Converged);
    // The first sweep already has the exact ranks: one sweep suffices.
    assert_eq!(rep.sweeps, 1, "{rep}");
    assert_eq!(&got.ranks()[1..4], &[3, 4, 2]);
    let full = tt.full().unwrap();
    let back = got.full().unwrap();
    let err = full
        .iter()
        .zip(&back)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let scale = full.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(err <= 1e-10 * scale, "{err}");
}

#[test]
fn a_warm_start_from_a_related_tt_saves_evaluations() {
    // Value iteration in miniature: the function moves a little between runs.
    let params = CrossParams::default().tolerance(1e-6).seed(3);
    let (prev, _) = cross(&bumps(5, 24, 16, 0.0), &params, None).unwrap();
    let next = bumps(5, 24, 16, 0.02);
    let (cold_tt, cold) = cross(&next, &params, None).unwrap();
    let warm_params = params.clone().warm_start(Some(WarmStart::Tt(prev)));
    let (warm_tt, warm) = cross(&next, &warm_params, None).unwrap();
    assert_eq!(cold.stop, StopReason::Converged, "{cold}");
    assert_eq!(warm.stop, StopReason::Converged, "{warm}");
    assert!(warm.validation_error <= 1e-6 && cold.validation_error <= 1e-6);
    assert!(
        warm.sweeps < cold.sweeps && warm.evals < cold.evals,
        "warm: {} sweeps, {} evals; cold: {} sweeps, {} evals",
        warm.sweeps,
        warm.evals,
        cold.sweeps,
        cold.evals
    );
    let idx = [3, 20, 11, 7, 15];
    let want = {
        let mut v = [0.0];
        next.eval_idx(&idx, &mut v).unwrap();
        v[0]
    };
    assert!((warm_tt.eval(&idx) - want).abs() < 1e-4 * want.abs().max(1e-3));
    assert!((cold_tt.eval(&idx) - want).abs() < 1e-4 * want.abs().max(1e-3));
}

#[test]
fn bad_warm_starts_are_named() {
    let f = bumps(3, 8, 2, 0.0);
    let wrong = TensorTrain::random(&[8, 8], &[2], 1).unwrap();
    let e = cross(
        &f,
        &CrossParams::default().warm_start(Some(WarmStart::Tt(wrong))),
        None,
    )
    .unwrap_err();
    assert!(e.to_string().contains("warm_start"), "{e}");
    let p = Pivots::new(
        &[8, 8, 8],
        vec![vec![vec![1]], vec![vec![1, 2]]],
        vec![vec![vec![1, 2]], vec![vec![3]]],
    )
    .unwrap();
    assert!(cross(
        &f,
        &CrossParams::default().warm_start(Some(WarmStart::Pivots(p))),
        None
    )
    .is_ok());
    assert!(Pivots::new(
        &[8, 8, 8],
        vec![vec![vec![9]], vec![vec![1, 2]]],
        vec![vec![vec![1, 2]], vec![vec![3]]]
    )
    .is_err());
    assert!(Pivots::new(
        &[8, 8, 8],
        vec![vec![], vec![vec![1, 2]]],
        vec![vec![vec![1, 2]], vec![vec![3]]]
    )
    .is_err());
    assert!(Pivots::new(
        &[8, 8, 8],
        vec![vec![vec![1]]],
        vec![vec![vec![1, 2]], vec![vec![3]]]
    )
    .is_err());
}

#[test]
fn sizes_beyond_the_memory_budget_are_errors_before_any_evaluation() {
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let counted = |n: usize, d: usize| {
        let calls = &calls;
        IdxFn::new(vec![n; d], move |_: &[usize]| {
            calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            1.0
        })
    };
    // A grid of 2^24 nodes on 30 axes: the first sampled matrix alone is about 13 GB.
    let e = cross(
        &counted(1 << 24, 30),
        &CrossParams::default().max_memory(Some(1 << 30)),
        None,
    )
    .unwrap_err();
    assert!(
        matches!(e, Error::TooLarge(_)) && e.to_string().contains("`grid`"),
        "{e}"
    );
    let e = cross(
        &counted(8, 4),
        &CrossParams::default().validation_size(usize::MAX),
        None,
    )
    .unwrap_err();
    assert!(
        matches!(e, Error::TooLarge(_)) && e.to_string().contains("`validation_size`"),
        "{e}"
    );
    let e = cross(
        &counted(8, 4),
        &CrossParams::default().kick_rank(1_000_000_000),
        None,
    )
    .unwrap_err();
    assert!(e.to_string().contains("kick_rank"), "{e}");
    assert_eq!(calls.load(std::sync::atomic::Ordering::Relaxed), 0);
}

#[test]
fn a_full_cache_evicts_and_the_result_does_not_change() {
    let f = bumps(5, 16, 16, 0.0);
    let base = CrossParams::default().tolerance(1e-8);
    let (a, ra) = cross(&f, &base, None).unwrap();
    // Room for the sampled matrices but only a few thousand cached values.
    let small = base.clone().max_memory(Some(600_000));
    let (b, rb) = cross(&f, &small, None).unwrap();
    assert_eq!(ra.cache_evictions, 0);
    assert!(rb.cache_evictions > 0, "{rb:?}");
    assert!(rb.evals > ra.evals, "evicted values are computed again");
    assert_eq!(a.data(), b.data());
    assert_eq!(ra.sweeps, rb.sweeps);
}

#[test]
#[ignore = "prints the figures of the warm-start test, run by hand with --nocapture"]
fn print_warm_start_figures() {
    let params = CrossParams::default().tolerance(1e-6).seed(3);
    let (prev, _) = cross(&bumps(5, 24, 16, 0.0), &params, None).unwrap();
    let next = bumps(5, 24, 16, 0.02);
    let (_, cold) = cross(&next, &params, None).unwrap();
    let warm_params = params.clone().warm_start(Some(WarmStart::Tt(prev)));
    let (_, warm) = cross(&next, &warm_params, None).unwrap();
    println!("cold: {cold}\nwarm: {warm}");
    let f = bumps(5, 16, 16, 0.0);
    let (_, rb) = cross(
        &f,
        &CrossParams::default()
            .tolerance(1e-8)
            .max_memory(Some(600_000)),
        None,
    )
    .unwrap();
    println!("evicting: {rb} evictions {}", rb.cache_evictions);
}
