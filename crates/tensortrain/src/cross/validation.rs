//! The held-out validation set and the global pivot search.
//!
//! The validation set is `m` seeded random multi-indices, evaluated once (counted in `evals`).
//! The relative error of a TT `T` on it is `||f - T||_2 / ||f||_2` over the set (the plain
//! `||T||_2` when `f` vanishes on the whole set).
//!
//! The global pivot search runs after every unconverged sweep. It ranks the validation points
//! (plus `search_candidates` fresh random points) by `|f - T|`, and from each of the
//! `search_starts` worst it runs a coordinate-wise local search: for each axis in turn, move
//! to the node of the fiber through the current point where `|f - T|` is largest; repeat
//! until a pass over all axes moves nothing, at most [`MAX_SEARCH_PASSES`] passes. Cost: at
//! most `search_candidates + search_starts * MAX_SEARCH_PASSES * sum_k n_k` evaluations per
//! sweep (fewer with cache hits). Each end point where `|f - T| > tolerance * scale` (`scale`
//! the largest `|f|` seen on the set and the point) becomes a new pivot: its prefixes and
//! suffixes join every `I_k` and `J_k`, so the next sweep samples fibers through it and a
//! distant narrow peak missed by the fibers so far gets its own rank.

use super::sweep::Engine;
use crate::error::Result;
use crate::tt::TensorTrain;
use rand::Rng;

/// Passes over the axes of one local search.
pub const MAX_SEARCH_PASSES: usize = 2;

/// Validation points and values.
pub(crate) struct Validation {
    pub idx: Vec<usize>,
    pub vals: Vec<f64>,
    norm: f64,
}

/// Relative error and the TT's predictions.
pub(crate) struct Fit {
    pub error: f64,
    pub preds: Vec<f64>,
}

impl Validation {
    /// Draw and evaluate `m` random points; `None` if the budget does not allow it.
    pub fn new(e: &mut Engine<'_, '_>, m: usize, extra: &[Vec<usize>]) -> Result<Option<Self>> {
        let d = e.ndim();
        let mut idx = Vec::with_capacity((m + extra.len()) * d);
        for _ in 0..m {
            for k in 0..d {
                idx.push(e.rng.random_range(0..e.modes[k]));
            }
        }
        for p in extra {
            idx.extend_from_slice(p);
        }
        let Some(vals) = e.sample(&idx)? else {
            return Ok(None);
        };
        let norm = l2(&vals);
        Ok(Some(Validation { idx, vals, norm }))
    }

    /// The point of largest `|f|` (the default starting pivot).
    /// The `k` validation points of largest `|f|` (ties keep the seeded order).
    pub fn top(&self, d: usize, k: usize) -> Vec<Vec<usize>> {
        let mut order: Vec<usize> = (0..self.vals.len()).collect();
        order.sort_by(|&a, &b| self.vals[b].abs().total_cmp(&self.vals[a].abs()));
        order
            .iter()
            .take(k.max(1))
            .map(|&t| self.idx[t * d..(t + 1) * d].to_vec())
            .collect()
    }

    pub fn fit(&self, tt: &TensorTrain) -> Fit {
        let mut preds = vec![0.0; self.vals.len()];
        tt.eval_batch(&self.idx, &mut preds);
        let diff: Vec<f64> = self.vals.iter().zip(&preds).map(|(a, b)| a - b).collect();
        let error = if self.norm > 0.0 {
            l2(&diff) / self.norm
        } else {
            l2(&preds)
        };
        Fit { error, preds }
    }

    /// Relative change between two prediction vectors.
    pub fn change(prev: Option<&[f64]>, cur: &[f64]) -> f64 {
        let Some(prev) = prev else {
            return f64::INFINITY;
        };
        let diff: Vec<f64> = prev.iter().zip(cur).map(|(a, b)| a - b).collect();
        let den = l2(cur);
        if den > 0.0 {
            l2(&diff) / den
        } else {
            l2(&diff)
        }
    }

    /// Global pivot search (see the module docs). Returns the new pivots, or `None` if the
    /// budget ran out.
    pub fn search(
        &self,
        e: &mut Engine<'_, '_>,
        tt: &TensorTrain,
        fit: &Fit,
        starts: usize,
        candidates: usize,
        tolerance: f64,
    ) -> Result<Option<Vec<Vec<usize>>>> {
        let d = e.ndim();
        let mut pts = self.idx.clone();
        let mut err: Vec<f64> = self
            .vals
            .iter()
            .zip(&fit.preds)
            .map(|(a, b)| (a - b).abs())
            .collect();
        let mut scale = self.vals.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if candidates > 0 {
            let mut extra = Vec::with_capacity(candidates * d);
            for _ in 0..candidates {
                for k in 0..d {
                    extra.push(e.rng.random_range(0..e.modes[k]));
                }
            }
            let Some(v) = e.sample(&extra)? else {
                return Ok(None);
            };
            let mut p = vec![0.0; candidates];
            tt.eval_batch(&extra, &mut p);
            for (a, b) in v.iter().zip(&p) {
                err.push((a - b).abs());
                scale = scale.max(a.abs());
            }
            pts.extend_from_slice(&extra);
        }
        let mut order: Vec<usize> = (0..err.len()).collect();
        // Stable sort: ties keep the seeded order, so runs are reproducible.
        order.sort_by(|&a, &b| err[b].total_cmp(&err[a]));
        let mut found: Vec<Vec<usize>> = Vec::new();
        for &s in order.iter().take(starts) {
            let mut x = pts[s * d..(s + 1) * d].to_vec();
            let mut best = err[s];
            let mut fx = f64::NAN;
            for _ in 0..MAX_SEARCH_PASSES {
                let mut moved = false;
                for k in 0..d {
                    let n = e.modes[k];
                    let mut batch = Vec::with_capacity(n * d);
                    for i in 0..n {
                        batch.extend_from_slice(&x);
                        batch[i * d + k] = i;
                    }
                    let Some(v) = e.sample(&batch)? else {
                        return Ok(None);
                    };
                    let mut p = vec![0.0; n];
                    tt.eval_batch(&batch, &mut p);
                    let cur = x[k];
                    let mut arg = cur;
                    for i in 0..n {
                        let r = (v[i] - p[i]).abs();
                        if r > best {
                            best = r;
                            arg = i;
                        }
                    }
                    fx = v[arg];
                    if arg != cur {
                        x[k] = arg;
                        moved = true;
                    }
                }
                if !moved {
                    break;
                }
            }
            scale = scale.max(fx.abs());
            if best > tolerance * scale && !found.contains(&x) {
                found.push(x);
            }
        }
        Ok(Some(found))
    }
}

fn l2(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}
