//! `tt fit` (issue 11): the command-line contract (`--json` keys, `tt eval` and `tt sample`
//! on fitted models) and its bad input, each a usage error (exit 2) naming what to fix.

mod common;

use common::write_npy;

use common::Scratch;
use std::path::Path;

fn read_npy(path: &Path) -> Vec<f64> {
    tensortrain::io::npy::read_npy(path).unwrap().1
}

/// A deterministic scattered set of `n` points in `[-1, 1]^d` (a Weyl sequence).
fn points(n: usize, d: usize) -> Vec<f64> {
    let primes = [2.0f64, 3.0, 5.0, 7.0, 11.0, 13.0];
    let alpha: Vec<f64> = primes[..d].iter().map(|p| p.sqrt().fract()).collect();
    (0..n)
        .flat_map(|i| {
            let alpha = &alpha;
            (0..d).map(move |k| 2.0 * ((i as f64 + 0.5) * alpha[k]).fract() - 1.0)
        })
        .collect()
}

fn f(x: &[f64]) -> f64 {
    x[0] * x[1] + x[2] * x[2] - 0.5
}

#[test]
fn regression_contract_fit_then_eval() {
    let s = Scratch::new("fit-regression");
    let x = points(600, 3);
    let data: Vec<f64> = x.chunks(3).flat_map(|p| [p[0], p[1], p[2], f(p)]).collect();
    write_npy(&s.path("d.npy"), &[600, 4], &data);
    let j = s.json(
        "fit --data {dir}/d.npy --basis legendre:3 --max-rank 2 --seed 1 -o {dir}/m.ttm --json",
    );
    for key in ["ranks", "seconds", "train_error", "validation_error"] {
        assert!(j.get(key).is_some(), "{key} missing: {j}");
    }
    // In the span of the basis at rank 2: exact up to the ridge (1e-12 relative).
    assert!(j["validation_error"].as_f64().unwrap() < 1e-9, "{j}");
    assert_eq!(j["ranks"], serde_json::json!([1, 2, 2, 1]));
    // Default bounds: the data's range padded by 5% on each side.
    let info = s.json("info {m} --json");
    let axis = &info["axes"][0];
    let (lo, hi) = x
        .chunks(3)
        .fold((f64::MAX, f64::MIN), |b, p| (b.0.min(p[0]), b.1.max(p[0])));
    let pad = 0.05 * (hi - lo);
    assert!(
        (axis["lo"].as_f64().unwrap() - (lo - pad)).abs() < 1e-12,
        "{axis}"
    );
    assert!(
        (axis["hi"].as_f64().unwrap() - (hi + pad)).abs() < 1e-12,
        "{axis}"
    );
    // tt eval --input/--output gives F(x).
    let xt = points(50, 3);
    write_npy(&s.path("x.npy"), &[50, 3], &xt);
    s.ok("eval {m} --input {dir}/x.npy --output {dir}/y.npy");
    for (v, p) in read_npy(&s.path("y.npy")).iter().zip(xt.chunks(3)) {
        assert!((v - f(p)).abs() < 1e-9, "{v} vs {}", f(p));
    }
    // Outside the bounds: refused unless --extrapolate (then the polynomial continues).
    s.exits(2, "eval {m} --points 2,0,0", &["outside", "--extrapolate"]);
    let out = s.json("eval {m} --points 2,0.5,0 --extrapolate --json");
    assert!((out["values"][0].as_f64().unwrap() - f(&[2.0, 0.5, 0.0])).abs() < 1e-8);
    // The CG local solver fits the same function; the plot of a 3-variable fit (learning
    // curves, fitted against observed, slices) is written.
    let j = s.json(
        "fit --data {dir}/d.npy --basis legendre:3 --max-rank 3 --initial-rank 3 --seed 1 \
         --solver cg:50 -o {dir}/cg.ttm --plot {dir}/fit --truth 'x0 * x1 + x2^2 - 0.5' --json",
    );
    assert!(j["truth_error"].as_f64().unwrap() < 1e-7, "{j}");
    assert!(j["validation_error"].as_f64().unwrap() < 1e-7, "{j}");
    assert!(j["local_iterations"].as_u64().unwrap() > 0, "{j}");
    for ext in ["svg", "png"] {
        let meta = std::fs::metadata(s.path(&format!("fit.{ext}"))).unwrap();
        assert!(meta.len() > 1000, "fit.{ext} is {} bytes", meta.len());
    }
    let svg = std::fs::read_to_string(s.path("fit.svg")).unwrap();
    for title in [
        "fitted against observed",
        "slice along x2",
        "over (x0, x1)",
        "the truth on the same slice",
    ] {
        assert!(svg.contains(title), "{title} missing from the plot");
    }
    s.exits(
        2,
        "fit --data {dir}/d.npy --basis legendre:3 --solver cg:0 -o {dir}/x.ttm",
        &["--solver", "cg:ITERS"],
    );
}

#[test]
fn density_contract_fit_eval_sample() {
    let s = Scratch::new("fit-density");
    // Samples of p(t) = 3 t^2 on [0, 1] by inverse CDF at stratified levels.
    let n = 2000;
    let data: Vec<f64> = (0..n)
        .map(|i| ((i as f64 + 0.5) / n as f64).cbrt())
        .collect();
    write_npy(&s.path("d.npy"), &[n, 1], &data);
    let j = s.json(
        "fit --data {dir}/d.npy --density --basis legendre:4 --bounds 0:1 -o {dir}/m.ttm --json",
    );
    s.ok("fit --data {dir}/d.npy --density --basis legendre:4 --bounds 0:1 -o {dir}/m2.ttm --plot {dir}/curves");
    // A roughness penalty flattens the density: far above the plain fit's, its
    // log-likelihood tends to the uniform density's, 0 on [0, 1].
    let smooth = s.json(
        "fit --data {dir}/d.npy --density --basis legendre:4 --bounds 0:1 --smoothness 100 \
         -o {dir}/m3.ttm --json",
    );
    let ll = smooth["validation_loglik"].as_f64().unwrap();
    assert!(ll.abs() < 0.05, "{smooth}");
    assert_eq!(smooth["smoothness"], serde_json::json!(100.0));
    // `auto` keeps the best of four penalties on the validation split: at least as good as
    // the plain fit (lambda = 0 is one of them).
    let auto = s.json(
        "fit --data {dir}/d.npy --density --basis legendre:4 --bounds 0:1 --smoothness auto \
         -o {dir}/m4.ttm --json",
    );
    let (va, v0) = (
        auto["validation_loglik"].as_f64().unwrap(),
        j["validation_loglik"].as_f64().unwrap(),
    );
    assert!(va >= v0, "{auto} vs {j}");
    let lam = auto["smoothness"].as_f64().unwrap();
    assert!([0.0, 0.25e-4, 0.25e-3, 0.25e-2].contains(&lam), "{auto}");
    for ext in ["svg", "png"] {
        let f = s.path(&format!("curves.{ext}"));
        assert!(
            std::fs::metadata(&f)
                .map(|m| m.len() > 1000)
                .unwrap_or(false),
            "{f:?}"
        );
    }
    for key in ["ranks", "seconds", "train_loglik", "validation_loglik"] {
        assert!(j.get(key).is_some(), "{key} missing: {j}");
    }
    // The true mean log-likelihood of 3 t^2 is log 3 - 2/3 = 0.4319; the fit is at least
    // that on its own samples up to the finite-sample spread (these are stratified).
    assert!(j["validation_loglik"].as_f64().unwrap() > 0.40, "{j}");
    // tt eval gives the normalized density: close to 3 t^2, and integrating to 1.
    let grid: Vec<f64> = (0..1000).map(|i| (i as f64 + 0.5) / 1000.0).collect();
    write_npy(&s.path("g.npy"), &[1000, 1], &grid);
    s.ok("eval {m} --input {dir}/g.npy --output {dir}/p.npy");
    let p = read_npy(&s.path("p.npy"));
    let mass: f64 = p.iter().sum::<f64>() / 1000.0;
    assert!((mass - 1.0).abs() < 1e-5, "{mass}");
    let mid = p[500];
    assert!((mid - 3.0 * 0.5005f64.powi(2)).abs() < 0.1, "{mid}");
    // tt search finds the mode of p = 3 t^2 at the upper bound (on the projected grid).
    let j = s.json("search {m} --top-k 1 --json");
    let x = j["candidates"][0]["x"][0].as_f64().unwrap_or(f64::NAN);
    assert!(x > 0.99, "{j}");
    // tt sample draws from p: points within the bounds, mean near 3/4.
    let j = s.json("sample {m} --count 4000 --seed 3 -o {dir}/s.npy --json");
    assert!(j["density"].as_str().unwrap().contains("exact"), "{j}");
    let xs = read_npy(&s.path("s.npy"));
    assert!(xs.iter().all(|&v| (0.0..=1.0).contains(&v)));
    let mean = xs.iter().sum::<f64>() / xs.len() as f64;
    // Standard error sqrt(0.0375 / 4000) = 0.003; 5 of them.
    assert!((mean - 0.75).abs() < 0.015, "{mean}");
}

#[test]
fn bad_input_is_a_usage_error_that_names_the_problem() {
    let s = Scratch::new("fit-bad");
    let x = points(300, 2);
    let mut data: Vec<f64> = x
        .chunks(2)
        .flat_map(|p| [p[0], p[1], p[0] + p[1]])
        .collect();
    let fit = "fit --data {dir}/d.npy --basis legendre:4 -o {dir}/m.ttm";
    // NaN and infinite values, named by row and column.
    data[3 * 7 + 1] = f64::NAN;
    write_npy(&s.path("d.npy"), &[300, 3], &data);
    s.exits(2, fit, &["row 7, column 1", "NaN"]);
    data[3 * 7 + 1] = 0.0;
    data[3 * 9 + 2] = f64::INFINITY;
    write_npy(&s.path("d.npy"), &[300, 3], &data);
    s.exits(2, fit, &["target of row 9", "inf"]);
    data[3 * 9 + 2] = 0.0;
    // Too few samples for the rank and the basis: the minimum is named.
    write_npy(&s.path("d.npy"), &[10, 3], &data[..30]);
    s.exits(
        2,
        &format!("{fit} --max-rank 4"),
        &["too few", "at least 20 samples"],
    );
    // A constant column without --bounds.
    let mut c = data.clone();
    for r in c.chunks_mut(3) {
        r[1] = 0.25;
    }
    write_npy(&s.path("d.npy"), &[300, 3], &c);
    s.exits(2, fit, &["column 1", "constant", "--bounds"]);
    s.ok(&format!("{fit} --bounds -1:1"));
    // Wrong shapes: a single column for a regression, a 3-D array.
    write_npy(&s.path("d.npy"), &[300], &data[..300]);
    s.exits(2, fit, &["1 column", "targets last"]);
    write_npy(&s.path("d.npy"), &[10, 10, 3], &data[..300]);
    s.exits(2, fit, &["3-dimensional"]);
    // Empty files: no bytes at all, and no rows.
    std::fs::write(s.path("d.npy"), b"").unwrap();
    s.exits(2, fit, &["--data"]);
    write_npy(&s.path("d.npy"), &[0, 3], &[]);
    s.exits(2, fit, &["no rows"]);
    // Bad --basis and --bounds.
    write_npy(&s.path("d.npy"), &[300, 3], &data);
    s.exits(
        2,
        "fit --data {dir}/d.npy --basis wavelet:4 -o {dir}/m.ttm",
        &["--basis 'wavelet:4'"],
    );
    s.exits(
        2,
        "fit --data {dir}/d.npy --basis bspline:3 -o {dir}/m.ttm",
        &["at least 4 functions"],
    );
    s.exits(
        2,
        &format!("{fit} --bounds 0:1 --bounds 0:1 --bounds 0:1"),
        &["--bounds is given 3 times"],
    );
    s.exits(2, &format!("{fit} --bounds 0:1"), &["outside"]);
    s.exits(2, &format!("{fit} --max-rank 0"), &["--max-rank"]);
    s.exits(
        2,
        &format!("{fit} --smoothness 1e-3"),
        &["--smoothness", "density fits only"],
    );
    s.exits(
        2,
        &format!("{fit} --density --smoothness -1"),
        &["--smoothness", ">= 0"],
    );
    s.exits(2, &format!("{fit} --loss huber:-1"), &["--loss 'huber:-1'"]);
    s.ok(&format!("{fit} --loss l1 --max-rank 2"));
    s.ok(&format!(
        "{fit} --loss l1 --max-rank 2 --epochs 5 --learning-rate 1e-2"
    ));
    s.exits(2, &format!("{fit} --epochs 5"), &["--epochs", "--loss"]);
    s.exits(
        2,
        &format!("{fit} --loss l1 --learning-rate -1"),
        &["--learning-rate"],
    );
    s.exits(2, &format!("{fit} --loss l1 --epochs 0"), &["--epochs"]);
    // A points file of the wrong width at evaluation.
    s.ok(fit);
    write_npy(&s.path("x.npy"), &[4, 3], &data[..12]);
    s.exits(
        2,
        "eval {m} --input {dir}/x.npy",
        &["3 columns but the model has 2 axes"],
    );
    s.ok("fit --help");
}
