//! `tt benchmark`: the comparison of appendix B.1 — TTGO candidates against uniform random
//! initialization with the same local solver and the same number of samples.

use crate::commands::{parse_list, usage};
use crate::ttgo_cmd::{setup, ProblemArgs};
use anyhow::Result;
use clap::Args;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::json;
use tensortrain::ttgo::pipeline::{QueryParams, SearchMethod, Solution};

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct BenchmarkArgs {
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Number of test cases (random task values, or repeated seeds without task axes).
    #[arg(long, default_value_t = 20)]
    pub cases: usize,
    /// Sample priorities to compare.
    #[arg(long, default_value = "0,0.5,0.75,0.9")]
    pub alphas: String,
    /// Numbers of samples N to compare.
    #[arg(long, default_value = "1,10,100,1000")]
    pub samples: String,
    /// Refine the best this many candidates of each run (min(N, this)).
    #[arg(long, default_value_t = 10)]
    pub refine_best: usize,
    /// A refined solution is a success when its cost is below this (default: 1e-3 above the
    /// known optimum for the B.1 costs; for densities, 99% of the global maximum).
    #[arg(long)]
    pub threshold: Option<f64>,
    /// Seed of the task values and the samples.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

#[derive(Default, Clone)]
struct Tally {
    runs: usize,
    refined: usize,
    refined_success: usize,
    best_success: usize,
    ci_sum: f64,
    cf_sum: f64,
    seconds: f64,
}

impl Tally {
    fn add(&mut self, sols: &[Solution], threshold: f64, seconds: f64) {
        self.runs += 1;
        self.seconds += seconds;
        if let Some(best) = sols.first() {
            self.ci_sum += sols
                .iter()
                .map(|s| s.initial_cost)
                .fold(f64::INFINITY, f64::min);
            self.cf_sum += best.cost;
            if best.cost <= threshold {
                self.best_success += 1;
            }
        }
        self.refined += sols.len();
        self.refined_success += sols.iter().filter(|s| s.cost <= threshold).count();
    }
    fn json(&self) -> serde_json::Value {
        let r = self.runs.max(1) as f64;
        json!({
            "success_rate": self.refined_success as f64 / self.refined.max(1) as f64,
            "best_success_rate": self.best_success as f64 / r,
            "mean_initial_cost": self.ci_sum / r,
            "mean_final_cost": self.cf_sum / r,
            "mean_query_seconds": self.seconds / r,
        })
    }
}

pub fn cmd_benchmark(a: BenchmarkArgs) -> Result<()> {
    let alphas: Vec<f64> = parse_list(&a.alphas, "--alphas")?;
    let ns: Vec<f64> = parse_list(&a.samples, "--samples")?;
    if ns.iter().any(|&n| n < 1.0 || n.fract() != 0.0) {
        return Err(usage(
            "--samples: give positive integers, e.g. 1,10,100,1000",
        ));
    }
    if a.cases == 0 || a.refine_best == 0 {
        return Err(usage("--cases and --refine-best must be at least 1"));
    }
    let prob = setup(&a.problem, a.json)?;
    let model = &prob.model;
    let k = model.task_dims();
    let m = model.decision_dims();
    let dom = model.domain().clone();
    let mut rng = ChaCha8Rng::seed_from_u64(a.seed);
    let tasks: Vec<Vec<f64>> = (0..a.cases)
        .map(|_| {
            (0..k)
                .map(|i| {
                    let (lo, hi) = dom.axis(i).bounds();
                    // Keep away from the task box's edges by 5%, where the grid ends.
                    let (lo, hi) = (lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo));
                    rng.random_range(lo..=hi)
                })
                .collect()
        })
        .collect();
    let threshold = match a.threshold {
        Some(t) => t,
        None if prob.cost.is_density => {
            // The cost is -P: success within 1% of the largest density value that a wide
            // top-k search and refinement find for the first case.
            let best = model
                .query(
                    &tasks[0],
                    prob.cost.as_ref(),
                    &QueryParams::default().search(SearchMethod::TopK { k: 10, beam: 200 }),
                )
                .map_err(crate::commands::lib_err)?
                .solutions
                .first()
                .map_or(0.0, |s| s.cost);
            0.99 * best
        }
        None => 1e-3,
    };
    let mut rows = Vec::new();
    for &n in &ns {
        let n = n as usize;
        let keep = n.min(a.refine_best);
        // Uniform baseline: same N, same re-scoring and local solver.
        let mut uni = Tally::default();
        for (c, task) in tasks.iter().enumerate() {
            let mut r =
                ChaCha8Rng::seed_from_u64(a.seed ^ (0x9e37_79b9 + c as u64 * 7919 + n as u64));
            let mut pts = Vec::with_capacity(n * m);
            for _ in 0..n {
                for j in 0..m {
                    let (lo, hi) = dom.axis(k + j).bounds();
                    pts.push(r.random_range(lo..=hi));
                }
            }
            let t = std::time::Instant::now();
            let qp = QueryParams::default().keep(keep);
            let p = model
                .polish(task, prob.cost.as_ref(), &pts, &qp)
                .map_err(crate::commands::lib_err)?;
            uni.add(&p.solutions, threshold, t.elapsed().as_secs_f64());
        }
        rows.push(("uniform".to_string(), n, None, uni));
        for &alpha in &alphas {
            let mut tt = Tally::default();
            for (c, task) in tasks.iter().enumerate() {
                let qp = QueryParams::default()
                    .search(SearchMethod::Sample {
                        alpha,
                        samples: n,
                        seed: a.seed.wrapping_add(c as u64),
                    })
                    .keep(keep);
                let t = std::time::Instant::now();
                let r = model
                    .query(task, prob.cost.as_ref(), &qp)
                    .map_err(crate::commands::lib_err)?;
                tt.add(&r.solutions, threshold, t.elapsed().as_secs_f64());
            }
            rows.push(("ttgo".to_string(), n, Some(alpha), tt));
        }
    }
    let sign = if prob.cost.is_density { -1.0 } else { 1.0 };
    outln!(
        "{} (d = {}, {} task axes), {} cases, success: cost <= {:.3e}; best {} of N refined",
        prob.cost.label,
        k + m,
        k,
        a.cases,
        sign * threshold,
        a.refine_best
    );
    outln!("| method | alpha | N | success (refined) | success (best) | c_i | c_f | ms/query |");
    outln!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    for (method, n, alpha, t) in &rows {
        let j = t.json();
        outln!(
            "| {} | {} | {} | {:.2} | {:.2} | {:.3e} | {:.3e} | {:.2} |",
            method,
            alpha.map_or("-".to_string(), |a| format!("{a}")),
            n,
            j["success_rate"].as_f64().unwrap_or(0.0),
            j["best_success_rate"].as_f64().unwrap_or(0.0),
            sign * j["mean_initial_cost"].as_f64().unwrap_or(f64::NAN),
            sign * j["mean_final_cost"].as_f64().unwrap_or(f64::NAN),
            1e3 * j["mean_query_seconds"].as_f64().unwrap_or(0.0)
        );
    }
    if a.json {
        let recs: Vec<_> = rows
            .iter()
            .map(|(method, n, alpha, t)| {
                let mut j = t.json();
                j["method"] = json!(method);
                j["samples"] = json!(n);
                j["alpha"] = json!(alpha);
                j
            })
            .collect();
        outln!(
            "{}",
            json!({
                "function": prob.cost.label,
                "ndim": k + m,
                "task_dims": k,
                "cases": a.cases,
                "threshold": threshold,
                "build_seconds": prob.build_seconds,
                "ranks": model.tt().ranks(),
                "results": recs,
            })
        );
    }
    Ok(())
}
