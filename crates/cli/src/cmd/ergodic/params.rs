//! What `tt ergodic run` and `tt ergodic bench` share: the rounding of the running statistics
//! `W(t)` as arguments, the controller's parameters built from them, and the flags that name
//! the library's parameters in errors.

use crate::common::Flags;
use clap::Args;
use robotics::ergodic::{Dynamics, ErgodicParams, DEFAULT_MAX_RANK, DEFAULT_ROUND_PERIOD};

/// The rank cap and the rounding period of `W(t)`.
#[derive(Args, Debug)]
pub struct StatsArgs {
    /// Rank cap of the statistics W(t).
    #[arg(long, default_value_t = DEFAULT_MAX_RANK)]
    pub max_rank: usize,
    /// Steps between roundings of W(t).
    #[arg(long, default_value_t = DEFAULT_ROUND_PERIOD)]
    pub round_period: usize,
}

/// The controller's parameters: speed (or acceleration) limit `u_max`, time step `dt`, the
/// rounding of `W(t)`, and first-order dynamics or second-order with `damping`.
pub fn params(u_max: f64, dt: f64, stats: &StatsArgs, damping: Option<f64>) -> ErgodicParams {
    ErgodicParams {
        u_max,
        dt,
        max_rank: stats.max_rank,
        round_period: stats.round_period,
        dynamics: match damping {
            Some(damping) => Dynamics::SecondOrder { damping },
            None => Dynamics::FirstOrder,
        },
        ..ErgodicParams::default()
    }
}

/// The ergodic library's names of its parameters and the flags that set them.
pub const FLAGS: &Flags = &[
    ("round_period", "--round-period"),
    ("max_rank", "--max-rank"),
    ("u_max", "--u-max"),
    ("dt", "--dt"),
    ("damping", "--second-order"),
    ("basis", "--basis"),
    ("components", "--components"),
    ("dim", "--dim"),
    ("state", "--start"),
];
