//! The parameters and the report of the offline phase of the TTGO pipeline
//! ([`TtgoModel::build`](super::TtgoModel::build); see [`super`], the pipeline module docs).

use super::{check_task_dims, Transform};
use crate::cross::{CrossParams, CrossReport};
use crate::domain::Interp;
use crate::error::{Error, Result};
use std::fmt;

/// Refined solutions closer than this (box-normalized, max-norm) count as one: 0.1% of each
/// axis. The local solver stops within about `1e-8` of a well-conditioned minimizer, but in a
/// flat valley (a 30-D Rosenbrock) runs from different candidates stop up to `1e-4` apart
/// along it; minima closer than 0.1% of the box are one solution for any practical purpose.
pub const DEDUP_RADIUS: f64 = 1e-3;

/// Default number of nodes per resizable axis after refinement.
pub const DEFAULT_FINE_NODES: usize = 500;

/// Default relative validation tolerance of the cross inside [`TtgoModel::build`](super::TtgoModel::build) (on uniform
/// random points): a model that proposes candidates for a local solver needs the location of
/// the modes, not six digits of the density.
pub const DEFAULT_CROSS_TOLERANCE: f64 = 1e-3;
/// Default [`BuildParams::tolerance`]: 1% relative error where the density is high.
pub const DEFAULT_MODEL_TOLERANCE: f64 = 1e-2;
/// Default [`BuildParams::check_samples`].
pub const DEFAULT_CHECK_SAMPLES: usize = 256;
/// Default [`BuildParams::max_rounds`].
pub const DEFAULT_MAX_ROUNDS: usize = 3;
/// Default [`BuildParams::seed_starts`].
pub const DEFAULT_SEED_STARTS: usize = 32;
/// Default [`BuildParams::seed_samples`].
pub const DEFAULT_SEED_SAMPLES: usize = 1024;

/// Parameters of the offline phase.
#[derive(Clone, Debug)]
pub struct BuildParams {
    /// Number of leading task axes (`0..task_dims`); may be 0.
    pub task_dims: usize,
    /// Cost-to-density map (default `exp(-beta C^2)` with `beta` from the cost's scale).
    pub transform: Transform,
    /// TT-cross parameters (default: [`CrossParams::default`] with tolerance
    /// [`DEFAULT_CROSS_TOLERANCE`]).
    pub cross: CrossParams,
    /// Target relative error of the model where the density is high: on
    /// [`BuildParams::check_samples`] points drawn from the model's own distribution
    /// (`Pr ∝ P^2`, where TTGO's candidates come from). A peaked density is close to zero on
    /// most of the box, so the cross's uniform validation error says little about the modes;
    /// this one does. Above it, the points join the validation set and the pivots and the
    /// cross runs again from where it stopped (a warm start), up to
    /// [`BuildParams::max_rounds`] times.
    pub tolerance: f64,
    /// Points drawn from the model to measure [`BuildParams::tolerance`] (0: no check).
    pub check_samples: usize,
    /// Cross runs at most (`>= 1`).
    pub max_rounds: usize,
    /// Nodes per resizable axis after refinement (`None`: keep the coarse grid). Axes that
    /// already have at least this many nodes are kept. The refined model, about four times
    /// its size while it is normalized, must fit [`memory::limit`](crate::memory::limit) ([`Error::TooLarge`]).
    pub fine_nodes: Option<usize>,
    /// Interpolation used to refine the cores.
    pub refine_interp: Interp,
    /// Shift and scale to `[0, 1]` (4.3.4), which makes the model nonnegative on the grid (as
    /// `Pr ∝ P` needs). Off by default: for the squared distribution `Pr ∝ P^2` that TTGO
    /// samples and searches, the shift lifts the whole floor of the density to
    /// `-p_min / (p_max - p_min)` (about 0.1 when cross leaves `p_min = -0.1 p_max`) and a
    /// large part of the mass then sits far from the modes; without it the model is only scaled
    /// so that its largest value is 1, and small negative lobes weigh `p_min^2` locally.
    pub normalize: bool,
    /// Beam of the extrema search used by the normalization.
    pub extrema_beam: usize,
    /// Pivot seeding: the best [`BuildParams::seed_starts`] of [`BuildParams::seed_samples`]
    /// uniform random points are polished by the local solver on the cost (finite
    /// differences, all variables free) and, snapped to the grid, become the initial pivots
    /// of cross (added to any given in [`BuildParams::cross`]). Densities like
    /// `exp(-C^2)` of a 30-D Rosenbrock are zero to machine precision at random points, so
    /// cross started from random pivots sees the zero function; 0 turns seeding off.
    pub seed_starts: usize,
    /// Uniform random points drawn for pivot seeding and the cost's scale.
    pub seed_samples: usize,
}

impl Default for BuildParams {
    fn default() -> Self {
        BuildParams {
            task_dims: 0,
            transform: Transform::default(),
            cross: CrossParams::default().tolerance(DEFAULT_CROSS_TOLERANCE),
            tolerance: DEFAULT_MODEL_TOLERANCE,
            check_samples: DEFAULT_CHECK_SAMPLES,
            max_rounds: DEFAULT_MAX_ROUNDS,
            fine_nodes: Some(DEFAULT_FINE_NODES),
            refine_interp: Interp::Linear,
            normalize: false,
            extrema_beam: 100,
            seed_starts: DEFAULT_SEED_STARTS,
            seed_samples: DEFAULT_SEED_SAMPLES,
        }
    }
}

impl BuildParams {
    pub(super) fn validate(&self, d: usize) -> Result<()> {
        check_task_dims(self.task_dims, d)?;
        self.transform.validate()?;
        if let Some(n) = self.fine_nodes {
            if n < 2 {
                return Err(Error::param(
                    "fine_nodes",
                    format!("must be at least 2, got {n}"),
                ));
            }
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(Error::param(
                "tolerance",
                format!("must be finite and > 0, got {}", self.tolerance),
            ));
        }
        if self.max_rounds == 0 {
            return Err(Error::param("max_rounds", "must be >= 1, got 0"));
        }
        Ok(())
    }
}

/// What the offline phase did.
#[derive(Clone, Debug)]
pub struct BuildReport {
    /// The last cross run.
    pub cross: CrossReport,
    /// Cross runs (1 + the warm-started reruns after a failed accuracy check).
    pub rounds: usize,
    /// Distinct cost evaluations of all cross runs together.
    pub cross_evals: usize,
    /// Relative error of the model on points drawn from its own distribution (where the
    /// density is high; NaN when the check is off), see [`BuildParams::tolerance`].
    pub model_error: f64,
    /// The transform in use, with its scale (`exp(-0.04*C)`).
    pub transform: String,
    /// What the build chose and why (the scale `beta`, a switched transform...), for people.
    pub notes: Vec<String>,
    /// Seconds for the whole build.
    pub seconds: f64,
    /// Density range `[min, max]` found on the grid before normalization.
    pub density_range: (f64, f64),
    /// Cost evaluations spent on the survey and pivot seeding (not in `cross_evals`).
    pub seed_evals: usize,
    /// Initial pivots the seeding gave cross.
    pub seed_pivots: usize,
}

impl BuildReport {
    /// Whether the model reached [`BuildParams::tolerance`] where the density is high.
    pub fn accurate(&self, tolerance: f64) -> bool {
        self.model_error <= tolerance
    }
}

impl fmt::Display for BuildReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = &self.cross;
        writeln!(
            f,
            "model: P = {} as a TT of ranks {:?}, from {} cost evaluations ({} for the survey) \
             in {:.2} s",
            self.transform,
            c.ranks,
            self.cross_evals + self.seed_evals,
            self.seed_evals,
            self.seconds
        )?;
        if self.model_error.is_nan() {
            write!(
                f,
                "accuracy: {} relative error on random points of the box",
                pct(c.validation_error)
            )?;
        } else {
            write!(
                f,
                "accuracy: {} relative error where the density is high (points drawn from the \
                 model), {} on random points of the box",
                pct(self.model_error),
                pct(c.validation_error)
            )?;
        }
        if self.rounds > 1 {
            write!(f, "; {} cross runs", self.rounds)?;
        }
        let (lo, hi) = self.density_range;
        if hi > 0.0 && lo < -1e-3 * hi {
            write!(
                f,
                "\nnote: the model dips to {} of its peak in places (approximation error; \
                 sampling and search use P^2, where such dips weigh little)",
                pct(lo / hi)
            )?;
        }
        for n in &self.notes {
            write!(f, "\nnote: {n}")?;
        }
        Ok(())
    }
}

/// A ratio as a percentage with two significant digits (`0.41%`, `12%`).
pub(super) fn pct(r: f64) -> String {
    if !r.is_finite() {
        return format!("{r}");
    }
    let p = 100.0 * r;
    if p.abs() >= 10.0 {
        format!("{p:.0}%")
    } else if p.abs() >= 1.0 {
        format!("{p:.1}%")
    } else if p.abs() >= 1e-3 {
        let digits = (1 - p.abs().log10().floor() as i32).max(0) as usize;
        format!("{p:.digits$}%")
    } else {
        format!("{p:.1e}%")
    }
}
