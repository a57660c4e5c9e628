//! The black box: batched evaluation traits and adapters.
//!
//! - [`TensorFn`]: what cross approximation sees. A row-major batch of multi-indices
//!   (`len x d`, `usize`) in, one value per row out.
//! - [`BatchFn`]: a function of points. A row-major batch of points (`len x d`, `f64`) in,
//!   values out. Implement it directly to receive whole batches (to vectorize, or to send
//!   them to a GPU); or wrap a per-point closure in [`PointFn`], which evaluates batches in
//!   parallel with rayon.
//! - [`OnGrid`] joins a [`BatchFn`] and a [`Domain`] into a [`TensorFn`].
//! - [`expr`]: arithmetic expressions of `x0 .. x{d-1}` parsed from text, compiled and
//!   evaluated over whole batches; an [`expr::Expr`] is a [`BatchFn`].
//!
//! Counting, caching and the non-finite check are wrappers around these traits (see
//! [`Cached`]), never inside the algorithms.

mod cached;
pub mod expr;

pub use cached::{Cached, EvalStats};

use crate::domain::Domain;
use crate::error::{Error, Result};
use rayon::prelude::*;

/// Rows per rayon task when a per-point closure is evaluated in parallel.
const PAR_CHUNK: usize = 64;

/// A function on the multi-indices of a grid with the given modes, evaluated in batches.
pub trait TensorFn: Sync {
    /// Mode sizes `n_0..n_{d-1}`.
    fn modes(&self) -> &[usize];
    /// Evaluate `out.len()` multi-indices stored row-major in `idx` (`idx.len() == out.len() * d`).
    ///
    /// # Errors
    /// Whatever the user's function reports.
    fn eval_idx(&self, idx: &[usize], out: &mut [f64]) -> Result<()>;
    /// The point behind a multi-index, for error messages (None if not on a domain).
    fn point_of(&self, _idx: &[usize]) -> Option<Vec<f64>> {
        None
    }
}

/// A function of `d` real variables, evaluated in batches of points.
pub trait BatchFn: Sync {
    /// Number of variables.
    fn ndim(&self) -> usize;
    /// Evaluate `out.len()` points stored row-major in `x` (`x.len() == out.len() * d`).
    ///
    /// # Errors
    /// Whatever the user's function reports.
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> Result<()>;
}

/// A boxed function is the function (so `Box<dyn BatchFn + Send>` and
/// `Box<dyn TestFunction>` go wherever a `BatchFn` does).
///
/// [`TestFunction`]: crate::testfns::TestFunction
impl<F: BatchFn + ?Sized> BatchFn for Box<F> {
    fn ndim(&self) -> usize {
        (**self).ndim()
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        (**self).eval_points(x, out)
    }
}

/// A borrowed function is the function.
impl<F: BatchFn + ?Sized> BatchFn for &F {
    fn ndim(&self) -> usize {
        (**self).ndim()
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        (**self).eval_points(x, out)
    }
}

/// A per-point closure `f(&[f64]) -> f64`, evaluated over batches in parallel.
pub struct PointFn<F> {
    ndim: usize,
    f: F,
}

impl<F: Fn(&[f64]) -> f64 + Sync> PointFn<F> {
    /// Wrap `f`, a function of `ndim` variables.
    pub fn new(ndim: usize, f: F) -> Self {
        PointFn { ndim, f }
    }
}

impl<F: Fn(&[f64]) -> f64 + Sync> BatchFn for PointFn<F> {
    fn ndim(&self) -> usize {
        self.ndim
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        map_rows(self.ndim, x, out, &self.f)
    }
}

/// A whole-batch closure `f(points, out) -> Result<()>` (the user parallelizes, if at all).
pub struct FnBatch<F> {
    ndim: usize,
    f: F,
}

impl<F: Fn(&[f64], &mut [f64]) -> Result<()> + Sync> FnBatch<F> {
    /// Wrap `f`, a batched function of `ndim` variables.
    pub fn new(ndim: usize, f: F) -> Self {
        FnBatch { ndim, f }
    }
}

impl<F: Fn(&[f64], &mut [f64]) -> Result<()> + Sync> BatchFn for FnBatch<F> {
    fn ndim(&self) -> usize {
        self.ndim
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        check_batch(x.len(), out.len(), self.ndim)?;
        (self.f)(x, out)
    }
}

/// A per-multi-index closure `f(&[usize]) -> f64` on a grid, evaluated in parallel.
pub struct IdxFn<F> {
    modes: Vec<usize>,
    f: F,
}

impl<F: Fn(&[usize]) -> f64 + Sync> IdxFn<F> {
    /// Wrap `f` on a grid with the given modes.
    pub fn new(modes: Vec<usize>, f: F) -> Self {
        IdxFn { modes, f }
    }
}

impl<F: Fn(&[usize]) -> f64 + Sync> TensorFn for IdxFn<F> {
    fn modes(&self) -> &[usize] {
        &self.modes
    }
    fn eval_idx(&self, idx: &[usize], out: &mut [f64]) -> Result<()> {
        map_rows(self.modes.len(), idx, out, &self.f)
    }
}

/// A [`BatchFn`] sampled on the nodes of a [`Domain`]: a [`TensorFn`].
pub struct OnGrid<'a, F: ?Sized> {
    domain: &'a Domain,
    modes: Vec<usize>,
    f: &'a F,
}

impl<'a, F: BatchFn + ?Sized> OnGrid<'a, F> {
    /// Join `f` and `domain`.
    ///
    /// # Errors
    /// [`Error::Shape`] if `f.ndim() != domain.ndim()`.
    pub fn new(domain: &'a Domain, f: &'a F) -> Result<Self> {
        if f.ndim() != domain.ndim() {
            return Err(Error::shape(format!(
                "the function takes {} variables but the domain has {} axes",
                f.ndim(),
                domain.ndim()
            )));
        }
        Ok(OnGrid {
            domain,
            modes: domain.modes(),
            f,
        })
    }
    /// The domain.
    pub fn domain(&self) -> &Domain {
        self.domain
    }
}

impl<F: BatchFn + ?Sized> TensorFn for OnGrid<'_, F> {
    fn modes(&self) -> &[usize] {
        &self.modes
    }
    fn eval_idx(&self, idx: &[usize], out: &mut [f64]) -> Result<()> {
        let d = self.modes.len();
        check_batch(idx.len(), out.len(), d)?;
        let mut x = vec![0.0; idx.len()];
        for (xs, is) in x.chunks_exact_mut(d).zip(idx.chunks_exact(d)) {
            self.domain.point_into(is, xs);
        }
        self.f.eval_points(&x, out)
    }
    fn point_of(&self, idx: &[usize]) -> Option<Vec<f64>> {
        Some(self.domain.point(idx))
    }
}

/// A dense tensor in C order as a [`TensorFn`] (tests and small problems).
pub struct DenseFn<'a> {
    modes: Vec<usize>,
    strides: Vec<usize>,
    data: &'a [f64],
}

impl<'a> DenseFn<'a> {
    /// View `data` (C order) with shape `modes`.
    ///
    /// # Errors
    /// [`Error::Shape`] if the length does not match.
    pub fn new(modes: Vec<usize>, data: &'a [f64]) -> Result<Self> {
        let numel = modes.iter().try_fold(1usize, |a, &n| a.checked_mul(n));
        if numel != Some(data.len()) {
            return Err(Error::shape(format!(
                "dense tensor of shape {modes:?} needs {numel:?} entries, got {}",
                data.len()
            )));
        }
        let mut strides = vec![1; modes.len()];
        for k in (0..modes.len().saturating_sub(1)).rev() {
            strides[k] = strides[k + 1] * modes[k + 1];
        }
        Ok(DenseFn {
            modes,
            strides,
            data,
        })
    }
}

impl TensorFn for DenseFn<'_> {
    fn modes(&self) -> &[usize] {
        &self.modes
    }
    fn eval_idx(&self, idx: &[usize], out: &mut [f64]) -> Result<()> {
        let d = self.modes.len();
        check_batch(idx.len(), out.len(), d)?;
        for (o, i) in out.iter_mut().zip(idx.chunks_exact(d)) {
            *o = self.data[i
                .iter()
                .zip(&self.strides)
                .map(|(a, b)| a * b)
                .sum::<usize>()];
        }
        Ok(())
    }
}

/// `out[t] = f(row t of x)` for a row-major batch `x` of rows of length `d`, in parallel over
/// chunks of 64 rows for long batches: the one helper every per-row [`BatchFn`]
/// and [`TensorFn`] of the workspace evaluates with. Each value depends only on its row, so
/// the result does not depend on the thread count.
///
/// # Errors
/// [`Error::Shape`] if `x.len() != out.len() * d`.
///
/// # Examples
/// ```
/// let mut out = [0.0; 2];
/// tensortrain::func::map_rows(2, &[1.0, 2.0, 3.0, 4.0], &mut out, |r| r[0] * r[1]).unwrap();
/// assert_eq!(out, [2.0, 12.0]);
/// ```
pub fn map_rows<T, F>(d: usize, x: &[T], out: &mut [f64], f: F) -> Result<()>
where
    T: Sync,
    F: Fn(&[T]) -> f64 + Sync,
{
    map_rows_with(d, x, out, || (), |row, _| f(row))
}

/// [`map_rows`] with per-thread scratch: `init` makes one scratch value per rayon task (not
/// per row), `f(row, &mut scratch)` computes a value. For functions that need a work vector
/// (a Cholesky solve, a forward-kinematics chain) without allocating per row.
///
/// # Errors
/// [`Error::Shape`] if `x.len() != out.len() * d`.
pub fn map_rows_with<T, S, I, F>(d: usize, x: &[T], out: &mut [f64], init: I, f: F) -> Result<()>
where
    T: Sync,
    I: Fn() -> S + Sync,
    F: Fn(&[T], &mut S) -> f64 + Sync,
{
    check_batch(x.len(), out.len(), d)?;
    if d == 0 {
        return Ok(());
    }
    if out.len() <= PAR_CHUNK {
        let mut s = init();
        for (o, row) in out.iter_mut().zip(x.chunks_exact(d)) {
            *o = f(row, &mut s);
        }
    } else {
        out.par_chunks_mut(PAR_CHUNK)
            .zip(x.par_chunks(PAR_CHUNK * d))
            .for_each_init(&init, |s, (o, rows)| {
                for (v, row) in o.iter_mut().zip(rows.chunks_exact(d)) {
                    *v = f(row, s);
                }
            });
    }
    Ok(())
}

/// Check that a batch of `outputs` rows of `d` variables has `outputs * d` inputs.
///
/// # Errors
/// [`Error::Shape`] naming both counts.
pub fn check_batch(inputs: usize, outputs: usize, d: usize) -> Result<()> {
    if outputs.checked_mul(d) != Some(inputs) {
        return Err(Error::shape(format!(
            "a batch of {outputs} rows of {d} variables needs {} inputs, got {inputs}",
            outputs.saturating_mul(d)
        )));
    }
    Ok(())
}

/// A map applied to every value of a function: what [`MapValues`] applies.
///
/// Closures `Fn(f64) -> f64 + Sync` are maps; named types (a sign, a transform) implement it
/// to be stored in public structs.
pub trait ValueMap: Sync {
    /// The mapped value.
    fn map(&self, v: f64) -> f64;
}

impl<G: Fn(f64) -> f64 + Sync> ValueMap for G {
    fn map(&self, v: f64) -> f64 {
        self(v)
    }
}

/// `g(f(x))` for a [`BatchFn`] `f` and a [`ValueMap`] `g`: the one output-mapping adapter (a
/// sign, a cost-to-density transform, `exp(-s C^p)`).
///
/// ```
/// use tensortrain::func::{BatchFn, MapValues, PointFn};
/// let f = MapValues::new(PointFn::new(1, |x: &[f64]| x[0]), |v: f64| -2.0 * v);
/// let mut out = [0.0; 2];
/// f.eval_points(&[1.0, 3.0], &mut out).unwrap();
/// assert_eq!(out, [-2.0, -6.0]);
/// ```
#[derive(Clone, Debug)]
pub struct MapValues<F, G> {
    f: F,
    g: G,
}

impl<F: BatchFn, G: ValueMap> MapValues<F, G> {
    /// `g` after `f`.
    pub fn new(f: F, g: G) -> Self {
        MapValues { f, g }
    }
    /// The inner function.
    pub fn inner(&self) -> &F {
        &self.f
    }
    /// The map.
    pub fn map(&self) -> &G {
        &self.g
    }
}

impl<F: BatchFn, G: ValueMap> BatchFn for MapValues<F, G> {
    fn ndim(&self) -> usize {
        self.f.ndim()
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        self.f.eval_points(x, out)?;
        for v in out.iter_mut() {
            *v = self.g.map(*v);
        }
        Ok(())
    }
}
