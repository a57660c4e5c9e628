//! Rigid transforms `x -> R x + p` over any [`Real`] scalar (so forward kinematics written
//! once gives values with `f64` and derivatives with [`tensortrain::autodiff::Dual`]).
//!
//! Rotations are row-major `[[T; 3]; 3]`; `r[i][j]` is row `i`, column `j`, and the columns
//! are the frame's axes expressed in the parent frame.

use tensortrain::autodiff::Real;

/// A 3-vector.
pub type Vec3<T> = [T; 3];
/// A row-major 3x3 matrix.
pub type Mat3<T> = [[T; 3]; 3];

/// A rigid transform: rotation `r` then translation `p` (`x -> r x + p`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Iso<T> {
    /// Rotation (row-major; columns are the axes of the child frame in the parent frame).
    pub r: Mat3<T>,
    /// Translation (the child frame's origin in the parent frame).
    pub p: Vec3<T>,
}

impl Iso<f64> {
    /// The identity.
    pub const IDENTITY: Iso<f64> = Iso {
        r: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        p: [0.0; 3],
    };

    /// URDF `origin`: translation `xyz`, rotation from roll-pitch-yaw (`R = Rz(y) Ry(p) Rx(r)`,
    /// fixed axes X, Y, Z in that order).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let (sr, cr) = rpy[0].sin_cos();
        let (sp, cp) = rpy[1].sin_cos();
        let (sy, cy) = rpy[2].sin_cos();
        Iso {
            r: [
                [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                [-sp, cp * sr, cp * cr],
            ],
            p: xyz,
        }
    }

    /// The same transform over another scalar type (constants).
    pub fn cast<T: Real>(&self) -> Iso<T> {
        Iso {
            r: self.r.map(|row| row.map(T::from_f64)),
            p: self.p.map(T::from_f64),
        }
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Iso<f64> {
        let rt = transpose(&self.r);
        let p = mat_vec(&rt, &self.p);
        Iso {
            r: rt,
            p: [-p[0], -p[1], -p[2]],
        }
    }
}

impl<T: Real> Iso<T> {
    /// `self * other`: first `other`, then `self`.
    pub fn compose(&self, other: &Iso<T>) -> Iso<T> {
        let mut p = mat_vec(&self.r, &other.p);
        for (pi, si) in p.iter_mut().zip(self.p) {
            *pi += si;
        }
        Iso {
            r: mat_mul(&self.r, &other.r),
            p,
        }
    }

    /// `R x + p`.
    pub fn apply(&self, x: &Vec3<T>) -> Vec3<T> {
        let mut y = mat_vec(&self.r, x);
        for (yi, pi) in y.iter_mut().zip(self.p) {
            *yi += pi;
        }
        y
    }

    /// The values (drops derivatives).
    pub fn value(&self) -> Iso<f64> {
        Iso {
            r: self.r.map(|row| row.map(|v| v.value())),
            p: self.p.map(|v| v.value()),
        }
    }
}

/// Rotation by `angle` about the unit `axis` (Rodrigues' formula).
pub fn axis_angle<T: Real>(axis: &[f64; 3], angle: T) -> Mat3<T> {
    let (s, c) = angle.sin_cos();
    let one_c = T::from_f64(1.0) - c;
    let [x, y, z] = *axis;
    [
        [
            c + one_c * (x * x),
            one_c * (x * y) - s * z,
            one_c * (x * z) + s * y,
        ],
        [
            one_c * (y * x) + s * z,
            c + one_c * (y * y),
            one_c * (y * z) - s * x,
        ],
        [
            one_c * (z * x) - s * y,
            one_c * (z * y) + s * x,
            c + one_c * (z * z),
        ],
    ]
}

/// `a b`.
pub fn mat_mul<T: Real>(a: &Mat3<T>, b: &Mat3<T>) -> Mat3<T> {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j])
    })
}

/// `a x`.
pub fn mat_vec<T: Real>(a: &Mat3<T>, x: &Vec3<T>) -> Vec3<T> {
    std::array::from_fn(|i| a[i][0] * x[0] + a[i][1] * x[1] + a[i][2] * x[2])
}

/// `a^T`.
pub fn transpose<T: Copy>(a: &Mat3<T>) -> Mat3<T> {
    std::array::from_fn(|i| std::array::from_fn(|j| a[j][i]))
}

/// `a x b`.
pub fn cross<T: Real>(a: &Vec3<T>, b: &Vec3<T>) -> Vec3<T> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `a . b`.
pub fn dot<T: Real>(a: &Vec3<T>, b: &Vec3<T>) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Unit quaternion `[w, x, y, z]` of a rotation matrix (Shepperd's method: the largest of the
/// four squared components is computed first, so the result is accurate for every rotation),
/// with `w >= 0`.
pub fn quaternion_of(r: &Mat3<f64>) -> [f64; 4] {
    let t = r[0][0] + r[1][1] + r[2][2];
    let q = if t >= r[0][0].max(r[1][1]).max(r[2][2]) {
        let w = 0.5 * (1.0 + t).max(0.0).sqrt();
        let f = 0.25 / w;
        [
            w,
            (r[2][1] - r[1][2]) * f,
            (r[0][2] - r[2][0]) * f,
            (r[1][0] - r[0][1]) * f,
        ]
    } else if r[0][0] >= r[1][1] && r[0][0] >= r[2][2] {
        let x = 0.5 * (1.0 + r[0][0] - r[1][1] - r[2][2]).max(0.0).sqrt();
        let f = 0.25 / x;
        [
            (r[2][1] - r[1][2]) * f,
            x,
            (r[0][1] + r[1][0]) * f,
            (r[0][2] + r[2][0]) * f,
        ]
    } else if r[1][1] >= r[2][2] {
        let y = 0.5 * (1.0 - r[0][0] + r[1][1] - r[2][2]).max(0.0).sqrt();
        let f = 0.25 / y;
        [
            (r[0][2] - r[2][0]) * f,
            (r[0][1] + r[1][0]) * f,
            y,
            (r[1][2] + r[2][1]) * f,
        ]
    } else {
        let z = 0.5 * (1.0 - r[0][0] - r[1][1] + r[2][2]).max(0.0).sqrt();
        let f = 0.25 / z;
        [
            (r[1][0] - r[0][1]) * f,
            (r[0][2] + r[2][0]) * f,
            (r[1][2] + r[2][1]) * f,
            z,
        ]
    };
    let s = if q[0] < 0.0 { -1.0 } else { 1.0 };
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    q.map(|v| s * v / n)
}

/// Rotation matrix of a unit quaternion `[w, x, y, z]` (normalized first).
pub fn rotation_of(q: &[f64; 4]) -> Mat3<f64> {
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    let [w, x, y, z] = q.map(|v| v / n);
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}
