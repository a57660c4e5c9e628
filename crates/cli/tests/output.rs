//! End-to-end tests of what a person reads: `tt functions`' table, plain numbers, plots
//! that explain themselves, errors that say what to do.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tt"))
        .args(args)
        .output()
        .expect("run tt")
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tt-output-test-{}-{name}", std::process::id()));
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

/// The line of `tt functions`' human output that describes `name`, and the one after it.
fn functions_line(out: &Output, name: &str) -> (String, String) {
    let s = String::from_utf8_lossy(&out.stdout).to_string();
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

#[test]
fn functions_show_per_axis_domains_and_known_optima() {
    let out = tt(&["functions"]);
    ok(&out);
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
    let (q, _) = functions_line(&tt(&["functions", "--dim", "10"]), "qing");
    assert!(q.contains("[-500, 500]^10") && q.contains("(1, 1.41421, 1.73205, .., 3.16228)"));
    // The JSON output keeps its shape.
    let j = last_json(&tt(&["functions", "--dim", "4", "--json"]));
    let rt = j["functions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["name"] == "rosenbrock-task")
        .expect("rosenbrock-task in 4-D");
    assert_eq!(rt["bounds"][1], serde_json::json!([50.0, 150.0]));
}

#[test]
fn readme_tour_reads_plainly() {
    let dir = tmpdir("readme");
    let g = dir.join("g.ttm");
    let out = tt(&[
        "cross",
        "--expr",
        "exp(-(x0^2 + x1^2 + x2^2)) * cos(x0 - x2)",
        "--dim",
        "3",
        "--bounds",
        "-2:2",
        "--grid",
        "100",
        "--output",
        p(&g),
        "--plot",
        p(&dir.join("conv")),
    ]);
    ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("converged after 1 sweep:"), "{text}");
    // The one-sweep convergence chart shows the target and says "1 sweep".
    let svg = std::fs::read_to_string(dir.join("conv.svg")).unwrap();
    assert!(svg.contains("1 sweep") && svg.contains("target (--tol 1e-6)"));
    // Plain numbers, no 9.99e-1.
    let out = tt(&["eval", p(&g), "--points", "0,0,0", "--interp", "cubic"]);
    ok(&out);
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), "0.999996");
    // The README's way to make points.npy for `tt eval --input`.
    let pts = dir.join("points.npy");
    ok(&tt(&[
        "sample",
        p(&g),
        "--count",
        "5",
        "--seed",
        "1",
        "--output",
        p(&pts),
    ]));
    let vals = dir.join("values.npy");
    let out = tt(&["eval", p(&g), "--input", p(&pts), "--output", p(&vals)]);
    ok(&out);
    assert!(String::from_utf8_lossy(&out.stdout).contains("wrote 5 values"));
    // --linear on a signed model says what to do, in the CLI's words.
    let out = tt(&[
        "sample",
        p(&g),
        "--count",
        "5",
        "--linear",
        "--output",
        p(&dir.join("s.npy")),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("drop --linear") && !err.contains("DensityKind"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn ttgo_plot_is_small_and_explains_its_colours() {
    let dir = tmpdir("ttgo-plot");
    let out = tt(&[
        "plot",
        "-f",
        "himmelblau-task",
        "--dim",
        "4",
        "--task-dims",
        "2",
        "--task",
        "11,7",
        "--grid",
        "40",
        "--fine-grid",
        "0",
        "--samples",
        "1000",
        "--output",
        p(&dir.join("h")),
    ]);
    ok(&out);
    let svg = std::fs::read_to_string(dir.join("h.svg")).unwrap();
    // Four panels of 120 x 120 cells and 1000 samples each: the heatmaps are images.
    assert!(svg.len() < 500_000, "{} bytes", svg.len());
    assert_eq!(svg.matches("<image").count(), 4);
    assert!(svg.contains("cost, log scale (dark: low)"));
    assert!(svg.contains("best solution") && svg.contains("1000 samples"));
    let png = std::fs::read(dir.join("h.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    std::fs::remove_dir_all(&dir).ok();
}
