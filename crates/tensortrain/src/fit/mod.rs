//! Data-driven tensor trains (thesis 2.10): regression and density estimation from samples
//! with a TT of basis weights.
//!
//! The model is a [`TtFunction`] on a [`Domain`] whose axes are usually basis axes
//! ([`crate::basis`]: Legendre, Chebyshev, B-spline, Fourier) or discrete axes (the delta
//! basis), `F(x) = <W, Phi(x)>` (eq. 2.19-2.20): the same model type that cross builds, so
//! a fitted model is evaluated, integrated, conditioned, sampled, searched and saved like
//! any other.
//!
//! # Regression ([`regress`])
//!
//! Minimizes `sum_s (F(x_s) - y_s)^2 + lambda ||G_k||^2` by alternating least squares: one
//! core `G_k` at a time, the others fixed in orthogonal form (left-orthogonal before `k`,
//! right-orthogonal after), so that `F(x_s) = A[s, :] . vec(G_k)` is linear in the core
//! (the layout is below) and the core solves the normal equations
//! `(A^T A + lambda I) g = A^T y` (Cholesky, faer). A *sweep* updates cores `0..d-1` left to
//! right and back. `A^T A` and `A^T y` are accumulated over mini-batches of
//! [`FitParams::batch`] samples, computing features and interface vectors on the fly, so
//! memory is `O(batch P + P^2)` for `P = r n r` whatever the number of samples; groups of
//! batches run on rayon threads and their sums are added in a fixed order, so the model
//! bytes do not depend on the thread count.
//!
//! **Ranks** start at [`FitParams::initial_rank`]; after a sweep whose validation error
//! improved by less than [`FitParams::min_improvement`], every bond below its cap grows by
//! one (zero new columns in core `k`, random new rows in core `k + 1`: the function is
//! unchanged and the next solve can use the new directions). The model returned is the one
//! of the best validation error seen.
//!
//! # Layout
//!
//! Samples are row-major `N x d` (`f64`), targets one per row. A mini-batch of `B` samples
//! keeps, column-major: the features `w_j(x_s)` of every axis (`B x n_j`: `phi(x)` on basis
//! axes, one-hot on discrete axes, the linear stencil on nodal axes), the left interfaces
//! (`B x r_{k-1}`, cores before `k` at `x_s`), the right interfaces (`B x r_k`), and the
//! local design block `A[s, a + r_{k-1} (i + n_k b)] = L[s, a] w_k(x_s)[i] R[s, b]`
//! (`B x P`, `P = r_{k-1} n_k r_k`), whose column index is the position of entry `(a, i, b)`
//! in core `k` (the column-major core layout of [`crate::tt`]). Nothing of size `N x P` is
//! held.
//!
//! **Other losses** ([`regress_loss`]): Huber or absolute residuals by Adam on mini-batches,
//! starting from the least-squares fit.
//!
//! # Density estimation ([`fit_density`])
//!
//! `p(x) = F(x)^2 / Z` with `Z = int F^2` in closed form (eq. 2.21). Internally every axis
//! uses the orthonormalized features `psi = L^{-1} phi` (`M = L L^T` the Gram matrix of the
//! axis), so with the cores outside `k` orthogonal, `Z = ||G_k||^2`. The local problem
//! "maximize the mean of `log (A[s, :] . g)^2` over the unit sphere" is solved by
//! [`FitParams::density_steps`] Riemannian ascent steps per core: the fixed-point step
//! `g <- normalize(mean_s A[s, :] / (A[s, :] . g))` (the stationarity condition of the
//! Lagrangian) when it increases the likelihood, otherwise a projected gradient step with
//! backtracking. With [`FitParams::smoothness`] `lambda > 0` the local objective is the
//! penalized likelihood `mean_s log (A[s, :] . g)^2 - lambda g^T Omega g`, `g^T Omega g =
//! int |grad F|^2 / int F^2` (Good and Gaskins' roughness penalty, a quadratic form of the
//! centre, see `smooth.rs`), and the fixed-point step becomes `normalize(v - lambda Omega g)`;
//! the reported and validated scores stay the plain log-likelihood, so `lambda` can be
//! chosen on the validation split. The weights are mapped back to the basis `phi` and scaled so that `Z = 1`;
//! the model's metadata says `fit.kind = density`. [`Density::sample`] draws from it
//! exactly: sequential conditionals (thesis Algorithm 1) that are quadratic forms in
//! `phi(x_k)`, inverted through their exact CDF.
//!
//! # Stopping (in this order, after each sweep)
//! 1. regression: the validation relative RMSE is at most [`FitParams::tolerance`]
//!    ([`FitStop::Converged`]);
//! 2. [`FitParams::max_sweeps`] sweeps ([`FitStop::MaxSweeps`]);
//! 3. at the rank cap, [`FitParams::patience`] sweeps without a new best validation score
//!    ([`FitStop::NoImprovement`]);
//! 4. the observer returns `Break` ([`FitStop::Observer`]).
//!
//! Errors are relative RMSE `||F - y|| / ||y||` (absolute RMSE when every target is 0);
//! log-likelihoods are means per sample of `log p(x_s)`.
//!
//! # Example
//!
//! ```
//! use tensortrain::basis::BasisKind;
//! use tensortrain::fit::{regress, FitParams};
//! use tensortrain::{Axis, Domain};
//!
//! // y = x0 * x1 + x1^2 on [-1, 1]^2: rank 2 in a Legendre basis of 3 functions.
//! let mut x = Vec::new();
//! let mut y = Vec::new();
//! for i in 0..400 {
//!     let (a, b) = ((i % 20) as f64 / 9.5 - 1.0, (i / 20) as f64 / 9.5 - 1.0);
//!     x.extend([a, b]);
//!     y.push(a * b + b * b);
//! }
//! let dom = Domain::new(vec![Axis::basis(BasisKind::Legendre, -1.0, 1.0, 3)?; 2])?;
//! let (model, report) = regress(&dom, &x, &y, &FitParams::default().max_rank(2))?;
//! // Exact up to the default ridge (1e-12 relative).
//! assert!(report.validation < 1e-9, "{report}");
//! assert!((model.eval_points(&[0.5, -0.5])?[0] - 0.0).abs() < 1e-9);
//! # Ok::<(), tensortrain::Error>(())
//! ```

mod adam;
mod als;
mod cache;
mod data;
mod density;
mod draw;
mod local;
mod params;
mod smooth;
mod stop;

pub use adam::{
    regress_loss, AdamParams, Loss, DEFAULT_ADAM_PATIENCE, DEFAULT_EPOCHS, DEFAULT_LEARNING_RATE,
    DEFAULT_MIN_STEPS,
};
pub use als::{regress, regress_observed, MAX_TARGET};
pub use cache::{
    LocalSolver, AUTO_CG_EARLY_RATIO, AUTO_CG_MIN_WEIGHTS, AUTO_EXACT_MAX_FLOPS,
    DEFAULT_CG_MAX_ITERS, DEFAULT_CG_REDUCTION,
};
pub use data::{data_domain, relative_rmse, smoothness_grid, AxisSpec, AUTO_SMOOTHNESS, DATA_PAD};
pub use density::{fit_density, Density};
pub use params::*;
pub use stop::FitStop;

use crate::domain::{check_coord, Domain};
use crate::error::{Error, Result};
use crate::memory;
use crate::tt::Core;
use crate::TtFunction;
use local::{grow_bond, move_left, rank_caps};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::ops::ControlFlow;

/// The metadata key that marks what a fit produced (`regression` or `density`).
pub const META_FIT_KIND: &str = "fit.kind";

/// Batches per parallel group (the unit whose partial sums are added in a fixed order).
const GROUP_BATCHES: usize = 8;

/// What the observer sees after each sweep (and what the report keeps).
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRecord {
    /// Sweep number, from 1.
    pub sweep: usize,
    /// Ranks `r_0..r_d` during the sweep.
    pub ranks: Vec<usize>,
    /// Training score: relative RMSE (regression) or mean log-likelihood (density).
    pub train: f64,
    /// Validation score, same unit.
    pub validation: f64,
    /// Seconds since the start.
    pub seconds: f64,
}

/// What a fit returns beside the model.
#[derive(Clone, Debug, PartialEq)]
pub struct FitReport {
    /// Why it stopped.
    pub stop: FitStop,
    /// Sweeps run.
    pub sweeps: usize,
    /// Ranks of the returned (best) model.
    pub ranks: Vec<usize>,
    /// Training score of the returned model (relative RMSE or mean log-likelihood).
    pub train: f64,
    /// Validation score of the returned model.
    pub validation: f64,
    /// Samples used for training and for validation.
    pub n_train: usize,
    /// Held-out samples (0 when validating on the training set).
    pub n_validation: usize,
    /// Every sweep, in order.
    pub history: Vec<SweepRecord>,
    /// Conjugate-gradient iterations over all local solves (0 when every local problem was
    /// solved exactly, and for density fits).
    pub local_iterations: usize,
    /// Wall time in seconds.
    pub seconds: f64,
}

impl std::fmt::Display for FitReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} sweeps ({}), ranks {:?}, train {:.3e}, validation {:.3e}, {} + {} samples, {:.2} s",
            self.sweeps,
            self.stop.name(),
            self.ranks,
            self.train,
            self.validation,
            self.n_train,
            self.n_validation,
            self.seconds
        )
    }
}

/// An observer of the sweeps; `Break` stops the fit (the best model so far is returned).
pub type FitObserver<'a> = &'a mut dyn FnMut(&SweepRecord) -> ControlFlow<()>;

/// Check a row-major sample matrix against the domain: shape, finite values (naming the
/// row and column), every coordinate inside its axis.
fn check_points(domain: &Domain, x: &[f64]) -> Result<usize> {
    let d = domain.ndim();
    if x.is_empty() {
        return Err(Error::param("data", "no samples"));
    }
    if !x.len().is_multiple_of(d) {
        return Err(Error::shape(format!(
            "the samples have {} values, not a multiple of the {d} axes",
            x.len()
        )));
    }
    for (r, row) in x.chunks_exact(d).enumerate() {
        for (k, &v) in row.iter().enumerate() {
            if !v.is_finite() {
                return Err(Error::param(
                    "data",
                    format!("row {r}, column {k} is {v}; remove or impute non-finite values"),
                ));
            }
            check_coord(domain.axis(k), k, v).map_err(|e| match e {
                Error::OutOfDomain(m) => Error::OutOfDomain(format!("row {r}: {m}")),
                e => e,
            })?;
        }
    }
    Ok(x.len() / d)
}

/// The split every fit uses: `(train, validation)` row indices of `n` rows, each sorted,
/// `floor(share n)` held out, chosen by `seed` (so a caller can score a fitted model on the
/// same rows).
pub fn holdout(n: usize, share: f64, seed: u64) -> (Vec<usize>, Vec<usize>) {
    split(n, share, seed)
}

/// Deterministic split: `(train, validation)` row indices, each sorted.
fn split(n: usize, share: f64, seed: u64) -> (Vec<usize>, Vec<usize>) {
    let nv = ((n as f64) * share).floor() as usize;
    if nv == 0 {
        return ((0..n).collect(), Vec::new());
    }
    let mut idx: Vec<usize> = (0..n).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ SPLIT_STREAM);
    for i in (1..n).rev() {
        let j = rng.random_range(0..=i);
        idx.swap(i, j);
    }
    let mut val = idx[..nv].to_vec();
    let mut train = idx[nv..].to_vec();
    val.sort_unstable();
    train.sort_unstable();
    (train, val)
}

/// Separates the split's random stream from the initial cores'.
const SPLIT_STREAM: u64 = 0x5eed_5011_7000_0001;

/// The largest local problem `max_k r_{k-1} n_k r_k` at the rank caps: the fewest training
/// samples that determine every core.
pub fn min_samples(modes: &[usize], max_rank: usize) -> usize {
    let caps = rank_caps(modes, max_rank);
    (0..modes.len())
        .map(|k| {
            let r0 = if k == 0 { 1 } else { caps[k - 1] };
            let r1 = if k + 1 == modes.len() { 1 } else { caps[k] };
            r0 * modes[k] * r1
        })
        .max()
        .unwrap_or(1)
}

/// Check that the training set determines the local problems at the largest rank.
fn check_enough(modes: &[usize], p: &FitParams, n: usize, n_train: usize) -> Result<()> {
    let need = min_samples(modes, p.max_rank);
    if n_train < need {
        let total = ((need as f64) / (1.0 - p.validation)).ceil() as usize;
        return Err(Error::param(
            "samples",
            format!(
                "{n} samples ({n_train} for training) are too few for rank {} with modes \
                 {modes:?}: the largest core has {need} weights, so at least {total} samples \
                 are needed ({need} for training); give more samples, or lower the rank or \
                 the basis size",
                p.max_rank
            ),
        ));
    }
    Ok(())
}

/// The initial cores: ranks `initial_rank` (capped); every core holds the coefficients of
/// the constant function 1 on its axis in its diagonal slices (`(a, :, a)`, only `(0, :, 0)`
/// in the end cores), so the start is `F = 1`, plus i.i.d. normal entries of standard
/// deviation `1e-2 / sqrt(r_{k-1} n_k)` everywhere, the directions the first sweeps grow
/// from.
///
/// (A start from random cores alone is a product of `d` random functions, whose overlap
/// with a smooth target shrinks like `n^{-(d-1)/2}`: from 8 variables on, the first sweeps
/// then hardly move and validation stops the fit near the trivial error.)
fn initial_cores(domain: &Domain, p: &FitParams, rng: &mut ChaCha8Rng) -> Result<Vec<Core>> {
    let modes = domain.modes();
    let d = modes.len();
    let caps = rank_caps(&modes, p.initial_rank);
    let mut ranks = vec![1];
    ranks.extend(caps);
    ranks.push(1);
    (0..d)
        .map(|k| {
            let (r0, n, r1) = (ranks[k], modes[k], ranks[k + 1]);
            let scale = 1e-2 / ((r0 * n) as f64).sqrt();
            let mut data: Vec<f64> = (0..r0 * n * r1).map(|_| scale * normal(rng)).collect();
            // The constant on every channel a -> a that both neighbours carry (only channel
            // 0 at the ends), so that what the first and the last cores pick up reaches
            // across the train instead of fading through products of noise.
            let c = constant_coefficients(domain.axis(k))?;
            for a in 0..r0.min(r1) {
                for (i, ci) in c.iter().enumerate() {
                    data[a + r0 * (i + n * a)] += ci;
                }
            }
            Ok(Core { r0, n, r1, data })
        })
        .collect()
}

/// The coefficients `c` of the constant function 1 on an axis: `M c = int phi` (`M` the Gram
/// matrix) on a basis axis (`e_0 sqrt(hi - lo)` for Legendre, all ones for B-splines); all
/// ones on nodal and discrete axes (interpolation weights and one-hot features sum to 1).
pub(crate) fn constant_coefficients(axis: &crate::domain::Axis) -> Result<Vec<f64>> {
    let n = axis.len();
    let crate::domain::Axis::Basis(b) = axis else {
        return Ok(vec![1.0; n]);
    };
    let m = crate::basis::mass_matrix(axis);
    let v = b.integrals();
    let mat = faer::Mat::<f64>::from_fn(n, n, |i, j| m[i * n + j]);
    let llt = mat
        .llt(faer::Side::Lower)
        .map_err(|_| Error::Linalg("the Gram matrix of a basis axis is singular".into()))?;
    let mut c = faer::Mat::<f64>::from_fn(n, 1, |i, _| v[i]);
    faer::linalg::solvers::Solve::solve_in_place(&llt, c.as_mut());
    crate::linalg::clear_avx_upper();
    Ok((0..n).map(|i| c[(i, 0)]).collect())
}

/// A standard normal draw (Box-Muller; the library's only need for one here).
pub(crate) fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    let v: f64 = rng.random();
    (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
}

/// Bring cores `1..d` to right-orthogonal form (centre at core 0).
fn orthogonalize_to_first(cores: &mut [Core]) {
    for k in (1..cores.len()).rev() {
        move_left(cores, k);
    }
}

/// Grow every bond below its cap by one, then restore the centre at core 0.
fn grow(cores: &mut [Core], caps: &[usize], rng: &mut ChaCha8Rng) -> bool {
    let mut grown = false;
    for k in 0..cores.len() - 1 {
        let r = cores[k].r1;
        if r < caps[k] {
            let scale = 1.0 / (r as f64 + 1.0).sqrt();
            grow_bond(cores, k, r + 1, &mut || 1e-2 * scale * normal(rng));
            grown = true;
        }
    }
    if grown {
        orthogonalize_to_first(cores);
    }
    grown
}

fn ranks_of(cores: &[Core]) -> Vec<usize> {
    let mut r = vec![1];
    r.extend(cores.iter().map(|c| c.r1));
    r
}

fn at_cap(cores: &[Core], caps: &[usize]) -> bool {
    cores[..cores.len() - 1]
        .iter()
        .zip(caps)
        .all(|(c, &cap)| c.r1 >= cap)
}

/// Groups of rows: consecutive chunks of `GROUP_BATCHES * batch` rows.
fn groups(rows: &[usize], batch: usize) -> Vec<&[usize]> {
    rows.chunks(batch * GROUP_BATCHES).collect()
}

/// Memory of one local solve: the Gram matrices of a wave of groups and their design blocks.
/// The model of a finished fit, with the metadata `fit.kind = kind`, and its report:
/// `scores` are the returned model's training and validation scores, `counts` the training
/// and validation row counts.
#[allow(clippy::too_many_arguments)]
fn finish(
    cores: Vec<Core>,
    domain: &Domain,
    kind: &str,
    stop: FitStop,
    [train, validation]: [f64; 2],
    [n_train, n_validation]: [usize; 2],
    history: Vec<SweepRecord>,
    local_iterations: usize,
    start: std::time::Instant,
) -> Result<(TtFunction, FitReport)> {
    let tt = crate::tt::TensorTrain::from_cores(cores)?;
    let mut model = TtFunction::new(tt, domain.clone())?;
    model.set_meta(META_FIT_KIND, kind)?;
    let report = FitReport {
        stop,
        sweeps: history.len(),
        ranks: model.ranks().to_vec(),
        train,
        validation,
        n_train,
        n_validation,
        history,
        local_iterations,
        seconds: start.elapsed().as_secs_f64(),
    };
    Ok((model, report))
}

fn check_memory(modes: &[usize], p: &FitParams) -> Result<()> {
    let pmax = min_samples(modes, p.max_rank);
    let threads = rayon::current_num_threads().max(1);
    // The normal equations per thread, then the mini-batch blocks: each part is blamed on
    // the parameter that sizes it.
    let gram = memory::bytes(&[pmax, pmax, threads + 2, 8]);
    memory::check("max_rank", gram)?;
    memory::check(
        "batch",
        gram.saturating_add(memory::bytes(&[p.batch, pmax, threads, 8])),
    )
}

/// Evaluate a fitted model: `F(x)` for a regression, the normalized density `p(x)` for a
/// model whose metadata says `fit.kind = density` ([`Density::values`]).
///
/// # Errors
/// As [`TtFunction::eval_points`].
pub fn fitted_values(model: &TtFunction, x: &[f64]) -> Result<Vec<f64>> {
    if model.meta(META_FIT_KIND) == Some("density") {
        Density::from_model(model.clone())?.values(x)
    } else {
        model.eval_points(x)
    }
}

#[cfg(test)]
mod tests;
