//! The sweeps: one pass over the bonds, left to right or right to left, for both methods.
//!
//! Left to right, at core `k` the engine samples the matrix `M = f(I_k x [n_k], C)` with rows
//! `I_k x [n_k]` (row `a + r_k i`) and a column set `C` of suffixes:
//! - [`Method::TwoSite`]: `C = [n_{k+1}] x J_{k+2}`, so `M` is the unfolded two-site supercore;
//! - [`Method::OneSite`]: `C = J_{k+1}` plus `kick_rank` random suffixes (the rank kick).
//!
//! The thin SVD `M = U S V^T` is truncated at the rank `r'` whose discarded tail is below
//! `rank_tol * ||M||_F` (and `r' <= max_rank`); maxvol on `U_{r'}` gives `r'` rows, the new
//! `I_{k+1}`, and the core `G_k = U_{r'} U_{r'}[rows]^{-1}` (entries bounded by `1 + tol_maxvol`,
//! identity on the pivot rows). When `M` has exact rank `r'`, `G_k = M[:, c] M[rows, c]^{-1}`
//! for any `r'` independent columns `c`: fibers times the inverse pivot submatrix, computed
//! through the orthogonal factor instead of by inverting a possibly ill-conditioned matrix.
//! The last core is the fiber `f(I_{d-1} x [n_{d-1}])`, so the TT interpolates `f` on it.
//! Right to left is the mirror image on `[n_k] x J_{k+1}`.

use super::index_sets::{batch, extend_left, extend_right, IndexSets, Unfolding};
use super::{CrossEvent, Method, Observer};
use crate::error::Result;
use crate::func::{Cached, TensorFn};
use crate::linalg::{maxvol_coeffs, svd_thin, truncation_rank, MaxvolParams};
use crate::memory;
use crate::tt::{Core, TensorTrain};
use faer::{Mat, MatRef};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// The state of a cross run: cached function, index sets, random stream.
pub(crate) struct Engine<'a, 'o> {
    pub f: Cached<'a, dyn TensorFn + 'a>,
    pub modes: Vec<usize>,
    pub sets: IndexSets,
    pub rng: ChaCha8Rng,
    pub method: Method,
    pub max_rank: usize,
    pub rank_tol: f64,
    pub kick: usize,
    pub maxvol: MaxvolParams,
    /// Receives a [`CrossEvent::Batch`] after every evaluated batch.
    pub observer: Option<&'o mut dyn Observer>,
    /// Sweep in progress (0 before the first).
    pub sweep: usize,
    /// Set when the observer returned `Break` on a batch event.
    pub stop_requested: bool,
    /// Memory budget of one sampled matrix and its factorization, in bytes.
    pub max_bytes: usize,
}

/// Bytes to sample and factor a `rows x cols` matrix of a `d`-axis function: the batch of
/// multi-indices (`d` words per entry), the values, and the SVD's copy and factors (about
/// three more matrices of that size).
pub(crate) fn matrix_bytes(rows: usize, cols: usize, d: usize) -> usize {
    memory::bytes(&[rows, cols, d.saturating_add(4), 8])
}

impl Engine<'_, '_> {
    pub fn ndim(&self) -> usize {
        self.modes.len()
    }

    /// Values at `batch`; `None` if the batch would exceed the budget or the observer asked
    /// to stop (then `stop_requested` is set).
    pub fn sample(&mut self, batch: &[usize]) -> Result<Option<Vec<f64>>> {
        if self.stop_requested {
            return Ok(None);
        }
        let mut out = vec![0.0; batch.len() / self.ndim()];
        if !self.f.eval(batch, &mut out)? {
            return Ok(None);
        }
        if let Some(obs) = self.observer.as_deref_mut() {
            let ev = CrossEvent::Batch {
                sweep: self.sweep,
                evals: self.f.stats().evals,
                max_evals: self.f.stats().evals + self.f.remaining(),
            };
            if obs.event(&ev).is_break() {
                self.stop_requested = true;
                return Ok(None);
            }
        }
        Ok(Some(out))
    }

    fn random_multi(&mut self, from: usize, to: usize) -> Vec<usize> {
        (from..to)
            .map(|k| self.rng.random_range(0..self.modes[k]))
            .collect()
    }

    /// Check that a `rows x cols` sampled matrix fits the memory budget before building it.
    fn check_matrix(&self, rows: usize, cols: usize) -> Result<()> {
        memory::check_within(
            "grid",
            matrix_bytes(rows, cols, self.ndim()),
            self.max_bytes,
        )
    }

    /// Truncated SVD of the `rows x cols` column-major `vals`, maxvol on the left factor:
    /// pivot rows and the `rows x r'` interpolation matrix.
    fn select(&self, vals: &[f64], rows: usize, cols: usize) -> Result<(Vec<usize>, Mat<f64>)> {
        let m = MatRef::from_column_major_slice(vals, rows, cols);
        let svd = svd_thin(m)?;
        let norm = svd.s.iter().map(|s| s * s).sum::<f64>().sqrt();
        let r = truncation_rank(&svd.s, self.rank_tol * norm, self.max_rank);
        maxvol_coeffs(svd.u.as_ref().subcols(0, r), &self.maxvol)
    }

    /// A left-to-right sweep; `None` if the budget ran out.
    pub fn sweep_lr(&mut self) -> Result<Option<TensorTrain>> {
        let d = self.ndim();
        let mut cores = Vec::with_capacity(d);
        for k in 0..d - 1 {
            let nk = self.modes[k];
            let cols = match self.method {
                Method::TwoSite => extend_left(self.modes[k + 1], &self.sets.right[k + 2]),
                Method::OneSite => {
                    let mut c = self.sets.right[k + 1].clone();
                    for _ in 0..self.kick {
                        let s = self.random_multi(k + 1, d);
                        if !c.contains(&s) {
                            c.push(s);
                        }
                    }
                    c
                }
            };
            let r0 = self.sets.left[k].len();
            self.check_matrix(r0 * nk, cols.len())?;
            let batch = batch(&self.sets.left[k], nk, &cols, d, Unfolding::Left);
            let Some(vals) = self.sample(&batch)? else {
                return Ok(None);
            };
            let (piv, b) = self.select(&vals, r0 * nk, cols.len())?;
            let r1 = piv.len();
            let mut data = Vec::with_capacity(r0 * nk * r1);
            for j in 0..r1 {
                data.extend_from_slice(b.col_as_slice(j));
            }
            let next: Vec<Vec<usize>> = piv
                .iter()
                .map(|&row| {
                    let mut p = self.sets.left[k][row % r0].clone();
                    p.push(row / r0);
                    p
                })
                .collect();
            self.sets.left[k + 1] = next;
            cores.push(Core {
                r0,
                n: nk,
                r1,
                data,
            });
        }
        let (r0, n) = (self.sets.left[d - 1].len(), self.modes[d - 1]);
        let batch = batch(&self.sets.left[d - 1], n, &[Vec::new()], d, Unfolding::Left);
        let Some(data) = self.sample(&batch)? else {
            return Ok(None);
        };
        cores.push(Core { r0, n, r1: 1, data });
        TensorTrain::from_cores(cores).map(Some)
    }

    /// A right-to-left sweep; `None` if the budget ran out.
    pub fn sweep_rl(&mut self) -> Result<Option<TensorTrain>> {
        let d = self.ndim();
        let mut cores = Vec::with_capacity(d);
        for k in (1..d).rev() {
            let nk = self.modes[k];
            let rows = match self.method {
                Method::TwoSite => extend_right(&self.sets.left[k - 1], self.modes[k - 1]),
                Method::OneSite => {
                    let mut c = self.sets.left[k].clone();
                    for _ in 0..self.kick {
                        let s = self.random_multi(0, k);
                        if !c.contains(&s) {
                            c.push(s);
                        }
                    }
                    c
                }
            };
            let r1 = self.sets.right[k + 1].len();
            self.check_matrix(nk * r1, rows.len())?;
            let batch = batch(&rows, nk, &self.sets.right[k + 1], d, Unfolding::Right);
            let Some(vals) = self.sample(&batch)? else {
                return Ok(None);
            };
            let (piv, b) = self.select(&vals, nk * r1, rows.len())?;
            let r0 = piv.len();
            // Core (a, i, b) = B[i + n b, a]: the transpose of B, column-major.
            let mut data = vec![0.0; r0 * nk * r1];
            for a in 0..r0 {
                for (t, &v) in b.col_as_slice(a).iter().enumerate() {
                    data[a + r0 * t] = v;
                }
            }
            let next: Vec<Vec<usize>> = piv
                .iter()
                .map(|&row| {
                    let mut s = Vec::with_capacity(d - k);
                    s.push(row % nk);
                    s.extend_from_slice(&self.sets.right[k + 1][row / nk]);
                    s
                })
                .collect();
            self.sets.right[k] = next;
            cores.push(Core {
                r0,
                n: nk,
                r1,
                data,
            });
        }
        let (n, r1) = (self.modes[0], self.sets.right[1].len());
        let batch = batch(&[Vec::new()], n, &self.sets.right[1], d, Unfolding::Left);
        let Some(data) = self.sample(&batch)? else {
            return Ok(None);
        };
        cores.push(Core { r0: 1, n, r1, data });
        cores.reverse();
        TensorTrain::from_cores(cores).map(Some)
    }
}
