//! `tt robot`: inspect robots and scenes: `info` (joints, limits, links, collision shapes),
//! `fk` (the tip pose of a configuration), `scene` (a scene's shapes).

use crate::common::domain::parse_list;
use crate::common::error::{rob_err, usage};
use crate::common::output::{num, outln};
use crate::common::robot::RobotSel;
use anyhow::Result;
use clap::{Args, Subcommand};
use robotics::robot::transform::quaternion_of;
use robotics::robot::{Kinematics, Scene};
use serde_json::json;

/// `tt robot` and its subcommands.
#[derive(Args, Debug)]
pub struct RobotArgs {
    #[command(subcommand)]
    pub command: RobotCommand,
}

#[derive(Subcommand, Debug)]
pub enum RobotCommand {
    /// Joints, limits, links and collision shapes of a robot (--json: shapes per link in
    /// link frames, the scene schema).
    Info(InfoArgs),
    /// The tip pose of a joint configuration.
    Fk(FkArgs),
    /// The shapes of a built-in scene or a scene file (--json: the scene file schema).
    Scene(SceneArgs),
}

#[derive(Args, Debug)]
pub struct InfoArgs {
    #[command(flatten)]
    pub robot: RobotSel,
    /// Print one JSON object as the last stdout line.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct FkArgs {
    #[command(flatten)]
    pub robot: RobotSel,
    /// Joint values q1,...,qn (rad, or m for prismatic joints).
    #[arg(long, allow_hyphen_values = true)]
    pub q: String,
    /// Print one JSON object as the last stdout line.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct SceneArgs {
    /// A built-in scene (none, planar-obstacles, panda-shelf) or a JSON scene file.
    #[arg(long, default_value = "panda-shelf")]
    pub scene: String,
    /// Print the scene as one JSON object on the last stdout line.
    #[arg(long)]
    pub json: bool,
}

/// Runs `tt robot`.
///
/// # Errors
/// The subcommand's.
pub fn run(a: RobotArgs) -> Result<()> {
    match a.command {
        RobotCommand::Info(a) => info(a),
        RobotCommand::Fk(a) => fk(a),
        RobotCommand::Scene(a) => scene(a),
    }
}

fn info(a: InfoArgs) -> Result<()> {
    let r = a.robot.load()?;
    if a.json {
        let joints: Vec<_> = r
            .joints
            .iter()
            .map(|j| {
                json!({"name": j.name, "type": format!("{:?}", j.kind).to_lowercase(),
                       "lower": j.lower, "upper": j.upper, "child": j.child})
            })
            .collect();
        let links: Vec<_> = r
            .bodies
            .iter()
            .map(|b| {
                let shapes: Vec<_> = b.shapes.iter().map(|s| s.to_json()).collect();
                json!({"name": b.link, "shapes": shapes})
            })
            .collect();
        outln!(
            "{}",
            json!({"name": r.name, "source": r.source, "root": r.root, "tip": r.tip,
                   "dof": r.dof(), "planar": r.planar, "joints": joints, "links": links,
                   "skipped_meshes": r.skipped_meshes})
        );
        return Ok(());
    }
    outln!(
        "{} ({}): {} joints from `{}` to the tip `{}`{}",
        r.name,
        r.source,
        r.dof(),
        r.root,
        r.tip,
        if r.planar {
            ", planar (targets x,y)"
        } else {
            ""
        }
    );
    for (k, j) in r.joints.iter().enumerate() {
        outln!(
            "  q{} {:<24} {:<10} [{}, {}]  -> {}",
            k + 1,
            j.name,
            format!("{:?}", j.kind).to_lowercase(),
            num(j.lower),
            num(j.upper),
            j.child
        );
    }
    let spheres = Kinematics::new(&r).spheres().len();
    outln!(
        "collision: {} links with {} shapes ({} spheres for the obstacle cost){}",
        r.bodies.len(),
        r.bodies.iter().map(|b| b.shapes.len()).sum::<usize>(),
        spheres,
        if r.skipped_meshes > 0 {
            format!("; {} mesh elements skipped", r.skipped_meshes)
        } else {
            String::new()
        }
    );
    for b in &r.bodies {
        outln!("  {:<24} {} shapes", b.link, b.shapes.len());
    }
    Ok(())
}

fn fk(a: FkArgs) -> Result<()> {
    let r = a.robot.load()?;
    let q: Vec<f64> = parse_list(&a.q, "--q")?;
    if q.len() != r.dof() {
        return Err(usage(format!(
            "--q has {} values but {} has {} joints ({})",
            q.len(),
            r.name,
            r.dof(),
            r.joints
                .iter()
                .map(|j| j.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    for (v, j) in q.iter().zip(&r.joints) {
        if !v.is_finite() {
            return Err(usage(format!("--q: joint {} is {v}", j.name)));
        }
    }
    let outside: Vec<String> = q
        .iter()
        .zip(&r.joints)
        .filter(|(v, j)| **v < j.lower || **v > j.upper)
        .map(|(v, j)| format!("{} = {v:?} outside [{}, {}]", j.name, j.lower, j.upper))
        .collect();
    let t = Kinematics::new(&r).tip(&q);
    let quat = quaternion_of(&t.r);
    if a.json {
        outln!(
            "{}",
            json!({"position": t.p, "quaternion": quat, "rotation": t.r, "tip": r.tip,
                   "outside_limits": outside})
        );
        return Ok(());
    }
    for o in &outside {
        eprintln!("warning: {o}");
    }
    outln!("tip `{}` of {}:", r.tip, r.name);
    outln!(
        "  position   [{}, {}, {}] m",
        num(t.p[0]),
        num(t.p[1]),
        num(t.p[2])
    );
    outln!(
        "  quaternion [{}, {}, {}, {}] (w, x, y, z)",
        num(quat[0]),
        num(quat[1]),
        num(quat[2]),
        num(quat[3])
    );
    for row in &t.r {
        outln!(
            "  rotation   [{}, {}, {}]",
            num(row[0]),
            num(row[1]),
            num(row[2])
        );
    }
    Ok(())
}

fn scene(a: SceneArgs) -> Result<()> {
    let s = Scene::load(&a.scene).map_err(rob_err)?;
    if a.json {
        outln!(
            "{}",
            serde_json::to_string(&s.to_json()).map_err(anyhow::Error::new)?
        );
        return Ok(());
    }
    outln!("scene {}: {} shapes", s.name, s.shapes.len());
    for (i, sh) in s.shapes.iter().enumerate() {
        outln!(
            "  {i}: {}",
            serde_json::to_string(&sh.to_json()).map_err(anyhow::Error::new)?
        );
    }
    Ok(())
}
