//! Exact and prioritized sampling (thesis Algorithm 1 and Algorithm 4), batched.
//!
//! Samples are drawn in chunks of [`SAMPLE_CHUNK`] rows. Chunk `c` owns the ChaCha8 stream
//! `2c` of the seed for its indices and stream `2c + 1` for spreading points over cells, so
//! the output depends only on `(seed, count)`, never on the number of threads, and the
//! indices of [`TtDistribution::sample_points`] are those of [`TtDistribution::sample`].

use super::dist::{DensityKind, TtDistribution};
use super::params::SampleParams;
use crate::domain::{Axis, Domain};
use crate::error::{Error, Result};
use crate::linalg::clear_avx_upper;
use crate::memory;
use crate::tt::kernels::{self, EvalKernel};
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Samples per chunk (one RNG stream and one `Phi` matrix each).
pub const SAMPLE_CHUNK: usize = 128;

/// Scratch memory of one chunk.
#[derive(Default)]
struct Ws {
    /// `Phi`, `m x r_{k-1}` column-major.
    phi: Vec<f64>,
    /// Next `Phi`.
    next: Vec<f64>,
    /// `Phi right(G_k)`, `m x (n r_k)` column-major (squared density).
    big: Vec<f64>,
    /// Unnormalized conditionals, `m x n` column-major.
    probs: Vec<f64>,
    /// One sample's conditional.
    p: Vec<f64>,
    /// One row of `Phi` (linear density).
    row: Vec<f64>,
    /// That row times the chosen slice.
    out: Vec<f64>,
}

impl TtDistribution {
    /// `count` samples as a row-major `count x d` array of multi-indices.
    ///
    /// With `alpha = 0` the samples follow the distribution exactly (Algorithm 1: axis by
    /// axis from the conditionals `Pr(x_k | x_0..x_{k-1})`). With `alpha > 0` each conditional
    /// `p` is replaced by `(p / max p)^(1 / (1 - alpha))`, renormalized (Algorithm 4), which
    /// favours high-probability samples. For the squared density the conditional of one sample
    /// at axis `k` is `p(i) = ||Phi G_k[:, i, :]||^2`, `Phi` the product of the slices chosen so
    /// far (the backward products `beta` are identities since the cores are right-orthogonal);
    /// for the linear density `p(i) = Phi G_k[:, i, :] s_{k+1}` with the suffix sums `s`. Per
    /// chunk of samples `Phi` is a matrix and the step is one matrix product, about
    /// `2 N d n r^2` flops for the squared density. `Phi`'s rows are rescaled after every axis
    /// (the scale cancels), so any `d` works.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] for bad parameters or `count == 0`; for a linear density, a
    /// conditional mass below `-tol` times its largest value (the TT is not nonnegative there;
    /// the message names the axis); [`Error::Linalg`] if a conditional has no positive mass;
    /// [`Error::TooLarge`] (`count`) if the samples would not fit [`memory::limit`], (`grid`)
    /// if the chunks' workspaces (`m n_k r_k` numbers each, see above) would not.
    pub fn sample(&self, count: usize, params: &SampleParams) -> Result<Vec<usize>> {
        self.sample_after(0, &[1.0], count, params)
    }

    /// Samples of the axes after the leading ones fixed at `values` (one per leading axis,
    /// points of `domain`'s axes, interpolated with `interp`): the same distribution as
    /// sampling [`crate::tt::TensorTrain::condition`] of those axes, without building the conditioned
    /// TT. The leading cores are contracted with the interpolation weights into a row vector
    /// `phi` (about `n r^2` flops per fixed axis), which starts Algorithm 1 at axis
    /// `values.len()`; the cores are read in place, so a query costs the draws alone
    /// (`2 N (d - k) n r^2` flops for `N` samples) and no copy of the model. Rows of the
    /// result (`count x (d - values.len())`) hold the free axes' indices.
    ///
    /// # Errors
    /// As [`TtDistribution::sample`]; [`Error::Shape`] if `domain` does not fit the modes or
    /// all axes are fixed; [`Error::OutOfDomain`] for a value outside its axis.
    pub fn sample_conditioned(
        &self,
        domain: &Domain,
        values: &[f64],
        interp: crate::domain::Interp,
        count: usize,
        params: &SampleParams,
    ) -> Result<Vec<usize>> {
        let k = values.len();
        if domain.modes() != self.modes() {
            return Err(Error::shape(format!(
                "the distribution has modes {:?} but the domain has {:?}",
                self.modes(),
                domain.modes()
            )));
        }
        if k >= self.ndim() {
            return Err(Error::shape(format!(
                "{k} values fix every axis of a {}-D distribution: nothing is left to sample",
                self.ndim()
            )));
        }
        let mut phi = vec![1.0];
        for (j, &x) in values.iter().enumerate() {
            let st = super::condition::stencil_at(domain, j, x, interp, None)?;
            let c = self.tt.core(j);
            let mut next = vec![0.0; c.r1];
            for (i, w) in st.pairs() {
                for (b, nb) in next.iter_mut().enumerate() {
                    let off = c.r0 * (i + c.n * b);
                    let g = &c.data[off..off + c.r0];
                    *nb += w * phi.iter().zip(g).map(|(p, g)| p * g).sum::<f64>();
                }
            }
            normalize_rows(&mut next, 1, c.r1);
            phi = next;
        }
        self.sample_after(k, &phi, count, params)
    }

    /// Algorithm 1 from axis `start` on, every sample starting from the row vector `phi`
    /// (length `r_start`); rows of `d - start` indices.
    fn sample_after(
        &self,
        start: usize,
        phi: &[f64],
        count: usize,
        params: &SampleParams,
    ) -> Result<Vec<usize>> {
        params.validate()?;
        if count == 0 {
            return Err(Error::param(
                "count",
                "the number of samples must be at least 1",
            ));
        }
        let d = self.ndim() - start;
        memory::check("count", memory::bytes(&[count, d, 8]))?;
        // Every chunk in flight holds `Phi right(G_k)` for its samples, `m n_k r_k` numbers
        // at the largest axis, and their conditionals (`m n_k`).
        let m = count.min(SAMPLE_CHUNK);
        let in_flight = rayon::current_num_threads().clamp(1, count.div_ceil(SAMPLE_CHUNK));
        let tt = self.normalized_tt();
        let chunk = (start..self.ndim())
            .map(|k| memory::bytes(&[m, tt.modes()[k], tt.ranks()[k + 1].saturating_add(1), 8]))
            .max()
            .unwrap_or(0);
        memory::check("grid", memory::bytes(&[chunk, in_flight]))?;
        let mut out = vec![0usize; count * d];
        out.par_chunks_mut(SAMPLE_CHUNK * d)
            .enumerate()
            .try_for_each_init(Ws::default, |ws, (c, rows)| {
                let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
                rng.set_stream(2 * c as u64);
                self.sample_chunk(start, phi, rows, params.alpha, &mut rng, ws)
            })?;
        Ok(out)
    }

    /// `count` samples as a row-major `count x d` array of points of `domain`: the node of
    /// each sampled index, or with `params.spread` on continuous axes a uniform point of the
    /// node's cell `[m_{i-1}, m_i]` (`m_i` the midpoint of nodes `i` and `i + 1`; the first
    /// cell starts at the lower bound, the last ends at the upper bound). Discrete axes give
    /// the category.
    ///
    /// # Errors
    /// As [`TtDistribution::sample`]; [`Error::Shape`] if the domain's node counts differ from
    /// the modes; [`Error::InvalidParam`] (`domain`) for a domain with basis axes.
    pub fn sample_points(
        &self,
        domain: &Domain,
        count: usize,
        params: &SampleParams,
    ) -> Result<Vec<f64>> {
        let d = self.ndim();
        // The indices and the points, 8 bytes each.
        memory::check("count", memory::bytes(&[count, d, 16]))?;
        if domain.modes() != self.modes() {
            return Err(Error::shape(format!(
                "the distribution has modes {:?} but the domain has {:?}",
                self.modes(),
                domain.modes()
            )));
        }
        if let Some(k) = domain.axes().iter().position(|a| a.is_basis()) {
            return Err(Error::param(
                "domain",
                format!(
                    "axis {k} is a basis axis, whose indices are functions, not points; sample \
                     the model through TtFunction::sample (which projects it onto nodes) or \
                     TtFunction::projected"
                ),
            ));
        }
        let idx = self.sample(count, params)?;
        let cells: Vec<Vec<f64>> = (0..d)
            .map(|k| cell_edges(domain.axis(k), domain.nodes(k)))
            .collect();
        let mut x = vec![0.0; count * d];
        x.par_chunks_mut(SAMPLE_CHUNK * d)
            .zip(idx.par_chunks(SAMPLE_CHUNK * d))
            .enumerate()
            .for_each(|(c, (xs, is))| {
                let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
                rng.set_stream(2 * c as u64 + 1);
                for (xr, ir) in xs.chunks_exact_mut(d).zip(is.chunks_exact(d)) {
                    for k in 0..d {
                        let i = ir[k];
                        let axis = domain.axis(k);
                        xr[k] = if params.spread && !axis.is_discrete() {
                            let (lo, hi) = (cells[k][i], cells[k][i + 1]);
                            let u: f64 = rng.random();
                            (lo + u * (hi - lo)).clamp(lo, hi)
                        } else {
                            domain.nodes(k)[i]
                        };
                    }
                }
            });
        Ok(x)
    }

    /// Sample the rows of one chunk (`rows.len() = m d`).
    fn sample_chunk(
        &self,
        start: usize,
        phi0: &[f64],
        rows: &mut [usize],
        alpha: f64,
        rng: &mut ChaCha8Rng,
        ws: &mut Ws,
    ) -> Result<()> {
        let d = self.ndim() - start;
        let m = rows.len() / d;
        let power = 1.0 / (1.0 - alpha);
        let kernel = EvalKernel::detected();
        // Phi is m x r_start column-major, every row phi0.
        ws.phi.clear();
        for &v in phi0 {
            ws.phi.extend(std::iter::repeat_n(v, m));
        }
        for k in start..self.ndim() {
            let c = self.tt.core(k);
            let (r0, n, r1) = (c.r0, c.n, c.r1);
            let phi = MatRef::from_column_major_slice(&ws.phi, m, r0);
            ws.probs.clear();
            ws.probs.resize(m * n, 0.0);
            match self.kind {
                DensityKind::Squared => {
                    ws.big.resize(m * n * r1, 0.0);
                    matmul(
                        MatMut::from_column_major_slice_mut(&mut ws.big, m, n * r1),
                        Accum::Replace,
                        phi,
                        c.right(),
                        1.0,
                        Par::Seq,
                    );
                    clear_avx_upper();
                    for b in 0..r1 {
                        for i in 0..n {
                            let col = &ws.big[m * (i + n * b)..m * (i + n * b + 1)];
                            for (p, v) in ws.probs[m * i..m * (i + 1)].iter_mut().zip(col) {
                                *p += v * v;
                            }
                        }
                    }
                }
                DensityKind::Linear => {
                    matmul(
                        MatMut::from_column_major_slice_mut(&mut ws.probs, m, n),
                        Accum::Replace,
                        phi,
                        MatRef::from_column_major_slice(&self.cond[k], r0, n),
                        1.0,
                        Par::Seq,
                    );
                    clear_avx_upper();
                }
            }
            ws.next.clear();
            ws.next.resize(m * r1, 0.0);
            for l in 0..m {
                ws.p.clear();
                ws.p.extend((0..n).map(|i| ws.probs[l + m * i]));
                let i = self.draw(&mut ws.p, k, power, rng)?;
                rows[l * d + k - start] = i;
                match self.kind {
                    DensityKind::Squared => {
                        for b in 0..r1 {
                            ws.next[l + m * b] = ws.big[l + m * (i + n * b)];
                        }
                    }
                    DensityKind::Linear => {
                        // Phi's row, contiguous, times the slice G_k[:, i, :] with the TT
                        // evaluation kernel (AVX2+FMA where the CPU has it).
                        ws.row.clear();
                        ws.row.extend((0..r0).map(|a| ws.phi[l + m * a]));
                        ws.out.clear();
                        ws.out.resize(r1, 0.0);
                        kernels::apply::<1>(
                            kernel,
                            &kernels::Slices::one(c.data, r0, n, r1, i),
                            &ws.row,
                            [0],
                            &[[1.0; 4]],
                            false,
                            &mut ws.out,
                            [0],
                        );
                        for (b, &v) in ws.out.iter().enumerate() {
                            ws.next[l + m * b] = v;
                        }
                    }
                }
            }
            normalize_rows(&mut ws.next, m, r1);
            std::mem::swap(&mut ws.phi, &mut ws.next);
        }
        Ok(())
    }

    /// Draw one index from the unnormalized conditional `p` of axis `k` (prioritized by
    /// `power = 1 / (1 - alpha)`).
    fn draw(&self, p: &mut [f64], k: usize, power: f64, rng: &mut ChaCha8Rng) -> Result<usize> {
        let mut pmax = p.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v));
        if self.neg_tol == f64::INFINITY && pmax <= 0.0 {
            // A clamped linear density (`linear_clamped`) with no positive mass here.
            p.iter_mut().for_each(|v| *v = v.abs());
            pmax = p.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v));
        }
        if !(pmax > 0.0 && pmax.is_finite()) {
            return Err(Error::Linalg(format!(
                "the conditional distribution of axis {k} has no positive mass (largest \
                 value {pmax:e})"
            )));
        }
        if self.kind == DensityKind::Linear {
            if let Some(i) = p.iter().position(|&v| v < -self.neg_tol * pmax) {
                return Err(Error::param(
                    "tt",
                    format!(
                        "not nonnegative: a conditional mass on axis {k} (index {i}) is {:e} \
                         times the largest: the TT takes negative values, so it is no density \
                         for linear sampling; sample its square instead (DensityKind::Squared), \
                         which any TT supports",
                        p[i] / pmax
                    ),
                ));
            }
        }
        // alpha = 1 - 1/q gives the integer power q (alpha = 0.5: squares; alpha = 0.9 gives
        // 10.000000000000002 in floating point, which counts as 10): powi is exact enough and
        // an order of magnitude cheaper than powf.
        let q = power.round();
        let int_power =
            ((1.0..=64.0).contains(&q) && (power - q).abs() <= 1e-12 * q).then_some(q as i32);
        let mut total = 0.0;
        for v in p.iter_mut() {
            let w = (*v / pmax).max(0.0);
            *v = match int_power {
                Some(1) => w,
                Some(q) => w.powi(q),
                None => w.powf(power),
            };
            total += *v;
        }
        let u = rng.random::<f64>() * total;
        let mut acc = 0.0;
        let mut pick = None;
        for (i, &v) in p.iter().enumerate() {
            if v > 0.0 {
                acc += v;
                pick = Some(i);
                if u < acc {
                    break;
                }
            }
        }
        Ok(pick.expect("pmax > 0 leaves a positive entry"))
    }
}

/// Rescale each row of the column-major `m x r` matrix to largest magnitude in `[1, 2)`
/// (exact powers of two; zero rows are left alone).
fn normalize_rows(a: &mut [f64], m: usize, r: usize) {
    for l in 0..m {
        let mx = (0..r).fold(0.0f64, |mx, b| mx.max(a[l + m * b].abs()));
        if mx > 0.0 && mx.is_finite() {
            let f = super::dist::pow2(-super::dist::exponent(mx));
            for b in 0..r {
                a[l + m * b] *= f;
            }
        }
    }
}

/// The `n + 1` cell edges of an axis: lower bound, midpoints between neighbouring nodes,
/// upper bound (discrete axes: unused, but given as `i - 1/2` for completeness).
pub(super) fn cell_edges(axis: &Axis, nodes: &[f64]) -> Vec<f64> {
    let (lo, hi) = axis.bounds();
    let n = nodes.len();
    let mut e = Vec::with_capacity(n + 1);
    if axis.is_discrete() {
        e.extend((0..=n).map(|i| i as f64 - 0.5));
        return e;
    }
    e.push(lo.min(nodes[0]));
    e.extend(nodes.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    e.push(hi.max(nodes[n - 1]));
    e
}
