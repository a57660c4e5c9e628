//! `tt ttpi` end to end: the contract of its subcommands (flags, files, JSON) and its bad
//! input (unknown system, a policy for another system, wrong-width or out-of-domain states,
//! a corrupt checkpoint on `--resume`, budgets): clear messages, exit 2 for usage and 1 for
//! failures while running, never a panic. Training runs use the pendulum on coarse grids
//! (a second or two).

mod common;

use common::Scratch;
use std::path::Path;

/// A float64 `.npy` of shape `(rows, cols)`.
fn write_npy(path: &Path, rows: usize, cols: usize, data: &[f64]) {
    common::write_npy(path, &[rows, cols], data);
}

fn read_npy(path: &Path) -> (Vec<usize>, Vec<f64>) {
    tensortrain::io::npy::read_npy(path).unwrap()
}

const TRAIN: &str = "ttpi train --system pendulum --grid 24,9";

#[test]
fn train_resume_eval_act_and_rollout_follow_the_contract() {
    let s = Scratch::new("ttpi-contract");
    let j = s.json(&format!(
        "{TRAIN} --test-starts 2 --iterations 2 -o {{dir}}/p.ttm --plot {{dir}}/train --json"
    ));
    assert!(s.path("train.svg").exists() && s.path("train.png").exists());
    assert_eq!(j["iterations"], 2);
    assert!(j["seconds"].as_f64().unwrap() > 0.0);
    assert_eq!(j["value_ranks"].as_array().unwrap().len(), 3);
    assert_eq!(j["advantage_ranks"].as_array().unwrap().len(), 4);
    assert_eq!(j["stop"], "max_iterations");
    assert_eq!(j["history"].as_array().unwrap().len(), 2);
    assert!(s.path("p.value.ttm").exists());
    // Resume continues the count; a budget already reached leaves the checkpoint as it is.
    let j = s.json(&format!(
        "{TRAIN} --iterations 3 -o {{dir}}/p.ttm --resume --json"
    ));
    assert_eq!(
        (
            j["iterations"].as_u64(),
            j["history"].as_array().unwrap().len()
        ),
        (Some(3), 1)
    );
    // ... and is the uninterrupted run, bit for bit (the checkpoint carries the pivots).
    s.ok(&format!("{TRAIN} --iterations 3 -o {{dir}}/q.ttm"));
    for f in ["p.ttm", "p.value.ttm"] {
        let g = f.replacen('p', "q", 1);
        let a = tensortrain::TtFunction::load(s.path(f)).unwrap();
        let b = tensortrain::TtFunction::load(s.path(&g)).unwrap();
        assert_eq!(a.tt(), b.tt(), "{f} and {g}");
        assert_eq!(a.meta("ttpi.pivots"), b.meta("ttpi.pivots"), "{f} and {g}");
    }
    let before = std::fs::read(s.path("p.ttm")).unwrap();
    let out = s.ok(&format!("{TRAIN} --iterations 3 -o {{dir}}/p.ttm --resume"));
    assert!(
        out.contains("nothing to do") && out.contains("--iterations 3"),
        "{out}"
    );
    assert_eq!(before, std::fs::read(s.path("p.ttm")).unwrap());
    let j = s.json(&format!(
        "{TRAIN} --iterations 9 --max-seconds 0.000001 -o {{dir}}/p.ttm --resume --json"
    ));
    assert_eq!(
        (j["stop"].as_str(), j["iterations"].as_u64()),
        (Some("max_seconds"), Some(4))
    );

    let j = s.json("ttpi eval --policy {dir}/p.ttm --starts 4 --steps 50 --json");
    for k in ["success_rate", "mean_return", "seconds_per_step"] {
        assert!(j[k].is_number(), "{k}: {j}");
    }
    assert!(
        j["mean_path_efficiency"].is_null(),
        "the pendulum has no path: {j}"
    );

    write_npy(&s.path("s.npy"), 3, 2, &[0.0, 0.0, 1.0, -2.0, -3.0, 5.0]);
    s.ok("ttpi act --policy {dir}/p.ttm --states {dir}/s.npy -o {dir}/a.npy");
    let (shape, a) = read_npy(&s.path("a.npy"));
    assert_eq!(shape, vec![3, 1]);
    let umax = 0.25 * 9.81;
    assert!(a.iter().all(|u| u.abs() <= umax + 1e-12), "{a:?}");
    // The actions are the policy's: the same as the library's on the loaded file.
    let (p, _) = robotics::ttpi::Policy::load(s.path("p.ttm")).unwrap();
    let (want, _) = p.try_act_batch(&[0.0, 0.0, 1.0, -2.0, -3.0, 5.0]).unwrap();
    assert_eq!(a, want);
    // --refine-actions: the library's refined actions, never worse by the model.
    s.ok("ttpi act --policy {dir}/p.ttm --states {dir}/s.npy -o {dir}/ar.npy --refine-actions");
    let (_, ar) = read_npy(&s.path("ar.npy"));
    let mut pr = p.clone();
    pr.set_refine(true);
    let (want_r, vr) = pr.try_act_batch(&[0.0, 0.0, 1.0, -2.0, -3.0, 5.0]).unwrap();
    assert_eq!(ar, want_r);
    let (_, vg) = p.try_act_batch(&[0.0, 0.0, 1.0, -2.0, -3.0, 5.0]).unwrap();
    assert!(vr.iter().zip(&vg).all(|(r, g)| r >= g), "{vr:?} {vg:?}");
    assert!(ar.iter().all(|u| u.abs() <= umax + 1e-12), "{ar:?}");
    let j = s.json("ttpi eval --policy {dir}/p.ttm --starts 4 --steps 50 --refine-actions --json");
    assert_eq!(j["refine_actions"], true);

    let out = s.ok("ttpi rollout --policy {dir}/p.ttm --state 0.1,-0.5 --steps 30 -o {dir}/roll");
    assert!(out.contains("30 steps"), "{out}");
    for f in [
        "trajectory.csv",
        "states.npy",
        "actions.npy",
        "rewards.npy",
        "rollout.svg",
        "rollout.png",
    ] {
        assert!(s.path("roll").join(f).exists(), "{f}");
    }
    // A negative first coordinate is a value, not a flag.
    s.ok("ttpi rollout --policy {dir}/p.ttm --state -0.1,0.5 --steps 3 -o {dir}/roll2 --no-plot");
    let (shape, st) = read_npy(&s.path("roll/states.npy"));
    assert_eq!(shape, vec![31, 2]);
    assert_eq!(&st[..2], &[0.1, -0.5]);
    let csv = std::fs::read_to_string(s.path("roll/trajectory.csv")).unwrap();
    assert!(
        csv.starts_with("t,theta [rad],theta_dot [rad/s],u [rad/s^2],reward\n"),
        "{csv}"
    );
    assert_eq!(csv.lines().count(), 32);
}

#[test]
fn keep_best_writes_the_policy_of_the_best_quick_test() {
    let s = Scratch::new("ttpi-best");
    let j = s.json(&format!(
        "{TRAIN} --test-starts 4 --iterations 3 -o {{dir}}/p.ttm --keep-best --json"
    ));
    let history = j["history"].as_array().unwrap();
    let rates: Vec<f64> = history
        .iter()
        .map(|h| h["test_success"].as_f64().unwrap())
        .collect();
    let top = rates.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    // The latest of the iterations with the best quick test.
    let it = 1 + rates.iter().rposition(|&r| r == top).unwrap();
    assert_eq!(j["best"]["iteration"].as_u64(), Some(it as u64), "{j}");
    assert_eq!(j["best"]["test_success"].as_f64(), Some(top));
    assert!(s.path("p.best.ttm").exists() && s.path("p.best.value.ttm").exists());
    if it == 3 {
        assert_eq!(
            std::fs::read(s.path("p.ttm")).unwrap(),
            std::fs::read(s.path("p.best.ttm")).unwrap()
        );
    }
    // The kept policy is a policy file like the checkpoint.
    let e = s.json("ttpi eval --policy {dir}/p.best.ttm --starts 2 --steps 10 --json");
    assert!(e["success_rate"].as_f64().is_some(), "{e}");
    // Without the quick test there is nothing to rank by.
    s.usage(
        &format!("{TRAIN} --test-starts 0 --iterations 1 -o {{dir}}/q.ttm --keep-best"),
        &["--keep-best", "--test-starts"],
    );
}

#[test]
fn step_writes_the_simulators_next_states_and_rewards() {
    let s = Scratch::new("ttpi-step");
    write_npy(&s.path("s.npy"), 2, 2, &[0.5, -1.0, 0.0, 0.0]);
    write_npy(&s.path("a.npy"), 2, 1, &[2.0, 0.0]);
    s.ok("ttpi step --system pendulum --states {dir}/s.npy --actions {dir}/a.npy -o {dir}/n.npy --rewards {dir}/r.csv");
    let (shape, n) = read_npy(&s.path("n.npy"));
    assert_eq!(shape, vec![2, 2]);
    let thdd = 2.0 - 9.81 * 0.5f64.sin() + 0.01;
    assert!((n[0] - 0.49).abs() < 1e-15 && (n[1] - (-1.0 + 0.01 * thdd)).abs() < 1e-15);
    assert_eq!(&n[2..], &[0.0, 0.0]);
    let r = std::fs::read_to_string(s.path("r.csv")).unwrap();
    assert_eq!(r.lines().count(), 2);
    // Hard-Move with 3 actuators: 4 states, 6 action columns.
    write_npy(&s.path("hs.npy"), 1, 4, &[0.1, 0.2, 0.0, 0.0]);
    write_npy(&s.path("ha.npy"), 1, 6, &[0.25, 1.0, 0.0, 0.0, 0.0, 0.0]);
    s.ok("ttpi step --system hard-move --actuators 3 --states {dir}/hs.npy --actions {dir}/ha.npy -o {dir}/hn.npy");
    let (_, hn) = read_npy(&s.path("hn.npy"));
    assert!((hn[2] - 0.25 * 0.01).abs() < 1e-15, "{hn:?}");
    // Pivoting: a lying box held down by gravity stays put (the ground stop); lifted by the
    // largest forces it starts to turn, the finger offset and the target unchanged.
    write_npy(
        &s.path("ps.npy"),
        2,
        4,
        &[0.0, 0.0, 0.01, 1.0, 0.0, 0.0, 0.01, 1.0],
    );
    write_npy(
        &s.path("pa.npy"),
        2,
        3,
        &[0.0, 0.0, 0.0, 6.2784, 1.88352, 0.05],
    );
    s.ok(
        "ttpi step --system pivoting --states {dir}/ps.npy --actions {dir}/pa.npy -o {dir}/pn.npy",
    );
    let (shape, pn) = read_npy(&s.path("pn.npy"));
    assert_eq!(shape, vec![2, 4]);
    assert_eq!(&pn[..4], &[0.0, 0.0, 0.01, 1.0]);
    assert!(
        pn[4] == 0.0 && pn[5] > 0.0 && pn[6] == 0.01 && pn[7] == 1.0,
        "{pn:?}"
    );
}

#[test]
fn bad_input_is_a_clear_error_never_a_panic() {
    let s = Scratch::with_model("ttpi-bad");
    s.ok(&format!(
        "{TRAIN} --iterations 1 --test-starts 0 -o {{dir}}/p.ttm"
    ));
    write_npy(&s.path("s2.npy"), 1, 2, &[0.0, 0.0]);
    write_npy(&s.path("s3.npy"), 1, 3, &[0.0, 0.0, 0.0]);
    write_npy(&s.path("far.npy"), 2, 2, &[0.0, 0.0, 0.0, 20.0]);
    write_npy(&s.path("a1.npy"), 1, 1, &[0.0]);
    write_npy(&s.path("a9.npy"), 1, 1, &[9.0]);
    write_npy(&s.path("two.npy"), 2, 1, &[0.0, 0.0]);
    s.usage(
        "ttpi train --system box-pivoting -o {dir}/x.ttm",
        &[
            "--system",
            "unknown system 'box-pivoting'",
            "pendulum, cartpole, pushing, hard-move",
        ],
    );
    s.usage(
        "ttpi step --system nope --states {dir}/s2.npy --actions {dir}/a1.npy -o {dir}/n.npy",
        &["unknown system 'nope'"],
    );
    s.usage(
        "ttpi train --system pendulum --actuators 3 -o {dir}/x.ttm",
        &["--actuators", "only hard-move"],
    );
    s.usage(
        "ttpi train --system hard-move --actuators 0 -o {dir}/x.ttm",
        &["--actuators", "1..=32"],
    );
    s.usage(
        "ttpi train --system pendulum --max-rank 0 -o {dir}/x.ttm",
        &["--max-rank", ">= 1"],
    );
    s.usage(
        "ttpi train --system pendulum --round=-1 -o {dir}/x.ttm",
        &["--round", ">= 0"],
    );
    s.usage(
        "ttpi train --system pendulum --value-max-rank 0 -o {dir}/x.ttm",
        &["--value-max-rank", ">= 1"],
    );
    s.usage(
        "ttpi train --system pendulum --value-oversample 0 -o {dir}/x.ttm",
        &["--value-oversample", ">= 1"],
    );
    s.usage(
        "ttpi train --system pendulum --value-round=-1 -o {dir}/x.ttm",
        &["--value-round", ">= 0"],
    );
    s.usage(
        "ttpi train --system pendulum --gamma 1.5 -o {dir}/x.ttm",
        &["--gamma", "(0, 1)"],
    );
    s.usage(
        "ttpi train --system pendulum --grid 3,9 -o {dir}/x.ttm",
        &["--grid", "at least 4"],
    );
    s.usage(
        "ttpi train --system pendulum -o {dir}/x.npz",
        &["--output", ".ttm"],
    );
    // A policy for another system; a model that is not a policy.
    s.usage(
        "ttpi eval --policy {dir}/p.ttm --system pushing",
        &["trained for system 'pendulum', not 'pushing'"],
    );
    s.usage("ttpi eval --policy {m}", &["not a TTPI model"]);
    // States of the wrong width or outside the domain.
    s.usage(
        "ttpi act --policy {dir}/p.ttm --states {dir}/s3.npy -o {dir}/a.npy",
        &["--states", "rows of 3 numbers", "have 2"],
    );
    s.usage(
        "ttpi act --policy {dir}/p.ttm --states {dir}/far.npy -o {dir}/a.npy",
        &["--states", "row 1", "theta_dot", "20"],
    );
    s.usage(
        "ttpi rollout --policy {dir}/p.ttm --state 0 -o {dir}/r",
        &["--state", "has 1 coordinates"],
    );
    s.usage(
        "ttpi rollout --policy {dir}/p.ttm --state 0,99 -o {dir}/r",
        &["--state", "99"],
    );
    s.usage(
        "ttpi step --system pendulum --states {dir}/s2.npy --actions {dir}/a9.npy -o {dir}/n.npy",
        &["--actions", "u [rad/s^2] = 9"],
    );
    s.usage(
        "ttpi step --system pendulum --states {dir}/s2.npy --actions {dir}/two.npy -o {dir}/n.npy",
        &["1 rows but --actions has 2"],
    );
    s.usage("ttpi eval --policy {dir}/p.ttm --starts 0", &["--starts"]);
    // Sizes beyond the memory limit are refused before anything is allocated.
    s.usage(
        &format!("--max-memory 1M {TRAIN} --beam 1000000 -o {{dir}}/b.ttm"),
        &["`--beam` needs about"],
    );
    s.usage(
        "--max-memory 1M ttpi eval --policy {dir}/p.ttm --starts 1000000",
        &["`--starts` needs about", "--max-memory"],
    );
    s.usage(
        "--max-memory 1M ttpi eval --policy {dir}/p.ttm --steps 100000000",
        &["`--steps` needs about"],
    );
    s.usage("--max-memory 1M ttpi rollout --policy {dir}/p.ttm --state 0,0 --steps 100000000 -o {dir}/r", &["`--steps` needs about"]);
    s.usage(
        "ttpi eval --policy {dir}/p.ttm --action-noise -1",
        &["--action-noise", ">= 0"],
    );
    s.usage(
        "ttpi eval --policy {dir}/p.ttm --kick nan",
        &["--kick", ">= 0"],
    );
    // Added mass: pushing only, on the slider.
    s.usage(
        "ttpi eval --policy {dir}/p.ttm --added-mass 0.5",
        &["--added-mass is for pushing", "pendulum"],
    );
    s.ok("ttpi train --system pushing --iterations 1 --test-starts 0 -o {dir}/push.ttm");
    let j = s.json(
        "ttpi eval --policy {dir}/push.ttm --starts 2 --steps 20 --added-mass 1 --mass-offset 0.05,0 --json",
    );
    assert_eq!(j["added_mass"], 1.0);
    assert_eq!(j["mass_offset"], serde_json::json!([0.05, 0.0]));
    s.usage(
        "ttpi eval --policy {dir}/push.ttm --added-mass 1 --mass-offset 0.1,0",
        &["--mass-offset", "on the slider"],
    );
    s.usage(
        "ttpi eval --policy {dir}/push.ttm --added-mass 1 --mass-offset 0.01",
        &["--mass-offset", "X,Y"],
    );
    s.usage(
        "ttpi eval --policy {dir}/push.ttm --added-mass=-1",
        &["--added-mass", ">= 0"],
    );
    // Unreadable and corrupt files are failures (exit 1), and nothing is overwritten.
    s.fails(
        "ttpi eval --policy {dir}/missing.ttm",
        &["cannot use", "missing.ttm"],
    );
    let good = std::fs::read(s.path("p.ttm")).unwrap();
    std::fs::write(s.path("p.ttm"), &good[..good.len() - 7]).unwrap();
    let corrupt = std::fs::read(s.path("p.ttm")).unwrap();
    s.fails(
        &format!("{TRAIN} --iterations 3 -o {{dir}}/p.ttm --resume"),
        &["cannot resume", "p.ttm"],
    );
    assert_eq!(
        std::fs::read(s.path("p.ttm")).unwrap(),
        corrupt,
        "the checkpoint was touched"
    );
    // A checkpoint of another system on --resume.
    std::fs::write(s.path("p.ttm"), &good).unwrap();
    s.usage(
        "ttpi train --system hard-move --actuators 2 --iterations 3 -o {dir}/p.ttm --resume",
        &["--resume", "checkpoint of 'pendulum'"],
    );
    // A missing value file beside a checkpoint past iteration 0.
    std::fs::remove_file(s.path("p.value.ttm")).unwrap();
    s.usage(
        &format!("{TRAIN} --iterations 3 -o {{dir}}/p.ttm --resume"),
        &["--resume", "value file"],
    );
}

#[test]
fn a_cartpole_rollout_draws_the_cart_and_the_pole() {
    let s = Scratch::new("ttpi-cartpole-plot");
    // The reward model's greedy policy (iteration 0) is enough for the drawing.
    s.ok("ttpi train --system cartpole --iterations 0 -o {dir}/c.ttm");
    s.ok("ttpi rollout --policy {dir}/c.ttm --state 0.1,0,0.3,0 --steps 40 -o {dir}/roll");
    let svg = std::fs::read_to_string(s.path("roll/rollout.svg")).unwrap();
    for text in [
        "cartpole rollout: states",
        "cartpole rollout: phase portrait",
        "cart and pole over time",
    ] {
        assert!(svg.contains(text), "{text}");
    }
    // The portrait is over the pole's axes (`System::phase_axes`), not the cart's: their
    // names label its axes besides the states' legend.
    assert_eq!(svg.matches("theta_dot [rad/s]").count(), 2);
    assert_eq!(svg.matches("x_dot [m/s]").count(), 1);
    assert!(s.path("roll/rollout.png").exists());
}
