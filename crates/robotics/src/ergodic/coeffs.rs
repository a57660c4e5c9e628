//! Fourier coefficients of a reference density (thesis 3.4.1, equation 3.6, appendix A.1)
//! and the frequency weights `Lambda` (thesis 3.3).
//!
//! ## Coefficients without a `d`-dimensional integral
//! With Gauss-Legendre nodes `x_j` and weights `w_j` (`j < N`) on every axis, the quadrature
//! of `c_k = int P(x) Phi_k(x) dx` is `sum_j w_{j_1}..w_{j_d} P(x_j) Phi_k(x_j)`. If the grid
//! values `P(x_j)` are a TT with cores `G^i` (from TT-cross), the sum factorizes core by core
//! and the coefficient TT has cores
//!
//! ```text
//! C^i[:, k, :] = sum_j w_j phi_k(x_j) G^i[:, j, :]     (r_{i-1} x K x r_i),
//! ```
//!
//! with the same ranks as the grid TT: `O(d N K r^2)` work after the cross. The density is
//! normalized on the box (`c` is computed for `P / int_box P`), because the time average of a
//! trajectory integrates to one.
//!
//! ## Closed form for Gaussian mixtures (tests)
//! For a component `N(mu, Sigma)` and plain cosines, with `t_s = s * omega` for the sign
//! patterns `s` in `{-1, 1}^d` (`omega_i = k_i pi / L_i`), the product-to-sum identity and the
//! characteristic function give
//!
//! ```text
//! int_{R^d} N(x; mu, Sigma) prod_i cos(omega_i (x_i - lo_i)) dx
//!     = 2^{-d} sum_s cos(t_s . (mu - lo)) exp(-t_s^T Sigma t_s / 2).
//! ```
//!
//! This integrates over all of `R^d`, not over the box: it is the box integral up to the
//! mass of the component outside the box (for a component at distance `m sigma` from every
//! face, at most `2 d` Gaussian tails `Q(m)`), so the tests use components well inside the
//! box. For a diagonal covariance the formula is a product of one-dimensional factors and
//! the coefficients are a TT of rank (at most) the number of components.

use super::basis::Basis;
use crate::{Error, Result};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;
use tensortrain::cross::{cross, cross_on_domain, CrossParams};
use tensortrain::func::{BatchFn, IdxFn};
use tensortrain::{Axis, Domain, TensorTrain};

/// Default number of Gauss-Legendre nodes per axis for the coefficients: `4 K`, at least 16.
pub fn default_nodes(basis_size: usize) -> usize {
    (4 * basis_size).max(16)
}

/// Largest dense tensor (entries) the dense reference routines build.
pub const MAX_DENSE: usize = 1 << 24;

/// The Fourier coefficients of a reference density in TT form, with their basis.
#[derive(Clone, Debug)]
pub struct Coefficients {
    basis: Basis,
    tt: TensorTrain,
}

impl Coefficients {
    /// Wrap a coefficient TT with modes `K` on every axis.
    ///
    /// # Errors
    /// [`Error::Shape`] if the TT's modes are not `[basis.size(); basis.ndim()]`.
    pub fn new(basis: Basis, tt: TensorTrain) -> Result<Self> {
        if tt.modes() != vec![basis.size(); basis.ndim()].as_slice() {
            return Err(Error::shape(format!(
                "coefficient TT has modes {:?}, the basis needs {} x {}",
                tt.modes(),
                basis.ndim(),
                basis.size()
            )));
        }
        Ok(Coefficients { basis, tt })
    }
    /// The basis.
    pub fn basis(&self) -> &Basis {
        &self.basis
    }
    /// The coefficient TT (modes `K` on every axis).
    pub fn tt(&self) -> &TensorTrain {
        &self.tt
    }
}

/// Parameters of [`fourier_coefficients`].
#[derive(Clone, Debug)]
pub struct CoefficientParams {
    /// Gauss-Legendre nodes per axis (`>= 2`); see [`default_nodes`].
    pub nodes: usize,
    /// TT-cross parameters for the grid values of the density.
    pub cross: CrossParams,
    /// Relative Frobenius tolerance of the final rounding of the coefficient TT (`>= 0`).
    pub round_tol: f64,
}

impl CoefficientParams {
    /// Defaults for a basis of `basis_size` functions per axis: [`default_nodes`], cross to
    /// `1e-6` relative validation error with rank at most 64, rounding to `1e-6`.
    pub fn for_basis(basis_size: usize) -> Self {
        CoefficientParams {
            nodes: default_nodes(basis_size),
            cross: CrossParams::default().tolerance(1e-6).max_rank(64),
            round_tol: 1e-6,
        }
    }
}

/// What [`fourier_coefficients`] did.
#[derive(Clone, Debug)]
pub struct CoefficientReport {
    /// Density evaluations of the cross.
    pub evals: usize,
    /// Ranks of the grid TT.
    pub grid_ranks: Vec<usize>,
    /// Validation error of the cross.
    pub validation_error: f64,
    /// Integral of the density over the box (by the same quadrature).
    pub mass: f64,
    /// Wall time in seconds.
    pub seconds: f64,
}

/// The Gauss-Legendre domain of `nodes` points per axis on the basis's box.
///
/// # Errors
/// [`Error::InvalidParam`] for `nodes < 2`.
pub fn quadrature_domain(basis: &Basis, nodes: usize) -> Result<Domain> {
    if nodes < 2 {
        return Err(Error::param(
            "nodes",
            format!("need at least 2 quadrature nodes, got {nodes}"),
        ));
    }
    let axes = (0..basis.ndim())
        .map(|i| Axis::gauss_legendre(basis.lo()[i], basis.hi()[i], nodes))
        .collect::<tensortrain::Result<Vec<_>>>()?;
    Ok(Domain::new(axes)?)
}

/// Passes evaluations through and fails on a negative or non-finite value.
struct NonNegative<'a> {
    f: &'a dyn BatchFn,
    max_bits: AtomicU64,
}

impl BatchFn for NonNegative<'_> {
    fn ndim(&self) -> usize {
        self.f.ndim()
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> tensortrain::Result<()> {
        self.f.eval_points(x, out)?;
        let d = self.ndim();
        for (j, &v) in out.iter().enumerate() {
            if v.is_nan() || v < 0.0 || !v.is_finite() {
                return Err(tensortrain::Error::param(
                    "density",
                    format!(
                        "a density must be finite and >= 0, got {v} at {:?}",
                        &x[j * d..(j + 1) * d]
                    ),
                ));
            }
            self.max_bits.fetch_max(v.to_bits(), Ordering::Relaxed);
        }
        Ok(())
    }
}

/// Fourier coefficients of `density` (equation 3.6): TT-cross of the density on the
/// Gauss-Legendre grid, the core-wise contraction above, normalization by the mass on the
/// box, rounding.
///
/// # Errors
/// [`Error::InvalidParam`] (`density`) for a negative or non-finite value, or a density that
/// is zero on every node of the grid; [`Error::Shape`] if `density.ndim() != basis.ndim()`;
/// cross and rounding errors.
pub fn fourier_coefficients(
    density: &dyn BatchFn,
    basis: &Basis,
    params: &CoefficientParams,
) -> Result<(Coefficients, CoefficientReport)> {
    let start = Instant::now();
    if density.ndim() != basis.ndim() {
        return Err(Error::shape(format!(
            "density has {} variables, the basis {}",
            density.ndim(),
            basis.ndim()
        )));
    }
    let domain = quadrature_domain(basis, params.nodes)?;
    let checked = NonNegative {
        f: density,
        max_bits: AtomicU64::new(0),
    };
    let (grid, rep) =
        cross_on_domain(&domain, &checked, &params.cross, None).map_err(|e| match e {
            tensortrain::Error::InvalidParam {
                name: "density",
                reason,
            } => Error::param("density", reason),
            e => Error::from(e),
        })?;
    if f64::from_bits(checked.max_bits.load(Ordering::Relaxed)) == 0.0 {
        return Err(Error::param(
            "density",
            "is zero on every sampled node; a reference density needs positive mass",
        ));
    }
    let nodes: Vec<Vec<f64>> = domain.axes().iter().map(|a| a.nodes()).collect();
    let weights: Vec<Vec<f64>> = domain.axes().iter().map(|a| a.weights()).collect();
    let mass = grid.integrate(&weights)?;
    if !(mass > 0.0 && mass.is_finite()) {
        return Err(Error::param(
            "density",
            format!("its integral over the box must be positive and finite, got {mass}"),
        ));
    }
    let mut tt = project(&grid, basis, &nodes, &weights)?;
    tt.scale_in_place(1.0 / mass);
    let tt = tt.round(params.round_tol, usize::MAX)?;
    let report = CoefficientReport {
        evals: rep.evals,
        grid_ranks: grid.ranks().to_vec(),
        validation_error: rep.validation_error,
        mass,
        seconds: start.elapsed().as_secs_f64(),
    };
    Ok((Coefficients::new(basis.clone(), tt)?, report))
}

/// The core-wise contraction of equation 3.6: a TT of grid values (modes `N`, nodes
/// `nodes[i]`, quadrature weights `weights[i]`) to the TT of its cosine coefficients (modes
/// `K`), without normalization.
///
/// # Errors
/// [`Error::Shape`] if the TT's dimension or modes disagree with the nodes or the basis.
pub fn project(
    grid: &TensorTrain,
    basis: &Basis,
    nodes: &[Vec<f64>],
    weights: &[Vec<f64>],
) -> Result<TensorTrain> {
    let d = basis.ndim();
    if grid.ndim() != d || nodes.len() != d || weights.len() != d {
        return Err(Error::shape(format!(
            "project: TT of {} dims, {} node and {} weight vectors, basis of {d}",
            grid.ndim(),
            nodes.len(),
            weights.len()
        )));
    }
    let kk = basis.size();
    let mut data = Vec::new();
    let mut phi = vec![0.0; kk];
    for i in 0..d {
        let core = grid.core(i);
        let n = core.n;
        if nodes[i].len() != n || weights[i].len() != n {
            return Err(Error::shape(format!(
                "project: axis {i} has {n} grid nodes but {} nodes and {} weights",
                nodes[i].len(),
                weights[i].len()
            )));
        }
        // b[k + K j] = w_j phi_k(x_j).
        let mut b = vec![0.0; kk * n];
        for j in 0..n {
            basis.eval_into(i, nodes[i][j], &mut phi);
            for k in 0..kk {
                b[k + kk * j] = weights[i][j] * phi[k];
            }
        }
        let (r0, r1) = (core.r0, core.r1);
        let start = data.len();
        data.resize(start + r0 * kk * r1, 0.0);
        let out = &mut data[start..];
        for bb in 0..r1 {
            for j in 0..n {
                let g = &core.data[r0 * (j + n * bb)..r0 * (j + n * bb) + r0];
                for k in 0..kk {
                    let c = b[k + kk * j];
                    let o = &mut out[r0 * (k + kk * bb)..r0 * (k + kk * bb) + r0];
                    for a in 0..r0 {
                        o[a] += c * g[a];
                    }
                }
            }
        }
    }
    Ok(TensorTrain::from_parts(
        vec![kk; d],
        grid.ranks().to_vec(),
        data,
    )?)
}

fn check_dense(basis: &Basis, n: usize, what: &str) -> Result<usize> {
    let d = basis.ndim() as u32;
    match n.checked_pow(d) {
        Some(m) if m <= MAX_DENSE => Ok(m),
        _ => Err(Error::param(
            "dim",
            format!("{what} needs {n}^{d} entries, more than {MAX_DENSE}"),
        )),
    }
}

/// Dense coefficients by full tensor-product quadrature (`nodes^d` density evaluations), C
/// order over `k`: the naive reference of Algorithm 2, normalized like
/// [`fourier_coefficients`].
///
/// # Errors
/// [`Error::InvalidParam`] if `nodes^d` or `K^d` exceeds [`MAX_DENSE`] or the density has no
/// positive mass; evaluation errors.
pub fn dense_coefficients(density: &dyn BatchFn, basis: &Basis, nodes: usize) -> Result<Vec<f64>> {
    let d = basis.ndim();
    let kk = basis.size();
    let m = check_dense(basis, nodes, "full quadrature")?;
    let nk = check_dense(basis, kk, "dense coefficients")?;
    let domain = quadrature_domain(basis, nodes)?;
    let xs: Vec<Vec<f64>> = domain.axes().iter().map(|a| a.nodes()).collect();
    let ws: Vec<Vec<f64>> = domain.axes().iter().map(|a| a.weights()).collect();
    // phi[i][j][k] = phi_k(x_j) on axis i.
    let mut phi = vec![vec![0.0; nodes * kk]; d];
    for i in 0..d {
        for j in 0..nodes {
            basis.eval_into(i, xs[i][j], &mut phi[i][j * kk..(j + 1) * kk]);
        }
    }
    let mut pts = vec![0.0; m * d];
    let mut idx = vec![0usize; d];
    for p in 0..m {
        unravel(p, nodes, &mut idx);
        for i in 0..d {
            pts[p * d + i] = xs[i][idx[i]];
        }
    }
    let mut vals = vec![0.0; m];
    density.eval_points(&pts, &mut vals)?;
    let mut c = vec![0.0; nk];
    let mut mass = 0.0;
    let mut kidx = vec![0usize; d];
    for p in 0..m {
        unravel(p, nodes, &mut idx);
        let mut w = vals[p];
        for i in (0..d).rev() {
            w *= ws[i][idx[i]];
        }
        mass += w;
        for (q, cq) in c.iter_mut().enumerate() {
            unravel(q, kk, &mut kidx);
            let mut v = w;
            for i in 0..d {
                v *= phi[i][idx[i] * kk + kidx[i]];
            }
            *cq += v;
        }
    }
    if !(mass > 0.0 && mass.is_finite()) {
        return Err(Error::param(
            "density",
            format!("its integral over the box must be positive and finite, got {mass}"),
        ));
    }
    c.iter_mut().for_each(|v| *v /= mass);
    Ok(c)
}

/// A Gaussian mixture given by its parameters, for the closed-form coefficients.
#[derive(Clone, Debug)]
pub struct MixtureParams<'a> {
    /// Component weights (summing to one for a probability density).
    pub weights: &'a [f64],
    /// Component means, each of length `d`.
    pub means: &'a [Vec<f64>],
    /// Component covariances, each `d x d` row-major.
    pub covariances: &'a [Vec<f64>],
}

fn check_mixture(basis: &Basis, g: &MixtureParams<'_>) -> Result<()> {
    let d = basis.ndim();
    let c = g.weights.len();
    if c == 0 || g.means.len() != c || g.covariances.len() != c {
        return Err(Error::shape(format!(
            "mixture: {c} weights, {} means, {} covariances",
            g.means.len(),
            g.covariances.len()
        )));
    }
    for m in 0..c {
        if g.means[m].len() != d || g.covariances[m].len() != d * d {
            return Err(Error::shape(format!(
                "mixture component {m}: mean of length {} and covariance of {} entries for d = {d}",
                g.means[m].len(),
                g.covariances[m].len()
            )));
        }
    }
    Ok(())
}

/// Closed-form coefficients of a Gaussian mixture (full covariances), dense in C order over
/// `k`, with the infinite-domain approximation described in the module docs.
///
/// # Errors
/// [`Error::Shape`] for inconsistent mixture parameters; [`Error::InvalidParam`] if `K^d`
/// exceeds [`MAX_DENSE`].
pub fn gmm_coefficients_dense(basis: &Basis, g: &MixtureParams<'_>) -> Result<Vec<f64>> {
    check_mixture(basis, g)?;
    let d = basis.ndim();
    let kk = basis.size();
    let nk = check_dense(basis, kk, "dense coefficients")?;
    let mut out = vec![0.0; nk];
    let mut kidx = vec![0usize; d];
    let mut t = vec![0.0; d];
    for (q, o) in out.iter_mut().enumerate() {
        unravel(q, kk, &mut kidx);
        let mut scale = 1.0;
        for i in 0..d {
            scale *= basis.scale(i, kidx[i]);
        }
        let mut sum = 0.0;
        // Sign patterns with s_0 = +1; -s gives the same term.
        for s in 0..(1usize << (d - 1)) {
            for i in 0..d {
                let sign = if i > 0 && (s >> (i - 1)) & 1 == 1 {
                    -1.0
                } else {
                    1.0
                };
                t[i] = sign * basis.frequency(i, kidx[i]);
            }
            for m in 0..g.weights.len() {
                let phase: f64 = (0..d).map(|i| t[i] * (g.means[m][i] - basis.lo()[i])).sum();
                let cov = &g.covariances[m];
                let mut quad = 0.0;
                for a in 0..d {
                    for b in 0..d {
                        quad += t[a] * cov[a * d + b] * t[b];
                    }
                }
                sum += g.weights[m] * phase.cos() * (-0.5 * quad).exp();
            }
        }
        *o = scale * sum * 2.0 / (1u64 << d) as f64;
    }
    Ok(out)
}

/// Closed-form coefficients of a mixture with diagonal covariances as a TT of rank at most
/// the number of components: `sum_m pi_m prod_i cos(omega_i (mu_i - lo_i)) exp(-omega_i^2
/// sigma_i^2 / 2)` (infinite-domain approximation, see the module docs). Off-diagonal
/// covariance entries are ignored.
///
/// # Errors
/// As [`gmm_coefficients_dense`] (no size limit).
pub fn gmm_coefficients_diagonal(basis: &Basis, g: &MixtureParams<'_>) -> Result<Coefficients> {
    check_mixture(basis, g)?;
    let d = basis.ndim();
    let kk = basis.size();
    let mut total: Option<TensorTrain> = None;
    for m in 0..g.weights.len() {
        let vecs: Vec<Vec<f64>> = (0..d)
            .map(|i| {
                let var = g.covariances[m][i * d + i];
                (0..kk)
                    .map(|k| {
                        let w = basis.frequency(i, k);
                        let f = basis.scale(i, k)
                            * (w * (g.means[m][i] - basis.lo()[i])).cos()
                            * (-0.5 * w * w * var).exp();
                        if i == 0 {
                            g.weights[m] * f
                        } else {
                            f
                        }
                    })
                    .collect()
            })
            .collect();
        let term = TensorTrain::rank1(&vecs)?;
        total = Some(match total {
            None => term,
            Some(t) => t.add(&term)?,
        });
    }
    let tt = total
        .expect("at least one component")
        .round(1e-14, usize::MAX)?;
    Coefficients::new(basis.clone(), tt)
}

/// The weight `Lambda_k = (1 + |k|^2)^{-(d+1)/2}` of one multi-index.
pub fn weight(k: &[usize]) -> f64 {
    let s: f64 = k.iter().map(|&v| (v * v) as f64).sum();
    (1.0 + s).powf(-0.5 * (k.len() as f64 + 1.0))
}

/// Default relative Frobenius tolerance of the weights TT.
pub const DEFAULT_WEIGHTS_TOL: f64 = 1e-3;

/// The weights `Lambda` as a TT on `{0..K-1}^d`: TT-cross of [`weight`] on the integer grid
/// (to relative validation error `tol / 10`), then rounding to relative Frobenius accuracy
/// `tol`.
///
/// # Errors
/// [`Error::InvalidParam`] for `d` outside `1..=15`, `K < 2` or a bad `tol`; cross errors.
pub fn weights_tt(d: usize, basis_size: usize, tol: f64) -> Result<TensorTrain> {
    super::basis::check_ndim(d)?;
    if basis_size < 2 {
        return Err(Error::param(
            "basis",
            format!("need K >= 2, got {basis_size}"),
        ));
    }
    if !(tol > 0.0 && tol < 1.0) {
        return Err(Error::param(
            "weights_tol",
            format!("must be in (0, 1), got {tol}"),
        ));
    }
    let f = IdxFn::new(vec![basis_size; d], weight);
    let params = CrossParams::default()
        .tolerance(tol / 10.0)
        .max_rank(32)
        .seed(1);
    let (tt, _) = cross(&f, &params, None)?;
    Ok(tt.round(tol, usize::MAX)?)
}

/// The C-order multi-index of entry `flat` of an array over `{0..n-1}^d` (`d = idx.len()`),
/// into `idx` (the last index runs fastest).
fn unravel(mut flat: usize, n: usize, idx: &mut [usize]) {
    for i in idx.iter_mut().rev() {
        *i = flat % n;
        flat /= n;
    }
}

/// The weights as a dense C-order array over `{0..K-1}^d`.
///
/// # Errors
/// [`Error::InvalidParam`] if `K^d` exceeds [`MAX_DENSE`].
pub fn weights_dense(basis: &Basis) -> Result<Vec<f64>> {
    let d = basis.ndim();
    let kk = basis.size();
    let nk = check_dense(basis, kk, "dense weights")?;
    let mut idx = vec![0usize; d];
    Ok((0..nk)
        .map(|q| {
            unravel(q, kk, &mut idx);
            weight(&idx)
        })
        .collect())
}
