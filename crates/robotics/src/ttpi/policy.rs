//! The policy `pi(s) = argmax_a A(s, a)` of an advantage TT, for one state or a batch.
//!
//! # Search
//! `A` is a TT over the state axes followed by the action axes. For a state `s` the state
//! cores are contracted with the interpolation stencils of `s` (cubic on continuous axes,
//! exact on discrete ones) into a row vector `q(s)` of length `r_{ds}`. A beam of at most `B`
//! prefixes then runs over the action axes (thesis 5.3, deterministic TTGO adapted to a
//! signed maximum): at action axis `k` every prefix `phi` (a row vector of length `r_{k-1}`)
//! is extended by each node `i` of the axis, the children are ranked by the
//! *mean completion*
//!
//! ```text
//! score(phi, i) = phi G_k[i] w_{k+1},   w_d = 1,   w_k = (1 / n_k) sum_i G_k[i] w_{k+1},
//! ```
//!
//! the value of the prefix averaged over the grid of the remaining action axes (exact on
//! the last axis), and the best `B` survive (ties: the smaller parent, then the smaller
//! node). On the last axis the scores are the exact values `A(s, a)` of the final beam's
//! candidates, and the best of them is the action. The beam is exact (the grid argmax) when
//! `B` is at least the number of grid prefixes of every length below the action dimension;
//! the tests check it against brute force on small grids. [`Policy::refine_action`]
//! optionally refines the continuous actions between nodes (coordinate ascent on the cubic
//! interpolant of `A(s, .)`, module `refine`).
//!
//! `|A|`-based top-k (the library's [`tensortrain::ttgo::search`]) does not fit here: an
//! advantage is mostly negative and its largest magnitude is the *worst* action.
//!
//! # Cost and batching
//! Per state and action axis the ranking is one product of the beam block `(B x r_{k-1})`
//! with the precomputed `r_{k-1} x n_k` matrix `G_k w_{k+1}`, and the survivors' vectors are
//! `B` products with `r_{k-1} x r_k` slices (node-major copies of the cores, so that they are contiguous axpys): `O(B r (n + r))` instead of the `O(B n r^2)` of
//! extending every child. [`Policy::act_batch`] stacks the beams of a chunk of
//! [`BATCH_CHUNK`] states into one matrix and ranks them with one matrix product per action
//! axis (faer), chunks in parallel (rayon, one workspace per thread); the result does not
//! depend on the thread count. [`Policy::act_with`] serves one state with loops and a
//! [`PolicyWorkspace`], allocating nothing.

pub use super::meta::{system_of, tag_model};
use super::system::{check_rows, System};
use crate::error::{Error, Result};
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use kernels::{dot, stencil_into, vecmat_into};
use rayon::prelude::*;
use std::path::Path;
use tensortrain::domain::axis_stencil;
use tensortrain::{Axis, Interp, TtFunction};

/// States per chunk of [`Policy::act_batch`].
pub const BATCH_CHUNK: usize = 128;
/// Default beam width `B`.
pub const DEFAULT_BEAM: usize = 10;
/// Metadata key of the system's name in a saved policy.
pub const META_SYSTEM: &str = "ttpi.system";
/// Metadata key of the number of state axes.
pub const META_STATE_DIM: &str = "ttpi.state_dim";
/// Metadata key of the beam width.
pub const META_BEAM: &str = "ttpi.beam";
/// Prefix of the metadata keys of the system's parameters ([`System::params`]).
pub const META_PARAM: &str = "ttpi.param.";

/// A policy: the advantage TT and the prepared search (see the module docs).
#[derive(Clone, Debug)]
pub struct Policy {
    model: TtFunction,
    ds: usize,
    beam: usize,
    /// The cores node-major: entry `(a, i, b)` at `(i r0 + a) r1 + b`, so that a row
    /// vector times the slice of node `i` is a run of contiguous axpys.
    cores_t: Vec<Vec<f64>>,
    ranks: Vec<usize>,
    modes: Vec<usize>,
    /// For action axis `k`: `G_k w_{k+1}`, column-major `r_{k-1} x n_k`.
    score_mats: Vec<Vec<f64>>,
    /// Refine continuous actions between nodes in [`Policy::act_with`] and
    /// [`Policy::act_batch`] ([`Policy::set_refine`]; off by default).
    refine: bool,
}

/// Scratch memory of the search: sized at construction for a chunk of states, reused.
#[derive(Clone, Debug)]
pub struct PolicyWorkspace {
    cap: usize,
    phi: Vec<f64>,
    phi_next: Vec<f64>,
    prefix: Vec<usize>,
    prefix_next: Vec<usize>,
    scores: Vec<f64>,
    top_s: Vec<f64>,
    top_i: Vec<u32>,
    start: Vec<usize>,
    start_next: Vec<usize>,
    v: Vec<f64>,
    v2: Vec<f64>,
    /// Refinement ([`Policy::refine_action`]): a left and a right vector, a scratch vector,
    /// the node values along one action axis.
    rl: Vec<f64>,
    rr: Vec<f64>,
    rt: Vec<f64>,
    cn: Vec<f64>,
}

impl Policy {
    /// A policy from an advantage model whose first `state_dim` axes are the state.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] (`beam`) for `beam == 0`; (`state_dim`) unless
    /// `1 <= state_dim < ndim`; `TooLarge` (`beam`) when the search's buffers would exceed the
    /// memory limit ([`tensortrain::memory`]).
    pub fn new(advantage: TtFunction, state_dim: usize, beam: usize) -> Result<Self> {
        let d = advantage.ndim();
        if state_dim == 0 || state_dim >= d {
            return Err(Error::param(
                "state_dim",
                format!("must be in 1..{d} (the model has {d} axes), got {state_dim}"),
            ));
        }
        if beam == 0 {
            return Err(Error::param("beam", "must be >= 1, got 0"));
        }
        let tt = advantage.tt();
        // A batch workspace (one per thread): beams of vectors, prefixes and scores.
        let (rmax, nmax) = (tt.max_rank(), tt.modes().iter().copied().max().unwrap_or(1));
        tensortrain::memory::check(
            "beam",
            tensortrain::memory::bytes(&[
                BATCH_CHUNK,
                beam,
                2 * rmax + 2 * (d - state_dim) + nmax,
                8,
                rayon::current_num_threads(),
            ]),
        )?;
        let cores: Vec<Vec<f64>> = (0..d).map(|k| tt.core(k).data.to_vec()).collect();
        let ranks = tt.ranks().to_vec();
        let modes = tt.modes().to_vec();
        let cores_t: Vec<Vec<f64>> = (0..d)
            .map(|k| {
                let (r0, n, r1) = (ranks[k], modes[k], ranks[k + 1]);
                let g = &cores[k];
                let mut t = vec![0.0; r0 * n * r1];
                for i in 0..n {
                    for a in 0..r0 {
                        for b in 0..r1 {
                            t[(i * r0 + a) * r1 + b] = g[a + r0 * (i + n * b)];
                        }
                    }
                }
                t
            })
            .collect();
        let mut w = vec![1.0];
        let mut score_mats = vec![Vec::new(); d - state_dim];
        for k in (state_dim..d).rev() {
            let (r0, n, r1) = (ranks[k], modes[k], ranks[k + 1]);
            let g = &cores[k];
            let mut m = vec![0.0; r0 * n];
            for i in 0..n {
                for b in 0..r1 {
                    let wb = w[b];
                    let col = &g[r0 * (i + n * b)..r0 * (i + n * b + 1)];
                    for (mv, gv) in m[r0 * i..r0 * (i + 1)].iter_mut().zip(col) {
                        *mv += gv * wb;
                    }
                }
            }
            let mut wn = vec![0.0; r0];
            for i in 0..n {
                for (a, x) in wn.iter_mut().enumerate() {
                    *x += m[a + r0 * i] / n as f64;
                }
            }
            score_mats[k - state_dim] = m;
            w = wn;
        }
        Ok(Policy {
            model: advantage,
            ds: state_dim,
            beam,
            cores_t,
            ranks,
            modes,
            score_mats,
            refine: false,
        })
    }

    /// Refine the continuous actions between grid nodes from now on (off: the grid action
    /// of the search). Each action then costs one more `O(n r^2)` contraction per continuous
    /// action axis and pass ([`Policy::refine_action`]); the training's value crosses use
    /// policies with it off.
    pub fn set_refine(&mut self, on: bool) {
        self.refine = on;
    }

    /// Whether [`Policy::set_refine`] is on.
    pub fn refines(&self) -> bool {
        self.refine
    }

    /// The advantage model.
    pub fn model(&self) -> &TtFunction {
        &self.model
    }

    /// Number of state axes.
    pub fn state_dim(&self) -> usize {
        self.ds
    }

    /// Number of action axes.
    pub fn action_dim(&self) -> usize {
        self.modes.len() - self.ds
    }

    /// The beam width `B`.
    pub fn beam(&self) -> usize {
        self.beam
    }

    /// The state axes of the model.
    pub fn state_axes(&self) -> &[Axis] {
        &self.model.domain().axes()[..self.ds]
    }

    /// The action axes of the model.
    pub fn action_axes(&self) -> &[Axis] {
        &self.model.domain().axes()[self.ds..]
    }

    /// A workspace for up to `chunk` states at a time (1 for [`Policy::act_with`]).
    pub fn workspace(&self, chunk: usize) -> PolicyWorkspace {
        let chunk = chunk.max(1);
        let rmax = *self.ranks.iter().max().unwrap_or(&1);
        let nmax = self.modes[self.ds..].iter().copied().max().unwrap_or(1);
        let rows = chunk * self.beam;
        PolicyWorkspace {
            cap: chunk,
            phi: vec![0.0; rows * rmax],
            phi_next: vec![0.0; rows * rmax],
            prefix: vec![0; rows * self.action_dim()],
            prefix_next: vec![0; rows * self.action_dim()],
            scores: vec![0.0; rows * nmax],
            top_s: vec![0.0; self.beam],
            top_i: vec![0; self.beam],
            start: vec![0; chunk + 1],
            start_next: vec![0; chunk + 1],
            v: vec![0.0; rmax],
            v2: vec![0.0; rmax],
            rl: vec![0.0; rmax],
            rr: vec![0.0; rmax],
            rt: vec![0.0; rmax],
            cn: vec![0.0; nmax],
        }
    }

    /// The action for one state, written into `action` (`action_dim` values: nodes of the
    /// action axes, categories as floats; between nodes on continuous axes with
    /// [`Policy::set_refine`]); returns `A(s, action)` as the model computes it.
    /// Continuous state coordinates outside the domain are clamped to it. Allocates nothing.
    ///
    /// # Panics
    /// If the lengths do not fit, `ws` was made for another policy, or a discrete
    /// coordinate is not a category of its axis (use [`Policy::try_act`] for untrusted
    /// input).
    pub fn act_with(&self, state: &[f64], ws: &mut PolicyWorkspace, action: &mut [f64]) -> f64 {
        assert!(state.len() == self.ds && action.len() == self.action_dim());
        let mut value = [0.0];
        self.search_chunk(state, ws, &mut value, false);
        for (m, a) in action.iter_mut().enumerate() {
            *a = self.model.domain().nodes(self.ds + m)[ws.prefix[m]];
        }
        if self.refine {
            return self.refine_action(state, ws, action);
        }
        value[0]
    }

    /// [`Policy::act_with`] for untrusted input: the state is checked against the domain.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] (`state`) for a state of the wrong width or outside the
    /// domain (the message names the coordinate and the range).
    pub fn try_act(&self, state: &[f64]) -> Result<(Vec<f64>, f64)> {
        if state.len() != self.ds {
            return Err(Error::param(
                "state",
                format!(
                    "has {} coordinates, the policy's system has {}",
                    state.len(),
                    self.ds
                ),
            ));
        }
        let names: Vec<String> = (0..self.ds).map(|k| format!("coordinate {k}")).collect();
        check_rows("state", state, self.state_axes(), &names)?;
        let mut ws = self.workspace(1);
        let mut a = vec![0.0; self.action_dim()];
        let v = self.act_with(state, &mut ws, &mut a);
        Ok((a, v))
    }

    /// Actions for a row-major batch of states (`len x state_dim`) into `actions`
    /// (`len x action_dim`) and the model's values into `values` (`len`). Continuous
    /// coordinates outside the domain are clamped. Chunks of [`BATCH_CHUNK`] states run in
    /// parallel, each ranked with one matrix product per action axis.
    ///
    /// # Panics
    /// As [`Policy::act_with`].
    pub fn act_batch(&self, states: &[f64], actions: &mut [f64], values: &mut [f64]) {
        let (ds, da) = (self.ds, self.action_dim());
        assert!(states.len() == values.len() * ds && actions.len() == values.len() * da);
        actions
            .par_chunks_mut(BATCH_CHUNK * da)
            .zip(values.par_chunks_mut(BATCH_CHUNK))
            .enumerate()
            .for_each_init(
                || self.workspace(BATCH_CHUNK),
                |ws, (c, (act, val))| {
                    let s0 = c * BATCH_CHUNK;
                    let st = &states[s0 * ds..(s0 + val.len()) * ds];
                    self.search_chunk(st, ws, val, true);
                    for (j, row) in act.chunks_exact_mut(da).enumerate() {
                        let p = &ws.prefix[ws.start[j] * da..ws.start[j] * da + da];
                        for (m, a) in row.iter_mut().enumerate() {
                            *a = self.model.domain().nodes(ds + m)[p[m]];
                        }
                    }
                    if self.refine {
                        for (j, row) in act.chunks_exact_mut(da).enumerate() {
                            val[j] = self.refine_action(&st[j * ds..(j + 1) * ds], ws, row);
                        }
                    }
                },
            );
    }

    /// [`Policy::act_batch`] for untrusted input.
    ///
    /// # Errors
    /// As [`Policy::try_act`], naming the row.
    pub fn try_act_batch(&self, states: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
        if !states.len().is_multiple_of(self.ds) {
            return Err(Error::param(
                "states",
                format!(
                    "{} numbers are not rows of the system's {} state coordinates",
                    states.len(),
                    self.ds
                ),
            ));
        }
        let names: Vec<String> = (0..self.ds).map(|k| format!("coordinate {k}")).collect();
        check_rows("states", states, self.state_axes(), &names)?;
        let len = states.len() / self.ds;
        let mut a = vec![0.0; len * self.action_dim()];
        let mut v = vec![0.0; len];
        self.act_batch(states, &mut a, &mut v);
        Ok((a, v))
    }

    /// [`Policy::left_vectors`], compiled for AVX2 + FMA where the CPU has them (as the
    /// search is; the same arithmetic in the same order).
    pub(crate) fn left_vectors_dispatch(&self, states: &[f64], ws: &mut PolicyWorkspace) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: the CPU supports AVX2 and FMA (checked just above).
                unsafe { self.left_vectors_avx2(states, ws) };
                return;
            }
        }
        self.left_vectors(states, ws);
    }

    /// [`Policy::left_vectors`] compiled for AVX2 + FMA.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn left_vectors_avx2(&self, states: &[f64], ws: &mut PolicyWorkspace) {
        self.left_vectors(states, ws);
    }

    /// The left vector `q(s)` of each state of the chunk into `ws.phi` (row `j` of width
    /// `r_ds`).
    // Index loops over several parallel arrays read best as indices here.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn left_vectors(&self, states: &[f64], ws: &mut PolicyWorkspace) {
        let dom = self.model.domain();
        let r = self.ranks[self.ds];
        for (j, s) in states.chunks_exact(self.ds).enumerate() {
            ws.v[0] = 1.0;
            for k in 0..self.ds {
                let (r0, r1) = (self.ranks[k], self.ranks[k + 1]);
                let axis = dom.axis(k);
                let x = if axis.is_discrete() {
                    s[k]
                } else {
                    let (lo, hi) = axis.bounds();
                    s[k].clamp(lo, hi)
                };
                let st = axis_stencil(axis, dom.nodes(k), x, Interp::Cubic);
                stencil_into(&self.cores_t[k], r0, r1, &st, &ws.v[..r0], &mut ws.v2[..r1]);
                std::mem::swap(&mut ws.v, &mut ws.v2);
            }
            ws.phi[j * r..(j + 1) * r].copy_from_slice(&ws.v[..r]);
        }
    }

    /// The beam search for a chunk of states; afterwards the best action of state `j` is
    /// the prefix row `ws.start[j]` and its value is `values[j]`.
    fn search_chunk(
        &self,
        states: &[f64],
        ws: &mut PolicyWorkspace,
        values: &mut [f64],
        gemm: bool,
    ) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: the CPU supports AVX2 and FMA (checked just above).
                unsafe { self.search_chunk_avx2(states, ws, values, gemm) };
                return;
            }
        }
        self.search_chunk_kernel(states, ws, values, gemm);
    }

    /// [`Policy::search_chunk`] compiled for AVX2 + FMA (the kernel is inlined here, so its
    /// dot products get 256-bit registers; the arithmetic and its order are unchanged).
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn search_chunk_avx2(
        &self,
        states: &[f64],
        ws: &mut PolicyWorkspace,
        values: &mut [f64],
        gemm: bool,
    ) {
        self.search_chunk_kernel(states, ws, values, gemm);
    }

    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn search_chunk_kernel(
        &self,
        states: &[f64],
        ws: &mut PolicyWorkspace,
        values: &mut [f64],
        gemm: bool,
    ) {
        let c = values.len();
        assert!(c <= ws.cap, "workspace made for {} states, got {c}", ws.cap);
        let (ds, da, beam) = (self.ds, self.action_dim(), self.beam);
        self.left_vectors(states, ws);
        for j in 0..=c {
            ws.start[j] = j;
        }
        for m in 0..da {
            let k = ds + m;
            let (r0, n, r1) = (self.ranks[k], self.modes[k], self.ranks[k + 1]);
            let rows = ws.start[c];
            let mats = &self.score_mats[m];
            // scores (n x rows, column-major) = M^T (n x r0) * Phi^T (r0 x rows).
            if gemm && rows * n * r0 >= 4096 {
                let mt = MatRef::from_column_major_slice(mats, r0, n).transpose();
                let pt = MatRef::from_column_major_slice(&ws.phi[..rows * r0], r0, rows);
                let dst = MatMut::from_column_major_slice_mut(&mut ws.scores[..rows * n], n, rows);
                matmul(dst, Accum::Replace, mt, pt, 1.0, Par::Seq);
            } else {
                for row in 0..rows {
                    let p = &ws.phi[row * r0..(row + 1) * r0];
                    for i in 0..n {
                        ws.scores[row * n + i] = dot(&mats[r0 * i..r0 * (i + 1)], p);
                    }
                }
            }
            let last = m + 1 == da;
            let keep = if last { 1 } else { beam };
            ws.start_next[0] = 0;
            for j in 0..c {
                let (a, b) = (ws.start[j], ws.start[j + 1]);
                let sc = &ws.scores[a * n..b * n];
                // The best `keep` candidates, sorted by score descending; candidates come in
                // increasing order, so an equal score never overtakes: ties go to the
                // smaller (parent, node).
                let (ts, ti) = (&mut ws.top_s, &mut ws.top_i);
                let mut kept = 0;
                for (id, &v) in sc.iter().enumerate() {
                    if kept == keep && v <= ts[kept - 1] {
                        continue;
                    }
                    let mut pos = kept.min(keep - 1);
                    while pos > 0 && ts[pos - 1] < v {
                        if pos < keep {
                            ts[pos] = ts[pos - 1];
                            ti[pos] = ti[pos - 1];
                        }
                        pos -= 1;
                    }
                    ts[pos] = v;
                    ti[pos] = id as u32;
                    kept = (kept + 1).min(keep);
                }
                let cand = &ws.top_i[..kept];
                let o = ws.start_next[j];
                for (t, &id) in cand.iter().enumerate() {
                    let (parent, i) = (a + id as usize / n, id as usize % n);
                    let dst = o + t;
                    for q in 0..m {
                        ws.prefix_next[dst * da + q] = ws.prefix[parent * da + q];
                    }
                    ws.prefix_next[dst * da + m] = i;
                    if last {
                        values[j] = sc[id as usize];
                    } else {
                        let block = &self.cores_t[k][i * r0 * r1..(i + 1) * r0 * r1];
                        let p = &ws.phi[parent * r0..(parent + 1) * r0];
                        let out = &mut ws.phi_next[dst * r1..(dst + 1) * r1];
                        vecmat_into(&[(block, 1.0)], p, r1, out);
                    }
                }
                ws.start_next[j + 1] = o + kept;
            }
            std::mem::swap(&mut ws.phi, &mut ws.phi_next);
            std::mem::swap(&mut ws.prefix, &mut ws.prefix_next);
            std::mem::swap(&mut ws.start, &mut ws.start_next);
        }
    }

    /// Save the advantage model with the policy's metadata (system name and parameters,
    /// state dimension, beam) to a `.ttm` file.
    ///
    /// # Errors
    /// [`Error::Tt`] if the file cannot be written.
    pub fn save(&self, sys: &dyn System, path: impl AsRef<Path>) -> Result<()> {
        let mut m = self.model.clone();
        tag_model(&mut m, sys, self.ds, self.beam)?;
        m.save(path)?;
        Ok(())
    }

    /// Load a saved policy and the system it was trained for (found by the name and the
    /// parameters in the file), checking that the model's axes are the system's.
    ///
    /// # Errors
    /// [`Error::Tt`] for an unreadable or corrupt file; [`Error::InvalidParam`] (`policy`)
    /// for a model that is not a TTPI policy or does not fit its system.
    pub fn load(path: impl AsRef<Path>) -> Result<(Self, Box<dyn System>)> {
        let model = TtFunction::load(path.as_ref())?;
        let (sys, ds, beam) = system_of(&model, "policy")?;
        let p = Policy::new(model, ds, beam)?;
        Ok((p, sys))
    }
}

mod kernels;
mod refine;
#[cfg(test)]
mod tests;
