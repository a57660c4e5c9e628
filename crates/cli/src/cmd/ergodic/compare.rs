//! `tt ergodic compare`: the exploration comparison of thesis Table 3.2 and Figure 3.6.
//!
//! Prints a table with one row per strategy; with `--json`, one JSON object as the last line
//! of stdout: `{"dim", "gmms", "trials", "time_limit", "target_radius", "records": [{"strategy",
//! "success_rate", "mean_time", "successes", "trials", "mean_time_censored"}]}` (`mean_time`
//! is seconds of simulated time over the successful trials, `null` if none succeeded). With
//! `--plot PATH`, also runs the repeated-reset experiment and writes the cumulative average
//! time curves (Figure 3.6).

use crate::common::{count, lib_err, outln, rob_err_as, usage, Flags};
use crate::plot::{self, Figure, PALETTE};
use anyhow::Context as _;
use robotics::explore::{
    compare, cumulative_curves, CompareParams, CompareReport, Curve, CurveParams, CurveReport,
    StrategyKind,
};
use tensortrain::memory;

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
    /// Target volume as a fraction of the box (Table 3.2: 0.005; Figure 3.6: 0.01 in 3-D).
    #[arg(long, default_value_t = 0.005)]
    pub target_fraction: f64,
    /// The target radius the spirals' pitch is tuned to, as a multiple of the true radius
    /// (1: tuned; 0.5 or 2: the radius misjudged by a factor of two).
    #[arg(long, default_value_t = 1.0)]
    pub spiral_radius_factor: f64,
    /// Strategies to run (comma separated: ergodic, sampling, spiral, ellipsoidal-spirals);
    /// all that apply by default.
    #[arg(long, value_delimiter = ',')]
    pub strategies: Vec<String>,
    /// Attempts per run in the repeated-reset curves (with --plot).
    #[arg(long, default_value_t = 10)]
    pub attempts: usize,
    /// Redraw the target after each hit in the repeated-reset curves (default: the same
    /// target, as in the thesis).
    #[arg(long)]
    pub resample_target: bool,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
    /// Write the cumulative-average-time plot (Figure 3.6) to PATH.svg and PATH.png.
    #[arg(long, value_name = "PATH")]
    pub plot: Option<std::path::PathBuf>,
}

/// What the columns of the table mean (printed under it).
const COMPARE_LEGEND: [&str; 3] = [
    "rate: successes / trials (a success reaches the target within the time limit)",
    "mean time: simulated seconds to reach the target, over the successful trials",
    "censored: mean over all trials, a failure counting as the time limit",
];

/// The comparison's names of its parameters and the flags that set them.
const FLAGS: &Flags = &[
    ("dim", "--dim"),
    ("gmms", "--gmms"),
    ("gmms/trials", "--gmms/--trials"),
    ("trials", "--trials"),
    ("time_limit", "--time-limit"),
    ("speed", "--speed"),
    ("dt", "--dt"),
    ("strategies", "--strategies"),
    ("attempts", "--attempts"),
];

fn usage_or(e: robotics::Error) -> anyhow::Error {
    match e {
        robotics::Error::InvalidParam { .. } => rob_err_as(e, FLAGS),
        e => anyhow::Error::new(e),
    }
}

/// Checks the buffers of the comparison against the memory limit: per (mixture, target)
/// pair, its place in the work list, a result per strategy and its copy in the strategy's
/// record; with `--plot`, a curve of `--attempts` points per strategy.
fn check_memory(args: &CompareArgs, strategies: usize) -> anyhow::Result<()> {
    let pairs = memory::bytes(&[args.gmms, args.trials]);
    let s = strategies.max(1);
    memory::check(
        "--trials",
        memory::bytes(&[pairs, 40usize.saturating_add(memory::bytes(&[s, 32]))]),
    )
    .map_err(lib_err)?;
    if args.plot.is_some() {
        let curve = memory::bytes(&[args.attempts, 8]).saturating_add(24);
        memory::check("--attempts", memory::bytes(&[pairs, s, curve])).map_err(lib_err)?;
    }
    Ok(())
}

/// The parameters `args` describe.
///
/// # Errors
/// A [`UsageError`](crate::common::UsageError) for an unknown strategy name.
pub fn params_from(args: &CompareArgs) -> anyhow::Result<CompareParams> {
    let mut p = CompareParams {
        gmms: args.gmms,
        trials: args.trials,
        seed: args.seed,
        time_limit: args.time_limit,
        speed: args.speed,
        dt: args.dt,
        target_fraction: args.target_fraction,
        spiral_radius_factor: args.spiral_radius_factor,
        ..CompareParams::thesis(args.dim)
    };
    if !args.strategies.is_empty() {
        let names: Vec<&str> = args
            .strategies
            .iter()
            .map(|s| s.trim())
            .filter(|s| !s.is_empty())
            .collect();
        if names.is_empty() {
            return Err(usage(
                "--strategies: give at least one of ergodic, sampling, spiral, \
                 ellipsoidal-spirals",
            ));
        }
        p.strategies = names
            .iter()
            .map(|s| {
                StrategyKind::ALL
                    .into_iter()
                    .find(|k| k.name() == *s)
                    .ok_or_else(|| {
                        usage(format!(
                            "unknown strategy `{s}` (known: ergodic, sampling, spiral, \
                             ellipsoidal-spirals)"
                        ))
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
/// A [`UsageError`](crate::common::UsageError) for invalid arguments; library and I/O errors
/// otherwise.
pub fn run(args: CompareArgs) -> anyhow::Result<()> {
    let p = params_from(&args)?;
    check_memory(&args, p.strategies.len())?;
    let report = compare(&p).map_err(usage_or)?;
    for line in report.to_string().lines() {
        outln!("{line}");
    }
    outln!("");
    for line in COMPARE_LEGEND {
        outln!("{line}");
    }
    if let Some(path) = &args.plot {
        let curves = cumulative_curves(&CurveParams {
            base: p.clone(),
            attempts: args.attempts,
            resample_target: args.resample_target,
        })
        .map_err(usage_or)?;
        print_curves(&curves)?;
        write_curve_plot(&curves, path)
            .with_context(|| format!("writing the plot to {}", path.display()))?;
    }
    if args.json {
        outln!("{}", report_json(&report));
    }
    Ok(())
}

fn print_curves(c: &CurveReport) -> anyhow::Result<()> {
    outln!(
        "cumulative average time to the target (s) after c hits, over the runs whose first c \
         attempts all hit (of {}), then over all runs with failures at the limit:",
        count(c.total_runs, "run")
    );
    for curve in &c.curves {
        let vals: Vec<String> = curve.mean.iter().map(|v| format!("{v:.1}")).collect();
        outln!("  {:<20} {}", curve.strategy, vals.join(" "));
        let vals: Vec<String> = curve
            .mean_censored
            .iter()
            .map(|v| format!("{v:.1}"))
            .collect();
        outln!("  {:<20} {}", "  all runs", vals.join(" "));
    }
    outln!(
        "  straight line from the start to the target: {:.1} s",
        c.direct_time
    );
    Ok(())
}

/// Writes the curves (x: attempt count, y: cumulative average time) as `PATH.svg` and
/// `PATH.png`: left over the runs whose first c attempts all hit (the thesis's definition),
/// right over all runs with failures at the time limit; the straight-line time in grey.
fn write_curve_plot(c: &CurveReport, path: &std::path::Path) -> anyhow::Result<()> {
    let panel = |title: &str, curve: &dyn Fn(&Curve) -> &[f64]| {
        // Head room above the highest curve for the legend.
        let top = c
            .curves
            .iter()
            .flat_map(|k| curve(k).iter().copied())
            .fold(c.direct_time, f64::max);
        let mut fig = Figure::new(
            &format!("{title} ({}-D)", c.dim),
            "attempts c (reset count)",
            "cumulative average time T_c / c (s)",
        )
        .size(560.0, 420.0)
        .y_range(0.0, 1.4 * top.max(1.0));
        let mut len = 1;
        for (j, k) in c.curves.iter().enumerate() {
            let ys = curve(k);
            len = len.max(ys.len());
            let xs: Vec<f64> = (1..=ys.len()).map(|i| i as f64).collect();
            fig.line(&xs, ys, PALETTE[j % (PALETTE.len() - 1)], &k.strategy);
        }
        fig.line(
            &[1.0, len as f64],
            &[c.direct_time; 2],
            PALETTE[PALETTE.len() - 1],
            "straight line",
        );
        fig
    };
    let figs = [
        panel("Runs whose attempts all hit", &|k| &k.mean),
        panel("All runs, failures at the limit", &|k| &k.mean_censored),
    ];
    for p in plot::save(&figs, 2, path)? {
        outln!("wrote {}", p.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::common::testing::parse;
    use crate::common::UsageError;

    #[test]
    fn parses_and_builds_params() {
        let args: CompareArgs = parse(&[
            "--dim",
            "3",
            "--gmms",
            "2",
            "--strategies",
            "sampling,spiral",
            "--spiral-radius-factor",
            "0.5",
            "--target-fraction",
            "0.01",
        ]);
        let p = params_from(&args).unwrap();
        assert_eq!((p.dim, p.gmms, p.trials), (3, 2, 10));
        assert_eq!((p.spiral_radius_factor, p.target_fraction), (0.5, 0.01));
        assert_eq!(
            p.strategies,
            vec![StrategyKind::Sampling, StrategyKind::Spiral]
        );
        let bad: CompareArgs = parse(&["--strategies", "zigzag"]);
        assert!(params_from(&bad).is_err());
    }

    #[test]
    fn runs_and_plots() {
        let dir = std::env::temp_dir().join(format!("tt-ergodic-compare-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        run(parse(&[
            "--gmms",
            "2",
            "--trials",
            "2",
            "--time-limit",
            "100",
            "--attempts",
            "3",
            "--strategies",
            "sampling,spiral",
            "--json",
            "--plot",
            dir.join("curves").to_str().unwrap(),
        ]))
        .unwrap();
        assert!(dir.join("curves.svg").exists() && dir.join("curves.png").exists());
        let _ = std::fs::remove_dir_all(&dir);
        for bad in [
            &["--dim", "0"][..],
            &["--spiral-radius-factor", "0"],
            &["--spiral-radius-factor", "0.001", "--dim", "3"],
        ] {
            let e = run(parse(bad)).unwrap_err();
            assert!(e.downcast_ref::<UsageError>().is_some(), "{bad:?}: {e}");
        }
    }
}
