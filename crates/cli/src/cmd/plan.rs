//! `tt plan`: motion planning with TTGO over motion primitives (thesis 4.5.2-4.5.3, B.3-B.4):
//! `train` a model (reaching a box of targets from a start, or fixed start and goal), `query`
//! it (the joint trajectory as .npy or CSV, points x joints, and its costs), `eval` it against
//! uniform initialization. Tasks: `reach` (a box of targets from a start), `pick-place` (a
//! pick target, then a place target, then back to the start), `fixed` (start and goal).

use crate::cmd::ik::DensityArg;
use crate::common::domain::parse_list;
use crate::common::error::{rob_err, rob_err_as, usage, Flags};
use crate::common::output::{duration, num, outln, write_table};
use crate::common::progress::Bar;
use crate::common::robot::{draw, parse_box, RobotSel};
use anyhow::{Context, Result};
use clap::{Args, Subcommand, ValueEnum};
use robotics::robot::pipeline::{fmt_box, test_targets, IkSpec};
use robotics::robot::plan::{PlanModel, PlanSpec};
use robotics::robot::{IkProblem, IkWeights, Scene};
use robotics::ttgo_bench::{self, BenchParams, BenchProblem};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;
use tensortrain::cross::CrossParams;
use tensortrain::ttgo::pipeline::{BuildParams, QueryParams, SearchMethod};

/// `tt plan` and its subcommands.
#[derive(Args, Debug)]
pub struct PlanArgs {
    #[command(subcommand)]
    pub command: PlanCommand,
}

#[derive(Subcommand, Debug)]
pub enum PlanCommand {
    /// Build the TTGO model of a planning problem and save it (offline).
    Train(TrainArgs),
    /// Plans for a target (reach), a pick and a place target (pick-place) or the fixed ends:
    /// trajectories sorted by cost.
    Query(QueryArgs),
    /// TTGO samples against uniform initialization with the same re-scoring and solver.
    Eval(EvalArgs),
}

/// `--task`.
#[derive(Copy, Clone, Debug, ValueEnum, PartialEq)]
pub enum TaskArg {
    /// Reach a target of the task box from --start: decides the end configuration and the
    /// weights.
    Reach,
    /// From --start to --goal: decides the weights.
    Fixed,
    /// From --start reach a target of the task box (pick), then one of --place-box (place),
    /// then return to --start: decides both configurations and the three motions' weights.
    PickPlace,
}

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct TrainArgs {
    #[command(flatten)]
    pub robot: RobotSel,
    /// What to plan.
    #[arg(long, value_enum)]
    pub task: TaskArg,
    /// Obstacles: a built-in scene or a JSON file.
    #[arg(long, default_value = "none")]
    pub scene: String,
    /// Start configuration q1,...,qn.
    #[arg(long, allow_hyphen_values = true)]
    pub start: String,
    /// Goal configuration (--task fixed).
    #[arg(long, allow_hyphen_values = true)]
    pub goal: Option<String>,
    /// Box of targets (--task reach; the pick targets of --task pick-place): X0:X1,Y0:Y1 for
    /// planar arms, X0:X1,Y0:Y1,Z0:Z1 otherwise (metres).
    #[arg(long, allow_hyphen_values = true)]
    pub task_box: Option<String>,
    /// Box of place targets (--task pick-place), in the form of --task-box.
    #[arg(long, allow_hyphen_values = true)]
    pub place_box: Option<String>,
    /// Desired tip orientation at the targets w,x,y,z (--task reach, pick-place).
    #[arg(long, allow_hyphen_values = true)]
    pub orientation: Option<String>,
    /// Leave the orientation free about this world axis (with --orientation).
    #[arg(long, value_enum, requires = "orientation")]
    pub free_axis: Option<crate::cmd::ik::AxisArg>,
    /// Basis functions per joint.
    #[arg(long, default_value_t = 2)]
    pub basis: usize,
    /// Phase intervals of the trajectory (it has STEPS + 9 points).
    #[arg(long, default_value_t = 20)]
    pub steps: usize,
    /// Grid nodes TASK,OTHER (task axes, then the joint and weight axes).
    #[arg(long, default_value = "20,30")]
    pub grid: String,
    /// Cross: largest rank.
    #[arg(long, default_value_t = 40)]
    pub max_rank: usize,
    /// Cross: evaluation budget.
    #[arg(long)]
    pub max_evals: Option<usize>,
    /// The model is P = exp(-beta C^2) (the and the thesis's beta = 1); a larger
    /// beta gives a sharper density, which on Table 4.1's IK model made single samples far
    /// better (`tt ik train --beta`); beta = 4 also raised Table 4.3's pick-and-place
    /// success above the thesis's in nearly every cell (docs/ROBOTICS.md).
    #[arg(long, default_value_t = 1.0)]
    pub beta: f64,
    /// Start the cross also from refined plans at this many random task-grid nodes
    /// (numerical IK at each target, the plan refined with the task fixed; pivots and
    /// validation points all over the task box; 0: off; ignored by --task fixed, which has
    /// no task axes). On the Panda 100 seeds cost 8 s (reaching) and 19 s (pick-and-place)
    /// and raise Table 4.2's success to 95-100% at N >= 100 (docs/ROBOTICS.md).
    #[arg(long, default_value_t = 100)]
    pub seeds: usize,
    /// Seed of every random choice of the build (the survey, the solution seeds, the
    /// cross's validation points and kicks): the same seed gives the same model.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Where to write the model (.ttm).
    #[arg(long)]
    pub output: PathBuf,
    /// Print one JSON object as the last stdout line.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct QueryArgs {
    /// A model from `tt plan train`.
    #[arg(long)]
    pub model: PathBuf,
    /// The target (reaching models: x,y,z, or x,y for planar arms); pick-and-place models:
    /// the pick target then the place target, x1,y1,z1,x2,y2,z2 (planar: x1,y1,x2,y2).
    #[arg(long, allow_hyphen_values = true)]
    pub target: Option<String>,
    /// Sample priority of prioritized sampling (with --samples; default: top-k search).
    #[arg(long)]
    pub alpha: Option<f64>,
    /// Number of prioritized samples.
    #[arg(long)]
    pub samples: Option<usize>,
    /// Seed of the samples.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The distribution prioritized samples are drawn from (with --samples).
    #[arg(long, value_enum, default_value_t = DensityArg::Squared)]
    pub density: DensityArg,
    /// Samples of the model at alpha 0 (from the --density distribution) added to the
    /// candidates: they reach every mode with mass; 0 for the fastest query.
    #[arg(long, default_value_t = tensortrain::ttgo::pipeline::DEFAULT_EXPLORE_SAMPLES)]
    pub explore_samples: usize,
    /// Refine at most this many of the re-scored candidates, the best that lie apart (at
    /// most this many plans come back); fewer: a faster query.
    #[arg(long, default_value_t = tensortrain::ttgo::pipeline::DEFAULT_KEEP)]
    pub keep: usize,
    /// Iteration cap of each plan's refinement (the local solver; ten evaluations per
    /// iteration at most). Larger: slower queries, lower costs on long plans.
    #[arg(long, default_value_t = robotics::robot::plan::PLAN_REFINE_ITERS)]
    pub refine_iters: usize,
    /// Write the best trajectory here: .csv, or .npy (points x joints).
    #[arg(long)]
    pub output: Option<PathBuf>,
    /// Draw the best motion (poses along it, the start, the end) with the scene (PATH.svg
    /// and PATH.png).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Write an interactive 3-D viewer of the best motion with the scene (PATH.html: one
    /// self-contained file, no network; play or scrub the motion, drag to rotate).
    #[arg(long)]
    pub html: Option<PathBuf>,
    /// Print one JSON object as the last stdout line.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// A model from `tt plan train`.
    #[arg(long)]
    pub model: PathBuf,
    /// Test cases (targets for reaching, pairs of targets for pick-and-place; seeds for
    /// fixed ends).
    #[arg(long, default_value_t = 20)]
    pub cases: usize,
    /// Sample priorities of the TTGO rows.
    #[arg(long, default_value = "0.9,0.75,0.5,0")]
    pub alphas: String,
    /// Numbers of samples N.
    #[arg(long, default_value = "1,10,100")]
    pub samples: String,
    /// Refine the best this many of the N candidates (the thesis refines the best one).
    #[arg(long, default_value_t = 1)]
    pub refine_best: usize,
    /// Iteration cap of each plan's refinement (the local solver; ten evaluations per
    /// iteration at most). Larger: slower queries, lower costs on long plans.
    #[arg(long, default_value_t = robotics::robot::plan::PLAN_REFINE_ITERS)]
    pub refine_iters: usize,
    /// Success when the refined cost is at most this (Tables 4.2-4.3: 0.25).
    #[arg(long, default_value_t = 0.25)]
    pub threshold: f64,
    /// Seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The distribution the TTGO samples are drawn from.
    #[arg(long, value_enum, default_value_t = DensityArg::Squared)]
    pub density: DensityArg,
    /// Print one JSON object as the last stdout line.
    #[arg(long)]
    pub json: bool,
}

const FLAGS: &Flags = &[
    ("max_rank", "--max-rank"),
    ("max_evals", "--max-evals"),
    ("basis", "--basis"),
    ("steps", "--steps"),
    ("grid", "--grid"),
    ("cases", "--cases"),
    ("samples", "--samples"),
    ("count", "--samples` or `--explore-samples"),
    ("alphas", "--alphas"),
    ("refine_best", "--refine-best"),
];

/// The local solver's parameters for `--refine-iters`.
fn refine_params(iters: usize) -> Result<tensortrain::ttgo::local::LocalParams> {
    if iters == 0 {
        return Err(usage("--refine-iters must be at least 1"));
    }
    let mut p = robotics::robot::plan::plan_local_params();
    p.max_iters = iters;
    p.max_evals = iters.saturating_mul(10);
    Ok(p)
}

/// Runs `tt plan`.
///
/// # Errors
/// The subcommand's.
pub fn run(a: PlanArgs) -> Result<()> {
    match a.command {
        PlanCommand::Train(a) => train(a),
        PlanCommand::Query(a) => query(a),
        PlanCommand::Eval(a) => eval(a),
    }
}

fn train(a: TrainArgs) -> Result<()> {
    let start = Instant::now();
    let robot = a.robot.load()?;
    let n = robot.dof();
    let scene = Scene::load(&a.scene).map_err(rob_err)?;
    let q0: Vec<f64> = parse_list(&a.start, "--start")?;
    let q1: Option<Vec<f64>> = a
        .goal
        .as_ref()
        .map(|g| parse_list(g, "--goal"))
        .transpose()?;
    for (q, flag) in [(Some(&q0), "--start"), (q1.as_ref(), "--goal")] {
        if let Some(q) = q {
            if q.len() != n {
                return Err(usage(format!(
                    "{flag} has {} values, {} has {n} joints",
                    q.len(),
                    robot.name
                )));
            }
        }
    }
    let task = match a.task {
        TaskArg::Fixed => "fixed",
        TaskArg::Reach => "reach",
        TaskArg::PickPlace => "pick-place",
    };
    if task == "fixed" && q1.is_none() {
        return Err(usage("--task fixed needs --goal q1,...,qn"));
    }
    if task != "fixed" && a.goal.is_some() {
        return Err(usage(format!(
            "--goal is for --task fixed; --task {task} decides its end configurations"
        )));
    }
    let task_box = match (&a.task_box, task) {
        (_, "fixed") => vec![],
        (Some(b), _) => parse_box(b)?,
        (None, _) => return Err(usage(format!("--task {task} needs --task-box"))),
    };
    let place_box = match (&a.place_box, task) {
        (Some(b), "pick-place") => parse_box(b)?,
        (None, "pick-place") => {
            return Err(usage(
                "--task pick-place needs --place-box (the box of place targets)",
            ))
        }
        (Some(_), _) => return Err(usage("--place-box is for --task pick-place")),
        (None, _) => vec![],
    };
    let orientation = crate::cmd::ik::parse_orientation(a.orientation.as_deref(), a.free_axis)?;
    let ik = IkProblem::new(robot, scene, orientation, IkWeights::thesis()).map_err(rob_err)?;
    let urdf = if robotics::robot::BUILTIN_ROBOTS.contains(&a.robot.robot.as_str()) {
        None
    } else {
        Some(
            std::fs::read_to_string(&a.robot.robot)
                .with_context(|| format!("cannot read {}", a.robot.robot))?,
        )
    };
    let mut ik_spec = IkSpec::new(&ik, urdf, a.robot.limits()?, a.robot.tip.clone(), task_box);
    if task == "fixed" {
        ik_spec.task_box = vec![];
    }
    let spec = PlanSpec {
        ik: ik_spec,
        task: task.into(),
        place_box,
        q0,
        q1,
        basis: a.basis,
        steps: a.steps,
    };
    let grid: Vec<usize> = parse_list(&a.grid, "--grid")?;
    let [tn, nn] = <[usize; 2]>::try_from(grid.as_slice())
        .map_err(|_| usage("--grid takes TASK,OTHER node counts, e.g. 20,30"))?;
    if a.seeds > super::ik::MAX_SEEDS {
        return Err(usage(format!(
            "--seeds {} is more than {}: each seed is a numerical-IK solve before the \
             cross; a few hundred cover a task box",
            a.seeds,
            super::ik::MAX_SEEDS
        )));
    }
    let mut cross = CrossParams {
        max_rank: a.max_rank,
        seed: a.seed,
        ..CrossParams::default()
    };
    if let Some(m) = a.max_evals {
        cross.max_evals = m;
    }
    let params = BuildParams::default()
        .transform(super::ik::density_transform(a.beta)?)
        .cross(cross.clone())
        .fine_nodes(None);
    let mut bar = Bar::new(cross.max_sweeps);
    let r = PlanModel::build(spec, tn, nn, params, a.seeds, Some(&mut bar));
    bar.finish();
    let (model, report) = r.map_err(|e| rob_err_as(e, FLAGS))?;
    model
        .save(&a.output)
        .map_err(rob_err)
        .with_context(|| format!("cannot write model '{}'", a.output.display()))?;
    let seconds = start.elapsed().as_secs_f64();
    let ranks = model.model.tt().ranks().to_vec();
    if a.json {
        outln!(
            "{}",
            json!({"output": a.output, "seconds": seconds, "ranks": ranks,
                   "evaluations": report.cross_evals + report.seed_evals,
                   "dims": model.model.function().ndim(), "task": model.spec.task})
        );
    } else {
        outln!("{report}");
        outln!(
            "{} plan model of {} ({} variables{}): ranks up to {}, built in {}; wrote {}",
            model.spec.task,
            model.problem.ik.robot.name,
            model.model.function().ndim(),
            match model.spec.task.as_str() {
                "reach" => format!(", targets in {}", fmt_box(&model.spec.ik.task_box)),
                "pick-place" => format!(
                    ", pick targets in {}, place targets in {}",
                    fmt_box(&model.spec.ik.task_box),
                    fmt_box(&model.spec.place_box)
                ),
                _ => String::new(),
            },
            ranks.iter().max().unwrap_or(&1),
            duration(seconds),
            a.output.display()
        );
    }
    Ok(())
}

fn load(path: &std::path::Path) -> Result<PlanModel> {
    PlanModel::load(path).map_err(|e| match e {
        robotics::Error::Tt(t) => anyhow::Error::new(t)
            .context(format!("cannot load the plan model '{}'", path.display())),
        e => rob_err(e),
    })
}

fn query(a: QueryArgs) -> Result<()> {
    if let Some(out) = &a.output {
        crate::common::check_table_path(out, "--output")?;
    }
    let m = load(&a.model)?;
    let target: Vec<f64> = match &a.target {
        Some(t) => parse_list(t, "--target")?,
        None => vec![],
    };
    if a.keep == 0 {
        return Err(usage("--keep must be at least 1"));
    }
    if a.samples == Some(0) {
        return Err(usage("--samples must be at least 1"));
    }
    let mut qp = QueryParams::default()
        .seed(a.seed)
        .density(a.density.kind())
        .explore_samples(a.explore_samples)
        .local(refine_params(a.refine_iters)?);
    qp.keep = a.keep;
    if a.samples.is_some() || a.alpha.is_some() {
        let alpha = a.alpha.unwrap_or(0.9);
        if !(0.0..1.0).contains(&alpha) {
            return Err(usage(format!("--alpha must be in [0, 1), got {alpha}")));
        }
        qp = qp.search(SearchMethod::Sample {
            alpha,
            samples: a.samples.unwrap_or(100),
            seed: a.seed,
        });
    }
    let (plans, rep) = m.query(&target, &qp).map_err(|e| rob_err_as(e, FLAGS))?;
    let n = m.problem.ik.robot.dof();
    if let (Some(path), Some(best)) = (&a.output, plans.first()) {
        let rows = best.trajectory.len() / n;
        write_table(
            path,
            n,
            &best.trajectory,
            |v| format!("{v:e}"),
            || tensortrain::io::npy::write_npy_f64(path, &[rows, n], &best.trajectory),
        )?;
    }
    if let (Some(path), Some(best)) = (&a.html, plans.first()) {
        let poses: Vec<Vec<f64>> = best.trajectory.chunks(n).map(<[f64]>::to_vec).collect();
        let mut ends: Vec<(String, Option<f64>, Vec<f64>)> = best.x[..m.problem.task.targets() * n]
            .chunks(n)
            .zip(["pick", "place"].iter().chain(std::iter::repeat(&"end")))
            .map(|(q, name)| (name.to_string(), None, q.to_vec()))
            .collect();
        match ends.len() {
            0 => ends.push(("end".into(), None, poses[poses.len() - 1].clone())),
            1 => ends[0].0 = "end".into(),
            _ => {}
        }
        ends.push(("start".into(), None, poses[0].clone()));
        let title = format!(
            "{} plan, {} (cost {})",
            m.problem.ik.robot.name,
            m.problem.task.name(),
            num(best.parts.cost)
        );
        let d = crate::plot::viewer::data(&m.problem.ik, &title, &target, &ends, &poses);
        let written = crate::plot::viewer::write(path, &d)?;
        if !a.json {
            outln!("wrote {}", written.display());
        }
    }
    if let (Some(path), Some(best)) = (&a.plot, plans.first()) {
        let poses: Vec<Vec<f64>> = best.trajectory.chunks(n).map(<[f64]>::to_vec).collect();
        // The decided configurations, then the start.
        let mut ends: Vec<Vec<f64>> = best.x[..m.problem.task.targets() * n]
            .chunks(n)
            .map(<[f64]>::to_vec)
            .collect();
        if ends.is_empty() {
            ends.push(poses[poses.len() - 1].clone());
        }
        ends.push(poses[0].clone());
        let names: &[&str] = match ends.len() {
            3 => &["pick", "place", "start"],
            _ => &["end", "start"],
        };
        let ghosts: Vec<Vec<f64>> = poses.iter().step_by(3).cloned().collect();
        let written = draw(
            &m.problem.ik,
            &target,
            &ends,
            &ghosts,
            Some(("planned motion (grey: poses along it)", names)),
            path,
        )?;
        if !a.json {
            outln!(
                "wrote {}",
                written
                    .iter()
                    .map(|w| w.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }
    if a.json {
        let ps: Vec<_> = plans
            .iter()
            .map(|p| {
                let configs: Vec<&[f64]> =
                    p.x[..m.problem.task.targets() * n].chunks(n).collect();
                json!({"cost": p.parts.cost, "position_error": p.parts.position_error,
                       "configurations": configs,
                       "obstacle": p.parts.obstacle, "control": p.parts.control,
                       "clearance": if p.clearance.is_finite() { json!(p.clearance) } else { json!(null) },
                       "points": p.trajectory.len() / n})
            })
            .collect();
        outln!(
            "{}",
            json!({"plans": ps, "query_seconds": rep.condition_seconds + rep.search_seconds + rep.rescore_seconds,
                   "refine_seconds": rep.refine_seconds, "output": a.output})
        );
        return Ok(());
    }
    outln!(
        "{} plans from {} candidates (refine {}):",
        plans.len(),
        rep.candidates,
        duration(rep.refine_seconds)
    );
    for (i, p) in plans.iter().take(10).enumerate() {
        outln!(
            "  {:>2}. cost {}  position error {} m  obstacle {}  control {}  clearance {}",
            i + 1,
            num(p.parts.cost),
            num(p.parts.position_error),
            num(p.parts.obstacle),
            num(p.parts.control),
            if p.clearance.is_finite() {
                format!("{} m", num(p.clearance))
            } else {
                "-".into()
            }
        );
    }
    if let Some(p) = &a.output {
        outln!("wrote the best trajectory to {}", p.display());
    }
    Ok(())
}

fn eval(a: EvalArgs) -> Result<()> {
    let m = load(&a.model)?;
    let alphas: Vec<f64> = parse_list(&a.alphas, "--alphas")?;
    let samples: Vec<usize> = parse_list(&a.samples, "--samples")?;
    let params = BenchParams {
        cases: a.cases,
        alphas,
        samples,
        refine_best: a.refine_best,
        threshold: Some(a.threshold),
        seed: a.seed,
        local: refine_params(a.refine_iters)?,
        density: a.density.kind(),
    };
    params.validate().map_err(|e| rob_err_as(e, FLAGS))?;
    let targets = if m.problem.task_dims() > 0 {
        Some(plan_targets(&m, a.cases, a.seed)?)
    } else {
        None
    };
    let label = format!(
        "plan {} {}, TTGO samples of {}",
        m.spec.task,
        m.problem.ik.robot.name,
        a.density.formula()
    );
    let start = Instant::now();
    // The solver refines the smoothed cost; results are scored on the exact one.
    let exact = |x: &[f64]| super::ik::exact_cost(&m.problem, x);
    let report = ttgo_bench::run(
        &BenchProblem {
            label: &label,
            model: &m.model,
            cost: &m.problem,
            exact: Some(&exact),
            maximized: false,
            tasks: targets.as_deref(),
        },
        &params,
    )
    .map_err(|e| rob_err_as(e, FLAGS))?;
    if a.json {
        let rows: Vec<_> = report
            .rows
            .iter()
            .map(|r| {
                json!({"method": r.method.name(), "alpha": r.alpha, "samples": r.samples,
                       "success": r.best_success_rate, "c_i": r.mean_initial_cost,
                       "c_f": r.mean_final_cost, "ms_per_query": 1e3 * r.mean_query_seconds})
            })
            .collect();
        outln!(
            "{}",
            json!({"rows": rows, "cases": report.cases, "density": a.density.name(),
                   "seconds": start.elapsed().as_secs_f64()})
        );
    } else {
        outln!("{report}");
    }
    Ok(())
}

/// Test targets of a plan model: reachable targets of the task box (reaching), or a pick
/// target and a place target, each reachable in its box, joined (pick-and-place).
fn plan_targets(m: &PlanModel, cases: usize, seed: u64) -> Result<Vec<Vec<f64>>> {
    let ik = &m.problem.ik;
    let pick = test_targets(ik, &m.spec.ik.task_box, cases, seed, 1000 * cases).map_err(rob_err)?;
    if m.spec.task != "pick-place" {
        return Ok(pick);
    }
    let place = test_targets(
        ik,
        &m.spec.place_box,
        cases,
        seed ^ 0x9e37_79b9_7f4a_7c15,
        1000 * cases,
    )
    .map_err(rob_err)?;
    Ok(pick
        .into_iter()
        .zip(place)
        .map(|(mut p, q)| {
            p.extend(q);
            p
        })
        .collect())
}
