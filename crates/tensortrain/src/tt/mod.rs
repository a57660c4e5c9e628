//! The [`TensorTrain`] type: storage, constructors, evaluation (thesis 2.5).
//!
//! # Data layout
//!
//! A TT of order `d` has cores `G_k` of shape `(r_{k-1}, n_k, r_k)`, `r_0 = r_d = 1`:
//!
//! ```text
//! T[i_0, ..., i_{d-1}] = G_0[:, i_0, :] G_1[:, i_1, :] ... G_{d-1}[:, i_{d-1}, :]
//! ```
//!
//! All cores live in one `Vec<f64>`; core `k` starts at `offsets[k]` and is stored in
//! **column-major** order: entry `(a, i, b)` is at `a + r_{k-1} (i + n_k b)`. Hence
//! - the left unfolding `(r_{k-1} n_k) x r_k` (row `a + r_{k-1} i`, column `b`) and
//! - the right unfolding `r_{k-1} x (n_k r_k)` (row `a`, column `i + n_k b`)
//!
//! are both zero-copy column-major views of the same memory ([`CoreRef::left`],
//! [`CoreRef::right`]), and slice `G_k[:, i, :]` is a column-major `r_{k-1} x r_k` matrix with
//! column stride `r_{k-1} n_k`.
//!
//! Dense tensors (for [`TensorTrain::full`] and TT-SVD) are flat arrays in **C order** (last
//! index fastest), as numpy users expect. Batches of multi-indices are row-major `len x d`.

mod algebra;
pub(crate) mod eval;
pub(crate) mod kernels;
mod ortho;
pub(crate) use ortho::{scale_pow2, with_exp};
mod reduce;
pub(crate) use reduce::matmul_cm;
mod round;

pub use kernels::EvalKernel;
pub use round::{tt_svd, tt_svd_with_report, RoundReport, RoundWorkspace};

use crate::error::{Error, Result};
use faer::{MatMut, MatRef};
use rand::{Rng, SeedableRng};

/// Largest number of dense entries [`TensorTrain::full`] will materialize (2^27 doubles = 1 GiB).
pub const MAX_FULL_ENTRIES: usize = 1 << 27;

/// A tensor in tensor-train format. See the module docs for the layout.
#[derive(Clone, Debug, PartialEq)]
pub struct TensorTrain {
    modes: Vec<usize>,
    ranks: Vec<usize>,
    offsets: Vec<usize>,
    data: Vec<f64>,
}

/// Borrowed view of one core `(r0, n, r1)`, column-major.
#[derive(Clone, Copy, Debug)]
pub struct CoreRef<'a> {
    /// Left rank `r_{k-1}`.
    pub r0: usize,
    /// Mode size `n_k`.
    pub n: usize,
    /// Right rank `r_k`.
    pub r1: usize,
    /// `r0 * n * r1` entries, column-major.
    pub data: &'a [f64],
}

/// Mutable view of one core.
#[derive(Debug)]
pub struct CoreMut<'a> {
    /// Left rank `r_{k-1}`.
    pub r0: usize,
    /// Mode size `n_k`.
    pub n: usize,
    /// Right rank `r_k`.
    pub r1: usize,
    /// `r0 * n * r1` entries, column-major.
    pub data: &'a mut [f64],
}

/// An owned core `(r0, n, r1)`, column-major; the unit from which TTs are assembled.
#[derive(Clone, Debug, PartialEq)]
pub struct Core {
    /// Left rank.
    pub r0: usize,
    /// Mode size.
    pub n: usize,
    /// Right rank.
    pub r1: usize,
    /// `r0 * n * r1` entries, column-major (`a + r0 (i + n b)`).
    pub data: Vec<f64>,
}

impl Core {
    /// A zero core.
    pub fn zeros(r0: usize, n: usize, r1: usize) -> Self {
        Core {
            r0,
            n,
            r1,
            data: vec![0.0; r0 * n * r1],
        }
    }
    /// Entry `(a, i, b)`.
    #[inline]
    pub fn at(&self, a: usize, i: usize, b: usize) -> f64 {
        self.data[a + self.r0 * (i + self.n * b)]
    }
    /// Mutable entry `(a, i, b)`.
    #[inline]
    pub fn at_mut(&mut self, a: usize, i: usize, b: usize) -> &mut f64 {
        &mut self.data[a + self.r0 * (i + self.n * b)]
    }
    /// Borrow as a [`CoreRef`].
    pub fn as_ref(&self) -> CoreRef<'_> {
        CoreRef {
            r0: self.r0,
            n: self.n,
            r1: self.r1,
            data: &self.data,
        }
    }
}

impl<'a> CoreRef<'a> {
    /// Entry `(a, i, b)`.
    #[inline]
    pub fn at(&self, a: usize, i: usize, b: usize) -> f64 {
        self.data[a + self.r0 * (i + self.n * b)]
    }
    /// Left unfolding `(r0 n) x r1`.
    pub fn left(&self) -> MatRef<'a, f64> {
        MatRef::from_column_major_slice(self.data, self.r0 * self.n, self.r1)
    }
    /// Right unfolding `r0 x (n r1)`.
    pub fn right(&self) -> MatRef<'a, f64> {
        MatRef::from_column_major_slice(self.data, self.r0, self.n * self.r1)
    }
    /// Slice `G[:, i, :]` as an `r0 x r1` view (column stride `r0 n`).
    pub fn slice(&self, i: usize) -> MatRef<'a, f64> {
        assert!(
            i < self.n,
            "slice index {i} out of range for mode size {}",
            self.n
        );
        let start = self.r0 * i;
        let len = if self.r1 == 0 {
            0
        } else {
            self.r0 * self.n * (self.r1 - 1) + self.r0
        };
        MatRef::from_column_major_slice_with_stride(
            &self.data[start..start + len],
            self.r0,
            self.r1,
            self.r0 * self.n,
        )
    }
    /// Copy into an owned [`Core`].
    pub fn to_owned(&self) -> Core {
        Core {
            r0: self.r0,
            n: self.n,
            r1: self.r1,
            data: self.data.to_vec(),
        }
    }
}

impl CoreMut<'_> {
    /// Left unfolding `(r0 n) x r1`, mutable.
    pub fn left(&mut self) -> MatMut<'_, f64> {
        MatMut::from_column_major_slice_mut(self.data, self.r0 * self.n, self.r1)
    }
    /// Right unfolding `r0 x (n r1)`, mutable.
    pub fn right(&mut self) -> MatMut<'_, f64> {
        MatMut::from_column_major_slice_mut(self.data, self.r0, self.n * self.r1)
    }
}

impl TensorTrain {
    /// Assemble a TT from owned cores, checking that neighbouring ranks agree and that the
    /// boundary ranks are 1.
    ///
    /// # Errors
    /// [`Error::Shape`] if the cores do not chain, a mode is zero, or there are no cores.
    pub fn from_cores(cores: Vec<Core>) -> Result<Self> {
        if cores.is_empty() {
            return Err(Error::shape("a tensor train needs at least one core"));
        }
        let mut modes = Vec::with_capacity(cores.len());
        let mut ranks = vec![cores[0].r0];
        let mut offsets = Vec::with_capacity(cores.len() + 1);
        let total: usize = cores.iter().map(|c| c.data.len()).sum();
        let mut data = Vec::with_capacity(total);
        for (k, c) in cores.into_iter().enumerate() {
            if c.data.len() != c.r0 * c.n * c.r1 {
                return Err(Error::shape(format!(
                    "core {k} has {} entries but shape ({}, {}, {}) needs {}",
                    c.data.len(),
                    c.r0,
                    c.n,
                    c.r1,
                    c.r0 * c.n * c.r1
                )));
            }
            if c.r0 != *ranks.last().unwrap() {
                return Err(Error::shape(format!(
                    "core {k} has left rank {} but core {} has right rank {}",
                    c.r0,
                    k.wrapping_sub(1),
                    ranks.last().unwrap()
                )));
            }
            offsets.push(data.len());
            modes.push(c.n);
            ranks.push(c.r1);
            data.extend_from_slice(&c.data);
        }
        offsets.push(data.len());
        Self::checked(modes, ranks, offsets, data)
    }

    /// Build from modes, ranks (length `d + 1`) and the concatenated column-major cores.
    ///
    /// # Errors
    /// [`Error::Shape`] if lengths disagree.
    pub fn from_parts(modes: Vec<usize>, ranks: Vec<usize>, data: Vec<f64>) -> Result<Self> {
        if ranks.len() != modes.len() + 1 {
            return Err(Error::shape(format!(
                "{} modes need {} ranks, got {}",
                modes.len(),
                modes.len() + 1,
                ranks.len()
            )));
        }
        let mut offsets = Vec::with_capacity(modes.len() + 1);
        let mut off = 0usize;
        for k in 0..modes.len() {
            offsets.push(off);
            off = ranks[k]
                .checked_mul(modes[k])
                .and_then(|v| v.checked_mul(ranks[k + 1]))
                .and_then(|v| v.checked_add(off))
                .ok_or_else(|| Error::TooLarge("core sizes overflow usize".into()))?;
        }
        offsets.push(off);
        if data.len() != off {
            return Err(Error::shape(format!(
                "modes {modes:?} and ranks {ranks:?} need {off} core entries, got {}",
                data.len()
            )));
        }
        Self::checked(modes, ranks, offsets, data)
    }

    /// The TT of these parts, if their shapes agree ([`TensorTrain::check_shape`]).
    fn checked(
        modes: Vec<usize>,
        ranks: Vec<usize>,
        offsets: Vec<usize>,
        data: Vec<f64>,
    ) -> Result<Self> {
        let tt = TensorTrain {
            modes,
            ranks,
            offsets,
            data,
        };
        tt.check_shape()?;
        Ok(tt)
    }

    fn check_shape(&self) -> Result<()> {
        let d = self.modes.len();
        if d == 0 {
            return Err(Error::shape("a tensor train needs at least one core"));
        }
        if self.ranks[0] != 1 || self.ranks[d] != 1 {
            return Err(Error::shape(format!(
                "boundary ranks must be 1, got r_0 = {} and r_d = {}",
                self.ranks[0], self.ranks[d]
            )));
        }
        if let Some(k) = self.modes.iter().position(|&n| n == 0) {
            return Err(Error::shape(format!("mode {k} has size 0")));
        }
        if let Some(k) = self.ranks.iter().position(|&r| r == 0) {
            return Err(Error::shape(format!("rank r_{k} is 0")));
        }
        Ok(())
    }

    /// Check all invariants: chained shapes, unit boundary ranks, finite entries.
    ///
    /// # Errors
    /// [`Error::Shape`] or [`Error::Format`] naming the first violation.
    pub fn check_invariants(&self) -> Result<()> {
        self.check_shape()?;
        if self.offsets.len() != self.modes.len() + 1
            || *self.offsets.last().unwrap() != self.data.len()
        {
            return Err(Error::shape("core offsets do not match the data length"));
        }
        for k in 0..self.ndim() {
            let c = self.core(k);
            if c.data.len() != c.r0 * c.n * c.r1 {
                return Err(Error::shape(format!("core {k} has the wrong length")));
            }
            if let Some(p) = c.data.iter().position(|v| !v.is_finite()) {
                return Err(Error::Format(format!(
                    "core {k} holds a non-finite entry at flat position {p}"
                )));
            }
        }
        Ok(())
    }

    /// A constant TT (all ranks 1).
    pub fn constant(modes: &[usize], value: f64) -> Result<Self> {
        let cores = modes
            .iter()
            .enumerate()
            .map(|(k, &n)| Core {
                r0: 1,
                n,
                r1: 1,
                data: vec![if k == 0 { value } else { 1.0 }; n],
            })
            .collect();
        Self::from_cores(cores)
    }

    /// The rank-1 TT `T[i_0..] = v_0[i_0] v_1[i_1] ... v_{d-1}[i_{d-1}]` (outer product).
    pub fn rank1(vectors: &[Vec<f64>]) -> Result<Self> {
        let cores = vectors
            .iter()
            .map(|v| Core {
                r0: 1,
                n: v.len(),
                r1: 1,
                data: v.clone(),
            })
            .collect();
        Self::from_cores(cores)
    }

    /// A TT with the given modes and inner ranks (`ranks.len() == d - 1`) whose entries are
    /// i.i.d. normal with variance `1 / r_{k-1}` per core (so values stay O(1)), from a seed.
    pub fn random(modes: &[usize], inner_ranks: &[usize], seed: u64) -> Result<Self> {
        if modes.is_empty() || inner_ranks.len() + 1 != modes.len() {
            return Err(Error::shape(format!(
                "{} modes need {} inner ranks, got {}",
                modes.len(),
                modes.len().saturating_sub(1),
                inner_ranks.len()
            )));
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut ranks = vec![1];
        ranks.extend_from_slice(inner_ranks);
        ranks.push(1);
        let mut cores = Vec::with_capacity(modes.len());
        for (k, &n) in modes.iter().enumerate() {
            let (r0, r1) = (ranks[k], ranks[k + 1]);
            let scale = 1.0 / (r0 as f64).sqrt();
            let data = (0..r0 * n * r1)
                .map(|_| scale * standard_normal(&mut rng))
                .collect();
            cores.push(Core { r0, n, r1, data });
        }
        Self::from_cores(cores)
    }

    /// Number of cores `d`.
    pub fn ndim(&self) -> usize {
        self.modes.len()
    }
    /// Mode sizes `n_0..n_{d-1}`.
    pub fn modes(&self) -> &[usize] {
        &self.modes
    }
    /// Ranks `r_0..r_d` (length `d + 1`, `r_0 = r_d = 1`).
    pub fn ranks(&self) -> &[usize] {
        &self.ranks
    }
    /// Largest rank.
    pub fn max_rank(&self) -> usize {
        self.ranks.iter().copied().max().unwrap_or(1)
    }
    /// Number of stored parameters (sum of core sizes).
    pub fn num_params(&self) -> usize {
        self.data.len()
    }
    /// All core entries, concatenated.
    pub fn data(&self) -> &[f64] {
        &self.data
    }
    /// Number of entries of the dense tensor, or `None` if it overflows.
    pub fn numel(&self) -> Option<usize> {
        self.modes.iter().try_fold(1usize, |a, &n| a.checked_mul(n))
    }

    /// Core `k`.
    ///
    /// # Panics
    /// If `k >= ndim()`.
    pub fn core(&self, k: usize) -> CoreRef<'_> {
        CoreRef {
            r0: self.ranks[k],
            n: self.modes[k],
            r1: self.ranks[k + 1],
            data: &self.data[self.offsets[k]..self.offsets[k + 1]],
        }
    }

    /// Core `k`, mutable (shape fixed).
    ///
    /// # Panics
    /// If `k >= ndim()`.
    pub fn core_mut(&mut self, k: usize) -> CoreMut<'_> {
        CoreMut {
            r0: self.ranks[k],
            n: self.modes[k],
            r1: self.ranks[k + 1],
            data: &mut self.data[self.offsets[k]..self.offsets[k + 1]],
        }
    }

    /// Copies of all cores.
    pub fn cores(&self) -> Vec<Core> {
        (0..self.ndim()).map(|k| self.core(k).to_owned()).collect()
    }

    /// Replace core `k` (its shape may change as long as the chain stays consistent with the
    /// neighbours after all replacements; use [`TensorTrain::from_cores`] when unsure).
    ///
    /// # Errors
    /// [`Error::Shape`] if the new core does not chain with its neighbours.
    pub fn set_core(&mut self, k: usize, core: Core) -> Result<()> {
        let mut cores = self.cores();
        if k >= cores.len() {
            return Err(Error::shape(format!(
                "core {k} out of range for d = {}",
                cores.len()
            )));
        }
        cores[k] = core;
        *self = Self::from_cores(cores)?;
        Ok(())
    }

    /// Dense tensor in C order (last index fastest).
    ///
    /// # Errors
    /// [`Error::TooLarge`] if it has more than [`MAX_FULL_ENTRIES`] entries.
    pub fn full(&self) -> Result<Vec<f64>> {
        let numel = self
            .numel()
            .filter(|&n| n <= MAX_FULL_ENTRIES)
            .ok_or_else(|| {
                Error::TooLarge(format!(
                    "the dense tensor of modes {:?} has more than {MAX_FULL_ENTRIES} entries",
                    self.modes
                ))
            })?;
        // Contract left to right: `acc` is (prod n_0..n_k) x r_{k+1}, row-major with the
        // multi-index in C order, so the result is C-ordered.
        let mut acc = vec![1.0];
        let mut rows = 1usize;
        for k in 0..self.ndim() {
            let c = self.core(k);
            let mut next = vec![0.0; rows * c.n * c.r1];
            for row in 0..rows {
                let a_row = &acc[row * c.r0..(row + 1) * c.r0];
                for i in 0..c.n {
                    let out = &mut next[(row * c.n + i) * c.r1..(row * c.n + i + 1) * c.r1];
                    for (b, o) in out.iter_mut().enumerate() {
                        let col = &c.data[c.r0 * (i + c.n * b)..c.r0 * (i + c.n * b) + c.r0];
                        *o = a_row.iter().zip(col).map(|(x, y)| x * y).sum();
                    }
                }
            }
            acc = next;
            rows *= c.n;
        }
        debug_assert_eq!(acc.len(), numel);
        Ok(acc)
    }
}

/// A standard normal variate by Box-Muller (deterministic given the RNG stream).
pub(crate) fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    loop {
        let u: f64 = rng.random();
        let v: f64 = rng.random();
        if u > f64::MIN_POSITIVE {
            return (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos();
        }
    }
}

#[cfg(test)]
mod tests;
