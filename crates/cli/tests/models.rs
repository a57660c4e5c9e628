//! End-to-end tests of model files, run as a user would: `tt cross` builds them from an
//! expression or a built-in function, `tt info`, `eval`, `round` and `convert` read them.

mod common;

use common::Scratch;
use serde_json::json;

#[test]
fn cross_expr_info_eval_round_convert() {
    let s = Scratch::new("flow");
    // exp(-(x0^2+x1^2+x2^2)) is rank 1: cross must find it and the values at nodes are exact
    // to the tolerance.
    let j = s.json(
        "cross --expr 'exp(-(x0^2 + x1^2 + x2^2))' --dim 3 --bounds -2:2 --grid 41 --tol 1e-10 \
         --output {m} --json",
    );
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
    assert_eq!(j["ranks"], json!([1, 1, 1, 1]));
    assert!(j["validation_error"].as_f64().unwrap() < 1e-10);

    let j = s.json("info {m} --json");
    assert_eq!(j["ndim"], 3);
    assert_eq!(j["modes"], json!([41, 41, 41]));
    // Node 20 is x = 0 on a 41-point grid over [-2, 2].
    let v = s.json("eval {m} --indices 20,20,20;0,20,20 --json")["values"].clone();
    let v0 = v[0].as_f64().unwrap();
    let v1 = v[1].as_f64().unwrap();
    assert!((v0 - 1.0).abs() < 1e-9, "{v0}");
    assert!((v1 - (-4.0f64).exp()).abs() < 1e-9, "{v1}");
    let v = s.json("eval {m} --points 0,0,0;0.05,0,-0.05 --interp cubic --json")["values"].clone();
    assert!((v[1].as_f64().unwrap() - (-0.005f64).exp()).abs() < 1e-4);

    s.ok("round {m} --tol 1e-8 --output {dir}/r.ttm");
    s.ok("convert {m} {dir}/m.npz");
    s.ok("convert {dir}/m.npz {dir}/back.ttm");
    let v = s.json("eval {dir}/back.ttm --indices 20,20,20 --json");
    assert!((v["values"][0].as_f64().unwrap() - 1.0).abs() < 1e-9);
}

#[test]
fn builtin_function_and_per_axis_options() {
    let s = Scratch::new("builtin");
    s.ok(
        "cross --function ackley --dim 2 --grid 33 --grid 17 --bounds -5:5 --bounds -1:1 \
         --output {m} --json",
    );
    assert_eq!(s.json("info {m} --json")["modes"], json!([33, 17]));
    s.ok("functions");
}
