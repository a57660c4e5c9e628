//! End-to-end tests of the `tt` binary, run as a user would.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tt"))
        .args(args)
        .output()
        .expect("run tt")
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tt-cli-test-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn last_json(out: &Output) -> serde_json::Value {
    let s = String::from_utf8_lossy(&out.stdout);
    let line = s.lines().last().expect("some stdout");
    serde_json::from_str(line).unwrap_or_else(|e| panic!("last line is not JSON ({e}): {line}"))
}

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "tt failed: {}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

#[test]
fn help_everywhere() {
    for sub in [
        "cross",
        "demo",
        "info",
        "eval",
        "round",
        "convert",
        "functions",
        "sample",
        "optimize",
        "plot",
        "search",
        "benchmark",
        "ergodic",
    ] {
        let out = tt(&[sub, "--help"]);
        ok(&out);
        assert!(String::from_utf8_lossy(&out.stdout).contains("Usage"));
    }
    ok(&tt(&["--help"]));
}

#[test]
fn cross_expr_info_eval_round_convert() {
    let dir = tmpdir("flow");
    let model = dir.join("m.ttm");
    // exp(-(x0^2+x1^2+x2^2)) is rank 1: cross must find it and the values at nodes are exact
    // to the tolerance.
    let out = tt(&[
        "cross",
        "--expr",
        "exp(-(x0^2 + x1^2 + x2^2))",
        "--dim",
        "3",
        "--bounds",
        "-2:2",
        "--grid",
        "41",
        "--tol",
        "1e-10",
        "--output",
        p(&model),
        "--json",
    ]);
    ok(&out);
    let j = last_json(&out);
    for key in [
        "evals",
        "cache_hits",
        "sweeps",
        "ranks",
        "validation_error",
        "stop",
        "seconds",
    ] {
        assert!(j.get(key).is_some(), "missing {key} in {j}");
    }
    assert_eq!(j["ranks"], serde_json::json!([1, 1, 1, 1]));
    assert!(j["validation_error"].as_f64().unwrap() < 1e-10);

    let out = tt(&["info", p(&model), "--json"]);
    ok(&out);
    let j = last_json(&out);
    assert_eq!(j["ndim"], 3);
    assert_eq!(j["modes"], serde_json::json!([41, 41, 41]));
    // Node 20 is x = 0 on a 41-point grid over [-2, 2].
    let out = tt(&["eval", p(&model), "--indices", "20,20,20;0,20,20", "--json"]);
    ok(&out);
    let v = last_json(&out)["values"].clone();
    let v0 = v[0].as_f64().unwrap();
    let v1 = v[1].as_f64().unwrap();
    assert!((v0 - 1.0).abs() < 1e-9, "{v0}");
    assert!((v1 - (-4.0f64).exp()).abs() < 1e-9, "{v1}");
    let out = tt(&[
        "eval",
        p(&model),
        "--points",
        "0,0,0;0.05,0,-0.05",
        "--interp",
        "cubic",
        "--json",
    ]);
    ok(&out);
    let v = last_json(&out)["values"].clone();
    assert!((v[1].as_f64().unwrap() - (-0.005f64).exp()).abs() < 1e-4);

    let rounded = dir.join("r.ttm");
    ok(&tt(&[
        "round",
        p(&model),
        "--tol",
        "1e-8",
        "--output",
        p(&rounded),
    ]));
    let npz = dir.join("m.npz");
    ok(&tt(&["convert", p(&model), p(&npz)]));
    let back = dir.join("back.ttm");
    ok(&tt(&["convert", p(&npz), p(&back)]));
    let out = tt(&["eval", p(&back), "--indices", "20,20,20", "--json"]);
    ok(&out);
    assert!((last_json(&out)["values"][0].as_f64().unwrap() - 1.0).abs() < 1e-9);
}

#[test]
fn builtin_function_and_per_axis_options() {
    let dir = tmpdir("builtin");
    let model = dir.join("a.ttm");
    let out = tt(&[
        "cross",
        "--function",
        "ackley",
        "--dim",
        "2",
        "--grid",
        "33",
        "--grid",
        "17",
        "--bounds",
        "-5:5",
        "--bounds",
        "-1:1",
        "--output",
        p(&model),
        "--json",
    ]);
    ok(&out);
    let out = tt(&["info", p(&model), "--json"]);
    ok(&out);
    assert_eq!(last_json(&out)["modes"], serde_json::json!([33, 17]));
    ok(&tt(&["functions"]));
}

#[test]
fn bad_input_gets_clear_errors_and_exit_codes() {
    let dir = tmpdir("bad");
    let m = dir.join("x.ttm");
    let cases: &[(&[&str], &str)] = &[
        (
            &["cross", "--expr", "x0 +", "--dim", "1", "--output", p(&m)],
            "expr",
        ),
        (
            &["cross", "--expr", "x3", "--dim", "2", "--output", p(&m)],
            "x3",
        ),
        (
            &[
                "cross",
                "--expr",
                "x0",
                "--dim",
                "1",
                "--bounds",
                "1:-1",
                "--output",
                p(&m),
            ],
            "bounds",
        ),
        (
            &[
                "cross",
                "--expr",
                "x0",
                "--dim",
                "2",
                "--grid",
                "3",
                "--grid",
                "4",
                "--grid",
                "5",
                "--output",
                p(&m),
            ],
            "--grid",
        ),
        (
            &[
                "cross",
                "--function",
                "nosuch",
                "--dim",
                "2",
                "--output",
                p(&m),
            ],
            "nosuch",
        ),
        (
            &[
                "cross",
                "--expr",
                "x0",
                "--dim",
                "1",
                "--tol",
                "-1",
                "--output",
                p(&m),
            ],
            "tol",
        ),
    ];
    for (args, needle) in cases {
        let out = tt(args);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(needle),
            "{args:?}: stderr lacks '{needle}': {err}"
        );
    }
    // A non-finite value from the user's expression names the point.
    let out = tt(&[
        "cross",
        "--expr",
        "log(x0)",
        "--dim",
        "1",
        "--bounds",
        "-1:1",
        "--output",
        p(&m),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("point"));
    // Corrupt and missing model files.
    let bad = dir.join("corrupt.ttm");
    std::fs::write(&bad, b"definitely not a model").unwrap();
    let out = tt(&["info", p(&bad)]);
    assert_eq!(out.status.code(), Some(1));
    let out = tt(&["info", p(&dir.join("missing.ttm"))]);
    assert_eq!(out.status.code(), Some(1));
}

#[test]
fn ergodic_subcommands_have_help() {
    for sub in ["run", "bench", "compare"] {
        let out = tt(&["ergodic", sub, "--help"]);
        ok(&out);
        assert!(String::from_utf8_lossy(&out.stdout).contains("Usage"));
    }
}

#[test]
fn optimize_himmelblau_returns_the_four_minima_as_json() {
    let out = tt(&[
        "optimize",
        "-f",
        "himmelblau-task",
        "--dim",
        "4",
        "--task-dims",
        "2",
        "--task",
        "11,7",
        "--grid",
        "60",
        "--fine-grid",
        "200",
        "--top-k",
        "50",
        "--diversity",
        "0.01",
        "--json",
    ]);
    ok(&out);
    let j = last_json(&out);
    let sols = j["solutions"].as_array().unwrap();
    let good: Vec<_> = sols
        .iter()
        .filter(|s| s["cost"].as_f64().unwrap() < 1e-10)
        .collect();
    assert_eq!(good.len(), 4, "{j}");
    for s in sols {
        assert_eq!(s["x"].as_array().unwrap().len(), 2);
    }
    let costs: Vec<f64> = sols.iter().map(|s| s["cost"].as_f64().unwrap()).collect();
    assert!(costs.windows(2).all(|w| w[0] <= w[1]));
    assert!(j["build_seconds"].as_f64().unwrap() > 0.0);
    assert!(j["query_seconds"].as_f64().unwrap() > 0.0);
}

#[test]
fn optimize_expr_save_load_sample_search_plot() {
    let dir = tmpdir("ttgo");
    let model = dir.join("m.ttm");
    // (x0 - x1)^2 + (x2 - 0.5)^2: task x0, decision (x1, x2); optimum x1 = task, x2 = 0.5.
    let expr = "(x0 - x1)^2 + (x2 - 0.5)^2";
    let out = tt(&[
        "optimize",
        "-e",
        expr,
        "--dim",
        "3",
        "--task-dims",
        "1",
        "--task",
        "0.3",
        "--grid",
        "41",
        "--fine-grid",
        "101",
        "--alpha",
        "0.75",
        "--samples",
        "100",
        "--save",
        p(&model),
        "--json",
    ]);
    ok(&out);
    let j = last_json(&out);
    let best = &j["solutions"][0];
    let x: Vec<f64> = best["x"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(
        (x[0] - 0.3).abs() < 1e-4 && (x[1] - 0.5).abs() < 1e-4,
        "{j}"
    );
    // Loading the saved model gives the same answer and no build time.
    let out = tt(&[
        "optimize",
        "-e",
        expr,
        "--dim",
        "3",
        "--task-dims",
        "1",
        "--task",
        "0.3",
        "--alpha",
        "0.75",
        "--samples",
        "100",
        "--model",
        p(&model),
        "--json",
    ]);
    ok(&out);
    let k = last_json(&out);
    assert_eq!(k["solutions"][0]["x"], best["x"]);
    assert_eq!(k["build_seconds"].as_f64().unwrap(), 0.0);
    // A different cost is refused for that model.
    let out = tt(&[
        "optimize",
        "-e",
        "x0 + x1 + x2",
        "--dim",
        "3",
        "--task-dims",
        "1",
        "--task",
        "0.3",
        "--model",
        p(&model),
    ]);
    assert_eq!(out.status.code(), Some(2));
    // Samples: float points and int64 indices of shape (N, D).
    let pts = dir.join("s.npy");
    ok(&tt(&[
        "sample",
        p(&model),
        "--count",
        "500",
        "--alpha",
        "0.5",
        "--seed",
        "3",
        "--output",
        p(&pts),
    ]));
    let (shape, data) = tensortrain::io::npy::read_npy(&pts).unwrap();
    assert_eq!(shape, vec![500, 3]);
    assert!(data.iter().all(|v| (-1.0..=1.0).contains(v)));
    let idx = dir.join("i.csv");
    ok(&tt(&[
        "sample",
        p(&model),
        "--count",
        "20",
        "--indices",
        "--output",
        p(&idx),
    ]));
    let text = std::fs::read_to_string(&idx).unwrap();
    assert_eq!(text.lines().count(), 20);
    assert!(text.lines().all(|l| l.split(',').count() == 3));
    // Same seed, same bytes.
    let again = dir.join("s2.npy");
    ok(&tt(&[
        "sample",
        p(&model),
        "--count",
        "500",
        "--alpha",
        "0.5",
        "--seed",
        "3",
        "--output",
        p(&again),
    ]));
    assert_eq!(std::fs::read(&pts).unwrap(), std::fs::read(&again).unwrap());
    // Search and extrema on the model file.
    let out = tt(&["search", p(&model), "--extrema", "--json"]);
    ok(&out);
    let e = last_json(&out);
    assert!(e["max"]["value"].as_f64().unwrap() > e["min"]["value"].as_f64().unwrap());
    // The plot: PNG and SVG.
    let pic = dir.join("slice");
    ok(&tt(&[
        "plot",
        "-e",
        expr,
        "--dim",
        "3",
        "--task-dims",
        "1",
        "--task",
        "0.3",
        "--model",
        p(&model),
        "--samples",
        "200",
        "--resolution",
        "30",
        "--output",
        p(&pic),
    ]));
    let png = std::fs::read(dir.join("slice.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    assert!(std::fs::read_to_string(dir.join("slice.svg"))
        .unwrap()
        .contains("<circle"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn ttgo_bad_input_is_a_clear_usage_error() {
    let base = [
        "optimize",
        "-f",
        "himmelblau-task",
        "--dim",
        "4",
        "--task-dims",
        "2",
    ];
    let run = |extra: &[&str]| {
        let mut a: Vec<&str> = base.to_vec();
        a.extend_from_slice(extra);
        tt(&a)
    };
    for (extra, needle) in [
        (&["--task", "11"][..], "--task needs 2"),
        (&["--task", "11,70"][..], "70"),
        (
            &["--task", "11,7", "--alpha", "1", "--samples", "10"][..],
            "alpha",
        ),
        (&["--task", "11,7", "--top-k", "0"][..], "k"),
    ] {
        let out = run(extra);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{extra:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{extra:?}: {err}");
    }
    let out = tt(&[
        "optimize",
        "-f",
        "rosenbrock-task",
        "--dim",
        "4",
        "--task-dims",
        "4",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let dir = tmpdir("ttgo-bad");
    let neg = dir.join("neg.ttm");
    ok(&tt(&[
        "cross",
        "-e",
        "x0 - 0.5",
        "--dim",
        "2",
        "--grid",
        "5",
        "-o",
        p(&neg),
    ]));
    let out = tt(&[
        "sample",
        p(&neg),
        "--count",
        "10",
        "--linear",
        "-o",
        p(&dir.join("x.npy")),
    ]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Exit codes are decided in one place: bad usage is 2 and a failure while running is 1, for
/// every subcommand, whether clap or the command itself finds the problem.
#[test]
fn exit_codes_are_two_for_usage_and_one_for_failures_everywhere() {
    let dir = tmpdir("exit-codes");
    let good = dir.join("good.ttm");
    ok(&tt(&[
        "cross",
        "-e",
        "x0 * x1",
        "--dim",
        "2",
        "--grid",
        "8",
        "-o",
        p(&good),
    ]));
    let corrupt = dir.join("corrupt.ttm");
    std::fs::write(&corrupt, b"TTM\0 truncated").unwrap();
    let out_npy = dir.join("out.npy");
    let code = |args: &[&str]| {
        let out = tt(args);
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        (out.status.code(), err)
    };
    // Usage errors (2): from clap, from argument checks, from the library's parameter checks.
    for args in [
        &["info"][..],
        &["eval", p(&good), "--points", "0.1,zz"][..],
        &["eval", p(&good), "--points", "0.1,0.2,0.3"][..],
        &["round", p(&good), "--tol", "-1", "-o", p(&out_npy)][..],
        &["convert", p(&good), p(&dir.join("x.txt"))][..],
        &[
            "sample",
            p(&good),
            "--count",
            "5",
            "--alpha",
            "2",
            "-o",
            p(&out_npy),
        ][..],
        &["search", p(&good), "--top-k", "0"][..],
        &[
            "optimize",
            "-f",
            "himmelblau",
            "--dim",
            "2",
            "--task-dims",
            "2",
        ][..],
        &[
            "benchmark",
            "-f",
            "himmelblau",
            "--dim",
            "2",
            "--cases",
            "0",
        ][..],
        &[
            "benchmark",
            "-f",
            "himmelblau",
            "--dim",
            "2",
            "--samples",
            ",",
        ][..],
        &[
            "benchmark",
            "-f",
            "himmelblau",
            "--dim",
            "2",
            "--threshold",
            "nan",
        ][..],
        &["ergodic", "run", "--dim", "0"][..],
    ] {
        let (c, err) = code(args);
        assert_eq!(c, Some(2), "{args:?}: {err}");
        assert!(err.contains("error"), "{args:?}: {err}");
    }
    // Failures while running (1): unreadable or corrupt model files.
    for model in [&corrupt, &dir.join("missing.ttm")] {
        for args in [
            &["info", p(model)][..],
            &["eval", p(model), "--points", "0.1,0.2"][..],
            &["round", p(model), "-o", p(&out_npy)][..],
            &["convert", p(model), p(&dir.join("y.npz"))][..],
            &["sample", p(model), "--count", "5", "-o", p(&out_npy)][..],
            &["search", p(model)][..],
            &[
                "optimize",
                "-e",
                "x0 + x1",
                "--dim",
                "2",
                "--model",
                p(model),
            ][..],
            &["ergodic", "run", "--model", p(model), "--steps", "1"][..],
        ] {
            let (c, err) = code(args);
            assert_eq!(c, Some(1), "{args:?}: {err}");
            assert!(err.contains("cannot read"), "{args:?}: {err}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn gmm_modes_is_a_registered_function_with_its_optimum() {
    let out = tt(&["functions", "--dim", "3", "--json"]);
    ok(&out);
    let j = last_json(&out);
    let f = j["functions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["name"] == "gmm-modes")
        .expect("gmm-modes listed");
    assert_eq!(f["argmin"], serde_json::json!([0.5, 0.5, 0.5]));
    assert_eq!(f["minimum"], serde_json::json!(0.0));
}
