//! How many of the evaluation's test targets have a solution at all: the multistart
//! numerical IK (no model) from many random starts on each target of `tt ik eval`.
//! `cargo run --release -p tt-robotics --example ik_oracle -- MODEL.ttm CASES STARTS [THRESHOLD
//! [SEED]]` (`SEED`: the targets of `tt ik eval --seed SEED`, default 0)
use robotics::robot::pipeline::{multistart, test_targets, IkModel};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let m = IkModel::load(&a[1]).expect("an IK model");
    let cases: usize = a.get(2).map_or(30, |s| s.parse().unwrap());
    let starts: usize = a.get(3).map_or(1000, |s| s.parse().unwrap());
    let thr: f64 = a.get(4).map_or(0.25, |s| s.parse().unwrap());
    let seed: u64 = a.get(5).map_or(0, |s| s.parse().unwrap());
    let targets = test_targets(&m.problem, &m.spec.task_box, cases, seed, 1000 * cases).unwrap();
    let mut ok = 0;
    for t in &targets {
        let sols = multistart(&m.problem, t, starts, 1, thr, 0.1).unwrap();
        if !sols.is_empty() {
            ok += 1;
        }
    }
    println!(
        "{ok} of {} targets have a solution with cost <= {thr} from {starts} starts",
        targets.len()
    );
}
