//! Issue 10, section 6: bad input that crashed, hung or gave wrong output. Every case is a
//! usage error (exit code 2) whose message names the flag to change; none of them allocates
//! the size it is given (absurd sizes are checked against a memory estimate first, with
//! `--max-memory` fixed so that the outcome does not depend on the machine).
//!
//! Command lines are one string as in `common`: `{m}` stands for a small model, `{dir}` for
//! the scratch folder.

mod common;

use common::Scratch;
use std::path::Path;

/// A float64 `.npy` of shape `(rows, cols)`.
fn write_npy(path: &Path, rows: usize, cols: usize, data: &[f64]) {
    common::write_npy(path, &[rows, cols], data);
}

#[test]
fn max_memory_is_a_global_flag_that_bounds_every_size() {
    let s = Scratch::with_model("max-memory");
    let help = s.ok("--help");
    assert!(
        help.contains("--max-memory") && help.contains("[default:"),
        "{help}"
    );
    let help = s.ok("cross --help");
    assert!(
        help.contains("--max-memory") && help.contains("ulimit -v"),
        "{help}"
    );
    // The same run fits 64M and not 1M; the message names the flag, the estimate and the limit.
    let run = "cross -e x0*x1 --dim 2 --grid 2000 -o {dir}/a.ttm";
    s.usage(
        &format!("--max-memory 1M {run}"),
        &[
            "`--grid` needs about",
            "memory limit is 1.0 MiB",
            "--max-memory",
        ],
    );
    s.ok(&format!("{run} --max-memory 64M"));
    for bad in ["0", "12X", "nan", "1e400"] {
        s.usage(&format!("--max-memory {bad} functions"), &["--max-memory"]);
    }
}

#[test]
fn absurd_cross_sizes_are_errors_before_allocating() {
    let s = Scratch::with_model("cross");
    let f = "cross -f rosenbrock --dim 2 -o {dir}/a.ttm --max-memory 1G";
    // A capacity-overflow panic, then an abort.
    s.usage(
        &format!("{f} --validation-size 18446744073709551615"),
        &["`--validation-size` needs more than 16 EiB", "1.0 GiB"],
    );
    s.usage(
        &format!("{f} --validation-size 1000000000"),
        &["`--validation-size` needs about 37 GiB"],
    );
    // A hang.
    s.usage(
        &format!("{f} --method one-site --kick-rank 1000000000"),
        &["`--kick-rank`", "at most 100"],
    );
    // The first sampled matrix, checked before the domain computes its nodes; and where
    // the grid is built first (tt optimize), the nodes themselves: 30 x 2^24 x 8 bytes.
    s.usage(
        "cross -f rosenbrock --dim 30 --grid 16777216 -o {dir}/a.ttm",
        &["`--grid` needs about 340 GiB", "--max-memory"],
    );
    s.usage(
        "optimize -e x0 --dim 30 --grid 16777216 --max-memory 1G",
        &["`--grid` needs about 3.8 GiB", "1.0 GiB"],
    );
    // The 2-D case with 10^6 nodes runs (in seconds, since the cache inserts in request
    // order); below its memory it is an error at once.
    s.usage(
        "cross -e x0*x1 --dim 2 --grid 1000000 -o {dir}/a.ttm --max-memory 100M",
        &["`--grid` needs about", "100 MiB"],
    );
}

#[test]
fn absurd_counts_are_errors_before_allocating() {
    let s = Scratch::with_model("counts");
    let g = "--max-memory 1G";
    let him = "-f himmelblau --dim 2";
    for (cmd, needle) in [
        (
            "sample {m} --count 1000000000 -o {dir}/s.npy".to_string(),
            "`--count` needs about 30 GiB",
        ),
        // Checked before the model is built.
        (
            format!("optimize {him} --samples 1000000000"),
            "`--samples` needs about",
        ),
        (
            format!("plot {him} --samples 1000000000 -o {{dir}}/p"),
            "`--samples` needs about",
        ),
        (
            format!("benchmark {him} --samples 1,1000000000"),
            "`--samples` needs about",
        ),
        (
            format!("benchmark {him} --cases 1000000000000"),
            "`--cases` needs about",
        ),
        (
            "ergodic run --steps 100000000000 -o {dir}/e".into(),
            "`--steps` needs about",
        ),
        (
            "ergodic run --components 1000000000 -o {dir}/e".into(),
            "`--components` needs about",
        ),
        (
            "ergodic compare --trials 1000000000000".into(),
            "`--trials` needs about",
        ),
        (
            "ergodic compare --attempts 1000000000000 --plot {dir}/c".into(),
            "`--attempts` needs about",
        ),
        (
            "ergodic bench --dims 2 --naive-steps 100000000000".into(),
            "`--naive-steps` needs about",
        ),
    ] {
        s.usage(&format!("{cmd} {g}"), &[needle, "1.0 GiB"]);
    }
    // A large --keep is a cap on the solutions, not an allocation.
    s.ok(&format!(
        "optimize {him} --grid 20 --fine-grid 0 --keep 1000000000"
    ));
}

#[test]
fn one_node_axes_beams_below_k_and_empty_lists_are_rejected() {
    let s = Scratch::with_model("lists");
    let opt = "optimize -f himmelblau --dim 2";
    s.usage(
        "cross -e x0*x1 --dim 2 --grid 1 -o {m}",
        &["--grid 1", "at least 2 nodes"],
    );
    for axis in ["chebyshev", "gauss-legendre"] {
        s.usage(
            &format!("cross -e x0 --dim 1 --grid 1 --axis {axis} -o {{m}}"),
            &["--grid 1"],
        );
    }
    s.usage(&format!("{opt} --grid 1"), &["--grid 1"]);
    // --beam below k was silently raised.
    s.usage("search {m} --top-k 5 --beam 2", &["--beam 2", "--top-k 5"]);
    s.usage(
        &format!("{opt} --top-k 5 --beam 2"),
        &["--beam 2", "--top-k"],
    );
    s.usage(
        &format!("{opt} --beam 50"),
        &["--beam 50", "100 candidates"],
    );
    s.usage(&format!("{opt} --samples 10 --beam 50"), &["--beam"]);
    // Without --beam the default beam follows a large --top-k.
    assert!(s.json("search {m} --top-k 150 --json")["candidates"].is_array());
    // Empty lists, counts of zero, figures the renderer refuses (it takes a million shapes:
    // --resolution 1000 always failed after the build).
    s.usage_each(
        "plot -f himmelblau --dim 2 -o {dir}/p",
        &[
            ("--alphas ,", "--alphas: give at least one"),
            ("--alphas 0,1", "`--alphas`"),
            ("--alphas nan", "`--alphas`"),
            ("--samples 0", "--samples"),
            ("--resolution 1000", "--resolution"),
            ("--samples 400000", "lower --resolution, --samples"),
            ("--resolution 1", "--resolution must be in 2..=1000"),
        ],
    );
    let bench = "benchmark -f himmelblau --dim 2";
    s.usage(&format!("{bench} --samples ,"), &["`--samples`"]);
    s.usage(&format!("{bench} --alphas ,"), &["`--alphas`"]);
    s.usage(
        &format!("{bench} --threshold nan"),
        &["`--threshold`", "NaN"],
    );
    s.usage("eval {m} --points ;", &["--points: no rows"]);
    s.usage("eval {m} --indices ;;", &["--indices: no rows"]);
}

#[test]
fn fine_grid_zero_means_no_refinement_and_other_sizes_are_checked() {
    let s = Scratch::with_model("fine");
    let opt = "optimize -f himmelblau --dim 2";
    let j = s.json(&format!("{opt} --grid 30 --fine-grid 0 --json"));
    assert_eq!(j["modes"], serde_json::json!([30, 30]), "{j}");
    let j = s.json(&format!("{opt} --grid 30 --fine-grid 90 --json"));
    assert_eq!(j["modes"], serde_json::json!([90, 90]), "{j}");
    s.usage(
        &format!("{opt} --fine-grid 1"),
        &["--fine-grid 1", "0 (no refinement)"],
    );
    s.usage(
        &format!("{opt} --fine-grid 100000000"),
        &["--fine-grid 100000000"],
    );
    // The refined model and its normalization must fit: named by --fine-grid, not `grid`.
    s.usage(
        &format!("{opt} --grid 20 --fine-grid 16777216 --max-memory 1G"),
        &["`--fine-grid` needs about", "1.0 GiB"],
    );
}

#[test]
fn parameters_are_named_as_the_user_spells_them() {
    let s = Scratch::with_model("names");
    // It named `max_rank`.
    s.usage(
        "ergodic run --round-period 0 --steps 1 -o {dir}/e",
        &["`--round-period`"],
    );
    // A huge period was blamed on `--max-rank`.
    s.usage(
        "ergodic run --round-period 100000 --steps 1 -o {dir}/e",
        &["`--round-period`", "max_rank + round_period <= 512"],
    );
    s.usage(
        "ergodic run --steps 0 -o {dir}/e",
        &["--steps must be at least 1"],
    );
    s.usage("ergodic bench --dims 2 --steps 0", &["--steps"]);
    s.usage("ergodic compare --gmms 0", &["--gmms"]);
    s.usage(
        "ergodic compare --strategies ,",
        &["--strategies: give at least one"],
    );
    s.usage("functions --dim 0", &["--dim"]);
}

#[test]
fn nan_points_are_named_with_their_row_and_column() {
    let s = Scratch::with_model("nan");
    s.usage("eval {m} --points 0.1,nan", &["row 0", "axis 1", "NaN"]);
    std::fs::write(s.path("nan.csv"), "0.1,0.2\n0.3,nan\n").unwrap();
    s.usage(
        "eval {m} --input {dir}/nan.csv",
        &["row 1", "axis 1", "NaN"],
    );
    write_npy(&s.path("nan.npy"), 2, 2, &[0.1, 0.2, f64::NAN, 0.3]);
    s.usage(
        "eval {m} --input {dir}/nan.npy",
        &["row 1", "axis 0", "NaN"],
    );
    write_npy(&s.path("idx.npy"), 2, 2, &[0.0, 1.0, 2.0, f64::NAN]);
    s.usage(
        "eval {m} --input {dir}/idx.npy --as-indices",
        &["row 1 column 1", "NaN is not a valid index"],
    );
    write_npy(&s.path("empty.npy"), 0, 2, &[]);
    s.usage("eval {m} --input {dir}/empty.npy", &["holds no rows"]);
    // Shape mismatches are still reported as such.
    s.usage("eval {m} --points 0.1,0.2,0.3", &["row 0 has 3 values"]);
}

#[test]
fn bounds_and_grids_that_break_the_axes_are_rejected() {
    let s = Scratch::with_model("axes");
    // The O(n^2) Gauss-Legendre rule took minutes at 10^5 nodes.
    s.usage(
        "cross -e x0 --dim 1 --axis gauss-legendre --grid 100000 -o {dir}/a.ttm",
        &["`--grid`", "Gauss-Legendre", "at most 8192"],
    );
    // The nodes overflowed to infinity and the error blamed the function.
    s.usage(
        "cross -e x0 --dim 1 --bounds 1e308:1.7e308 -o {dir}/a.ttm",
        &["`--bounds`", "overflow"],
    );
}

#[test]
fn table_outputs_need_npy_or_csv_before_any_work() {
    let s = Scratch::with_model("table-ext");
    // `sample` wrote numpy bytes to `s.xyz`, `eval` text to `v.txt`, both after the work.
    for cmd in [
        "sample {m} -n 5 -o {dir}/s.xyz",
        "eval {m} --points 0.1,0.2 -o {dir}/v.txt",
        "ttpi step --system pendulum --states {dir}/s.npy --actions {dir}/a.npy -o {dir}/n.dat",
        "ttpi step --system pendulum --states {dir}/s.npy --actions {dir}/a.npy -o {dir}/n.npy \
         --rewards {dir}/r.txt",
    ] {
        s.usage(cmd, &["use the extension .npy", ".csv"]);
    }
    assert!(!s.path("s.xyz").exists() && !s.path("v.txt").exists());
    // Both extensions, in any case, still work.
    s.ok("sample {m} -n 5 -o {dir}/s.NPY");
    s.ok("eval {m} --points 0.1,0.2 -o {dir}/v.csv");
}

#[test]
fn a_budget_that_ends_before_the_first_sweep_is_an_error_not_a_zero_model() {
    let s = Scratch::new("budget");
    // It saved a zero model with a warning and exit code 0.
    s.usage(
        "cross -e x0+x1 --dim 2 --grid 10 --max-evals 1 -o {dir}/a.ttm",
        &[
            "--max-evals",
            "ran out before the first sweep",
            "at least 20",
        ],
    );
    assert!(!s.path("a.ttm").exists());
}

#[test]
fn robot_arguments_name_the_flag_at_fault() {
    let s = Scratch::new("robot-args");
    let train = "ik train --robot planar2 --task-box 0.5:1.5,-0.5:0.5 --output {dir}/m.ttm";
    // `--betas` and `--margin` were reported as `--weights` with a Debug dump.
    s.usage_each(
        train,
        &[
            ("--betas 0,1,1", "`--betas`"),
            ("--margin -1", "`--margin`"),
            ("--margin nan", "`--margin`"),
            ("--weights 1,-1,0", "`--weights`"),
            // All-zero weights made a constant model that ignores the target.
            ("--weights 0,0,0", "the position weight"),
        ],
    );
    // A limit for a joint the URDF does not have was silently ignored.
    let urdf = s.path("arm.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="arm"><link name="a"/><link name="b"/>
           <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
           <axis xyz="0 0 1"/></joint></robot>"#,
    )
    .unwrap();
    s.usage(
        "robot info --robot {dir}/arm.urdf --joint-limits k=0:1",
        &["`k`", "not a joint", "its joints: j"],
    );
    s.ok("robot info --robot {dir}/arm.urdf --joint-limits j=0:1");
    // A trajectory of 10^11 points aborted the process on allocation.
    s.usage(
        "plan train --task fixed --robot planar2 --start 0,0 --goal 1,0 --steps 100000000000 \
         --output {dir}/p.ttm --max-memory 1G",
        &["`--steps` needs about", "1.0 GiB"],
    );
    s.usage(
        "ttpi train --system pendulum --test-starts 100000000000000 -o {dir}/p.ttm \
         --max-memory 1G",
        &["`--test-starts` needs about"],
    );
    // `plan query --samples 0` drew one sample; `ik query` refused it.
    s.ok(
        "plan train --task reach --robot planar2 --start 0,0 --task-box 0.5:1.5,-0.5:0.5 \
         --grid 5,8 --max-rank 5 --output {dir}/reach.ttm",
    );
    s.usage(
        "plan query --model {dir}/reach.ttm --target 1,0 --samples 0",
        &["--samples must be at least 1"],
    );
}

#[test]
fn a_model_through_npz_keeps_its_kind() {
    let s = Scratch::new("npz-kind");
    s.ok(
        "ik train --robot planar2 --task-box 0.5:1.5,-0.5:0.5 --grid 10,20 --fine-grid 0 \
         --max-rank 10 --output {dir}/ik.ttm",
    );
    s.ok("convert {dir}/ik.ttm {dir}/ik.npz");
    s.ok("convert {dir}/ik.npz {dir}/back.ttm");
    // It came back as a plain TT: "is not a model of `tt ik train`".
    for m in ["ik.npz", "back.ttm"] {
        let out = s.json(&format!("ik query --model {{dir}}/{m} --target 1,0 --json"));
        let best = &out["solutions"][0];
        assert!(
            best["position_error"].as_f64().unwrap() < 1e-3,
            "{m}: {out}"
        );
    }
}

#[test]
fn fit_data_and_sizes_are_checked_and_named() {
    let s = Scratch::new("fit-args");
    let rows = 50;
    let data = |big: f64| -> Vec<f64> {
        (0..rows)
            .flat_map(|i| {
                let (a, b) = (i as f64 / 49.0, ((i * 7919) % 97) as f64 / 97.0);
                [a, b, big * (1.0 + a * b)]
            })
            .collect()
    };
    write_npy(&s.path("big.npy"), rows, 3, &data(1e300));
    write_npy(&s.path("ok.npy"), rows, 3, &data(1.0));
    // Targets of 1e300 gave a fit whose errors were NaN (printed as null) with exit 0.
    s.usage(
        "fit --data {dir}/big.npy --basis legendre:3 -o {dir}/f.ttm",
        &["target of row 0 is 1e300", "rescale the targets"],
    );
    // An absurd batch was blamed on `--max-rank`.
    s.usage(
        "fit --data {dir}/ok.npy --basis legendre:3 --batch 100000000000000 -o {dir}/f.ttm \
         --max-memory 1G",
        &["`--batch` needs about"],
    );
    s.ok("fit --data {dir}/ok.npy --basis legendre:3 -o {dir}/f.ttm");
}

#[test]
fn model_and_output_paths_are_checked_before_any_work() {
    let s = Scratch::with_model("out-paths");
    // Any extension but .npz was written as a native model (`-o m.npy` gave a .ttm file
    // named .npy), and a missing folder failed only after the work (exit 1).
    let ext = "use the extension .ttm (native) or .npz (numpy)";
    for cmd in [
        "cross -e x0 --dim 1 -o {dir}/a.npy",
        "round {m} -o {dir}/a.npy",
        "optimize -f himmelblau --dim 2 --save {dir}/a.npy",
        "ik train --robot planar2 --task-box 0.5:1.5,-0.5:0.5 --output {dir}/a.npy",
    ] {
        s.usage(cmd, &[ext]);
    }
    assert!(!s.path("a.npy").exists());
    s.usage(
        "ttpi train --system pendulum -o {dir}/a.npz",
        &["--output", "use the extension .ttm"],
    );
    let missing = "the folder";
    for cmd in [
        "cross -e x0 --dim 1 -o {dir}/no/a.ttm",
        "cross -e x0 --dim 1 -o {dir}/a.ttm --plot {dir}/no/p",
        "plan train --task reach --robot planar2 --start 0,0 --task-box 0.5:1.5,-0.5:0.5 \
         --output {dir}/no/p.ttm",
        "ttpi train --system pendulum -o {dir}/no/p.ttm",
        "plot -f himmelblau --dim 2 -o {dir}/no/p",
        "eval {m} --points 0.1,0.2 -o {dir}/no/v.npy",
        "sample {m} -n 3 -o {dir}/no/s.npy",
        "convert {m} {dir}/no/m.npz",
        "ergodic run --steps 2 -o {dir}/no/e",
    ] {
        s.usage(cmd, &[missing, "does not exist", "no"]);
    }
    assert!(!s.path("a.ttm").exists());
    // A folder as the output; an ergodic prefix `DIR/` wrote `DIR_trajectory.csv` beside it.
    std::fs::create_dir_all(s.path("d.ttm")).unwrap();
    s.usage("cross -e x0 --dim 1 -o {dir}/d.ttm", &["names a folder"]);
    s.usage(
        "ergodic run --steps 2 -o {dir}/",
        &["--out", "names a folder"],
    );
}

#[test]
fn a_ttgo_budget_that_ends_before_the_first_sweep_names_max_evals() {
    let s = Scratch::new("ttgo-budget");
    // It blamed the cost: "the density ... is not positive anywhere on the grid: rescale the
    // cost or use a smaller beta".
    for cmd in [
        "optimize -f himmelblau --dim 2 --max-evals 30",
        "ik train --robot planar2 --task-box 0.5:1.5,-0.5:0.5 --grid 10,20 --fine-grid 0 \
         --max-rank 10 --max-evals 100 --output {dir}/ik.ttm",
    ] {
        let err = s.usage(cmd, &["`--max-evals`", "before the first sweep"]);
        assert!(!err.contains("beta"), "{err}");
    }
    assert!(!s.path("ik.ttm").exists());
}

#[test]
fn model_flags_refuse_models_of_another_kind() {
    let s = Scratch::with_model("model-kinds");
    // A `tt cross` model of the cost itself was taken as TTGO's density of it.
    s.usage(
        "optimize -e x0*x1+1 --dim 2 --model {m}",
        &["--model", "is not a TTGO model", "--save"],
    );
    s.usage(
        "plot -f himmelblau --dim 2 --model {m} -o {dir}/p",
        &["is not a TTGO model"],
    );
    s.ok(
        "ik train --robot planar2 --task-box 0.5:1.5,-0.5:0.5 --grid 10,20 --fine-grid 0 \
         --max-rank 10 --output {dir}/ik.ttm",
    );
    // It named the library's `task_dims`.
    s.usage(
        "optimize -e x0+x1+x2+x3 --dim 4 --model {dir}/ik.ttm",
        &["`--task-dims`"],
    );
    s.ok("ttpi train --system pendulum --grid 24,9 --iterations 2 -o {dir}/p.ttm");
    // A policy (mostly negative values, clamped to zero) was explored as a density.
    s.usage(
        "ergodic run --model {dir}/p.ttm --steps 2 -o {dir}/e",
        &["--model", "not a density"],
    );
    // The value beside the policy was refused for its axes only.
    common::write_npy(&s.path("s.npy"), &[1, 2], &[0.1, 0.2]);
    for cmd in [
        "ttpi act --policy {dir}/p.value.ttm --states {dir}/s.npy -o {dir}/a.npy",
        "ttpi train --system pendulum --iterations 3 --resume -o {dir}/p.value.ttm",
    ] {
        s.usage(cmd, &["is the value function", "P.ttm for P.value.ttm"]);
    }
}

#[test]
fn tables_are_read_alike_and_their_problems_are_usage_errors() {
    let s = Scratch::with_model("tables");
    common::write_npy(&s.path("cube.npy"), &[1, 1, 2], &[0.1, 0.2]);
    common::write_npy(&s.path("none.npy"), &[0, 2], &[]);
    std::fs::write(s.path("junk.npy"), b"not numpy at all").unwrap();
    s.ok("ttpi train --system pendulum --grid 24,9 --iterations 2 -o {dir}/p.ttm");
    // A 3-D array and a corrupt file exited with 1 ("model file: ...: npy: ..."), a
    // wrong width with 2.
    s.usage(
        "eval {m} --input {dir}/cube.npy",
        &["--input", "3-dimensional"],
    );
    for cmd in [
        "eval {m} --input {dir}/junk.npy",
        "ttpi act --policy {dir}/p.ttm --states {dir}/junk.npy -o {dir}/a.npy",
    ] {
        let err = s.usage(cmd, &["junk.npy", "not a .npy file"]);
        assert!(!err.contains("model file"), "{err}");
    }
    s.usage(
        "eval {m} --input {dir}/missing.npy",
        &["--input", "missing.npy"],
    );
    // Zero states gave zero actions and exit 0; `eval` refused them.
    s.usage(
        "ttpi act --policy {dir}/p.ttm --states {dir}/none.npy -o {dir}/a.npy",
        &["--states", "holds no rows"],
    );
    // NaN was told to use --extrapolate, which refuses it too.
    let err = s.usage("eval {m} --points nan,0.1", &["NaN"]);
    assert!(!err.contains("--extrapolate"), "{err}");
    // Far outside the bounds the continuation overflowed and printed NaN with exit 0.
    s.usage(
        "eval {m} --points 1e160,1e160 --extrapolate",
        &["row 0", "NaN", "too far outside the bounds"],
    );
}

#[test]
fn flags_that_were_ignored_or_misnamed() {
    let s = Scratch::with_model("flags");
    // Parameters named as the library spells them.
    s.usage("round {m} --tol nan -o {dir}/r.ttm", &["`--tol`"]);
    s.usage("round {m} --max-rank 0 -o {dir}/r.ttm", &["`--max-rank`"]);
    s.usage("cross -f '' --dim 2 -o {m}", &["`--function`"]);
    s.ok("cross -e 0*x0 --dim 2 --grid 4 -o {dir}/zero.ttm");
    s.usage(
        "sample {dir}/zero.ttm -n 3 -o {dir}/s.npy",
        &["zero.ttm", "is zero"],
    );
    // `--mass-offset` without `--added-mass` was ignored.
    s.ok("ttpi train --system pendulum --grid 24,9 --iterations 2 -o {dir}/p.ttm");
    s.usage(
        "ttpi eval --policy {dir}/p.ttm --mass-offset 0.01,0.01",
        &["--mass-offset", "--added-mass"],
    );
    // A negative success threshold made every run a silent failure.
    s.ok(
        "ik train --robot planar2 --task-box 0.5:1.5,-0.5:0.5 --grid 10,20 --fine-grid 0 \
         --max-rank 10 --output {dir}/ik.ttm",
    );
    s.ok(
        "plan train --task reach --robot planar2 --start 0,0 --task-box 0.5:1.5,-0.5:0.5 \
         --grid 5,8 --max-rank 5 --output {dir}/plan.ttm",
    );
    for cmd in [
        "ik eval --model {dir}/ik.ttm --threshold=-1",
        "plan eval --model {dir}/plan.ttm --threshold=-1",
    ] {
        s.usage(cmd, &["--threshold -1", ">= 0"]);
    }
    // "its links are link0..link3" for planar3, whose link1 it refused.
    s.usage(
        "robot fk --robot planar3 --q 0,0,0 --tip link1",
        &["`link1` is not a tip", "only tip", "link0..link2"],
    );
}
