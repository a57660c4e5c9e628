//! A synthetic demonstration set for 6-D peg-in-hole insertion (thesis 3.6.3) and the linear
//! map of data into the unit box where ergodic control runs.
//!
//! Each demonstration is an end-effector pose holding a peg with a different grasp: the grasp
//! offsets the position by `N(0, (s_p/2)^2)` per axis and the orientation by a rotation about
//! a uniformly random axis by an angle `N(0, (s_o/2)^2)`, so about 95% of the grasps lie within
//! `s_p` (about 15 mm) and `s_o` (about 10 degrees). A fraction of the poses (about half in
//! the thesis) has the peg inside the hole, at a depth uniform in `[0, depth]` below the
//! insertion pose along the world `-z` axis; the others approach it, up to `approach` above
//! the entrance. Orientations are mapped to the tangent space at their Karcher mean, giving
//! 6-D points `[p_x, p_y, p_z, v_x, v_y, v_z]`.

use super::standard_normal;
use crate::error::{Error, Result};
use crate::quaternion::{exp, MeanParams, Pose, PoseChart, Quaternion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Parameters of [`insertion_demonstrations`].
#[derive(Clone, Copy, Debug)]
pub struct DemoParams {
    /// Number of poses (the thesis recorded 204).
    pub count: usize,
    /// Grasp position variation `s_p` in metres (about 95% within it; thesis: about 15 mm).
    pub position_spread: f64,
    /// Grasp orientation variation `s_o` in degrees (thesis: about 10).
    pub orientation_spread_deg: f64,
    /// Insertion depth in metres (the Siemens gear benchmark: 47 mm).
    pub depth: f64,
    /// Height above the entrance of the approach poses, in metres.
    pub approach: f64,
    /// Fraction of poses with the peg inside the hole (thesis: almost half).
    pub inside_fraction: f64,
    /// The insertion pose (hole entrance, peg aligned).
    pub hole: Pose,
    /// Seed.
    pub seed: u64,
}

impl Default for DemoParams {
    /// The thesis's set: 204 poses, 15 mm, 10 degrees, 47 mm depth, 30 mm approach, half
    /// inside, a hole at `(0.5, 0, 0.1)` m with the gripper pointing down (`pi` about `x`).
    fn default() -> Self {
        DemoParams {
            count: 204,
            position_spread: 0.015,
            orientation_spread_deg: 10.0,
            depth: 0.047,
            approach: 0.03,
            inside_fraction: 0.5,
            hole: Pose {
                position: [0.5, 0.0, 0.1],
                orientation: Quaternion::new(0.0, 1.0, 0.0, 0.0),
            },
            seed: 0,
        }
    }
}

/// A synthesized demonstration set.
#[derive(Clone, Debug)]
pub struct Demonstrations {
    /// The poses.
    pub poses: Vec<Pose>,
    /// Whether each pose has the peg inside the hole.
    pub inside: Vec<bool>,
    /// The chart at the Karcher mean of the orientations.
    pub chart: PoseChart,
    /// 6-D points `[position, Log_mean(orientation)]`, row-major `count x 6`.
    pub points: Vec<f64>,
}

/// Synthesizes the demonstration set described in the module docs.
///
/// # Errors
/// [`Error::InvalidParam`] for `count = 0`, negative or non-finite spreads, depth or
/// approach, or an `inside_fraction` outside `[0, 1]`; [`Error::NonUnitQuaternion`] for a
/// non-unit hole orientation.
pub fn insertion_demonstrations(params: &DemoParams) -> Result<Demonstrations> {
    let p = params;
    if p.count == 0 {
        return Err(Error::param("count", "need at least one pose"));
    }
    for (name, v) in [
        ("position_spread", p.position_spread),
        ("orientation_spread_deg", p.orientation_spread_deg),
        ("depth", p.depth),
        ("approach", p.approach),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(Error::param(
                name,
                format!("must be finite and >= 0, got {v}"),
            ));
        }
    }
    if !(0.0..=1.0).contains(&p.inside_fraction) {
        return Err(Error::param(
            "inside_fraction",
            format!("must be in [0, 1], got {}", p.inside_fraction),
        ));
    }
    p.hole.orientation.check_unit()?;
    let mut rng = ChaCha8Rng::seed_from_u64(p.seed);
    let sp = 0.5 * p.position_spread;
    let so = 0.5 * p.orientation_spread_deg.to_radians();
    let n_inside = (p.inside_fraction * p.count as f64).round() as usize;
    let mut poses = Vec::with_capacity(p.count);
    let mut inside = Vec::with_capacity(p.count);
    for i in 0..p.count {
        let is_in = i < n_inside;
        let mut pos = p.hole.position;
        for v in &mut pos {
            *v += sp * standard_normal(&mut rng);
        }
        let h: f64 = rng.random();
        pos[2] += if is_in { -h * p.depth } else { h * p.approach };
        // Uniform axis from a normalized Gaussian vector; the tangent vector is half the angle.
        let axis = [
            standard_normal(&mut rng),
            standard_normal(&mut rng),
            standard_normal(&mut rng),
        ];
        let n = crate::quaternion::norm3(axis).max(f64::MIN_POSITIVE);
        let half = 0.5 * so * standard_normal(&mut rng);
        let dq = exp([axis[0] / n * half, axis[1] / n * half, axis[2] / n * half]);
        poses.push(Pose {
            position: pos,
            orientation: p.hole.orientation * dq,
        });
        inside.push(is_in);
    }
    let (chart, _) = PoseChart::fit(&poses, MeanParams::default())?;
    let points = poses.iter().flat_map(|q| chart.to_tangent(q)).collect();
    Ok(Demonstrations {
        poses,
        inside,
        chart,
        points,
    })
}

/// The per-axis affine bijection `u = (x - lo) / width` from a data box to the unit box
/// `[0, 1]^d` (thesis 3.6.3: "a bijective linear transformation" into the ergodic domain).
#[derive(Clone, Debug, PartialEq)]
pub struct UnitBox {
    /// Lower corner of the data box.
    pub lo: Vec<f64>,
    /// Side lengths of the data box (all positive).
    pub width: Vec<f64>,
}

impl UnitBox {
    /// The bounding box of row-major `points` (`n x dim`) enlarged by `margin` times its side
    /// on each end (so the data fill `1 / (1 + 2 margin)` of each axis); a side of zero length
    /// is widened to 1.
    ///
    /// # Errors
    /// [`Error::Shape`] for no points or a length that is not a multiple of `dim`;
    /// [`Error::InvalidParam`] for a negative margin or non-finite points.
    pub fn fit(points: &[f64], dim: usize, margin: f64) -> Result<Self> {
        if dim == 0 || points.is_empty() || !points.len().is_multiple_of(dim) {
            return Err(Error::shape(format!(
                "{} numbers are not a nonempty set of {dim}-D points",
                points.len()
            )));
        }
        if !(margin.is_finite() && margin >= 0.0) {
            return Err(Error::param(
                "margin",
                format!("must be >= 0, got {margin}"),
            ));
        }
        if points.iter().any(|v| !v.is_finite()) {
            return Err(Error::param("points", "all must be finite"));
        }
        let mut lo = vec![f64::INFINITY; dim];
        let mut hi = vec![f64::NEG_INFINITY; dim];
        for x in points.chunks_exact(dim) {
            for j in 0..dim {
                lo[j] = lo[j].min(x[j]);
                hi[j] = hi[j].max(x[j]);
            }
        }
        let mut width = vec![0.0; dim];
        for j in 0..dim {
            let w = if hi[j] > lo[j] { hi[j] - lo[j] } else { 1.0 };
            lo[j] -= margin * w;
            width[j] = w * (1.0 + 2.0 * margin);
        }
        Ok(UnitBox { lo, width })
    }
    /// Maps a data point to the unit box (in place).
    pub fn to_unit(&self, x: &mut [f64]) {
        for ((v, lo), w) in x.iter_mut().zip(&self.lo).zip(&self.width) {
            *v = (*v - lo) / w;
        }
    }
    /// Maps a unit-box point back to data coordinates (in place).
    pub fn from_unit(&self, u: &mut [f64]) {
        for ((v, lo), w) in u.iter_mut().zip(&self.lo).zip(&self.width) {
            *v = lo + *v * w;
        }
    }
}
