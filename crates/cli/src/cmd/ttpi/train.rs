//! `tt ttpi train`: TTPI on a built-in system; a checkpoint after each iteration, `--resume`.

use super::io::system;
use crate::common::error::rob_err;
use crate::common::progress;
use crate::common::{duration, num, outln, usage};
use crate::plot::{self, Figure, Shading, PALETTE};
use anyhow::{Context, Result};
use clap::Args;
use robotics::ttpi::{
    best_path, load_checkpoint, save_checkpoint, train_with_progress, value_path, TtpiParams,
    TtpiPhase, TtpiStop,
};
use serde_json::json;
use std::ops::ControlFlow;
use std::path::PathBuf;

/// Arguments of `tt ttpi train`.
#[derive(Args, Debug)]
pub struct TrainArgs {
    /// The system: pendulum, cartpole, pushing, hard-move, catch-point, point-mass-velocity, point-mass-acceleration or pivoting.
    #[arg(long)]
    pub system: String,
    /// Actuators of hard-move [default: 8].
    #[arg(long)]
    pub actuators: Option<usize>,
    /// Largest number of iterations, counting those of the checkpoint on --resume
    /// [default: per system: 60 for pendulum, 11 for cartpole, 9 for pivoting, 40 for hard-move, 20 for point-mass-acceleration, 30 otherwise].
    #[arg(long)]
    pub iterations: Option<usize>,
    /// Wall-time budget in seconds (checked after each iteration; a resumed run counts the
    /// checkpoint's time).
    #[arg(long)]
    pub max_seconds: Option<f64>,
    /// Seed of the crosses and the rollout tests.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The policy file (.ttm); the value is written beside it as P.value.ttm. Both are the
    /// checkpoint, rewritten after each iteration.
    #[arg(long, short = 'o')]
    pub output: PathBuf,
    /// Continue from the checkpoint at --output (same system and grid).
    #[arg(long)]
    pub resume: bool,
    /// Node counts of the continuous state and action axes, STATE,ACTION [default: the
    /// system's grids].
    #[arg(long, value_delimiter = ',')]
    pub grid: Vec<usize>,
    /// Discount factor gamma [default: per system].
    #[arg(long)]
    pub gamma: Option<f64>,
    /// Value updates per iteration n_v [default: per system].
    #[arg(long)]
    pub value_sweeps: Option<usize>,
    /// Relative tolerance of the value and advantage crosses [default: per system].
    #[arg(long)]
    pub tolerance: Option<f64>,
    /// TT-round tolerance of the value and the advantage after their crosses [default: per
    /// system, lowered to --tolerance when that is smaller].
    #[arg(long)]
    pub round: Option<f64>,
    /// Rank cap of the value and the advantage [default: 100, the thesis's r_max; the value
    /// of hard-move 40].
    #[arg(long)]
    pub max_rank: Option<usize>,
    /// TT-round tolerance of the value alone, after its updates (overrides --round for the
    /// value; a looser value keeps it smoother than the advantage) [default: per system].
    #[arg(long)]
    pub value_round: Option<f64>,
    /// Rank cap of the value alone (overrides --max-rank for the value) [default: per
    /// system: 40 for hard-move, 100 otherwise].
    #[arg(long)]
    pub value_max_rank: Option<usize>,
    /// Run the value's crosses at this multiple of its rank cap and let the TT-rounding
    /// after them truncate to the cap (an SVD truncation instead of the capped cross's
    /// interpolation) [default: 1].
    #[arg(long)]
    pub value_oversample: Option<usize>,
    /// Beam width of the policy search.
    #[arg(long)]
    pub beam: Option<usize>,
    /// Random starts of the quick rollout test after each iteration (0: none).
    #[arg(long)]
    pub test_starts: Option<usize>,
    /// Draw PREFIX.svg and PREFIX.png: the quick test's success per iteration of this run,
    /// and a slice of the value over the system's two phase axes (the first two; the pole's
    /// angle and rate for the cart-pole), the others at 0, clamped to their axes.
    #[arg(long, value_name = "PREFIX")]
    pub plot: Option<PathBuf>,
    /// Also keep the policy of the iteration with the best quick-test success (the latest
    /// of equals) in P.best.ttm (its value in P.best.value.ttm): policy iteration on a grid
    /// can degrade once the value reaches its rank cap, and the checkpoint is always the
    /// last iteration. Needs --test-starts > 0 (the default); after --resume, counts the
    /// resumed iterations only.
    #[arg(long)]
    pub keep_best: bool,
    /// Print a JSON summary as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

/// The figures of `--plot` (see [`TrainArgs::plot`]).
fn figures(
    sys: &dyn robotics::ttpi::System,
    rep: &robotics::ttpi::TtpiReport,
) -> Result<Vec<Figure>> {
    let mut figs = Vec::new();
    let its: Vec<f64> = rep.history.iter().map(|h| h.iteration as f64).collect();
    let succ: Vec<f64> = rep
        .history
        .iter()
        .map(|h| h.test_success.map_or(f64::NAN, |s| 100.0 * s))
        .collect();
    let mut f = Figure::new(
        &format!("{}: quick rollout test per iteration", sys.name()),
        "iteration",
        "success (%)",
    )
    .y_range(0.0, 100.0);
    f.line(&its, &succ, PALETTE[0], "success of the test starts");
    figs.push(f);
    if let Some(v) = &rep.state.value {
        let axes = sys.state_axes();
        let (nx, ny) = (60, 60);
        let [i, j] = sys.phase_axes();
        let (x, y) = (axes[i].bounds(), axes[j].bounds());
        let mut base: Vec<f64> = axes
            .iter()
            .map(|a| {
                let (lo, hi) = a.bounds();
                0.0f64.clamp(lo, hi)
            })
            .collect();
        let mut pts = Vec::with_capacity(nx * ny * axes.len());
        for iy in 0..ny {
            for ix in 0..nx {
                base[i] = x.0 + (x.1 - x.0) * (ix as f64 + 0.5) / nx as f64;
                base[j] = y.0 + (y.1 - y.0) * (iy as f64 + 0.5) / ny as f64;
                pts.extend_from_slice(&base);
            }
        }
        let vals = v.eval_points(&pts).map_err(crate::common::lib_err)?;
        let names = sys.state_names();
        let mut f = Figure::new(
            &format!("{}: value V(s), other state coordinates at 0", sys.name()),
            &names[i],
            &names[j],
        )
        .size(560.0, 470.0);
        f.heatmap(&vals, nx, ny, x, y, Shading::density("V(s)"));
        figs.push(f);
    }
    Ok(figs)
}

const FLAGS: [(&str, &str); 15] = [
    ("value_oversample", "--value-oversample"),
    ("value_max_rank", "--max-rank or --value-max-rank"),
    ("advantage_max_rank", "--max-rank"),
    ("value_round", "--round or --value-round"),
    ("advantage_round", "--round"),
    ("value_tolerance", "--tolerance"),
    ("advantage_tolerance", "--tolerance"),
    ("gamma", "--gamma"),
    ("value_sweeps", "--value-sweeps"),
    ("beam", "--beam"),
    ("max_iterations", "--iterations"),
    ("max_seconds", "--max-seconds"),
    ("grid", "--grid"),
    ("resume", "--resume"),
    ("starts", "--test-starts"),
];

/// Runs `tt ttpi train`.
///
/// # Errors
/// Usage errors for bad arguments or a checkpoint of another system; failures for
/// unreadable or corrupt checkpoints and simulator errors.
pub fn run(a: TrainArgs) -> Result<()> {
    let sys = system(&a.system, a.actuators)?;
    // The checkpoint is native: its value file beside it is `P.value.ttm`.
    if !crate::common::has_ext(&a.output, "ttm") {
        return Err(usage(format!(
            "--output '{}': a policy is a .ttm file (the native format, with its system and \
             the checkpoint's metadata); use the extension .ttm",
            a.output.display()
        )));
    }
    crate::common::check_output_path(&a.output, "--output")?;
    if let Some(p) = &a.plot {
        crate::common::check_output_path(p, "--plot")?;
    }
    let mut p = TtpiParams::for_system(sys.name()).seed(a.seed);
    if let Some(n) = a.iterations {
        p.max_iterations = n;
    }
    if let Some(t) = a.max_seconds {
        p.max_seconds = t;
    }
    if let Some(g) = a.gamma {
        p.gamma = g;
    }
    if let Some(v) = a.value_sweeps {
        p.value_sweeps = v;
    }
    if let Some(b) = a.beam {
        p.beam = b;
    }
    if let Some(t) = a.tolerance {
        p.value_tolerance = t;
        p.advantage_tolerance = t;
        p.advantage_round = p.advantage_round.min(t);
        p.value_round = p.value_round.min(t);
    }
    if let Some(r) = a.max_rank {
        p.value_max_rank = r;
        p.advantage_max_rank = r;
    }
    if let Some(t) = a.round {
        p.value_round = t;
        p.advantage_round = t;
    }
    if let Some(t) = a.value_round {
        p.value_round = t;
    }
    if let Some(r) = a.value_max_rank {
        p.value_max_rank = r;
    }
    if let Some(f) = a.value_oversample {
        p.value_oversample = f;
    }
    if let Some(t) = a.test_starts {
        p.test_starts = t;
    }
    if a.keep_best && p.test_starts == 0 {
        return Err(usage(
            "--keep-best ranks the iterations by the quick rollout test: give --test-starts > 0",
        ));
    }
    let named = |e: robotics::Error| crate::common::rob_err_as(e, &FLAGS);
    p.validate().map_err(named)?;
    let grid = match a.grid.as_slice() {
        [] => None,
        [s, a] => Some((*s, *a)),
        _ => return Err(usage("--grid takes two node counts, STATE,ACTION")),
    };
    let start = if a.resume {
        let (csys, st, beam) = load_checkpoint(&a.output)
            .map_err(|e| match e {
                robotics::Error::InvalidParam { reason, .. } => {
                    usage(format!("--resume: {reason}"))
                }
                other => rob_err(other),
            })
            .with_context(|| format!("cannot resume from '{}'", a.output.display()))?;
        if csys.name() != sys.name() || csys.params() != sys.params() {
            return Err(usage(format!(
                "--resume: '{}' is a checkpoint of '{}' {:?}, not of '{}' {:?}",
                a.output.display(),
                csys.name(),
                csys.params(),
                sys.name(),
                sys.params()
            )));
        }
        if a.beam.is_none() {
            p.beam = beam;
        }
        outln!(
            "resuming {} from iteration {} ({} so far)",
            a.output.display(),
            st.iteration,
            duration(st.seconds)
        );
        Some(st)
    } else {
        None
    };
    outln!("{}", sys.description());
    let mut save_err = None;
    let output = a.output.clone();
    let (beam, gamma) = (p.beam, p.gamma);
    let mut lines: Vec<String> = Vec::new();
    let best_out = best_path(&a.output);
    // (iteration, quick-test success) of the policy in `best_out`.
    let mut best: Option<(usize, f64)> = None;
    // Iterations done and what the one in progress is doing, on stderr when it is a
    // terminal.
    let done = start.as_ref().map_or(0, |s| s.iteration);
    let bar = progress::bar(
        p.max_iterations,
        "{spinner} {pos}/{len} iterations done; {wide_msg} [{elapsed}]",
    );
    bar.set_position(done as u64);
    bar.enable_steady_tick(std::time::Duration::from_millis(150));
    let phase_bar = bar.clone();
    let mut on_phase = move |ph: TtpiPhase, evals: usize| {
        phase_bar.set_message(match ph {
            TtpiPhase::Reward => format!("reward model, {evals} evaluations"),
            TtpiPhase::Value {
                update, updates, ..
            } => format!("value update {update}/{updates}, {evals} evaluations"),
            TtpiPhase::Advantage { .. } => format!("advantage, {evals} evaluations"),
            TtpiPhase::Test { .. } => "quick rollout test".to_string(),
        });
        ControlFlow::Continue(())
    };
    let result = train_with_progress(
        sys.as_ref(),
        &p,
        grid,
        start,
        &mut |rec, st| {
            let test = rec.test_success.map_or(String::new(), |s| {
                format!(", test success {:.0}%", 100.0 * s)
            });
            let line = format!(
            "iteration {}: delta {}, value ranks {:?}, advantage ranks {:?}, {} + {} evaluations, {}{test}",
            rec.iteration,
            num(rec.delta),
            rec.value_ranks,
            rec.advantage_ranks,
            rec.value_evals,
            rec.advantage_evals,
            duration(rec.seconds),
        );
            // Progress goes out as it happens; a closed stdout stops the run.
            if bar
                .suspend(|| crate::common::output::print_line(format_args!("{line}")))
                .is_err()
            {
                return ControlFlow::Break(());
            }
            lines.push(line);
            bar.set_position(rec.iteration as u64);
            if let Err(e) = save_checkpoint(&output, sys.as_ref(), beam, gamma, st) {
                save_err = Some((e, output.clone()));
                return ControlFlow::Break(());
            }
            if let (true, Some(s)) = (a.keep_best, rec.test_success) {
                if best.is_none_or(|(_, b)| s >= b) {
                    if let Err(e) = save_checkpoint(&best_out, sys.as_ref(), beam, gamma, st) {
                        save_err = Some((e, best_out.clone()));
                        return ControlFlow::Break(());
                    }
                    best = Some((rec.iteration, s));
                }
            }
            ControlFlow::Continue(())
        },
        &mut on_phase,
    );
    bar.finish_and_clear();
    if let Some((e, path)) = save_err {
        return Err(rob_err(e))
            .with_context(|| format!("cannot write the checkpoint '{}'", path.display()));
    }
    let rep = result.map_err(named)?;
    let st = &rep.state;
    let why = match rep.stop {
        TtpiStop::Converged => "converged".to_string(),
        TtpiStop::MaxIterations => format!("reached --iterations {}", p.max_iterations),
        TtpiStop::MaxSeconds => format!("reached --max-seconds {}", num(p.max_seconds)),
        TtpiStop::Observer => "interrupted".to_string(),
    };
    if rep.history.is_empty() && !a.resume {
        // Iteration 0: the reward model, the greedy policy.
        save_checkpoint(&a.output, sys.as_ref(), beam, gamma, st)
            .map_err(rob_err)
            .with_context(|| format!("cannot write '{}'", a.output.display()))?;
        outln!(
            "{why}: wrote the reward model (iteration 0) to {}",
            a.output.display()
        );
    } else if rep.history.is_empty() {
        outln!("nothing to do: {why}; the checkpoint is unchanged");
    } else {
        outln!(
            "{why} after {} iterations in {}; wrote {} and {}",
            st.iteration,
            duration(st.seconds),
            a.output.display(),
            value_path(&a.output).display()
        );
    }
    if let Some((it, s)) = best {
        outln!(
            "best quick test: {:.0}% at iteration {it}; wrote {} and {}",
            100.0 * s,
            best_out.display(),
            value_path(&best_out).display()
        );
    }
    if let Some(prefix) = &a.plot {
        for w in plot::save(&figures(sys.as_ref(), &rep)?, 2, prefix)? {
            outln!("wrote {}", w.display());
        }
    }
    if a.json {
        let v = json!({
            "system": sys.name(),
            "output": a.output.display().to_string(),
            "iterations": st.iteration,
            "seconds": st.seconds,
            "stop": rep.stop.name(),
            "value_ranks": st.value.as_ref().map(|v| v.ranks().to_vec()),
            "advantage_ranks": st.advantage.ranks(),
            "best": best.map(|(it, s)| json!({
                "iteration": it,
                "test_success": s,
                "output": best_out.display().to_string(),
            })),
            "history": rep.history.iter().map(|h| json!({
                "iteration": h.iteration,
                "delta": if h.delta.is_finite() { json!(h.delta) } else { json!(null) },
                "value_ranks": h.value_ranks,
                "advantage_ranks": h.advantage_ranks,
                "value_evals": h.value_evals,
                "advantage_evals": h.advantage_evals,
                "seconds": h.seconds,
                "total_seconds": h.total_seconds,
                "test_success": h.test_success,
            })).collect::<Vec<_>>(),
        });
        outln!("{v}");
    }
    Ok(())
}
