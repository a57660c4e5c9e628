//! The parameters, workspace and results of the online phase of the TTGO pipeline
//! ([`TtgoModel::query`](super::TtgoModel::query); see [`super`], the pipeline module docs).

use crate::domain::Interp;
use crate::error::{Error, Result};
use crate::sample::DensityKind;
use crate::ttgo::local::LocalParams;
use crate::ttgo::search::SearchWorkspace;
use std::fmt;

/// Buffers that repeated queries reuse
/// ([`TtgoModel::query_with`](super::TtgoModel::query_with)), so that an online loop does
/// not allocate the search's large blocks again at every query.
#[derive(Debug, Default)]
pub struct QueryWorkspace {
    pub(super) search: SearchWorkspace,
}

impl QueryWorkspace {
    /// Empty buffers (they grow on first use).
    pub fn new() -> Self {
        Self::default()
    }
}

/// How candidates are generated from the conditioned model.
#[derive(Clone, Debug, PartialEq)]
pub enum SearchMethod {
    /// Prioritized sampling (Algorithm 4): `samples` draws with priority `alpha` in [0, 1).
    Sample {
        /// Sample priority; 0 is exact sampling.
        alpha: f64,
        /// Number of samples `N`.
        samples: usize,
        /// Seed.
        seed: u64,
    },
    /// Deterministic top-k search (Algorithm 5).
    TopK {
        /// Candidates returned by the search.
        k: usize,
        /// Beam width `N >= k`.
        beam: usize,
    },
}

/// How the candidates to refine are chosen among the re-scored ones.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Selection {
    /// The best by true cost, skipping any within `radius` (box-normalized: each decision
    /// axis scaled to `[0, 1]`, max-norm) of one already chosen: candidates spread over the
    /// distinct basins instead of crowding into the heaviest mode, so that the refined
    /// solutions are one per basin found.
    Diverse {
        /// Exclusion radius in `[0, 1]`.
        radius: f64,
    },
    /// The best by true cost, wherever they are.
    Best,
}

/// Default number of candidates of the top-k search: enough that every mode of a multimodal
/// density contributes some (Himmelblau with four equal minima: 10 candidates fall into two
/// modes, 100 cover all four).
pub const DEFAULT_CANDIDATES: usize = 100;
/// Default beam of the top-k search.
pub const DEFAULT_QUERY_BEAM: usize = 100;
/// Default [`QueryParams::min_relative_density`]: `exp(-AUTO_BETA_LOG)`, about 0.7%.
pub const DEFAULT_MIN_RELATIVE_DENSITY: f64 = 0.006_737_946_999_085_467;
/// Default [`QueryParams::explore_samples`].
pub const DEFAULT_EXPLORE_SAMPLES: usize = 100;
/// Default [`QueryParams::keep`]: candidates refined.
pub const DEFAULT_KEEP: usize = 16;
/// Default exclusion radius of [`Selection::Diverse`]: 5% of each axis, so that up to 20
/// distinct basins per axis can each get a candidate.
pub const DEFAULT_SELECTION_RADIUS: f64 = 0.05;

/// Parameters of one online query.
///
/// The defaults return one refined solution per distinct basin found: the top-k search
/// proposes [`DEFAULT_CANDIDATES`] grid points and [`DEFAULT_EXPLORE_SAMPLES`] exact samples
/// add some from every mode with mass, the [`DEFAULT_KEEP`] best by true cost that are at
/// least [`DEFAULT_SELECTION_RADIUS`] apart are refined, and refined solutions that reach the
/// same point are merged. The knobs: [`QueryParams::search`] (how many candidates, or
/// prioritized sampling), [`QueryParams::explore_samples`], [`QueryParams::keep`] (how many
/// to refine),
/// [`QueryParams::select`] (spread or best), [`QueryParams::diversity`] (when two refined
/// solutions count as one).
#[derive(Clone, Debug)]
pub struct QueryParams {
    /// Candidate generation.
    pub search: SearchMethod,
    /// Exact samples of the model (Algorithm 1, `Pr ∝ P^2`, or `max(P, 0)` with
    /// [`QueryParams::density`] linear) added to the search's candidates: the top-k values of a multimodal density crowd into its widest modes
    /// (Himmelblau with task (3.9, 6.3): the 100 largest grid values lie in three of its four
    /// basins), while samples reach every mode in proportion to its mass. 0: none.
    pub explore_samples: usize,
    /// Seed of [`QueryParams::explore_samples`].
    pub seed: u64,
    /// How many re-scored candidates to refine (at most).
    pub keep: usize,
    /// How those are chosen.
    pub select: Selection,
    /// Refine with the local solver.
    pub refine: bool,
    /// Local solver parameters.
    pub local: LocalParams,
    /// Refined solutions closer than this radius (box-normalized, max-norm) to a better one
    /// are dropped; `None`: [`super::DEDUP_RADIUS`], i.e. only solutions that reached the same point.
    pub diversity: Option<f64>,
    /// Refined solutions whose density is below this fraction of the best solution's are
    /// dropped (they lie outside every mode: points of the flat background where the local
    /// solver had nothing to descend). Default [`DEFAULT_MIN_RELATIVE_DENSITY`], the density
    /// at a typical point of the box when `beta` was chosen from the cost's scale; 0 keeps
    /// all. Needs the model's transform
    /// ([`TtgoModel::resolved_transform`](super::TtgoModel::resolved_transform)); without
    /// it nothing is dropped.
    pub min_relative_density: f64,
    /// Interpolation used to condition on task values between nodes.
    pub interp: Interp,
    /// The distribution that sampling draws from ([`SearchMethod::Sample`] and
    /// [`QueryParams::explore_samples`]): [`DensityKind::Squared`], `Pr ∝ P^2` (the
    /// thesis's Algorithm 4; the default), or [`DensityKind::Linear`], `Pr ∝ max(P, 0)`
    /// ([`crate::sample::TtDistribution::linear_clamped`]): a broader distribution (the
    /// square root of the other's shape) whose draws read one `r x n` matrix and one `r x r`
    /// slice per axis instead of the whole core, so that one sample of a large model costs
    /// a fraction of the squared one's. The top-k search does not depend on it.
    pub density: DensityKind,
}

impl Default for QueryParams {
    fn default() -> Self {
        QueryParams {
            search: SearchMethod::TopK {
                k: DEFAULT_CANDIDATES,
                beam: DEFAULT_QUERY_BEAM,
            },
            explore_samples: DEFAULT_EXPLORE_SAMPLES,
            seed: 0,
            keep: DEFAULT_KEEP,
            select: Selection::Diverse {
                radius: DEFAULT_SELECTION_RADIUS,
            },
            refine: true,
            min_relative_density: DEFAULT_MIN_RELATIVE_DENSITY,
            local: LocalParams::default(),
            diversity: None,
            interp: Interp::Linear,
            density: DensityKind::Squared,
        }
    }
}

impl QueryParams {
    /// Check the parameters (a query checks them before it starts; call this to check them
    /// before the model is built).
    ///
    /// # Errors
    /// [`Error::InvalidParam`] naming the first parameter out of its range.
    pub fn validate(&self) -> Result<()> {
        match self.search {
            SearchMethod::Sample { alpha, samples, .. } => {
                if !(0.0..1.0).contains(&alpha) {
                    return Err(Error::param(
                        "alpha",
                        format!("the sample priority must be in [0, 1), got {alpha}"),
                    ));
                }
                if samples == 0 {
                    return Err(Error::param("samples", "must be at least 1"));
                }
            }
            SearchMethod::TopK { k, beam } => {
                if k == 0 {
                    return Err(Error::param(
                        "k",
                        "the number of candidates must be at least 1",
                    ));
                }
                if beam < k {
                    return Err(Error::param(
                        "beam",
                        format!("the beam ({beam}) must be at least k ({k})"),
                    ));
                }
            }
        }
        if self.keep == 0 {
            return Err(Error::param("keep", "must keep at least one solution"));
        }
        if !(0.0..=1.0).contains(&self.min_relative_density) {
            return Err(Error::param(
                "min_relative_density",
                format!("must be in [0, 1], got {}", self.min_relative_density),
            ));
        }
        if let Selection::Diverse { radius } = self.select {
            if !(0.0..=1.0).contains(&radius) {
                return Err(Error::param(
                    "select",
                    format!("the exclusion radius must be in [0, 1], got {radius}"),
                ));
            }
        }
        if let Some(r) = self.diversity {
            if !(r.is_finite() && r >= 0.0) {
                return Err(Error::param(
                    "diversity",
                    format!("the mode radius must be finite and >= 0, got {r}"),
                ));
            }
        }
        Ok(())
    }
}

/// One solution of a query.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// Decision variables (task axes excluded).
    pub x: Vec<f64>,
    /// True cost at `x` (after refinement, if any).
    pub cost: f64,
    /// The candidate before refinement.
    pub initial_x: Vec<f64>,
    /// True cost of the candidate before refinement.
    pub initial_cost: f64,
}

/// What [`TtgoModel::polish`](super::TtgoModel::polish) returns.
#[derive(Clone, Debug)]
pub struct Polished {
    /// Solutions sorted by cost, best first.
    pub solutions: Vec<Solution>,
    /// Seconds spent re-scoring.
    pub rescore_seconds: f64,
    /// Seconds spent refining and de-duplicating.
    pub refine_seconds: f64,
}

/// What a query returns.
#[derive(Clone, Debug)]
pub struct QueryReport {
    /// Solutions sorted by cost, best first.
    pub solutions: Vec<Solution>,
    /// Distinct candidates the search produced.
    pub candidates: usize,
    /// Seconds spent conditioning.
    pub condition_seconds: f64,
    /// Seconds spent in the TT search.
    pub search_seconds: f64,
    /// Seconds spent re-scoring with the true cost.
    pub rescore_seconds: f64,
    /// Seconds spent refining.
    pub refine_seconds: f64,
    /// Seconds for the whole query.
    pub seconds: f64,
}

impl fmt::Display for QueryReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} solutions from {} candidates; best cost {}; {:.3} ms (condition {:.3}, search \
             {:.3}, re-score {:.3}, refine {:.3})",
            self.solutions.len(),
            self.candidates,
            self.solutions
                .first()
                .map_or("-".to_string(), |s| format!("{:.6e}", s.cost)),
            1e3 * self.seconds,
            1e3 * self.condition_seconds,
            1e3 * self.search_seconds,
            1e3 * self.rescore_seconds,
            1e3 * self.refine_seconds
        )
    }
}
