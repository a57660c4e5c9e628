//! What `tt ik` and `tt plan` share besides the robot selection ([`super::robot`]): the
//! density flags (`--beta` of a build, `--density` of queries), the target orientation
//! (`--orientation`, `--free-axis`), the cap on `--seeds`, the exact cost that their
//! evaluations score on and the check of their success `--threshold`.

use super::domain::parse_list;
use super::error::usage;
use anyhow::Result;
use clap::ValueEnum;
use robotics::robot::Orientation;

/// Largest `--seeds` of `tt ik train` and `tt plan train`.
pub const MAX_SEEDS: usize = 100_000;

/// The cost-to-density map `P = exp(-beta C^2)` of `--beta` (`tt ik train`, `tt plan
/// train`; without it the robot's default, [`robotics::robot::default_density_beta`]): a
/// usage error unless beta is a positive number.
pub fn density_transform(
    beta: Option<f64>,
    robot: &robotics::robot::Robot,
) -> Result<tensortrain::ttgo::pipeline::Transform> {
    let beta = beta.unwrap_or_else(|| robotics::robot::default_density_beta(robot));
    if !(beta.is_finite() && beta > 0.0) {
        return Err(usage(format!(
            "--beta must be a positive number, got {beta}"
        )));
    }
    Ok(tensortrain::ttgo::pipeline::Transform::ExpNegSquared { beta: Some(beta) })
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

/// `--orientation w,x,y,z` (a unit quaternion) with an optional `--free-axis`; none: free.
///
/// # Errors
/// A usage error for a list that is not a unit quaternion.
pub fn parse_orientation(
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

/// The exact cost at one point (the problems' batch evaluation; their `Objective` is the
/// smoothed cost the local solver refines). A failed evaluation scores infinite.
pub fn exact_cost(f: &dyn tensortrain::func::BatchFn, x: &[f64]) -> f64 {
    let mut out = [0.0];
    match f.eval_points(x, &mut out) {
        Ok(()) => out[0],
        Err(_) => f64::INFINITY,
    }
}

/// `--threshold` of `tt ik eval` and `tt plan eval`: a refined cost at most this is a
/// success. The robot costs are sums of weighted errors and penalties, never negative, so a
/// negative threshold made every run a silent failure (NaN is the benchmark's to reject).
///
/// # Errors
/// A usage error for a negative threshold.
pub fn check_threshold(threshold: f64) -> Result<()> {
    if threshold < 0.0 {
        return Err(usage(format!(
            "--threshold {threshold}: the robot's costs are never negative, so no run could \
             succeed; give a threshold >= 0"
        )));
    }
    Ok(())
}
