//! The solver: known optima, KKT conditions, frozen variables, budgets, stop reasons, errors.

use super::*;
use crate::test_util::in_pool;
use crate::Error;
use rand::{Rng, SeedableRng};

const INF: f64 = f64::INFINITY;

/// Strictly convex quadratic `0.5 x'Ax - b'x` with `A` tridiagonal (4 on the diagonal, -1
/// off it: eigenvalues in [2, 6]) and `b` built so that the box optimum is the given `xs`
/// with the given gradient `gs` there (`gs_i > 0` at a lower bound, `< 0` at an upper one, 0
/// inside): the KKT conditions hold at `xs`, which is therefore the unique minimizer.
fn quadratic(xs: &[f64], gs: &[f64]) -> impl Objective {
    let d = xs.len();
    let ax = |x: &[f64], i: usize| {
        let mut v = 4.0 * x[i];
        if i > 0 {
            v -= x[i - 1];
        }
        if i + 1 < x.len() {
            v -= x[i + 1];
        }
        v
    };
    let b: Vec<f64> = (0..d).map(|i| ax(xs, i) - gs[i]).collect();
    let b2 = b.clone();
    WithGradient::new(
        d,
        move |x: &[f64]| {
            (0..x.len())
                .map(|i| 0.5 * x[i] * ax(x, i) - b[i] * x[i])
                .sum()
        },
        move |x: &[f64], g: &mut [f64]| (0..x.len()).for_each(|i| g[i] = ax(x, i) - b2[i]),
    )
}

#[test]
fn quadratic_with_active_bounds_is_solved_exactly() {
    let xs = [0.0, 0.3, 1.0, 0.7, 0.0, 0.5];
    let gs = [1.5, 0.0, -2.0, 0.0, 0.5, 0.0];
    let obj = quadratic(&xs, &gs);
    let (lo, hi) = ([0.0; 6], [1.0; 6]);
    let p = LocalParams::default().grad_tol(1e-12).f_tol(0.0);
    let r = minimize_box(&obj, &[0.5; 6], &lo, &hi, &p).unwrap();
    // Armijo sees a decrease only above the rounding level EPS |f| of f, and near the
    // minimum f - f* ~ |g|^2 / (2 lambda_max): the gradient goes down to about
    // sqrt(2 lambda_max EPS |f|) (lambda_max <= 6), where the run stops on a zero decrease.
    let reachable = (2.0 * 6.0 * f64::EPSILON * r.value.abs()).sqrt();
    assert!(
        matches!(
            r.stop,
            LocalStop::GradientTolerance | LocalStop::FunctionTolerance
        ),
        "{r}"
    );
    for i in [0, 2, 4] {
        assert_eq!(r.x[i], xs[i], "active bound {i} is hit exactly");
    }
    let pg = proj_grad(&obj, &r.x, &lo, &hi);
    assert!(
        pg <= reachable,
        "KKT: projected gradient {pg:e} > {reachable:e}"
    );
    // On the free coordinates |x - xs| <= |g| / lambda_min(A), lambda_min >= 2.
    for i in [1, 3, 5] {
        assert!(
            (r.x[i] - xs[i]).abs() <= pg / 2.0 + 4.0 * f64::EPSILON,
            "{r}"
        );
    }
}

fn standard_start(d: usize) -> Vec<f64> {
    (0..d)
        .map(|i| if i % 2 == 0 { -1.2 } else { 1.0 })
        .collect()
}

#[test]
fn rosenbrock_unconstrained_2d_and_10d() {
    let p = LocalParams::default()
        .max_iters(1000)
        .max_evals(10_000)
        .grad_tol(1e-10);
    for d in [2, 10] {
        let (lo, hi) = (vec![-INF; d], vec![INF; d]);
        for (name, obj) in [
            ("analytic", Box::new(rosen_obj(d)) as Box<dyn Objective>),
            (
                "dual",
                Box::new(DualFn::new(d, rosen::<f64>, rosen::<Dual>)),
            ),
        ] {
            let r = minimize_box(obj.as_ref(), &standard_start(d), &lo, &hi, &p).unwrap();
            let err = r.x.iter().map(|v| (v - 1.0).abs()).fold(0.0, f64::max);
            assert!(err <= 1e-6, "d={d} {name}: {r} |x-1| {err:e}");
            assert!(r.value <= 1e-12, "d={d} {name}: {r}");
        }
    }
}

#[test]
fn rosenbrock_unconstrained_with_finite_differences() {
    let d = 10;
    let (lo, hi) = (vec![-INF; d], vec![INF; d]);
    let obj = FiniteDiff::new(d, rosen::<f64>);
    let p = LocalParams::default()
        .max_iters(1000)
        .max_evals(10_000)
        .grad_tol(1e-7);
    let r = minimize_box(&obj, &standard_start(d), &lo, &hi, &p).unwrap();
    let err = r.x.iter().map(|v| (v - 1.0).abs()).fold(0.0, f64::max);
    // Gradient errors of order h^2 ~ 4e-11 limit x to about that over the curvature (>= 0.4
    // at the minimum of 10-D Rosenbrock): 1e-6 is reached with a wide margin.
    assert!(err <= 1e-6, "{r} |x-1| {err:e}");
}

#[test]
fn rosenbrock_box_excluding_optimum_converges_to_boundary() {
    // On x0 <= 0.5 the minimum is x0 = 0.5, x1 = x0^2 = 0.25, with df/dx0 = -1 < 0 (pushing
    // against the upper bound): the KKT sign condition.
    let obj = rosen_obj(2);
    let (lo, hi) = ([-2.0, -2.0], [0.5, 2.0]);
    let p = LocalParams::default().max_iters(500).grad_tol(1e-10);
    let r = minimize_box(&obj, &[-1.2, 1.0], &lo, &hi, &p).unwrap();
    assert_eq!(r.x[0], 0.5, "{r}");
    assert!((r.x[1] - 0.25).abs() <= 1e-8, "{r}");
    let mut g = [0.0; 2];
    obj.value_grad(&r.x, &mut g);
    assert!((g[0] + 1.0).abs() <= 1e-6 && g[0] < 0.0);
    assert!(g[1].abs() <= 1e-8);

    // 10-D in [-2, 0.5]^10: check the KKT conditions coordinate by coordinate.
    let d = 10;
    let obj = rosen_obj(d);
    let (lo, hi) = (vec![-2.0; d], vec![0.5; d]);
    let r = minimize_box(&obj, &standard_start(d), &lo, &hi, &p).unwrap();
    assert!(
        matches!(
            r.stop,
            LocalStop::GradientTolerance | LocalStop::FunctionTolerance
        ),
        "{r}"
    );
    // As for the quadratic: gradients reachable through f values, with the Hessian's largest
    // eigenvalue on [-2, 0.5]^10 below (Gershgorin) 1200 x_i^2 - 400 x_{i+1} + 202 plus the
    // off-diagonal 2 * 400 |x_i|: at most 4800 + 800 + 202 + 1600 <= 7500.
    let reachable = (2.0 * 7500.0 * f64::EPSILON * r.value.abs()).sqrt();
    let mut g = vec![0.0; d];
    obj.value_grad(&r.x, &mut g);
    let mut active = 0;
    for i in 0..d {
        if r.x[i] == hi[i] {
            active += 1;
            assert!(g[i] <= 0.0, "upper-active {i} has g {}", g[i]);
        } else if r.x[i] == lo[i] {
            assert!(g[i] >= 0.0, "lower-active {i} has g {}", g[i]);
        } else {
            assert!(g[i].abs() <= reachable, "free {i} has g {} ({r})", g[i]);
        }
    }
    assert!(active > 0, "the box excludes the optimum x = 1");
}

#[test]
fn frozen_variables_never_move() {
    let d = 6;
    let obj = Counted::recording(DualFn::new(d, rosen::<f64>, rosen::<Dual>));
    let mut lo = vec![-2.0; d];
    let mut hi = vec![2.0; d];
    for i in [1, 4] {
        lo[i] = 0.3;
        hi[i] = 0.3;
    }
    let x0 = [0.1, 1.7, -0.5, 0.2, -1.0, 0.9]; // frozen entries clipped to 0.3
    let r = minimize_box(&obj, &x0, &lo, &hi, &LocalParams::default().max_iters(300)).unwrap();
    let points = obj.points.as_ref().unwrap().lock().unwrap();
    assert_eq!(points.len(), r.evals);
    for x in points.iter() {
        assert!(x[1] == 0.3 && x[4] == 0.3, "frozen coordinate moved: {x:?}");
        assert!(x
            .iter()
            .zip(lo.iter().zip(&hi))
            .all(|(v, (l, h))| l <= v && v <= h));
    }
    drop(points);
    assert_eq!((r.x[1], r.x[4]), (0.3, 0.3));
    assert!(r.value < r.initial_value, "{r}");
    // With every variable frozen there is nothing to do: one evaluation.
    let r = minimize_box(&obj, &x0, &x0, &x0, &LocalParams::default()).unwrap();
    assert_eq!(
        (r.stop, r.evals, r.iters),
        (LocalStop::GradientTolerance, 1, 0)
    );
}

#[test]
fn budget_is_never_exceeded() {
    let d = 10;
    let (lo, hi) = (vec![-2.0; d], vec![2.0; d]);
    for budget in [1, 2, 3, 5, 8, 13, 40, 120] {
        let obj = Counted::new(rosen_obj(d));
        let p = LocalParams::default().max_evals(budget).max_iters(10_000);
        let r = minimize_box(&obj, &standard_start(d), &lo, &hi, &p).unwrap();
        assert!(
            obj.calls() <= budget,
            "budget {budget}: {} calls",
            obj.calls()
        );
        assert_eq!(r.evals, obj.calls());
        assert_eq!(r.stop, LocalStop::MaxEvals, "budget {budget}: {r}");
        assert!(r.value <= r.initial_value);
    }
}

#[test]
fn one_test_per_stop_reason() {
    let d = 4;
    let (lo, hi) = (vec![-INF; d], vec![INF; d]);
    let x0 = standard_start(d);
    let obj = rosen_obj(d);
    let run = |p: LocalParams| minimize_box(&obj, &x0, &lo, &hi, &p).unwrap();
    let r = run(LocalParams::default().max_iters(3));
    assert_eq!((r.stop, r.iters), (LocalStop::MaxIters, 3));
    let r = run(LocalParams::default().f_tol(1e-2).grad_tol(0.0));
    assert_eq!(r.stop, LocalStop::FunctionTolerance, "{r}");
    let r = run(LocalParams::default().max_evals(4));
    assert_eq!(r.stop, LocalStop::MaxEvals);
    let r = run(LocalParams::default().max_iters(1000).grad_tol(1e-6));
    assert_eq!(r.stop, LocalStop::GradientTolerance, "{r}");
    assert!(r.proj_grad <= 1e-6);
    // A gradient of the wrong sign: no step decreases f along -g.
    let wrong = WithGradient::new(
        1,
        |x: &[f64]| x[0] * x[0],
        |x: &[f64], g: &mut [f64]| g[0] = -2.0 * x[0],
    );
    let r = minimize_box(&wrong, &[1.0], &[-INF], &[INF], &LocalParams::default()).unwrap();
    assert_eq!(
        (r.stop, r.x[0], r.iters),
        (LocalStop::LineSearchFailed, 1.0, 0)
    );
    for s in [LocalStop::GradientTolerance, LocalStop::LineSearchFailed] {
        assert!(!s.to_string().is_empty());
    }
    assert!(r.to_string().contains("line search"));
}

#[test]
fn non_finite_trial_values_are_failed_steps() {
    // (x + 1)^2 is NaN left of -0.5: the solver must stay in the finite region.
    let f = |x: &[f64]| {
        if x[0] < -0.5 {
            f64::NAN
        } else {
            (x[0] + 1.0).powi(2)
        }
    };
    let obj = Counted::recording(FiniteDiff::new(1, f).with_bounds(&[-0.5], &[INF]).unwrap());
    let r = minimize_box(&obj, &[2.0], &[-INF], &[INF], &LocalParams::default()).unwrap();
    assert!(r.value.is_finite() && r.value < r.initial_value, "{r}");
    assert!(r.x[0] >= -0.5 && r.x[0] < -0.49, "{r}");
}

#[test]
fn runs_are_deterministic() {
    let d = 10;
    let obj = DualFn::new(d, rosen::<f64>, rosen::<Dual>);
    let (lo, hi) = (vec![-2.0; d], vec![0.9; d]);
    let p = LocalParams::default().max_iters(300);
    let a = minimize_box(&obj, &standard_start(d), &lo, &hi, &p).unwrap();
    let b = minimize_box(&obj, &standard_start(d), &lo, &hi, &p).unwrap();
    assert_eq!(a, b);
}

#[test]
fn minimize_many_equals_sequential_runs_with_1_and_2_threads() {
    let d = 5;
    let obj = rosen_obj(d);
    let (lo, hi) = (vec![-2.0; d], vec![1.5; d]);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let starts: Vec<f64> = (0..16 * d).map(|_| rng.random_range(-2.5..2.5)).collect();
    let p = LocalParams::default().max_iters(200);
    let many = in_pool(2, || minimize_many(&obj, &starts, &lo, &hi, &p).unwrap());
    assert_eq!(many.len(), 16);
    assert_eq!(
        in_pool(1, || minimize_many(&obj, &starts, &lo, &hi, &p).unwrap()),
        many
    );
    for (row, r) in starts.chunks(d).zip(&many) {
        assert_eq!(r, &minimize_box(&obj, row, &lo, &hi, &p).unwrap());
    }
    assert!(minimize_many(&obj, &[], &lo, &hi, &p).unwrap().is_empty());
}

#[test]
fn bad_inputs_are_errors_before_any_evaluation() {
    let obj = Counted::new(rosen_obj(2));
    let p = LocalParams::default();
    let (lo, hi) = ([-1.0, -1.0], [1.0, 1.0]);
    let x0 = [0.0, 0.0];
    let param = |e: Error| match e {
        Error::InvalidParam { name, .. } => name,
        e => panic!("expected InvalidParam, got {e}"),
    };
    let e = |x0: &[f64], lo: &[f64], hi: &[f64], p: &LocalParams| {
        minimize_box(&obj, x0, lo, hi, p).unwrap_err()
    };
    assert!(matches!(e(&[0.0], &lo, &hi, &p), Error::Shape(_)));
    assert!(matches!(e(&x0, &[0.0], &hi, &p), Error::Shape(_)));
    assert!(matches!(e(&x0, &lo, &[1.0; 3], &p), Error::Shape(_)));
    assert_eq!(param(e(&x0, &[2.0, 0.0], &hi, &p)), "lower");
    assert_eq!(param(e(&x0, &[f64::NAN, 0.0], &hi, &p)), "lower");
    assert_eq!(param(e(&x0, &[INF, 0.0], &[INF, 1.0], &p)), "lower");
    assert_eq!(param(e(&x0, &lo, &[1.0, f64::NAN], &p)), "upper");
    assert_eq!(param(e(&[f64::NAN, 0.0], &lo, &hi, &p)), "x0");
    assert_eq!(param(e(&[INF, 0.0], &lo, &hi, &p)), "x0");
    for (bad, name) in [
        (p.clone().max_iters(0), "max_iters"),
        (p.clone().max_evals(0), "max_evals"),
        (p.clone().memory(0), "memory"),
        (p.clone().grad_tol(-1.0), "grad_tol"),
        (p.clone().f_tol(f64::NAN), "f_tol"),
    ] {
        assert_eq!(param(e(&x0, &lo, &hi, &bad)), name);
    }
    assert!(matches!(
        minimize_many(&obj, &[0.0; 3], &lo, &hi, &p),
        Err(Error::Shape(_))
    ));
    assert_eq!(obj.calls(), 0, "errors come before the first evaluation");
    // x0 outside the box is clipped, not an error.
    let r = minimize_box(&obj, &[5.0, -5.0], &lo, &hi, &p.clone().max_evals(1)).unwrap();
    assert_eq!(r.x, vec![1.0, -1.0]);
}

#[test]
fn non_finite_start_value_names_x0() {
    let obj = WithGradient::new(
        2,
        |_: &[f64]| f64::NAN,
        |_: &[f64], g: &mut [f64]| g.fill(0.0),
    );
    let err = minimize_box(
        &obj,
        &[0.25, 0.5],
        &[0.0; 2],
        &[1.0; 2],
        &LocalParams::default(),
    )
    .unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(err, Error::Function(_)) && msg.contains("[0.25, 0.5]"),
        "{msg}"
    );
    // Through minimize_many: the first bad row is reported.
    let f = |x: &[f64]| {
        if x[0] > 0.5 {
            f64::INFINITY
        } else {
            x[0] * x[0]
        }
    };
    let obj = FiniteDiff::new(1, f);
    let err = minimize_many(
        &obj,
        &[0.1, 0.7, 0.9],
        &[0.0],
        &[1.0],
        &LocalParams::default(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("[0.7]"), "{err}");
}
