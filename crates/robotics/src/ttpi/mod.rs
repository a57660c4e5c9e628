//! TTPI: generalized policy iteration with tensor trains (thesis chapter 5, Algorithm 7).
//!
//! A controls researcher brings a simulator of a system with continuous and discrete states
//! and actions (a [`System`]); [`train()`] returns an advantage function `A(s, a)` in TT format
//! whose maximum over the actions is the feedback policy ([`Policy`]), fast enough for a
//! 100 Hz - 1 kHz loop.
//!
//! # Pieces
//! - [`system`]: the [`System`] trait (state/action axes, batched `step` and reward, units)
//!   and the checks for untrusted input; the built-in systems [`Pendulum`] (swing-up),
//!   [`CartPole`] (swing-up, our constants),
//!   [`Pushing`] (planar pushing with face switching) and [`HardMove`] (`m` actuators with
//!   on/off switches), [`CatchPoint`] (ours, after HyAR: heading and move or catch),
//!   [`PointMass`] (a disc obstacle; velocity or acceleration control), [`Pivoting`] (a box
//!   pivoted against a wall by a finger), found by
//!   name with [`system_by_name`].
//! - [`params`]: [`TtpiParams`], validated, with the thesis's defaults.
//! - [`train`](mod@train): Algorithm 7, the crosses' black boxes, checkpoints as
//!   [`TtpiState`], stop reasons [`TtpiStop`], progress reports that can stop a run
//!   mid-iteration ([`train_with_progress`]).
//! - [`policy`]: the batched beam search `argmax_a A(s, a)`, [`Policy::act_with`]
//!   (allocation-free, one state) and [`Policy::act_batch`]; saved policies carry their
//!   system's name and parameters.
//! - [`eval`]: rollouts and the evaluation protocol, with seeded disturbances and a stop
//!   flag.
//! - [`stochastic`]: the stochastic variant (thesis 5.3.2): transition model and reward as
//!   TTs, the expectation over the next state by exact TT contraction.
//!
//! # Data layout
//! States and actions are row-major `f64` batches (`len x state_dim`, `len x action_dim`);
//! discrete coordinates (faces, switches) are the floats `0.0, 1.0, ..` of their category.
//! The value `V` is a [`tensortrain::TtFunction`] over the state axes; the advantage `A` over
//! the state axes followed by the action axes; both interpolate continuous axes with cubic
//! splines ([`tensortrain::Interp::Cubic`]). Grids: the system's axes (continuous ones may be
//! re-gridded, [`train::joint_domain`]).
//!
//! # Example
//! ```no_run
//! use robotics::ttpi::{train, Pendulum, Policy, TtpiParams, System};
//! let sys = Pendulum::new();
//! let params = TtpiParams::for_system("pendulum").max_iterations(5);
//! let report = train(&sys, &params, None, None, &mut |_, _| std::ops::ControlFlow::Continue(()))?;
//! let policy = Policy::new(report.state.advantage, sys.state_axes().len(), params.beam)?;
//! let (action, _) = policy.try_act(&[0.1, 0.0])?;
//! # Ok::<(), robotics::Error>(())
//! ```

mod bellman;
mod cartpole;
mod catchpoint;
pub mod checkpoint;
pub mod eval;
mod hardmove;
mod meta;
pub mod params;
mod pendulum;
pub mod pivoting;
pub mod pointmass;
pub mod policy;
mod pushing;
pub mod stochastic;
pub mod system;
pub mod train;

pub use cartpole::CartPole;
pub use catchpoint::CatchPoint;
pub use checkpoint::{best_path, load_checkpoint, save_checkpoint, value_path};
pub use eval::{
    evaluate, evaluate_with_progress, rollout, rollout_perturbed, rollout_stoppable, EvalParams,
    EvalReport, Perturbation, Trajectory,
};
pub use hardmove::HardMove;
pub use params::TtpiParams;
pub use pendulum::Pendulum;
pub use pivoting::Pivoting;
pub use pointmass::PointMass;
pub use policy::{Policy, PolicyWorkspace};
pub use pushing::Pushing;

/// Half side of the pushing slider in m (for drawing it).
pub fn pushing_slider_half() -> f64 {
    pushing::SLIDER_HALF
}
/// Length of the cart-pole's pole in m, pivot to point mass (for drawing it).
pub fn cartpole_pole_length() -> f64 {
    cartpole::POLE_LENGTH
}
pub use stochastic::{expected_value, train_stochastic, StochasticMdp, StochasticReport};
pub use system::{step_checked, system_by_name, System, SYSTEM_NAMES};
pub use train::{
    train, train_with_progress, IterationRecord, TtpiPhase, TtpiReport, TtpiState, TtpiStop,
};
