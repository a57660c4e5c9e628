//! Deterministic top-k search over a TT distribution (thesis 4.3.2, Algorithm 5).
//!
//! Given a TT `P` on the grid `n_0 x ... x n_{d-1}`, [`top_k`] looks for the multi-indices of
//! largest `|P|`, i.e. the modes of the TT distribution `Pr(x) ∝ P(x)^2` (thesis eq. 2.14).
//!
//! # Mathematics
//!
//! With cores `G_k` and `Phi_m = G_0[x_0] ... G_m[x_m]` (a row vector of length `r_{m+1}`), the
//! marginal mass of a prefix is
//!
//! ```text
//! pi^m(x_0..x_m) = sum over x_{m+1}.. of P(x)^2 = Phi_m beta^{m+1} Phi_m^T,
//! beta^{k} = sum_i G_k[i] beta^{k+1} G_k[i]^T,   beta^{d} = 1.
//! ```
//!
//! After right-orthogonalizing cores `1..d` ([`PreparedTt`]) every `beta` is the identity and
//! `pi^m = ||Phi_m||^2`. The search keeps a beam of at most `N` prefixes. At axis `m` every
//! prefix is extended by each `i` of `0..n_m`, the children are ranked by
//!
//! ```text
//! pi_hat = q pi^m,   q = 1 if the child is a strict local peak of pi^m along axis m
//!                          (larger than both neighbours; at an end, than its one
//!                          neighbour), or the axis is discrete; q = epsilon otherwise,
//! ```
//!
//! and the best `N` survive (ties: the parent of larger mass, then the smaller index). The
//! peak weight keeps the beam from spending its width on the shoulders of one peak and so
//! preserves secondary modes. Sweep `s = 1, 2, ..` of Algorithm 5 fixes the first `s` axes to
//! the best candidate found so far and runs the beam again over the rest; the final beams of
//! all sweeps form a pool. The `K` best distinct multi-indices of the pool by `|P|` then get
//! up to [`SearchParams::coordinate_sweeps`] coordinate-wise passes (each axis in turn moves
//! to the exact best index with the others fixed); the result is the `K` best distinct
//! candidates, sorted by `|P|` descending, ties by the multi-index.
//!
//! The beam is exact (returns the true argmax) when `N` is at least the number of prefixes
//! of length `d - 1`; the returned top-`K` list is the exact top `K` when `N >= n_0 ... n_{d-1}`.
//!
//! # Complexity
//!
//! Per axis, the beam's `(N x r_{m})` block of row vectors times the right unfolding
//! `r_m x (n_m r_{m+1})` is one matrix product, `O(N n r^2)`, done in blocks of
//! 32, 64, 128, .. parents in order of decreasing mass: a child's mass is at most its parent's,
//! so once `N` children have priority above the next parent's mass the remaining parents are
//! skipped (this prunes when the distribution is concentrated, not on diffuse random TTs).
//! Each coordinate pass costs about as much as one beam pass with `N = K`, plus `O(K d r^2)`
//! for the right states. Preparing (right-orthogonalizing) a TT costs `O(d n r^3)` QR work,
//! several times the beam for `N ~ r`; prepare a model once with [`PreparedTt::new`] and fix
//! leading axes per query with [`PreparedTt::left_vector`] and [`top_k_conditioned`], which
//! needs no re-orthogonalization. Everything is sequential (single-threaded faer products).
//!
//! # Stopping
//!
//! The search always runs its fixed number of beam sweeps; coordinate passes stop early once
//! no candidate moves.
//!
//! ```
//! use tensortrain::ttgo::search::{top_k, SearchParams};
//! use tensortrain::TensorTrain;
//! let tt = TensorTrain::rank1(&[vec![0.1, 0.9, 0.3], vec![0.5, -2.0]]).unwrap();
//! let best = top_k(&tt, &SearchParams::default().top_k(2))?;
//! assert_eq!(best[0].idx, vec![1, 1]);
//! assert!((best[0].value + 1.8).abs() < 1e-12);
//! assert_eq!(best[1].idx, vec![2, 1]);
//! # Ok::<(), tensortrain::Error>(())
//! ```

pub(crate) mod beam;
mod coord;
mod params;
mod prepared;

pub use params::{
    SearchParams, DEFAULT_BEAM, DEFAULT_COORDINATE_SWEEPS, DEFAULT_PEAK_EPSILON, DEFAULT_SWEEPS,
    DEFAULT_TOP_K,
};
pub use prepared::PreparedTt;

use crate::error::{Error, Result};
use crate::memory;
use crate::tt::with_exp;
use crate::TensorTrain;
use prepared::left_step;
use std::collections::BinaryHeap;

/// A candidate optimum: a multi-index and the TT value there.
#[derive(Clone, Debug, PartialEq)]
pub struct Candidate {
    /// Multi-index (0-based, one entry per searched axis).
    pub idx: Vec<usize>,
    /// The TT value `P(idx)` (not its absolute value), as computed by the search from the
    /// prepared cores: equal to `tt.eval(idx)` up to the rounding of the orthogonalization.
    pub value: f64,
}

/// Reusable buffers of the search, so that repeated queries on TTs of the same shape do not
/// allocate their large blocks again.
#[derive(Debug, Default)]
pub struct SearchWorkspace {
    phi: Vec<f64>,
    phi_next: Vec<f64>,
    phi_sorted: Vec<f64>,
    phi_mass: Vec<f64>,
    sorted_mass: Vec<f64>,
    order: Vec<u32>,
    y: Vec<f64>,
    cmass: Vec<f64>,
    heap: BinaryHeap<beam::Entry>,
    sel: Vec<beam::Entry>,
    chunks: Vec<(usize, usize)>,
    back: Vec<u32>,
    back_len: Vec<usize>,
    fin_idx: Vec<usize>,
    fin_val: Vec<f64>,
    c_right: Vec<f64>,
    c_left: Vec<f64>,
    c_z: Vec<f64>,
    c_val: Vec<f64>,
    c_tmp: Vec<f64>,
    /// Parents whose children were ranked / parents in the beams, over the last beam run
    /// (shows the pruning in tests).
    expanded: usize,
    parents: usize,
}

impl SearchWorkspace {
    /// An empty workspace; buffers grow on first use.
    pub fn new() -> Self {
        Self::default()
    }
}

/// The `K` best multi-indices of `|P|` (thesis Algorithm 5), sorted by `|value|` descending.
/// Right-orthogonalizes a copy of `tt` first; see the module docs.
///
/// # Errors
/// [`Error::InvalidParam`] for parameters outside their ranges ([`SearchParams::validate`]);
/// [`Error::Linalg`] if `tt` holds non-finite entries.
pub fn top_k(tt: &TensorTrain, params: &SearchParams) -> Result<Vec<Candidate>> {
    top_k_with(tt, params, &mut SearchWorkspace::new())
}

/// [`top_k`] reusing the buffers of `ws`.
///
/// # Errors
/// As [`top_k`].
pub fn top_k_with(
    tt: &TensorTrain,
    params: &SearchParams,
    ws: &mut SearchWorkspace,
) -> Result<Vec<Candidate>> {
    params.validate(tt.ndim())?;
    let p = PreparedTt::new(tt)?;
    top_k_prepared(&p, params, ws)
}

/// [`top_k`] on a prepared TT (no orthogonalization).
///
/// # Errors
/// [`Error::InvalidParam`] for parameters outside their ranges.
pub fn top_k_prepared(
    p: &PreparedTt,
    params: &SearchParams,
    ws: &mut SearchWorkspace,
) -> Result<Vec<Candidate>> {
    top_k_conditioned(p, &[], params, ws)
}

/// The search over the axes after a fixed prefix: the `K` best multi-indices `y` of
/// `|P(prefix, y)|` (the TT conditioned on its first `prefix.len()` axes, thesis 2.9.3), with
/// no re-orthogonalization of the prepared cores. The candidates hold the free axes only;
/// `SearchParams::continuous`, when given, has one flag per free axis.
///
/// # Errors
/// [`Error::InvalidParam`] for parameters outside their ranges; [`Error::Shape`] if the
/// prefix is as long as the TT or holds an out-of-range index; [`Error::TooLarge`] (`beam`)
/// if the beam's buffers (`beam n r` numbers for the largest axis) exceed [`memory::limit`].
pub fn top_k_conditioned(
    p: &PreparedTt,
    prefix: &[usize],
    params: &SearchParams,
    ws: &mut SearchWorkspace,
) -> Result<Vec<Candidate>> {
    let d = p.ndim();
    if prefix.len() >= d {
        return Err(Error::shape(format!(
            "a prefix of a {d}-axis TT has at most {} indices, got {}",
            d - 1,
            prefix.len()
        )));
    }
    params.validate(d - prefix.len())?;
    let tt = p.tt();
    memory::check(
        "beam",
        beam::workspace_bytes(tt.modes(), tt.ranks(), prefix.len(), params.beam),
    )?;
    let left = p.left_vector(prefix)?;
    Ok(search_from(p, prefix.len(), &left, params, ws))
}

/// Algorithm 5 from the left state `left` at axis `start`.
fn search_from(
    p: &PreparedTt,
    start: usize,
    left: &[f64],
    params: &SearchParams,
    ws: &mut SearchWorkspace,
) -> Vec<Candidate> {
    let tt = p.tt();
    let d = tt.ndim();
    let dfree = d - start;
    let mut pool: Vec<(Vec<usize>, f64)> = Vec::new();
    beam::run(p, start, left, params, ws);
    collect(&mut pool, &[], dfree, ws);
    for s in 1..params.sweeps.min(dfree) {
        let best = best_of(&pool);
        let prefix: Vec<usize> = pool[best].0[..s].to_vec();
        let mut v = left.to_vec();
        for (j, &i) in prefix.iter().enumerate() {
            let c = tt.core(start + j);
            v = left_step(c.data, c.r0, c.n, c.r1, &v, i);
        }
        beam::run(p, start + s, &v, params, ws);
        collect(&mut pool, &prefix, dfree - s, ws);
    }
    let mut pool = distinct_sorted(pool);
    let k = params.top_k.min(pool.len());
    if params.coordinate_sweeps > 0 && k > 0 {
        let mut idx: Vec<usize> = pool[..k].iter().flat_map(|c| c.0.iter().copied()).collect();
        let mut vals = Vec::with_capacity(k);
        coord::improve(
            p,
            start,
            left,
            &mut idx,
            &mut vals,
            params.coordinate_sweeps,
            ws,
        );
        // The improved candidates join the pool beside their starting points, which remain
        // candidates when several starting points climb to the same one.
        let improved: Vec<_> = idx
            .chunks_exact(dfree)
            .map(<[usize]>::to_vec)
            .zip(vals.iter().copied())
            .collect();
        pool.splice(0..0, improved);
        pool = distinct_sorted(pool);
    }
    pool.truncate(params.top_k);
    pool.into_iter()
        .map(|(idx, v)| Candidate {
            idx,
            value: with_exp(v, p.scale_exponent()),
        })
        .collect()
}

/// Append the final beam (behind `prefix`) to the pool.
fn collect(pool: &mut Vec<(Vec<usize>, f64)>, prefix: &[usize], tail: usize, ws: &SearchWorkspace) {
    for (row, &v) in ws.fin_idx.chunks_exact(tail).zip(&ws.fin_val) {
        let mut idx = prefix.to_vec();
        idx.extend_from_slice(row);
        pool.push((idx, v));
    }
}

/// Position of the largest `|value|` (first on ties).
fn best_of(pool: &[(Vec<usize>, f64)]) -> usize {
    let mut best = 0;
    for (j, c) in pool.iter().enumerate() {
        if c.1.abs() > pool[best].1.abs() {
            best = j;
        }
    }
    best
}

/// Distinct multi-indices (the first value seen is kept), by `|value|` descending, ties by
/// multi-index.
fn distinct_sorted(mut pool: Vec<(Vec<usize>, f64)>) -> Vec<(Vec<usize>, f64)> {
    pool.sort_by(|a, b| a.0.cmp(&b.0));
    pool.dedup_by(|a, b| a.0 == b.0);
    pool.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()).then_with(|| a.0.cmp(&b.0)));
    pool
}

#[cfg(test)]
mod tests;
