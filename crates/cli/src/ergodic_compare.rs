//! `tt ergodic compare`: the exploration comparison of thesis Table 3.2 and Figure 3.6.
//!
//! Prints a table with one row per strategy; with `--json`, one JSON object as the last line
//! of stdout: `{"dim", "gmms", "trials", "time_limit", "target_radius", "records": [{"strategy",
//! "success_rate", "mean_time", "successes", "trials", "mean_time_censored"}]}` (`mean_time`
//! is seconds of simulated time over the successful trials, `null` if none succeeded). With
//! `--plot PATH`, also runs the repeated-reset experiment and writes the cumulative average
//! time curves (Figure 3.6).

use crate::commands::UsageError;
use anyhow::Context as _;
use robotics::explore::{
    compare, cumulative_curves, CompareParams, CompareReport, CurveParams, CurveReport,
    StrategyKind,
};

/// Arguments of `tt ergodic compare`.
#[derive(clap::Args, Debug, Clone)]
pub struct CompareArgs {
    /// Dimension of the unit box (2 and 3 as in the thesis; up to 15, spirals only in 2-D/3-D).
    #[arg(long, short = 'd', default_value_t = 2)]
    pub dim: usize,
    /// Number of random GMMs (6 components of variance 0.01 each).
    #[arg(long, default_value_t = 10)]
    pub gmms: usize,
    /// Targets per GMM.
    #[arg(long, default_value_t = 10)]
    pub trials: usize,
    /// Seed of everything random.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Time limit of one attempt, seconds of simulated time.
    #[arg(long, default_value_t = 1000.0)]
    pub time_limit: f64,
    /// Point-mass speed (box units per second).
    #[arg(long, default_value_t = 0.1)]
    pub speed: f64,
    /// Integration step, seconds.
    #[arg(long, default_value_t = 0.01)]
    pub dt: f64,
    /// Strategies to run (comma separated: ergodic, sampling, spiral, ellipsoidal-spirals);
    /// all that apply by default.
    #[arg(long, value_delimiter = ',')]
    pub strategies: Vec<String>,
    /// Successful attempts per run in the repeated-reset curves (with --plot).
    #[arg(long, default_value_t = 10)]
    pub attempts: usize,
    /// Redraw the target after each hit in the repeated-reset curves (default: the same
    /// target, as in the thesis).
    #[arg(long)]
    pub resample_target: bool,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
    /// Write the cumulative-average-time plot (Figure 3.6) to PATH.
    #[arg(long, value_name = "PATH")]
    pub plot: Option<std::path::PathBuf>,
}

fn usage_or(e: robotics::Error) -> anyhow::Error {
    match e {
        robotics::Error::InvalidParam { .. } => anyhow::Error::new(UsageError(e.to_string())),
        e => anyhow::Error::new(e),
    }
}

/// The parameters `args` describe.
///
/// # Errors
/// A [`UsageError`] for an unknown strategy name.
pub fn params_from(args: &CompareArgs) -> anyhow::Result<CompareParams> {
    let mut p = CompareParams {
        gmms: args.gmms,
        trials: args.trials,
        seed: args.seed,
        time_limit: args.time_limit,
        speed: args.speed,
        dt: args.dt,
        ..CompareParams::thesis(args.dim)
    };
    if !args.strategies.is_empty() {
        p.strategies = args
            .strategies
            .iter()
            .map(|s| {
                StrategyKind::ALL
                    .into_iter()
                    .find(|k| k.name() == s.trim())
                    .ok_or_else(|| {
                        anyhow::Error::new(UsageError(format!(
                            "unknown strategy `{s}` (known: ergodic, sampling, spiral, ellipsoidal-spirals)"
                        )))
                    })
            })
            .collect::<anyhow::Result<_>>()?;
    }
    Ok(p)
}

/// The JSON object printed with `--json`.
pub fn report_json(r: &CompareReport) -> serde_json::Value {
    let records: Vec<serde_json::Value> = r
        .records
        .iter()
        .map(|s| {
            serde_json::json!({
                "strategy": s.strategy,
                "success_rate": s.success_rate,
                "mean_time": s.mean_time,
                "successes": s.successes,
                "trials": s.trials,
                "mean_time_censored": s.mean_time_censored,
            })
        })
        .collect();
    serde_json::json!({
        "dim": r.dim,
        "gmms": r.gmms,
        "trials": r.trials,
        "time_limit": r.time_limit,
        "target_radius": r.target_radius,
        "records": records,
    })
}

/// Runs `tt ergodic compare`.
///
/// # Errors
/// A [`UsageError`] for invalid arguments; library and I/O errors otherwise.
pub fn run_compare(args: &CompareArgs) -> anyhow::Result<()> {
    let p = params_from(args)?;
    let report = compare(&p).map_err(usage_or)?;
    print!("{report}");
    if let Some(path) = &args.plot {
        let curves = cumulative_curves(&CurveParams {
            base: p.clone(),
            attempts: args.attempts,
            resample_target: args.resample_target,
        })
        .map_err(usage_or)?;
        print_curves(&curves);
        write_curve_plot(&curves, path)
            .with_context(|| format!("writing the plot to {}", path.display()))?;
    }
    if args.json {
        println!("{}", report_json(&report));
    }
    Ok(())
}

fn print_curves(c: &CurveReport) {
    println!(
        "cumulative average time to the target (s) after c hits, mean over {} runs:",
        c.total_runs
    );
    for curve in &c.curves {
        let vals: Vec<String> = curve.mean.iter().map(|v| format!("{v:.1}")).collect();
        println!("  {:<20} {}", curve.strategy, vals.join(" "));
    }
}

/// Writes the curves as an SVG line chart (x: reset count, y: cumulative average time).
fn write_curve_plot(c: &CurveReport, path: &std::path::Path) -> anyhow::Result<()> {
    let svg = curve_svg(c);
    let path = if path.extension().is_none() {
        path.with_extension("svg")
    } else {
        path.to_path_buf()
    };
    std::fs::write(&path, svg)?;
    println!("wrote {}", path.display());
    Ok(())
}

/// A small self-contained SVG chart of the curves, one coloured line per strategy.
fn curve_svg(c: &CurveReport) -> String {
    use std::fmt::Write as _;
    let (w, h, ml, mr, mt, mb) = (720.0, 440.0, 70.0, 170.0, 40.0, 50.0);
    let (pw, ph) = (w - ml - mr, h - mt - mb);
    let xmax = c
        .curves
        .iter()
        .map(|k| k.mean.len())
        .max()
        .unwrap_or(1)
        .max(2) as f64;
    let ymax = c
        .curves
        .iter()
        .flat_map(|k| k.mean.iter().copied())
        .fold(0.0f64, f64::max)
        .max(1.0)
        * 1.05;
    let px = |x: f64| ml + (x - 1.0) / (xmax - 1.0) * pw;
    let py = |y: f64| mt + (1.0 - y / ymax) * ph;
    let colours = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd"];
    let mut s = String::new();
    let _ = write!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12"><rect width="{w}" height="{h}" fill="white"/>"#
    );
    let _ = write!(
        s,
        r#"<text x="{}" y="24" text-anchor="middle" font-size="15">Cumulative average time to the target ({}-D)</text>"#,
        ml + pw / 2.0,
        c.dim
    );
    let _ = write!(
        s,
        r#"<rect x="{ml}" y="{mt}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
    );
    for i in 0..=4 {
        let y = ymax * i as f64 / 4.0;
        let _ = write!(
            s,
            r#"<text x="{}" y="{}" text-anchor="end">{y:.0}</text>"#,
            ml - 6.0,
            py(y) + 4.0
        );
    }
    let _ = write!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">reset count</text><text x="{}" y="{}" text-anchor="middle">1</text><text x="{}" y="{}" text-anchor="middle">{xmax}</text>"#,
        ml + pw / 2.0,
        h - 12.0,
        px(1.0),
        mt + ph + 16.0,
        px(xmax),
        mt + ph + 16.0
    );
    for (j, k) in c.curves.iter().enumerate() {
        let col = colours[j % colours.len()];
        let pts: Vec<String> = k
            .mean
            .iter()
            .enumerate()
            .map(|(i, v)| format!("{:.1},{:.1}", px(i as f64 + 1.0), py(*v)))
            .collect();
        let _ = write!(
            s,
            r#"<polyline fill="none" stroke="{col}" stroke-width="2" points="{}"/>"#,
            pts.join(" ")
        );
        let _ = write!(
            s,
            r#"<text x="{}" y="{}" fill="{col}">{}</text>"#,
            ml + pw + 10.0,
            mt + 16.0 + 18.0 * j as f64,
            k.strategy
        );
    }
    s.push_str("</svg>");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(clap::Parser)]
    struct Wrap {
        #[command(flatten)]
        args: CompareArgs,
    }

    #[test]
    fn parses_and_builds_params() {
        let w = Wrap::parse_from([
            "x",
            "--dim",
            "3",
            "--gmms",
            "2",
            "--strategies",
            "sampling,spiral",
        ]);
        let p = params_from(&w.args).unwrap();
        assert_eq!((p.dim, p.gmms, p.trials), (3, 2, 10));
        assert_eq!(
            p.strategies,
            vec![StrategyKind::Sampling, StrategyKind::Spiral]
        );
        let bad = Wrap::parse_from(["x", "--strategies", "zigzag"]);
        assert!(params_from(&bad.args).is_err());
    }
}
