//! Conditioning a TT on values of any subset of its axes (thesis 2.9.3, eq. 2.17).
//!
//! Fixing axis `k` at a node `i` replaces core `k` by the matrix `G_k[:, i, :]`; fixing it at a
//! continuous value `x` replaces it by the interpolated slice `sum_l w_l G_k[:, i_l, :]` with
//! the stencil `(i_l, w_l)` that [`TensorTrain::eval_points`] uses, so that
//! `cond.eval(y) = tt.eval_points(x)` wherever `x` joins the fixed values and the nodes `y`.
//! Every maximal run of fixed axes is multiplied into the next free core (a trailing run into
//! the previous free core), so the result is a TT over the free axes in their original order
//! with ranks no larger than before.

use crate::domain::{Domain, InterpWeights};
use crate::error::{Error, Result};
use crate::tt::TensorTrain;
use crate::Interp;

/// Check a set of fixed axes of a `d`-axis TT: in range, distinct, and not all of them.
pub(super) fn check_fixed_axes(d: usize, axes: impl IntoIterator<Item = usize>) -> Result<()> {
    let mut seen = vec![false; d];
    let mut count = 0;
    for k in axes {
        if k >= d {
            return Err(Error::shape(format!(
                "conditioning: axis {k} is out of range for a TT with ndim = {d}"
            )));
        }
        if seen[k] {
            return Err(Error::shape(format!(
                "conditioning: axis {k} is given twice"
            )));
        }
        seen[k] = true;
        count += 1;
    }
    if count == d {
        return Err(Error::shape(format!(
            "conditioning on all {d} axes leaves a single value, not a TT: use eval \
             (or eval_points) instead"
        )));
    }
    Ok(())
}

/// The dense weight vector of a stencil on an axis of `n` nodes.
fn dense_weights(st: &InterpWeights, n: usize) -> Vec<f64> {
    let mut w = vec![0.0; n];
    for (i, wi) in st.pairs() {
        w[i] += wi;
    }
    w
}

/// The stencil of `x` on axis `k` of `domain`, with the row of a batch in the error message.
pub(super) fn stencil_at(
    domain: &Domain,
    k: usize,
    x: f64,
    interp: Interp,
    row: Option<usize>,
) -> Result<InterpWeights> {
    domain.stencil(k, x, interp).map_err(|e| match (e, row) {
        (Error::Shape(msg), Some(r)) => Error::shape(format!("conditioning, row {r}: {msg}")),
        (Error::Shape(msg), None) => Error::shape(format!("conditioning: {msg}")),
        (Error::OutOfDomain(msg), Some(r)) => {
            Error::OutOfDomain(format!("conditioning, row {r}: {msg}"))
        }
        (Error::OutOfDomain(msg), None) => Error::OutOfDomain(format!("conditioning: {msg}")),
        (other, _) => other,
    })
}

/// Check that the domain's node counts are the TT's modes.
pub(super) fn check_domain(tt: &TensorTrain, domain: &Domain) -> Result<()> {
    if domain.modes() != tt.modes() {
        return Err(Error::shape(format!(
            "the TT has modes {:?} but the domain has {:?}",
            tt.modes(),
            domain.modes()
        )));
    }
    Ok(())
}

impl TensorTrain {
    /// The TT over the remaining axes (in their original order) with the given `(axis,
    /// index)` pairs fixed: `cond[y] = self[x]` where `x` joins the fixed indices and `y`.
    ///
    /// ```
    /// use tensortrain::TensorTrain;
    /// let tt = TensorTrain::random(&[3, 4, 5, 2], &[2, 3, 2], 1)?;
    /// let c = tt.condition_idx(&[(2, 4), (0, 1)])?;
    /// assert_eq!(c.modes(), &[4, 2]);
    /// assert!((c.eval(&[3, 1]) - tt.eval(&[1, 3, 4, 1])).abs() < 1e-12);
    /// # Ok::<(), tensortrain::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::Shape`] for an axis out of range or given twice, an index out of range, or if
    /// every axis is fixed (use [`TensorTrain::eval`]).
    pub fn condition_idx(&self, fixed: &[(usize, usize)]) -> Result<TensorTrain> {
        check_fixed_axes(self.ndim(), fixed.iter().map(|f| f.0))?;
        let mut axes = Vec::with_capacity(fixed.len());
        let mut weights = Vec::with_capacity(fixed.len());
        for &(k, i) in fixed {
            let n = self.modes()[k];
            if i >= n {
                return Err(Error::shape(format!(
                    "conditioning: index {i} on axis {k} is out of range 0..{n}"
                )));
            }
            axes.push(k);
            weights.push(dense_weights(&InterpWeights::node(i), n));
        }
        if axes.is_empty() {
            return Ok(self.clone());
        }
        self.contract_axes(&axes, &weights)
    }

    /// The TT over the remaining axes with the given `(axis, value)` pairs fixed, and the
    /// domain of those axes. Continuous axes are interpolated with `interp` exactly as in
    /// [`TensorTrain::eval_points`]; discrete axes need a category; on a basis axis the core
    /// is contracted with the basis values `phi(x)` (exact).
    ///
    /// ```
    /// use tensortrain::{Domain, Interp, TensorTrain};
    /// let dom = Domain::uniform(3, -1.0, 1.0, 5)?;
    /// let tt = TensorTrain::random(&[5, 5, 5], &[2, 2], 3)?;
    /// let (c, cdom) = tt.condition(&dom, &[(1, 0.3)], Interp::Linear)?;
    /// let direct = tt.eval_points(&dom, &[0.5, 0.3, -1.0], Interp::Linear)?[0];
    /// assert!((c.eval_points(&cdom, &[0.5, -1.0], Interp::Linear)?[0] - direct).abs() < 1e-12);
    /// # Ok::<(), tensortrain::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::Shape`] if the domain does not match the TT, for an axis out of range or
    /// given twice, if every axis is fixed, or for a value outside its axis (the message names
    /// the axis, the value and the bounds; on a discrete axis a value that is not a category).
    pub fn condition(
        &self,
        domain: &Domain,
        fixed: &[(usize, f64)],
        interp: Interp,
    ) -> Result<(TensorTrain, Domain)> {
        check_domain(self, domain)?;
        check_fixed_axes(self.ndim(), fixed.iter().map(|f| f.0))?;
        let mut axes = Vec::with_capacity(fixed.len());
        let mut weights = Vec::with_capacity(fixed.len());
        for &(k, x) in fixed {
            match domain.axes().get(k) {
                // A basis axis: the core contracted with phi(x), F itself at x_k = x.
                Some(crate::domain::Axis::Basis(b)) => {
                    crate::domain::check_coord(domain.axis(k), k, x).map_err(|e| match e {
                        Error::OutOfDomain(msg) => {
                            Error::OutOfDomain(format!("conditioning: {msg}"))
                        }
                        other => other,
                    })?;
                    weights.push(b.eval(x));
                }
                _ => {
                    let st = stencil_at(domain, k, x, interp, None)?;
                    weights.push(dense_weights(&st, self.modes()[k]));
                }
            }
            axes.push(k);
        }
        let free: Vec<_> = (0..self.ndim())
            .filter(|k| !axes.contains(k))
            .map(|k| domain.axis(k).clone())
            .collect();
        let dom = Domain::new(free)?;
        if axes.is_empty() {
            return Ok((self.clone(), dom));
        }
        Ok((self.contract_axes(&axes, &weights)?, dom))
    }
}
