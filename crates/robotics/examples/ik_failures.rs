//! Where Table 4.1's TTGO failures come from: for each test target of `tt ik eval`, the best
//! of N alpha-prioritized samples refined (as the eval does), with the initial and refined
//! cost split into position, orientation and obstacle parts, and whether numerical IK from
//! many random starts solves the target.
//! `cargo run --release -p tt-robotics --example ik_failures -- MODEL.ttm CASES N ALPHA
//! [BETA_OBST MARGIN]`: with the last two, the candidates are re-scored, refined and judged
//! on the cost with that obstacle scale and margin instead of the model's own (for a model
//! built on a softened obstacle term).
use robotics::robot::pipeline::{multistart, test_targets, IkModel};
use tensortrain::ttgo::pipeline::{QueryParams, SearchMethod};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let mut m = IkModel::load(&a[1]).expect("an IK model");
    if let (Some(b), Some(g)) = (a.get(5), a.get(6)) {
        m.spec.beta[1] = b.parse().unwrap();
        m.spec.margin = g.parse().unwrap();
        m.problem = m.spec.problem().unwrap();
    }
    let cases: usize = a.get(2).map_or(100, |s| s.parse().unwrap());
    let n: usize = a.get(3).map_or(1, |s| s.parse().unwrap());
    let alpha: f64 = a.get(4).map_or(0.9, |s| s.parse().unwrap());
    let targets = test_targets(&m.problem, &m.spec.task_box, cases, 0, 1000 * cases).unwrap();
    let mut q = QueryParams::default().seed(0).search(SearchMethod::Sample {
        alpha,
        samples: n,
        seed: 0,
    });
    q.keep = 1;
    // The eval's protocol: the N samples only (no extra exact samples).
    q.explore_samples = 0;
    let mut fails = 0;
    for (i, t) in targets.iter().enumerate() {
        let r = m.query(t, &q, false).unwrap();
        let Some(s) = r.solutions.first() else {
            println!("{i}: no solution");
            continue;
        };
        let mut x = t.clone();
        x.extend_from_slice(&s.initial_q);
        let init = m
            .problem
            .report(&x, &mut robotics::robot::FkWorkspace::default());
        let ok = s.parts.cost <= 0.25;
        if !ok {
            fails += 1;
            let ms = multistart(&m.problem, t, 200, 1, 0.25, 0.1).unwrap();
            if let Some((qs, _)) = ms.first() {
                grid_view(&m, t, qs, &s.initial_q);
            }
            println!(
                "{i} FAIL target {:?}: init cost {:.2} (pos {:.3} m, ori {:.3} rad, obst {:.4}, clear {:.3}) -> cost {:.3} (pos {:.4} m, ori {:.3} rad, obst {:.4}, clear {:.3}); multistart(200) {}",
                t.iter().map(|v| (v * 1000.0).round() / 1000.0).collect::<Vec<_>>(),
                init.cost,
                init.position_error,
                init.orientation_error,
                init.obstacle,
                init.clearance,
                s.parts.cost,
                s.parts.position_error,
                s.parts.orientation_error,
                s.parts.obstacle,
                s.parts.clearance,
                if ms.is_empty() { "fails" } else { "solves" }
            );
        }
    }
    println!(
        "{fails} of {} failed (N = {n}, alpha = {alpha})",
        targets.len()
    );
}

/// The model against the truth at a numerical-IK solution `qs` and at the candidate `qc`:
/// the model's density (interpolated) at both, and the best true cost over the corners of
/// the grid cell around `qs` (whether the grid has a good node near the solution at all).
fn grid_view(m: &IkModel, t: &[f64], qs: &[f64], qc: &[f64]) {
    let f = m.model.function();
    let dom = f.domain();
    let k = t.len();
    let mut ws = robotics::robot::FkWorkspace::default();
    let at = |q: &[f64]| -> Vec<f64> { t.iter().chain(q).copied().collect() };
    let ps = f.eval_points(&at(qs)).unwrap()[0];
    let pc = f.eval_points(&at(qc)).unwrap()[0];
    let d = qs.len();
    let (mut best, mut best_model) = (f64::INFINITY, 0.0);
    let mut q = vec![0.0; d];
    for mask in 0..(1usize << d) {
        for j in 0..d {
            let nodes = dom.nodes(k + j);
            let i = nodes
                .partition_point(|&v| v <= qs[j])
                .clamp(1, nodes.len() - 1);
            q[j] = nodes[i - 1 + ((mask >> j) & 1)];
        }
        let c = m.problem.eval(&at(&q), &mut ws, None).cost;
        if c < best {
            best = c;
            best_model = f.eval_points(&at(&q)).unwrap()[0];
        }
    }
    println!(
        "    model at the IK solution {ps:.3e} vs at the candidate {pc:.3e}; best cell corner: cost {best:.2} (exp(-C^2) {:.3e}), model {best_model:.3e}",
        (-best * best).exp()
    );
}
