//! Unit quaternions and the S^3 manifold (thesis 3.4.2).
//!
//! A [`Quaternion`] is `w + x i + y j + z k` with scalar part `w` and vector part `(x, y, z)`;
//! a unit quaternion represents a rotation, and `q` and `-q` represent the *same* rotation.
//!
//! # Maps (thesis equations 3.7-3.10)
//!
//! - `Log(q) = atan2(|q_v|, q_w) q_v / |q_v|` (and `0` when `q_v = 0`), the tangent vector at
//!   the identity. The thesis's `acos_*` is evaluated as `atan2`, which is accurate near the
//!   identity where `acos` loses half the digits.
//! - `Exp(v) = [cos |v|, sin |v| v / |v|]` (and the identity for `v = 0`).
//! - `Log_g(q) = Log(conj(g) * q)` and `Exp_g(v) = g * Exp(v)`: the tangent space at `g`.
//!
//! With this convention `|Log(q)|` is *half* the rotation angle of `q`.
//!
//! **Antipodal sign.** Before the logarithm, `conj(g) * q` is replaced by its negative when its
//! scalar part is negative, so [`log_map`] always takes the short way: `Log_g(q) = Log_g(-q)`,
//! `|Log_g(q)| <= pi/2`, and `Exp_g(Log_g(q))` is whichever of `q`, `-q` lies in the hemisphere
//! of `g` (`dot(g, q) >= 0`). Exactly on the equator (`dot(g, q) = 0`, a relative rotation of
//! 180 degrees) both ways are equally short and the sign of the input decides.
//!
//! # Means and tangent-space data
//!
//! [`karcher_mean`] iterates `v = mean_i Log_mu(q_i)`, `mu <- Exp_mu(v)` (equation 3.11) until
//! `|v| <= tol` or an iteration cap. [`to_tangent`] maps demonstrations to the tangent space of
//! the mean, and [`desired_orientation`] turns a tangent-space command back into a desired
//! quaternion, `q_hat = Exp_mu(v + u dt)` (equation 3.12). [`PoseChart`] does the same for 6-D
//! poses `(position, orientation) <-> [p_x, p_y, p_z, v_x, v_y, v_z]`.

use crate::error::{Error, Result};
use std::ops::{Mul, Neg};

/// Tolerance on `|norm - 1|` for a quaternion to count as a unit quaternion.
///
/// A unit quaternion stored in single precision (as robot logs often do) has a norm off by at
/// most about `2 * f32::EPSILON` (one rounding per component, summed in quadrature); a factor
/// 8 leaves room for a few products done in `f32` before the data reached us, while any
/// quaternion that is genuinely not a rotation (off by more than about `1e-6`) is rejected.
pub const UNIT_TOL: f64 = 8.0 * f32::EPSILON as f64;

/// Default convergence tolerance of [`karcher_mean`] on the norm of the mean tangent step.
///
/// The step is computed from `M` logarithms each accurate to a few `EPS`; `1e-12` (in tangent
/// units, i.e. half-radians) is some 5000 times that floor and far below any sensor accuracy.
pub const DEFAULT_MEAN_TOL: f64 = 1e-12;

/// Default iteration cap of [`karcher_mean`]. The fixed-point iteration contracts linearly
/// with a factor that is small for concentrated data (a few iterations for 10 degrees of
/// spread); 100 only matters for data spread over a whole hemisphere.
pub const DEFAULT_MEAN_MAX_ITERS: usize = 100;

/// A quaternion `w + x i + y j + z k`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quaternion {
    /// Scalar part.
    pub w: f64,
    /// First vector component (`i`).
    pub x: f64,
    /// Second vector component (`j`).
    pub y: f64,
    /// Third vector component (`k`).
    pub z: f64,
}

impl Quaternion {
    /// The identity rotation `1 + 0i + 0j + 0k`.
    pub const IDENTITY: Quaternion = Quaternion {
        w: 1.0,
        x: 0.0,
        y: 0.0,
        z: 0.0,
    };

    /// A quaternion from its components, unchecked (it need not be a unit quaternion).
    pub const fn new(w: f64, x: f64, y: f64, z: f64) -> Self {
        Quaternion { w, x, y, z }
    }

    /// A unit quaternion from components whose norm is within [`UNIT_TOL`] of 1; the result is
    /// renormalized to full precision.
    ///
    /// # Errors
    /// [`Error::NonUnitQuaternion`] with the norm if `|norm - 1| > UNIT_TOL` (or a component
    /// is not finite: the norm is then NaN or infinite).
    pub fn try_unit(w: f64, x: f64, y: f64, z: f64) -> Result<Self> {
        let q = Quaternion { w, x, y, z };
        q.check_unit()?;
        Ok(q.scale(1.0 / q.norm()))
    }

    /// `q / |q|`.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] if the norm is zero or not finite.
    pub fn normalized(self) -> Result<Self> {
        let n = self.norm();
        if !(n.is_finite() && n > 0.0) {
            return Err(Error::param(
                "quaternion",
                format!("cannot normalize {self:?} (norm {n})"),
            ));
        }
        Ok(self.scale(1.0 / n))
    }

    /// Unit quaternion of the rotation by `angle` radians about `axis` (any nonzero length):
    /// `[cos(angle/2), sin(angle/2) axis/|axis|]`.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] if the axis is zero or not finite, or the angle not finite.
    pub fn from_axis_angle(axis: [f64; 3], angle: f64) -> Result<Self> {
        let n = norm3(axis);
        if !(n.is_finite() && n > 0.0 && angle.is_finite()) {
            return Err(Error::param(
                "axis",
                format!("need a finite nonzero axis and a finite angle, got {axis:?}, {angle}"),
            ));
        }
        let (s, c) = (0.5 * angle).sin_cos();
        Ok(Quaternion::new(
            c,
            s * axis[0] / n,
            s * axis[1] / n,
            s * axis[2] / n,
        ))
    }

    /// Checks that `|norm - 1| <= UNIT_TOL`.
    ///
    /// # Errors
    /// [`Error::NonUnitQuaternion`] with the norm otherwise.
    pub fn check_unit(&self) -> Result<()> {
        let n = self.norm();
        if (n - 1.0).abs() <= UNIT_TOL {
            Ok(())
        } else {
            Err(Error::NonUnitQuaternion {
                norm: n,
                tol: UNIT_TOL,
            })
        }
    }

    /// Components as `[w, x, y, z]`.
    pub fn to_array(self) -> [f64; 4] {
        [self.w, self.x, self.y, self.z]
    }

    /// The vector part `[x, y, z]`.
    pub fn vector(self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }

    /// Euclidean norm of the four components.
    pub fn norm(self) -> f64 {
        (self.w * self.w + self.x * self.x + self.y * self.y + self.z * self.z).sqrt()
    }

    /// Four-dimensional dot product (the cosine of the angle between the two points of S^3).
    pub fn dot(self, o: Quaternion) -> f64 {
        self.w * o.w + self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// The conjugate `w - x i - y j - z k` (the inverse of a unit quaternion).
    pub fn conj(self) -> Self {
        Quaternion::new(self.w, -self.x, -self.y, -self.z)
    }

    /// Every component times `s`.
    pub fn scale(self, s: f64) -> Self {
        Quaternion::new(s * self.w, s * self.x, s * self.y, s * self.z)
    }

    /// Rotates `v` by this unit quaternion: the vector part of `q * (0, v) * conj(q)`, computed
    /// as `v + 2 w (q_v x v) + 2 q_v x (q_v x v)`.
    pub fn rotate(self, v: [f64; 3]) -> [f64; 3] {
        let u = self.vector();
        let t = cross(u, v);
        let t2 = cross(u, t);
        [
            v[0] + 2.0 * (self.w * t[0] + t2[0]),
            v[1] + 2.0 * (self.w * t[1] + t2[1]),
            v[2] + 2.0 * (self.w * t[2] + t2[2]),
        ]
    }

    /// Rotation angle in `[0, pi]` between this rotation and `o` (both unit), sign-independent.
    pub fn angle_to(self, o: Quaternion) -> f64 {
        2.0 * norm3(log_map(self, o))
    }
}

impl Mul for Quaternion {
    type Output = Quaternion;
    /// The Hamilton product (composition of rotations: `(a * b).rotate(v) = a.rotate(b.rotate(v))`).
    fn mul(self, b: Quaternion) -> Quaternion {
        let a = self;
        Quaternion::new(
            a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
            a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
            a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
            a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
        )
    }
}

impl Neg for Quaternion {
    type Output = Quaternion;
    fn neg(self) -> Quaternion {
        self.scale(-1.0)
    }
}

/// `Log(q)` at the identity (equation 3.7), short way (see the module docs); `q` must be unit.
pub fn log(q: Quaternion) -> [f64; 3] {
    let q = if q.w < 0.0 { -q } else { q };
    let s = norm3(q.vector());
    if s == 0.0 {
        return [0.0; 3];
    }
    let f = s.atan2(q.w) / s;
    [f * q.x, f * q.y, f * q.z]
}

/// `Exp(v)` at the identity (equation 3.9).
pub fn exp(v: [f64; 3]) -> Quaternion {
    let n = norm3(v);
    // sin(n)/n; below n^2 < EPS the Taylor term n^2/6 is below rounding.
    let sinc = if n * n < f64::EPSILON {
        1.0 - n * n / 6.0
    } else {
        n.sin() / n
    };
    Quaternion::new(n.cos(), sinc * v[0], sinc * v[1], sinc * v[2])
}

/// `Log_base(q) = Log(conj(base) * q)` (equation 3.8): `q` in the tangent space at `base`,
/// short way, so `log_map(base, q) == log_map(base, -q)`.
pub fn log_map(base: Quaternion, q: Quaternion) -> [f64; 3] {
    log(base.conj() * q)
}

/// `Exp_base(v) = base * Exp(v)` (equation 3.10).
pub fn exp_map(base: Quaternion, v: [f64; 3]) -> Quaternion {
    base * exp(v)
}

/// Options of [`karcher_mean`].
#[derive(Clone, Copy, Debug)]
pub struct MeanParams {
    /// Stop when the norm of the mean tangent step is at most this.
    pub tol: f64,
    /// Stop after this many iterations (each one pass over the data).
    pub max_iters: usize,
}

impl Default for MeanParams {
    fn default() -> Self {
        MeanParams {
            tol: DEFAULT_MEAN_TOL,
            max_iters: DEFAULT_MEAN_MAX_ITERS,
        }
    }
}

/// What [`karcher_mean`] did.
#[derive(Clone, Copy, Debug)]
pub struct MeanReport {
    /// Iterations run.
    pub iters: usize,
    /// Norm of the last tangent step.
    pub last_step: f64,
    /// True if it stopped on the tolerance, false if on the iteration cap (the mean is still
    /// returned: running out of iterations is a result, not an error).
    pub converged: bool,
}

/// The mean on the manifold of unit quaternions (equation 3.11), starting from the first one.
///
/// Stops when the tangent step has norm `<= params.tol` or after `params.max_iters` iterations.
/// The result is in the hemisphere of the first sample (`q` and `-q` are the same rotation).
///
/// # Errors
/// [`Error::InvalidParam`] for an empty set, a negative or non-finite tolerance or a zero
/// iteration cap; [`Error::NonUnitQuaternion`] for a non-unit sample.
pub fn karcher_mean(qs: &[Quaternion], params: MeanParams) -> Result<(Quaternion, MeanReport)> {
    if qs.is_empty() {
        return Err(Error::param("quaternions", "need at least one"));
    }
    if !(params.tol >= 0.0 && params.tol.is_finite()) {
        return Err(Error::param(
            "tol",
            format!("must be finite and >= 0, got {}", params.tol),
        ));
    }
    if params.max_iters == 0 {
        return Err(Error::param("max_iters", "must be at least 1"));
    }
    for q in qs {
        q.check_unit()?;
    }
    let mut mu = qs[0].normalized()?;
    let inv_m = 1.0 / qs.len() as f64;
    let mut report = MeanReport {
        iters: 0,
        last_step: f64::INFINITY,
        converged: false,
    };
    while report.iters < params.max_iters {
        let mut v = [0.0; 3];
        for &q in qs {
            let l = log_map(mu, q);
            for k in 0..3 {
                v[k] += l[k];
            }
        }
        for vk in &mut v {
            *vk *= inv_m;
        }
        // Renormalize so that rounding does not drift the mean off S^3.
        mu = exp_map(mu, v).normalized()?;
        report.iters += 1;
        report.last_step = norm3(v);
        if report.last_step <= params.tol {
            report.converged = true;
            break;
        }
    }
    Ok((mu, report))
}

/// Maps unit quaternions to the tangent space of `mean`: `v_i = Log_mean(q_i)`.
///
/// # Errors
/// [`Error::NonUnitQuaternion`] if `mean` or a sample is not a unit quaternion.
pub fn to_tangent(mean: Quaternion, qs: &[Quaternion]) -> Result<Vec<[f64; 3]>> {
    mean.check_unit()?;
    qs.iter()
        .map(|q| {
            q.check_unit()?;
            Ok(log_map(mean, *q))
        })
        .collect()
}

/// The desired orientation after a tangent-space command: `Exp_mean(v + u dt)` (equation
/// 3.12), where `v` is the current tangent state and `u` the commanded tangent velocity.
pub fn desired_orientation(mean: Quaternion, v: [f64; 3], u: [f64; 3], dt: f64) -> Quaternion {
    exp_map(mean, [v[0] + u[0] * dt, v[1] + u[1] * dt, v[2] + u[2] * dt])
}

/// A pose: a position and a unit quaternion orientation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Position (metres).
    pub position: [f64; 3],
    /// Orientation (unit quaternion).
    pub orientation: Quaternion,
}

/// The chart of 6-D poses at a mean orientation: `[p, Log_mean(q)]` and back.
#[derive(Clone, Copy, Debug)]
pub struct PoseChart {
    mean: Quaternion,
}

impl PoseChart {
    /// The chart at `mean`.
    ///
    /// # Errors
    /// [`Error::NonUnitQuaternion`] if `mean` is not a unit quaternion.
    pub fn new(mean: Quaternion) -> Result<Self> {
        mean.check_unit()?;
        Ok(PoseChart {
            mean: mean.normalized()?,
        })
    }
    /// The chart at the Karcher mean of the poses' orientations.
    ///
    /// # Errors
    /// As [`karcher_mean`].
    pub fn fit(poses: &[Pose], params: MeanParams) -> Result<(Self, MeanReport)> {
        let qs: Vec<Quaternion> = poses.iter().map(|p| p.orientation).collect();
        let (mean, report) = karcher_mean(&qs, params)?;
        Ok((PoseChart { mean }, report))
    }
    /// The mean orientation.
    pub fn mean(&self) -> Quaternion {
        self.mean
    }
    /// `[p_x, p_y, p_z, v_x, v_y, v_z]` with `v = Log_mean(q)`.
    pub fn to_tangent(&self, pose: &Pose) -> [f64; 6] {
        let v = log_map(self.mean, pose.orientation);
        let p = pose.position;
        [p[0], p[1], p[2], v[0], v[1], v[2]]
    }
    /// The pose at tangent coordinates `x` (position, then `Exp_mean(v)`).
    pub fn from_tangent(&self, x: &[f64; 6]) -> Pose {
        Pose {
            position: [x[0], x[1], x[2]],
            orientation: exp_map(self.mean, [x[3], x[4], x[5]]),
        }
    }
}

pub(crate) fn norm3(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[cfg(test)]
mod tests;
