//! Finite differences against dual numbers, inside and at the bounds; [`DualFn`] re-entry.

use super::super::*;
use crate::autodiff::{Dual, Real};
use std::sync::atomic::{AtomicBool, Ordering};

/// `f(x) = sum_i sin(x_i) + x_0 x_1^2`: `|d^3 f / dx_i^3| <= 1` along every coordinate.
fn fd_fixture<T: Real>(x: &[T]) -> T {
    let mut s = x[0] * x[1] * x[1];
    for &v in x {
        s += v.sin();
    }
    s
}

/// Error bound for coordinate `i` of the gradient of [`fd_fixture`] (`M3 = 1`), with
/// `e_f = 4 d EPS max|f|` the error of one evaluation: central `h^2 / 6 + e_f / h`,
/// one-sided (step `h` shrunk to half the room when needed) `h^2 + 4 e_f / h`.
fn fd_tolerance(x: &[f64], lo: &[f64], hi: &[f64], i: usize, fmax: f64) -> f64 {
    let e_f = 4.0 * x.len() as f64 * f64::EPSILON * fmax;
    let h = f64::EPSILON.cbrt() * x[i].abs().max(1.0);
    let (down, up) = (x[i] - lo[i], hi[i] - x[i]);
    if down >= h && up >= h {
        h * h / 6.0 + e_f / h
    } else {
        let h = h.min(0.5 * down.max(up));
        h * h + 4.0 * e_f / h
    }
}

#[test]
fn finite_diff_matches_dual_inside_and_at_bounds() {
    let d = 5;
    // Coordinate 3 has a box narrower than two steps (shrunk steps); 4 is frozen.
    let lo = [-1.0, 0.0, -2.0, 0.5, 0.25];
    let hi = [1.0, 2.0, 2.0, 0.5 + 4e-6, 0.25];
    let outside = AtomicBool::new(false);
    let f = |x: &[f64]| {
        if x.iter()
            .zip(lo.iter().zip(&hi))
            .any(|(v, (l, h))| v < l || v > h)
        {
            outside.store(true, Ordering::Relaxed);
        }
        fd_fixture(x)
    };
    let fd = FiniteDiff::new(d, f).with_bounds(&lo, &hi).unwrap();
    let exact = DualFn::new(d, fd_fixture::<f64>, fd_fixture::<Dual>);
    let points = [
        [0.3, 1.0, 0.0, 0.5 + 1e-6, 0.25], // central on 0..3
        [-1.0, 2.0, 2.0, 0.5, 0.25],       // corner: one-sided
        [1.0 - 1e-7, 1e-9, -2.0 + 3e-6, 0.5 + 4e-6, 0.25], // less than a step of room
    ];
    for x in &points {
        let (mut g_fd, mut g_ex) = (vec![0.0; d], vec![0.0; d]);
        let f_fd = fd.value_grad(x, &mut g_fd);
        let f_ex = exact.value_grad(x, &mut g_ex);
        assert_eq!(f_fd, f_ex);
        for i in 0..4 {
            let tol = fd_tolerance(x, &lo, &hi, i, 8.0);
            assert!(
                (g_fd[i] - g_ex[i]).abs() <= tol,
                "x {x:?} coordinate {i}: fd {} exact {} tol {tol:e}",
                g_fd[i],
                g_ex[i]
            );
        }
        assert_eq!(
            g_fd[4], 0.0,
            "a frozen coordinate has no room for a difference"
        );
    }
    assert!(
        !outside.load(Ordering::Relaxed),
        "FiniteDiff evaluated outside the box"
    );
}

#[test]
fn finite_diff_unbounded_is_central() {
    let fd = FiniteDiff::new(2, fd_fixture::<f64>);
    let exact = DualFn::new(2, fd_fixture::<f64>, fd_fixture::<Dual>);
    let x = [2.5, -3.0];
    let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
    fd.value_grad(&x, &mut a);
    exact.value_grad(&x, &mut b);
    // Central truncation h^2 M3 / 6 with h = cbrt(EPS) |x_i|, plus rounding.
    let h = f64::EPSILON.cbrt() * 3.0;
    let tol = h * h / 6.0 + 2.0 * 8.0 * f64::EPSILON * 30.0 / h;
    for i in 0..2 {
        assert!((a[i] - b[i]).abs() <= tol, "{i}: {} vs {}", a[i], b[i]);
    }
}

#[test]
fn finite_diff_rejects_bad_bounds() {
    let f = |x: &[f64]| x[0];
    assert!(matches!(
        FiniteDiff::new(1, f).with_bounds(&[0.0, 1.0], &[1.0]),
        Err(crate::Error::Shape(_))
    ));
    assert!(matches!(
        FiniteDiff::new(1, f).with_bounds(&[2.0], &[1.0]),
        Err(crate::Error::InvalidParam { name: "lower", .. })
    ));
    assert!(FiniteDiff::new(1, f)
        .with_bounds(&[f64::NAN], &[1.0])
        .is_err());
}

#[test]
fn dual_fn_nested_call_does_not_panic() {
    // The inner objective borrows the same thread-local buffer: it must fall back.
    let inner = DualFn::new(1, |x: &[f64]| x[0] * x[0], |x: &[Dual]| x[0] * x[0]);
    let outer = DualFn::new(
        1,
        |x: &[f64]| x[0],
        |x: &[Dual]| {
            let mut g = [0.0];
            inner.value_grad(&[x[0].v], &mut g);
            x[0] * g[0]
        },
    );
    let mut g = [0.0];
    let f = outer.value_grad(&[3.0], &mut g);
    assert_eq!((f, g[0]), (18.0, 6.0));
}
