//! Thesis figure 4.6: the UR10 with a fixed orientation has up to 8 IK solutions per
//! position. For random positions of the model's task box, the distinct solutions found by
//! numerical IK from many random starts (the independent reference) against those of one
//! default TTGO query.
//! `cargo run --release -p tt-robotics --example ur10_solutions -- UR10_MODEL.ttm [TARGETS] [STARTS] [KEEP]`
//! (KEEP: how many candidates the query refines, default 16 as `tt ik query --keep`).
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robotics::robot::pipeline::{multistart, IkModel};
use tensortrain::ttgo::pipeline::QueryParams;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let m = IkModel::load(&a[1]).expect("an IK model");
    let targets: usize = a.get(2).map_or(10, |s| s.parse().unwrap());
    let starts: usize = a.get(3).map_or(2000, |s| s.parse().unwrap());
    let mut params = QueryParams::default().local(robotics::robot::pipeline::ik_local_params());
    if let Some(k) = a.get(4) {
        params.keep = k.parse().unwrap();
    }
    let tol = 1e-4;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut sum_ref, mut sum_found, mut done) = (0, 0, 0);
    println!("| target | reference solutions | found by TTGO | query ms | refine ms |");
    println!("| --- | --- | --- | --- | --- |");
    while done < targets {
        let t: Vec<f64> = m
            .spec
            .task_box
            .iter()
            .map(|&(lo, hi)| rng.random_range(lo..hi))
            .collect();
        let reference = multistart(&m.problem, &t, starts, 1, tol, 0.05).unwrap();
        if reference.is_empty() {
            continue; // not reachable with this orientation
        }
        done += 1;
        let q = m.query(&t, &params, false).unwrap();
        let good: Vec<&Vec<f64>> = q
            .solutions
            .iter()
            .filter(|s| s.parts.cost <= tol)
            .map(|s| &s.q)
            .collect();
        let found = reference
            .iter()
            .filter(|(r, _)| {
                good.iter()
                    .any(|g| g.iter().zip(r).all(|(a, b)| (a - b).abs() <= 0.05))
            })
            .count();
        sum_ref += reference.len();
        sum_found += found;
        let rep = &q.report;
        println!(
            "| ({:.3}, {:.3}, {:.3}) | {} | {} | {:.1} | {:.1} |",
            t[0],
            t[1],
            t[2],
            reference.len(),
            found,
            1e3 * (rep.condition_seconds + rep.search_seconds + rep.rescore_seconds),
            1e3 * rep.refine_seconds
        );
    }
    println!("\ntotal: TTGO found {sum_found} of the {sum_ref} reference solutions ({:.0}%) over {targets} targets ({starts} starts per target for the reference)", 100.0 * sum_found as f64 / sum_ref as f64);
}
