//! Rank growth of a density fit along the log-likelihood's gradient.

use super::super::local::{BatchWs, Featurizer};
use super::super::{groups, orthogonalize_to_first};
use super::normalize;
use crate::tt::Core;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Grow every bond below its cap by one channel whose right part is the direction of steepest
/// ascent of the log-likelihood among those orthogonal to the current right channels: the
/// top right singular vector of the two-site gradient `M` at the bond, projected
/// (`M (I - Q^T Q)`, `Q` the right-orthonormal rows of core `k + 1`; the centre is at core 0
/// between sweeps). The left part starts at zero (the density is unchanged), as in
/// [`super::super::grow`], whose random right part this replaces.
pub(super) fn grow_along_gradient(
    feat: &Featurizer,
    cores: &mut [Core],
    caps: &[usize],
    x: &[f64],
    rows: &[usize],
    batch: usize,
    rng: &mut ChaCha8Rng,
) -> bool {
    let d = cores.len();
    let mut dirs: Vec<Option<Vec<f64>>> = vec![None; d.saturating_sub(1)];
    for k in 0..d.saturating_sub(1) {
        if cores[k].r1 >= caps[k] {
            continue;
        }
        let rows_m = cores[k].r0 * cores[k].n;
        let (r1, cols_m) = (cores[k].r1, cores[k + 1].n * cores[k + 1].r1);
        let view: &[Core] = cores;
        let parts: Vec<Vec<f64>> = groups(rows, batch)
            .par_iter()
            .map(|grp| {
                let mut ws = BatchWs::default();
                let mut m = vec![0.0; rows_m * cols_m];
                for b in grp.chunks(batch) {
                    ws.load(feat, x, b);
                    ws.bond_gradient_into(view, k, &mut m);
                }
                m
            })
            .collect();
        let mut m = vec![0.0; rows_m * cols_m];
        for pm in parts {
            for (o, v) in m.iter_mut().zip(&pm) {
                *o += v;
            }
        }
        // Project the columns' space onto the complement of the rows of core k + 1.
        let q = &cores[k + 1].data;
        for p in 0..rows_m {
            for a in 0..r1 {
                let dotp: f64 = (0..cols_m).map(|c| m[p + rows_m * c] * q[a + r1 * c]).sum();
                for c in 0..cols_m {
                    m[p + rows_m * c] -= dotp * q[a + r1 * c];
                }
            }
        }
        // Power iteration for the top right singular vector of the projected M.
        let mut v: Vec<f64> = (0..cols_m).map(|_| super::super::normal(rng)).collect();
        let mut mv = vec![0.0; rows_m];
        for _ in 0..60 {
            for (p, o) in mv.iter_mut().enumerate() {
                *o = (0..cols_m).map(|c| m[p + rows_m * c] * v[c]).sum();
            }
            for (c, o) in v.iter_mut().enumerate() {
                *o = (0..rows_m).map(|p| m[p + rows_m * c] * mv[p]).sum();
            }
            normalize(&mut v);
        }
        if v.iter().all(|x| x.is_finite()) && v.iter().any(|&x| x != 0.0) {
            dirs[k] = Some(v);
        }
    }
    let mut grown = false;
    for (k, dir) in dirs.into_iter().enumerate() {
        let r = cores[k].r1;
        if r >= caps[k] {
            continue;
        }
        let scale = 1e-2 / (r as f64 + 1.0).sqrt();
        match dir {
            Some(v) => {
                let len = (v.len() as f64).sqrt();
                let mut it = v.into_iter();
                super::super::local::grow_bond(cores, k, r + 1, &mut || {
                    scale * len * it.next().unwrap_or(0.0)
                });
            }
            None => super::super::local::grow_bond(cores, k, r + 1, &mut || {
                scale * super::super::normal(rng)
            }),
        }
        grown = true;
    }
    if grown {
        orthogonalize_to_first(cores);
    }
    grown
}
