//! `tt plan train`: build the TTGO model of a planning problem (reach, pick-place or fixed
//! ends) and save it (offline).

use super::FLAGS;
use crate::common::domain::parse_list;
use crate::common::error::{rob_err, rob_err_as, usage};
use crate::common::output::{duration, outln};
use crate::common::progress::Bar;
use crate::common::robot::{parse_box, RobotSel};
use crate::common::robot_task::{density_transform, parse_orientation, AxisArg, MAX_SEEDS};
use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use robotics::robot::pipeline::{fmt_box, IkSpec};
use robotics::robot::plan::{PlanModel, PlanSpec};
use robotics::robot::{IkProblem, IkWeights, Scene};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;
use tensortrain::cross::CrossParams;
use tensortrain::ttgo::pipeline::BuildParams;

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

/// Arguments of `tt plan train`.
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
    pub free_axis: Option<AxisArg>,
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
    /// The model is P = exp(-beta C^2) (default 4 for 3-D robots, 1 for planar arms; the
    /// thesis's text writes beta = 1). A larger beta gives a sharper density: on the Panda
    /// beta = 4 lifted Table 4.3's pick-and-place success above the thesis's in 47 of 48
    /// cells over three builds, against 26 of 32 with beta = 1 (docs/ROBOTICS.md).
    #[arg(long)]
    pub beta: Option<f64>,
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

/// Runs `tt plan train`.
///
/// # Errors
/// Usage errors for invalid arguments; the build's and the model file's errors.
pub fn run(a: TrainArgs) -> Result<()> {
    crate::common::check_model_path(&a.output, "--output")?;
    let start = Instant::now();
    let robot = a.robot.load()?;
    let n = robot.dof();
    let transform = density_transform(a.beta, &robot)?;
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
    let orientation = parse_orientation(a.orientation.as_deref(), a.free_axis)?;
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
    if a.seeds > MAX_SEEDS {
        return Err(usage(format!(
            "--seeds {} is more than {}: each seed is a numerical-IK solve before the \
             cross; a few hundred cover a task box",
            a.seeds, MAX_SEEDS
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
        .transform(transform)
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
