//! [`Pivots`]: the index sets a cross run ends with, and where a warm start begins.
//!
//! `left(k)` (`k = 1..d`) holds the row pivots `I_k`, prefixes `(i_0, .., i_{k-1})`;
//! `right(k)` the column pivots `J_k`, suffixes `(i_k, .., i_{d-1})` (see
//! [`super`](crate::cross) for their role). A cross run returns its final sets in
//! [`super::CrossReport::pivots`]; a later run of a related function (the next value iteration
//! of policy iteration, a cost whose parameters moved a little) starts from them with
//! [`super::WarmStart::Pivots`], or from a TT with [`super::WarmStart::Tt`], whose sets
//! [`Pivots::from_tt`] finds by maxvol: the first sweep then samples fibers of the full rank
//! at once instead of growing the ranks from a few pivots by `kick_rank` per sweep.

use super::index_sets::IndexSets;
use crate::error::{Error, Result};
use crate::linalg::{maxvol, qr_thin, MaxvolParams};
use crate::tt::TensorTrain;
use faer::Mat;

/// Row and column pivots of every bond of a TT-cross (see the module docs).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pivots {
    pub(super) sets: IndexSets,
}

impl Pivots {
    /// Pivots from explicit sets: `left[k - 1]` is `I_k` and `right[k - 1]` is `J_k` for
    /// `k = 1..d` (each a non-empty list of prefixes of length `k`, resp. suffixes of length
    /// `d - k`); duplicates are dropped.
    ///
    /// # Errors
    /// [`Error::Shape`] for a wrong number of sets, an empty set, a prefix or suffix of the
    /// wrong length, or an index outside `modes`.
    pub fn new(
        modes: &[usize],
        left: Vec<Vec<Vec<usize>>>,
        right: Vec<Vec<Vec<usize>>>,
    ) -> Result<Self> {
        let d = modes.len();
        if d == 0 || left.len() != d - 1 || right.len() != d - 1 {
            return Err(Error::shape(format!(
                "pivots of a {d}-axis grid need {} left and right sets, got {} and {}",
                d.saturating_sub(1),
                left.len(),
                right.len()
            )));
        }
        let mut sets = IndexSets::from_pivots(d, &[]);
        for (j, set) in left.into_iter().enumerate() {
            let k = j + 1;
            sets.left[k] = checked_set(set, 0, k, modes, "left", k)?;
        }
        for (j, set) in right.into_iter().enumerate() {
            let k = j + 1;
            sets.right[k] = checked_set(set, k, d, modes, "right", k)?;
        }
        Ok(Pivots { sets })
    }

    /// Pivots that make the cross interpolation of `tt` itself well conditioned: sweeping
    /// left to right, the left unfolding of each core (times the part carried from the
    /// cores before) is factored `Q R` and maxvol on `Q` picks `I_{k+1}` among
    /// `I_k x [n_k]`; right to left likewise for `J_k`. Each set has the size of the TT's
    /// rank at that bond (or the number of rows available, if smaller), `O(d n r^3)` work.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] (`tt`) for a TT with non-finite entries;
    /// [`Error::Linalg`] if maxvol fails.
    pub fn from_tt(tt: &TensorTrain) -> Result<Self> {
        let d = tt.ndim();
        if tt.data().iter().any(|v| !v.is_finite()) {
            return Err(Error::param("tt", "the TT has non-finite entries"));
        }
        let mut sets = IndexSets::from_pivots(d, &[]);
        let mv = MaxvolParams::default();
        // Left to right: `carry` (q x r_k) multiplies core k from the left.
        let mut carry = Mat::<f64>::identity(1, 1);
        for k in 0..d - 1 {
            let c = tt.core(k);
            let (r0, n, r1) = (c.r0, c.n, c.r1);
            let q0 = carry.nrows();
            // W[(a, i), b] = sum_c carry[a, c] G[c, i, b], rows ordered a + q0 i.
            let mut w = Mat::<f64>::zeros(q0 * n, r1);
            for b in 0..r1 {
                for i in 0..n {
                    for a in 0..q0 {
                        let mut s = 0.0;
                        for cc in 0..r0 {
                            s += carry[(a, cc)] * c.at(cc, i, b);
                        }
                        w[(a + q0 * i, b)] = s;
                    }
                }
            }
            normalize(&mut w);
            let (q, r) = qr_thin(w.as_ref());
            let rows = maxvol(q.as_ref(), &mv)?;
            let prev = sets.left[k].clone();
            sets.left[k + 1] = rows
                .iter()
                .map(|&row| {
                    let mut p = prev[row % q0].clone();
                    p.push(row / q0);
                    p
                })
                .collect();
            // The carried part: Q[rows, :] R, so that the next core sees the skeleton rows.
            let mut next = Mat::<f64>::zeros(rows.len(), r1);
            for (t, &row) in rows.iter().enumerate() {
                for b in 0..r1 {
                    let mut s = 0.0;
                    for j in 0..q.ncols() {
                        s += q[(row, j)] * r[(j, b)];
                    }
                    next[(t, b)] = s;
                }
            }
            carry = next;
        }
        // Right to left: `carry` (r_{k+1} x q) multiplies core k from the right.
        let mut carry = Mat::<f64>::identity(1, 1);
        for k in (1..d).rev() {
            let c = tt.core(k);
            let (r0, n, r1) = (c.r0, c.n, c.r1);
            let q1 = carry.ncols();
            // W^T[(i, b), a] = sum_c G[a, i, c] carry[c, b], rows ordered i + n b.
            let mut w = Mat::<f64>::zeros(n * q1, r0);
            for a in 0..r0 {
                for b in 0..q1 {
                    for i in 0..n {
                        let mut s = 0.0;
                        for cc in 0..r1 {
                            s += c.at(a, i, cc) * carry[(cc, b)];
                        }
                        w[(i + n * b, a)] = s;
                    }
                }
            }
            normalize(&mut w);
            let (q, r) = qr_thin(w.as_ref());
            let rows = maxvol(q.as_ref(), &mv)?;
            let prev = sets.right[k + 1].clone();
            sets.right[k] = rows
                .iter()
                .map(|&row| {
                    let mut s = Vec::with_capacity(d - k);
                    s.push(row % n);
                    s.extend_from_slice(&prev[row / n]);
                    s
                })
                .collect();
            // (Q[rows, :] R)^T: r_k x |J_k|.
            let mut next = Mat::<f64>::zeros(r0, rows.len());
            for (t, &row) in rows.iter().enumerate() {
                for a in 0..r0 {
                    let mut s = 0.0;
                    for j in 0..q.ncols() {
                        s += q[(row, j)] * r[(j, a)];
                    }
                    next[(a, t)] = s;
                }
            }
            carry = next;
        }
        Ok(Pivots { sets })
    }

    /// Number of axes `d`.
    pub fn ndim(&self) -> usize {
        self.sets.left.len() - 1
    }

    /// The row pivots `I_k` (prefixes of length `k`), `k = 0..=d`.
    ///
    /// # Panics
    /// If `k > d`.
    pub fn left(&self, k: usize) -> &[Vec<usize>] {
        &self.sets.left[k]
    }

    /// The column pivots `J_k` (suffixes of length `d - k`), `k = 0..=d`.
    ///
    /// # Panics
    /// If `k > d`.
    pub fn right(&self, k: usize) -> &[Vec<usize>] {
        &self.sets.right[k]
    }

    /// Set sizes `|I_1|, .., |I_{d-1}|`: the ranks a sweep starting here samples.
    pub fn left_sizes(&self) -> Vec<usize> {
        (1..self.ndim()).map(|k| self.sets.left[k].len()).collect()
    }

    /// Check the sets against a grid.
    pub(super) fn check(&self, modes: &[usize]) -> Result<()> {
        let d = modes.len();
        if self.ndim() != d {
            return Err(Error::param(
                "warm_start",
                format!(
                    "pivots of {} axes given to a cross of {d} axes",
                    self.ndim()
                ),
            ));
        }
        for k in 1..d {
            for (name, set, from, to) in [
                ("left", &self.sets.left[k], 0, k),
                ("right", &self.sets.right[k], k, d),
            ] {
                if set.is_empty() {
                    return Err(Error::param(
                        "warm_start",
                        format!("{name} set {k} is empty"),
                    ));
                }
                if let Some(p) = set.iter().find(|p| {
                    p.len() != to - from || p.iter().zip(&modes[from..to]).any(|(i, n)| i >= n)
                }) {
                    return Err(Error::param(
                        "warm_start",
                        format!(
                            "{name} set {k} holds {p:?}, outside the modes {:?}",
                            &modes[from..to]
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Scale a matrix so its largest entry is 1 (maxvol and QR do not care about the scale; the
/// carried products of a long TT could otherwise overflow).
fn normalize(w: &mut Mat<f64>) {
    let mut m = 0.0f64;
    for j in 0..w.ncols() {
        for i in 0..w.nrows() {
            m = m.max(w[(i, j)].abs());
        }
    }
    if m > 0.0 && m.is_finite() {
        let s = 1.0 / m;
        for j in 0..w.ncols() {
            for i in 0..w.nrows() {
                w[(i, j)] *= s;
            }
        }
    }
}

fn checked_set(
    set: Vec<Vec<usize>>,
    from: usize,
    to: usize,
    modes: &[usize],
    name: &str,
    k: usize,
) -> Result<Vec<Vec<usize>>> {
    if set.is_empty() {
        return Err(Error::shape(format!("{name} set {k} is empty")));
    }
    let mut out: Vec<Vec<usize>> = Vec::with_capacity(set.len());
    for p in set {
        if p.len() != to - from || p.iter().zip(&modes[from..to]).any(|(i, n)| i >= n) {
            return Err(Error::shape(format!(
                "{name} set {k}: {p:?} is not a multi-index of length {} below {:?}",
                to - from,
                &modes[from..to]
            )));
        }
        if !out.contains(&p) {
            out.push(p);
        }
    }
    Ok(out)
}
