//! [`TtFunction`]: a function on a domain in TT format, the one model type of the library.
//!
//! A tensor train alone is a table of numbers on a grid of multi-indices; what users
//! approximate, integrate, sample, condition, search and save is a *function*: the TT, the
//! [`Domain`] whose nodes its indices stand for, how to interpolate between the nodes, and a
//! few facts about how it was built. [`TtFunction`] owns all four and keeps them consistent
//! (its fields are private: the domain's node counts always equal the TT's modes, and the
//! cores are always finite).
//!
//! # What it offers
//!
//! | task | methods |
//! | --- | --- |
//! | evaluate | [`TtFunction::eval_points`], [`TtFunction::eval_points_with`] (another interpolation), [`TtFunction::eval_idx`]; [`BatchFn`], so a model is the black box of another cross |
//! | integrate | [`TtFunction::integral`], [`TtFunction::integrate_axes`] (quadrature weights of the domain), [`TtFunction::squared_integral`] (`int F^2`, closed form on basis axes) |
//! | basis models | [`TtFunction::projected`] (basis axes onto nodes); fitting from data in [`crate::fit`] |
//! | condition | [`TtFunction::condition`] (one value per fixed axis, any subset of axes), [`TtFunction::condition_batch`] (many rows at once) |
//! | search | [`TtFunction::top_k`], [`TtFunction::argmax_abs`], [`TtFunction::extrema`] (thesis Algorithm 5, 4.3.3) |
//! | sample | [`TtFunction::distribution`], [`TtFunction::sample`], [`TtFunction::sample_idx`] (thesis 2.9, Algorithms 1 and 4) |
//! | store | [`TtFunction::save`], [`TtFunction::load`] (`.ttm` or `.npz`, by content), [`TtFunction::to_bytes`], [`TtFunction::from_bytes`] |
//!
//! # Layout
//!
//! Points are row-major batches `len x ndim` (`f64`), multi-indices row-major `len x ndim`
//! (`usize`), as everywhere in the library. The metadata is a sorted string map that model
//! files store (format version 2); keys starting with `tt.` are reserved for the library
//! (the interpolation is stored under [`META_INTERP`] when it is not the default).
//!
//! # Right-orthogonal form
//!
//! [`TtFunction::orthogonalize_right`] brings cores `1..d` to right-orthogonal form (thesis
//! 2.7; the values are unchanged up to rounding) and remembers it. Sampling and the top-k
//! search need that form; a function that holds it (and anything conditioned on a leading run
//! of its axes, which keeps it) skips the `O(d n r^3)` orthogonalization at every call. Every
//! operation that changes the cores forgets it.
//!
//! # Examples
//!
//! ```
//! use tensortrain::cross::CrossParams;
//! use tensortrain::func::PointFn;
//! use tensortrain::{Domain, Interp, TtFunction};
//!
//! let domain = Domain::uniform(3, -1.0, 1.0, 41)?;
//! let f = PointFn::new(3, |x: &[f64]| (-(x[0] * x[0] + x[1] * x[1] + x[2] * x[2])).exp());
//! let (g, report) = TtFunction::cross(&f, domain, &CrossParams::default())?;
//! assert!(report.validation_error < 1e-6);
//! // exp(-x^2) integrates to sqrt(pi) erf(1) on [-1, 1].
//! let exact = 1.493_648_265_624_854_f64.powi(3);
//! assert!((g.integral()? - exact).abs() < 1e-3 * exact);
//! // Condition on x1 = 0.5: a function of (x0, x2).
//! let h = g.condition(&[(1, 0.5)])?;
//! let v = h.with_interp(Interp::Cubic).eval_points(&[0.1, -0.2])?[0];
//! assert!((v - (-(0.01 + 0.25 + 0.04f64)).exp()).abs() < 1e-3);
//! # Ok::<(), tensortrain::Error>(())
//! ```

mod ops;

pub use ops::{Found, FoundRange};

use crate::cross::{cross_on_domain, CrossParams, CrossReport, Observer};
use crate::domain::{Axis, Domain, Interp};
use crate::error::{Error, Result};
use crate::func::BatchFn;
use crate::tt::TensorTrain;
use std::collections::BTreeMap;
use std::path::Path;

/// The reserved metadata key under which a non-default interpolation is stored.
pub const META_INTERP: &str = "tt.interp";

/// A function on a [`Domain`] in TT format (see the module docs).
#[derive(Clone, Debug)]
pub struct TtFunction {
    tt: TensorTrain,
    domain: Domain,
    interp: Interp,
    metadata: BTreeMap<String, String>,
    /// Cores `1..d` are right-orthogonal (a cached property; see the module docs).
    right_orthogonal: bool,
}

impl PartialEq for TtFunction {
    /// Equal TT, domain, interpolation and metadata (the cached orthogonal form does not count).
    fn eq(&self, other: &Self) -> bool {
        self.tt == other.tt
            && self.domain == other.domain
            && self.interp == other.interp
            && self.metadata == other.metadata
    }
}

impl TtFunction {
    /// Join a TT and its domain.
    ///
    /// # Errors
    /// [`Error::Shape`] if the domain's node counts differ from the TT's modes;
    /// [`Error::InvalidParam`] (`tt`) if a core entry is not finite.
    pub fn new(tt: TensorTrain, domain: Domain) -> Result<Self> {
        check_parts(&tt, &domain)?;
        Ok(TtFunction {
            tt,
            domain,
            interp: Interp::default(),
            metadata: BTreeMap::new(),
            right_orthogonal: false,
        })
    }

    /// A TT on its bare index grid: axis `k` discrete with `n_k` categories.
    ///
    /// # Errors
    /// As [`TtFunction::new`]; [`Error::InvalidParam`] if a mode exceeds
    /// [`crate::domain::MAX_AXIS_NODES`].
    pub fn on_index_grid(tt: TensorTrain) -> Result<Self> {
        let axes = tt
            .modes()
            .iter()
            .map(|&n| Axis::discrete(n))
            .collect::<Result<Vec<_>>>()?;
        Self::new(tt, Domain::new(axes)?)
    }

    /// TT-cross of `f` on the nodes of `domain` ([`crate::cross::cross_on_domain`]).
    ///
    /// # Errors
    /// As [`crate::cross::cross`].
    pub fn cross(
        f: &dyn BatchFn,
        domain: Domain,
        params: &CrossParams,
    ) -> Result<(Self, CrossReport)> {
        Self::cross_observed(f, domain, params, None)
    }

    /// [`TtFunction::cross`] with a progress observer.
    ///
    /// # Errors
    /// As [`crate::cross::cross`].
    pub fn cross_observed(
        f: &dyn BatchFn,
        domain: Domain,
        params: &CrossParams,
        observer: Option<&mut dyn Observer>,
    ) -> Result<(Self, CrossReport)> {
        let (tt, report) = cross_on_domain(&domain, f, params, observer)?;
        Ok((Self::new(tt, domain)?, report))
    }

    /// The same function with another interpolation for [`TtFunction::eval_points`],
    /// [`TtFunction::condition`] and the [`BatchFn`] implementation.
    #[must_use]
    pub fn with_interp(mut self, interp: Interp) -> Self {
        self.interp = interp;
        self
    }

    /// Set the interpolation (see [`TtFunction::with_interp`]).
    pub fn set_interp(&mut self, interp: Interp) {
        self.interp = interp;
    }

    /// Replace the TT by another one on the same domain (a rounded or rescaled copy), keeping
    /// the interpolation and the metadata.
    ///
    /// # Errors
    /// As [`TtFunction::new`].
    pub fn with_tt(self, tt: TensorTrain) -> Result<Self> {
        check_parts(&tt, &self.domain)?;
        Ok(TtFunction {
            tt,
            right_orthogonal: false,
            ..self
        })
    }

    /// The TT.
    pub fn tt(&self) -> &TensorTrain {
        &self.tt
    }

    /// The domain: axis `k` gives the coordinates of the indices of mode `k`.
    pub fn domain(&self) -> &Domain {
        &self.domain
    }

    /// The interpolation along continuous axes used by default.
    pub fn interp(&self) -> Interp {
        self.interp
    }

    /// Number of variables `d`.
    pub fn ndim(&self) -> usize {
        self.tt.ndim()
    }

    /// Node counts `n_0..n_{d-1}`.
    pub fn modes(&self) -> &[usize] {
        self.tt.modes()
    }

    /// TT ranks `r_0..r_d`.
    pub fn ranks(&self) -> &[usize] {
        self.tt.ranks()
    }

    /// The TT, the domain and the metadata, taken apart.
    pub fn into_parts(self) -> (TensorTrain, Domain, BTreeMap<String, String>) {
        (self.tt, self.domain, self.metadata)
    }

    /// The key/value metadata (how the model was built: the function, the transform, which
    /// axes are task parameters...). Reserved `tt.` keys are not included.
    pub fn metadata(&self) -> &BTreeMap<String, String> {
        &self.metadata
    }

    /// One metadata value.
    pub fn meta(&self, key: &str) -> Option<&str> {
        self.metadata.get(key).map(String::as_str)
    }

    /// Set a metadata entry (replacing any previous value).
    ///
    /// # Errors
    /// [`Error::InvalidParam`] (`metadata`) for an empty key or a reserved `tt.` key.
    pub fn set_meta(&mut self, key: impl Into<String>, value: impl Into<String>) -> Result<()> {
        let key = key.into();
        if key.is_empty() || key.starts_with("tt.") {
            return Err(Error::param(
                "metadata",
                format!("keys must be non-empty and must not start with the reserved 'tt.', got '{key}'"),
            ));
        }
        self.metadata.insert(key, value.into());
        Ok(())
    }

    /// [`TtFunction::set_meta`] by value.
    ///
    /// # Errors
    /// As [`TtFunction::set_meta`].
    pub fn with_meta(mut self, key: impl Into<String>, value: impl Into<String>) -> Result<Self> {
        self.set_meta(key, value)?;
        Ok(self)
    }

    /// Remove a metadata entry, returning its value.
    pub fn remove_meta(&mut self, key: &str) -> Option<String> {
        self.metadata.remove(key)
    }

    /// Bring cores `1..d` to right-orthogonal form (values unchanged up to rounding) and
    /// remember it, so that sampling and searching skip the orthogonalization.
    pub fn orthogonalize_right(&mut self) {
        if !self.right_orthogonal {
            self.tt.orthogonalize_right();
            self.right_orthogonal = true;
        }
    }

    /// Whether the cores are known to be in right-orthogonal form.
    pub fn is_right_orthogonal(&self) -> bool {
        self.right_orthogonal
    }

    /// The point of a multi-index (the nodes of each axis).
    ///
    /// # Panics
    /// If an index is out of range (see [`Domain::point`]).
    pub fn point(&self, idx: &[usize]) -> Vec<f64> {
        self.domain.point(idx)
    }

    /// Values at a row-major batch of points (`len x ndim`), interpolating continuous axes
    /// with [`TtFunction::interp`].
    ///
    /// # Errors
    /// [`Error::Shape`] if the batch length is not a multiple of `ndim`;
    /// [`Error::OutOfDomain`] for a coordinate that is not a number or lies outside its axis.
    pub fn eval_points(&self, x: &[f64]) -> Result<Vec<f64>> {
        self.tt.eval_points(&self.domain, x, self.interp)
    }

    /// [`TtFunction::eval_points`] with another interpolation.
    ///
    /// # Errors
    /// As [`TtFunction::eval_points`].
    pub fn eval_points_with(&self, x: &[f64], interp: Interp) -> Result<Vec<f64>> {
        self.tt.eval_points(&self.domain, x, interp)
    }

    /// [`TtFunction::eval_points`] into `out` (`x.len() == out.len() * ndim`), no allocation.
    ///
    /// # Errors
    /// As [`TtFunction::eval_points`].
    pub fn eval_points_into(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        self.tt.eval_points_into(&self.domain, x, self.interp, out)
    }

    /// Values at a row-major batch of multi-indices (exact entries of the TT).
    ///
    /// # Errors
    /// [`Error::Shape`] for a batch of the wrong length or an index out of range.
    pub fn eval_idx(&self, idx: &[usize]) -> Result<Vec<f64>> {
        self.tt.try_eval_batch(idx)
    }

    /// The integral over the domain by the quadrature of each axis ([`Axis::weights`]:
    /// Gauss-Legendre weights, trapezoid weights on other continuous axes, sums over discrete
    /// axes).
    ///
    /// # Errors
    /// Only for internal inconsistencies (none expected).
    pub fn integral(&self) -> Result<f64> {
        self.tt.integrate(&self.domain.quadrature_weights())
    }

    /// The integral over the given axes: a function of the remaining axes, in their order.
    ///
    /// # Errors
    /// [`Error::Shape`] for an out-of-range or repeated axis, or if every axis is integrated
    /// (use [`TtFunction::integral`]).
    pub fn integrate_axes(&self, axes: &[usize]) -> Result<TtFunction> {
        let weights: Vec<Vec<f64>> = axes
            .iter()
            .map(|&k| {
                if k < self.ndim() {
                    Ok(self.domain.axis(k).weights())
                } else {
                    Err(Error::shape(format!(
                        "integrate_axes: axis {k} is out of range for {} axes",
                        self.ndim()
                    )))
                }
            })
            .collect::<Result<_>>()?;
        let tt = self.tt.contract_axes(axes, &weights)?;
        let free: Vec<Axis> = (0..self.ndim())
            .filter(|k| !axes.contains(k))
            .map(|k| self.domain.axis(k).clone())
            .collect();
        Ok(TtFunction::new(tt, Domain::new(free)?)?.with_interp(self.interp))
    }

    /// `int F(x)^2 dx` over the domain in closed form (thesis eq. 2.21): exact Gram matrices
    /// on basis axes, the axis quadrature on nodal axes ([`crate::basis::squared_integral`]);
    /// the normalizer of the density `F^2 / Z`.
    ///
    /// # Errors
    /// Only for internal inconsistencies (none expected).
    pub fn squared_integral(&self) -> Result<f64> {
        crate::basis::squared_integral(&self.tt, &self.domain)
    }

    /// The model with every basis axis replaced by a uniform axis of
    /// [`crate::basis::projection_nodes`] nodes on the same interval, whose core holds `F` at
    /// those nodes (`G'[:, j, :] = sum_i phi_i(u_j) G[:, i, :]`, exact at the nodes and
    /// interpolated between them like any nodal model). Other axes, the interpolation and the
    /// metadata are kept; a model without basis axes is returned as is.
    ///
    /// # Errors
    /// [`Error::TooLarge`] if the projected cores exceed the memory limit.
    pub fn projected(&self) -> Result<TtFunction> {
        if !self.domain.has_basis() {
            return Ok(self.clone());
        }
        let axes = self
            .domain
            .axes()
            .iter()
            .map(|a| match a {
                Axis::Basis(b) => Axis::uniform(b.lo(), b.hi(), crate::basis::projection_nodes(b)),
                a => Ok(a.clone()),
            })
            .collect::<Result<Vec<_>>>()?;
        let domain = Domain::new(axes)?;
        let tt = self.tt.refine(&self.domain, &domain, self.interp)?;
        let mut f = TtFunction::new(tt, domain)?.with_interp(self.interp);
        f.metadata = self.metadata.clone();
        Ok(f)
    }

    /// Write to `path`: numpy's `.npz` when the extension is `npz` (cores, nodes and the
    /// metadata; basis axes cannot be written there), the native model file otherwise (see
    /// [`crate::io`]).
    ///
    /// # Errors
    /// [`Error::Io`] if the file cannot be written.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        if has_ext(path, "npz") {
            crate::io::export_npz(self, path)
        } else {
            crate::io::save(self, path)
        }
    }

    /// Read a model file or an `.npz` file, told apart by their first bytes.
    ///
    /// # Errors
    /// [`Error::Io`] if the file cannot be read; [`Error::Format`] if it is neither a valid
    /// model file nor a valid `.npz` (the message says what is wrong).
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let bytes = std::fs::read(path.as_ref())?;
        if bytes.starts_with(b"PK") {
            crate::io::from_npz_bytes(&bytes)
        } else {
            crate::io::from_bytes(&bytes)
        }
    }

    /// The native model-file bytes (see [`crate::io`]).
    pub fn to_bytes(&self) -> Vec<u8> {
        crate::io::to_bytes(self)
    }

    /// From native model-file bytes.
    ///
    /// # Errors
    /// [`Error::Format`] (see [`crate::io`] for the checks).
    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        crate::io::from_bytes(bytes)
    }

    /// The metadata as stored in a file: the user's entries plus the reserved ones.
    pub(crate) fn stored_metadata(&self) -> BTreeMap<String, String> {
        let mut m = self.metadata.clone();
        if self.interp != Interp::default() {
            m.insert(META_INTERP.into(), interp_name(self.interp).into());
        }
        m
    }

    /// From the parts read from a file: reserved entries are taken out of the map.
    pub(crate) fn from_stored(
        tt: TensorTrain,
        domain: Domain,
        mut metadata: BTreeMap<String, String>,
    ) -> Result<Self> {
        let interp = match metadata.remove(META_INTERP) {
            None => Interp::default(),
            Some(s) => parse_interp(&s).ok_or_else(|| {
                Error::Format(format!(
                    "metadata {META_INTERP} = '{s}' is not an interpolation"
                ))
            })?,
        };
        metadata.retain(|k, _| !k.starts_with("tt."));
        let mut f = Self::new(tt, domain)?.with_interp(interp);
        f.metadata = metadata;
        Ok(f)
    }

    /// A function built by the library (the parts are known to agree): used by the
    /// operations that derive one function from another.
    pub(crate) fn derived(tt: TensorTrain, domain: Domain, interp: Interp, ortho: bool) -> Self {
        debug_assert!(check_parts(&tt, &domain).is_ok());
        TtFunction {
            tt,
            domain,
            interp,
            metadata: BTreeMap::new(),
            right_orthogonal: ortho,
        }
    }
}

impl BatchFn for TtFunction {
    fn ndim(&self) -> usize {
        self.tt.ndim()
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        self.eval_points_into(x, out)
    }
}

/// The name of an interpolation in files and on the command line.
pub fn interp_name(i: Interp) -> &'static str {
    match i {
        Interp::Nearest => "nearest",
        Interp::Linear => "linear",
        Interp::Cubic => "cubic",
    }
}

/// The interpolation of a name written by [`interp_name`].
pub fn parse_interp(s: &str) -> Option<Interp> {
    match s {
        "nearest" => Some(Interp::Nearest),
        "linear" => Some(Interp::Linear),
        "cubic" => Some(Interp::Cubic),
        _ => None,
    }
}

fn has_ext(path: &Path, ext: &str) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

fn check_parts(tt: &TensorTrain, domain: &Domain) -> Result<()> {
    let dm = domain.modes();
    if dm.as_slice() != tt.modes() {
        return Err(Error::shape(format!(
            "the domain has node counts {dm:?} but the tensor train has modes {:?}",
            tt.modes()
        )));
    }
    if let Some(p) = tt.data().iter().position(|v| !v.is_finite()) {
        return Err(Error::param(
            "tt",
            format!(
                "core entry {} at flat position {p} is not finite",
                tt.data()[p]
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests;
