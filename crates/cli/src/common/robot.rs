//! What `tt robot`, `tt ik` and `tt plan` share: the robot selection flags and the drawing of
//! robots with their scene.

use super::error::{rob_err, usage};
use crate::plot::{self, Color, Figure, Stroke, PALETTE};
use anyhow::Result;
use clap::Args;
use robotics::robot::transform::Iso;
use robotics::robot::Robot;
use robotics::robot::{IkProblem, Shape};
use std::collections::HashMap;
use std::path::PathBuf;

/// Which robot: shared by `tt robot` and `tt ik train`.
#[derive(Args, Debug, Clone)]
pub struct RobotSel {
    /// A built-in robot (panda, ur10, planar2..planar7) or a URDF file.
    #[arg(long, default_value = "panda")]
    pub robot: String,
    /// Tip link (default: the robot's; for a URDF file the end of its longest chain).
    #[arg(long)]
    pub tip: Option<String>,
    /// Joint limits for a URDF file, NAME=LO:HI, comma-separated (needed for joints whose
    /// URDF has no limits; overrides the file's).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub joint_limits: Vec<String>,
}

impl RobotSel {
    /// The limits as a map, and as a list for model files.
    pub fn limits(&self) -> Result<Vec<(String, f64, f64)>> {
        self.joint_limits
            .iter()
            .map(|s| {
                let bad = || usage(format!("--joint-limits: `{s}` is not NAME=LO:HI"));
                let (name, range) = s.split_once('=').ok_or_else(bad)?;
                let (lo, hi) = range.split_once(':').ok_or_else(bad)?;
                let lo: f64 = lo.trim().parse().map_err(|_| bad())?;
                let hi: f64 = hi.trim().parse().map_err(|_| bad())?;
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(usage(format!(
                        "--joint-limits: `{s}` is empty or inverted; give LO < HI"
                    )));
                }
                Ok((name.trim().to_string(), lo, hi))
            })
            .collect()
    }

    /// Load the robot.
    pub fn load(&self) -> Result<Robot> {
        let limits: HashMap<String, (f64, f64)> = self
            .limits()?
            .into_iter()
            .map(|(n, lo, hi)| (n, (lo, hi)))
            .collect();
        Robot::load(&self.robot, self.tip.as_deref(), &limits).map_err(rob_err)
    }
}

/// Draw the robot at each configuration of `qs` (labelled, the first with its collision
/// spheres; `labels` names them, else "best", "#2", ...) and of `ghosts` (thin grey: the
/// poses along a planned motion) with the scene and the targets (`target` holds them one
/// after another; none if empty): one panel for a planar arm (x-y), three for a 3-D robot (top
/// x-y, side x-z, front y-z), written as PATH.svg and PATH.png.
pub fn draw(
    problem: &IkProblem,
    target: &[f64],
    qs: &[Vec<f64>],
    ghosts: &[Vec<f64>],
    labels: Option<(&str, &[&str])>,
    path: &std::path::Path,
) -> Result<Vec<PathBuf>> {
    let kin = problem.kinematics();
    let views: &[(usize, usize, &str)] = if problem.robot.planar {
        &[(0, 1, "x-y")]
    } else {
        &[
            (0, 1, "top (x-y)"),
            (0, 2, "side (x-z)"),
            (1, 2, "front (y-z)"),
        ]
    };
    let names = ["x (m)", "y (m)", "z (m)"];
    let mut figs = Vec::new();
    for &(u, v, title) in views {
        let mut f = Figure::new(
            &match labels {
                Some((what, _)) => format!("{what}, {title}"),
                None => format!("{} solutions, {title}", qs.len()),
            },
            names[u],
            names[v],
        )
        .size(460.0, 440.0);
        for s in &problem.scene.shapes {
            for (xs, ys) in outline(s, u, v) {
                f.line_styled(&xs, &ys, Stroke::solid(crate::plot::BLACK), "");
            }
        }
        let mut frames: Vec<Iso<f64>> = Vec::new();
        // `target` holds one or more targets (a pick-and-place plan's two) one after another.
        let td = problem.task_dims().max(1);
        let tv = |k: usize| target.get(k).copied().unwrap_or(0.0);
        let origin = kin.tip(qs.first().or(ghosts.first()).map_or(&[][..], |q| &q[..]));
        let (t0, t1) = if target.is_empty() {
            (origin.p[u], origin.p[v])
        } else {
            (tv(u), tv(v))
        };
        let (mut lo, mut hi) = ([t0, t1], [t0, t1]);
        let mut grow = |a: f64, b: f64| {
            lo = [lo[0].min(a), lo[1].min(b)];
            hi = [hi[0].max(a), hi[1].max(b)];
        };
        let tx: Vec<f64> = target.chunks(td).map(|t| t[u]).collect();
        let ty: Vec<f64> = target
            .chunks(td)
            .map(|t| t.get(v).copied().unwrap_or(0.0))
            .collect();
        for (&a, &b) in tx.iter().zip(&ty) {
            grow(a, b);
        }
        for q in ghosts {
            kin.frames_into(q, &mut frames);
            let tip = kin.tip(q);
            let mut pts: Vec<[f64; 3]> = frames.iter().map(|t| t.p).collect();
            pts.push(tip.p);
            let xs: Vec<f64> = pts.iter().map(|p| p[u]).collect();
            let ys: Vec<f64> = pts.iter().map(|p| p[v]).collect();
            for (&a, &b) in xs.iter().zip(&ys) {
                grow(a, b);
            }
            f.line_styled(&xs, &ys, Stroke::solid(Color(190, 190, 190)), "");
        }
        if let Some(q) = qs.first() {
            // The best configuration's collision spheres (the obstacle cost's view of it).
            let mut ws = robotics::robot::FkWorkspace::default();
            kin.eval(q, &mut ws);
            for (c, &(_, _, r)) in ws.centers.iter().zip(kin.spheres()) {
                if r > 0.0 {
                    let (xs, ys) = outline(
                        &Shape::Sphere {
                            center: *c,
                            radius: r,
                        },
                        u,
                        v,
                    )
                    .pop()
                    .unwrap_or_default();
                    f.line_styled(&xs, &ys, Stroke::solid(Color(120, 160, 220)), "");
                }
            }
        }
        for (i, q) in qs.iter().enumerate() {
            kin.frames_into(q, &mut frames);
            let tip = kin.tip(q);
            let mut pts: Vec<[f64; 3]> = frames.iter().map(|t| t.p).collect();
            pts.push(tip.p);
            let xs: Vec<f64> = pts.iter().map(|p| p[u]).collect();
            let ys: Vec<f64> = pts.iter().map(|p| p[v]).collect();
            for (&a, &b) in xs.iter().zip(&ys) {
                grow(a, b);
            }
            let label = match labels.and_then(|(_, names)| names.get(i)) {
                Some(name) => (*name).to_string(),
                None if i == 0 => "best".to_string(),
                None => format!("#{}", i + 1),
            };
            f.line(&xs, &ys, PALETTE[i % PALETTE.len()], &label);
        }
        for s in &problem.scene.shapes {
            for (xs, ys) in outline(s, u, v) {
                for (&a, &b) in xs.iter().zip(&ys) {
                    grow(a, b);
                }
            }
        }
        // Equal scales on both axes, so that discs look round.
        let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-3) * 1.08;
        let (cu, cv) = (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]));
        f = f
            .x_range(cu - 0.5 * span, cu + 0.5 * span)
            .y_range(cv - 0.5 * span, cv + 0.5 * span);
        if !target.is_empty() {
            f.markers(
                &tx,
                &ty,
                crate::plot::MarkerStyle::highlight(
                    crate::plot::Marker::Star,
                    crate::plot::Color(220, 30, 30),
                ),
                if tx.len() > 1 { "targets" } else { "target" },
            );
        }
        figs.push(f);
    }
    plot::save(&figs, figs.len(), path)
}

/// Outlines of a shape projected on axes `(u, v)`: a circle for a sphere, the two side lines
/// and end circles of a capsule, the 12 edges of a box.
pub fn outline(s: &Shape, u: usize, v: usize) -> Vec<(Vec<f64>, Vec<f64>)> {
    let circle = |c: [f64; 3], r: f64| {
        let n = 64;
        let xs = (0..=n)
            .map(|i| c[u] + r * (i as f64 * std::f64::consts::TAU / n as f64).cos())
            .collect();
        let ys = (0..=n)
            .map(|i| c[v] + r * (i as f64 * std::f64::consts::TAU / n as f64).sin())
            .collect();
        (xs, ys)
    };
    match s {
        Shape::Sphere { center, radius } => vec![circle(*center, *radius)],
        Shape::Capsule { a, b, radius } => vec![
            circle(*a, *radius),
            circle(*b, *radius),
            (vec![a[u], b[u]], vec![a[v], b[v]]),
        ],
        Shape::Box {
            center,
            size,
            rotation,
        } => {
            let corner = |i: usize| -> [f64; 3] {
                let l: [f64; 3] = std::array::from_fn(|k| {
                    if (i >> k) & 1 == 1 {
                        0.5 * size[k]
                    } else {
                        -0.5 * size[k]
                    }
                });
                let w = robotics::robot::transform::mat_vec(rotation, &l);
                [center[0] + w[0], center[1] + w[1], center[2] + w[2]]
            };
            let mut out = Vec::new();
            for i in 0..8usize {
                for k in 0..3 {
                    let j = i | (1 << k);
                    if j != i {
                        let (p, q) = (corner(i), corner(j));
                        out.push((vec![p[u], q[u]], vec![p[v], q[v]]));
                    }
                }
            }
            out
        }
    }
}

/// `--task-box X0:X1,Y0:Y1[,Z0:Z1]`: non-empty ranges.
pub fn parse_box(s: &str) -> Result<Vec<(f64, f64)>> {
    s.split(',')
        .map(|r| {
            let bad = || usage(format!("--task-box: `{r}` is not LO:HI"));
            let (lo, hi) = r.split_once(':').ok_or_else(bad)?;
            let lo: f64 = lo.trim().parse().map_err(|_| bad())?;
            let hi: f64 = hi.trim().parse().map_err(|_| bad())?;
            if !(lo.is_finite() && hi.is_finite()) || lo >= hi {
                return Err(usage(format!(
                    "--task-box: `{r}` is empty or inverted; give LO:HI with LO < HI"
                )));
            }
            Ok((lo, hi))
        })
        .collect()
}
