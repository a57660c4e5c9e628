//! Dual numbers against analytic derivatives; finite differences against dual numbers.

use super::super::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// Relative agreement to a few ulps: each elementary function is correctly rounded to
/// about 1 ulp and the derivative formula adds a couple more roundings.
fn close(got: f64, want: f64) -> bool {
    (got - want).abs() <= 8.0 * f64::EPSILON * want.abs().max(1.0)
}

fn check(name: &str, got: Dual, v: f64, d: f64) {
    assert!(
        close(got.v, v) && close(got.d, d),
        "{name}: got ({}, {}), want ({v}, {d})",
        got.v,
        got.d
    );
}

#[test]
fn unary_functions_match_analytic_derivatives() {
    for &x in &[0.3, 0.7, 1.5, 2.9] {
        let a = Dual::variable(x);
        check("sqrt", a.sqrt(), x.sqrt(), 0.5 / x.sqrt());
        check("exp", a.exp(), x.exp(), x.exp());
        check("ln", a.ln(), x.ln(), 1.0 / x);
        check("powi3", a.powi(3), x.powi(3), 3.0 * x * x);
        check("powi-2", a.powi(-2), x.powi(-2), -2.0 * x.powi(-3));
        check("powi0", a.powi(0), 1.0, 0.0);
        check("powf", a.powf(2.5), x.powf(2.5), 2.5 * x.powf(1.5));
        check("sin", a.sin(), x.sin(), x.cos());
        check("cos", a.cos(), x.cos(), -x.sin());
        let c = x.cos();
        check("tan", a.tan(), x.tan(), 1.0 / (c * c));
        let t = x.tanh();
        check("tanh", a.tanh(), t, 1.0 - t * t);
        check("atan", a.atan(), x.atan(), 1.0 / (1.0 + x * x));
        check("abs+", a.abs(), x, 1.0);
        check("abs-", (-a).abs(), x, 1.0);
        check("neg", -a, -x, -1.0);
    }
}

#[test]
fn binary_functions_match_analytic_partials() {
    let (x, y) = (0.8, -1.3);
    // Seed x, then y: the d part is each partial derivative in turn.
    let dx = |f: &dyn Fn(Dual, Dual) -> Dual| f(Dual::variable(x), Dual::constant(y));
    let dy = |f: &dyn Fn(Dual, Dual) -> Dual| f(Dual::constant(x), Dual::variable(y));
    let r2 = x * x + y * y;
    let atan2 = |a: Dual, b: Dual| a.atan2(b);
    check("atan2/y", dx(&atan2), x.atan2(y), y / r2);
    check("atan2/x", dy(&atan2), x.atan2(y), -x / r2);
    let hypot = |a: Dual, b: Dual| a.hypot(b);
    check("hypot/x", dx(&hypot), x.hypot(y), x / r2.sqrt());
    check("hypot/y", dy(&hypot), x.hypot(y), y / r2.sqrt());
    let min = |a: Dual, b: Dual| a.min(b);
    check("min/x", dx(&min), y, 0.0);
    check("min/y", dy(&min), y, 1.0);
    let max = |a: Dual, b: Dual| a.max(b);
    check("max/x", dx(&max), x, 1.0);
    let mul = |a: Dual, b: Dual| a * b;
    check("mul/x", dx(&mul), x * y, y);
    let div = |a: Dual, b: Dual| a / b;
    check("div/x", dx(&div), x / y, 1.0 / y);
    check("div/y", dy(&div), x / y, -x / (y * y));
    let sub = |a: Dual, b: Dual| a - b;
    check("sub/y", dy(&sub), x - y, -1.0);
    let add = |a: Dual, b: Dual| a + b;
    check("add/y", dy(&add), x + y, 1.0);
}

#[test]
fn mixed_f64_ops_and_assign_ops() {
    let x = 1.7;
    let a = Dual::variable(x);
    check("f+d", 2.0 + a, 2.0 + x, 1.0);
    check("f-d", 2.0 - a, 2.0 - x, -1.0);
    check("f*d", 2.0 * a, 2.0 * x, 2.0);
    check("f/d", 2.0 / a, 2.0 / x, -2.0 / (x * x));
    check("d+f", a + 2.0, x + 2.0, 1.0);
    check("d-f", a - 2.0, x - 2.0, 1.0);
    check("d*f", a * 2.0, 2.0 * x, 2.0);
    check("d/f", a / 2.0, x / 2.0, 0.5);
    let mut b = a;
    b += a; // 2x
    b *= a; // 2x^2
    b -= 1.0; // 2x^2 - 1
    b /= a; // 2x - 1/x
    b *= 3.0; // 6x - 3/x
    b += 0.5;
    b /= 2.0; // 3x - 1.5/x + 0.25
    b -= a; // 2x - 1.5/x + 0.25
    check("assign", b, 2.0 * x - 1.5 / x + 0.25, 2.0 + 1.5 / (x * x));
}

#[test]
fn unseeded_singular_points_give_zero_derivative() {
    let z = Dual::constant(0.0);
    assert_eq!(z.sqrt().d, 0.0);
    assert_eq!(z.ln().d, 0.0);
    assert_eq!(z.powf(0.5).d, 0.0);
    assert_eq!(z.hypot(z).d, 0.0);
    assert_eq!(z.atan2(z).d, 0.0);
}

/// The same generic code on f64 and Dual gives the same value.
fn mixed_cost<T: Real>(x: &[T]) -> T {
    let s = x[0].sin() * x[1].exp() + (x[2] * x[2] + 1.0).ln();
    s + x[0].hypot(x[1]).sqrt() * x[2].tanh() + x[1].atan2(x[2]).cos() - x[2].powi(3) / 4.0
}

#[test]
fn real_trait_gives_same_values_on_both_types() {
    let x = [0.4, -0.2, 1.1];
    let xd: Vec<Dual> = x.iter().map(|&v| Dual::constant(v)).collect();
    assert_eq!(mixed_cost(&x), mixed_cost(&xd).v);
    assert_eq!(<f64 as Real>::from_f64(2.0).value(), 2.0);
}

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
