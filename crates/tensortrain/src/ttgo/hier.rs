//! Hierarchical models (thesis 4.4, last paragraph): a cost that is a sum or a product of
//! parts, each depending on a subset of the variables, is modeled part by part (each part is
//! smoother and lower-dimensional, so cheaper for cross) and the parts are combined with TT
//! algebra.
//!
//! [`embed`] places a TT over a subset of axes into the full set: every missing axis gets a
//! core that is the identity on its bond for every index (`G[:, i, :] = I`), so the embedded
//! TT is constant along the missing axes and has the same ranks. [`combine`] adds
//! ([`Combine::Sum`]) or multiplies ([`Combine::Product`]) the embedded parts and rounds.
//!
//! Which combination models which density: for `P = exp(-beta C)` and `C = C_a + C_b`, the
//! density is exactly the product `P_a P_b` of the part densities; for a sum of densities
//! (the thesis's `P = P_a + P_b`, a softer "either part is good"), use the sum. Costs can also
//! be modeled as TTs, summed exactly, and the transformed density then built by cross with
//! the summed cost TT as a fast black box ([`crate::func::OnGrid`]-style evaluation).

use crate::error::{Error, Result};
use crate::tt::{Core, TensorTrain};

/// How parts are combined.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Combine {
    /// Elementwise sum.
    Sum,
    /// Elementwise product (Hadamard).
    Product,
}

/// Embed `part`, a TT over the axes `axes` (strictly increasing) of a TT with `modes`, into
/// the full axis set: constant along the axes not in `axes`.
///
/// # Errors
/// [`Error::Shape`] if `axes` is not strictly increasing, out of range, or its length or the
/// modes on those axes disagree with `part`.
pub fn embed(part: &TensorTrain, axes: &[usize], modes: &[usize]) -> Result<TensorTrain> {
    if axes.len() != part.ndim() {
        return Err(Error::shape(format!(
            "{} axes given for a part with {} axes",
            axes.len(),
            part.ndim()
        )));
    }
    if axes.windows(2).any(|w| w[0] >= w[1]) || axes.last().is_some_and(|&a| a >= modes.len()) {
        return Err(Error::shape(format!(
            "axes {axes:?} must be strictly increasing and below {}",
            modes.len()
        )));
    }
    for (j, &a) in axes.iter().enumerate() {
        if part.modes()[j] != modes[a] {
            return Err(Error::shape(format!(
                "axis {a} has {} nodes in the full model but {} in the part",
                modes[a],
                part.modes()[j]
            )));
        }
    }
    let mut cores = Vec::with_capacity(modes.len());
    let mut next = 0;
    for (k, &n) in modes.iter().enumerate() {
        if next < axes.len() && axes[next] == k {
            cores.push(part.core(next).to_owned());
            next += 1;
        } else {
            // The bond rank at this position: the right rank of the last placed core.
            let r = if next == 0 { 1 } else { part.ranks()[next] };
            let mut core = Core::zeros(r, n, r);
            for i in 0..n {
                for a in 0..r {
                    *core.at_mut(a, i, a) = 1.0;
                }
            }
            cores.push(core);
        }
    }
    TensorTrain::from_cores(cores)
}

/// Combine embedded parts (all over the same modes) and round to relative tolerance `tol`
/// with rank cap `max_rank`.
///
/// # Errors
/// [`Error::Shape`] for no parts or mismatched modes; rounding errors.
pub fn combine(
    parts: &[TensorTrain],
    how: Combine,
    tol: f64,
    max_rank: usize,
) -> Result<TensorTrain> {
    let (first, rest) = parts
        .split_first()
        .ok_or_else(|| Error::shape("no parts to combine"))?;
    let mut acc = first.clone();
    for p in rest {
        acc = match how {
            Combine::Sum => acc.add(p)?,
            Combine::Product => acc.hadamard(p)?,
        };
        acc = acc.round(tol, max_rank)?;
    }
    Ok(acc)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_part_is_constant_along_missing_axes() {
        let part = TensorTrain::random(&[3, 4], &[2], 5).unwrap();
        let full = embed(&part, &[1, 3], &[2, 3, 5, 4]).unwrap();
        for i0 in 0..2 {
            for i1 in 0..3 {
                for i2 in 0..5 {
                    for i3 in 0..4 {
                        let a = full.eval(&[i0, i1, i2, i3]);
                        let b = part.eval(&[i1, i3]);
                        assert!((a - b).abs() <= 1e-14 * (1.0 + b.abs()), "{a} vs {b}");
                    }
                }
            }
        }
        assert!(embed(&part, &[3, 1], &[2, 3, 5, 4]).is_err());
        assert!(embed(&part, &[1, 2], &[2, 3, 5, 4]).is_err());
    }

    #[test]
    fn sum_and_product_of_parts_equal_the_pointwise_values() {
        let modes = [3, 2, 4];
        let a = embed(
            &TensorTrain::random(&[3, 2], &[2], 1).unwrap(),
            &[0, 1],
            &modes,
        )
        .unwrap();
        let b = embed(
            &TensorTrain::random(&[2, 4], &[3], 2).unwrap(),
            &[1, 2],
            &modes,
        )
        .unwrap();
        let s = combine(&[a.clone(), b.clone()], Combine::Sum, 1e-14, 64).unwrap();
        let p = combine(&[a.clone(), b.clone()], Combine::Product, 1e-14, 64).unwrap();
        for i in 0..3 {
            for j in 0..2 {
                for k in 0..4 {
                    let (va, vb) = (a.eval(&[i, j, k]), b.eval(&[i, j, k]));
                    let tol = 1e-12 * (1.0 + va.abs() + vb.abs()).powi(2);
                    assert!((s.eval(&[i, j, k]) - (va + vb)).abs() <= tol);
                    assert!((p.eval(&[i, j, k]) - va * vb).abs() <= tol);
                }
            }
        }
        assert!(combine(&[], Combine::Sum, 1e-12, 8).is_err());
    }
}
