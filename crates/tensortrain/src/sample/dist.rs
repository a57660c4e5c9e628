//! [`TtDistribution`]: construction, normalizer, probabilities (thesis 2.9.1).

use super::marginal::{linear_marginal, squared_marginal};
use crate::error::{Error, Result};
use crate::tt::{Core, TensorTrain};

/// Dense tensors up to this many entries are scanned entry by entry when a TT is declared
/// nonnegative ([`DensityKind::Linear`]); larger ones are checked through their univariate
/// marginals only.
pub const LINEAR_FULL_CHECK_ENTRIES: usize = 1 << 20;

/// How a TT `P` defines a distribution over its grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DensityKind {
    /// `Pr(x) = P(x)^2 / Z` with `Z = sum_x P(x)^2` (the thesis's TT distribution, eq. 2.14):
    /// any real TT is valid.
    Squared,
    /// `Pr(x) = P(x) / Z` with `Z = sum_x P(x)`, for a TT the caller states is nonnegative
    /// (checked up to roundoff, see [`TtDistribution::new`]).
    Linear,
}

/// A probability distribution over the grid of a TT, ready for sampling.
///
/// Internally the TT is rescaled so that it is already normalized (`sum P^2 = 1` for
/// [`DensityKind::Squared`], `sum P = 1` for [`DensityKind::Linear`]); the logarithm of the
/// removed scale is kept apart, so the normalizer may lie far outside the range of `f64`.
#[derive(Clone, Debug)]
pub struct TtDistribution {
    pub(super) kind: DensityKind,
    /// Squared: cores `1..d` right-orthogonal, core 0 of unit Frobenius norm (so every
    /// backward product `beta^k` of Algorithm 1 is the identity). Linear: cores scaled so
    /// that the total sum is 1 and every suffix-sum vector has its largest entry in `[1, 2)`.
    pub(super) tt: TensorTrain,
    pub(super) log_z: f64,
    /// Linear only: `cond[k]` is the `r_{k-1} x n_k` column-major matrix
    /// `H_k[a, i] = sum_b G_k[a, i, b] s_{k+1}[b]`, `s_{k+1}` the suffix-sum vector of the
    /// axes after `k` (the boundary vector of Algorithm 1 for a linear density).
    pub(super) cond: Vec<Vec<f64>>,
    /// Linear only: relative tolerance below which negative masses count as roundoff.
    pub(super) neg_tol: f64,
}

/// `2^e` as an exact `f64` (e in the normal range).
#[inline]
pub(super) fn pow2(e: i32) -> f64 {
    2f64.powi(e)
}

/// Exponent `e` with `2^e <= m < 2^(e+1)` for finite `m > 0`, clamped to the normal range.
#[inline]
pub(super) fn exponent(m: f64) -> i32 {
    (m.log2().floor() as i32).clamp(-1021, 1021)
}

/// Default relative tolerance for negative values of a [`DensityKind::Linear`] TT: an entry
/// (or conditional mass) is a sum of `r^2`-term products over `d` cores, each carrying
/// `O(d eps)` relative error, so `64 eps d r^2` times the largest value bounds roundoff.
pub fn linear_roundoff_tol(ndim: usize, max_rank: usize) -> f64 {
    64.0 * f64::EPSILON * (ndim * max_rank * max_rank) as f64
}

impl TtDistribution {
    /// The distribution of `tt` under `kind`.
    ///
    /// [`DensityKind::Squared`]: a right-orthogonalized copy (`O(d n r^3)`).
    /// [`DensityKind::Linear`]: suffix sums (`O(d n r^2)`), then the nonnegativity checks: every
    /// univariate marginal must be nonnegative up to `tol` times its largest entry, and when the
    /// tensor has at most [`LINEAR_FULL_CHECK_ENTRIES`] entries, every entry must be at least
    /// `-tol` times the largest, `tol = `[`linear_roundoff_tol`].
    ///
    /// # Errors
    /// [`Error::InvalidParam`] (`tt`) if an entry is not finite, the TT is zero (Squared), its
    /// sum is not positive (Linear), or it is clearly not nonnegative (Linear; the message
    /// names the axis and index or the multi-index).
    pub fn new(tt: &TensorTrain, kind: DensityKind) -> Result<Self> {
        let tol = linear_roundoff_tol(tt.ndim(), tt.max_rank());
        Self::with_tolerance(tt, kind, tol)
    }

    /// [`TtDistribution::new`] with [`DensityKind::Squared`].
    ///
    /// # Errors
    /// As [`TtDistribution::new`].
    pub fn squared(tt: &TensorTrain) -> Result<Self> {
        Self::new(tt, DensityKind::Squared)
    }

    /// [`TtDistribution::squared`] for a TT whose cores `1..d` are already right-orthogonal
    /// (a model kept in that form, conditioned on leading axes): the orthogonalization, the
    /// `O(d n r^3)` part of [`TtDistribution::squared`], is skipped and only core 0 is
    /// normalized. If the cores are not right-orthogonal the samples and the normalizer are
    /// wrong (not checked, that would cost as much as orthogonalizing).
    ///
    /// # Errors
    /// As [`TtDistribution::new`].
    pub fn squared_right_orthogonal(tt: &TensorTrain) -> Result<Self> {
        check_finite(tt)?;
        Self::build_squared(tt, false)
    }

    /// [`TtDistribution::new`] with [`DensityKind::Linear`].
    ///
    /// # Errors
    /// As [`TtDistribution::new`].
    pub fn linear(tt: &TensorTrain) -> Result<Self> {
        Self::new(tt, DensityKind::Linear)
    }

    /// The linear density of a TT that may take negative values, for search rather than
    /// exact sampling: negative conditional masses count as zero (`Pr(x_k | x_<k) ∝
    /// max(p(x_k), 0)`, `p` the conditional of [`DensityKind::Linear`]), and a conditional
    /// with no positive mass at all falls back to `|p|`. For a nonnegative TT the samples
    /// follow `P / Z` exactly, as [`TtDistribution::linear`]; for a cross approximation of a
    /// nonnegative function with small negative lobes they follow it up to those lobes.
    ///
    /// Per sample and axis, drawing reads one `r_{k-1} x n_k` matrix and one `r_{k-1} x
    /// r_k` slice (`2 r (n + r)` flops), against the whole `r n r` core for
    /// [`DensityKind::Squared`], so a lone sample of a large model is `n / 2` to `n` times
    /// cheaper.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] (`tt`) if an entry is not finite or the TT's sum is not
    /// positive.
    pub fn linear_clamped(tt: &TensorTrain) -> Result<Self> {
        check_finite(tt)?;
        Self::build_linear(tt, f64::INFINITY)
    }

    /// [`TtDistribution::new`] with an explicit relative tolerance for negative values of a
    /// Linear TT (e.g. `1e-6` for a cross approximation of a nonnegative function, whose
    /// small entries carry the approximation error). Negative values within the tolerance are
    /// treated as zero mass. Ignored for Squared.
    ///
    /// # Errors
    /// As [`TtDistribution::new`]; [`Error::InvalidParam`] (`neg_tol`) if it is negative or
    /// not finite.
    pub fn with_tolerance(tt: &TensorTrain, kind: DensityKind, neg_tol: f64) -> Result<Self> {
        if !(neg_tol.is_finite() && neg_tol >= 0.0) {
            return Err(Error::param(
                "neg_tol",
                format!("must be finite and >= 0, got {neg_tol}"),
            ));
        }
        check_finite(tt)?;
        match kind {
            DensityKind::Squared => Self::build_squared(tt, true),
            DensityKind::Linear => Self::build_linear(tt, neg_tol),
        }
    }

    /// With `orthogonalize` false, cores `1..d` must be right-orthogonal already; they are
    /// left untouched (their entries are at most 1) and only core 0 is pre-scaled.
    fn build_squared(tt: &TensorTrain, orthogonalize: bool) -> Result<Self> {
        // Exact power-of-two pre-scaling keeps the orthogonalized core 0 (which receives the
        // whole norm) in range; the exponents go to the log of the normalizer.
        let mut cores = tt.cores();
        let mut exp = 0i64;
        let scaled = if orthogonalize { cores.len() } else { 1 };
        for c in &mut cores[..scaled] {
            let m = c.data.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if m == 0.0 {
                return Err(Error::param(
                    "tt",
                    "the TT is zero: it defines no distribution",
                ));
            }
            let e = exponent(m);
            let f = pow2(-e);
            c.data.iter_mut().for_each(|v| *v *= f);
            exp += i64::from(e);
        }
        let mut q = TensorTrain::from_cores(cores)?;
        if orthogonalize {
            q.orthogonalize_right();
        }
        let mut c0 = q.core(0).to_owned();
        let norm = frobenius(&c0.data);
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(Error::param(
                "tt",
                "the TT is zero: it defines no distribution",
            ));
        }
        c0.data.iter_mut().for_each(|v| *v /= norm);
        q.set_core(0, c0)?;
        let log_norm = norm.ln() + exp as f64 * std::f64::consts::LN_2;
        Ok(TtDistribution {
            kind: DensityKind::Squared,
            tt: q,
            log_z: 2.0 * log_norm,
            cond: Vec::new(),
            neg_tol: 0.0,
        })
    }

    fn build_linear(tt: &TensorTrain, neg_tol: f64) -> Result<Self> {
        let d = tt.ndim();
        let mut cores = tt.cores();
        let mut exp = 0i64;
        // Right to left: s_k = (sum_i G_k[:, i, :]) s_{k+1}, core k rescaled by 2^-e so that
        // max |s_k| lies in [1, 2).
        let mut s = vec![1.0];
        let mut suffix = vec![Vec::new(); d + 1];
        suffix[d] = s.clone();
        for k in (0..d).rev() {
            let c = &mut cores[k];
            let mut t = slice_sum_times(c, &s);
            let m = t.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if m == 0.0 {
                return Err(Error::param(
                    "tt",
                    format!(
                        "the sums over axes {k}..{d} vanish, so the TT sums to zero: it \
                         defines no distribution"
                    ),
                ));
            }
            let e = exponent(m);
            let f = pow2(-e);
            c.data.iter_mut().for_each(|v| *v *= f);
            t.iter_mut().for_each(|v| *v *= f);
            exp += i64::from(e);
            suffix[k] = t.clone();
            s = t;
        }
        let z0 = s[0];
        if z0 <= 0.0 {
            return Err(Error::param(
                "tt",
                format!(
                    "the TT sums to {z0:e} x 2^{exp} <= 0: not a nonnegative density \
                     (use DensityKind::Squared for signed TTs)"
                ),
            ));
        }
        cores[0].data.iter_mut().for_each(|v| *v /= z0);
        suffix[0] = vec![1.0];
        let cond: Vec<Vec<f64>> = (0..d)
            .map(|k| right_contract(&cores[k], &suffix[k + 1]))
            .collect();
        let norm_tt = TensorTrain::from_cores(cores)?;
        let dist = TtDistribution {
            kind: DensityKind::Linear,
            tt: norm_tt,
            log_z: z0.ln() + exp as f64 * std::f64::consts::LN_2,
            cond,
            neg_tol,
        };
        // `linear_clamped` (an infinite tolerance) accepts negative values.
        if neg_tol.is_finite() {
            dist.check_nonnegative()?;
        }
        Ok(dist)
    }

    /// The univariate-marginal and (small tensors) entrywise checks of a Linear TT.
    fn check_nonnegative(&self) -> Result<()> {
        let tt = &self.tt;
        let d = tt.ndim();
        // Prefix row vector l_k = prod_{j<k} (sum_i G_j[:, i, :]), rescaled (positive factor).
        let mut l = vec![1.0];
        for k in 0..d {
            let c = tt.core(k);
            let h = &self.cond[k];
            let marg: Vec<f64> = (0..c.n)
                .map(|i| (0..c.r0).map(|a| l[a] * h[a + c.r0 * i]).sum())
                .collect();
            let m = marg.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v));
            if let Some((i, &v)) = marg
                .iter()
                .enumerate()
                .find(|(_, &v)| v < -self.neg_tol * m.abs())
            {
                return Err(Error::param(
                    "tt",
                    format!(
                        "not nonnegative: the marginal of axis {k} at index {i} is {v:e} \
                         (its largest value is {m:e}): the TT takes negative values, so it is \
                         no density for linear sampling; sample its square instead \
                         (DensityKind::Squared), which any TT supports"
                    ),
                ));
            }
            let mut next = vec![0.0; c.r1];
            for (b, o) in next.iter_mut().enumerate() {
                for i in 0..c.n {
                    for (a, la) in l.iter().enumerate() {
                        *o += la * c.at(a, i, b);
                    }
                }
            }
            let mx = next.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if mx > 0.0 {
                let f = pow2(-exponent(mx));
                next.iter_mut().for_each(|v| *v *= f);
            }
            l = next;
        }
        if tt.numel().is_some_and(|n| n <= LINEAR_FULL_CHECK_ENTRIES) {
            let full = tt.full()?;
            let mx = full.iter().fold(0.0f64, |m, &v| m.max(v));
            if let Some(p) = full.iter().position(|&v| v < -self.neg_tol * mx) {
                let idx = unravel(p, tt.modes());
                return Err(Error::param(
                    "tt",
                    format!(
                        "not nonnegative: the entry at {idx:?} is {:e} times the largest \
                         entry: the TT takes negative values, so it is no density for \
                         linear sampling; sample its square instead (DensityKind::Squared), \
                         which any TT supports",
                        full[p] / mx
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Number of axes `d`.
    pub fn ndim(&self) -> usize {
        self.tt.ndim()
    }
    /// Mode sizes.
    pub fn modes(&self) -> &[usize] {
        self.tt.modes()
    }
    /// How the TT defines the distribution.
    pub fn kind(&self) -> DensityKind {
        self.kind
    }
    /// `ln Z`, with `Z = sum_x P(x)^2` (Squared) or `sum_x P(x)` (Linear) over the grid;
    /// finite even where `Z` over- or underflows.
    pub fn log_normalizer(&self) -> f64 {
        self.log_z
    }
    /// `Z = exp(log_normalizer())` (saturates to `inf` or `0` outside the range of `f64`).
    pub fn normalizer(&self) -> f64 {
        self.log_z.exp()
    }
    /// The normalized TT the distribution samples from: `Pr(x) = T(x)^2` (Squared, `T`
    /// right-orthogonal with unit norm) or `Pr(x) = T(x)` (Linear, `T` sums to 1).
    pub fn normalized_tt(&self) -> &TensorTrain {
        &self.tt
    }

    /// The normalized probability `Pr(idx)` of one multi-index (a Linear TT's roundoff-level
    /// negative values give 0).
    ///
    /// # Errors
    /// [`Error::Shape`] for a wrong length or an out-of-range index.
    pub fn prob(&self, idx: &[usize]) -> Result<f64> {
        self.tt.check_idx(idx, 0)?;
        let v = self.tt.eval(idx);
        Ok(match self.kind {
            DensityKind::Squared => v * v,
            DensityKind::Linear => v.max(0.0),
        })
    }

    /// The normalized marginal distribution of the kept axes (given in any order; the result
    /// has them in increasing order), as a TT: `M(x_keep) = sum_{x_rest} Pr(x)`, summing to 1.
    ///
    /// Linear: the slice sums of the summed axes folded into the kept cores
    /// ([`TensorTrain::sum_axes`]). Squared: the TT of `P^2`, whose slices are the Kronecker
    /// products `G_k[:, i, :] (x) G_k[:, i, :]`, contracted over the summed axes without
    /// forming it on them: a leading run of summed axes is the matrix recursion
    /// `V <- sum_i G_i^T V G_i` and a trailing run `U <- sum_i G_i U G_i^T` (`O(n r^3)` per
    /// axis); a run between two kept axes needs the `r^2 x r^2` matrices
    /// `sum_i G_i (x) G_i` (`O(n r^4)` memory-light, `O(r^6)` per product). Kept cores have
    /// ranks up to `r^2` before the final rounding (relative accuracy `64 eps r sqrt(d)`).
    ///
    /// # Errors
    /// [`Error::Shape`] if `keep` is empty, has a repeated axis or an axis out of range.
    pub fn marginal(&self, keep: &[usize]) -> Result<TensorTrain> {
        let d = self.ndim();
        if keep.is_empty() {
            return Err(Error::shape(
                "marginal: keep at least one axis (the marginal over no axes is the scalar 1)",
            ));
        }
        let mut kept = keep.to_vec();
        kept.sort_unstable();
        for w in kept.windows(2) {
            if w[0] == w[1] {
                return Err(Error::shape(format!(
                    "marginal: axis {} is given twice",
                    w[0]
                )));
            }
        }
        if let Some(&k) = kept.last().filter(|&&k| k >= d) {
            return Err(Error::shape(format!(
                "marginal: axis {k} is out of range for a distribution with ndim = {d}"
            )));
        }
        let tol = 64.0 * f64::EPSILON * self.tt.max_rank() as f64 * (d as f64).sqrt();
        match self.kind {
            DensityKind::Squared => squared_marginal(&self.tt, &kept, tol),
            DensityKind::Linear => linear_marginal(&self.tt, &kept, tol),
        }
    }
}

/// `sqrt(sum v^2)` without overflow.
fn frobenius(v: &[f64]) -> f64 {
    let m = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    m * v.iter().map(|x| (x / m) * (x / m)).sum::<f64>().sqrt()
}

/// `t[a] = sum_i sum_b G[a, i, b] s[b]`.
fn slice_sum_times(c: &Core, s: &[f64]) -> Vec<f64> {
    let h = right_contract(c, s);
    let mut t = vec![0.0; c.r0];
    for i in 0..c.n {
        for (a, ta) in t.iter_mut().enumerate() {
            *ta += h[a + c.r0 * i];
        }
    }
    t
}

/// `H[a + r0 i] = sum_b G[a, i, b] s[b]` (the left unfolding times `s`).
fn right_contract(c: &Core, s: &[f64]) -> Vec<f64> {
    let m = c.r0 * c.n;
    let mut h = vec![0.0; m];
    for (b, &sb) in s.iter().enumerate() {
        for (o, g) in h.iter_mut().zip(&c.data[m * b..m * (b + 1)]) {
            *o += g * sb;
        }
    }
    h
}

/// C-order multi-index of flat position `p`.
pub(super) fn unravel(mut p: usize, modes: &[usize]) -> Vec<usize> {
    let mut idx = vec![0; modes.len()];
    for (k, &n) in modes.iter().enumerate().rev() {
        idx[k] = p % n;
        p /= n;
    }
    idx
}

/// Every core entry finite, or an error naming the core and position.
fn check_finite(tt: &TensorTrain) -> Result<()> {
    for k in 0..tt.ndim() {
        if let Some(p) = tt.core(k).data.iter().position(|v| !v.is_finite()) {
            return Err(Error::param(
                "tt",
                format!("core {k} holds a non-finite entry at flat position {p}"),
            ));
        }
    }
    Ok(())
}
