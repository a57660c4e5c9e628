//! Collision geometry: boxes, spheres and capsules, exact signed distances with gradients,
//! and scenes (JSON files and built-in scenes).
//!
//! # Shapes and their JSON form
//!
//! The schema of scene files, of `tt robot scene --json` and of the link shapes of
//! `tt robot info --json` (all lengths in metres, quaternions `[w, x, y, z]`):
//!
//! ```json
//! {"shapes": [
//!   {"kind": "box", "center": [0.6, 0, 0.3], "size": [0.4, 0.8, 0.02], "quaternion": [1, 0, 0, 0]},
//!   {"kind": "sphere", "center": [0.5, 0.5, 0], "radius": 0.25},
//!   {"kind": "capsule", "a": [0, 0, 0], "b": [0, 0, 0.3], "radius": 0.05}
//! ]}
//! ```
//!
//! `size` is the box's full side lengths along its own axes; `quaternion` may be left out
//! (identity). Planar scenes have `z = 0` and are used by the planar arms in the plane `z = 0`
//! (a sphere there is a disc of the same radius).
//!
//! # Distances
//!
//! [`Shape::distance`] is the exact signed distance from a point to the shape's surface
//! (negative inside) with its gradient, the unit direction of steepest increase (where the
//! distance is not differentiable, on the medial set of a box, one of the one-sided gradients).
//! A robot's sphere of radius `r` at `c` is at signed distance `d(c) - r` from a shape. The
//! scene distance is the minimum over its shapes.

use super::transform::{dot, mat_vec, quaternion_of, rotation_of, transpose, Mat3, Vec3};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// One collision shape.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// An oriented box: centre, full side lengths along its axes, rotation (box to world).
    Box {
        /// Centre.
        center: Vec3<f64>,
        /// Full side lengths.
        size: Vec3<f64>,
        /// Rotation from the box's axes to the frame (columns are the box's axes).
        rotation: Mat3<f64>,
    },
    /// A sphere.
    Sphere {
        /// Centre.
        center: Vec3<f64>,
        /// Radius.
        radius: f64,
    },
    /// A capsule: the points within `radius` of the segment `a`-`b`.
    Capsule {
        /// One end of the axis.
        a: Vec3<f64>,
        /// The other end.
        b: Vec3<f64>,
        /// Radius.
        radius: f64,
    },
}

/// The JSON form of a shape (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum ShapeJson {
    /// A box.
    Box {
        /// Centre.
        center: [f64; 3],
        /// Full side lengths.
        size: [f64; 3],
        /// Orientation `[w, x, y, z]` (default identity).
        #[serde(default = "identity_quaternion")]
        quaternion: [f64; 4],
    },
    /// A sphere.
    Sphere {
        /// Centre.
        center: [f64; 3],
        /// Radius.
        radius: f64,
    },
    /// A capsule.
    Capsule {
        /// One end of the axis.
        a: [f64; 3],
        /// The other end.
        b: [f64; 3],
        /// Radius.
        radius: f64,
    },
}

fn identity_quaternion() -> [f64; 4] {
    [1.0, 0.0, 0.0, 0.0]
}

impl Shape {
    /// The shape from its JSON form, checked (finite values, positive sizes and radii, a
    /// non-zero quaternion). `what` names the shape in errors ("scene shape 3").
    ///
    /// # Errors
    /// [`Error::Robot`] naming the shape and the bad field.
    pub fn from_json(j: &ShapeJson, what: &str) -> Result<Shape> {
        let finite = |name: &str, v: &[f64]| -> Result<()> {
            if v.iter().all(|x| x.is_finite()) {
                Ok(())
            } else {
                Err(Error::robot(format!(
                    "{what}: `{name}` has a non-finite value {v:?}"
                )))
            }
        };
        let positive = |name: &str, v: f64| -> Result<()> {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(Error::robot(format!(
                    "{what}: `{name}` must be positive and finite, got {v}"
                )))
            }
        };
        Ok(match j {
            ShapeJson::Box {
                center,
                size,
                quaternion,
            } => {
                finite("center", center)?;
                finite("quaternion", quaternion)?;
                for &s in size {
                    positive("size", s)?;
                }
                let n = quaternion.iter().map(|v| v * v).sum::<f64>().sqrt();
                if n < 1e-9 {
                    return Err(Error::robot(format!(
                        "{what}: `quaternion` is zero; give [w, x, y, z] of unit norm"
                    )));
                }
                Shape::Box {
                    center: *center,
                    size: *size,
                    rotation: rotation_of(quaternion),
                }
            }
            ShapeJson::Sphere { center, radius } => {
                finite("center", center)?;
                positive("radius", *radius)?;
                Shape::Sphere {
                    center: *center,
                    radius: *radius,
                }
            }
            ShapeJson::Capsule { a, b, radius } => {
                finite("a", a)?;
                finite("b", b)?;
                positive("radius", *radius)?;
                Shape::Capsule {
                    a: *a,
                    b: *b,
                    radius: *radius,
                }
            }
        })
    }

    /// The JSON form.
    pub fn to_json(&self) -> ShapeJson {
        match self {
            Shape::Box {
                center,
                size,
                rotation,
            } => ShapeJson::Box {
                center: *center,
                size: *size,
                quaternion: quaternion_of(rotation),
            },
            Shape::Sphere { center, radius } => ShapeJson::Sphere {
                center: *center,
                radius: *radius,
            },
            Shape::Capsule { a, b, radius } => ShapeJson::Capsule {
                a: *a,
                b: *b,
                radius: *radius,
            },
        }
    }

    /// The shape moved by `t` (from its frame to the parent frame).
    pub fn transformed(&self, t: &super::transform::Iso<f64>) -> Shape {
        match self {
            Shape::Box {
                center,
                size,
                rotation,
            } => Shape::Box {
                center: t.apply(center),
                size: *size,
                rotation: super::transform::mat_mul(&t.r, rotation),
            },
            Shape::Sphere { center, radius } => Shape::Sphere {
                center: t.apply(center),
                radius: *radius,
            },
            Shape::Capsule { a, b, radius } => Shape::Capsule {
                a: t.apply(a),
                b: t.apply(b),
                radius: *radius,
            },
        }
    }

    /// The signed distance of [`Shape::distance`] without its gradient (the same value to
    /// the last bit: the same operations in the same order), for costs evaluated without
    /// derivatives, where the distance is most of the time of a planning cost.
    pub fn signed_distance(&self, x: &Vec3<f64>) -> f64 {
        match self {
            Shape::Sphere { center, radius } => norm(&sub(x, center)) - radius,
            Shape::Capsule { .. } => self.distance(x).0,
            Shape::Box {
                center,
                size,
                rotation,
            } => {
                let v = sub(x, center);
                // local = R^T v, written out (the same sums as `mat_vec(&transpose(R), v)`).
                let local: Vec3<f64> = std::array::from_fn(|i| {
                    rotation[0][i] * v[0] + rotation[1][i] * v[1] + rotation[2][i] * v[2]
                });
                let q: Vec3<f64> = std::array::from_fn(|i| local[i].abs() - 0.5 * size[i]);
                let outside: Vec3<f64> = q.map(|v| v.max(0.0));
                let no = norm(&outside);
                if no > 0.0 {
                    no
                } else {
                    q[0].max(q[1]).max(q[2])
                }
            }
        }
    }

    /// Signed distance from `x` to the surface (negative inside) and its gradient in `x`.
    pub fn distance(&self, x: &Vec3<f64>) -> (f64, Vec3<f64>) {
        match self {
            Shape::Sphere { center, radius } => {
                let v = sub(x, center);
                let n = norm(&v);
                if n > 0.0 {
                    (n - radius, v.map(|c| c / n))
                } else {
                    (-radius, [0.0, 0.0, 1.0])
                }
            }
            Shape::Capsule { a, b, radius } => {
                let ab = sub(b, a);
                let l2 = dot(&ab, &ab);
                let t = if l2 > 0.0 {
                    (dot(&sub(x, a), &ab) / l2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let c = [a[0] + t * ab[0], a[1] + t * ab[1], a[2] + t * ab[2]];
                let v = sub(x, &c);
                let n = norm(&v);
                if n > 0.0 {
                    (n - radius, v.map(|c| c / n))
                } else {
                    (-radius, perpendicular(&ab))
                }
            }
            Shape::Box {
                center,
                size,
                rotation,
            } => {
                // In the box frame: q = |local| - half; outside, the distance to the nearest
                // point; inside, minus the distance to the nearest face.
                let local = mat_vec(&transpose(rotation), &sub(x, center));
                let half = size.map(|s| 0.5 * s);
                let q: Vec3<f64> = std::array::from_fn(|i| local[i].abs() - half[i]);
                let sign: Vec3<f64> = local.map(|v| if v < 0.0 { -1.0 } else { 1.0 });
                let outside: Vec3<f64> = q.map(|v| v.max(0.0));
                let no = norm(&outside);
                let g_local: Vec3<f64> = if no > 0.0 {
                    std::array::from_fn(|i| sign[i] * outside[i] / no)
                } else {
                    let k = (0..3).max_by(|&i, &j| q[i].total_cmp(&q[j])).unwrap_or(0);
                    let mut g = [0.0; 3];
                    g[k] = sign[k];
                    g
                };
                let d = if no > 0.0 {
                    no
                } else {
                    q[0].max(q[1]).max(q[2])
                };
                (d, mat_vec(rotation, &g_local))
            }
        }
    }

    /// Spheres `(centre, radius)` whose union covers the shape: the sphere itself; a capsule
    /// as spheres of its radius along its axis, at most `radius / 2` apart (their union lies
    /// within `0.032 radius` of the capsule's surface); a box as a grid of spheres, each the
    /// circumscribed sphere of a cell of side at most the box's smallest side.
    pub fn spheres(&self) -> Vec<(Vec3<f64>, f64)> {
        match self {
            Shape::Sphere { center, radius } => vec![(*center, *radius)],
            Shape::Capsule { a, b, radius } => {
                let ab = sub(b, a);
                let l = norm(&ab);
                let n = ((l / (0.5 * radius)).ceil() as usize).max(1);
                (0..=n)
                    .map(|i| {
                        let t = i as f64 / n as f64;
                        (
                            [a[0] + t * ab[0], a[1] + t * ab[1], a[2] + t * ab[2]],
                            *radius,
                        )
                    })
                    .collect()
            }
            Shape::Box {
                center,
                size,
                rotation,
            } => {
                let side = size[0].min(size[1]).min(size[2]);
                let counts = size.map(|s| ((s / side).ceil() as usize).clamp(1, 64));
                let cell: Vec3<f64> = std::array::from_fn(|i| size[i] / counts[i] as f64);
                let r = 0.5 * norm(&cell);
                let mut out = Vec::new();
                for i in 0..counts[0] {
                    for j in 0..counts[1] {
                        for k in 0..counts[2] {
                            let idx = [i, j, k];
                            let local: Vec3<f64> = std::array::from_fn(|a| {
                                -0.5 * size[a] + (idx[a] as f64 + 0.5) * cell[a]
                            });
                            let w = mat_vec(rotation, &local);
                            out.push(([center[0] + w[0], center[1] + w[1], center[2] + w[2]], r));
                        }
                    }
                }
                out
            }
        }
    }

    /// A sphere `(centre, radius)` that contains the shape.
    pub fn bounding_sphere(&self) -> ([f64; 3], f64) {
        match self {
            Shape::Sphere { center, radius } => (*center, *radius),
            Shape::Capsule { a, b, radius } => {
                let m = [
                    0.5 * (a[0] + b[0]),
                    0.5 * (a[1] + b[1]),
                    0.5 * (a[2] + b[2]),
                ];
                (m, 0.5 * norm(&sub(b, a)) + radius)
            }
            Shape::Box { center, size, .. } => (*center, 0.5 * norm(size)),
        }
    }

    /// Whether the shape lies in the plane `z = 0` (centres and ends at `z = 0`).
    pub fn is_planar(&self) -> bool {
        match self {
            Shape::Box { center, .. } | Shape::Sphere { center, .. } => center[2] == 0.0,
            Shape::Capsule { a, b, .. } => a[2] == 0.0 && b[2] == 0.0,
        }
    }
}

fn sub(a: &Vec3<f64>, b: &Vec3<f64>) -> Vec3<f64> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(v: &Vec3<f64>) -> f64 {
    dot(v, v).sqrt()
}

/// A unit vector perpendicular to `v` (any, if `v` is zero).
fn perpendicular(v: &Vec3<f64>) -> Vec3<f64> {
    let t = if v[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let c = super::transform::cross(v, &t);
    let n = norm(&c);
    if n > 0.0 {
        c.map(|x| x / n)
    } else {
        [0.0, 0.0, 1.0]
    }
}

/// A scene: obstacles in the robot's root frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    /// A name for reports ("panda-shelf", or the file's path).
    pub name: String,
    /// The obstacles.
    pub shapes: Vec<Shape>,
}

/// The JSON form of a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneJson {
    /// The obstacles.
    pub shapes: Vec<ShapeJson>,
}

/// Names of the built-in scenes.
pub const BUILTIN_SCENES: [&str; 3] = ["none", "planar-obstacles", "panda-shelf"];

impl Scene {
    /// A built-in scene by name (see [`BUILTIN_SCENES`] and the geometry in the docs).
    ///
    /// - `none`: no obstacles.
    /// - `planar-obstacles`: the obstacle field of thesis figure 4.3, discs (spheres at
    ///   `z = 0`) with centres (0.5, 0.5), (-0.35, 0), (-0.25, 0.75), (0, -0.75) and radii
    ///   0.25, 0.15, 0.25, 0.3.
    /// - `panda-shelf`: for the Panda at the origin, a table (top at `z = 0`), a shelf in front
    ///   of the robot with two columns of three compartments (inner width 0.38 m, height
    ///   0.28 m, depth 0.43 m, open towards the robot at `x = 0.40`), and a box on the table at
    ///   the robot's left. Dimensions are ours (the thesis gives none); see [`Scene::to_json`]
    ///   for the exact boxes.
    ///
    /// # Errors
    /// [`Error::Robot`] listing the names for an unknown name.
    pub fn builtin(name: &str) -> Result<Scene> {
        let shapes = match name {
            "none" => vec![],
            "planar-obstacles" => [
                ([0.5, 0.5], 0.25),
                ([-0.35, 0.0], 0.15),
                ([-0.25, 0.75], 0.25),
                ([0.0, -0.75], 0.3),
            ]
            .iter()
            .map(|&(c, r)| Shape::Sphere {
                center: [c[0], c[1], 0.0],
                radius: r,
            })
            .collect(),
            "panda-shelf" => {
                let b = |c: [f64; 3], s: [f64; 3]| Shape::Box {
                    center: c,
                    size: s,
                    rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                };
                // Shelf: x in [0.40, 0.85], y in [-0.40, 0.40], boards at z = 0.0, 0.30, 0.60,
                // 0.90 (2 cm thick), sides, a middle divider and a back panel.
                let (x0, x1) = (0.40, 0.85);
                let (xc, depth) = (0.5 * (x0 + x1), x1 - x0);
                let mut v = vec![
                    // table: top at z = 0
                    b([0.35, 0.0, -0.025], [1.5, 1.6, 0.05]),
                    // box on the table, robot's left
                    b([0.0, 0.55, 0.1], [0.3, 0.3, 0.2]),
                    // back panel
                    b([x1 + 0.01, 0.0, 0.46], [0.02, 0.82, 0.92]),
                    // sides
                    b([xc, -0.40, 0.46], [depth, 0.02, 0.92]),
                    b([xc, 0.40, 0.46], [depth, 0.02, 0.92]),
                    // middle divider
                    b([xc, 0.0, 0.46], [depth, 0.02, 0.92]),
                ];
                for z in [0.01, 0.30, 0.60, 0.91] {
                    v.push(b([xc, 0.0, z], [depth, 0.82, 0.02]));
                }
                v
            }
            _ => {
                return Err(Error::robot(format!(
                    "unknown scene `{name}`: built-in scenes are {}; or give a JSON scene file",
                    BUILTIN_SCENES.join(", ")
                )))
            }
        };
        Ok(Scene {
            name: name.to_string(),
            shapes,
        })
    }

    /// A scene from its JSON text (see the module docs).
    ///
    /// # Errors
    /// [`Error::Robot`] for malformed JSON, unknown shape kinds or fields, and bad values
    /// (negative sizes, non-finite numbers), naming the shape.
    pub fn from_json_str(text: &str, name: &str) -> Result<Scene> {
        let j: SceneJson = serde_json::from_str(text).map_err(|e| {
            Error::robot(format!(
                "scene {name}: {e} (expected {{\"shapes\": [{{\"kind\": \"box\"|\"sphere\"|\"capsule\", ...}}]}})"
            ))
        })?;
        let shapes = j
            .shapes
            .iter()
            .enumerate()
            .map(|(i, s)| Shape::from_json(s, &format!("scene {name}, shape {i}")))
            .collect::<Result<Vec<_>>>()?;
        Ok(Scene {
            name: name.to_string(),
            shapes,
        })
    }

    /// A built-in scene's name or a JSON file's path.
    ///
    /// # Errors
    /// As [`Scene::builtin`] and [`Scene::from_json_str`]; an unreadable file.
    pub fn load(name_or_path: &str) -> Result<Scene> {
        if BUILTIN_SCENES.contains(&name_or_path) {
            return Scene::builtin(name_or_path);
        }
        let p = std::path::Path::new(name_or_path);
        if !p.exists() {
            return Scene::builtin(name_or_path);
        }
        let text = std::fs::read_to_string(p)
            .map_err(|e| Error::robot(format!("cannot read scene file {name_or_path}: {e}")))?;
        Scene::from_json_str(&text, name_or_path)
    }

    /// The JSON form.
    pub fn to_json(&self) -> SceneJson {
        SceneJson {
            shapes: self.shapes.iter().map(Shape::to_json).collect(),
        }
    }

    /// Signed distance from `x` to the nearest obstacle (`+inf` without obstacles) and its
    /// gradient.
    pub fn distance(&self, x: &Vec3<f64>) -> (f64, Vec3<f64>) {
        let mut best = (f64::INFINITY, [0.0; 3]);
        for s in &self.shapes {
            let d = s.distance(x);
            if d.0 < best.0 {
                best = d;
            }
        }
        best
    }
}
