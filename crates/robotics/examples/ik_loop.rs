//! A warm-start loop as a controller would run it: one IK query per cycle for a new target,
//! N prioritized samples (alpha 0.9, no extra exact samples), the best re-scored candidate
//! refined by the bounded solver, on one thread; the latency percentiles of the sampling
//! part (condition, draw, re-score) and of the refinement, and the success rate (refined
//! cost <= 0.25). The targets are Table 4.1's (`tt ik eval`'s test targets, seed 0).
//!
//! `cargo run --release -p tt-robotics --example ik_loop -- MODEL.ttm [QUERIES] [squared|linear]
//! [SAMPLES] [REFINE_ITERS]` (defaults: 1000 queries, linear, 1 sample, the IK default
//! iteration cap).
use robotics::robot::pipeline::{ik_local_params, test_targets, IkModel};
use tensortrain::sample::DensityKind;
use tensortrain::ttgo::pipeline::{QueryParams, SearchMethod};

fn percentiles(v: &mut [f64]) -> String {
    v.sort_by(f64::total_cmp);
    let at = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize] * 1e6;
    format!(
        "p50 {:.1} us, p90 {:.1} us, p99 {:.1} us, max {:.1} us",
        at(0.5),
        at(0.9),
        at(0.99),
        at(1.0)
    )
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let Some(path) = a.get(1) else {
        eprintln!("usage: ik_loop MODEL.ttm [QUERIES] [squared|linear] [SAMPLES] [REFINE_ITERS]");
        std::process::exit(2);
    };
    let m = IkModel::load(path).expect("an IK model from `tt ik train`");
    let queries: usize = a.get(2).map_or(1000, |s| s.parse().expect("QUERIES"));
    let density = match a.get(3).map_or("linear", String::as_str) {
        "squared" => DensityKind::Squared,
        "linear" => DensityKind::Linear,
        other => panic!("the density is squared or linear, not {other}"),
    };
    let samples: usize = a.get(4).map_or(1, |s| s.parse().expect("SAMPLES"));
    let mut local = ik_local_params();
    if let Some(it) = a.get(5) {
        local.max_iters = it.parse().expect("REFINE_ITERS");
    }
    let targets = test_targets(&m.problem, &m.spec.task_box, 100, 0, 100_000).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    // Make the sampling distribution before the loop (the first query would otherwise).
    let t0 = std::time::Instant::now();
    m.model.prepare(density).unwrap();
    println!(
        "prepared the {density:?} distribution in {:.1} ms",
        1e3 * t0.elapsed().as_secs_f64()
    );
    let (mut sample_s, mut refine_s) = (Vec::new(), Vec::new());
    let (mut ok, mut cost_sum) = (0usize, 0.0);
    pool.install(|| {
        for i in 0..queries {
            let t = &targets[i % targets.len()];
            let mut q = QueryParams::default()
                .seed(i as u64)
                .density(density)
                .explore_samples(0)
                .local(local.clone())
                .search(SearchMethod::Sample {
                    alpha: 0.9,
                    samples,
                    seed: i as u64,
                });
            q.keep = 1;
            let r = m.query(t, &q, false).unwrap();
            let rep = &r.report;
            sample_s.push(rep.condition_seconds + rep.search_seconds + rep.rescore_seconds);
            refine_s.push(rep.refine_seconds);
            if let Some(s) = r.solutions.first() {
                cost_sum += s.parts.cost;
                ok += usize::from(s.parts.cost <= 0.25);
            }
        }
    });
    let total: Vec<f64> = sample_s.iter().zip(&refine_s).map(|(a, b)| a + b).collect();
    println!(
        "{queries} queries, {density:?} density, {samples} sample(s), one thread: success {:.1}%, mean refined cost {:.3}",
        100.0 * ok as f64 / queries as f64,
        cost_sum / queries as f64
    );
    println!(
        "  condition + draw + re-score: {}",
        percentiles(&mut sample_s)
    );
    println!(
        "  refinement:                  {}",
        percentiles(&mut refine_s)
    );
    println!(
        "  whole query:                 {}",
        percentiles(&mut total.clone())
    );
}
