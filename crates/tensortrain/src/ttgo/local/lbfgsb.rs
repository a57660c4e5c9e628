//! The projected L-BFGS iteration behind [`super::minimize_box`] (method in the parent docs).

use super::objective::Objective;
use super::params::{LocalParams, LocalReport, LocalStop};
use crate::error::{Error, Result};

/// Armijo sufficient-decrease constant (the usual `1e-4`: accept almost any decrease that is
/// not vanishingly small compared with the slope).
const ARMIJO: f64 = 1e-4;

/// Cap of the eps-active band, as a fraction of the box width (or of `max(1, |x_i|)` on a
/// half-infinite axis): far from a solution `|w|_inf` is large, and an uncapped band would
/// take coordinates far from their bounds out of the quasi-Newton model.
const ACTIVE_FRACTION: f64 = 1e-3;

/// How one line search ended.
enum Search {
    /// Accepted step; the trial point, value and gradient are in the workspace.
    Accepted(f64),
    /// No sufficient decrease down to a step at the rounding level of `x`.
    Failed,
    /// The next objective call would exceed the budget.
    Budget,
}

/// Curvature pairs, oldest first, in a ring of capacity `memory`.
struct Memory {
    s: Vec<Vec<f64>>,
    y: Vec<Vec<f64>>,
    /// Index of the oldest pair.
    head: usize,
    len: usize,
    /// `s'y / y'y` of the newest pair: the initial inverse-Hessian scale.
    gamma: f64,
}

impl Memory {
    fn new(m: usize, n: usize) -> Self {
        Memory {
            s: vec![vec![0.0; n]; m],
            y: vec![vec![0.0; n]; m],
            head: 0,
            len: 0,
            gamma: 1.0,
        }
    }
    fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
    }
    /// Slot of the `k`-th oldest pair.
    fn slot(&self, k: usize) -> usize {
        (self.head + k) % self.s.len()
    }
    fn push(&mut self, s: &[f64], y: &[f64], gamma: f64) {
        let m = self.s.len();
        let slot = if self.len < m {
            self.len += 1;
            self.slot(self.len - 1)
        } else {
            let slot = self.head;
            self.head = (self.head + 1) % m;
            slot
        };
        self.s[slot].copy_from_slice(s);
        self.y[slot].copy_from_slice(y);
        self.gamma = gamma;
    }
}

struct Solver<'a> {
    obj: &'a dyn Objective,
    lo: &'a [f64],
    hi: &'a [f64],
    params: &'a LocalParams,
    /// `lo_i < hi_i`: the coordinates the solver may move.
    movable: Vec<bool>,
    evals: usize,
    x: Vec<f64>,
    g: Vec<f64>,
    d: Vec<f64>,
    xt: Vec<f64>,
    gt: Vec<f64>,
    free: Vec<bool>,
    alpha: Vec<f64>,
    rho: Vec<f64>,
    mem: Memory,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(p, q)| p * q).sum()
}

/// Dot product restricted to the coordinates where `mask` is true.
fn dot_on(mask: &[bool], a: &[f64], b: &[f64]) -> f64 {
    let mut acc = 0.0;
    for i in 0..mask.len() {
        if mask[i] {
            acc += a[i] * b[i];
        }
    }
    acc
}

/// `y += a x` on the coordinates where `mask` is true.
fn axpy_on(mask: &[bool], a: f64, x: &[f64], y: &mut [f64]) {
    for ((yi, &xi), &m) in y.iter_mut().zip(x).zip(mask) {
        if m {
            *yi += a * xi;
        }
    }
}

impl Solver<'_> {
    /// Zero the gradient on frozen coordinates; report whether the rest is finite.
    fn clean_grad(movable: &[bool], g: &mut [f64]) -> bool {
        let mut ok = true;
        for (gi, &m) in g.iter_mut().zip(movable) {
            if !m {
                *gi = 0.0;
            } else if !gi.is_finite() {
                ok = false;
            }
        }
        ok
    }

    /// `max_i |P(x - g)_i - x_i|`.
    fn proj_grad(&self) -> f64 {
        let mut m: f64 = 0.0;
        for i in 0..self.x.len() {
            let p = (self.x[i] - self.g[i]).clamp(self.lo[i], self.hi[i]);
            m = m.max((p - self.x[i]).abs());
        }
        m
    }

    /// Search direction into `self.d`: L-BFGS two-loop recursion on the free coordinates,
    /// scaled steepest descent on the eps-active ones, zero on frozen ones. `steepest`
    /// ignores the memory. Returns the slope `g'd`.
    fn direction(&mut self, eps: f64, steepest: bool) -> f64 {
        let n = self.x.len();
        for i in 0..n {
            let (x, g) = (self.x[i], self.g[i]);
            let width = self.hi[i] - self.lo[i];
            let scale = if width.is_finite() {
                width
            } else {
                x.abs().max(1.0)
            };
            let eps = eps.min(ACTIVE_FRACTION * scale);
            let at_lo = x <= self.lo[i] + eps && g > 0.0;
            let at_hi = x >= self.hi[i] - eps && g < 0.0;
            self.free[i] = self.movable[i] && !at_lo && !at_hi;
        }
        let gnorm = dot(&self.g, &self.g).sqrt();
        // Without curvature information, a first step of length at most 1.
        let gamma = if self.mem.len == 0 || steepest {
            1.0 / gnorm.max(1.0)
        } else {
            self.mem.gamma
        };
        for i in 0..n {
            self.d[i] = if self.free[i] { self.g[i] } else { 0.0 };
        }
        let len = if steepest { 0 } else { self.mem.len };
        // First loop, newest to oldest; pairs whose restricted curvature is not positive
        // are skipped so that the restricted inverse Hessian stays positive definite.
        for k in (0..len).rev() {
            let slot = self.mem.slot(k);
            let (s, y) = (&self.mem.s[slot], &self.mem.y[slot]);
            let sy = dot_on(&self.free, s, y);
            let yy = dot_on(&self.free, y, y);
            if sy > f64::EPSILON * yy && sy > 0.0 {
                self.rho[k] = 1.0 / sy;
                let a = self.rho[k] * dot_on(&self.free, s, &self.d);
                self.alpha[k] = a;
                axpy_on(&self.free, -a, y, &mut self.d);
            } else {
                self.rho[k] = 0.0;
            }
        }
        for v in self.d.iter_mut() {
            *v *= gamma;
        }
        for k in 0..len {
            if self.rho[k] == 0.0 {
                continue;
            }
            let slot = self.mem.slot(k);
            let (s, y) = (&self.mem.s[slot], &self.mem.y[slot]);
            let b = self.rho[k] * dot_on(&self.free, y, &self.d);
            let c = self.alpha[k] - b;
            axpy_on(&self.free, c, s, &mut self.d);
        }
        for i in 0..n {
            self.d[i] = if self.free[i] {
                -self.d[i]
            } else if self.movable[i] {
                -gamma * self.g[i]
            } else {
                0.0
            };
        }
        dot(&self.g, &self.d)
    }

    /// Projected backtracking (Armijo) along `x(a) = P(x + a d)`.
    fn line_search(&mut self, f: f64) -> Search {
        let n = self.x.len();
        let mut a = 1.0;
        let mut first = true;
        loop {
            let mut gd = 0.0;
            let mut moved = false;
            for i in 0..n {
                let xt = (self.x[i] + a * self.d[i]).clamp(self.lo[i], self.hi[i]);
                self.xt[i] = xt;
                let dx = xt - self.x[i];
                gd += self.g[i] * dx;
                if dx.abs() > f64::EPSILON * self.x[i].abs().max(1.0) {
                    moved = true;
                }
            }
            if !moved {
                return Search::Failed;
            }
            // Clipping can turn a descent direction into an ascent path: shrink until the
            // path's own slope is negative (it is for small enough steps of a descent `d`
            // unless a coordinate is pinned at its bound).
            if gd >= 0.0 {
                a *= 0.5;
                continue;
            }
            if self.evals >= self.params.max_evals {
                return Search::Budget;
            }
            self.evals += 1;
            let (ft, has_grad) = if first {
                (self.obj.value_grad(&self.xt, &mut self.gt), true)
            } else {
                (self.obj.value(&self.xt), false)
            };
            first = false;
            let accept = |v: f64| v.is_finite() && v <= f + ARMIJO * gd;
            if accept(ft) {
                let mut ft = ft;
                if !has_grad {
                    if self.evals >= self.params.max_evals {
                        return Search::Budget;
                    }
                    self.evals += 1;
                    ft = self.obj.value_grad(&self.xt, &mut self.gt);
                }
                if accept(ft) && Self::clean_grad(&self.movable, &mut self.gt) {
                    return Search::Accepted(ft);
                }
                a *= 0.5;
                continue;
            }
            a *= if ft.is_finite() {
                // Minimizer of the quadratic through f, the path slope gd / a and ft,
                // safeguarded to [0.1, 0.5] of the current step.
                let slope = gd / a;
                let curv = ft - f - gd;
                let q = if curv > 0.0 {
                    -slope * a / (2.0 * curv / a)
                } else {
                    0.5 * a
                };
                (q / a).clamp(0.1, 0.5)
            } else {
                0.1
            };
        }
    }
}

/// Minimize from `x0` (already inside `[lo, hi]`, all inputs validated).
pub(super) fn run(
    obj: &dyn Objective,
    x0: Vec<f64>,
    lo: &[f64],
    hi: &[f64],
    params: &LocalParams,
) -> Result<LocalReport> {
    let n = x0.len();
    let m = params.memory;
    let mut s = Solver {
        obj,
        lo,
        hi,
        params,
        movable: lo.iter().zip(hi).map(|(l, h)| l < h).collect(),
        evals: 1,
        x: x0,
        g: vec![0.0; n],
        d: vec![0.0; n],
        xt: vec![0.0; n],
        gt: vec![0.0; n],
        free: vec![false; n],
        alpha: vec![0.0; m],
        rho: vec![0.0; m],
        mem: Memory::new(m, n),
    };
    let mut f = obj.value_grad(&s.x, &mut s.g);
    let grad_ok = Solver::clean_grad(&s.movable, &mut s.g);
    if !f.is_finite() || !grad_ok {
        let what = if f.is_finite() { "gradient" } else { "value" };
        return Err(Error::Function(format!(
            "objective {what} is not finite at the start point x0 = {:?} (after clipping into \
             the box; value {f}); the local solver needs a finite value and gradient at its start",
            s.x
        )));
    }
    let initial_value = f;
    let mut iters = 0;
    let mut sk = vec![0.0; n];
    let mut yk = vec![0.0; n];
    let mut small_decrease = false;
    let (stop, pg) = loop {
        let pg = s.proj_grad();
        if pg <= params.grad_tol {
            break (LocalStop::GradientTolerance, pg);
        }
        if small_decrease {
            break (LocalStop::FunctionTolerance, pg);
        }
        if iters >= params.max_iters {
            break (LocalStop::MaxIters, pg);
        }
        let mut steepest = s.mem.len == 0;
        let mut slope = s.direction(pg, steepest);
        if slope.is_nan() || slope >= 0.0 {
            steepest = true;
            slope = s.direction(pg, true);
        }
        debug_assert!(slope < 0.0, "steepest descent is a descent direction");
        let mut result = s.line_search(f);
        if matches!(result, Search::Failed) && !steepest {
            // The quasi-Newton model is off: forget it and fall back to projected
            // steepest descent, which always gives sufficient decrease for a small step.
            s.mem.clear();
            s.direction(pg, true);
            result = s.line_search(f);
        }
        let ft = match result {
            Search::Accepted(ft) => ft,
            Search::Failed => break (LocalStop::LineSearchFailed, pg),
            Search::Budget => break (LocalStop::MaxEvals, pg),
        };
        for i in 0..n {
            sk[i] = s.xt[i] - s.x[i];
            yk[i] = s.gt[i] - s.g[i];
        }
        let sy = dot(&sk, &yk);
        let yy = dot(&yk, &yk);
        if sy > f64::EPSILON * yy && yy > 0.0 {
            s.mem.push(&sk, &yk, sy / yy);
        }
        std::mem::swap(&mut s.x, &mut s.xt);
        std::mem::swap(&mut s.g, &mut s.gt);
        let f_old = f;
        f = ft;
        iters += 1;
        small_decrease = f_old - f <= params.f_tol * f_old.abs().max(f.abs());
    };
    Ok(LocalReport {
        x: s.x,
        value: f,
        initial_value,
        iters,
        evals: s.evals,
        proj_grad: pg,
        stop,
    })
}
