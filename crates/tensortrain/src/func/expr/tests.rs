use super::*;
use crate::func::BatchFn;

fn eval(src: &str, x: &[f64]) -> f64 {
    Expr::parse(src, x.len())
        .unwrap_or_else(|e| panic!("{src}: {e}"))
        .eval(x)
}

fn parse_err(src: &str, ndim: usize) -> ParseError {
    match Expr::parse(src, ndim) {
        Err(e) => e,
        Ok(_) => panic!("{src} should not parse"),
    }
}

/// Tiny deterministic generator for test points (xorshift64*).
struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let u = (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
}

#[test]
fn precedence_and_associativity() {
    let x = [2.0, 3.0, 0.5];
    let table: &[(&str, f64)] = &[
        ("x0 + x1 * x2", 2.0 + 3.0 * 0.5),
        ("(x0 + x1) * x2", (2.0 + 3.0) * 0.5),
        ("x0 ^ x1 ^ x2", 2f64.powf(3f64.powf(0.5))),
        ("(x0 ^ x1) ^ x2", 2f64.powf(3.0).powf(0.5)),
        ("-x0 ^ 2", -4.0),
        ("(-x0) ^ 2", 4.0),
        ("-x0^x2", -(2f64.powf(0.5))),
        ("x0 ^ -x2", 2f64.powf(-0.5)),
        ("x1 / x0 / x2", 3.0 / 2.0 / 0.5),
        ("x1 - x0 - x2", 3.0 - 2.0 - 0.5),
        ("x0 * -x1", -6.0),
        ("-x0 * x1", -6.0),
        ("x1 - x0 ^ 2 * x2", 3.0 - 4.0 * 0.5),
        ("--x0", 2.0),
        ("+x0", 2.0),
        ("- - x0 - -x1", 5.0),
        ("x0^3", 8.0),
        ("x0^-2", 0.25),
        ("x2^10", 0.5f64.powi(10)),
        ("2 ^ 3 ^ 2", 512.0),
        ("-2 ^ 2", -4.0),
        ("2^-1", 0.5),
        ("2^-2^-1", 2f64.powf(-(2f64.powf(-1.0)))),
        ("1e-3 * 1000", 1.0),
        ("1.e1 + 1E1 + 0.25e+1", 22.5),
        (".5 + 1.5e1 + 2E+1 + 1.", 36.5),
        ("2 * pi", 2.0 * std::f64::consts::PI),
        ("e", std::f64::consts::E),
        ("e^x2", std::f64::consts::E.powf(0.5)),
        ("min(x1, x0, x2)", 0.5),
        ("max(x2, x0^3, x1)", 8.0),
        ("exp(-(x0^2 + x1^2))", (-13.0f64).exp()),
        (
            "sin(x0)^2 + cos(x0)^2",
            2f64.sin().powi(2) + 2f64.cos().powi(2),
        ),
    ];
    for &(src, want) in table {
        let got = eval(src, &x);
        assert!(
            (got - want).abs() <= 4.0 * f64::EPSILON * want.abs(),
            "{src}: got {got}, want {want}"
        );
    }
}

#[test]
fn every_function_matches_std() {
    type F = fn(f64) -> f64;
    let funcs: &[(&str, F)] = &[
        ("exp", f64::exp),
        ("log", f64::ln),
        ("sqrt", f64::sqrt),
        ("sin", f64::sin),
        ("cos", f64::cos),
        ("tan", f64::tan),
        ("tanh", f64::tanh),
        ("abs", f64::abs),
    ];
    let points = [-3.5, -1.0, -0.0, 0.0, 1e-300, 0.3, 1.0, 2.5, 700.0];
    for &(name, f) in funcs {
        let e = Expr::parse(&format!("{name}(x0)"), 1).unwrap();
        let xs: Vec<f64> = points.to_vec();
        let mut out = vec![0.0; xs.len()];
        e.eval_batch(&xs, &mut out);
        for (&x, &y) in xs.iter().zip(&out) {
            let want = f(x);
            assert!(
                y.to_bits() == want.to_bits() || (y.is_nan() && want.is_nan()),
                "{name}({x}) = {y}, std gives {want}"
            );
        }
    }
    let e = Expr::parse("min(x0, x1, 2)", 2).unwrap();
    assert_eq!(e.eval(&[3.0, -1.0]), -1.0);
    let e = Expr::parse("max(x0, x1)", 2).unwrap();
    assert_eq!(e.eval(&[3.0, -1.0]), 3.0);
}

#[test]
fn nan_passes_through() {
    assert!(eval("log(-1)", &[]).is_nan());
    assert!(eval("sqrt(x0)", &[-1.0]).is_nan());
    assert!(eval("log(x0) * 0", &[-1.0]).is_nan());
    assert_eq!(eval("1 / x0", &[0.0]), f64::INFINITY);
    for src in ["min(x0, 1)", "min(1, x0)", "max(x0, 1)", "max(1, x0)"] {
        assert!(eval(src, &[f64::NAN]).is_nan(), "{src}");
    }
    let e = Expr::parse("log(x0)", 1).unwrap();
    let mut out = vec![0.0; 3];
    e.eval_batch(&[1.0, -1.0, 1.0], &mut out);
    assert_eq!(out[0], 0.0);
    assert!(out[1].is_nan());
}

#[test]
fn errors_show_position_and_expectation() {
    let e = parse_err("x5 + 1", 3);
    assert_eq!(
        e.message(),
        "x5 is out of range: the expression has dim 3, variables x0..x2"
    );
    assert_eq!(e.position(), 0);
    let e = parse_err("x0 + ", 1);
    assert_eq!(e.position(), 5);
    assert!(e
        .message()
        .contains("expected a number, a variable, a function or '('"));
    assert!(e.message().contains("found the end of the expression"));
    assert_eq!(
        e.to_string(),
        "expected a number, a variable, a function or '(', found the end of the expression \
         (at column 6)\n  x0 + \n       ^"
    );
    let e = parse_err("2 * (x0 + 1", 1);
    assert_eq!(e.position(), 11);
    assert!(e
        .message()
        .contains("expected ')' to close the '(' at column 5"));
    let cases: &[(&str, usize, &str)] = &[
        ("2x0", 1, "expected an operator"),
        ("x0 $ 1", 3, "unexpected character '$'"),
        ("1e+", 3, "expected digits after the exponent"),
        ("", 0, "found the end of the expression"),
        ("foo(x0)", 0, "unknown name `foo`"),
        ("y + 1", 0, "unknown name `y`"),
        ("x0 + sin x0", 9, "expected '(' after the function `sin`"),
        ("sin(x0, x0)", 0, "`sin` takes 1 argument, got 2"),
        ("max(x0)", 0, "`max` takes at least 2 arguments, got 1"),
        ("()", 1, "found ')'"),
        ("x0 * * x0", 5, "found '*'"),
        ("min(x0,)", 7, "found ')'"),
        (
            "x0)",
            2,
            "expected an operator or the end of the expression, found ')'",
        ),
        ("x18446744073709551616", 0, "out of range"),
    ];
    for &(src, pos, want) in cases {
        let e = parse_err(src, 1);
        assert!(e.message().contains(want), "{src}: {}", e.message());
        assert_eq!(e.position(), pos, "{src}: {}", e.message());
    }
    assert_eq!(
        parse_err("x1", 1).message(),
        "x1 is out of range: the expression has dim 1, variable x0"
    );
}

#[test]
fn caret_counts_characters_not_bytes() {
    let e = parse_err("2 + é", 1);
    assert_eq!(e.to_string().lines().last().unwrap(), "      ^");
}

#[test]
fn deep_or_long_input_is_an_error_not_a_crash() {
    let deep = format!("{}x0{}", "(".repeat(100_000), ")".repeat(100_000));
    assert!(parse_err(&deep, 1).message().contains("nested"));
    let minus = format!("{}x0", "-".repeat(100_000));
    assert!(parse_err(&minus, 1).message().contains("nested"));
    let long = vec!["x0"; 100_000].join(" + ");
    assert!(parse_err(&long, 1).message().contains("too long"));
    let ok = vec!["x0^2"; 1000].join(" + ");
    assert_eq!(eval(&ok, &[0.5]), 250.0);
}

#[test]
fn constants_are_folded() {
    let e = Expr::parse("2 * pi * 3 + exp(0) - max(1, 2, 3)", 0).unwrap();
    assert_eq!(
        e.constant(),
        Some(2.0 * std::f64::consts::PI * 3.0 + 1.0 - 3.0)
    );
    assert_eq!(e.num_instructions(), 0);
    let e = Expr::parse("x0 * (2 + 3) - sqrt(16)", 1).unwrap();
    assert_eq!(e.num_instructions(), 2);
    assert_eq!(e.eval(&[1.5]), 3.5);
    // Exactly-neutral operations disappear.
    for src in [
        "x0 * 1", "1 * x0", "x0 / 1", "x0 - 0", "--x0", "x0^1", "+x0",
    ] {
        assert_eq!(Expr::parse(src, 1).unwrap().num_instructions(), 0, "{src}");
    }
    assert_eq!(eval("x0^0", &[f64::NAN]), 1.0);
}

#[test]
fn integer_powers_compile_to_multiplications() {
    let muls = |src: &str| {
        let e = Expr::parse(src, 2).unwrap();
        assert_eq!(e.program.count(|n| n == "Pow"), 0, "{src}");
        e.program.count(|n| n == "Mul")
    };
    assert_eq!(muls("x0^2"), 1);
    assert_eq!(muls("x0^3"), 2);
    assert_eq!(muls("x0^4"), 2);
    assert_eq!(muls("x0^5"), 3);
    assert_eq!(muls("(x0 + x1)^2"), 1);
    assert_eq!(muls("x0^-2"), 1);
    let e = Expr::parse("x0^2.5", 1).unwrap();
    assert_eq!(e.program.count(|n| n == "Pow"), 1);
    // Square and multiply: a rounding error made while the partial power is x^j is raised
    // to the power k / j afterwards, so the relative error is at most about (|k| + 1) eps
    // (plus one rounding for the reciprocal).
    let mut rng = Rng(7);
    for k in -64i32..=64 {
        let e = Expr::parse(&format!("(x0 + 0)^{k}"), 1).unwrap();
        for _ in 0..20 {
            let x = rng.uniform(0.5, 1.5);
            let got = e.eval(&[x]);
            let want = x.powf(k as f64);
            let bound = (k.unsigned_abs() as f64 + 2.0) * f64::EPSILON;
            assert!(
                (got - want).abs() <= bound * want.abs(),
                "{x}^{k}: got {got}, want {want}"
            );
        }
    }
}

#[test]
fn batch_equals_pointwise_evaluation() {
    let exprs = [
        "exp(-(x0^2 + x1^2 + x2^2))",
        "sin(x0) + sin(x1) * cos(x2) - tanh(x0 * x1)",
        "(x0 - x1)^3 / (1 + x2^2) + abs(x0)^0.5",
        "min(x0, x1, x2) * max(x2, -x0) + log(1 + x1^2)",
        "x2",
        "3.5",
        "x1 * x1 * x1 - (x1 + 1)^7 + sqrt(abs(x0 - 2*x1))",
    ];
    let mut rng = Rng(11);
    for len in [0usize, 1, 255, 256, 257, 1000, 5000] {
        let x: Vec<f64> = (0..3 * len).map(|_| rng.uniform(-2.0, 2.0)).collect();
        for src in exprs {
            let e = Expr::parse(src, 3).unwrap();
            let mut batch = vec![f64::NAN; len];
            e.eval_batch(&x, &mut batch);
            let mut seq = vec![f64::NAN; len];
            e.eval_batch_with(&x, &mut seq, &mut Scratch::default());
            for (r, p) in x.chunks_exact(3).enumerate() {
                let one = e.eval(p);
                assert_eq!(batch[r].to_bits(), one.to_bits(), "{src} row {r} of {len}");
                assert_eq!(seq[r].to_bits(), one.to_bits(), "{src} row {r} of {len}");
            }
        }
    }
}

#[test]
fn compiled_matches_a_direct_formula() {
    let e = Expr::parse("(x0 - x1)^3 / (1 + x2^2) + abs(x0)^0.5 - min(x0, x2)", 3).unwrap();
    let mut rng = Rng(3);
    for _ in 0..200 {
        let p = [
            rng.uniform(-2.0, 2.0),
            rng.uniform(-2.0, 2.0),
            rng.uniform(-2.0, 2.0),
        ];
        let want = (p[0] - p[1]).powi(3) / (1.0 + p[2] * p[2]) + p[0].abs().sqrt() - p[0].min(p[2]);
        let got = e.eval(&p);
        // Terms are O(10); allow a few roundings at that scale.
        assert!(
            (got - want).abs() <= 64.0 * f64::EPSILON,
            "{p:?}: {got} vs {want}"
        );
    }
}

#[test]
fn random_token_soup_never_panics() {
    let pieces = [
        "x0", "x1", "x2", "x9", "1", ".5", "2e3", "1e", "pi", "e", "+", "-", "*", "/", "^", "(",
        ")", ",", "sin", "min", "max", "log", " ", "$", "é", "0.",
    ];
    let mut rng = Rng(99);
    for _ in 0..20_000 {
        let len = (rng.uniform(0.0, 12.0)) as usize;
        let src: String = (0..len)
            .map(|_| pieces[rng.uniform(0.0, pieces.len() as f64) as usize % pieces.len()])
            .collect();
        match Expr::parse(&src, 3) {
            Ok(e) => {
                let mut out = [0.0; 2];
                e.eval_batch(&[0.5, -1.0, 2.0, 0.0, 1.0, -3.0], &mut out);
            }
            Err(err) => {
                assert!(err.position() <= src.len(), "{src}");
                let _ = err.to_string();
            }
        }
    }
}

#[test]
fn implements_batch_fn() {
    let e = Expr::parse("x0 + 10 * x1", 2).unwrap();
    assert_eq!(BatchFn::ndim(&e), 2);
    let mut out = [0.0; 2];
    e.eval_points(&[1.0, 2.0, 3.0, 4.0], &mut out).unwrap();
    assert_eq!(out, [21.0, 43.0]);
    assert!(e.eval_points(&[1.0, 2.0, 3.0], &mut out).is_err());
}

/// Timing against hand-written closures; run with
/// `cargo test --release -p tensortrain func::expr::tests::bench -- --ignored --nocapture`.
#[test]
#[ignore]
fn bench_against_closures() {
    const D: usize = 10;
    const N: usize = 1_000_000;
    let mut rng = Rng(5);
    let x: Vec<f64> = (0..N * D).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let gauss = (0..D)
        .map(|k| format!("x{k}^2"))
        .collect::<Vec<_>>()
        .join(" + ");
    let gauss = format!("exp(-({gauss}))");
    let sines = (0..D)
        .map(|k| format!("sin(x{k})"))
        .collect::<Vec<_>>()
        .join(" + ");
    type F = fn(&[f64]) -> f64;
    let cases: [(String, F); 2] = [
        (gauss, |p: &[f64]| {
            (-p.iter().map(|v| v * v).sum::<f64>()).exp()
        }),
        (sines, |p: &[f64]| p.iter().map(|v| v.sin()).sum::<f64>()),
    ];
    let time = |f: &mut dyn FnMut()| {
        let mut best = f64::INFINITY;
        for _ in 0..5 {
            let t = std::time::Instant::now();
            f();
            best = best.min(t.elapsed().as_secs_f64());
        }
        best
    };
    for (src, closure) in cases {
        let e = Expr::parse(&src, D).unwrap();
        let mut out = vec![0.0; N];
        let mut scratch = Scratch::default();
        let t_expr = time(&mut || e.eval_batch_with(&x, &mut out, &mut scratch));
        let got = out.clone();
        let t_closure = time(&mut || {
            for (o, p) in out.iter_mut().zip(x.chunks_exact(D)) {
                *o = closure(p);
            }
        });
        let err = got
            .iter()
            .zip(&out)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let t_par = time(&mut || e.eval_batch(&x, &mut out));
        println!(
            "{src}\n  expr {:.1} ms, closure {:.1} ms, ratio {:.2}; parallel expr {:.1} ms; max diff {err:.1e}",
            1e3 * t_expr,
            1e3 * t_closure,
            t_expr / t_closure,
            1e3 * t_par
        );
    }
}
