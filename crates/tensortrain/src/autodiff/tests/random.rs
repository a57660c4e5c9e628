//! Every function at random points: values against std bit for bit, derivatives against
//! analytic ones and against central differences with derived error bounds.

use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Random points per function.
const POINTS: usize = 200;

/// Distance that samples keep from a kink: more than the widest difference step used below
/// (`cbrt(EPS) * 3 = 2e-5`), so that no difference straddles one.
const KINK_GAP: f64 = 1e-4;

/// One unary function as std, [`Real`] on `f64` and [`Real`] on [`Dual`] give it, with an
/// analytic derivative written independently of the implementation and the magnitudes that
/// the error bounds of the tests need.
struct Unary {
    name: &'static str,
    /// Samples are uniform on `[lo, hi]`, at least [`KINK_GAP`] away from `kinks`.
    lo: f64,
    hi: f64,
    kinks: &'static [f64],
    std: fn(f64) -> f64,
    real: fn(f64) -> f64,
    dual: fn(Dual) -> Dual,
    /// `f'(x)`.
    d1: fn(f64) -> f64,
    /// `|f''(x)|` and `|f'''(x)|`.
    d2: fn(f64) -> f64,
    d3: fn(f64) -> f64,
    /// How far `d1` and the dual derivative may differ, relative to `|f'|`, in units of
    /// `EPS`: the roundings of both formulas and the condition of the longer one.
    ulps: fn(f64) -> f64,
}

fn unary_cases() -> Vec<Unary> {
    fn zero(_: f64) -> f64 {
        0.0
    }
    fn two(_: f64) -> f64 {
        2.0
    }
    // atan''(t) and atan'''(t), also used for atan2 below.
    fn atan2nd(t: f64) -> f64 {
        -2.0 * t / (1.0 + t * t).powi(2)
    }
    fn atan3rd(t: f64) -> f64 {
        (6.0 * t * t - 2.0) / (1.0 + t * t).powi(3)
    }
    macro_rules! powi {
        ($n:literal, $lo:expr, $hi:expr) => {
            Unary {
                name: concat!("powi(", $n, ")"),
                lo: $lo,
                hi: $hi,
                kinks: &[],
                std: |x| x.powi($n),
                real: |x| <f64 as Real>::powi(x, $n),
                dual: |x| <Dual as Real>::powi(x, $n),
                d1: |x| $n as f64 * x.powf($n as f64 - 1.0),
                d2: |x| ($n as f64 * ($n as f64 - 1.0) * x.powi($n - 2)).abs(),
                d3: |x| ($n as f64 * ($n as f64 - 1.0) * ($n as f64 - 2.0) * x.powi($n - 3)).abs(),
                // powi multiplies about 2 log2|n| times; powf is within an ulp.
                ulps: |_| 4.0 + 2.0 * ($n as f64).abs(),
            }
        };
    }
    vec![
        Unary {
            name: "sqrt",
            lo: 0.2,
            hi: 5.0,
            kinks: &[],
            std: f64::sqrt,
            real: <f64 as Real>::sqrt,
            dual: <Dual as Real>::sqrt,
            d1: |x| 1.0 / (2.0 * x.sqrt()),
            d2: |x| 0.25 * x.powf(-1.5),
            d3: |x| 0.375 * x.powf(-2.5),
            ulps: two,
        },
        Unary {
            name: "exp",
            lo: -3.0,
            hi: 3.0,
            kinks: &[],
            std: f64::exp,
            real: <f64 as Real>::exp,
            dual: <Dual as Real>::exp,
            d1: f64::exp,
            d2: f64::exp,
            d3: f64::exp,
            ulps: two,
        },
        Unary {
            name: "ln",
            lo: 0.2,
            hi: 5.0,
            kinks: &[],
            std: f64::ln,
            real: <f64 as Real>::ln,
            dual: <Dual as Real>::ln,
            d1: |x| x.powi(-1),
            d2: |x| x.powi(-2),
            d3: |x| 2.0 * x.powi(-3),
            ulps: two,
        },
        powi!(-3, 0.3, 3.0),
        powi!(-1, -3.0, -0.3),
        powi!(1, -3.0, 3.0),
        powi!(2, -3.0, 3.0),
        powi!(5, -2.0, 2.0),
        Unary {
            name: "powf(2.5)",
            lo: 0.2,
            hi: 4.0,
            kinks: &[],
            std: |x| x.powf(2.5),
            real: |x| <f64 as Real>::powf(x, 2.5),
            dual: |x| <Dual as Real>::powf(x, 2.5),
            d1: |x| 2.5 * x * x.sqrt(),
            d2: |x| 3.75 * x.sqrt(),
            d3: |x| 1.875 / x.sqrt(),
            ulps: |_| 4.0,
        },
        Unary {
            name: "sin",
            lo: -7.0,
            hi: 7.0,
            kinks: &[],
            std: f64::sin,
            real: <f64 as Real>::sin,
            dual: <Dual as Real>::sin,
            d1: f64::cos,
            d2: |x| x.sin().abs(),
            d3: |x| x.cos().abs(),
            ulps: two,
        },
        Unary {
            name: "cos",
            lo: -7.0,
            hi: 7.0,
            kinks: &[],
            std: f64::cos,
            real: <f64 as Real>::cos,
            dual: <Dual as Real>::cos,
            d1: |x| -x.sin(),
            d2: |x| x.cos().abs(),
            d3: |x| x.sin().abs(),
            ulps: two,
        },
        Unary {
            name: "sin_cos.0",
            lo: -7.0,
            hi: 7.0,
            kinks: &[],
            std: f64::sin,
            real: |x| <f64 as Real>::sin_cos(x).0,
            dual: |x| <Dual as Real>::sin_cos(x).0,
            d1: f64::cos,
            d2: |x| x.sin().abs(),
            d3: |x| x.cos().abs(),
            ulps: two,
        },
        Unary {
            name: "sin_cos.1",
            lo: -7.0,
            hi: 7.0,
            kinks: &[],
            std: f64::cos,
            real: |x| <f64 as Real>::sin_cos(x).1,
            dual: |x| <Dual as Real>::sin_cos(x).1,
            d1: |x| -x.sin(),
            d2: |x| x.cos().abs(),
            d3: |x| x.sin().abs(),
            ulps: two,
        },
        Unary {
            name: "tan",
            lo: -1.2,
            hi: 1.2,
            kinks: &[],
            std: f64::tan,
            real: <f64 as Real>::tan,
            dual: <Dual as Real>::tan,
            d1: |x| x.cos().powi(-2),
            d2: |x| {
                let t = x.tan();
                (2.0 * t * (1.0 + t * t)).abs()
            },
            d3: |x| {
                let t = x.tan();
                2.0 * (1.0 + t * t) * (1.0 + 3.0 * t * t)
            },
            // tan and cos within an ulp each; |x (1 + t^2) / t| < 4 on this range.
            ulps: |_| 8.0,
        },
        Unary {
            name: "tanh",
            lo: -3.0,
            hi: 3.0,
            kinks: &[],
            std: f64::tanh,
            real: <f64 as Real>::tanh,
            dual: <Dual as Real>::tanh,
            d1: |x| x.cosh().powi(-2),
            d2: |x| {
                let t = x.tanh();
                (2.0 * t * (1.0 - t * t)).abs()
            },
            d3: |x| {
                let t = x.tanh();
                ((6.0 * t * t - 2.0) * (1.0 - t * t)).abs()
            },
            // `1 - t^2` cancels as t -> 1: relative error 2 t^2 / (1 - t^2) ulps.
            ulps: |x| {
                let t = x.tanh();
                4.0 + 4.0 * t * t / (1.0 - t * t)
            },
        },
        Unary {
            name: "asin",
            lo: -0.95,
            hi: 0.95,
            kinks: &[],
            std: f64::asin,
            real: <f64 as Real>::asin,
            dual: <Dual as Real>::asin,
            d1: |x| 1.0 / (1.0 - x * x).sqrt(),
            d2: |x| (x / (1.0 - x * x).powf(1.5)).abs(),
            d3: |x| (1.0 + 2.0 * x * x) / (1.0 - x * x).powf(2.5),
            // `1 - x * x` loses x^2 / (1 - x^2) ulps to cancellation.
            ulps: |x| 4.0 + 2.0 * x * x / (1.0 - x * x),
        },
        Unary {
            name: "acos",
            lo: -0.95,
            hi: 0.95,
            kinks: &[],
            std: f64::acos,
            real: <f64 as Real>::acos,
            dual: <Dual as Real>::acos,
            d1: |x| -1.0 / (1.0 - x * x).sqrt(),
            d2: |x| (x / (1.0 - x * x).powf(1.5)).abs(),
            d3: |x| (1.0 + 2.0 * x * x) / (1.0 - x * x).powf(2.5),
            ulps: |x| 4.0 + 2.0 * x * x / (1.0 - x * x),
        },
        Unary {
            name: "atan",
            lo: -10.0,
            hi: 10.0,
            kinks: &[],
            std: f64::atan,
            real: <f64 as Real>::atan,
            dual: <Dual as Real>::atan,
            d1: |x| 1.0 / (1.0 + x * x),
            d2: |x| atan2nd(x).abs(),
            d3: |x| atan3rd(x).abs(),
            ulps: two,
        },
        Unary {
            name: "abs",
            lo: -3.0,
            hi: 3.0,
            kinks: &[0.0],
            std: f64::abs,
            real: <f64 as Real>::abs,
            dual: <Dual as Real>::abs,
            d1: |x| if x < 0.0 { -1.0 } else { 1.0 },
            d2: zero,
            d3: zero,
            ulps: zero,
        },
        Unary {
            name: "signum",
            lo: -3.0,
            hi: 3.0,
            kinks: &[0.0],
            std: f64::signum,
            real: <f64 as Real>::signum,
            dual: <Dual as Real>::signum,
            d1: zero,
            d2: zero,
            d3: zero,
            ulps: zero,
        },
        Unary {
            name: "clamp(-0.5, 0.8)",
            lo: -2.0,
            hi: 2.0,
            kinks: &[-0.5, 0.8],
            std: |x| x.clamp(-0.5, 0.8),
            real: |x| <f64 as Real>::clamp(x, -0.5, 0.8),
            dual: |x| <Dual as Real>::clamp(x, -0.5, 0.8),
            d1: |x| if (-0.5..=0.8).contains(&x) { 1.0 } else { 0.0 },
            d2: zero,
            d3: zero,
            ulps: zero,
        },
    ]
}

/// A uniform sample of `[lo, hi]` at least [`KINK_GAP`] away from every kink.
fn sample(rng: &mut ChaCha8Rng, lo: f64, hi: f64, kinks: &[f64]) -> f64 {
    loop {
        let x = rng.random_range(lo..=hi);
        if kinks.iter().all(|k| (x - k).abs() > KINK_GAP) {
            return x;
        }
    }
}

/// Central difference of `f` at `x` and the bound on its distance from `f'(x)`.
///
/// With `h0 = cbrt(EPS) max(1, |x|)` the points `x± = fl(x ± h0)` are what `f` sees; their
/// divided difference is `f'(c) + h² f'''(ξ) / 6` for the centre `c = (x+ + x-) / 2` and
/// `h = (x+ - x-) / 2` (Taylor about `c`), and `|c - x| <= EPS (|x| + h0) / 2` moves
/// `f'` by at most that times `|f''|`. Each evaluation is within 2 ulp (`2 EPS |f|`) of
/// `f`, which adds `2 EPS max|f| / h`; the last subtraction and division add `4 EPS |f'|`.
/// `m2` and `m3` are `|f''|` and `|f'''|` at `x` (and at `x±` for `m3`), not maxima over the
/// interval, so the bound is doubled: across `[x-, x+]` they change by a relative `O(h)`,
/// since every sample stays at least 0.05 away from a singularity.
fn central_difference(f: impl Fn(f64) -> f64, x: f64, m2: f64, m3: f64, d: f64) -> (f64, f64) {
    let h0 = EPS.cbrt() * x.abs().max(1.0);
    let (xp, xm) = (x + h0, x - h0);
    let (fp, fm) = (f(xp), f(xm));
    let fd = (fp - fm) / (xp - xm);
    let h = 0.5 * (xp - xm);
    let bound = h * h / 6.0 * m3
        + 2.0 * EPS * fp.abs().max(fm.abs()) / h
        + 0.5 * EPS * (x.abs() + h0) * m2
        + 4.0 * EPS * d.abs();
    (fd, 2.0 * bound)
}

#[test]
fn unary_values_are_std_bit_for_bit() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for c in unary_cases() {
        for _ in 0..POINTS {
            let x = rng.random_range(c.lo..=c.hi);
            let want = (c.std)(x).to_bits();
            assert_eq!((c.real)(x).to_bits(), want, "{} at {x}", c.name);
            assert_eq!((c.dual)(Dual::variable(x)).v.to_bits(), want, "{}", c.name);
            assert_eq!((c.dual)(Dual::constant(x)), Dual::constant((c.std)(x)));
        }
    }
}

#[test]
fn unary_derivatives_match_analytic_ones_at_random_points() {
    let mut rng = ChaCha8Rng::seed_from_u64(22);
    for c in unary_cases() {
        for _ in 0..POINTS {
            let x = sample(&mut rng, c.lo, c.hi, c.kinks);
            let (got, want) = ((c.dual)(Dual::variable(x)).d, (c.d1)(x));
            let tol = (c.ulps)(x) * EPS * want.abs();
            assert!(
                (got - want).abs() <= tol,
                "{} at {x}: dual {got}, analytic {want}, tol {tol:e}",
                c.name
            );
            // The derivative is linear in the seed.
            let scaled = (c.dual)(Dual::new(x, -2.5)).d;
            assert!((scaled + 2.5 * got).abs() <= 2.0 * EPS * scaled.abs());
        }
    }
}

#[test]
fn unary_derivatives_match_central_differences_at_random_points() {
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    for c in unary_cases() {
        for _ in 0..POINTS {
            let x = sample(&mut rng, c.lo, c.hi, c.kinks);
            let d = (c.dual)(Dual::variable(x)).d;
            let h = EPS.cbrt() * x.abs().max(1.0);
            let m3 = [x - h, x, x + h].map(c.d3).into_iter().fold(0.0, f64::max);
            let (fd, tol) = central_difference(c.real, x, (c.d2)(x), m3, d);
            assert!(
                (fd - d).abs() <= tol,
                "{} at {x}: dual {d}, difference {fd}, tol {tol:e}",
                c.name
            );
        }
    }
}

/// One function of two variables `f(a, b)`, as [`Unary`], with both partials.
struct Binary {
    name: &'static str,
    /// Samples: `|a|, |b|` uniform on `[lo, hi]` with random signs (`signed`) or `a, b`
    /// uniform on `[-hi, hi]` at least [`KINK_GAP`] apart (`!signed`).
    lo: f64,
    hi: f64,
    signed: bool,
    std: fn(f64, f64) -> f64,
    real: fn(f64, f64) -> f64,
    dual: fn(Dual, Dual) -> Dual,
    /// `(∂f/∂a, ∂f/∂b)`.
    d1: fn(f64, f64) -> (f64, f64),
    /// `|∂²f/∂a²|, |∂²f/∂b²|` and the third derivatives likewise.
    d2: fn(f64, f64) -> (f64, f64),
    d3: fn(f64, f64) -> (f64, f64),
    ulps: f64,
}

fn binary_cases() -> Vec<Binary> {
    fn zeros(_: f64, _: f64) -> (f64, f64) {
        (0.0, 0.0)
    }
    fn atan2nd(t: f64) -> f64 {
        -2.0 * t / (1.0 + t * t).powi(2)
    }
    fn atan3rd(t: f64) -> f64 {
        (6.0 * t * t - 2.0) / (1.0 + t * t).powi(3)
    }
    vec![
        // atan2(a, b) = atan(a / b) + const along a, and const - atan(b / a) along b.
        Binary {
            name: "atan2",
            lo: 0.3,
            hi: 3.0,
            signed: true,
            std: f64::atan2,
            real: <f64 as Real>::atan2,
            dual: <Dual as Real>::atan2,
            d1: |a, b| (b / (a * a + b * b), -a / (a * a + b * b)),
            d2: |a, b| {
                (
                    (atan2nd(a / b) / (b * b)).abs(),
                    (atan2nd(b / a) / (a * a)).abs(),
                )
            },
            d3: |a, b| {
                (
                    (atan3rd(a / b) / b.powi(3)).abs(),
                    (atan3rd(b / a) / a.powi(3)).abs(),
                )
            },
            ulps: 2.0,
        },
        Binary {
            name: "hypot",
            lo: 0.3,
            hi: 3.0,
            signed: true,
            std: f64::hypot,
            real: <f64 as Real>::hypot,
            dual: <Dual as Real>::hypot,
            d1: |a, b| {
                let r = (a * a + b * b).sqrt();
                (a / r, b / r)
            },
            d2: |a, b| {
                let r3 = (a * a + b * b).powf(1.5);
                (b * b / r3, a * a / r3)
            },
            d3: |a, b| {
                let r5 = (a * a + b * b).powf(2.5);
                ((3.0 * a * b * b / r5).abs(), (3.0 * b * a * a / r5).abs())
            },
            // `hypot` against `sqrt(a^2 + b^2)`: each within 2 ulp.
            ulps: 4.0,
        },
        Binary {
            name: "min",
            lo: 0.0,
            hi: 2.0,
            signed: false,
            std: f64::min,
            real: <f64 as Real>::min,
            dual: <Dual as Real>::min,
            d1: |a, b| if a <= b { (1.0, 0.0) } else { (0.0, 1.0) },
            d2: zeros,
            d3: zeros,
            ulps: 0.0,
        },
        Binary {
            name: "max",
            lo: 0.0,
            hi: 2.0,
            signed: false,
            std: f64::max,
            real: <f64 as Real>::max,
            dual: <Dual as Real>::max,
            d1: |a, b| if a >= b { (1.0, 0.0) } else { (0.0, 1.0) },
            d2: zeros,
            d3: zeros,
            ulps: 0.0,
        },
    ]
}

fn sample_pair(rng: &mut ChaCha8Rng, c: &Binary) -> (f64, f64) {
    if c.signed {
        let mut one = || {
            let v = rng.random_range(c.lo..=c.hi);
            if rng.random() {
                v
            } else {
                -v
            }
        };
        (one(), one())
    } else {
        let a = rng.random_range(-c.hi..=c.hi);
        (a, sample(rng, -c.hi, c.hi, &[a]))
    }
}

#[test]
fn binary_values_derivatives_and_differences_at_random_points() {
    let mut rng = ChaCha8Rng::seed_from_u64(24);
    for c in binary_cases() {
        for _ in 0..POINTS {
            let (a, b) = sample_pair(&mut rng, &c);
            let want = (c.std)(a, b).to_bits();
            assert_eq!((c.real)(a, b).to_bits(), want, "{} at ({a}, {b})", c.name);
            let da = (c.dual)(Dual::variable(a), Dual::constant(b));
            let db = (c.dual)(Dual::constant(a), Dual::variable(b));
            assert_eq!((da.v.to_bits(), db.v.to_bits()), (want, want), "{}", c.name);
            let (pa, pb) = (c.d1)(a, b);
            let ((m2a, m2b), (m3a, m3b)) = ((c.d2)(a, b), (c.d3)(a, b));
            for (axis, got, want, m2, m3) in [(0, da.d, pa, m2a, m3a), (1, db.d, pb, m2b, m3b)] {
                let tol = c.ulps * EPS * want.abs();
                assert!(
                    (got - want).abs() <= tol,
                    "{} at ({a}, {b}), partial {axis}: dual {got}, analytic {want}",
                    c.name
                );
                let (fd, tol) = if axis == 0 {
                    central_difference(|t| (c.real)(t, b), a, m2, m3, got)
                } else {
                    central_difference(|t| (c.real)(a, t), b, m2, m3, got)
                };
                assert!(
                    (fd - got).abs() <= tol,
                    "{} at ({a}, {b}), partial {axis}: dual {got}, difference {fd}, tol {tol:e}",
                    c.name
                );
            }
        }
    }
}
