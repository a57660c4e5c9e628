//! TTPI: generalized policy iteration with tensor trains (thesis chapter 5, Algorithm 7).
//!
//! # Systems
//! [`System`] is the simulator interface; the built-in systems are [`Pendulum`] (swing-up),
//! [`Pushing`] (planar pushing with face switching) and [`HardMove`] (`m` actuators with
//! on/off switches), found by name with [`system_by_name`].
//!
//! # Data layout
//! States and actions are row-major `f64` batches (`len x state_dim`, `len x action_dim`);
//! discrete coordinates (faces, switches) are the floats `0.0, 1.0, ..` of their category.
mod hardmove;
mod pendulum;
mod pushing;
pub mod system;

pub use hardmove::HardMove;
pub use pendulum::Pendulum;
pub use pushing::Pushing;
pub use system::{step_checked, system_by_name, System, SYSTEM_NAMES};
