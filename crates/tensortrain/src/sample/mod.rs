//! TT distributions (thesis 2.9): normalizing constants, marginals, exact and prioritized
//! sampling (Algorithms 1 and 4), and conditioning on any subset of axes, one value or a whole
//! batch of values at once.
//!
//! # Mathematics
//! A TT `P` with cores `G_k` (shape `(r_{k-1}, n_k, r_k)`) on a grid defines
//! - the squared density `Pr(x) = P(x)^2 / Z`, `Z = sum_x P(x)^2` (eq. 2.14,
//!   [`DensityKind::Squared`]), valid for any real TT;
//! - the linear density `Pr(x) = P(x) / Z`, `Z = sum_x P(x)` ([`DensityKind::Linear`]), for a
//!   TT that is nonnegative (checked up to roundoff).
//!
//! Sampling goes axis by axis through the conditionals
//! `Pr(x_k | x_0..x_{k-1}) = sigma_k(x_0..x_k) / sigma_{k-1}(x_0..x_{k-1})` of the marginals
//! `sigma_k`. With `Phi = G_0[:, x_0, :] ... G_{k-1}[:, x_{k-1}, :]` (a row vector, the
//! product of the slices chosen so far):
//! - squared: `sigma_k = Phi G_k[:, x_k, :] beta^{k+1} (Phi G_k[:, x_k, :])^T` with the backward
//!   products `beta^k = sum_i G_k[:, i, :] beta^{k+1} G_k[:, i, :]^T` (eq. 2.15-2.16). The
//!   distribution right-orthogonalizes a copy of the TT, which makes every `beta` the
//!   identity, so `sigma_k = ||Phi G_k[:, x_k, :]||^2`;
//! - linear: `sigma_k = Phi G_k[:, x_k, :] s_{k+1}` with the suffix sums
//!   `s_k = sum_i G_k[:, i, :] s_{k+1}`, `s_d = 1`, precomputed once.
//!
//! Prioritized sampling (Algorithm 4, parameter `alpha` in `[0, 1)`) replaces each conditional
//! `p` by `(p / max p)^(1 / (1 - alpha))`, renormalized.
//!
//! Conditioning (2.9.3) fixes axes at nodes or (by the interpolation of
//! [`TensorTrain::eval_points`](crate::TensorTrain::eval_points)) at continuous values and
//! multiplies the fixed slices into the neighbouring free cores: see
//! [`TensorTrain::condition_idx`](crate::TensorTrain::condition_idx),
//! [`TensorTrain::condition`](crate::TensorTrain::condition) and, for many rows of values at
//! once, [`ConditionedBatch`].
//!
//! # Layout
//! Batches are row-major: [`TtDistribution::sample`] returns `count x d` multi-indices,
//! [`TtDistribution::sample_points`] `count x d` points, [`ConditionedBatch::new`] takes
//! `rows x axes.len()` values. Inside the sampler, `Phi` for a chunk of `m` samples is an
//! `m x r_{k-1}` column-major matrix, advanced by one matrix product with the right
//! unfolding of core `k` (`r_{k-1} x n_k r_k`) per axis.
//!
//! # Example
//! ```
//! use tensortrain::sample::{SampleParams, TtDistribution};
//! use tensortrain::TensorTrain;
//!
//! let tt = TensorTrain::random(&[4, 5, 6], &[3, 3], 1)?;
//! let dist = TtDistribution::squared(&tt)?;
//! let x = dist.sample(1000, &SampleParams::default().seed(7))?;
//! assert_eq!(x.len(), 1000 * 3);
//! let m = dist.marginal(&[0, 2])?; // sums to 1
//! assert!((m.sum() - 1.0).abs() < 1e-12);
//! # Ok::<(), tensortrain::Error>(())
//! ```

mod batch;
mod condition;
mod dist;
mod draw;
mod marginal;
mod params;

pub use batch::{ConditionedBatch, MAX_BLOCK_ENTRIES};
pub use dist::{linear_roundoff_tol, DensityKind, TtDistribution, LINEAR_FULL_CHECK_ENTRIES};
pub use draw::SAMPLE_CHUNK;
pub use params::{SampleParams, DEFAULT_ALPHA, DEFAULT_SEED, DEFAULT_SPREAD};

#[cfg(test)]
mod tests;
