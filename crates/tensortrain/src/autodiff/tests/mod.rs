//! Dual numbers against analytic derivatives and central differences at random points; the
//! values against std, bit for bit; the conventions at non-differentiable points.

mod random;

use super::*;

const EPS: f64 = f64::EPSILON;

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

#[test]
fn dual_is_send_sync() {
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<Dual>();
}

// ---- the documented conventions ----

#[test]
fn min_max_ties_take_the_first_operand_and_nan_loses() {
    let (x, y) = (Dual::new(0.5, 2.0), Dual::new(0.5, -3.0));
    assert_eq!((x.min(y), y.min(x)), (x, y));
    assert_eq!((x.max(y), y.max(x)), (x, y));
    let nan = Dual::new(f64::NAN, 1.0);
    for (got, std) in [
        (nan.min(x), f64::NAN.min(0.5)),
        (x.min(nan), 0.5f64.min(f64::NAN)),
        (nan.max(x), f64::NAN.max(0.5)),
        (x.max(nan), 0.5f64.max(f64::NAN)),
    ] {
        assert_eq!(got, x);
        assert_eq!(std, 0.5);
    }
}

#[test]
fn clamp_passes_the_derivative_on_the_closed_interval_only() {
    let c = |v: f64| Dual::new(v, 2.0).clamp(-0.5, 0.8);
    assert_eq!(c(-0.5), Dual::new(-0.5, 2.0));
    assert_eq!(c(0.8), Dual::new(0.8, 2.0));
    assert_eq!(c(0.1), Dual::new(0.1, 2.0));
    assert_eq!(c(0.8 + 1e-12), Dual::new(0.8, 0.0));
    assert_eq!(c(-7.0), Dual::new(-0.5, 0.0));
    assert!(c(f64::NAN).v.is_nan());
}

#[test]
#[should_panic(expected = "min > max")]
fn clamp_with_inverted_bounds_panics_as_std_does() {
    Dual::variable(0.0).clamp(1.0, 0.0);
}

#[test]
fn asin_acos_at_the_ends_have_finite_values_and_infinite_slopes() {
    for s in [1.0f64, -1.0] {
        let (a, c) = (Dual::variable(s).asin(), Dual::variable(s).acos());
        assert_eq!((a.v, c.v), (s.asin(), s.acos()));
        assert!(a.v.is_finite() && c.v.is_finite());
        assert_eq!((a.d, c.d), (f64::INFINITY, f64::NEG_INFINITY));
        // Unseeded: no 0 * inf.
        assert_eq!(Dual::constant(s).asin().d, 0.0);
        assert_eq!(Dual::constant(s).acos().d, 0.0);
        // Just outside: NaN, as the value.
        let o = Dual::variable(s * (1.0 + EPS)).acos();
        assert!(o.v.is_nan() && o.d.is_nan());
        // A cosine that rounding pushed past 1: clamp first, and the slope is 0.
        let k = Dual::variable(s * (1.0 + EPS)).clamp(-1.0, 1.0).acos();
        assert_eq!(k, Dual::constant(s.acos()));
    }
    assert_eq!(Dual::variable(0.0).sqrt().d, f64::INFINITY);
}

#[test]
fn abs_signum_and_the_origin_of_atan2_and_hypot() {
    for z in [0.0f64, -0.0] {
        let a = Dual::new(z, 3.0).abs();
        assert_eq!((a.v.to_bits(), a.d), (0.0f64.to_bits(), 3.0), "abs({z})");
        assert_eq!(
            Dual::new(-z - 1.0, 3.0).abs(),
            Dual::new(z.abs() + 1.0, -3.0)
        );
    }
    for v in [-2.0f64, -0.0, 0.0, 3.0, f64::INFINITY] {
        let s = Dual::new(v, 5.0).signum();
        assert_eq!(
            (s.v.to_bits(), s.d),
            (v.signum().to_bits(), 0.0),
            "signum({v})"
        );
    }
    assert!(Dual::new(f64::NAN, 1.0).signum().v.is_nan());
    for (y, x) in [(0.0f64, 0.0f64), (0.0, -0.0), (-0.0, -0.0)] {
        let (dy, dx) = (Dual::new(y, 1.0), Dual::new(x, -2.0));
        let t = dy.atan2(dx);
        assert_eq!((t.v.to_bits(), t.d), (y.atan2(x).to_bits(), 0.0));
        assert_eq!(dy.hypot(dx), Dual::constant(0.0));
    }
}

#[test]
fn powers_at_the_extremes() {
    // `n - 1` would overflow for i32::MIN.
    let p = Dual::variable(1.0).powi(i32::MIN);
    assert_eq!(p, Dual::new(1.0, i32::MIN as f64));
    // 2^(n-1) underflows to 0 and 0.5^(n-1) overflows: an exponent that wrapped to
    // i32::MAX would swap the two.
    assert_eq!(Dual::variable(2.0).powi(i32::MIN), Dual::new(0.0, 0.0));
    let r = Dual::variable(0.5).powi(i32::MIN);
    assert_eq!(r, Dual::new(f64::INFINITY, f64::NEG_INFINITY));
    let q = Dual::variable(-1.0).powi(i32::MAX);
    assert_eq!(q, Dual::new(-1.0, i32::MAX as f64));
    // x^0 = 1 is a constant everywhere, as f64 defines it.
    for v in [0.0, -2.0, f64::NAN, f64::INFINITY] {
        assert_eq!(Dual::variable(v).powi(0), Dual::constant(v.powi(0)));
        assert_eq!(Dual::variable(v).powf(0.0), Dual::constant(v.powf(0.0)));
    }
}
