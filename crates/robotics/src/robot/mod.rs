//! Robots for TTGO (thesis 4.5-4.6, appendices B.2-B.4): serial chains from URDF or built in,
//! forward kinematics with analytic Jacobians, collision geometry and scenes, the IK cost, and
//! the offline/online IK pipeline.
//!
//! - [`model`]: [`Robot`], the chain from the root link to a tip link (URDF via `urdf-rs`,
//!   built-ins `panda`, `ur10`, `planar2`..`planar7`).
//! - [`transform`]: rigid transforms over any [`tensortrain::autodiff::Real`].
//! - [`fk`]: [`Kinematics`], batched-friendly forward kinematics (workspace, no allocation)
//!   and the analytic Jacobian products the costs' gradients use.
//! - [`geometry`]: boxes, spheres, capsules with exact signed distances; [`Scene`] (JSON and
//!   built-in scenes).
//! - [`ik`]: [`IkProblem`], the cost of B.2 with its analytic gradient.
//! - [`motion`]: motion primitives (B.4), trajectories from basis weights that respect the
//!   boundary configurations and the joint limits
//! - [`plan`]: the motion-planning costs of B.3 over primitives (reaching, fixed ends), with
//!   analytic gradients (the TTGO planning pipeline and `tt plan` are still to come).
//! - [`pipeline`]: [`IkModel`], the TTGO model of an IK problem over a task box (build, save,
//!   load, query), and the Table 4.1 evaluation protocol.
//!
//! Units: metres and radians; poses in the root link's frame.

pub mod fk;
pub mod geometry;
pub mod ik;
mod ik_eval;
pub mod model;
pub mod motion;
pub mod pipeline;
pub mod plan;
mod plan_model;
pub mod seeds;
mod tagging;
pub mod transform;

pub use fk::{FkWorkspace, Kinematics};
pub use geometry::{Scene, Shape};
pub use ik::{
    default_density_beta, IkParts, IkProblem, IkWeights, Orientation, Penalty, SHARP_DENSITY_BETA,
};
pub use model::{Robot, BUILTIN_ROBOTS};
pub use pipeline::IkModel;

#[cfg(test)]
mod tests;
