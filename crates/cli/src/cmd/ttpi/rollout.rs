//! `tt ttpi rollout`: one trajectory of a policy, as CSV and .npy files and plots.

use super::io::{policy, write_rows};
use crate::common::{num, outln, usage};
use crate::plot::{self, Color, Figure, PALETTE};
use anyhow::{Context, Result};
use clap::Args;
use robotics::ttpi::{rollout, System, Trajectory};
use std::path::PathBuf;

/// Arguments of `tt ttpi rollout`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct RolloutArgs {
    /// The policy (.ttm written by `tt ttpi train`).
    #[arg(long)]
    pub policy: PathBuf,
    /// The start state s1,...,sd in the system's state order.
    #[arg(
        long,
        value_delimiter = ',',
        required = true,
        allow_hyphen_values = true
    )]
    pub state: Vec<f64>,
    /// Steps [default: the system's evaluation length].
    #[arg(long)]
    pub steps: Option<usize>,
    /// Folder for trajectory.csv, states.npy, actions.npy, rewards.npy and rollout.svg/.png.
    #[arg(long, short = 'o')]
    pub output: PathBuf,
    /// Do not draw plots.
    #[arg(long)]
    pub no_plot: bool,
    /// Refine continuous actions between grid nodes (coordinate ascent on the advantage's
    /// cubic interpolant; never worse than the grid action by the model). Off: grid actions,
    /// as in training.
    #[arg(long)]
    pub refine_actions: bool,
}

/// Runs `tt ttpi rollout`.
///
/// # Errors
/// Usage errors for a start of the wrong width or outside the domain.
pub fn run(a: RolloutArgs) -> Result<()> {
    let (mut p, sys) = policy(&a.policy, None)?;
    p.set_refine(a.refine_actions);
    let steps = a.steps.unwrap_or(sys.eval_steps());
    if steps == 0 {
        return Err(usage("--steps must be >= 1"));
    }
    let tr = rollout(&p, sys.as_ref(), &a.state, steps).map_err(|e| match e {
        robotics::Error::InvalidParam { reason, .. } => usage(format!(
            "--state: {reason} (system '{}': {})",
            sys.name(),
            sys.state_names().join(", ")
        )),
        other => crate::common::rob_err_as(other, &[("steps", "--steps")]),
    })?;
    std::fs::create_dir_all(&a.output)
        .with_context(|| format!("cannot create '{}'", a.output.display()))?;
    let (ds, da) = (p.state_dim(), p.action_dim());
    write_csv(&a, sys.as_ref(), &tr, ds, da)?;
    write_rows(&a.output.join("states.npy"), ds, &tr.states)?;
    write_rows(&a.output.join("actions.npy"), da, &tr.actions)?;
    write_rows(&a.output.join("rewards.npy"), 1, &tr.rewards)?;
    let last = &tr.states[steps * ds..];
    outln!(
        "{}: {steps} steps, return {}, final state {:?}{}",
        sys.name(),
        num(tr.rewards.iter().sum()),
        last,
        sys.success(last).map_or(String::new(), |s| format!(
            ", {}",
            if s { "success" } else { "no success" }
        ))
    );
    if !a.no_plot {
        for w in plot::save(
            &figures(sys.as_ref(), &tr, ds),
            2,
            &a.output.join("rollout"),
        )? {
            outln!("wrote {}", w.display());
        }
    }
    outln!("wrote {}", a.output.display());
    Ok(())
}

fn write_csv(
    a: &RolloutArgs,
    sys: &dyn System,
    tr: &Trajectory,
    ds: usize,
    da: usize,
) -> Result<()> {
    let path = a.output.join("trajectory.csv");
    let mut s = String::from("t");
    for n in sys.state_names().iter().chain(&sys.action_names()) {
        s.push(',');
        s.push_str(&n.replace(',', ";"));
    }
    s.push_str(",reward\n");
    let steps = tr.rewards.len();
    for t in 0..=steps {
        s.push_str(&format!("{:e}", t as f64 * sys.dt()));
        for v in &tr.states[t * ds..(t + 1) * ds] {
            s.push_str(&format!(",{v:e}"));
        }
        for m in 0..da {
            if t < steps {
                s.push_str(&format!(",{:e}", tr.actions[t * da + m]));
            } else {
                s.push(',');
            }
        }
        if t < steps {
            s.push_str(&format!(",{:e}\n", tr.rewards[t]));
        } else {
            s.push_str(",\n");
        }
    }
    std::fs::write(&path, s).with_context(|| format!("cannot write '{}'", path.display()))
}

/// The state coordinates over time, and the path in the plane: the slider (with its outline
/// every so often) for pushing, the point for hard-move, the phase portrait otherwise.
fn figures(sys: &dyn System, tr: &Trajectory, ds: usize) -> Vec<Figure> {
    let steps = tr.rewards.len();
    let ts: Vec<f64> = (0..=steps).map(|t| t as f64 * sys.dt()).collect();
    let names = sys.state_names();
    let mut over = Figure::new(
        &format!("{} rollout: states", sys.name()),
        "time (s)",
        "state (scaled to its axis)",
    )
    .size(620.0, 470.0);
    for (k, axis) in sys.state_axes().iter().enumerate() {
        let (lo, hi) = axis.bounds();
        let ys: Vec<f64> = (0..=steps)
            .map(|t| {
                let v = tr.states[t * ds + k];
                if hi > lo {
                    2.0 * (v - lo) / (hi - lo) - 1.0
                } else {
                    v
                }
            })
            .collect();
        over.line(&ts, &ys, PALETTE[k % PALETTE.len()], &names[k]);
    }
    let col = |k: usize| -> Vec<f64> { (0..=steps).map(|t| tr.states[t * ds + k]).collect() };
    let mut path = if sys.position(&tr.states[..ds]).is_some() {
        let mut f = Figure::new(&format!("{} rollout: path", sys.name()), "x (m)", "y (m)")
            .size(520.0, 470.0);
        let (x, y) = (col(0), col(1));
        f.line(&x, &y, PALETTE[0], "path");
        f.scatter(&x[..1], &y[..1], PALETTE[1], 5.0, "start");
        f.scatter(&[0.0], &[0.0], PALETTE[2], 5.0, "target");
        f
    } else {
        let [i, j] = sys.phase_axes();
        let mut f = Figure::new(
            &format!("{} rollout: phase portrait", sys.name()),
            &names[i],
            &names[j],
        )
        .size(520.0, 470.0);
        let (xs, ys) = (col(i), col(j));
        f.scatter(&xs, &ys, PALETTE[0], 1.5, "trajectory");
        f.scatter(&xs[..1], &ys[..1], PALETTE[1], 5.0, "start");
        f
    };
    if sys.name() == "pushing" {
        // The slider's outline at about 10 times until it first reaches the goal (or over
        // the whole rollout), and at the end.
        let h = robotics::ttpi::pushing_slider_half();
        let until = (0..=steps)
            .find(|&t| sys.reached(&tr.states[t * ds..(t + 1) * ds]))
            .unwrap_or(steps);
        let every = (until / 10).max(1);
        for t in (0..=until).step_by(every).chain([steps]) {
            let s = &tr.states[t * ds..(t + 1) * ds];
            let (sn, cs) = s[2].sin_cos();
            let corners = [(-h, -h), (h, -h), (h, h), (-h, h), (-h, -h)];
            let xs: Vec<f64> = corners
                .iter()
                .map(|(u, v)| s[0] + cs * u - sn * v)
                .collect();
            let ys: Vec<f64> = corners
                .iter()
                .map(|(u, v)| s[1] + sn * u + cs * v)
                .collect();
            path.line(&xs, &ys, PALETTE[3], if t == 0 { "slider" } else { "" });
        }
    }
    let mut figs = vec![over, path];
    if sys.name() == "cartpole" {
        figs.push(cartpole_strobe(sys, tr, ds));
    }
    figs
}

/// The cart and the pole drawn at about a dozen times until the pole first stays up (the
/// system's success test on the state, or the whole rollout), and at the end: the cart as a
/// box on the track, the pole from the pivot to its point mass.
fn cartpole_strobe(sys: &dyn System, tr: &Trajectory, ds: usize) -> Figure {
    let steps = tr.rewards.len();
    let len = robotics::ttpi::cartpole_pole_length();
    let (x_lo, x_hi) = sys.state_axes()[0].bounds();
    let mut f = Figure::new(
        "cartpole rollout: cart and pole over time",
        "cart position x (m)",
        "height (m)",
    )
    .size(620.0, 360.0)
    .x_range(x_lo - 0.1, x_hi + 0.1)
    .y_range(-1.2 * len, 1.2 * len);
    f.line(&[x_lo, x_hi], &[0.0, 0.0], PALETTE[7], "track");
    let until = (0..=steps)
        .find(|&t| sys.reached(&tr.states[t * ds..(t + 1) * ds]))
        .unwrap_or(steps);
    let every = (until / 12).max(1);
    let times: Vec<usize> = (0..=until).step_by(every).chain([steps]).collect();
    let (w, h) = (0.08, 0.04);
    for (i, &t) in times.iter().enumerate() {
        let s = &tr.states[t * ds..(t + 1) * ds];
        let (x, theta) = (s[0], s[2]);
        let last = i + 1 == times.len();
        // Light to dark blue with time; the end in red.
        let u = i as f64 / (times.len() - 1).max(1) as f64;
        let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * u).round() as u8;
        let color = if last {
            PALETTE[3]
        } else {
            Color(mix(158, 8), mix(202, 48), mix(225, 107))
        };
        let label = match (i, last) {
            (_, true) => "end",
            (0, _) => "pole (light to dark: early to late)",
            _ => "",
        };
        f.line(
            &[x - w, x + w, x + w, x - w, x - w],
            &[-h, -h, h, h, -h],
            PALETTE[7],
            "",
        );
        f.line(
            &[x, x + len * theta.sin()],
            &[0.0, -len * theta.cos()],
            color,
            label,
        );
    }
    f
}
