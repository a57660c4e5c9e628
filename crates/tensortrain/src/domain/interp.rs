//! Interpolation of TT cores along continuous axes (thesis 2.5.1, eq. 2.7-2.9; Catmull-Rom).
//!
//! A TT on the nodes of a [`Domain`] becomes a function of continuous points by replacing
//! each slice `G_k[:, i, :]` with a matrix-valued function of `x_k` (eq. 2.9):
//!
//! ```text
//! G_k(x_k) = sum_l w_l(x_k) G_k[:, i_l, :],     P(x) = G_0(x_0) G_1(x_1) ... G_{d-1}(x_{d-1})
//! ```
//!
//! where `(i_l, w_l)` is the [`InterpWeights`] stencil of `x_k` on axis `k` (at most four
//! nodes). Since the interpolant is linear in the node values, the same stencil interpolates
//! every entry of the core, and the product never needs an interpolated core: the running row
//! vector is multiplied by the weighted slices directly, `O(d * 4 * r^2)` per point.
//!
//! # Schemes (nodes `x_0 < ... < x_{n-1}`, spacings `h_j = x_{j+1} - x_j`)
//! - [`Interp::Nearest`]: the value at the nearest node; a tie goes to the lower index.
//! - [`Interp::Linear`]: eq. 2.7 on the segment `[x_j, x_{j+1}]` holding `x`: exact for affine
//!   functions, error `O(h^2)`.
//! - [`Interp::Cubic`]: the cubic Hermite spline through the node values whose tangent at each
//!   node is the derivative of the parabola through that node and its two neighbours,
//!   `m_j = (h_j D_{j-1} + h_{j-1} D_j) / (h_{j-1} + h_j)` with `D_j = (y_{j+1} - y_j) / h_j`.
//!   On uniform nodes this is the central difference `(y_{j+1} - y_{j-1}) / (2h)`, i.e. the
//!   classical (uniform) Catmull-Rom spline; on non-uniform nodes it is the non-uniform
//!   finite-difference form. At the two ends the tangent is the derivative of the parabola
//!   through the first (last) three nodes (one-sided). All tangents are exact for quadratics,
//!   so the spline reproduces every polynomial of degree `<= 2` exactly, on every segment and
//!   every kind of axis; the error on smooth functions is `O(h^3)`. Interior segments use four
//!   nodes, end segments three. With two nodes it is linear, with one constant.
//!
//! All schemes are interpolating: at a node the stencil is that node with weight exactly 1.
//! Chebyshev and Gauss-Legendre nodes do not reach the axis bounds; between a bound and the
//! outermost node the end segment's polynomial is extended (so exactness is kept there too).
//! Discrete axes are never interpolated: `x` must be an integer category.

/// Interpolation scheme along continuous axes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Interp {
    /// Value of the nearest node.
    Nearest,
    /// Piecewise linear between the two neighbouring nodes (eq. 2.7).
    #[default]
    Linear,
    /// Cubic Catmull-Rom spline through the neighbouring four nodes (non-uniform nodes and
    /// the ends handled by the finite-difference tangents documented in the module).
    Cubic,
}

/// At most four (node index, weight) pairs: a point's interpolation stencil on one axis.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InterpWeights {
    /// Node indices.
    pub idx: [usize; 4],
    /// Weights (sum to 1).
    pub w: [f64; 4],
    /// Number of used entries (1 to 4).
    pub len: usize,
}

use super::{check_coord, Axis, Domain};
use crate::error::{Error, Result};
use crate::tt::kernels::{apply, chunk_len, BatchWs, Slices};
use crate::tt::{EvalKernel, TensorTrain};
use rayon::prelude::*;

/// Batches shorter than this are evaluated on the calling thread.
const PAR_MIN_BATCH: usize = 256;

impl InterpWeights {
    /// The single node `i` with weight 1.
    pub fn node(i: usize) -> Self {
        InterpWeights {
            idx: [i, 0, 0, 0],
            w: [1.0, 0.0, 0.0, 0.0],
            len: 1,
        }
    }

    /// The interpolated value `sum_l w_l values[idx_l]` of samples at the axis nodes.
    ///
    /// # Panics
    /// If an index is out of range for `values`.
    #[inline]
    pub fn apply(&self, values: &[f64]) -> f64 {
        (0..self.len).map(|l| self.w[l] * values[self.idx[l]]).sum()
    }

    /// The used `(index, weight)` pairs.
    pub fn pairs(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        (0..self.len).map(|l| (self.idx[l], self.w[l]))
    }
}

/// Index `j` of the segment `[x_j, x_{j+1}]` used for `x` (`n >= 2`), clamped to the end
/// segments outside the node hull.
#[inline]
fn segment(axis: &Axis, nodes: &[f64], x: f64) -> usize {
    let n = nodes.len();
    let guess = match axis {
        Axis::Uniform { lo, hi, n } => {
            let s = (x - lo) / (hi - lo) * ((n - 1) as f64);
            // `as` saturates on negative and NaN values.
            (s.floor() as usize).min(n - 2)
        }
        _ => nodes
            .partition_point(|&v| v <= x)
            .saturating_sub(1)
            .min(n - 2),
    };
    // Correct the rounding of the uniform guess so that x_j <= x < x_{j+1} where possible.
    let mut j = guess;
    while j > 0 && x < nodes[j] {
        j -= 1;
    }
    while j + 2 < n && x >= nodes[j + 1] {
        j += 1;
    }
    j
}

/// Stencil of `x` on an axis with the given cached nodes, without checking that `x` is in
/// the axis bounds (points outside are extrapolated from the end segment).
///
/// # Panics
/// If `nodes` is empty, or (discrete axes) `x` is not a category below `nodes.len()`.
pub fn axis_stencil(axis: &Axis, nodes: &[f64], x: f64, interp: Interp) -> InterpWeights {
    let n = nodes.len();
    assert!(n > 0, "an axis has at least one node");
    if axis.is_discrete() {
        assert!(
            x >= 0.0 && x.fract() == 0.0 && (x as usize) < n,
            "category {x} out of range 0..{n}"
        );
        return InterpWeights::node(x as usize);
    }
    if n == 1 {
        return InterpWeights::node(0);
    }
    let j = segment(axis, nodes, x);
    let (x0, x1) = (nodes[j], nodes[j + 1]);
    if x == x0 {
        return InterpWeights::node(j);
    }
    if x == x1 {
        return InterpWeights::node(j + 1);
    }
    let h = x1 - x0;
    let t = (x - x0) / h;
    match interp {
        Interp::Nearest => InterpWeights::node(if x - x0 <= x1 - x { j } else { j + 1 }),
        Interp::Linear => InterpWeights {
            idx: [j, j + 1, 0, 0],
            w: [1.0 - t, t, 0.0, 0.0],
            len: 2,
        },
        Interp::Cubic if n == 2 => InterpWeights {
            idx: [0, 1, 0, 0],
            w: [1.0 - t, t, 0.0, 0.0],
            len: 2,
        },
        Interp::Cubic => cubic(nodes, j, t),
    }
}

/// Hermite weights on segment `j` at local coordinate `t` (`n >= 3`).
fn cubic(nodes: &[f64], j: usize, t: f64) -> InterpWeights {
    let n = nodes.len();
    // The tangent at node m uses the parabola through nodes c-1, c, c+1 with
    // c = clamp(m, 1, n - 2); the stencil is the union over m = j, j + 1.
    let base = j.clamp(1, n - 2) - 1;
    let len = (j + 1).clamp(1, n - 2) + 2 - base;
    let mut w = [0.0; 4];
    let h = nodes[j + 1] - nodes[j];
    let (t2, t3) = (t * t, t * t * t);
    let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
    let h10 = t3 - 2.0 * t2 + t;
    let h01 = -2.0 * t3 + 3.0 * t2;
    let h11 = t3 - t2;
    w[j - base] += h00;
    w[j + 1 - base] += h01;
    for (node, coef) in [(j, h * h10), (j + 1, h * h11)] {
        // Tangent at `node` = derivative at `node` of the parabola through nodes c-1, c, c+1.
        let c = node.clamp(1, n - 2);
        let (xa, xb, xc) = (nodes[c - 1], nodes[c], nodes[c + 1]);
        let xn = nodes[node];
        // Derivative of the Lagrange basis polynomials at xn.
        let la = ((xn - xb) + (xn - xc)) / ((xa - xb) * (xa - xc));
        let lb = ((xn - xa) + (xn - xc)) / ((xb - xa) * (xb - xc));
        let lc = ((xn - xa) + (xn - xb)) / ((xc - xa) * (xc - xb));
        w[c - 1 - base] += coef * la;
        w[c - base] += coef * lb;
        w[c + 1 - base] += coef * lc;
    }
    InterpWeights {
        idx: [base, base + 1, base + 2, base + 3],
        w,
        len,
    }
}

impl Domain {
    /// Interpolation stencil of coordinate `x` on axis `k`.
    ///
    /// # Errors
    /// [`Error::Shape`] if `k` is out of range; [`Error::OutOfDomain`] if `x` is outside the
    /// axis (not finite, outside `[lo, hi]`, or not an integer category on a discrete axis).
    pub fn stencil(&self, k: usize, x: f64, interp: Interp) -> Result<InterpWeights> {
        let axis = self.axes.get(k).ok_or_else(|| {
            Error::shape(format!("axis {k} out of range for {} axes", self.ndim()))
        })?;
        check_coord(axis, k, x)?;
        if axis.is_basis() {
            return Err(Error::param(
                "axis",
                format!(
                    "axis {k} is a basis axis: its TT entries are weights, not node values, so \
                     it has no interpolation stencil (condition the model with \
                     TtFunction::condition, or project it onto nodes with TtFunction::projected)"
                ),
            ));
        }
        Ok(axis_stencil(axis, &self.nodes[k], x, interp))
    }
}

impl TensorTrain {
    /// Values at a row-major batch of points of `domain`, interpolating cores along continuous
    /// axes with `interp` (discrete axes exact).
    ///
    /// Each point costs `O(d * 4 * r^2)`: the running row vector is multiplied by the
    /// weighted sum of at most four slices per core (eq. 2.9), without forming interpolated
    /// cores. Long batches are split across rayon threads in fixed chunks; each value depends
    /// only on its own point, so results do not depend on the thread count.
    ///
    /// # Errors
    /// Shape mismatch between TT and domain, points outside the domain.
    pub fn eval_points(&self, domain: &Domain, x: &[f64], interp: Interp) -> Result<Vec<f64>> {
        let d = self.ndim();
        if !x.len().is_multiple_of(d) {
            return Err(Error::shape(format!(
                "a batch of points must have a multiple of ndim = {d} entries, got {}",
                x.len()
            )));
        }
        let mut out = vec![0.0; x.len() / d];
        self.eval_points_into(domain, x, interp, &mut out)?;
        Ok(out)
    }

    /// [`TensorTrain::eval_points`] writing into `out` (`x.len() == out.len() * ndim()`).
    ///
    /// # Errors
    /// As [`TensorTrain::eval_points`], and [`Error::Shape`] if `out` has the wrong length.
    pub fn eval_points_into(
        &self,
        domain: &Domain,
        x: &[f64],
        interp: Interp,
        out: &mut [f64],
    ) -> Result<()> {
        self.eval_points_kernel(EvalKernel::detected(), domain, x, interp, out)
    }

    /// [`TensorTrain::eval_points_into`] with an explicit kernel ([`EvalKernel::Scalar`]
    /// gives the same bytes on every machine).
    ///
    /// # Errors
    /// As [`TensorTrain::eval_points_into`].
    ///
    /// # Panics
    /// If this CPU cannot run `kernel`.
    pub fn eval_points_kernel(
        &self,
        kernel: EvalKernel,
        domain: &Domain,
        x: &[f64],
        interp: Interp,
        out: &mut [f64],
    ) -> Result<()> {
        assert!(kernel.is_available(), "kernel {kernel:?} not available");
        self.check_domain(domain)?;
        let d = self.ndim();
        crate::func::check_batch(x.len(), out.len(), d)?;
        for (row, p) in x.chunks_exact(d).enumerate() {
            for (k, (&v, axis)) in p.iter().zip(domain.axes()).enumerate() {
                check_coord(axis, k, v).map_err(|e| match e {
                    Error::OutOfDomain(msg) => Error::OutOfDomain(format!("row {row}: {msg}")),
                    other => other,
                })?;
            }
        }
        if domain.has_basis() {
            crate::basis::basis_eval_points(self, domain, x, interp, out);
        } else {
            self.eval_points_unchecked(kernel, domain, x, interp, out);
        }
        Ok(())
    }

    /// The batch loop of [`TensorTrain::eval_points_into`], inputs already checked.
    fn eval_points_unchecked(
        &self,
        kernel: EvalKernel,
        domain: &Domain,
        x: &[f64],
        interp: Interp,
        out: &mut [f64],
    ) {
        let d = self.ndim();
        let ch = chunk_len(self.max_rank());
        if out.len() < PAR_MIN_BATCH {
            let mut ws = PointsWs::default();
            for (o, xs) in out.chunks_mut(ch).zip(x.chunks(ch * d)) {
                self.points_chunk(kernel, domain, xs, interp, o, &mut ws);
            }
        } else {
            out.par_chunks_mut(ch)
                .zip(x.par_chunks(ch * d))
                .for_each_init(PointsWs::default, |ws, (o, xs)| {
                    self.points_chunk(kernel, domain, xs, interp, o, ws)
                });
        }
    }

    /// One chunk of points, core by core, grouping the points whose stencils share slices.
    fn points_chunk(
        &self,
        kernel: EvalKernel,
        domain: &Domain,
        x: &[f64],
        interp: Interp,
        out: &mut [f64],
        pws: &mut PointsWs,
    ) {
        let (d, m, r) = (self.ndim(), out.len(), self.max_rank());
        let ws = &mut pws.ws;
        ws.start(m, r);
        for k in 0..d {
            let c = self.core(k);
            let (axis, nodes) = (domain.axis(k), domain.nodes(k));
            pws.st.clear();
            pws.st.extend(
                x.chunks_exact(d)
                    .map(|p| nonzero(axis_stencil(axis, nodes, p[k], interp))),
            );
            apply_stencils(kernel, ws, &pws.st, c.data, c.r0, c.n, c.r1, r);
        }
        for (p, o) in out.iter_mut().enumerate() {
            *o = ws.cur[p * r];
        }
    }

    /// Value at one point of `domain` (see [`TensorTrain::eval_points`]).
    ///
    /// # Errors
    /// As [`TensorTrain::eval_points`].
    pub fn eval_point(&self, domain: &Domain, x: &[f64], interp: Interp) -> Result<f64> {
        self.check_domain(domain)?;
        domain.check_point(x)?;
        let r = self.max_rank();
        let (mut a, mut b) = (vec![0.0; r], vec![0.0; r]);
        Ok(self.eval_point_with(domain, x, interp, &mut a, &mut b))
    }

    /// Value at one point with caller-provided scratch of length `>= max_rank()`: no
    /// allocation and no checks (for hot loops over points already validated).
    ///
    /// # Panics
    /// If the TT modes differ from the domain's, `x` has the wrong length, a discrete
    /// coordinate is not a category, or the scratch is short. Continuous coordinates outside
    /// the axis bounds are extrapolated, not rejected.
    pub fn eval_point_with(
        &self,
        domain: &Domain,
        x: &[f64],
        interp: Interp,
        a: &mut [f64],
        b: &mut [f64],
    ) -> f64 {
        let d = self.ndim();
        assert_eq!(x.len(), d, "point length must equal ndim");
        assert_eq!(
            domain.ndim(),
            d,
            "domain and TT must have the same number of axes"
        );
        if domain.has_basis() {
            return crate::basis::basis_point_with(self, domain, x, interp, a, b);
        }
        let kernel = EvalKernel::detected();
        let (mut cur, mut nxt) = (a, b);
        cur[0] = 1.0;
        for (k, &xk) in x.iter().enumerate() {
            let c = self.core(k);
            let nodes = domain.nodes(k);
            assert_eq!(
                nodes.len(),
                c.n,
                "mode {k} differs from the domain's node count"
            );
            let st = nonzero(axis_stencil(domain.axis(k), nodes, xk, interp));
            let sl = stencil_slices(c.data, c.r0, c.n, c.r1, &st);
            apply::<1>(kernel, &sl, cur, [0], &[st.w], true, nxt, [0]);
            std::mem::swap(&mut cur, &mut nxt);
        }
        cur[0]
    }

    pub(super) fn check_domain(&self, domain: &Domain) -> Result<()> {
        if domain.ndim() != self.ndim()
            || domain
                .axes()
                .iter()
                .zip(self.modes())
                .any(|(a, &n)| a.len() != n)
        {
            return Err(Error::shape(format!(
                "the TT has modes {:?} but the domain has {:?}",
                self.modes(),
                domain.modes()
            )));
        }
        Ok(())
    }
}

/// Scratch of the chunked [`TensorTrain::eval_points`].
#[derive(Default)]
struct PointsWs {
    ws: BatchWs,
    /// Stencil of each point of the chunk on the current axis.
    st: Vec<InterpWeights>,
}

/// The stencil without its zero weights (their slices are skipped, so an infinite entry there
/// cannot turn the value into NaN); keeps one entry if all are zero.
#[inline]
pub(crate) fn nonzero(st: InterpWeights) -> InterpWeights {
    let mut out = InterpWeights::default();
    for (i, w) in st.pairs() {
        if w != 0.0 {
            out.idx[out.len] = i;
            out.w[out.len] = w;
            out.len += 1;
        }
    }
    if out.len == 0 {
        out.idx[0] = st.idx[0];
        out.len = 1;
    }
    out
}

/// The slices of core `(r0, n, r1)` a stencil combines.
#[inline]
fn stencil_slices<'a>(
    data: &'a [f64],
    r0: usize,
    n: usize,
    r1: usize,
    st: &InterpWeights,
) -> Slices<'a> {
    let mut sl = Slices::one(data, r0, n, r1, st.idx[0]);
    for l in 1..st.len {
        sl.offs[l] = r0 * st.idx[l];
    }
    sl.nseg = st.len;
    sl
}

/// Advance the running rows of `ws` (width `r`) through one core `(r0, n, r1)`: row `p` by
/// the stencil `sts[p]`, pairing rows whose stencils use the same slices (one kernel call
/// for two rows). Shared by point evaluation and batch conditioning.
#[allow(clippy::too_many_arguments)]
pub(crate) fn apply_stencils(
    kernel: EvalKernel,
    ws: &mut BatchWs,
    sts: &[InterpWeights],
    data: &[f64],
    r0: usize,
    n: usize,
    r1: usize,
    r: usize,
) {
    let m = sts.len();
    ws.keys.clear();
    ws.keys.extend(sts.iter().map(|s| s.idx[0]));
    ws.group(n);
    let (order, cur, nxt) = (&ws.order, &ws.cur, &mut ws.nxt);
    let mut q = 0;
    while q < m {
        let s0 = &sts[order[q]];
        let sl = stencil_slices(data, r0, n, r1, s0);
        let pair = q + 1 < m && {
            let s1 = &sts[order[q + 1]];
            s1.len == s0.len && s1.idx == s0.idx
        };
        if pair {
            let s1 = &sts[order[q + 1]];
            let rows = [order[q] * r, order[q + 1] * r];
            apply::<2>(kernel, &sl, cur, rows, &[s0.w, s1.w], true, nxt, rows);
            q += 2;
        } else {
            let rows = [order[q] * r];
            apply::<1>(kernel, &sl, cur, rows, &[s0.w], true, nxt, rows);
            q += 1;
        }
    }
    std::mem::swap(&mut ws.cur, &mut ws.nxt);
}
