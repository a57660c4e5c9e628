//! End-to-end tests of what a person reads: `tt functions`' table (and its JSON), plain
//! numbers, plots that explain themselves, errors that say what to do.

mod common;

use common::Scratch;

/// The line of `tt functions`' human output that describes `name`, and the one after it.
fn functions_line(s: &str, name: &str) -> (String, String) {
    let lines: Vec<&str> = s.lines().collect();
    let i = lines
        .iter()
        .position(|l| l.split_whitespace().next() == Some(name))
        .unwrap_or_else(|| panic!("{name} not listed:\n{s}"));
    (
        lines[i].to_string(),
        lines.get(i + 1).copied().unwrap_or("").to_string(),
    )
}

/// The entry of `name` in the JSON output of `tt functions`.
fn listed<'a>(j: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    j["functions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["name"] == name)
        .unwrap_or_else(|| panic!("{name} not listed: {j}"))
}

#[test]
fn functions_show_per_axis_domains_and_known_optima() {
    let s = Scratch::new("functions");
    let out = s.ok("functions");
    // Task and decision axes differ: each is shown, and the functions that need d = 4 are
    // listed in d = 4 rather than left out.
    let (r, rule) = functions_line(&out, "rosenbrock-task");
    assert!(r.contains("[-1.5, 1.5] x [50, 150] x [-2, 2]^2"), "{r}");
    assert!(r.contains("d = 4") && r.contains("task: x0, x1"), "{r}");
    assert!(
        r.contains("task-dependent") && rule.contains("(a, a^2"),
        "{r}\n{rule}"
    );
    let (h, _) = functions_line(&out, "himmelblau-task");
    assert!(h.contains("[0, 15]^2 x [-5, 5]^2"), "{h}");
    // Optima with their argmin, plain numbers; densities report their maximum.
    let (m, _) = functions_line(&out, "michalewicz");
    assert!(m.contains("[0, 3.14159]^2"), "{m}");
    assert!(m.contains("minimum -1.8013 at (2.20291, 1.5708)"), "{m}");
    let (hb, note) = functions_line(&out, "himmelblau");
    assert!(
        hb.contains("minimum 0 at (3, 2)") && note.contains("one of four"),
        "{hb}"
    );
    let (g, _) = functions_line(&out, "gaussian");
    assert!(g.contains("maximum 0.159155 at (0, 0)"), "{g}");
    let (q, _) = functions_line(&s.ok("functions --dim 10"), "qing");
    assert!(q.contains("[-500, 500]^10") && q.contains("(1, 1.41421, 1.73205, .., 3.16228)"));
    // The JSON output keeps its shape.
    let j = s.json("functions --dim 4 --json");
    let rt = listed(&j, "rosenbrock-task");
    assert_eq!(rt["bounds"][1], serde_json::json!([50.0, 150.0]));
}

#[test]
fn gmm_modes_is_a_registered_function_with_its_optimum() {
    let s = Scratch::new("gmm-modes");
    let f = listed(&s.json("functions --dim 3 --json"), "gmm-modes").clone();
    assert_eq!(f["argmin"], serde_json::json!([0.5, 0.5, 0.5]));
    assert_eq!(f["minimum"], serde_json::json!(0.0));
}

#[test]
fn readme_tour_reads_plainly() {
    let s = Scratch::new("readme");
    let text = s.ok(
        "cross --expr 'exp(-(x0^2 + x1^2 + x2^2)) * cos(x0 - x2)' --dim 3 --bounds -2:2 \
         --grid 100 --output {m} --plot {dir}/conv",
    );
    assert!(text.contains("converged after 1 sweep:"), "{text}");
    // The one-sweep convergence chart shows the target and says "1 sweep".
    let svg = std::fs::read_to_string(s.path("conv.svg")).unwrap();
    assert!(svg.contains("1 sweep") && svg.contains("target (--tol 1e-6)"));
    // Plain numbers, no 9.99e-1.
    assert_eq!(
        s.ok("eval {m} --points 0,0,0 --interp cubic").trim(),
        "0.999996"
    );
    // The README's way to make points.npy for `tt eval --input`.
    s.ok("sample {m} --count 5 --seed 1 --output {dir}/points.npy");
    let out = s.ok("eval {m} --input {dir}/points.npy --output {dir}/values.npy");
    assert!(out.contains("wrote 5 values"), "{out}");
    // --linear on a signed model says what to do, in the CLI's words.
    let err = s.usage(
        "sample {m} --count 5 --linear --output {dir}/s.npy",
        &["drop --linear"],
    );
    assert!(!err.contains("DensityKind"), "{err}");
}

#[test]
fn ttgo_plot_is_small_and_explains_its_colours() {
    let s = Scratch::new("ttgo-plot");
    s.ok(
        "plot -f himmelblau-task --dim 4 --task-dims 2 --task 11,7 --grid 40 --fine-grid 0 \
         --samples 1000 --output {dir}/h",
    );
    let svg = std::fs::read_to_string(s.path("h.svg")).unwrap();
    // Four panels of 120 x 120 cells and 1000 samples each: the heatmaps are images.
    assert!(svg.len() < 500_000, "{} bytes", svg.len());
    assert_eq!(svg.matches("<image").count(), 4);
    assert!(svg.contains("cost, log scale (dark: low)"));
    assert!(svg.contains("best solution") && svg.contains("1000 samples"));
    let png = std::fs::read(s.path("h.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}
