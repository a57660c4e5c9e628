//! Exact low-rank fixtures: functions whose TT ranks on any grid are known in advance.
//!
//! - [`SeparableProduct`] `prod_k f_k(x_k)`: every TT rank is 1.
//! - [`SumOfTerms`] `sum_k g_k(x_k)`: inner ranks 2, as `[g_0(x_0), 1]` times the 2x2 cores
//!   `[[1, 0], [g_k(x_k), 1]]` times `[1, g_{d-1}(x_{d-1})]^T`.
//! - [`TrigOfSum`] `sin(w sum_k x_k)` or `cos(w sum_k x_k)`: inner ranks 2, by the angle-sum
//!   formula: `[sin a, cos a]` is carried through the rotation cores
//!   `[[cos b, -sin b], [sin b, cos b]]`.
//!
//! Each has `ranks()` (the exact TT ranks `r_0..r_d`, the ranks of the unfoldings on a grid
//! of at least two nodes per axis where the terms are not constant, which holds for the
//! `standard` fixtures on every such grid) and `to_tt(&Domain)`, the exact TT on the nodes.

use super::check_dim;
use super::{KnownOptimum, TestFunction};
use crate::domain::Domain;
use crate::error::{Error, Result};
use crate::func::BatchFn;
use crate::tt::{Core, TensorTrain};
use std::sync::Arc;

/// A shared univariate function, the building block of the separable fixtures.
pub type UnivariateFn = Arc<dyn Fn(f64) -> f64 + Send + Sync>;

/// Inner ranks 2 for `d >= 2`: `[1, 2, ..., 2, 1]`; `[1, 1]` for `d = 1`.
fn rank2(d: usize) -> Vec<usize> {
    (0..=d)
        .map(|k| if k == 0 || k == d { 1 } else { 2 })
        .collect()
}

/// Univariate terms `g_k` on a box: what [`SeparableProduct`] multiplies and [`SumOfTerms`]
/// adds.
#[derive(Clone)]
struct Terms {
    fns: Vec<UnivariateFn>,
    bounds: Vec<(f64, f64)>,
}

impl Terms {
    /// # Errors
    /// [`Error::Shape`] if the lengths differ, [`Error::InvalidParam`] for no terms or bad
    /// bounds.
    fn new(fns: Vec<UnivariateFn>, bounds: Vec<(f64, f64)>) -> Result<Self> {
        check_dim("fixture", fns.len(), 1)?;
        if bounds.len() != fns.len() {
            return Err(Error::shape(format!(
                "{} univariate functions but {} bounds",
                fns.len(),
                bounds.len()
            )));
        }
        if let Some((k, b)) = bounds
            .iter()
            .enumerate()
            .find(|(_, b)| !(b.0.is_finite() && b.1.is_finite() && b.0 < b.1))
        {
            return Err(Error::param(
                "bounds",
                format!("axis {k} has bad bounds {b:?}"),
            ));
        }
        Ok(Terms { fns, bounds })
    }

    /// The `d` terms `term(0), ..`, on `[-1, 1]^d`.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for `d == 0`.
    fn standard(
        name: &'static str,
        d: usize,
        term: impl Fn(usize) -> UnivariateFn,
    ) -> Result<Self> {
        check_dim(name, d, 1)?;
        Self::new((0..d).map(term).collect(), vec![(-1.0, 1.0); d])
    }

    /// `g_k(x_k)` for each `k`.
    fn at<'a>(&'a self, x: &'a [f64]) -> impl Iterator<Item = f64> + 'a {
        x.iter().zip(&self.fns).map(|(&v, g)| g(v))
    }

    /// `g_k` on the nodes of axis `k` of `domain`, for each `k`.
    ///
    /// # Errors
    /// [`Error::Shape`] if the number of axes differs.
    fn on_nodes(&self, domain: &Domain) -> Result<Vec<Vec<f64>>> {
        check_domain(self.fns.len(), domain)?;
        Ok(self
            .fns
            .iter()
            .enumerate()
            .map(|(k, g)| domain.nodes(k).iter().map(|&x| g(x)).collect())
            .collect())
    }
}

fn check_domain(d: usize, domain: &Domain) -> Result<()> {
    if domain.ndim() != d {
        return Err(Error::shape(format!(
            "the function takes {d} variables but the domain has {} axes",
            domain.ndim()
        )));
    }
    Ok(())
}

/// [`BatchFn`] by `value` row by row, and [`TestFunction`] on the terms' box without a
/// tracked optimum, for a fixture made of [`Terms`].
macro_rules! terms_fn {
    ($t:ty) => {
        impl BatchFn for $t {
            fn ndim(&self) -> usize {
                self.terms.fns.len()
            }
            fn eval_points(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
                crate::func::map_rows(self.terms.fns.len(), x, out, |p| self.value(p))
            }
        }

        impl TestFunction for $t {
            fn name(&self) -> &str {
                Self::NAME
            }
            fn bounds(&self) -> Vec<(f64, f64)> {
                self.terms.bounds.clone()
            }
            fn optimum(&self) -> Option<(Vec<f64>, f64)> {
                None
            }
        }
    };
}

/// The separable product `prod_k f_k(x_k)` (TT rank 1).
#[derive(Clone)]
pub struct SeparableProduct {
    terms: Terms,
}

impl SeparableProduct {
    /// Registry name.
    pub const NAME: &'static str = "product";

    /// The product of `factors` on the box `bounds`.
    ///
    /// # Errors
    /// [`Error::Shape`] if the lengths differ, [`Error::InvalidParam`] for no factors or bad
    /// bounds.
    pub fn new(factors: Vec<UnivariateFn>, bounds: Vec<(f64, f64)>) -> Result<Self> {
        let terms = Terms::new(factors, bounds)?;
        Ok(SeparableProduct { terms })
    }

    /// `prod_k (1.5 + sin(x_k + k / 2))` on `[-1, 1]^d` (factors in `[0.5, 2.5]`).
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for `d == 0`.
    pub fn standard(d: usize) -> Result<Self> {
        let terms = Terms::standard(Self::NAME, d, |k| {
            let p = 0.5 * k as f64;
            Arc::new(move |x: f64| 1.5 + (x + p).sin())
        })?;
        Ok(SeparableProduct { terms })
    }

    /// Value at one point.
    pub fn value(&self, x: &[f64]) -> f64 {
        self.terms.at(x).product()
    }

    /// Exact TT ranks: all 1.
    pub fn ranks(&self) -> Vec<usize> {
        vec![1; self.terms.fns.len() + 1]
    }

    /// The exact rank-1 TT on the nodes of `domain`.
    ///
    /// # Errors
    /// [`Error::Shape`] if the number of axes differs.
    pub fn to_tt(&self, domain: &Domain) -> Result<TensorTrain> {
        TensorTrain::rank1(&self.terms.on_nodes(domain)?)
    }
}

terms_fn!(SeparableProduct);

/// The sum of univariate terms `sum_k g_k(x_k)` (inner TT ranks 2; 1 for `d = 1`).
#[derive(Clone)]
pub struct SumOfTerms {
    terms: Terms,
}

impl SumOfTerms {
    /// Registry name.
    pub const NAME: &'static str = "sum";

    /// The sum of `terms` on the box `bounds`.
    ///
    /// # Errors
    /// As [`SeparableProduct::new`].
    pub fn new(terms: Vec<UnivariateFn>, bounds: Vec<(f64, f64)>) -> Result<Self> {
        let terms = Terms::new(terms, bounds)?;
        Ok(SumOfTerms { terms })
    }

    /// `sum_k sin(x_k + k / 2) + (k + 1) x_k / 10` on `[-1, 1]^d`.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for `d == 0`.
    pub fn standard(d: usize) -> Result<Self> {
        let terms = Terms::standard(Self::NAME, d, |k| {
            let (p, s) = (0.5 * k as f64, 0.1 * (k + 1) as f64);
            Arc::new(move |x: f64| (x + p).sin() + s * x)
        })?;
        Ok(SumOfTerms { terms })
    }

    /// Value at one point.
    pub fn value(&self, x: &[f64]) -> f64 {
        self.terms.at(x).sum()
    }

    /// Exact TT ranks `[1, 2, ..., 2, 1]` (`[1, 1]` for `d = 1`).
    pub fn ranks(&self) -> Vec<usize> {
        rank2(self.terms.fns.len())
    }

    /// The exact TT on the nodes of `domain`, with [`SumOfTerms::ranks`].
    ///
    /// # Errors
    /// [`Error::Shape`] if the number of axes differs.
    pub fn to_tt(&self, domain: &Domain) -> Result<TensorTrain> {
        let d = self.terms.fns.len();
        let vals = self.terms.on_nodes(domain)?;
        if d == 1 {
            return TensorTrain::rank1(&vals);
        }
        let cores = vals
            .iter()
            .enumerate()
            .map(|(k, v)| {
                let (r0, r1) = (if k == 0 { 1 } else { 2 }, if k == d - 1 { 1 } else { 2 });
                let mut c = Core::zeros(r0, v.len(), r1);
                for (i, &g) in v.iter().enumerate() {
                    if k == 0 {
                        *c.at_mut(0, i, 0) = g;
                        *c.at_mut(0, i, 1) = 1.0;
                    } else {
                        *c.at_mut(0, i, 0) = 1.0;
                        *c.at_mut(1, i, 0) = g;
                        if k < d - 1 {
                            *c.at_mut(1, i, 1) = 1.0;
                        }
                    }
                }
                c
            })
            .collect();
        TensorTrain::from_cores(cores)
    }
}

terms_fn!(SumOfTerms);

/// `sin(w (x_0 + ... + x_{d-1}))` or `cos(w (x_0 + ... + x_{d-1}))` on `[-2, 2]^d` (inner TT
/// ranks 2; 1 for `d = 1`).
#[derive(Clone, Debug)]
pub struct TrigOfSum {
    d: usize,
    freq: f64,
    cos: bool,
}

impl TrigOfSum {
    /// `sin(freq * sum x)` (`cos = false`) or `cos(freq * sum x)` (`cos = true`).
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for `d == 0` or a non-finite or zero `freq`.
    pub fn new(d: usize, freq: f64, cos: bool) -> Result<Self> {
        check_dim(if cos { "cos-of-sum" } else { "sin-of-sum" }, d, 1)?;
        if !freq.is_finite() || freq == 0.0 {
            return Err(Error::param(
                "freq",
                format!("must be finite and nonzero, got {freq}"),
            ));
        }
        Ok(TrigOfSum { d, freq, cos })
    }
    /// `sin(x_0 + ... + x_{d-1})`.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for `d == 0`.
    pub fn sin_of_sum(d: usize) -> Result<Self> {
        Self::new(d, 1.0, false)
    }
    /// `cos(x_0 + ... + x_{d-1})`.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for `d == 0`.
    pub fn cos_of_sum(d: usize) -> Result<Self> {
        Self::new(d, 1.0, true)
    }

    /// Value at one point.
    pub fn value(&self, x: &[f64]) -> f64 {
        let s = self.freq * x.iter().sum::<f64>();
        if self.cos {
            s.cos()
        } else {
            s.sin()
        }
    }

    /// Exact TT ranks `[1, 2, ..., 2, 1]` (`[1, 1]` for `d = 1`).
    pub fn ranks(&self) -> Vec<usize> {
        rank2(self.d)
    }

    /// The exact TT on the nodes of `domain` (angle-sum cores, see the module docs).
    ///
    /// # Errors
    /// [`Error::Shape`] if the number of axes differs.
    pub fn to_tt(&self, domain: &Domain) -> Result<TensorTrain> {
        let d = self.d;
        check_domain(d, domain)?;
        let mut cores = Vec::with_capacity(d);
        for k in 0..d {
            let nodes = domain.nodes(k);
            let (r0, r1) = (if k == 0 { 1 } else { 2 }, if k == d - 1 { 1 } else { 2 });
            let mut c = Core::zeros(r0, nodes.len(), r1);
            for (i, &x) in nodes.iter().enumerate() {
                let (s, co) = (self.freq * x).sin_cos();
                match (k == 0, k == d - 1) {
                    (true, true) => *c.at_mut(0, i, 0) = if self.cos { co } else { s },
                    (true, false) => {
                        *c.at_mut(0, i, 0) = s;
                        *c.at_mut(0, i, 1) = co;
                    }
                    (false, true) => {
                        // Row [sin A, cos A] times this column gives sin(A + b) or cos(A + b).
                        let (top, bottom) = if self.cos { (-s, co) } else { (co, s) };
                        *c.at_mut(0, i, 0) = top;
                        *c.at_mut(1, i, 0) = bottom;
                    }
                    (false, false) => {
                        *c.at_mut(0, i, 0) = co;
                        *c.at_mut(0, i, 1) = -s;
                        *c.at_mut(1, i, 0) = s;
                        *c.at_mut(1, i, 1) = co;
                    }
                }
            }
            cores.push(c);
        }
        TensorTrain::from_cores(cores)
    }
}

impl BatchFn for TrigOfSum {
    fn ndim(&self) -> usize {
        self.d
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        crate::func::map_rows(self.d, x, out, |p| self.value(p))
    }
}

impl TestFunction for TrigOfSum {
    fn name(&self) -> &str {
        if self.cos {
            "cos-of-sum"
        } else {
            "sin-of-sum"
        }
    }
    fn bounds(&self) -> Vec<(f64, f64)> {
        vec![(-2.0, 2.0); self.d]
    }
    /// Minimum -1 where `freq * sum x` is `-pi/2` (sin) or `pi` (cos), spread evenly over
    /// the variables, if that point lies in `[-2, 2]^d`.
    fn optimum(&self) -> Option<(Vec<f64>, f64)> {
        let target = if self.cos {
            std::f64::consts::PI
        } else {
            -std::f64::consts::FRAC_PI_2
        };
        let xi = target / (self.freq * self.d as f64);
        (xi.abs() <= 2.0).then(|| (vec![xi; self.d], -1.0))
    }
    /// [`TestFunction::optimum`], noting that the minimum is attained on hyperplanes.
    fn global_optimum(&self) -> KnownOptimum {
        match self.optimum() {
            Some((x, value)) => KnownOptimum::Minimum {
                x,
                value,
                note: Some(
                    "the minimizers form hyperplanes on which the sum of the variables is constant",
                ),
            },
            None => KnownOptimum::Unknown,
        }
    }
}
