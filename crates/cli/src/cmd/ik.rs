//! `tt ik`: inverse kinematics with TTGO (thesis 4.5.1): `train` a model over a task box
//! (offline), `query` it for a target (online), `eval` it on random reachable targets
//! against uniform initialization (Table 4.1's protocol).

use crate::common::domain::parse_list;
use crate::common::error::{rob_err, rob_err_as, usage, Flags};
use crate::common::output::{duration, num, outln};
use crate::common::progress::Bar;
use crate::common::robot::{draw, parse_box, RobotSel};
use anyhow::{Context, Result};
use clap::{Args, Subcommand, ValueEnum};
use robotics::robot::pipeline::{test_targets, IkGrid, IkModel, IkSpec};
use robotics::robot::{IkProblem, IkWeights, Orientation, Scene};
use robotics::ttgo_bench::{self, BenchParams, BenchProblem};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;
use tensortrain::cross::CrossParams;
use tensortrain::ttgo::pipeline::{BuildParams, QueryParams, SearchMethod};

/// Largest `--seeds` of `tt ik train` and `tt plan train`.
pub const MAX_SEEDS: usize = 100_000;

/// The cost-to-density map `P = exp(-beta C^2)` of `--beta` (`tt ik train`, `tt plan
/// train`): a usage error unless beta is a positive number.
pub fn density_transform(beta: f64) -> Result<tensortrain::ttgo::pipeline::Transform> {
    if !(beta.is_finite() && beta > 0.0) {
        return Err(usage(format!(
            "--beta must be a positive number, got {beta}"
        )));
    }
    Ok(tensortrain::ttgo::pipeline::Transform::ExpNegSquared { beta: Some(beta) })
}

/// `tt ik` and its subcommands.
#[derive(Args, Debug)]
pub struct IkArgs {
    #[command(subcommand)]
    pub command: IkCommand,
}

#[derive(Subcommand, Debug)]
pub enum IkCommand {
    /// Build the TTGO model of an IK problem over a box of targets and save it (offline).
    Train(TrainArgs),
    /// Solutions for one target from a trained model: candidates from the model, re-scored
    /// and refined on the true cost, distinct, sorted by cost (online).
    Query(QueryArgs),
    /// Table 4.1's protocol: random reachable targets, TTGO samples for each alpha against
    /// uniform initialization with the same re-scoring and solver.
    Eval(EvalArgs),
}

/// `--density` of queries and evaluations (`tt ik`, `tt plan`): the distribution the
/// prioritized samples are drawn from.
#[derive(Copy, Clone, Debug, Default, ValueEnum)]
pub enum DensityArg {
    /// Pr ∝ P^2, the thesis's Algorithm 4: each draw reads the whole model.
    #[default]
    Squared,
    /// Pr ∝ max(P, 0): a broader distribution whose draws read one r x n matrix and one
    /// r x r slice per axis, so a lone sample of a large model is many times faster.
    Linear,
}

impl DensityArg {
    /// The library's density kind.
    pub fn kind(self) -> tensortrain::sample::DensityKind {
        match self {
            DensityArg::Squared => tensortrain::sample::DensityKind::Squared,
            DensityArg::Linear => tensortrain::sample::DensityKind::Linear,
        }
    }

    /// The sampled distribution, for reports.
    pub fn formula(self) -> &'static str {
        match self {
            DensityArg::Squared => "P^2",
            DensityArg::Linear => "max(P, 0)",
        }
    }

    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            DensityArg::Squared => "squared",
            DensityArg::Linear => "linear",
        }
    }
}

/// `--free-axis`.
#[derive(Copy, Clone, Debug, ValueEnum)]
pub enum AxisArg {
    /// World x.
    X,
    /// World y.
    Y,
    /// World z.
    Z,
}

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
    /// The model is P = exp(-beta C^2) (the thesis: beta = 1); a smaller beta gives a broader
    /// density (lower ranks), a larger one a sharper one. On the Panda in the shelf beta = 4
    /// makes one sample solve 87-97% of Table 4.1's targets instead of 75-83%
    /// (docs/ROBOTICS.md).
    #[arg(long, default_value_t = 1.0)]
    pub beta: f64,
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

/// Candidate generation and refinement of a query.
#[derive(Args, Debug, Clone)]
pub struct SearchArgs {
    /// Sample priority in [0, 1) of prioritized sampling (with --samples).
    #[arg(long)]
    pub alpha: Option<f64>,
    /// Number of prioritized samples (default: top-k search).
    #[arg(long)]
    pub samples: Option<usize>,
    /// Deterministic top-k search with this many candidates (the default, 100).
    #[arg(long, conflicts_with_all = ["alpha", "samples"])]
    pub top_k: Option<usize>,
    /// Do not refine the candidates with the local solver.
    #[arg(long)]
    pub no_refine: bool,
    /// Refine at most this many of the re-scored candidates, the best that lie apart
    /// (at most this many solutions come back). More finds more of a position's solution
    /// branches: on the UR10, 16 found 57% of them, 64 found 82% (docs/ROBOTICS.md).
    #[arg(long, default_value_t = tensortrain::ttgo::pipeline::DEFAULT_KEEP)]
    pub keep: usize,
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
}

impl SearchArgs {
    fn params(&self) -> Result<QueryParams> {
        if self.keep == 0 {
            return Err(usage("--keep must be at least 1"));
        }
        let mut q = QueryParams::default()
            .refine(!self.no_refine)
            .seed(self.seed)
            .density(self.density.kind())
            .explore_samples(self.explore_samples);
        q.keep = self.keep;
        if self.samples.is_some() || self.alpha.is_some() {
            let alpha = self.alpha.unwrap_or(0.9);
            if !(0.0..1.0).contains(&alpha) {
                return Err(usage(format!("--alpha must be in [0, 1), got {alpha}")));
            }
            let samples = self.samples.unwrap_or(100);
            if samples == 0 {
                return Err(usage("--samples must be at least 1"));
            }
            q = q.search(SearchMethod::Sample {
                alpha,
                samples,
                seed: self.seed,
            });
        } else if let Some(k) = self.top_k {
            if k == 0 {
                return Err(usage("--top-k must be at least 1"));
            }
            q = q.search(SearchMethod::TopK {
                k,
                beam: k.max(100),
            });
        }
        Ok(q)
    }
}

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct QueryArgs {
    /// A model from `tt ik train`.
    #[arg(long)]
    pub model: PathBuf,
    /// The target x,y,z (planar arms x,y), in metres.
    #[arg(long, allow_hyphen_values = true)]
    pub target: String,
    #[command(flatten)]
    pub search: SearchArgs,
    /// Answer a target outside the task box from the nearest point of the box (marked as
    /// extrapolated) instead of failing.
    #[arg(long)]
    pub extrapolate: bool,
    /// Draw the solutions with the scene (PATH.svg and PATH.png).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Write an interactive 3-D viewer of the solutions with the scene (PATH.html: one
    /// self-contained file, no network; drag to rotate, wheel to zoom).
    #[arg(long)]
    pub html: Option<PathBuf>,
    /// Print one JSON object as the last stdout line.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// A model from `tt ik train`.
    #[arg(long)]
    pub model: PathBuf,
    /// Number of test targets (planar arms: tips of random collision-free configurations;
    /// 3-D robots: random points of the box at least 8 cm from every obstacle).
    #[arg(long, default_value_t = 100)]
    pub cases: usize,
    /// Sample priorities of the TTGO rows.
    #[arg(long, default_value = "0.9,0.75,0.5,0")]
    pub alphas: String,
    /// Numbers of samples N.
    #[arg(long, default_value = "1,10,100,1000")]
    pub samples: String,
    /// Refine the best this many of the N candidates (the thesis refines the best one).
    #[arg(long, default_value_t = 1)]
    pub refine_best: usize,
    /// Success when the refined cost is at most this (default 0.25, Table 4.1; planar arms
    /// 0.02, the authors' notebook).
    #[arg(long)]
    pub threshold: Option<f64>,
    /// Seed of the targets and samples.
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
    ("tolerance", "--tol"),
    ("fine_nodes", "--fine-grid"),
    ("grid", "--grid"),
    ("cases", "--cases"),
    ("samples", "--samples"),
    ("count", "--samples` or `--explore-samples"),
    ("alphas", "--alphas"),
    ("refine_best", "--refine-best"),
    ("threshold", "--threshold"),
    ("weights", "--weights"),
    ("betas", "--betas"),
    ("margin", "--margin"),
];

/// Runs `tt ik`.
///
/// # Errors
/// The subcommand's.
pub fn run(a: IkArgs) -> Result<()> {
    match a.command {
        IkCommand::Train(a) => train(a),
        IkCommand::Query(a) => query(a),
        IkCommand::Eval(a) => eval(a),
    }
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

/// `--orientation w,x,y,z` (a unit quaternion) with an optional `--free-axis`; none: free.
///
/// # Errors
/// A usage error for a list that is not a unit quaternion.
pub(crate) fn parse_orientation(
    orientation: Option<&str>,
    free_axis: Option<AxisArg>,
) -> Result<Orientation> {
    Ok(match orientation {
        None => Orientation::Free,
        Some(s) => {
            let v: Vec<f64> = parse_list(s, "--orientation")?;
            let q = <[f64; 4]>::try_from(v.as_slice()).map_err(|_| {
                usage(format!(
                    "--orientation takes w,x,y,z, got {} values",
                    v.len()
                ))
            })?;
            let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(n.is_finite() && (n - 1.0).abs() < 1e-3) {
                return Err(usage(format!(
                    "--orientation must be a unit quaternion w,x,y,z, its norm is {n}"
                )));
            }
            let axis = free_axis.map(|ax| match ax {
                AxisArg::X => [1.0, 0.0, 0.0],
                AxisArg::Y => [0.0, 1.0, 0.0],
                AxisArg::Z => [0.0, 0.0, 1.0],
            });
            Orientation::from_quaternion(q, axis)
        }
    })
}

fn train(a: TrainArgs) -> Result<()> {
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
        .transform(density_transform(a.beta)?)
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

fn load(path: &std::path::Path) -> Result<IkModel> {
    IkModel::load(path).map_err(|e| match e {
        robotics::Error::Tt(t) => {
            anyhow::Error::new(t).context(format!("cannot load the IK model '{}'", path.display()))
        }
        e => rob_err(e),
    })
}

fn query(a: QueryArgs) -> Result<()> {
    let m = load(&a.model)?;
    let target: Vec<f64> = parse_list(&a.target, "--target")?;
    let params = a.search.params()?;
    let r = m
        .query(&target, &params, a.extrapolate)
        .map_err(|e| rob_err_as(e, FLAGS))?;
    let rep = &r.report;
    let query_seconds = rep.condition_seconds + rep.search_seconds + rep.rescore_seconds;
    if let Some(p) = &a.html {
        let poses: Vec<(String, Option<f64>, Vec<f64>)> = r
            .solutions
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let label = if i == 0 {
                    "best".to_string()
                } else {
                    format!("#{}", i + 1)
                };
                (label, Some(s.parts.cost), s.q.clone())
            })
            .collect();
        let title = format!(
            "IK {} (tip {}), target {}",
            m.problem.robot.name,
            m.problem.robot.tip,
            target
                .iter()
                .map(|v| num(*v))
                .collect::<Vec<_>>()
                .join(", ")
        );
        let d = crate::plot::viewer::data(&m.problem, &title, &target, &poses, &[]);
        let written = crate::plot::viewer::write(p, &d)?;
        if !a.json {
            outln!("wrote {}", written.display());
        }
    }
    if let Some(p) = &a.plot {
        let qs: Vec<Vec<f64>> = r.solutions.iter().take(8).map(|s| s.q.clone()).collect();
        let written = draw(&m.problem, &target, &qs, &[], None, p)?;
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
        let sols: Vec<_> = r
            .solutions
            .iter()
            .map(|s| {
                json!({"q": s.q, "cost": s.parts.cost, "position_error": s.parts.position_error,
                       "orientation_error": s.parts.orientation_error,
                       "clearance": if s.parts.clearance.is_finite() { json!(s.parts.clearance) } else { json!(null) },
                       "initial_q": s.initial_q, "initial_cost": s.initial_cost})
            })
            .collect();
        outln!(
            "{}",
            json!({"solutions": sols, "query_seconds": query_seconds,
                   "refine_seconds": rep.refine_seconds, "candidates": rep.candidates,
                   "extrapolated": r.extrapolated, "target": target})
        );
        return Ok(());
    }
    if r.extrapolated {
        outln!("warning: the target is outside the task box; the candidates come from the nearest point of the box (extrapolated)");
    }
    outln!(
        "{} solutions for target {:?} from {} candidates: query {} (condition + search + re-score), refine {}",
        r.solutions.len(),
        target,
        rep.candidates,
        duration(query_seconds),
        duration(rep.refine_seconds)
    );
    for (i, s) in r.solutions.iter().enumerate() {
        outln!(
            "  {:>2}. cost {}  position error {} m  orientation error {} rad  clearance {}  q = [{}]",
            i + 1,
            num(s.parts.cost),
            num(s.parts.position_error),
            num(s.parts.orientation_error),
            if s.parts.clearance.is_finite() {
                format!("{} m", num(s.parts.clearance))
            } else {
                "-".into()
            },
            s.q.iter().map(|v| num(*v)).collect::<Vec<_>>().join(", ")
        );
    }
    Ok(())
}

fn eval(a: EvalArgs) -> Result<()> {
    let m = load(&a.model)?;
    let alphas: Vec<f64> = parse_list(&a.alphas, "--alphas")?;
    let samples: Vec<usize> = parse_list(&a.samples, "--samples")?;
    let threshold = a
        .threshold
        .unwrap_or(if m.problem.robot.planar { 0.02 } else { 0.25 });
    let params = BenchParams {
        cases: a.cases,
        alphas,
        samples,
        refine_best: a.refine_best,
        threshold: Some(threshold),
        seed: a.seed,
        local: robotics::robot::pipeline::ik_local_params(),
        density: a.density.kind(),
    };
    params.validate().map_err(|e| rob_err_as(e, FLAGS))?;
    let targets = test_targets(
        &m.problem,
        &m.spec.task_box,
        a.cases,
        a.seed,
        1000 * a.cases,
    )
    .map_err(rob_err)?;
    let label = format!(
        "IK {} (tip {}), TTGO samples of {}",
        m.problem.robot.name,
        m.problem.robot.tip,
        a.density.formula()
    );
    let start = Instant::now();
    // The solver refines the smoothed cost; results are scored on the exact one.
    let exact = |x: &[f64]| exact_cost(&m.problem, x);
    let report = ttgo_bench::run(
        &BenchProblem {
            label: &label,
            model: &m.model,
            cost: &m.problem,
            exact: Some(&exact),
            maximized: false,
            tasks: Some(&targets),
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
                       "success": r.best_success_rate, "refined_success": r.success_rate,
                       "c_i": r.mean_initial_cost, "c_f": r.mean_final_cost,
                       "ms_per_query": 1e3 * r.mean_query_seconds})
            })
            .collect();
        outln!(
            "{}",
            json!({"rows": rows, "cases": report.cases, "threshold": threshold,
                   "density": a.density.name(), "seconds": start.elapsed().as_secs_f64()})
        );
    } else {
        outln!("{report}");
        outln!(
            "(success (best): the best refined solution per target; {})",
            duration(start.elapsed().as_secs_f64())
        );
    }
    Ok(())
}

/// The exact cost at one point (the problems' batch evaluation; their `Objective` is the
/// smoothed cost the local solver refines). A failed evaluation scores infinite.
pub(crate) fn exact_cost(f: &dyn tensortrain::func::BatchFn, x: &[f64]) -> f64 {
    let mut out = [0.0];
    match f.eval_points(x, &mut out) {
        Ok(()) => out[0],
        Err(_) => f64::INFINITY,
    }
}
