//! Conditioning, search and sampling of a [`TtFunction`]: thin, checked entry points over
//! [`crate::sample`] and [`crate::ttgo::search`] that know the domain (points in and out,
//! which axes are continuous) and reuse the right-orthogonal form when the function has it.
//!
//! On a domain with basis axes ([`crate::basis`]) the search, the distribution and the
//! samplers act on [`TtFunction::projected`] (each basis axis replaced by a uniform axis
//! of [`crate::basis::projection_nodes`] nodes holding `F` there); indices and points they
//! return refer to that projected grid. Conditioning contracts basis cores with `phi(x)`.

use super::TtFunction;
use crate::domain::{Domain, Interp};
use crate::error::{Error, Result};
use crate::memory;
use crate::sample::{ConditionedBatch, DensityKind, SampleParams, TtDistribution};
use crate::ttgo::search::{top_k_prepared, PreparedTt, SearchParams, SearchWorkspace};

/// A point found by a search: its multi-index, its coordinates and the function's value.
#[derive(Clone, Debug, PartialEq)]
pub struct Found {
    /// Multi-index on the grid.
    pub idx: Vec<usize>,
    /// The point (the nodes of `idx`).
    pub x: Vec<f64>,
    /// The TT value there.
    pub value: f64,
}

/// The smallest and the largest value found by [`TtFunction::extrema`].
#[derive(Clone, Debug, PartialEq)]
pub struct FoundRange {
    /// Where the smallest value was found.
    pub min: Found,
    /// Where the largest value was found.
    pub max: Found,
}

impl TtFunction {
    /// The function of the remaining axes (in their order) with the given `(axis, value)`
    /// pairs fixed, interpolating continuous axes with [`TtFunction::interp`] (discrete axes
    /// need a category): `g(y) = f(x)` where `x` joins the fixed values and `y`. Any subset
    /// of axes but all of them (use [`TtFunction::eval_points`]).
    ///
    /// # Errors
    /// [`Error::Shape`] for an axis out of range, given twice, or every axis fixed;
    /// [`Error::OutOfDomain`] for a value outside its axis.
    pub fn condition(&self, fixed: &[(usize, f64)]) -> Result<TtFunction> {
        self.condition_with(fixed, self.interp)
    }

    /// [`TtFunction::condition`] with another interpolation.
    ///
    /// # Errors
    /// As [`TtFunction::condition`].
    pub fn condition_with(&self, fixed: &[(usize, f64)], interp: Interp) -> Result<TtFunction> {
        let (tt, domain) = self.tt.condition(&self.domain, fixed, interp)?;
        let ortho = self.right_orthogonal && is_leading(fixed.iter().map(|f| f.0));
        Ok(TtFunction::derived(tt, domain, self.interp, ortho))
    }

    /// [`TtFunction::condition`] at grid indices: `(axis, index)` pairs.
    ///
    /// # Errors
    /// As [`TtFunction::condition`], and for an index out of range.
    pub fn condition_idx(&self, fixed: &[(usize, usize)]) -> Result<TtFunction> {
        let tt = self.tt.condition_idx(fixed)?;
        let free: Vec<_> = (0..self.ndim())
            .filter(|k| !fixed.iter().any(|f| f.0 == *k))
            .map(|k| self.domain.axis(k).clone())
            .collect();
        let ortho = self.right_orthogonal && is_leading(fixed.iter().map(|f| f.0));
        Ok(TtFunction::derived(
            tt,
            Domain::new(free)?,
            self.interp,
            ortho,
        ))
    }

    /// Condition on many rows of values at once (`values` row-major `rows x axes.len()`,
    /// column `j` holding axis `axes[j]`), without a TT per row: see [`ConditionedBatch`].
    ///
    /// # Errors
    /// As [`ConditionedBatch::new`].
    pub fn condition_batch(&self, axes: &[usize], values: &[f64]) -> Result<ConditionedBatch> {
        ConditionedBatch::new(&self.tt, &self.domain, axes, values, self.interp)
    }

    /// The search parameters with the continuous axes of the domain filled in (when the
    /// caller left `continuous` unset).
    fn search_params(&self, params: &SearchParams) -> SearchParams {
        let mut p = params.clone();
        if p.continuous.is_none() {
            p.continuous = Some(
                self.domain
                    .axes()
                    .iter()
                    .map(|a| !a.is_discrete())
                    .collect(),
            );
        }
        p
    }

    /// The TT prepared for the search: orthogonalized unless it already is.
    pub(crate) fn prepared(&self) -> Result<PreparedTt> {
        if self.right_orthogonal {
            PreparedTt::assume_right_orthogonal(self.tt.clone())
        } else {
            PreparedTt::new(&self.tt)
        }
    }

    fn found(&self, idx: Vec<usize>, value: f64) -> Found {
        Found {
            x: self.domain.point(&idx),
            idx,
            value,
        }
    }

    /// The `params.top_k` grid points of largest `|f|` by the beam search of thesis
    /// Algorithm 5, sorted by `|value|` descending ([`crate::ttgo::search`]); the local-peak
    /// priority applies on the continuous axes of the domain unless `params.continuous` says
    /// otherwise.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for parameters outside their ranges.
    pub fn top_k(&self, params: &SearchParams) -> Result<Vec<Found>> {
        self.top_k_with(params, &mut SearchWorkspace::new())
    }

    /// [`TtFunction::top_k`] reusing the buffers of `ws`.
    ///
    /// # Errors
    /// As [`TtFunction::top_k`].
    pub fn top_k_with(
        &self,
        params: &SearchParams,
        ws: &mut SearchWorkspace,
    ) -> Result<Vec<Found>> {
        if self.domain.has_basis() {
            return self.projected()?.top_k_with(params, ws);
        }
        let p = self.search_params(params);
        p.validate(self.ndim())?;
        let prepared = self.prepared()?;
        Ok(top_k_prepared(&prepared, &p, ws)?
            .into_iter()
            .map(|c| self.found(c.idx, c.value))
            .collect())
    }

    /// The grid point of largest `|f|` (thesis 4.3.2), its value evaluated exactly.
    ///
    /// # Errors
    /// As [`TtFunction::top_k`].
    pub fn argmax_abs(&self, params: &SearchParams) -> Result<Found> {
        if self.domain.has_basis() {
            return self.projected()?.argmax_abs(params);
        }
        let best = self
            .top_k(&params.clone().top_k(1))?
            .into_iter()
            .next()
            .ok_or_else(|| Error::Linalg("the search returned no candidate".into()))?;
        let value = self.tt.eval(&best.idx);
        Ok(Found { value, ..best })
    }

    /// The smallest and the largest value on the grid by two searches (thesis 4.3.3: the
    /// largest `|f|`, then the largest `|f - f(that point)|`).
    ///
    /// # Errors
    /// As [`TtFunction::top_k`].
    pub fn extrema(&self, params: &SearchParams) -> Result<FoundRange> {
        if self.domain.has_basis() {
            return self.projected()?.extrema(params);
        }
        let p = self.search_params(params);
        let e = crate::ttgo::optima::extrema(&self.tt, &p)?;
        Ok(FoundRange {
            min: self.found(e.min.idx, e.min.value),
            max: self.found(e.max.idx, e.max.value),
        })
    }

    /// The TT distribution of this function: `Pr ∝ f^2` ([`DensityKind::Squared`]) or
    /// `Pr ∝ f` for a nonnegative function ([`DensityKind::Linear`]), thesis 2.9.
    ///
    /// # Errors
    /// As [`TtDistribution::new`].
    pub fn distribution(&self, kind: DensityKind) -> Result<TtDistribution> {
        if self.domain.has_basis() {
            return self.projected()?.distribution(kind);
        }
        match kind {
            DensityKind::Squared if self.right_orthogonal => {
                TtDistribution::squared_right_orthogonal(&self.tt)
            }
            _ => TtDistribution::new(&self.tt, kind),
        }
    }

    /// `count` samples of [`TtFunction::distribution`] as points (row-major `count x
    /// ndim`; see [`TtDistribution::sample_points`] for `params.spread`).
    ///
    /// # Errors
    /// As [`TtDistribution::sample_points`]; [`Error::TooLarge`] (`count`) when the samples
    /// would not fit the memory limit ([`crate::memory`]).
    pub fn sample(
        &self,
        count: usize,
        kind: DensityKind,
        params: &SampleParams,
    ) -> Result<Vec<f64>> {
        if self.domain.has_basis() {
            return self.projected()?.sample(count, kind, params);
        }
        // Indices and points, 8 bytes each.
        memory::check("count", memory::bytes(&[count, self.ndim(), 16]))?;
        self.distribution(kind)?
            .sample_points(&self.domain, count, params)
    }

    /// `count` samples as multi-indices (row-major `count x ndim`).
    ///
    /// # Errors
    /// As [`TtFunction::sample`].
    pub fn sample_idx(
        &self,
        count: usize,
        kind: DensityKind,
        params: &SampleParams,
    ) -> Result<Vec<usize>> {
        if self.domain.has_basis() {
            return self.projected()?.sample_idx(count, kind, params);
        }
        memory::check("count", memory::bytes(&[count, self.ndim(), 8]))?;
        self.distribution(kind)?.sample(count, params)
    }
}

/// Whether the axes are exactly `0..len` in some order.
fn is_leading(axes: impl Iterator<Item = usize>) -> bool {
    let mut v: Vec<usize> = axes.collect();
    v.sort_unstable();
    v.iter().enumerate().all(|(i, &k)| i == k)
}
