//! Parameters of [`super::train()`], their defaults and their validation.

use crate::error::{Error, Result};

/// Chaining setters, one per field, documented as a link to the field.
macro_rules! setters {
    ($ty:ident { $($name:ident: $t:ty),* $(,)? }) => {
        impl $ty {
            $(
                #[doc = concat!("Sets [`", stringify!($ty), "::", stringify!($name), "`].")]
                #[must_use]
                pub fn $name(mut self, v: $t) -> Self {
                    self.$name = v;
                    self
                }
            )*
        }
    };
}

/// Default cross tolerance (relative validation error) of the value and advantage crosses:
/// the thesis's `epsilon = 1e-3` (5.4).
pub const DEFAULT_TOLERANCE: f64 = 1e-3;
/// Default rank cap of value and advantage (the thesis's `r_max = 100`).
pub const DEFAULT_MAX_RANK: usize = 100;
/// Default sweeps per cross (the authors' `nswp = 5` for pushing).
pub const DEFAULT_CROSS_SWEEPS: usize = 5;
/// Default random extra indices per bond and sweep (the authors' kickrank for the value).
pub const DEFAULT_KICK_RANK: usize = 10;
/// Default convergence threshold `delta_max` on `|V^k - V^{k-1}| / |V^{k-1}|` (Algorithm 7).
pub const DEFAULT_CONVERGENCE: f64 = 1e-4;
/// Hard-Move's default rank cap of the value (see [`TtpiParams::for_system`]).
pub const HARD_MOVE_VALUE_RANK: usize = 40;
/// Default starts of the quick rollout test after each iteration.
pub const DEFAULT_TEST_STARTS: usize = 20;

/// Parameters of TTPI (thesis Algorithm 7); validated before any evaluation.
#[derive(Clone, Debug)]
pub struct TtpiParams {
    /// Discount factor `gamma` in `(0, 1)`.
    pub gamma: f64,
    /// Value updates `n_v` per iteration (`>= 1`): crosses of the Bellman operator under
    /// the current policy, each warm-started from the previous one.
    pub value_sweeps: usize,
    /// Relative tolerance of the value crosses (`> 0`).
    pub value_tolerance: f64,
    /// Relative tolerance of the advantage crosses (`> 0`).
    pub advantage_tolerance: f64,
    /// TT-round tolerance of the value after its updates (`>= 0`).
    pub value_round: f64,
    /// TT-round tolerance of the advantage after its cross (`>= 0`).
    pub advantage_round: f64,
    /// Rank cap of the value (`>= 1`).
    pub value_max_rank: usize,
    /// The value's crosses run at this multiple of [`TtpiParams::value_max_rank`] (`>= 1`),
    /// and the TT-rounding after them truncates to the cap: an SVD truncation, the best
    /// approximation of its rank in the grid's Frobenius norm, instead of the cross's
    /// interpolation on its pivots, where a capped cross leaves its error.
    pub value_oversample: usize,
    /// Rank cap of the advantage (`>= 1`).
    pub advantage_max_rank: usize,
    /// Sweeps per cross (`>= 1`).
    pub cross_sweeps: usize,
    /// Random extra indices per bond and sweep of the value crosses.
    pub value_kick: usize,
    /// Random extra indices per bond and sweep of the advantage crosses.
    pub advantage_kick: usize,
    /// Beam width of the policy search (`>= 1`, see [`super::policy`]).
    pub beam: usize,
    /// Largest number of iterations, counting those of a resumed run (0: only the reward
    /// model `A_0 = R`, the greedy policy).
    pub max_iterations: usize,
    /// Wall-time budget in seconds (`> 0`, may be infinite), counting those of a resumed
    /// run; checked after each iteration.
    pub max_seconds: f64,
    /// Convergence threshold `delta_max` (`>= 0`).
    pub convergence: f64,
    /// Starts of the quick rollout test after each iteration (0: none).
    pub test_starts: usize,
    /// Steps of the quick rollout test (`None`: the system's evaluation length).
    pub test_steps: Option<usize>,
    /// Seed of every random choice (crosses, test starts).
    pub seed: u64,
}

impl Default for TtpiParams {
    fn default() -> Self {
        TtpiParams {
            gamma: 0.99,
            value_sweeps: 1,
            value_tolerance: DEFAULT_TOLERANCE,
            advantage_tolerance: DEFAULT_TOLERANCE,
            value_round: 1e-4,
            advantage_round: DEFAULT_TOLERANCE,
            value_max_rank: DEFAULT_MAX_RANK,
            value_oversample: 1,
            advantage_max_rank: DEFAULT_MAX_RANK,
            cross_sweeps: DEFAULT_CROSS_SWEEPS,
            value_kick: DEFAULT_KICK_RANK,
            advantage_kick: 2 * DEFAULT_KICK_RANK,
            beam: super::policy::DEFAULT_BEAM,
            max_iterations: 30,
            max_seconds: f64::INFINITY,
            convergence: DEFAULT_CONVERGENCE,
            test_starts: DEFAULT_TEST_STARTS,
            test_steps: None,
            seed: 0,
        }
    }
}

impl TtpiParams {
    /// Defaults for a built-in system: the authors' discount and value updates where they
    /// fit our budgets (pendulum: `gamma = 0.995`, 10 value updates per iteration, since its
    /// swing-up needs a long horizon and one update per iteration would need the authors'
    /// 1000 iterations; pushing and Hard-Move: `gamma = 0.99`, one update). Hard-Move's
    /// crosses run at `1e-5`: with `dt = 0.01` one step of an actuator changes
    /// `gamma V(f(s, a))` by less than `1e-3` of the advantage's norm, and at the thesis's
    /// `1e-3` the advantage came out of rank 1 on every action axis (the policy ignores the
    /// actions; measured on HM(4), `docs/TTPI.md`). The cart-pole takes the pendulum's discount
    /// and updates and stops after 11 iterations, pivoting after 9 (both degrade past that);
    /// the point mass takes 10 value updates
    /// (with one, 30 iterations left its value far from converged and the policy at 0%) and
    /// crosses at 1e-5, acceleration control 20 iterations.
    pub fn for_system(name: &str) -> Self {
        let p = TtpiParams::default();
        match name {
            "pendulum" => TtpiParams {
                gamma: 0.995,
                value_sweeps: 10,
                max_iterations: 60,
                ..p
            },
            // Past iteration 12 the cart-pole's value reaches the rank cap 100 on the bond
            // between the cart velocity and the angle, and the iteration diverges (delta
            // grows from 0.04 to 2.5, the quick test falls to 0%; measured, docs/TTPI.md).
            "cartpole" => TtpiParams {
                gamma: 0.995,
                value_sweeps: 10,
                max_iterations: 11,
                ..p
            },
            // The point mass's crosses and roundings at 1e-5, as Hard-Move's: at 1e-3 the
            // value near the target (where one step changes it by less than 1e-3 of its
            // norm) was too coarse to stop on: velocity control 94% success (stuck behind
            // the obstacle), acceleration control 2% (it drifted about the target); at
            // 1e-5, 99-100% and 100% (docs/TTPI.md).
            "point-mass-velocity" => TtpiParams {
                value_sweeps: 10,
                value_tolerance: 1e-5,
                advantage_tolerance: 1e-5,
                value_round: 1e-5,
                advantage_round: 1e-5,
                ..p
            },
            "point-mass-acceleration" => TtpiParams {
                gamma: 0.995,
                value_sweeps: 10,
                value_tolerance: 1e-5,
                advantage_tolerance: 1e-5,
                value_round: 1e-5,
                advantage_round: 1e-5,
                max_iterations: 20,
                ..p
            },
            // Pivoting's success swings from iteration to iteration (31-85% over iterations
            // 5-9 on 100 targets) and falls to 3-16% past 10 as the value's ranks grow to the
            // cap; iteration 9 is the best measured (78-85% on four sets of targets;
            // docs/TTPI.md).
            "pivoting" => TtpiParams {
                max_iterations: 9,
                ..p
            },
            "pushing" => TtpiParams {
                max_iterations: 30,
                ..p
            },
            // Hard-Move's value at rank 40 instead of 100: HM(8) and HM(12) then hold 100%
            // test success over iterations 14-30 and 18-30 (at 100 the value reached the cap
            // by iteration 9-28 and the policy collapsed after it), HM(16) reaches 100% by
            // iteration 11, and iterations are 2-4 times cheaper (docs/TTPI.md).
            "hard-move" => TtpiParams {
                value_max_rank: HARD_MOVE_VALUE_RANK,
                value_tolerance: 1e-5,
                advantage_tolerance: 1e-5,
                value_round: 1e-5,
                advantage_round: 1e-5,
                max_iterations: 40,
                ..p
            },
            _ => p,
        }
    }

    /// Check every parameter.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] naming the parameter and its allowed range.
    pub fn validate(&self) -> Result<()> {
        if !(self.gamma > 0.0 && self.gamma < 1.0) {
            return Err(Error::param(
                "gamma",
                format!("must be in (0, 1), got {}", self.gamma),
            ));
        }
        for (name, v) in [
            ("value_tolerance", self.value_tolerance),
            ("advantage_tolerance", self.advantage_tolerance),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(Error::param(
                    name,
                    format!("must be finite and > 0, got {v}"),
                ));
            }
        }
        for (name, v) in [
            ("value_round", self.value_round),
            ("advantage_round", self.advantage_round),
            ("convergence", self.convergence),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(Error::param(
                    name,
                    format!("must be finite and >= 0, got {v}"),
                ));
            }
        }
        for (name, v) in [
            ("value_sweeps", self.value_sweeps),
            ("value_max_rank", self.value_max_rank),
            ("value_oversample", self.value_oversample),
            ("advantage_max_rank", self.advantage_max_rank),
            ("cross_sweeps", self.cross_sweeps),
            ("beam", self.beam),
        ] {
            if v == 0 {
                return Err(Error::param(name, "must be >= 1, got 0"));
            }
        }
        if self.max_seconds.is_nan() || self.max_seconds <= 0.0 {
            return Err(Error::param(
                "max_seconds",
                format!("must be > 0, got {}", self.max_seconds),
            ));
        }
        if self.test_steps == Some(0) {
            return Err(Error::param("test_steps", "must be >= 1, got 0"));
        }
        Ok(())
    }
}

setters!(TtpiParams {
    gamma: f64,
    value_sweeps: usize,
    value_tolerance: f64,
    advantage_tolerance: f64,
    value_round: f64,
    advantage_round: f64,
    value_max_rank: usize,
    value_oversample: usize,
    advantage_max_rank: usize,
    cross_sweeps: usize,
    value_kick: usize,
    advantage_kick: usize,
    beam: usize,
    max_iterations: usize,
    max_seconds: f64,
    convergence: f64,
    test_starts: usize,
    test_steps: Option<usize>,
    seed: u64,
});
