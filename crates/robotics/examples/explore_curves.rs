//! Figure 3.6 of the thesis: the cumulative average time to the target over repeated
//! attempts, the system put back at the start after each hit.
//!
//! `cargo run --release -p tt-robotics --example explore_curves -- [dim] [gmms] [trials]
//! [attempts] [target fraction] [strategies]` (defaults: the thesis's figure, 3-D with a
//! target of 1% of the box, on a small 2 x 2 set of runs so that it finishes in seconds;
//! strategies comma-separated, default `ergodic,sampling,spiral` as in the figure).

use robotics::explore::{cumulative_curves, CompareParams, CurveParams, StrategyKind};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let num = |i: usize, default: f64| -> Result<f64, Box<dyn std::error::Error>> {
        Ok(args
            .get(i)
            .map(|a| a.parse())
            .transpose()?
            .unwrap_or(default))
    };
    let dim = num(0, 3.0)? as usize;
    let strategies = match args.get(5) {
        Some(list) => list
            .split(',')
            .map(|n| {
                StrategyKind::ALL
                    .into_iter()
                    .find(|k| k.name() == n)
                    .ok_or_else(|| format!("unknown strategy {n}"))
            })
            .collect::<Result<_, _>>()?,
        None => vec![
            StrategyKind::Ergodic,
            StrategyKind::Sampling,
            StrategyKind::Spiral,
        ],
    };
    let p = CurveParams {
        base: CompareParams {
            gmms: num(1, 2.0)? as usize,
            trials: num(2, 2.0)? as usize,
            target_fraction: num(4, 0.01)?,
            strategies,
            ..CompareParams::thesis(dim)
        },
        attempts: num(3, 10.0)? as usize,
        resample_target: false,
    };
    let t = std::time::Instant::now();
    let r = cumulative_curves(&p)?;
    println!(
        "{}-D, target {} of the box, {} runs: cumulative average time (s) after c hits",
        r.dim, p.base.target_fraction, r.total_runs
    );
    for c in &r.curves {
        let v: Vec<String> = c.mean.iter().map(|v| format!("{v:.1}")).collect();
        println!("  {:<20} {}", c.strategy, v.join(" "));
        let n: Vec<String> = c.runs.iter().map(|v| v.to_string()).collect();
        println!("  {:<20} {}", "  runs", n.join(" "));
        let v: Vec<String> = c.mean_censored.iter().map(|v| format!("{v:.1}")).collect();
        println!("  {:<20} {}", "  all runs, censored", v.join(" "));
        // The mean time of attempt c alone (failures at the limit): the trend inside T_c / c.
        let each: Vec<String> = (0..p.attempts)
            .map(|a| {
                let s: f64 = c
                    .times
                    .iter()
                    .map(|r| r[a].unwrap_or(p.base.time_limit))
                    .sum();
                format!("{:.1}", s / c.times.len() as f64)
            })
            .collect();
        println!("  {:<20} {}", "  attempt c alone", each.join(" "));
    }
    println!(
        "straight line from the start to the target: {:.1} s",
        r.direct_time
    );
    println!("({:.1} s)", t.elapsed().as_secs_f64());
    Ok(())
}
