//! The local problems of the sweeps: features, interface vectors, design blocks and the
//! orthogonality moves, shared by regression and density estimation.
//!
//! # Layout
//! A mini-batch of `B` samples keeps, column-major: the features `w_j(x_s)` of every axis
//! (`B x n_j` each), the left interfaces `L[s, a]` (`B x r_{k-1}`, the product of the cores
//! before `k` at `x_s`), the right interfaces `R[s, b]` (`B x r_k`, the cores after `k`), and
//! the local design block `A[s, a + r_{k-1} (i + n_k b)] = L[s, a] w_k(x_s)[i] R[s, b]`
//! (`B x P`, `P = r_{k-1} n_k r_k`), whose column index is the position of entry
//! `(a, i, b)` in core `k` ([`crate::tt`]). So the model's value at `x_s` is `A[s, :] . vec(G_k)`
//! and nothing of size `N x P` is ever held: memory is `O(B P + P^2)` whatever `N` is.

use crate::domain::{axis_stencil, Axis, Domain, Interp};
use crate::linalg::qr_thin;
use crate::tt::Core;
use faer::{Mat, MatRef};

/// Features of every axis: `phi(x)` on basis axes, one-hot on discrete axes, the linear
/// interpolation stencil on nodal axes (as [`crate::TtFunction::eval_points`] does), each
/// optionally multiplied by a fixed `n x n` matrix (density fitting uses `L^{-1}`, the inverse
/// Cholesky factor of the Gram matrix, so that the features are orthonormal).
#[derive(Clone, Debug)]
pub(crate) struct Featurizer {
    domain: Domain,
    /// Row-major `n x n` per axis, `psi = T phi`.
    transform: Vec<Option<Vec<f64>>>,
    /// Scratch length: the largest mode.
    pub(crate) nmax: usize,
}

impl Featurizer {
    pub(crate) fn new(domain: &Domain, transform: Vec<Option<Vec<f64>>>) -> Self {
        let nmax = domain.modes().into_iter().max().unwrap_or(1);
        Featurizer {
            domain: domain.clone(),
            transform,
            nmax,
        }
    }

    pub(crate) fn ndim(&self) -> usize {
        self.domain.ndim()
    }

    pub(crate) fn len(&self, k: usize) -> usize {
        self.domain.axis(k).len()
    }

    /// Features on axis `k` of the coordinates `xs` into the column-major
    /// `xs.len() x n_k` block `out` (what [`Featurizer::eval`] gives point by point);
    /// `tmp` is scratch.
    pub(crate) fn eval_columns(&self, k: usize, xs: &[f64], out: &mut [f64], tmp: &mut Vec<f64>) {
        if let (Axis::Basis(b), None) = (self.domain.axis(k), &self.transform[k]) {
            return b.eval_columns(xs, out);
        }
        let (b, n) = (xs.len(), self.len(k));
        tmp.resize(2 * self.nmax, 0.0);
        let (w, t) = tmp.split_at_mut(self.nmax);
        for (s, &x) in xs.iter().enumerate() {
            self.eval(k, x, w, t);
            for i in 0..n {
                out[s + b * i] = w[i];
            }
        }
    }

    /// Features of coordinate `x` on axis `k` into `out[..n_k]`; `tmp` is scratch of
    /// length `>= n_k`.
    pub(crate) fn eval(&self, k: usize, x: f64, out: &mut [f64], tmp: &mut [f64]) {
        let axis = self.domain.axis(k);
        let n = axis.len();
        let raw: &mut [f64] = if self.transform[k].is_some() {
            &mut tmp[..n]
        } else {
            &mut out[..n]
        };
        match axis {
            Axis::Basis(b) => b.eval_into(x, raw),
            a => {
                raw.fill(0.0);
                for (i, w) in axis_stencil(a, self.domain.nodes(k), x, Interp::Linear).pairs() {
                    raw[i] += w;
                }
            }
        }
        if let Some(t) = &self.transform[k] {
            // Only the raw features' nonzero span contributes (a B-spline has degree + 1
            // nonzeros of n): the terms outside it are exact zeros, so the sums are those
            // over all of `0..n`.
            let raw = &tmp[..n];
            match raw.iter().position(|&v| v != 0.0) {
                None => out[..n].fill(0.0),
                Some(lo) => {
                    let hi = n - raw.iter().rev().position(|&v| v != 0.0).unwrap_or(0);
                    for i in 0..n {
                        let row = &t[i * n + lo..i * n + hi];
                        out[i] = row.iter().zip(&raw[lo..hi]).map(|(a, b)| a * b).sum();
                    }
                }
            }
        }
    }
}

/// Scratch of one mini-batch (see the module docs for the layout).
#[derive(Default)]
pub(crate) struct BatchWs {
    /// Features, axis after axis: axis `j` at `feat_off[j] * B`.
    feat: Vec<f64>,
    feat_off: Vec<usize>,
    tmp: Vec<f64>,
    w: Vec<f64>,
    left: Vec<f64>,
    right: Vec<f64>,
    next: Vec<f64>,
    /// The design block `B x P`.
    pub(crate) a: Vec<f64>,
    /// Rows in the block.
    pub(crate) rows: usize,
}

impl BatchWs {
    /// Features of the rows `rows` of `x` (row-major, `d` columns).
    pub(crate) fn load(&mut self, f: &Featurizer, x: &[f64], rows: &[usize]) {
        let d = f.ndim();
        let b = rows.len();
        self.rows = b;
        self.feat_off.clear();
        let mut off = 0;
        for k in 0..d {
            self.feat_off.push(off);
            off += f.len(k);
        }
        self.feat.resize(off * b, 0.0);
        self.tmp.resize(f.nmax, 0.0);
        self.w.resize(f.nmax, 0.0);
        for k in 0..d {
            let n = f.len(k);
            let base = self.feat_off[k] * b;
            for (s, &r) in rows.iter().enumerate() {
                f.eval(k, x[r * d + k], &mut self.w, &mut self.tmp);
                for (i, &wi) in self.w[..n].iter().enumerate() {
                    self.feat[base + s + b * i] = wi;
                }
            }
        }
    }

    /// Left interfaces at core `k` into `self.left` (`B x r_{k-1}`).
    fn left_interfaces(&mut self, cores: &[Core], k: usize) {
        let b = self.rows;
        self.left.clear();
        self.left.resize(b, 1.0);
        let mut r = 1;
        for (j, c) in cores[..k].iter().enumerate() {
            self.next.clear();
            self.next.resize(b * c.r1, 0.0);
            for bb in 0..c.r1 {
                for i in 0..c.n {
                    let o = (self.feat_off[j] + i) * b;
                    for a in 0..r {
                        let g = c.data[a + c.r0 * (i + c.n * bb)];
                        if g == 0.0 {
                            continue;
                        }
                        let (dst, src) = (bb * b, a * b);
                        for s in 0..b {
                            self.next[dst + s] += g * self.left[src + s] * self.feat[o + s];
                        }
                    }
                }
            }
            std::mem::swap(&mut self.left, &mut self.next);
            r = c.r1;
        }
    }

    /// Right interfaces at core `k` into `self.right` (`B x r_k`).
    fn right_interfaces(&mut self, cores: &[Core], k: usize) {
        let b = self.rows;
        self.right.clear();
        self.right.resize(b, 1.0);
        for j in (k + 1..cores.len()).rev() {
            let c = &cores[j];
            self.next.clear();
            self.next.resize(b * c.r0, 0.0);
            for bb in 0..c.r1 {
                for i in 0..c.n {
                    let o = (self.feat_off[j] + i) * b;
                    for a in 0..c.r0 {
                        let g = c.data[a + c.r0 * (i + c.n * bb)];
                        if g == 0.0 {
                            continue;
                        }
                        let (dst, src) = (a * b, bb * b);
                        for s in 0..b {
                            self.next[dst + s] += g * self.right[src + s] * self.feat[o + s];
                        }
                    }
                }
            }
            std::mem::swap(&mut self.right, &mut self.next);
        }
    }

    /// `m += sum_s (L_s (x) phi_k(s)) (phi_{k+1}(s) (x) R_s)^T / F(s)` over the batch (after
    /// [`BatchWs::load`]): the two-site gradient of `sum_s log F(s)^2` at bond `k`, up to the
    /// factor 2, as an `r_{k-1} n_k x n_{k+1} r_{k+1}` column-major matrix (row `a + r_{k-1}
    /// i`, column `j + n_{k+1} c`). Rows where `F` is zero are skipped.
    pub(crate) fn bond_gradient_into(&mut self, cores: &[Core], k: usize, m: &mut [f64]) {
        self.left_interfaces(cores, k);
        self.right_interfaces(cores, k + 1);
        let b = self.rows;
        let (c0, c1) = (&cores[k], &cores[k + 1]);
        let (rows_m, r1) = (c0.r0 * c0.n, c0.r1);
        let (n1, r2) = (c1.n, c1.r1);
        let cols_m = n1 * r2;
        let (f0, f1) = (self.feat_off[k] * b, self.feat_off[k + 1] * b);
        let mut a = vec![0.0; rows_m];
        let mut bv = vec![0.0; cols_m];
        let mut t = vec![0.0; r1];
        for s in 0..b {
            for i in 0..c0.n {
                for q in 0..c0.r0 {
                    a[q + c0.r0 * i] = self.left[q * b + s] * self.feat[f0 + i * b + s];
                }
            }
            for c in 0..r2 {
                for j in 0..n1 {
                    bv[j + n1 * c] = self.feat[f1 + j * b + s] * self.right[c * b + s];
                }
            }
            for (q, tq) in t.iter_mut().enumerate() {
                let col = &c0.data[rows_m * q..rows_m * (q + 1)];
                *tq = col.iter().zip(&a).map(|(g, x)| g * x).sum();
            }
            let f: f64 = (0..cols_m)
                .map(|col| {
                    let g = &c1.data[r1 * col..r1 * (col + 1)];
                    bv[col] * g.iter().zip(&t).map(|(x, y)| x * y).sum::<f64>()
                })
                .sum();
            if f == 0.0 || !f.is_finite() {
                continue;
            }
            for (col, &bc) in bv.iter().enumerate() {
                let w = bc / f;
                if w == 0.0 {
                    continue;
                }
                for (o, x) in m[col * rows_m..(col + 1) * rows_m].iter_mut().zip(&a) {
                    *o += x * w;
                }
            }
        }
    }

    /// The design block of core `k` into `self.a` (`B x P`, column-major).
    pub(crate) fn design(&mut self, cores: &[Core], k: usize) {
        self.left_interfaces(cores, k);
        self.right_interfaces(cores, k);
        let b = self.rows;
        let c = &cores[k];
        let p = c.r0 * c.n * c.r1;
        self.a.resize(b * p, 0.0);
        for bb in 0..c.r1 {
            let rr = &self.right[bb * b..bb * b + b];
            for i in 0..c.n {
                let o = (self.feat_off[k] + i) * b;
                let w = &self.feat[o..o + b];
                for a in 0..c.r0 {
                    let l = &self.left[a * b..a * b + b];
                    let col = a + c.r0 * (i + c.n * bb);
                    let dst = &mut self.a[col * b..col * b + b];
                    for s in 0..b {
                        dst[s] = l[s] * w[s] * rr[s];
                    }
                }
            }
        }
    }

    /// The model's values at the loaded rows (full contraction) into `out[..B]`.
    pub(crate) fn values(&mut self, cores: &[Core], out: &mut [f64]) {
        let d = cores.len();
        self.left_interfaces(cores, d);
        out[..self.rows].copy_from_slice(&self.left[..self.rows]);
    }
}

/// Move the orthogonality centre from core `k` to `k + 1`: `G_k = Q R` (left unfolding),
/// `G_k <- Q`, `G_{k+1} <- R G_{k+1}`. Returns `R` (`m x r_k` column-major).
pub(crate) fn move_right(cores: &mut [Core], k: usize) -> Vec<f64> {
    let (r0, n, r1) = (cores[k].r0, cores[k].n, cores[k].r1);
    let a = MatRef::from_column_major_slice(&cores[k].data, r0 * n, r1);
    let (q, r) = qr_thin(a);
    let m = q.ncols();
    let mut gk = Core::zeros(r0, n, m);
    for j in 0..m {
        for i in 0..r0 * n {
            gk.data[i + r0 * n * j] = q[(i, j)];
        }
    }
    let next = &cores[k + 1];
    let (n2, r2) = (next.n, next.r1);
    let c = MatRef::from_column_major_slice(&next.data, r1, n2 * r2);
    let prod: Mat<f64> = &r * c;
    let mut g2 = Core::zeros(m, n2, r2);
    for j in 0..n2 * r2 {
        for i in 0..m {
            g2.data[i + m * j] = prod[(i, j)];
        }
    }
    cores[k] = gk;
    cores[k + 1] = g2;
    (0..m * r1).map(|t| r[(t % m, t / m)]).collect()
}

/// Move the orthogonality centre from core `k` to `k - 1`: `G_k^T = Q R` (right unfolding),
/// `G_k <- Q^T`, `G_{k-1} <- G_{k-1} R^T`. Returns `R` (`m x r_{k-1}` column-major).
pub(crate) fn move_left(cores: &mut [Core], k: usize) -> Vec<f64> {
    let (r0, n, r1) = (cores[k].r0, cores[k].n, cores[k].r1);
    let a = MatRef::from_column_major_slice(&cores[k].data, r0, n * r1);
    let at: Mat<f64> = a.transpose().to_owned();
    let (q, r) = qr_thin(at.as_ref());
    let m = q.ncols();
    let mut gk = Core::zeros(m, n, r1);
    for j in 0..n * r1 {
        for i in 0..m {
            gk.data[i + m * j] = q[(j, i)];
        }
    }
    let prev = &cores[k - 1];
    let (p0, pn) = (prev.r0, prev.n);
    let c = MatRef::from_column_major_slice(&prev.data, p0 * pn, r0);
    let prod: Mat<f64> = c * r.transpose();
    let mut g0 = Core::zeros(p0, pn, m);
    for j in 0..m {
        for i in 0..p0 * pn {
            g0.data[i + p0 * pn * j] = prod[(i, j)];
        }
    }
    cores[k] = gk;
    cores[k - 1] = g0;
    (0..m * r0).map(|t| r[(t % m, t / m)]).collect()
}

/// Rank caps `min(prod n_{<=k}, prod n_{>k}, max_rank)` of every inner bond.
pub(crate) fn rank_caps(modes: &[usize], max_rank: usize) -> Vec<usize> {
    let d = modes.len();
    (0..d.saturating_sub(1))
        .map(|k| {
            let left = modes[..=k].iter().fold(1usize, |p, &n| p.saturating_mul(n));
            let right = modes[k + 1..]
                .iter()
                .fold(1usize, |p, &n| p.saturating_mul(n));
            left.min(right).min(max_rank)
        })
        .collect()
}

/// Grow bond `k` to `new` (> current): zero columns in core `k`, rows drawn by `fill` in core
/// `k + 1`, so the function is unchanged and the next local solve can use the new directions.
pub(crate) fn grow_bond(cores: &mut [Core], k: usize, new: usize, fill: &mut dyn FnMut() -> f64) {
    let (r0, n, r1) = (cores[k].r0, cores[k].n, cores[k].r1);
    if new <= r1 {
        return;
    }
    let mut gk = Core::zeros(r0, n, new);
    gk.data[..r0 * n * r1].copy_from_slice(&cores[k].data);
    let next = &cores[k + 1];
    let (n2, r2) = (next.n, next.r1);
    let mut g2 = Core::zeros(new, n2, r2);
    for b in 0..r2 {
        for i in 0..n2 {
            for a in 0..new {
                g2.data[a + new * (i + n2 * b)] = if a < r1 {
                    next.data[a + r1 * (i + n2 * b)]
                } else {
                    fill()
                };
            }
        }
    }
    cores[k] = gk;
    cores[k + 1] = g2;
}
