//! `tt ik train`: build the TTGO model of an IK problem over a box of targets and save it
//! (offline).

use super::FLAGS;
use crate::common::domain::parse_list;
use crate::common::error::{rob_err, rob_err_as, usage};
use crate::common::output::{duration, outln};
use crate::common::progress::Bar;
use crate::common::robot::{parse_box, RobotSel};
use crate::common::robot_task::{density_transform, parse_orientation, AxisArg, MAX_SEEDS};
use anyhow::{Context, Result};
use clap::Args;
use robotics::robot::pipeline::{IkGrid, IkModel, IkSpec};
use robotics::robot::{IkProblem, IkWeights, Scene};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;
use tensortrain::cross::CrossParams;
use tensortrain::ttgo::pipeline::BuildParams;

/// Arguments of `tt ik train`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct TrainArgs {
    #[command(flatten)]
    pub robot: RobotSel,
    /// Obstacles: a built-in scene (none, planar-obstacles, panda-shelf) or a JSON file.
    #[arg(long, default_value = "none")]
    pub scene: String,
    /// The box of targets, X0:X1,Y0:Y1,Z0:Z1 (planar arms: X0:X1,Y0:Y1), in metres.
    #[arg(long, allow_hyphen_values = true)]
    pub task_box: String,
    /// Desired tip orientation w,x,y,z (default: free).
    #[arg(long, allow_hyphen_values = true)]
    pub orientation: Option<String>,
    /// Leave the orientation free about this world axis (with --orientation).
    #[arg(long, value_enum, requires = "orientation")]
    pub free_axis: Option<AxisArg>,
    /// Grid nodes per axis, TASK,JOINT: cross works on this grid.
    #[arg(long, default_value = "40,50")]
    pub grid: String,
    /// Nodes per axis after refinement by interpolation (0: keep the grid).
    #[arg(long, default_value_t = 200)]
    pub fine_grid: usize,
    /// Cross: largest rank.
    #[arg(long, default_value_t = 60)]
    pub max_rank: usize,
    /// Cross: evaluation budget.
    #[arg(long)]
    pub max_evals: Option<usize>,
    /// Cross: target relative validation error.
    #[arg(long, default_value_t = 1e-2)]
    pub tol: f64,
    /// The model is P = exp(-beta C^2) (default 4 for 3-D robots, 1 for planar arms; the
    /// thesis's text writes beta = 1). A smaller beta gives a broader density (lower ranks), a
    /// larger one a sharper one. On the Panda in the shelf beta = 4 makes one sample solve
    /// 94-96% of Table 4.1's targets where beta = 1 solves 75-83%; to find every solution
    /// branch of a target (the UR10's eight) beta = 1 is better (docs/ROBOTICS.md).
    #[arg(long)]
    pub beta: Option<f64>,
    /// Weights of position, obstacle and orientation costs (default 1/3 each; planar arms
    /// 0.5, 0.5, 0).
    #[arg(long)]
    pub weights: Option<String>,
    /// Scales beta of position, obstacle and orientation (default 0.05, 0.01, 0.2; planar
    /// arms 0.5, 4, 1).
    #[arg(long)]
    pub betas: Option<String>,
    /// Obstacle margin in metres (default 0.02; planar arms 0.03).
    #[arg(long)]
    pub margin: Option<f64>,
    /// Build hierarchically (thesis 4.5.1): a goal part over target and joints times an
    /// obstacle/orientation part over the joints, instead of one cross of the whole cost
    /// (on the Panda in the shelf the one cross gives the better model, docs/ROBOTICS.md).
    #[arg(long)]
    pub hierarchical: bool,
    /// Start the cross also from numerical-IK solutions at this many random task-grid nodes
    /// (pivots and validation points all over the task box, so that the cross learns the
    /// hard regions too; 0: off; not used by --hierarchical). On the Panda in the shelf 200
    /// seeds cost 2.5 s and raise Table 4.1's success from 83-90% to 95-96% at N >= 100
    /// (docs/ROBOTICS.md).
    #[arg(long, default_value_t = 200)]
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

fn three(s: &Option<String>, flag: &str) -> Result<Option<[f64; 3]>> {
    match s {
        None => Ok(None),
        Some(s) => {
            let v: Vec<f64> = parse_list(s, flag)?;
            <[f64; 3]>::try_from(v.as_slice())
                .map(Some)
                .map_err(|_| usage(format!("{flag} takes three values, got {}", v.len())))
        }
    }
}

/// Runs `tt ik train`.
///
/// # Errors
/// Usage errors for invalid arguments; the build's and the model file's errors.
pub fn run(a: TrainArgs) -> Result<()> {
    crate::common::check_model_path(&a.output, "--output")?;
    let start = Instant::now();
    let robot = a.robot.load()?;
    let scene = Scene::load(&a.scene).map_err(rob_err)?;
    let task_box = parse_box(&a.task_box)?;
    let want = if robot.planar { 2 } else { 3 };
    if task_box.len() != want {
        return Err(usage(format!(
            "--task-box has {} ranges but {} takes {want}-D targets ({})",
            task_box.len(),
            robot.name,
            if want == 2 {
                "X0:X1,Y0:Y1"
            } else {
                "X0:X1,Y0:Y1,Z0:Z1"
            }
        )));
    }
    let orientation = parse_orientation(a.orientation.as_deref(), a.free_axis)?;
    let transform = density_transform(a.beta, &robot)?;
    let mut weights = IkWeights::for_robot(&robot);
    if let Some(w) = three(&a.weights, "--weights")? {
        if w[0].is_nan() || w[0] <= 0.0 {
            return Err(usage(format!(
                "--weights: the position weight (the first) must be positive, or the model \
                 ignores the target; got {}",
                w[0]
            )));
        }
        weights.w = w;
    }
    if let Some(b) = three(&a.betas, "--betas")? {
        weights.beta = b;
    }
    if let Some(m) = a.margin {
        weights.margin = m;
    }
    let grid: Vec<usize> = parse_list(&a.grid, "--grid")?;
    let [task_nodes, joint_nodes] = <[usize; 2]>::try_from(grid.as_slice())
        .map_err(|_| usage("--grid takes TASK,JOINT node counts, e.g. 20,50"))?;
    let urdf = if robotics::robot::BUILTIN_ROBOTS.contains(&a.robot.robot.as_str()) {
        None
    } else {
        Some(
            std::fs::read_to_string(&a.robot.robot)
                .with_context(|| format!("cannot read {}", a.robot.robot))?,
        )
    };
    let problem =
        IkProblem::new(robot, scene, orientation, weights).map_err(|e| rob_err_as(e, FLAGS))?;
    let spec = IkSpec::new(
        &problem,
        urdf,
        a.robot.limits()?,
        a.robot.tip.clone(),
        task_box,
    );
    if !(a.tol.is_finite() && a.tol > 0.0) {
        return Err(usage(format!(
            "--tol must be a positive number, got {}",
            a.tol
        )));
    }
    if a.seeds > MAX_SEEDS {
        return Err(usage(format!(
            "--seeds {} is more than {MAX_SEEDS}: each seed is a numerical-IK solve before the \
             cross; a few hundred cover a task box",
            a.seeds
        )));
    }
    let mut cross = CrossParams {
        tolerance: a.tol,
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
        .fine_nodes((a.fine_grid > 0).then_some(a.fine_grid));
    let mut bar = Bar::new(cross.max_sweeps);
    let r = IkModel::build(
        spec,
        IkGrid {
            task_nodes,
            joint_nodes,
        },
        params,
        a.hierarchical,
        a.seeds,
        Some(&mut bar),
    );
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
                   "model_error": report.model_error, "robot": model.problem.robot.name,
                   "tip": model.problem.robot.tip, "dims": model.model.function().ndim()})
        );
    } else {
        outln!("{report}");
        outln!(
            "IK model of {} (tip {}) over {}: {} axes, ranks up to {}, built in {}; wrote {}",
            model.problem.robot.name,
            model.problem.robot.tip,
            robotics::robot::pipeline::fmt_box(&model.spec.task_box),
            ranks.len() - 1,
            ranks.iter().max().unwrap_or(&1),
            duration(seconds),
            a.output.display()
        );
    }
    Ok(())
}
