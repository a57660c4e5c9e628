//! Refinement of a TT onto a finer domain (thesis 2.5.2) and domain resizing helpers.
//!
//! The refined TT has the cores `G'_k[:, i, :] = G_k(x'_i)`, the interpolated slices
//! ([`super::Interp`]) of the old cores at the new nodes `x'_i`. Its ranks equal the old
//! ones, and its entries equal the old TT's continuous interpolant at the new grid points.

use super::interp::axis_stencil;
use super::{Axis, Domain, Interp};
use crate::error::{Error, Result};
use crate::memory;
use crate::tt::{Core, TensorTrain};

impl Domain {
    /// The same axes with the given node counts: resizable axes (uniform, Chebyshev,
    /// Gauss-Legendre) are resized with [`Axis::with_len`]; discrete and explicit-point axes
    /// are kept and their entry in `modes` must equal their current length.
    ///
    /// # Errors
    /// [`Error::Shape`] if `modes.len() != ndim()`; [`Error::InvalidParam`] for a bad count or
    /// an attempt to resize a discrete or explicit-point axis.
    pub fn with_modes(&self, modes: &[usize]) -> Result<Domain> {
        if modes.len() != self.ndim() {
            return Err(Error::shape(format!(
                "{} modes given for a domain with {} axes",
                modes.len(),
                self.ndim()
            )));
        }
        let axes = self
            .axes()
            .iter()
            .zip(modes)
            .map(|(a, &n)| match a {
                Axis::Discrete(_) | Axis::Points(_) | Axis::Basis(_) if n == a.len() => {
                    Ok(a.clone())
                }
                _ => a.with_len(n),
            })
            .collect::<Result<Vec<_>>>()?;
        Domain::new(axes)
    }

    /// A domain `factor` times finer on every resizable axis: a uniform axis of `n` nodes gets
    /// `(n - 1) * factor + 1` (so the old nodes stay nodes), Chebyshev and Gauss-Legendre axes
    /// get `n * factor`; discrete and explicit-point axes are kept.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] if `factor == 0` or a new axis would be too large.
    pub fn refined(&self, factor: usize) -> Result<Domain> {
        if factor == 0 {
            return Err(Error::param(
                "factor",
                "the refinement factor must be at least 1",
            ));
        }
        let too_large = || Error::param("factor", "the refined axis would have too many nodes");
        let modes = self
            .axes()
            .iter()
            .map(|a| match a {
                Axis::Uniform { n, .. } => (n - 1)
                    .checked_mul(factor)
                    .and_then(|m| m.checked_add(1))
                    .ok_or_else(too_large),
                Axis::Chebyshev { n, .. } | Axis::GaussLegendre { n, .. } => {
                    n.checked_mul(factor).ok_or_else(too_large)
                }
                Axis::Points(_) | Axis::Discrete(_) | Axis::Basis(_) => Ok(a.len()),
            })
            .collect::<Result<Vec<_>>>()?;
        self.with_modes(&modes)
    }

    /// Quadrature weights of every axis ([`Axis::weights`]): Gauss-Legendre weights,
    /// trapezoid weights on other continuous axes, ones on discrete axes.
    pub fn quadrature_weights(&self) -> Vec<Vec<f64>> {
        self.axes().iter().map(Axis::weights).collect()
    }
}

impl TensorTrain {
    /// The TT on `new_domain` whose slices are this TT's interpolated slices at the new
    /// nodes (thesis 2.5.2): `G'_k[:, i, :] = sum_l w_l G_k[:, i_l, :]` with the stencil of
    /// node `i` of `new_domain`'s axis `k` on `domain`'s axis `k`. Ranks are unchanged.
    ///
    /// `new_domain` must have as many axes as `domain`, the same discrete axes (same
    /// category counts, same positions), and every new node must lie within the old axis
    /// bounds.
    ///
    /// # Errors
    /// [`Error::Shape`] if the TT does not match `domain`, or `new_domain` is incompatible
    /// (the message names the axis); [`Error::TooLarge`] (`new_domain`) if the refined cores
    /// exceed [`memory::limit`].
    pub fn refine(&self, domain: &Domain, new_domain: &Domain, interp: Interp) -> Result<Self> {
        self.check_domain(domain)?;
        if new_domain.ndim() != domain.ndim() {
            return Err(Error::shape(format!(
                "the new domain has {} axes but the old one has {}",
                new_domain.ndim(),
                domain.ndim()
            )));
        }
        let entries = (0..self.ndim()).fold(0usize, |t, k| {
            let c = self.core(k);
            t.saturating_add(memory::bytes(&[c.r0, new_domain.axis(k).len(), c.r1]))
        });
        memory::check("new_domain", memory::bytes(&[entries, 8]))?;
        let mut cores = Vec::with_capacity(self.ndim());
        for k in 0..self.ndim() {
            let (old, new) = (domain.axis(k), new_domain.axis(k));
            let c = self.core(k);
            if old.is_discrete() || new.is_discrete() || new.is_basis() {
                if old != new {
                    return Err(Error::shape(format!(
                        "axis {k}: discrete and basis axes must be kept as they are, got \
                         {old:?} -> {new:?}"
                    )));
                }
                cores.push(c.to_owned());
                continue;
            }
            let (lo, hi) = old.bounds();
            let new_nodes = new_domain.nodes(k);
            if let Some(v) = new_nodes.iter().find(|&&v| v < lo || v > hi) {
                return Err(Error::shape(format!(
                    "axis {k}: new node {v} lies outside the old axis bounds [{lo}, {hi}]"
                )));
            }
            let m = new_nodes.len();
            let mut core = Core::zeros(c.r0, m, c.r1);
            let mut phi = vec![0.0; c.n];
            for (i, &v) in new_nodes.iter().enumerate() {
                // A basis axis projects onto the new nodes: slice i is W_k(v) = sum_j
                // phi_j(v) G_k[:, j, :], F itself at the node.
                let pairs: Vec<(usize, f64)> = match old {
                    Axis::Basis(bs) => {
                        bs.eval_into(v, &mut phi);
                        phi.iter()
                            .copied()
                            .enumerate()
                            .filter(|p| p.1 != 0.0)
                            .collect()
                    }
                    _ => axis_stencil(old, domain.nodes(k), v, interp)
                        .pairs()
                        .collect(),
                };
                for b in 0..c.r1 {
                    let dst = &mut core.data[c.r0 * (i + m * b)..c.r0 * (i + m * b + 1)];
                    for &(src_i, w) in &pairs {
                        let off = c.r0 * (src_i + c.n * b);
                        for (o, s) in dst.iter_mut().zip(&c.data[off..off + c.r0]) {
                            *o += w * s;
                        }
                    }
                }
            }
            cores.push(core);
        }
        TensorTrain::from_cores(cores)
    }
}
