//! Sums, means, marginals and quadrature of a TT (thesis 2.6, eq. 2.11).
//!
//! A weighted sum along axis `k`, `sum_i w_i T[.., i, ..]`, replaces core `k` by the
//! `r_{k-1} x r_k` matrix `W_k = sum_i w_i G_k[:, i, :]`. Marginalizing a set of axes multiplies
//! each run of consecutive `W`'s into the next kept core (or, for a trailing run, into the
//! previous kept core), so the result is a TT over the kept axes, in their original order,
//! with ranks no larger than before. Reducing every axis gives the scalar
//! `W_0 W_1 ... W_{d-1}`; it is evaluated as a row vector times one core at a time, rescaled
//! by an exact power of two after each core, so it overflows only if the answer does.

use super::eval::dot;
use super::ortho::{normalize_pow2, with_exp};
use super::{Core, CoreRef, TensorTrain};
use crate::error::{Error, Result};

impl TensorTrain {
    /// Sum of all entries, `W_0 W_1 ... W_{d-1}` with `W_k = sum_i G_k[:, i, :]`.
    pub fn sum(&self) -> f64 {
        self.reduce_all(|_, _| 1.0)
    }

    /// Mean of all entries (eq. 2.11). The factor `1 / n_k` is folded into each core, so
    /// neither the sum nor `prod n_k` has to be representable.
    pub fn mean(&self) -> f64 {
        self.reduce_all(|k, _| 1.0 / self.modes[k] as f64)
    }

    /// Full quadrature `sum_idx w_0[i_0] ... w_{d-1}[i_{d-1}] T[idx]`, one weight vector per
    /// axis (e.g. the weights of a [`crate::Domain`]'s axes).
    ///
    /// # Errors
    /// [`Error::Shape`] if there are not `ndim()` weight vectors or one has the wrong length;
    /// [`Error::InvalidParam`] for a non-finite weight.
    pub fn integrate(&self, weights: &[Vec<f64>]) -> Result<f64> {
        if weights.len() != self.ndim() {
            return Err(Error::shape(format!(
                "integrate needs one weight vector per axis ({}), got {}",
                self.ndim(),
                weights.len()
            )));
        }
        for (k, w) in weights.iter().enumerate() {
            self.check_weights(k, w)?;
        }
        Ok(self.reduce_all(|k, i| weights[k][i]))
    }

    /// Marginalize: sum over the given axes (any order, no repeats). The result is a TT over
    /// the remaining axes in their original order.
    ///
    /// # Errors
    /// [`Error::Shape`] for an out-of-range or repeated axis, or if every axis is summed (use
    /// [`TensorTrain::sum`] for that).
    pub fn sum_axes(&self, axes: &[usize]) -> Result<TensorTrain> {
        self.check_axes(axes, "sum_axes", "sum()")?;
        let ones: Vec<Vec<f64>> = axes.iter().map(|&k| vec![1.0; self.modes[k]]).collect();
        Ok(self.contract_unchecked(axes, &ones))
    }

    /// Weighted sums along the given axes: axis `axes[j]` is contracted with `weights[j]`
    /// (e.g. quadrature weights); [`TensorTrain::sum_axes`] is the all-ones case. The result
    /// is a TT over the remaining axes in their original order.
    ///
    /// # Errors
    /// [`Error::Shape`] for an out-of-range or repeated axis, a weight vector of the wrong
    /// length, `axes.len() != weights.len()`, or if every axis is contracted (use
    /// [`TensorTrain::integrate`]); [`Error::InvalidParam`] for a non-finite weight.
    pub fn contract_axes(&self, axes: &[usize], weights: &[Vec<f64>]) -> Result<TensorTrain> {
        if axes.len() != weights.len() {
            return Err(Error::shape(format!(
                "contract_axes got {} axes but {} weight vectors",
                axes.len(),
                weights.len()
            )));
        }
        self.check_axes(axes, "contract_axes", "integrate()")?;
        for (&k, w) in axes.iter().zip(weights) {
            self.check_weights(k, w)?;
        }
        Ok(self.contract_unchecked(axes, weights))
    }

    fn check_axes(&self, axes: &[usize], op: &str, scalar_op: &str) -> Result<()> {
        let d = self.ndim();
        let mut seen = vec![false; d];
        for &k in axes {
            if k >= d {
                return Err(Error::shape(format!(
                    "{op}: axis {k} is out of range for a TT with ndim = {d}"
                )));
            }
            if seen[k] {
                return Err(Error::shape(format!("{op}: axis {k} is given twice")));
            }
            seen[k] = true;
        }
        if axes.len() == d {
            return Err(Error::shape(format!(
                "{op} over all {d} axes leaves a scalar, not a TT: use {scalar_op}"
            )));
        }
        Ok(())
    }

    fn check_weights(&self, axis: usize, w: &[f64]) -> Result<()> {
        if w.len() != self.modes[axis] {
            return Err(Error::shape(format!(
                "weights for axis {axis} have length {} but the mode size is {}",
                w.len(),
                self.modes[axis]
            )));
        }
        if let Some(p) = w.iter().position(|x| !x.is_finite()) {
            return Err(Error::param(
                "weights",
                format!(
                    "weight {p} of axis {axis} is {}; weights must be finite",
                    w[p]
                ),
            ));
        }
        Ok(())
    }

    /// Contract validated axes; at least one axis is kept.
    fn contract_unchecked(&self, axes: &[usize], weights: &[Vec<f64>]) -> TensorTrain {
        let d = self.ndim();
        let mut which = vec![None; d];
        for (j, &k) in axes.iter().enumerate() {
            which[k] = Some(j);
        }
        // `pending` is a `rows x r_k` column-major matrix waiting to multiply the next kept
        // core from the left.
        let mut pending: Option<(Vec<f64>, usize)> = None;
        let mut cores: Vec<Core> = Vec::with_capacity(d - axes.len());
        for (k, w) in which.iter().enumerate() {
            let c = self.core(k);
            match w {
                Some(j) => {
                    let wk = weighted_slice_sum(c, &weights[*j]);
                    pending = Some(match pending.take() {
                        None => (wk, c.r0),
                        Some((p, rows)) => (matmul_cm(&p, rows, c.r0, &wk, c.r1), rows),
                    });
                }
                None => {
                    let core = match pending.take() {
                        None => c.to_owned(),
                        Some((p, rows)) => Core {
                            r0: rows,
                            n: c.n,
                            r1: c.r1,
                            data: matmul_cm(&p, rows, c.r0, c.data, c.n * c.r1),
                        },
                    };
                    cores.push(core);
                }
            }
        }
        if let Some((p, rows)) = pending {
            // A trailing run of contracted axes: `p` is `r x 1`, absorbed from the right.
            let last = cores.last_mut().expect("at least one axis is kept");
            debug_assert_eq!(rows, last.r1);
            last.data = matmul_cm(&last.data, last.r0 * last.n, rows, &p, 1);
            last.r1 = 1;
        }
        TensorTrain::from_cores(cores).expect("contracted cores chain")
    }

    /// `x W_0 ... W_{d-1}` with `W_k = sum_i weight(k, i) G_k[:, i, :]`, rescaling the row
    /// vector by powers of two after each core.
    fn reduce_all(&self, weight: impl Fn(usize, usize) -> f64) -> f64 {
        let mut x = vec![1.0];
        let mut y = Vec::new();
        let mut exp = 0i64;
        for k in 0..self.ndim() {
            let c = self.core(k);
            // y[a + r0 i] = x[a] w_i, so x'[b] = <y, column b of left(G_k)>.
            y.clear();
            for i in 0..c.n {
                let wi = weight(k, i);
                y.extend(x.iter().map(|xa| xa * wi));
            }
            let m = c.r0 * c.n;
            let mut next: Vec<f64> = (0..c.r1)
                .map(|b| dot(&y, &c.data[m * b..m * (b + 1)]))
                .collect();
            exp += normalize_pow2(&mut next);
            x = next;
        }
        with_exp(x[0], exp)
    }
}

/// `W = sum_i w_i G[:, i, :]`, column-major `r0 x r1`.
fn weighted_slice_sum(c: CoreRef<'_>, w: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; c.r0 * c.r1];
    for b in 0..c.r1 {
        let col = &mut out[c.r0 * b..c.r0 * (b + 1)];
        for (i, &wi) in w.iter().enumerate() {
            let off = c.r0 * (i + c.n * b);
            for (o, g) in col.iter_mut().zip(&c.data[off..off + c.r0]) {
                *o += wi * g;
            }
        }
    }
    out
}

/// Column-major product of `a` (`m x k`) and `b` (`k x n`); small sizes, plain loops.
pub(crate) fn matmul_cm(a: &[f64], m: usize, k: usize, b: &[f64], n: usize) -> Vec<f64> {
    let mut out = vec![0.0; m * n];
    for j in 0..n {
        let oc = &mut out[m * j..m * (j + 1)];
        for l in 0..k {
            let blj = b[l + k * j];
            for (o, alj) in oc.iter_mut().zip(&a[m * l..m * (l + 1)]) {
                *o += alj * blj;
            }
        }
    }
    out
}
