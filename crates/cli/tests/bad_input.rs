//! Issue 10, section 6: bad input that crashed, hung or gave wrong output. Every case is a
//! usage error (exit code 2) whose message names the flag to change; none of them allocates
//! the size it is given (absurd sizes are checked against a memory estimate first, with
//! `--max-memory` fixed so that the outcome does not depend on the machine).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tt"))
        .args(args)
        .output()
        .expect("run tt")
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tt-bad-input-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Runs `args`, expects exit code 2 and every needle in stderr; returns stderr.
fn usage_error(args: &[&str], needles: &[&str]) -> String {
    let out = tt(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: stderr lacks '{n}': {err}");
    }
    err
}

fn ok(args: &[&str]) -> String {
    let out = tt(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// `a` then `b`.
fn cat<'a>(a: &[&'a str], b: &[&'a str]) -> Vec<&'a str> {
    a.iter().chain(b).copied().collect()
}

/// A float64 `.npy` of shape `(rows, cols)`.
fn write_npy(path: &Path, rows: usize, cols: usize, data: &[f64]) {
    let mut header =
        format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({rows}, {cols}), }}");
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
    bytes.extend_from_slice(header.as_bytes());
    for v in data {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn max_memory_is_a_global_flag_that_bounds_every_size() {
    let dir = tmpdir("max-memory");
    let m = dir.join("m.ttm");
    let help = ok(&["--help"]);
    assert!(
        help.contains("--max-memory") && help.contains("[default:"),
        "{help}"
    );
    let help = ok(&["cross", "--help"]);
    assert!(
        help.contains("--max-memory") && help.contains("ulimit -v"),
        "{help}"
    );
    // The same run fits 64M and not 1M; the message names the flag, the estimate and the limit.
    let small = ["-e", "x0 * x1", "--dim", "2", "--grid", "2000", "-o", p(&m)];
    let args: Vec<&str> = ["--max-memory", "1M", "cross"]
        .iter()
        .chain(&small)
        .copied()
        .collect();
    usage_error(
        &args,
        &[
            "`--grid` needs about",
            "memory limit is 1.0 MiB",
            "--max-memory",
        ],
    );
    let args: Vec<&str> = ["cross"]
        .iter()
        .chain(&small)
        .chain(&["--max-memory", "64M"])
        .copied()
        .collect();
    ok(&args);
    for bad in ["0", "12X", "nan", "1e400"] {
        usage_error(&["--max-memory", bad, "functions"], &["--max-memory"]);
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn absurd_cross_sizes_are_errors_before_allocating() {
    let dir = tmpdir("cross");
    let m = dir.join("m.ttm");
    let f = [
        "cross",
        "-f",
        "rosenbrock",
        "--dim",
        "2",
        "-o",
        p(&m),
        "--max-memory",
        "1G",
    ];
    let with =
        |extra: &[&str]| -> Vec<String> { f.iter().chain(extra).map(|s| s.to_string()).collect() };
    let cases: &[(&[&str], &[&str])] = &[
        // Capacity overflow panic, then an abort.
        (
            &["--validation-size", "18446744073709551615"],
            &[
                "`--validation-size` needs about more than 16 EiB",
                "1.0 GiB",
            ],
        ),
        (
            &["--validation-size", "1000000000"],
            &["`--validation-size` needs about 37 GiB"],
        ),
        // A hang.
        (
            &["--method", "one-site", "--kick-rank", "1000000000"],
            &["`--kick-rank`", "at most 100"],
        ),
    ];
    for (extra, needles) in cases {
        let args = with(extra);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        usage_error(&args, needles);
    }
    // The nodes of the domain itself, 30 x 2^24 x 8 bytes (and with more memory the first
    // sampled matrix, 340 GiB: see the 2-D case below for that check).
    usage_error(
        &[
            "cross",
            "-f",
            "rosenbrock",
            "--dim",
            "30",
            "--grid",
            "16777216",
            "-o",
            p(&m),
            "--max-memory",
            "1G",
        ],
        &["`--grid` needs about 3.8 GiB", "--max-memory"],
    );
    // The 2-D case with 10^6 nodes runs (in seconds, see the cache's request-order inserts);
    // below its memory it is an error at once.
    usage_error(
        &[
            "cross",
            "-e",
            "x0*x1",
            "--dim",
            "2",
            "--grid",
            "1000000",
            "-o",
            p(&m),
            "--max-memory",
            "100M",
        ],
        &["`--grid` needs about", "100 MiB"],
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn absurd_counts_are_errors_before_allocating() {
    let dir = tmpdir("counts");
    let m = dir.join("m.ttm");
    ok(&[
        "cross",
        "-e",
        "x0 * x1 + 1",
        "--dim",
        "2",
        "--grid",
        "8",
        "-o",
        p(&m),
    ]);
    let g = ["--max-memory", "1G"];
    let run = |args: &[&str], needles: &[&str]| {
        let all: Vec<&str> = args.iter().chain(&g).copied().collect();
        usage_error(&all, needles);
    };
    run(
        &[
            "sample",
            p(&m),
            "--count",
            "1000000000",
            "-o",
            p(&dir.join("s.npy")),
        ],
        &["`--count` needs about 30 GiB", "1.0 GiB"],
    );
    // Checked before the model is built.
    run(
        &[
            "optimize",
            "-f",
            "himmelblau",
            "--dim",
            "2",
            "--samples",
            "1000000000",
        ],
        &["`--samples` needs about"],
    );
    run(
        &[
            "plot",
            "-f",
            "himmelblau",
            "--dim",
            "2",
            "--samples",
            "1000000000",
            "-o",
            p(&dir.join("p")),
        ],
        &["`--samples` needs about"],
    );
    run(
        &[
            "benchmark",
            "-f",
            "himmelblau",
            "--dim",
            "2",
            "--samples",
            "1,1000000000",
        ],
        &["`--samples` needs about"],
    );
    run(
        &[
            "benchmark",
            "-f",
            "himmelblau",
            "--dim",
            "2",
            "--cases",
            "1000000000000",
        ],
        &["`--cases` needs about"],
    );
    run(
        &[
            "ergodic",
            "run",
            "--steps",
            "100000000000",
            "-o",
            p(&dir.join("e")),
        ],
        &["`--steps` needs about"],
    );
    run(
        &[
            "ergodic",
            "run",
            "--components",
            "1000000000",
            "-o",
            p(&dir.join("e")),
        ],
        &["`--components` needs about"],
    );
    run(
        &["ergodic", "compare", "--trials", "1000000000000"],
        &["`--trials` needs about"],
    );
    run(
        &[
            "ergodic",
            "compare",
            "--attempts",
            "1000000000000",
            "--plot",
            p(&dir.join("c")),
        ],
        &["`--attempts` needs about"],
    );
    run(
        &[
            "ergodic",
            "bench",
            "--dims",
            "2",
            "--naive-steps",
            "100000000000",
        ],
        &["`--naive-steps` needs about"],
    );
    // A large --keep is a cap on the solutions, not an allocation.
    ok(&[
        "optimize",
        "-f",
        "himmelblau",
        "--dim",
        "2",
        "--grid",
        "20",
        "--fine-grid",
        "0",
        "--keep",
        "1000000000",
    ]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn one_node_axes_beams_below_k_and_empty_lists_are_rejected() {
    let dir = tmpdir("lists");
    let m = dir.join("m.ttm");
    ok(&[
        "cross",
        "-e",
        "x0 * x1 + 1",
        "--dim",
        "2",
        "--grid",
        "8",
        "-o",
        p(&m),
    ]);
    let him = ["optimize", "-f", "himmelblau", "--dim", "2"];
    usage_error(
        &[
            "cross",
            "-e",
            "x0 * x1",
            "--dim",
            "2",
            "--grid",
            "1",
            "-o",
            p(&m),
        ],
        &["--grid 1", "at least 2 nodes"],
    );
    for axis in ["chebyshev", "gauss-legendre"] {
        usage_error(
            &[
                "cross",
                "-e",
                "x0",
                "--dim",
                "1",
                "--grid",
                "1",
                "--axis",
                axis,
                "-o",
                p(&m),
            ],
            &["--grid 1"],
        );
    }
    usage_error(&cat(&him, &["--grid", "1"]), &["--grid 1"]);
    // --beam below k was silently raised.
    usage_error(
        &["search", p(&m), "--top-k", "5", "--beam", "2"],
        &["--beam 2", "--top-k 5"],
    );
    usage_error(
        &cat(&him, &["--top-k", "5", "--beam", "2"]),
        &["--beam 2", "--top-k"],
    );
    usage_error(
        &cat(&him, &["--beam", "50"]),
        &["--beam 50", "100 candidates"],
    );
    usage_error(
        &cat(&him, &["--samples", "10", "--beam", "50"]),
        &["--beam"],
    );
    // Without --beam the default beam follows a large --top-k.
    let out = ok(&["search", p(&m), "--top-k", "150", "--json"]);
    assert!(out.lines().last().unwrap().contains("candidates"), "{out}");
    // Empty lists and zero counts.
    let plot = |extra: &[&str]| -> Vec<String> {
        [
            "plot",
            "-f",
            "himmelblau",
            "--dim",
            "2",
            "-o",
            p(&dir.join("p")),
        ]
        .iter()
        .chain(extra)
        .map(|s| s.to_string())
        .collect()
    };
    for (extra, needle) in [
        (&["--alphas", ","][..], "--alphas"),
        (&["--alphas", "0,1"][..], "`--alphas`"),
        (&["--alphas", "nan"][..], "`--alphas`"),
        (&["--samples", "0"][..], "--samples"),
        // The PNG renderer refuses a million shapes: --resolution 1000 always failed.
        (&["--resolution", "1000"][..], "--resolution"),
        (
            &["--samples", "400000"][..],
            "lower --resolution, --samples",
        ),
        (
            &["--resolution", "1"][..],
            "--resolution must be in 2..=1000",
        ),
    ] {
        let a = plot(extra);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        usage_error(&a, &[needle]);
    }
    let bench = ["benchmark", "-f", "himmelblau", "--dim", "2"];
    usage_error(&cat(&bench, &["--samples", ","]), &["`--samples`"]);
    usage_error(&cat(&bench, &["--alphas", ","]), &["`--alphas`"]);
    usage_error(
        &cat(&bench, &["--threshold", "nan"]),
        &["`--threshold`", "NaN"],
    );
    usage_error(&["eval", p(&m), "--points", ";"], &["--points: no rows"]);
    usage_error(
        &["eval", p(&m), "--indices", " ; "],
        &["--indices: no rows"],
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn fine_grid_zero_means_no_refinement_and_other_sizes_are_checked() {
    let out = ok(&[
        "optimize",
        "-f",
        "himmelblau",
        "--dim",
        "2",
        "--grid",
        "30",
        "--fine-grid",
        "0",
        "--json",
    ]);
    let j: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    assert_eq!(j["modes"], serde_json::json!([30, 30]), "{j}");
    let out = ok(&[
        "optimize",
        "-f",
        "himmelblau",
        "--dim",
        "2",
        "--grid",
        "30",
        "--fine-grid",
        "90",
        "--json",
    ]);
    let j: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    assert_eq!(j["modes"], serde_json::json!([90, 90]), "{j}");
    let him = ["optimize", "-f", "himmelblau", "--dim", "2"];
    usage_error(
        &cat(&him, &["--fine-grid", "1"]),
        &["--fine-grid 1", "0 (no refinement)"],
    );
    usage_error(
        &cat(&him, &["--fine-grid", "100000000"]),
        &["--fine-grid 100000000"],
    );
    // The refined model and its normalization must fit: named by --fine-grid, not `grid`.
    usage_error(
        &cat(
            &him,
            &[
                "--grid",
                "20",
                "--fine-grid",
                "16777216",
                "--max-memory",
                "1G",
            ],
        ),
        &["`--fine-grid` needs about", "1.0 GiB"],
    );
}

#[test]
fn parameters_are_named_as_the_user_spells_them() {
    let dir = tmpdir("names");
    let e = dir.join("e");
    let e = p(&e);
    // It named `max_rank`.
    let err = usage_error(
        &[
            "ergodic",
            "run",
            "--round-period",
            "0",
            "--steps",
            "1",
            "-o",
            e,
        ],
        &["`--round-period`"],
    );
    assert!(!err.contains("max_rank"), "{err}");
    usage_error(
        &["ergodic", "run", "--steps", "0", "-o", e],
        &["--steps must be at least 1"],
    );
    usage_error(
        &["ergodic", "bench", "--dims", "2", "--steps", "0"],
        &["--steps"],
    );
    usage_error(&["ergodic", "compare", "--gmms", "0"], &["--gmms"]);
    usage_error(
        &["ergodic", "compare", "--strategies", ","],
        &["--strategies: give at least one"],
    );
    usage_error(&["functions", "--dim", "0"], &["--dim"]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn nan_points_are_named_with_their_row_and_column() {
    let dir = tmpdir("nan");
    let m = dir.join("m.ttm");
    ok(&[
        "cross",
        "-e",
        "x0 * x1 + 1",
        "--dim",
        "2",
        "--grid",
        "8",
        "-o",
        p(&m),
    ]);
    usage_error(
        &["eval", p(&m), "--points", "0.1,nan"],
        &["row 0", "axis 1", "NaN"],
    );
    let csv = dir.join("nan.csv");
    std::fs::write(&csv, "0.1,0.2\n0.3,nan\n").unwrap();
    usage_error(
        &["eval", p(&m), "--input", p(&csv)],
        &["row 1", "axis 1", "NaN"],
    );
    let npy = dir.join("nan.npy");
    write_npy(&npy, 2, 2, &[0.1, 0.2, f64::NAN, 0.3]);
    usage_error(
        &["eval", p(&m), "--input", p(&npy)],
        &["row 1", "axis 0", "NaN"],
    );
    let idx = dir.join("idx.npy");
    write_npy(&idx, 2, 2, &[0.0, 1.0, 2.0, f64::NAN]);
    usage_error(
        &["eval", p(&m), "--input", p(&idx), "--as-indices"],
        &["row 1 column 1", "NaN is not a valid index"],
    );
    let empty = dir.join("empty.npy");
    write_npy(&empty, 0, 2, &[]);
    usage_error(&["eval", p(&m), "--input", p(&empty)], &["holds no rows"]);
    // Shape mismatches are still reported as such.
    usage_error(
        &["eval", p(&m), "--points", "0.1,0.2,0.3"],
        &["row 0 has 3 values"],
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bounds_and_grids_that_break_the_axes_are_rejected() {
    let dir = tmpdir("axes");
    let m = dir.join("m.ttm");
    // The O(n^2) Gauss-Legendre rule took minutes at 10^5 nodes.
    usage_error(
        &[
            "cross",
            "-e",
            "x0",
            "--dim",
            "1",
            "--axis",
            "gauss-legendre",
            "--grid",
            "100000",
            "-o",
            p(&m),
        ],
        &["`--grid`", "Gauss-Legendre", "at most 8192"],
    );
    // The nodes overflowed to infinity and the error blamed the function.
    usage_error(
        &[
            "cross",
            "-e",
            "x0",
            "--dim",
            "1",
            "--bounds",
            "1e308:1.7e308",
            "-o",
            p(&m),
        ],
        &["`--bounds`", "overflow"],
    );
    std::fs::remove_dir_all(&dir).ok();
}
