//! Motion primitives (thesis appendix B.4): a joint trajectory from radial-basis-function
//! weights that starts at `q0`, ends at `q1`, stays within the joint limits and starts and
//! ends at rest, whatever the weights.
//!
//! For each joint, with `K` basis functions `phi_j(t) = exp(-gamma (t - mu_j)^2)` (centres
//! `mu_j` evenly inside `(0, 1)`: `j / (K + 1)`, width `gamma = 2 K^2`, i.e. a standard
//! deviation of half the spacing) and `T + 1` phases `t_i = i / T`:
//! 1. `tau_hat(t) = sum_j w_j phi_j(t)`;
//! 2. `z_hat(t) = tau_hat(t) + q0 - tau_hat(0) + t (q1 - q0 + tau_hat(0) - tau_hat(1))`, so
//!    `z_hat(0) = q0`, `z_hat(1) = q1`;
//! 3. `z = clip(z_hat)` into the limits moved 1% of the range inwards (as the authors' code);
//! 4. `tau = S z`: `z` padded with [`PAD`] copies of `q0` before and of `q1` after, then the
//!    symmetric moving average `(1, 2, 3, 8, 3, 2, 1) / 20` (values beyond the padding repeat
//!    the end values). The result has `T + 1 + 2 PAD` points, begins exactly at `q0` and ends
//!    exactly at `q1`, with zero velocity at both ends (its first [`PAD`] - 2 steps are still),
//!    and stays within the limits (a weighted average of points within them).
//!
//! Every step is linear in `(q0, q1, w)` except the clip, whose derivative is 1 inside and 0
//! where it clips, so [`Primitive::joint_jacobian`] gives `d tau / d (q0, q1, w)` exactly
//! (almost everywhere) for the costs' gradients.

use crate::error::{Error, Result};

/// Padding copies of the end values at each end (the filter's half-width is 3; one more keeps
/// the first and last steps still).
pub const PAD: usize = 4;
/// The smoothing filter.
pub const FILTER: [f64; 7] = [
    1.0 / 20.0,
    2.0 / 20.0,
    3.0 / 20.0,
    8.0 / 20.0,
    3.0 / 20.0,
    2.0 / 20.0,
    1.0 / 20.0,
];
/// Fraction of each joint range kept free at both limits by the clip.
pub const LIMIT_MARGIN: f64 = 0.01;

/// A motion primitive family: `k` basis functions per joint, `steps + 1` phases.
#[derive(Clone, Debug, PartialEq)]
pub struct Primitive {
    k: usize,
    steps: usize,
    /// `phi[i * k + j] = phi_j(t_i)`.
    phi: Vec<f64>,
}

impl Primitive {
    /// `k >= 1` basis functions per joint and `steps >= 2` intervals of phase.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for `k == 0` or `steps < 2`; [`Error::Tt`] (`TooLarge`, `steps`)
    /// when the basis table would pass the memory limit.
    pub fn new(k: usize, steps: usize) -> Result<Self> {
        if k == 0 {
            return Err(Error::param(
                "basis",
                "needs at least one basis function per joint",
            ));
        }
        if steps < 2 {
            return Err(Error::param(
                "steps",
                format!("needs at least 2 time steps, got {steps}"),
            ));
        }
        // The basis table, and a trajectory's points per joint in every evaluation.
        tensortrain::memory::check(
            "steps",
            tensortrain::memory::bytes(&[steps.saturating_add(1 + 2 * PAD), k.max(4), 8]),
        )?;
        let gamma = 2.0 * (k * k) as f64;
        let mut phi = Vec::with_capacity((steps + 1) * k);
        for i in 0..=steps {
            let t = i as f64 / steps as f64;
            for j in 0..k {
                let mu = (j + 1) as f64 / (k + 1) as f64;
                phi.push((-gamma * (t - mu) * (t - mu)).exp());
            }
        }
        Ok(Primitive { k, steps, phi })
    }

    /// Basis functions per joint.
    pub fn basis(&self) -> usize {
        self.k
    }

    /// Points of a trajectory: `steps + 1 + 2 PAD`.
    pub fn points(&self) -> usize {
        self.steps + 1 + 2 * PAD
    }

    /// The clipped, un-smoothed `z` of one joint and whether each point is inside the clip.
    #[allow(clippy::too_many_arguments)] // one joint's scalars and its two output rows
    fn z_joint(
        &self,
        q0: f64,
        q1: f64,
        w: &[f64],
        lo: f64,
        hi: f64,
        z: &mut [f64],
        inside: &mut [bool],
    ) {
        let k = self.k;
        let tau_hat = |i: usize| -> f64 { (0..k).map(|j| w[j] * self.phi[i * k + j]).sum() };
        let (h0, h1) = (tau_hat(0), tau_hat(self.steps));
        let m = LIMIT_MARGIN * (hi - lo);
        let (a, b) = (lo + m, hi - m);
        let n = self.points();
        for p in 0..n {
            let v = if p < PAD {
                q0
            } else if p > PAD + self.steps {
                q1
            } else {
                let i = p - PAD;
                let t = i as f64 / self.steps as f64;
                let zh = tau_hat(i) + q0 - h0 + t * (q1 - q0 + h0 - h1);
                // The ends are q0 and q1 exactly (they are not clipped: they are the
                // configurations the motion must start and end at).
                if i == 0 {
                    q0
                } else if i == self.steps {
                    q1
                } else {
                    let c = zh.clamp(a, b);
                    inside[p] = zh == c;
                    c
                }
            };
            z[p] = v;
        }
    }

    /// The trajectory (row-major `points() x n`) from `q0` to `q1` with weights `w`
    /// (`n x k`, joint by joint) within the limits `lo`, `hi`.
    ///
    /// # Errors
    /// [`Error::Shape`] for lengths that do not fit.
    pub fn trajectory(
        &self,
        q0: &[f64],
        q1: &[f64],
        w: &[f64],
        lo: &[f64],
        hi: &[f64],
    ) -> Result<Vec<f64>> {
        let n = q0.len();
        if q1.len() != n || lo.len() != n || hi.len() != n || w.len() != n * self.k {
            return Err(Error::shape(format!(
                "a primitive of {n} joints needs q1, limits of {n} and {} weights, got {}, {}, {} \
                 and {}",
                n * self.k,
                q1.len(),
                lo.len(),
                hi.len(),
                w.len()
            )));
        }
        let np = self.points();
        let mut out = vec![0.0; np * n];
        let mut z = vec![0.0; np];
        let mut inside = vec![true; np];
        for j in 0..n {
            self.z_joint(
                q0[j],
                q1[j],
                &w[j * self.k..(j + 1) * self.k],
                lo[j],
                hi[j],
                &mut z,
                &mut inside,
            );
            for p in 0..np {
                out[p * n + j] = smooth_at(&z, p);
            }
        }
        Ok(out)
    }

    /// `d tau / d (q0_j, q1_j, w_j)` of joint `j`: row-major `points() x (2 + k)` (column 0
    /// the start configuration, column 1 the end configuration, then the weights); joints
    /// do not interact. A motion between two decided configurations (the middle segment of a
    /// pick-and-place plan) needs both end columns.
    ///
    /// # Errors
    /// As [`Primitive::trajectory`].
    pub fn joint_jacobian(
        &self,
        q0: f64,
        q1: f64,
        w: &[f64],
        lo: f64,
        hi: f64,
    ) -> Result<Vec<f64>> {
        if w.len() != self.k {
            return Err(Error::shape(format!(
                "{} weights for a primitive of {}",
                w.len(),
                self.k
            )));
        }
        let np = self.points();
        let k = self.k;
        let mut z = vec![0.0; np];
        let mut inside = vec![true; np];
        self.z_joint(q0, q1, w, lo, hi, &mut z, &mut inside);
        // dz/d(q0, q1, w) column by column, then smoothed (the filter is linear).
        let mut dz = vec![0.0; np];
        let cols = 2 + k;
        let mut jac = vec![0.0; np * cols];
        for c in 0..cols {
            for p in 0..np {
                // The start's padding and first point are q0, the end's are q1.
                let at_start = p <= PAD;
                let at_end = p >= PAD + self.steps;
                dz[p] = if at_start || at_end {
                    f64::from(u8::from((c == 0 && at_start) || (c == 1 && at_end)))
                } else if !inside[p] {
                    0.0
                } else {
                    let i = p - PAD;
                    let t = i as f64 / self.steps as f64;
                    match c {
                        0 => 1.0 - t,
                        1 => t,
                        c => {
                            let j = c - 2;
                            let (p0, p1) = (self.phi[j], self.phi[self.steps * k + j]);
                            self.phi[i * k + j] - p0 + t * (p0 - p1)
                        }
                    }
                };
            }
            for p in 0..np {
                jac[p * cols + c] = smooth_at(&dz, p);
            }
        }
        Ok(jac)
    }
}

/// The filtered value at `p` (indices beyond the ends repeat the end values), written as
/// `z_p + sum c (z_i - z_p)` so that a constant stretch (the padding) comes out exactly.
fn smooth_at(z: &[f64], p: usize) -> f64 {
    let n = z.len() as isize;
    z[p] + FILTER
        .iter()
        .enumerate()
        .map(|(f, c)| {
            let i = (p as isize + f as isize - 3).clamp(0, n - 1) as usize;
            c * (z[i] - z[p])
        })
        .sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn trajectories_start_and_end_at_rest_at_the_given_configurations_within_limits() {
        let p = Primitive::new(2, 50).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let (lo, hi) = (vec![-1.0, -2.0, 0.0], vec![1.0, 2.0, 3.0]);
        for _ in 0..200 {
            let q0: Vec<f64> = (0..3).map(|j| rng.random_range(lo[j]..hi[j])).collect();
            let q1: Vec<f64> = (0..3).map(|j| rng.random_range(lo[j]..hi[j])).collect();
            // Weights far outside the range: the clip must hold the limits.
            let w: Vec<f64> = (0..6).map(|_| rng.random_range(-10.0..10.0)).collect();
            let tau = p.trajectory(&q0, &q1, &w, &lo, &hi).unwrap();
            let np = p.points();
            for j in 0..3 {
                assert_eq!(tau[j], q0[j], "starts at q0");
                assert_eq!(tau[(np - 1) * 3 + j], q1[j], "ends at q1");
                // At rest: the first and last steps do not move.
                assert!((tau[3 + j] - tau[j]).abs() < 1e-15);
                assert!((tau[(np - 2) * 3 + j] - tau[(np - 1) * 3 + j]).abs() < 1e-15);
                for t in 0..np {
                    let v = tau[t * 3 + j];
                    assert!(
                        v >= lo[j] - 1e-12 && v <= hi[j] + 1e-12,
                        "joint {j} at {t}: {v}"
                    );
                }
            }
        }
        assert!(Primitive::new(0, 10).is_err() && Primitive::new(2, 1).is_err());
        assert!(p
            .trajectory(&[0.0], &[0.0, 1.0], &[0.0; 2], &[-1.0], &[1.0])
            .is_err());
    }

    #[test]
    fn joint_jacobian_matches_central_differences() {
        let p = Primitive::new(3, 40).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let (lo, hi) = (-2.0, 2.0);
        for _ in 0..50 {
            let q0 = rng.random_range(-1.5..1.5);
            let q1 = rng.random_range(-1.5..1.5);
            let w: Vec<f64> = (0..3).map(|_| rng.random_range(-3.0..3.0)).collect();
            let jac = p.joint_jacobian(q0, q1, &w, lo, hi).unwrap();
            let h = 1e-6;
            let traj =
                |q0: f64, q1: f64, w: &[f64]| p.trajectory(&[q0], &[q1], w, &[lo], &[hi]).unwrap();
            for c in 0..5 {
                let (mut wp, mut wm) = (w.clone(), w.clone());
                let (mut q0p, mut q0m, mut q1p, mut q1m) = (q0, q0, q1, q1);
                match c {
                    0 => {
                        q0p += h;
                        q0m -= h;
                    }
                    1 => {
                        q1p += h;
                        q1m -= h;
                    }
                    c => {
                        wp[c - 2] += h;
                        wm[c - 2] -= h;
                    }
                }
                let (tp, tm) = (traj(q0p, q1p, &wp), traj(q0m, q1m, &wm));
                for t in 0..p.points() {
                    let fd = (tp[t] - tm[t]) / (2.0 * h);
                    // Linear pieces: exact up to rounding (a point crossing the clip within h
                    // would show as an O(1) difference; with these seeds none does).
                    let a = jac[t * 5 + c];
                    assert!((fd - a).abs() < 1e-6, "c {c} t {t}: {fd} vs {a}");
                }
            }
        }
    }
}
