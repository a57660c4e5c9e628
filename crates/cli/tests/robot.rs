//! `tt robot` and `tt ik` (issue 9): the JSON contract, a planar IK model trained, queried and
//! evaluated end to end, and bad input (each a usage error naming the problem, exit 2).

mod common;

use common::Scratch;

#[test]
fn robot_fk_json_contract_matches_the_kinematics() {
    let s = Scratch::new("robot-fk");
    // planar3 at q = 0: the tip at the reach 1.4 on the x axis, identity rotation.
    let j = s.json("robot fk --robot planar3 --q 0,0,0 --json");
    let p: Vec<f64> = serde_json::from_value(j["position"].clone()).unwrap();
    assert!(
        (p[0] - 1.4).abs() < 1e-12 && p[1].abs() < 1e-12 && p[2] == 0.0,
        "{p:?}"
    );
    let q: Vec<f64> = serde_json::from_value(j["quaternion"].clone()).unwrap();
    assert_eq!(q, vec![1.0, 0.0, 0.0, 0.0]);
    let r: Vec<Vec<f64>> = serde_json::from_value(j["rotation"].clone()).unwrap();
    assert_eq!(r.len(), 3);
    // A right angle at the first joint: the arm along y.
    let j = s.json("robot fk --robot planar3 --q 1.5707963267948966,0,0 --json");
    let p: Vec<f64> = serde_json::from_value(j["position"].clone()).unwrap();
    assert!(p[0].abs() < 1e-12 && (p[1] - 1.4).abs() < 1e-12, "{p:?}");
    // The Panda with the forearm horizontal (q4 = -pi/2) and the hand pointing down
    // (q6 = pi/2), a pose whose tip follows from the link offsets of the datasheet.
    let j = s.json("robot fk --robot panda --q 0,0,0,-1.5707963267948966,0,1.5707963267948966,0.7853981633974483 --json");
    let p: Vec<f64> = serde_json::from_value(j["position"].clone()).unwrap();
    // Base 0.333 and upper arm 0.316 up, the elbow offset 0.0825 forward and (turned by q4)
    // 0.0825 up, the forearm 0.384 and the wrist 0.088 forward, then flange 0.107 and TCP
    // 0.1034 down.
    assert!((p[0] - (0.0825 + 0.384 + 0.088)).abs() < 1e-9, "{p:?}");
    assert!(
        (p[2] - (0.333 + 0.316 + 0.0825 - 0.107 - 0.1034)).abs() < 1e-9,
        "{p:?}"
    );
}

#[test]
fn robot_info_and_scene_json_contract() {
    let s = Scratch::new("robot-info");
    let j = s.json("robot info --robot panda --json");
    let links = j["links"].as_array().unwrap();
    assert!(links.len() >= 10, "{j}");
    for l in links {
        assert!(l["name"].is_string());
        for sh in l["shapes"].as_array().unwrap() {
            let kind = sh["kind"].as_str().unwrap();
            assert!(["box", "sphere", "capsule"].contains(&kind), "{sh}");
        }
    }
    assert_eq!(j["dof"], 7);
    let j = s.json("robot scene --scene planar-obstacles --json");
    let shapes = j["shapes"].as_array().unwrap();
    assert_eq!(shapes.len(), 4);
    assert_eq!(shapes[0]["kind"], "sphere");
    assert_eq!(shapes[0]["radius"], 0.25);
    let j = s.json("robot scene --scene panda-shelf --json");
    for sh in j["shapes"].as_array().unwrap() {
        assert_eq!(sh["kind"], "box");
        assert_eq!(sh["quaternion"].as_array().unwrap().len(), 4);
        assert_eq!(sh["size"].as_array().unwrap().len(), 3);
    }
    // A scene file in the same schema is read back.
    std::fs::write(s.path("scene.json"), j.to_string()).unwrap();
    let back = s.json(&format!(
        "robot scene --scene {} --json",
        s.path("scene.json").display()
    ));
    assert_eq!(back, j);
}

#[test]
fn planar_ik_trains_queries_and_evaluates() {
    let s = Scratch::new("ik-planar");
    let j = s.json(
        "ik train --robot planar3 --scene planar-obstacles --task-box=-1.4:1.4,-1.4:1.4 \
         --grid 20,30 --output {dir}/p.ttm --json",
    );
    assert!(j["ranks"].as_array().unwrap().len() == 6, "{j}");
    let q = s.json("ik query --model {dir}/p.ttm --target 0.8,0.3 --alpha 0.9 --samples 50 --json");
    let sols = q["solutions"].as_array().unwrap();
    assert!(!sols.is_empty());
    let mut last = f64::NEG_INFINITY;
    for sol in sols {
        let c = sol["cost"].as_f64().unwrap();
        assert!(c >= last, "sorted by cost");
        last = c;
        assert_eq!(sol["q"].as_array().unwrap().len(), 3);
        for key in ["position_error", "orientation_error", "clearance"] {
            assert!(sol[key].is_number(), "{key}: {sol}");
        }
    }
    // The best solution reaches the target and clears the obstacles.
    assert!(
        sols[0]["position_error"].as_f64().unwrap() < 1e-3,
        "{}",
        sols[0]
    );
    assert!(sols[0]["clearance"].as_f64().unwrap() > 0.0, "{}", sols[0]);
    assert!(q["query_seconds"].is_number() && q["refine_seconds"].is_number());
    // Linear-density samples alone (no exact samples added): 20 candidates at most, and
    // the best still reaches the target.
    let l = s.json(
        "ik query --model {dir}/p.ttm --target 0.8,0.3 --alpha 0.9 --samples 20 \
         --density linear --explore-samples 0 --json",
    );
    let n = l["candidates"].as_u64().unwrap();
    assert!((1..=20).contains(&n), "{n} candidates");
    assert!(
        l["solutions"][0]["position_error"].as_f64().unwrap() < 1e-3,
        "{}",
        l["solutions"][0]
    );
    s.usage(
        "ik query --model {dir}/p.ttm --target 0.8,0.3 --samples 5 --density cubic",
        &["--density"],
    );
    // A target outside the box: an error, or with --extrapolate an answer marked so.
    s.usage(
        "ik query --model {dir}/p.ttm --target 2,0",
        &["outside the task box", "--extrapolate"],
    );
    let x = s.json("ik query --model {dir}/p.ttm --target 1.5,0 --extrapolate --json");
    assert_eq!(x["extrapolated"], true);
    // --keep caps the refined candidates, hence the solutions.
    let k = s.json("ik query --model {dir}/p.ttm --target 0.8,0.3 --keep 2 --json");
    let n = k["solutions"].as_array().unwrap().len();
    assert!((1..=2).contains(&n), "{n} solutions");
    s.usage(
        "ik query --model {dir}/p.ttm --target 0.8,0.3 --keep 0",
        &["--keep"],
    );
    // Table 4.1's rows.
    let e = s.json("ik eval --model {dir}/p.ttm --cases 5 --alphas 0.9 --samples 1,10 --json");
    let rows = e["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    assert_eq!(rows[0]["method"], "uniform");
    for r in rows {
        assert!((0.0..=1.0).contains(&r["success"].as_f64().unwrap()));
        // The authors' union scoring is that of their Panda tables, not of planar arms.
        assert!(r["authors_success"].is_null(), "{r}");
    }
    assert_eq!(e["density"], "squared");
    let el = s.json(
        "ik eval --model {dir}/p.ttm --cases 5 --alphas 0.9 --samples 10 --density linear --json",
    );
    assert_eq!(el["density"], "linear");
    assert_eq!(el["rows"].as_array().unwrap().len(), 2);
    // A picture of the solutions.
    s.ok("ik query --model {dir}/p.ttm --target 0.8,0.3 --plot {dir}/sol");
    // The interactive viewer: one self-contained page with the solutions embedded.
    s.ok("ik query --model {dir}/p.ttm --target 0.8,0.3 --html {dir}/sol");
    let html = std::fs::read_to_string(s.path("sol.html")).unwrap();
    assert!(html.contains(r#"id="tt-data""#) && html.contains("ttViewer"));
    assert!(html.contains(r#""planar":true"#) && !html.contains("http"));
    assert!(s.path("sol.png").exists() && s.path("sol.svg").exists());
}

#[test]
fn bad_robot_input_is_a_named_usage_error() {
    let s = Scratch::with_model("robot-bad");
    std::fs::write(
        s.path("nolimit.urdf"),
        "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/><joint name=\"elbow\" \
         type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/></joint></robot>",
    )
    .unwrap();
    std::fs::write(
        s.path("orphan.urdf"),
        "<robot name=\"r\"><link name=\"b\"/><joint name=\"j\" type=\"revolute\"><parent \
         link=\"a\"/><child link=\"b\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint></robot>",
    )
    .unwrap();
    std::fs::write(s.path("broken.urdf"), "<robot name=\"r\"><link name=").unwrap();
    std::fs::write(
        s.path("neg.json"),
        r#"{"shapes": [{"kind": "box", "center": [0,0,0], "size": [1,-1,1]}]}"#,
    )
    .unwrap();
    std::fs::write(
        s.path("cone.json"),
        r#"{"shapes": [{"kind": "cone", "center": [0,0,0]}]}"#,
    )
    .unwrap();
    s.usage(
        "robot info --robot {dir}/nolimit.urdf",
        &["joint `elbow` has no usable limits", "--joint-limits"],
    );
    s.ok("robot info --robot {dir}/nolimit.urdf --joint-limits elbow=-1:1");
    s.usage("robot info --robot {dir}/orphan.urdf", &["parent link `a`"]);
    s.usage("robot info --robot {dir}/broken.urdf", &["malformed URDF"]);
    s.usage("robot info --robot panda --tip hand", &["tip link `hand`"]);
    s.usage(
        "robot info --robot kuka",
        &["unknown robot `kuka`", "panda"],
    );
    s.usage(
        "robot fk --robot panda --q 1,2",
        &["--q has 2 values", "7 joints"],
    );
    s.usage(
        "robot scene --scene {dir}/neg.json",
        &["`size` must be positive"],
    );
    s.usage(
        "robot scene --scene {dir}/cone.json",
        &["unknown variant `cone`"],
    );
    s.usage("robot scene --scene attic", &["unknown scene `attic`"]);
    // An unreachable task box, an inverted one, targets of the wrong dimension.
    s.usage(
        "ik train --robot planar3 --task-box 5:6,5:6 --output {dir}/x.ttm",
        &["out of reach"],
    );
    s.usage(
        "ik train --robot planar3 --task-box 1:0,0:1 --output {dir}/x.ttm",
        &["--task-box", "inverted"],
    );
    s.usage(
        "ik train --robot panda --task-box 0:1,0:1 --output {dir}/x.ttm",
        &["--task-box has 2 ranges", "3-D targets"],
    );
    s.usage(
        "ik train --robot planar3 --task-box=-1:1,-1:1 --seeds 1000000000 --output {dir}/x.ttm",
        &["--seeds 1000000000 is more than 100000"],
    );
    s.usage(
        "plan train --robot planar3 --task reach --start 0,0,0 --task-box=-1:1,-1:1 --beta 0 --output {dir}/x.ttm",
        &["--beta must be a positive number, got 0"],
    );
    // A model of another kind.
    s.usage(
        "ik query --model {m} --target 0,0",
        &["not a model of `tt ik train`"],
    );
}

#[test]
fn planning_between_fixed_ends_and_to_targets() {
    let s = Scratch::new("plan");
    // Fixed ends on the planar arm: the plan's trajectory starts and ends at the given
    // configurations and clears the obstacles the straight motion cuts into.
    let j = s.json(
        "plan train --robot planar2 --task fixed --scene planar-obstacles --start 1.5,0 \
         --goal 2.5,-2 --output {dir}/f.ttm --json",
    );
    assert_eq!(j["dims"], 4);
    let q = s.json("plan query --model {dir}/f.ttm --output {dir}/traj.csv --json");
    let best = &q["plans"][0];
    assert!(best["clearance"].as_f64().unwrap() > 0.0, "{best}");
    let csv = std::fs::read_to_string(s.path("traj.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len() as u64, best["points"].as_u64().unwrap());
    let (first, last) = (&rows[0], rows.last().unwrap());
    assert!(
        (first[0] - 1.5).abs() < 1e-3 && first[1].abs() < 1e-3,
        "{first:?}"
    );
    assert!(
        (last[0] - 2.5).abs() < 1e-3 && (last[1] + 2.0).abs() < 1e-3,
        "{last:?}"
    );
    // Reaching: a target outside the box is an error.
    s.ok("plan train --robot planar2 --task reach --start 1.65,-1.18 --task-box 0.4:0.8,-0.4:0.4 --grid 10,15 --max-rank 10 --output {dir}/r.ttm");
    let r = s.json("plan query --model {dir}/r.ttm --target 0.6,-0.2 --json");
    assert!(r["plans"][0]["position_error"].as_f64().unwrap() < 1e-3);
    s.usage(
        "plan query --model {dir}/r.ttm --target 2,2",
        &["outside the task box"],
    );
    let lin = s.json(
        "plan query --model {dir}/r.ttm --target 0.6,-0.2 --samples 10 --density linear \
         --explore-samples 0 --json",
    );
    assert!(lin["plans"][0]["position_error"].as_f64().unwrap() < 1e-3);
    let one = s
        .json("plan query --model {dir}/r.ttm --target 0.6,-0.2 --keep 1 --refine-iters 50 --json");
    assert_eq!(one["plans"].as_array().unwrap().len(), 1);
    for bad in ["--keep 0", "--refine-iters 0"] {
        let flag = bad.split(' ').next().unwrap();
        s.usage(
            &format!("plan query --model {{dir}}/r.ttm --target 0.6,-0.2 {bad}"),
            &[flag],
        );
    }
    s.usage(
        "plan eval --model {dir}/r.ttm --cases 2 --refine-iters 0",
        &["--refine-iters"],
    );
    // Pick-and-place: both targets reached, the motion returns to the start.
    let j = s.json(
        "plan train --robot planar2 --task pick-place --start 0,0 --task-box 0.5:0.8,-0.3:0.1 \
         --place-box=-0.8:-0.5,0.1:0.4 --grid 8,12 --max-rank 8 --output {dir}/pp.ttm --json",
    );
    assert_eq!(j["dims"], 4 + 4 + 12, "{j}");
    assert_eq!(j["task"], "pick-place");
    let q = s.json(
        "plan query --model {dir}/pp.ttm --target 0.7,-0.1,-0.7,0.3 --output {dir}/pp.csv \
         --plot {dir}/pp --html {dir}/pp --json",
    );
    let best = &q["plans"][0];
    // The viewer holds the motion, one pose per trajectory point, and the two targets.
    let html = std::fs::read_to_string(s.path("pp.html")).unwrap();
    let start = html.find(r#"id="tt-data">"#).unwrap() + r#"id="tt-data">"#.len();
    let end = start + html[start..].find("</script>").unwrap();
    let data: serde_json::Value = serde_json::from_str(&html[start..end]).unwrap();
    assert_eq!(
        data["motion"].as_array().unwrap().len() as u64,
        best["points"].as_u64().unwrap()
    );
    assert_eq!(data["targets"].as_array().unwrap().len(), 2);
    let labels: Vec<&str> = data["poses"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["label"].as_str().unwrap())
        .collect();
    assert_eq!(labels, ["pick", "place", "start"]);
    assert!(best["position_error"].as_f64().unwrap() < 1e-3, "{best}");
    let configs = best["configurations"].as_array().unwrap();
    assert_eq!(configs.len(), 2, "{best}");
    let csv = std::fs::read_to_string(s.path("pp.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len() as u64, best["points"].as_u64().unwrap());
    assert_eq!(rows.len() % 3, 0, "three motions of equal length");
    let third = rows.len() / 3;
    let cfg = |i: usize| -> Vec<f64> {
        configs[i]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    // The CSV holds every digit.
    let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
    assert!(close(&rows[0], &[0.0, 0.0]), "{:?}", rows[0]);
    assert!(
        close(&rows[third - 1], &cfg(0)),
        "pick {:?}",
        rows[third - 1]
    );
    assert!(close(&rows[2 * third - 1], &cfg(1)), "place");
    assert!(
        close(rows.last().unwrap(), &[0.0, 0.0]),
        "back at the start"
    );
    assert!(s.path("pp.png").exists() && s.path("pp.svg").exists());
    s.usage(
        "plan query --model {dir}/pp.ttm --target 0.7,-0.1",
        &["needs 4 coordinates"],
    );
    s.usage(
        "plan query --model {dir}/pp.ttm --target 0.7,-0.1,0.7,0.3",
        &["coordinate 2", "outside the task box"],
    );
    s.usage(
        "plan train --robot planar2 --task pick-place --start 0,0 --task-box 0.5:0.8,-0.3:0.1 \
         --output {dir}/x.ttm",
        &["--place-box"],
    );
    s.usage(
        "plan train --robot planar2 --task reach --start 0,0 --task-box 0.5:0.8,-0.3:0.1 \
         --place-box 0:1,0:1 --output {dir}/x.ttm",
        &["--place-box is for --task pick-place"],
    );
    s.ok("plan eval --model {dir}/pp.ttm --cases 3 --alphas 0.9 --samples 1,10 --refine-best 2");
    s.usage(
        "plan train --robot planar2 --task fixed --start 0,0 --output {dir}/x.ttm",
        &["--goal"],
    );
}

/// `--seed` fixes the build: the same seed writes the same model file, another seed
/// another model; `--seeds 0` turns the solution seeds off (another model again).
#[test]
fn ik_build_is_reproducible_for_its_seed() {
    let s = Scratch::new("ik-seed");
    let train = "ik train --robot planar3 --scene planar-obstacles --task-box=-1.4:1.4,-1.4:1.4 \
                 --grid 12,20";
    s.ok(&format!("{train} --seed 5 --output {{dir}}/a.ttm"));
    s.ok(&format!("{train} --seed 5 --output {{dir}}/b.ttm"));
    s.ok(&format!("{train} --seed 6 --output {{dir}}/c.ttm"));
    s.ok(&format!(
        "{train} --seed 5 --seeds 0 --output {{dir}}/d.ttm"
    ));
    let read = |f: &str| std::fs::read(s.path(f)).unwrap();
    assert_eq!(read("a.ttm"), read("b.ttm"));
    assert_ne!(read("a.ttm"), read("c.ttm"));
    assert_ne!(read("a.ttm"), read("d.ttm"));
}

/// The density's default sharpness (docs/ROBOTICS.md, first lines): `exp(-4 C^2)` for 3-D
/// robots, the notebook's `exp(-C^2)` for planar arms; `--beta` overrides either (`tt plan
/// train` takes the same default from `default_density_beta`). Tiny grids: this checks the
/// transform, not the model.
#[test]
fn ik_train_defaults_to_the_sharper_density_on_3d_robots() {
    let s = Scratch::new("ik-default-beta");
    let tiny = "--grid 4,6 --max-rank 4 --seeds 0 --fine-grid 0";
    let ur10 = format!(
        "ik train --robot ur10 --task-box 0.2:0.8,-0.6:0.6,0.1:0.8 --orientation 1,0,0,0 {tiny}"
    );
    let out = s.ok(&format!("{ur10} --output {{dir}}/u.ttm"));
    assert!(out.contains("P = exp(-4*C^2)"), "{out}");
    let out = s.ok(&format!("{ur10} --beta 1 --output {{dir}}/u1.ttm"));
    assert!(out.contains("P = exp(-1*C^2)"), "{out}");
    let out = s.ok(&format!(
        "ik train --robot planar3 --task-box=-1:1,-1:1 {tiny} --output {{dir}}/p.ttm"
    ));
    assert!(out.contains("P = exp(-1*C^2)"), "{out}");
}
