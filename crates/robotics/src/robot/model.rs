//! Serial robots: the chain from the root link to a tip link, read from URDF or built in.
//!
//! A [`Robot`] keeps only what kinematics and collision need, in chain order:
//! - `joints[k]`: the k-th moving joint from the root (revolute, continuous or prismatic), with
//!   the fixed transform from the previous moving joint's frame (fixed joints between them
//!   folded in), its unit axis in its own frame and its limits;
//! - `tip_offset`: from the last moving joint's frame to the tip link;
//! - `bodies`: every link that carries collision shapes, with the chain frame it moves with
//!   (0 = the root, k = after joint k) and its shapes in that frame. Links off the chain (the
//!   Panda's fingers) move with their nearest chain ancestor, their own joints held at 0
//!   clamped into the joint's limits.
//!
//! URDF files are parsed by [`urdf_rs`] (the parser the Rust robotics crates `k` and OpenRR
//! use; serde-based, so unknown joint types and malformed XML are errors, not guesses); the
//! tree structure (one root, no loops, parents that exist, a tip on the tree) is checked here.
//! Collision geometry: `sphere` and `box` as they are, `cylinder` as the capsule of the same
//! axis and radius (the Panda's collision model closes each cylinder with spheres of its
//! radius at both ends, so the capsule is the same volume), `capsule` as it is; meshes are
//! skipped and counted in [`Robot::skipped_meshes`].

use super::geometry::Shape;
use super::transform::Iso;
use crate::error::{Error, Result};
use std::collections::HashMap;

/// How a joint moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, within limits.
    Revolute,
    /// Rotation about the axis without limits in the URDF (we use `[-pi, pi]` unless given).
    Continuous,
    /// Translation along the axis.
    Prismatic,
}

/// A moving joint of the chain.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// URDF name.
    pub name: String,
    /// How it moves.
    pub kind: JointKind,
    /// From the previous moving joint's frame (or the root) to this joint's frame at `q = 0`.
    pub origin: Iso<f64>,
    /// Unit axis in the joint's frame.
    pub axis: [f64; 3],
    /// Lower limit (rad or m).
    pub lower: f64,
    /// Upper limit.
    pub upper: f64,
    /// The child link.
    pub child: String,
}

/// A link with collision shapes, attached to a chain frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Link name.
    pub link: String,
    /// The chain frame it moves with: 0 = the root, `k` = after joint `k - 1` (0-based), i.e.
    /// frame `k` is the frame of `joints[k - 1]`.
    pub frame: usize,
    /// From that frame to the link frame.
    pub pose: Iso<f64>,
    /// Collision shapes in the link frame.
    pub shapes: Vec<Shape>,
}

/// A serial chain from the root link to the tip link.
#[derive(Clone, Debug, PartialEq)]
pub struct Robot {
    /// Robot name (the URDF's, or the built-in's).
    pub name: String,
    /// Where it came from: a built-in name or a file path.
    pub source: String,
    /// Root link.
    pub root: String,
    /// Tip link.
    pub tip: String,
    /// Moving joints from the root to the tip.
    pub joints: Vec<Joint>,
    /// From the last moving joint's frame to the tip.
    pub tip_offset: Iso<f64>,
    /// Links with collision shapes.
    pub bodies: Vec<Body>,
    /// Whether the robot moves in the plane `z = 0` (planar arms: targets are `x, y`).
    pub planar: bool,
    /// Mesh collision elements that were skipped.
    pub skipped_meshes: usize,
}

/// Names of the built-in robots.
pub const BUILTIN_ROBOTS: [&str; 8] = [
    "panda", "ur10", "planar2", "planar3", "planar4", "planar5", "planar6", "planar7",
];

const PANDA_URDF: &str = include_str!("../../robots/panda/panda.urdf");
const PANDA_COLLISION_URDF: &str = include_str!("../../robots/panda/panda_collision.urdf");
const UR10_URDF: &str = include_str!("../../robots/ur10/ur10_joint_limited_robot.urdf");

/// Key points per link of the planar arms (the authors' notebook: 10).
pub const PLANAR_KEY_POINTS: usize = 10;

impl Robot {
    /// The number of moving joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Joint limits `(lower, upper)`.
    pub fn limits(&self) -> (Vec<f64>, Vec<f64>) {
        (
            self.joints.iter().map(|j| j.lower).collect(),
            self.joints.iter().map(|j| j.upper).collect(),
        )
    }

    /// A built-in robot (see [`BUILTIN_ROBOTS`]) with its default tip (`None`) or another tip
    /// link.
    ///
    /// - `panda`: Franka Emika Panda, kinematics of `panda.urdf`, collision shapes of
    ///   `panda_collision.urdf`; default tip `panda_hand_tcp` (the point between the fingers).
    /// - `ur10`: UR10 with joints in `[-pi, pi]` (`ur10_joint_limited_robot.urdf`); default tip
    ///   `tool0`; no collision shapes in the file.
    /// - `planarN` (N = 2..7): N revolute joints about `z`, links along `x`, limits
    ///   `+-pi/1.1`; `planar3` has links of 1.4/3 each (reach 1.4, thesis figures 4.3/4.4),
    ///   the others 1/N each (reach 1, the authors' planar script); collision by
    ///   [`PLANAR_KEY_POINTS`] points (spheres of radius 0) evenly along each link; tip `tip`.
    ///
    /// # Errors
    /// [`Error::Robot`] for an unknown name or a tip link that is not on the robot.
    pub fn builtin(name: &str, tip: Option<&str>) -> Result<Robot> {
        match name {
            "panda" => {
                let tip = tip.or(Some("panda_hand_tcp"));
                let mut r = Robot::from_urdf_str(PANDA_URDF, "panda", tip, &HashMap::new())?;
                let col =
                    Robot::from_urdf_str(PANDA_COLLISION_URDF, "panda", tip, &HashMap::new())?;
                r.bodies = col.bodies;
                r.skipped_meshes = col.skipped_meshes;
                Ok(r)
            }
            "ur10" => {
                Robot::from_urdf_str(UR10_URDF, "ur10", tip.or(Some("tool0")), &HashMap::new())
            }
            _ => {
                let n = name
                    .strip_prefix("planar")
                    .and_then(|s| s.parse::<usize>().ok())
                    .filter(|n| (2..=7).contains(n))
                    .ok_or_else(|| {
                        Error::robot(format!(
                            "unknown robot `{name}`: built-in robots are {}; or give a URDF \
                             file (--robot PATH.urdf)",
                            BUILTIN_ROBOTS.join(", ")
                        ))
                    })?;
                if let Some(t) = tip {
                    if t != "tip" {
                        // Its links link0..link{n-1} carry the joints; only the end is a
                        // tip (the message named link0..link{n} and refused link1).
                        return Err(Error::robot(format!(
                            "tip link `{t}` is not a tip of the planar arm `{name}`: its only \
                             tip is its end link `tip` (the links link0..link{} carry the \
                             joints)",
                            n - 1
                        )));
                    }
                }
                let l = if n == 3 { 1.4 / 3.0 } else { 1.0 / n as f64 };
                Ok(Robot::planar(name, &vec![l; n], std::f64::consts::PI / 1.1))
            }
        }
    }

    /// A planar arm: revolute joints about `z` with the given link lengths along `x` and
    /// symmetric limits `+-limit`.
    pub fn planar(name: &str, lengths: &[f64], limit: f64) -> Robot {
        let joints = lengths
            .iter()
            .enumerate()
            .map(|(k, _)| Joint {
                name: format!("joint{k}"),
                kind: JointKind::Revolute,
                origin: Iso {
                    p: [if k == 0 { 0.0 } else { lengths[k - 1] }, 0.0, 0.0],
                    ..Iso::IDENTITY
                },
                axis: [0.0, 0.0, 1.0],
                lower: -limit,
                upper: limit,
                child: format!("link{k}"),
            })
            .collect();
        let bodies = lengths
            .iter()
            .enumerate()
            .map(|(k, &l)| Body {
                link: format!("link{k}"),
                frame: k + 1,
                pose: Iso::IDENTITY,
                shapes: (1..=PLANAR_KEY_POINTS)
                    .map(|i| Shape::Sphere {
                        center: [l * i as f64 / PLANAR_KEY_POINTS as f64, 0.0, 0.0],
                        radius: 0.0,
                    })
                    .collect(),
            })
            .collect();
        Robot {
            name: name.to_string(),
            source: name.to_string(),
            root: "base".into(),
            tip: "tip".into(),
            joints,
            tip_offset: Iso {
                p: [*lengths.last().unwrap_or(&0.0), 0.0, 0.0],
                ..Iso::IDENTITY
            },
            bodies,
            planar: true,
            skipped_meshes: 0,
        }
    }

    /// A built-in name or a URDF path.
    ///
    /// # Errors
    /// As [`Robot::builtin`] and [`Robot::from_urdf_str`]; an unreadable file.
    pub fn load(
        name_or_path: &str,
        tip: Option<&str>,
        limits: &HashMap<String, (f64, f64)>,
    ) -> Result<Robot> {
        if BUILTIN_ROBOTS.contains(&name_or_path) {
            if !limits.is_empty() {
                return Err(Error::robot(
                    "joint limits can only be given for a robot loaded from a URDF file",
                ));
            }
            return Robot::builtin(name_or_path, tip);
        }
        let p = std::path::Path::new(name_or_path);
        if !p.exists() {
            if name_or_path.ends_with(".urdf") {
                return Err(Error::robot(format!(
                    "URDF file {name_or_path} does not exist"
                )));
            }
            return Robot::builtin(name_or_path, tip);
        }
        let text = std::fs::read_to_string(p)
            .map_err(|e| Error::robot(format!("cannot read URDF file {name_or_path}: {e}")))?;
        let mut r = Robot::from_urdf_str(&text, name_or_path, tip, limits)?;
        r.source = name_or_path.to_string();
        Ok(r)
    }

    /// The chain of a URDF description from its root to `tip` (default: the end of the longest
    /// chain of moving joints, the first such leaf in file order). `limits` gives or overrides
    /// joint limits by joint name.
    ///
    /// # Errors
    /// [`Error::Robot`] naming the problem: malformed XML or an unknown joint type, a joint
    /// whose parent or child link is missing, a link with two parents or a loop, no root or
    /// several, a tip link not in the file, an unsupported joint type (floating, planar,
    /// spherical) on the chain, a revolute or prismatic joint without limits (or with
    /// `lower >= upper`) that `limits` does not give, a limit in `limits` for a joint the
    /// file does not have, non-finite values.
    pub fn from_urdf_str(
        text: &str,
        source: &str,
        tip: Option<&str>,
        limits: &HashMap<String, (f64, f64)>,
    ) -> Result<Robot> {
        let urdf = urdf_rs::read_from_string(text)
            .map_err(|e| Error::robot(format!("malformed URDF {source}: {e}")))?;
        let links: HashMap<&str, &urdf_rs::Link> =
            urdf.links.iter().map(|l| (l.name.as_str(), l)).collect();
        // child link -> joint
        let mut parent_of: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
        for j in &urdf.joints {
            for (role, l) in [("parent", &j.parent.link), ("child", &j.child.link)] {
                if !links.contains_key(l.as_str()) {
                    return Err(Error::robot(format!(
                        "URDF {source}: joint `{}` names {role} link `{l}`, which is not \
                         defined (add a <link name=\"{l}\"/>)",
                        j.name
                    )));
                }
            }
            if let Some(other) = parent_of.insert(j.child.link.as_str(), j) {
                return Err(Error::robot(format!(
                    "URDF {source}: link `{}` is the child of two joints (`{}` and `{}`); a \
                     robot description must be a tree",
                    j.child.link, other.name, j.name
                )));
            }
        }
        // A limit for a joint the file does not have is a typo, not a no-op.
        let mut unknown: Vec<&str> = limits
            .keys()
            .map(String::as_str)
            .filter(|n| !urdf.joints.iter().any(|j| j.name == *n))
            .collect();
        if !unknown.is_empty() {
            unknown.sort_unstable();
            let names: Vec<&str> = urdf.joints.iter().map(|j| j.name.as_str()).collect();
            return Err(Error::robot(format!(
                "URDF {source}: joint limits are given for {}, which {} not a joint of the file \
                 (its joints: {})",
                unknown
                    .iter()
                    .map(|n| format!("`{n}`"))
                    .collect::<Vec<_>>()
                    .join(", "),
                if unknown.len() == 1 { "is" } else { "are" },
                names.join(", ")
            )));
        }
        let roots: Vec<&str> = urdf
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|l| !parent_of.contains_key(l))
            .collect();
        let root = match roots.as_slice() {
            [r] => *r,
            [] => {
                return Err(Error::robot(format!(
                    "URDF {source}: every link has a parent joint, so the joints form a loop; \
                     a robot description must be a tree"
                )))
            }
            many => {
                return Err(Error::robot(format!(
                    "URDF {source}: {} links have no parent ({}); a robot description must \
                     have one root link",
                    many.len(),
                    many.join(", ")
                )))
            }
        };
        // Path from a link up to the root (links), with loop detection.
        let path_to_root = |link: &str| -> Result<Vec<&urdf_rs::Joint>> {
            let mut path = Vec::new();
            let mut cur = link;
            while let Some(j) = parent_of.get(cur) {
                path.push(*j);
                if path.len() > urdf.joints.len() {
                    return Err(Error::robot(format!(
                        "URDF {source}: the joints above link `{link}` form a loop"
                    )));
                }
                cur = j.parent.link.as_str();
            }
            path.reverse();
            Ok(path)
        };
        let moving = |j: &urdf_rs::Joint| !matches!(j.joint_type, urdf_rs::JointType::Fixed);
        let tip_name: String = match tip {
            Some(t) => {
                if !links.contains_key(t) {
                    let mut names: Vec<&str> = links.keys().copied().collect();
                    names.sort_unstable();
                    return Err(Error::robot(format!(
                        "tip link `{t}` is not a link of {source}; its links are {}",
                        names.join(", ")
                    )));
                }
                t.to_string()
            }
            None => {
                let mut best: Option<(usize, &str)> = None;
                for l in &urdf.links {
                    let n = path_to_root(&l.name)?.iter().filter(|j| moving(j)).count();
                    if best.is_none_or(|(m, _)| n > m) {
                        best = Some((n, l.name.as_str()));
                    }
                }
                best.map(|b| b.1).unwrap_or(root).to_string()
            }
        };
        let chain = path_to_root(&tip_name)?;
        let iso = |o: &urdf_rs::Pose| -> Result<Iso<f64>> {
            let (xyz, rpy) = (*o.xyz, *o.rpy);
            if xyz.iter().chain(rpy.iter()).all(|v| v.is_finite()) {
                Ok(Iso::from_xyz_rpy(xyz, rpy))
            } else {
                Err(Error::robot(format!(
                    "URDF {source}: a non-finite origin {xyz:?} {rpy:?}"
                )))
            }
        };
        let mut joints = Vec::new();
        let mut acc = Iso::IDENTITY;
        // link name -> (chain frame, pose from that frame)
        let mut frame_of: HashMap<&str, (usize, Iso<f64>)> = HashMap::new();
        frame_of.insert(root, (0, Iso::IDENTITY));
        for j in &chain {
            let origin = iso(&j.origin)?;
            let kind = match j.joint_type {
                urdf_rs::JointType::Fixed => {
                    acc = acc.compose(&origin);
                    frame_of.insert(j.child.link.as_str(), (joints.len(), acc));
                    continue;
                }
                urdf_rs::JointType::Revolute => JointKind::Revolute,
                urdf_rs::JointType::Continuous => JointKind::Continuous,
                urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                ref other => {
                    return Err(Error::robot(format!(
                        "URDF {source}: joint `{}` on the chain to `{tip_name}` is of type \
                         {other:?}, which a serial chain cannot use (revolute, continuous, \
                         prismatic and fixed are supported)",
                        j.name
                    )))
                }
            };
            let axis = *j.axis.xyz;
            let an = axis.iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(an.is_finite() && an > 1e-12) {
                return Err(Error::robot(format!(
                    "URDF {source}: joint `{}` has a zero or non-finite axis {axis:?}",
                    j.name
                )));
            }
            let (lower, upper) = match limits.get(&j.name) {
                Some(&(lo, hi)) => (lo, hi),
                None => match kind {
                    JointKind::Continuous => (-std::f64::consts::PI, std::f64::consts::PI),
                    _ => (j.limit.lower, j.limit.upper),
                },
            };
            if !(lower.is_finite() && upper.is_finite() && lower < upper) {
                return Err(Error::robot(format!(
                    "URDF {source}: joint `{}` has no usable limits (lower {lower}, upper \
                     {upper}; a <limit> element is missing or empty): add lower/upper to its \
                     <limit>, or give them (--joint-limits {}=LO:HI)",
                    j.name, j.name
                )));
            }
            joints.push(Joint {
                name: j.name.clone(),
                kind,
                origin: acc.compose(&origin),
                axis: axis.map(|v| v / an),
                lower,
                upper,
                child: j.child.link.clone(),
            });
            acc = Iso::IDENTITY;
            frame_of.insert(j.child.link.as_str(), (joints.len(), Iso::IDENTITY));
        }
        for name in limits.keys() {
            if !joints.iter().any(|j| &j.name == name) {
                return Err(Error::robot(format!(
                    "limits given for joint `{name}`, which is not a moving joint on the chain \
                     from `{root}` to `{tip_name}`"
                )));
            }
        }
        let tip_offset = acc;
        // Every other link: attached to its nearest chain ancestor.
        let mut bodies = Vec::new();
        let mut skipped = 0;
        for l in &urdf.links {
            let (frame, pose) = match frame_of.get(l.name.as_str()) {
                Some(&f) => f,
                None => {
                    let path = path_to_root(&l.name)?;
                    // The deepest link of the path that is on the chain.
                    let start = path
                        .iter()
                        .rposition(|j| frame_of.contains_key(j.parent.link.as_str()))
                        .unwrap_or(0);
                    let Some(first) = path.get(start) else {
                        continue;
                    };
                    let (frame, mut pose) = frame_of[first.parent.link.as_str()];
                    for j in &path[start..] {
                        pose = pose.compose(&iso(&j.origin)?);
                        if moving(j) {
                            let q = 0f64.clamp(j.limit.lower.min(j.limit.upper), j.limit.upper);
                            let axis = *j.axis.xyz;
                            let an = axis.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-300);
                            let axis = axis.map(|v| v / an);
                            let m = match j.joint_type {
                                urdf_rs::JointType::Prismatic => Iso {
                                    p: axis.map(|a| a * q),
                                    ..Iso::IDENTITY
                                },
                                _ => Iso {
                                    r: super::transform::axis_angle(&axis, q),
                                    p: [0.0; 3],
                                },
                            };
                            pose = pose.compose(&m);
                        }
                    }
                    (frame, pose)
                }
            };
            let mut shapes = Vec::new();
            for c in &l.collision {
                let o = iso(&c.origin)?;
                let s = match &c.geometry {
                    urdf_rs::Geometry::Sphere { radius } => Shape::Sphere {
                        center: o.p,
                        radius: *radius,
                    },
                    urdf_rs::Geometry::Box { size } => Shape::Box {
                        center: o.p,
                        size: **size,
                        rotation: o.r,
                    },
                    urdf_rs::Geometry::Cylinder { radius, length }
                    | urdf_rs::Geometry::Capsule { radius, length } => {
                        let h = 0.5 * length;
                        Shape::Capsule {
                            a: o.apply(&[0.0, 0.0, -h]),
                            b: o.apply(&[0.0, 0.0, h]),
                            radius: *radius,
                        }
                    }
                    urdf_rs::Geometry::Mesh { .. } => {
                        skipped += 1;
                        continue;
                    }
                };
                if let Shape::Sphere { radius, .. } | Shape::Capsule { radius, .. } = &s {
                    if !(radius.is_finite() && *radius >= 0.0) {
                        return Err(Error::robot(format!(
                            "URDF {source}: link `{}` has a collision shape of radius {radius}",
                            l.name
                        )));
                    }
                }
                shapes.push(s);
            }
            if !shapes.is_empty() {
                bodies.push(Body {
                    link: l.name.clone(),
                    frame,
                    pose,
                    shapes,
                });
            }
        }
        if joints.is_empty() {
            return Err(Error::robot(format!(
                "URDF {source}: no moving joint between the root `{root}` and the tip \
                 `{tip_name}`; choose another tip (--tip LINK)"
            )));
        }
        Ok(Robot {
            name: urdf.name.clone(),
            source: source.to_string(),
            root: root.to_string(),
            tip: tip_name,
            joints,
            tip_offset,
            bodies,
            planar: false,
            skipped_meshes: skipped,
        })
    }

    /// The collision spheres of all bodies: `(chain frame, centre in that frame, radius)`
    /// (see [`Shape::spheres`]).
    pub fn collision_spheres(&self) -> Vec<(usize, [f64; 3], f64)> {
        let mut out = Vec::new();
        for b in &self.bodies {
            for s in &b.shapes {
                for (c, r) in s.spheres() {
                    out.push((b.frame, b.pose.apply(&c), r));
                }
            }
        }
        out
    }
}
