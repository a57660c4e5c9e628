//! [`PreparedTt`]: a TT in the form the beam search reads (cores `1..d` right-orthogonal, core
//! 0 scaled by a tracked power of two).

use crate::error::{Error, Result};
use crate::linalg::clear_avx_upper;
use crate::tt::{scale_pow2, with_exp};
use crate::TensorTrain;

/// A TT prepared for [`super::top_k_prepared`]: cores `1..d` are right-orthogonal (their right
/// unfoldings `r_{k-1} x (n_k r_k)` have orthonormal rows) and core 0 is scaled by an exact
/// power of two so its largest entry lies in `[1, 2)`; the represented tensor is
/// `2^scale_exponent` times the stored one.
///
/// With right-orthogonal cores after axis `m`, the mass `sum P^2` of all completions of a
/// prefix `(i_0, ..., i_m)` is `||G_0[i_0] ... G_m[i_m]||^2` (the matrices `beta` of
/// Algorithm 5 are identities), which is what the beam ranks by.
///
/// Right orthogonality of core `k` depends only on cores `k..d`, so a model prepared once
/// offline stays prepared when its leading axes are fixed: see
/// [`PreparedTt::left_vector`] and [`super::top_k_conditioned`].
#[derive(Clone, Debug)]
pub struct PreparedTt {
    tt: TensorTrain,
    exp: i64,
}

impl PreparedTt {
    /// Right-orthogonalize a copy of `tt` by QR sweeps (thesis 2.7); `O(d n r^3)`.
    ///
    /// # Errors
    /// [`Error::Linalg`] if the TT holds non-finite entries (they reach core 0).
    pub fn new(tt: &TensorTrain) -> Result<Self> {
        let mut t = tt.clone();
        t.orthogonalize_right();
        Self::assume_right_orthogonal(t)
    }

    /// Take a TT whose cores `1..d` are already right-orthogonal (for example the cores of a
    /// model prepared once, behind a freshly computed first core), without checking or
    /// repeating the orthogonalization; only core 0 is rescaled. If the cores are not right
    /// orthogonal the search still returns valid multi-indices with their exact values, but
    /// ranks prefixes by the wrong masses (see [`PreparedTt::is_right_orthogonal`]).
    ///
    /// # Errors
    /// [`Error::Linalg`] if core 0 holds a non-finite entry.
    pub fn assume_right_orthogonal(mut tt: TensorTrain) -> Result<Self> {
        let core0 = tt.core_mut(0);
        let m = core0.data.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if !m.is_finite() || core0.data.iter().any(|x| !x.is_finite()) {
            return Err(Error::Linalg(
                "the tensor train holds non-finite entries; cannot rank prefixes".into(),
            ));
        }
        let exp = if m > 0.0 {
            (m.log2().floor() as i64).clamp(-1100, 1100)
        } else {
            0
        };
        scale_pow2(core0.data, -exp);
        Ok(PreparedTt { tt, exp })
    }

    /// Whether cores `1..d` are right-orthogonal to within `tol` (max deviation of the Gram
    /// matrices from the identity); `O(d n r^3)`.
    pub fn is_right_orthogonal(&self, tol: f64) -> bool {
        let ok = (1..self.tt.ndim()).all(|k| self.tt.is_right_orthogonal(k, tol));
        clear_avx_upper();
        ok
    }

    /// The stored cores (the tensor divided by `2^scale_exponent`).
    pub fn tt(&self) -> &TensorTrain {
        &self.tt
    }

    /// The exponent `e` with tensor `= 2^e *` [`PreparedTt::tt`].
    pub fn scale_exponent(&self) -> i64 {
        self.exp
    }

    /// Number of axes.
    pub fn ndim(&self) -> usize {
        self.tt.ndim()
    }

    /// Value of the represented tensor at `idx`.
    ///
    /// # Errors
    /// [`Error::Shape`] if `idx` has the wrong length or an index is out of range.
    pub fn value(&self, idx: &[usize]) -> Result<f64> {
        Ok(with_exp(self.tt.try_eval(idx)?, self.exp))
    }

    /// The row vector `G_0[i_0] G_1[i_1] ... G_{p-1}[i_{p-1}]` (length `r_p`) of the stored
    /// cores for a prefix `idx` of length `p < ndim`: the left state from which
    /// [`super::top_k_conditioned`] searches the remaining axes (the TT conditioned on
    /// the prefix, thesis 2.9.3, up to the factor `2^scale_exponent`). `O(p r^2)`.
    ///
    /// # Errors
    /// [`Error::Shape`] if `idx.len() >= ndim` or an index is out of range.
    pub fn left_vector(&self, idx: &[usize]) -> Result<Vec<f64>> {
        let d = self.tt.ndim();
        if idx.len() >= d {
            return Err(Error::shape(format!(
                "a prefix of a {d}-axis TT has at most {} indices, got {}",
                d - 1,
                idx.len()
            )));
        }
        let mut v = vec![1.0];
        for (k, &i) in idx.iter().enumerate() {
            let c = self.tt.core(k);
            if i >= c.n {
                return Err(Error::shape(format!(
                    "prefix index {i} out of range for mode {k} of size {}",
                    c.n
                )));
            }
            v = left_step(c.data, c.r0, c.n, c.r1, &v, i);
        }
        Ok(v)
    }
}

/// `v G[:, i, :]` for a column-major core `(r0, n, r1)`.
pub(crate) fn left_step(
    g: &[f64],
    r0: usize,
    n: usize,
    r1: usize,
    v: &[f64],
    i: usize,
) -> Vec<f64> {
    (0..r1)
        .map(|b| {
            let col = &g[r0 * (i + n * b)..r0 * (i + n * b) + r0];
            col.iter().zip(v).map(|(x, y)| x * y).sum()
        })
        .collect()
}
