//! End-to-end tests of TTGO, run as a user would: `tt optimize` builds, saves and loads a
//! model of a cost; `tt sample`, `tt search` and `tt plot` use it.

mod common;

use common::Scratch;

#[test]
fn optimize_himmelblau_returns_the_four_minima_as_json() {
    let s = Scratch::new("himmelblau");
    let j = s.json(
        "optimize -f himmelblau-task --dim 4 --task-dims 2 --task 11,7 --grid 60 --fine-grid 200 \
         --top-k 50 --diversity 0.01 --json",
    );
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
    let s = Scratch::new("ttgo");
    // (x0 - x1)^2 + (x2 - 0.5)^2: task x0, decision (x1, x2); optimum x1 = task, x2 = 0.5.
    let problem = "-e '(x0 - x1)^2 + (x2 - 0.5)^2' --dim 3 --task-dims 1 --task 0.3";
    let query = "--alpha 0.75 --samples 100";
    let j = s.json(&format!(
        "optimize {problem} --grid 41 --fine-grid 101 {query} --save {{m}} --json"
    ));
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
    let k = s.json(&format!("optimize {problem} {query} --model {{m}} --json"));
    assert_eq!(k["solutions"][0]["x"], best["x"]);
    assert_eq!(k["build_seconds"].as_f64().unwrap(), 0.0);
    // A different cost is refused for that model.
    s.usage(
        "optimize -e 'x0 + x1 + x2' --dim 3 --task-dims 1 --task 0.3 --model {m}",
        &["was built from"],
    );
    // Samples: float points and int64 indices of shape (N, D).
    let sample = "sample {m} --count 500 --alpha 0.5 --seed 3 --output";
    s.ok(&format!("{sample} {{dir}}/s.npy"));
    let (shape, data) = tensortrain::io::npy::read_npy(s.path("s.npy")).unwrap();
    assert_eq!(shape, vec![500, 3]);
    assert!(data.iter().all(|v| (-1.0..=1.0).contains(v)));
    s.ok("sample {m} --count 20 --indices --output {dir}/i.csv");
    let text = std::fs::read_to_string(s.path("i.csv")).unwrap();
    assert_eq!(text.lines().count(), 20);
    assert!(text.lines().all(|l| l.split(',').count() == 3));
    // Same seed, same bytes.
    s.ok(&format!("{sample} {{dir}}/s2.npy"));
    assert_eq!(
        std::fs::read(s.path("s.npy")).unwrap(),
        std::fs::read(s.path("s2.npy")).unwrap()
    );
    // Search and extrema on the model file.
    let e = s.json("search {m} --extrema --json");
    assert!(e["max"]["value"].as_f64().unwrap() > e["min"]["value"].as_f64().unwrap());
    // The plot: PNG and SVG.
    s.ok(&format!(
        "plot {problem} --model {{m}} --samples 200 --resolution 30 --output {{dir}}/slice"
    ));
    let png = std::fs::read(s.path("slice.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    assert!(std::fs::read_to_string(s.path("slice.svg"))
        .unwrap()
        .contains("<circle"));
}

#[test]
fn ttgo_bad_input_is_a_clear_usage_error() {
    let s = Scratch::new("ttgo-bad");
    s.usage_each(
        "optimize -f himmelblau-task --dim 4 --task-dims 2",
        &[
            ("--task 11", "--task needs 2"),
            ("--task 11,70", "70"),
            ("--task 11,7 --alpha 1 --samples 10", "alpha"),
            ("--task 11,7 --top-k 0", "k"),
        ],
    );
    s.usage(
        "optimize -f rosenbrock-task --dim 4 --task-dims 4",
        &["--task-dims"],
    );
    s.ok("cross -e 'x0 - 0.5' --dim 2 --grid 5 -o {dir}/neg.ttm");
    s.usage(
        "sample {dir}/neg.ttm --count 10 --linear -o {dir}/x.npy",
        &["--linear"],
    );
}
