//! Forward kinematics: all chain frames, the tip pose and the collision spheres, generic over
//! [`Real`] (values with `f64`, derivatives with [`tensortrain::autodiff::Dual`]), plus the
//! analytic geometric Jacobian used by the costs' gradients.
//!
//! Frame `k` (`k = 1..=n`) is the frame of joint `k - 1` after its motion:
//! `T_k = T_{k-1} * origin_{k-1} * M(q_{k-1})`, `T_0 = I` (the root), with `M` the rotation
//! about the joint's axis (revolute, continuous) or the translation along it (prismatic).
//! The tip is `T_n * tip_offset`.
//!
//! Analytic derivatives: with `z_k` the world axis and `o_k` the world origin of joint `k`, a
//! point `c` carried by frame `f` moves as `dc/dq_k = z_k x (c - o_k)` (revolute) or `z_k`
//! (prismatic) for `k < f`, and 0 otherwise; the tip rotation as `dR/dq_k = [z_k]x R`
//! (revolute). So the gradient of a sum of point costs `sum_s phi_s(c_s)` is, joint by joint
//! from the tip down, `z_k . (M_k - o_k x F_k)` with `F_k = sum grad phi_s` and
//! `M_k = sum c_s x grad phi_s` over the points beyond joint `k`: one pass, O(n + points),
//! instead of `n` dual passes.

use super::model::{JointKind, Robot};
use super::transform::{axis_angle, cross, Iso, Vec3};
use tensortrain::autodiff::Real;

/// The chain in the form forward kinematics reads (no names, no strings).
#[derive(Clone, Debug)]
pub struct Kinematics {
    origins: Vec<Iso<f64>>,
    axes: Vec<[f64; 3]>,
    prismatic: Vec<bool>,
    tip_offset: Iso<f64>,
    /// Collision spheres `(frame, centre in frame, radius)`, sorted by frame, without the
    /// ones no joint moves (see [`Kinematics::new`]).
    spheres: Vec<(usize, [f64; 3], f64)>,
    /// The spheres of each frame with a sphere that bounds them all.
    groups: Vec<SphereGroup>,
}

/// The collision spheres carried by one frame, with a bounding sphere (for culling).
#[derive(Clone, Debug)]
pub struct SphereGroup {
    /// The frame.
    pub frame: usize,
    /// Centre of the bounding sphere in the frame.
    pub center: [f64; 3],
    /// Its radius (it contains every sphere of the group).
    pub radius: f64,
    /// The group's spheres in [`Kinematics::spheres`].
    pub range: std::ops::Range<usize>,
}

/// Reusable buffers of one forward-kinematics evaluation.
#[derive(Clone, Debug, Default)]
pub struct FkWorkspace {
    /// World frames `T_0..=T_n`.
    pub frames: Vec<Iso<f64>>,
    /// World centres of the collision spheres (in [`Kinematics::spheres`] order).
    pub centers: Vec<[f64; 3]>,
    /// The tip pose.
    pub tip: Option<Iso<f64>>,
}

impl Kinematics {
    /// The kinematics of `robot`. The collision spheres that no joint can move are left out
    /// of [`Kinematics::spheres`]: those of the root link, and those of the first moving
    /// link centred on the first joint's axis (when it is revolute): their contacts are the
    /// same in every configuration, typically where the robot is mounted (the Panda's base
    /// spheres reach 3 cm below its mounting plane).
    pub fn new(robot: &Robot) -> Self {
        let mut spheres = robot.collision_spheres();
        spheres.sort_by_key(|s| s.0);
        // Spheres that no joint moves cannot change their contacts: those of the root, and
        // those of frame 1 centred on the first joint's axis when it is revolute (the
        // Panda's base column). They are where the robot is mounted, so they are left out.
        let first = robot.joints.first();
        spheres.retain(|&(f, c, _)| match (f, first) {
            (0, _) => false,
            (1, Some(j)) if j.kind != JointKind::Prismatic => {
                let a = j.axis;
                let along = c[0] * a[0] + c[1] * a[1] + c[2] * a[2];
                let off = [
                    c[0] - along * a[0],
                    c[1] - along * a[1],
                    c[2] - along * a[2],
                ];
                off.iter().map(|v| v * v).sum::<f64>().sqrt() > 1e-9
            }
            _ => true,
        });
        // The same sphere listed twice (the Panda closes each cylinder with spheres that its
        // capsule already ends in) is kept once.
        spheres.dedup_by(|a, b| {
            a.0 == b.0 && a.2 == b.2 && (0..3).all(|i| (a.1[i] - b.1[i]).abs() < 1e-9)
        });
        let mut groups: Vec<SphereGroup> = Vec::new();
        let mut start = 0;
        while start < spheres.len() {
            let f = spheres[start].0;
            let end = start + spheres[start..].iter().take_while(|s| s.0 == f).count();
            let n = (end - start) as f64;
            let mut c = [0.0; 3];
            for s in &spheres[start..end] {
                for (ci, si) in c.iter_mut().zip(s.1) {
                    *ci += si / n;
                }
            }
            let radius = spheres[start..end]
                .iter()
                .map(|s| {
                    let d = [s.1[0] - c[0], s.1[1] - c[1], s.1[2] - c[2]];
                    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() + s.2
                })
                .fold(0.0, f64::max);
            groups.push(SphereGroup {
                frame: f,
                center: c,
                radius,
                range: start..end,
            });
            start = end;
        }
        Kinematics {
            origins: robot.joints.iter().map(|j| j.origin).collect(),
            axes: robot.joints.iter().map(|j| j.axis).collect(),
            prismatic: robot
                .joints
                .iter()
                .map(|j| j.kind == JointKind::Prismatic)
                .collect(),
            tip_offset: robot.tip_offset,
            spheres,
            groups,
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.origins.len()
    }

    /// The collision spheres `(frame, centre in that frame, radius)`, sorted by frame.
    pub fn spheres(&self) -> &[(usize, [f64; 3], f64)] {
        &self.spheres
    }

    /// The spheres grouped by frame, with bounding spheres.
    pub fn groups(&self) -> &[SphereGroup] {
        &self.groups
    }

    /// The motion of joint `k` at `q`.
    fn motion<T: Real>(&self, k: usize, q: T) -> Iso<T> {
        if self.prismatic[k] {
            Iso {
                r: Iso::IDENTITY.cast::<T>().r,
                p: self.axes[k].map(|a| q * a),
            }
        } else {
            Iso {
                r: axis_angle(&self.axes[k], q),
                p: [T::from_f64(0.0); 3],
            }
        }
    }

    /// World frames `T_0..=T_n` into `frames` (cleared first).
    pub fn frames_into<T: Real>(&self, q: &[T], frames: &mut Vec<Iso<T>>) {
        debug_assert_eq!(q.len(), self.dof());
        frames.clear();
        let mut t = Iso::IDENTITY.cast::<T>();
        frames.push(t);
        for (k, &qk) in q.iter().enumerate() {
            t = t
                .compose(&self.origins[k].cast())
                .compose(&self.motion(k, qk));
            frames.push(t);
        }
    }

    /// The tip pose at `q` (any scalar type).
    pub fn tip<T: Real>(&self, q: &[T]) -> Iso<T> {
        let mut t = Iso::IDENTITY.cast::<T>();
        for (k, &qk) in q.iter().enumerate() {
            t = t
                .compose(&self.origins[k].cast())
                .compose(&self.motion(k, qk));
        }
        t.compose(&self.tip_offset.cast())
    }

    /// Frames, sphere centres and tip at `q` into `ws` (no allocation once `ws` has grown).
    pub fn eval(&self, q: &[f64], ws: &mut FkWorkspace) {
        self.frames_into(q, &mut ws.frames);
        ws.centers.clear();
        for &(f, c, _) in &self.spheres {
            ws.centers.push(ws.frames[f].apply(&c));
        }
        ws.tip = Some(ws.frames[self.dof()].compose(&self.tip_offset));
    }

    /// World axis `z_k` and origin `o_k` of joint `k` from the frames of [`Kinematics::eval`].
    pub fn joint_axis(&self, frames: &[Iso<f64>], k: usize) -> ([f64; 3], [f64; 3]) {
        let t = &frames[k + 1];
        let r = &t.r;
        let a = &self.axes[k];
        (
            std::array::from_fn(|i| r[i][0] * a[0] + r[i][1] * a[1] + r[i][2] * a[2]),
            t.p,
        )
    }

    /// The geometric Jacobian of the tip at `q`, `6 x dof` row-major into `out` (rows 0-2:
    /// the tip's linear velocity, rows 3-5: its angular velocity, in the root frame, per unit
    /// joint velocity); `frames` is a workspace ([`Kinematics::frames_into`]'s output).
    ///
    /// # Panics
    /// If `q.len() != dof` or `out.len() != 6 * dof`.
    pub fn tip_jacobian_into(&self, q: &[f64], frames: &mut Vec<Iso<f64>>, out: &mut [f64]) {
        let n = self.dof();
        assert!(
            q.len() == n && out.len() == 6 * n,
            "tip_jacobian_into: wrong lengths"
        );
        self.frames_into(q, frames);
        let tip = frames[n].compose(&self.tip_offset).p;
        for k in 0..n {
            let (z, o) = self.joint_axis(frames, k);
            let (lin, ang) = if self.prismatic[k] {
                (z, [0.0; 3])
            } else {
                (cross(&z, &[tip[0] - o[0], tip[1] - o[1], tip[2] - o[2]]), z)
            };
            for i in 0..3 {
                out[i * n + k] = lin[i];
                out[(i + 3) * n + k] = ang[i];
            }
        }
    }

    /// Add to `grad` the gradient of a cost of a point carried by frame `frame` at world
    /// position `c`, given that cost's gradient `g` with respect to `c`.
    pub fn add_point_gradient(
        &self,
        frames: &[Iso<f64>],
        frame: usize,
        c: &Vec3<f64>,
        g: &Vec3<f64>,
        grad: &mut [f64],
    ) {
        for (k, gk) in grad.iter_mut().enumerate().take(frame) {
            let (z, o) = self.joint_axis(frames, k);
            *gk += if self.prismatic[k] {
                z[0] * g[0] + z[1] * g[1] + z[2] * g[2]
            } else {
                let lever = [c[0] - o[0], c[1] - o[1], c[2] - o[2]];
                let m = cross(&z, &lever);
                m[0] * g[0] + m[1] * g[1] + m[2] * g[2]
            };
        }
    }

    /// Add to `grad` the gradient of a cost of the tip rotation `R`, given `G = dC/dR`
    /// (entrywise, row-major): `dC/dq_k = sum_ij G_ij ([z_k]x R)_ij` for revolute joints.
    pub fn add_rotation_gradient(
        &self,
        frames: &[Iso<f64>],
        r: &[[f64; 3]; 3],
        g: &[[f64; 3]; 3],
        grad: &mut [f64],
    ) {
        for (k, gk) in grad.iter_mut().enumerate() {
            if self.prismatic[k] {
                continue;
            }
            let (z, _) = self.joint_axis(frames, k);
            // ([z]x R) column j = z x (column j of R).
            let mut s = 0.0;
            for j in 0..3 {
                let col = [r[0][j], r[1][j], r[2][j]];
                let d = cross(&z, &col);
                s += d[0] * g[0][j] + d[1] * g[1][j] + d[2] * g[2][j];
            }
            *gk += s;
        }
    }
}
