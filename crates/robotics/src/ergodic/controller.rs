//! The TT ergodic controller (thesis Algorithm 3).

use super::basis::Basis;
use super::coeffs::{weights_tt, Coefficients};
use super::params::{check_state, command_from_gradient, integrate, ErgodicParams};
use super::stats::{dot, Stats};
use crate::Result;
use tensortrain::TensorTrain;

/// A simulated run: the visited states and the ergodic metric over time.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// Numbers per state (`d`, or `2 d` for second-order dynamics: position then velocity).
    pub state_len: usize,
    /// States row-major, `steps + 1` rows: the start, then the state after each step.
    pub states: Vec<f64>,
    /// Commands row-major, `steps` rows of `d`.
    pub commands: Vec<f64>,
    /// Steps at which the metric was recorded: `0` (the start, see
    /// [`ErgodicController::start_metric`]), then after that many updates of `W`.
    pub metric_steps: Vec<usize>,
    /// The ergodic metric at `metric_steps`.
    pub metric: Vec<f64>,
}

impl Trajectory {
    /// Number of states (`steps + 1`).
    pub fn len(&self) -> usize {
        self.states.len() / self.state_len.max(1)
    }
    /// Whether there are no states.
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }
    /// State `t`.
    ///
    /// # Panics
    /// If `t >= len()`.
    pub fn state(&self, t: usize) -> &[f64] {
        &self.states[t * self.state_len..(t + 1) * self.state_len]
    }
}

/// Parameter counts of the tensors of the control loop (thesis Table 3.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ParamCounts {
    /// The rank-1 `grad_i Phi` (`d K` numbers each).
    pub grad_phi: usize,
    /// The weights `Lambda`.
    pub weights: usize,
    /// The coefficients of the reference density.
    pub coefficients: usize,
    /// The statistics `W(t)` now.
    pub statistics: usize,
}

/// Spectral multiscale coverage with every tensor in TT form (thesis Algorithm 3).
///
/// Each [`ErgodicController::step`] reads the state `x`, adds `Phi(x)` to the running sum
/// of the statistics (rank + 1, rounded every `round_period` steps to `round_tol` and
/// `max_rank`), computes
///
/// ```text
/// b_i = sum_k Lambda_k (W_k - c_k) d/dx_i Phi_k(x)
///     = <Lambda (.) W, grad_i Phi(x)> - <Lambda (.) c, grad_i Phi(x)>
/// ```
///
/// with one left and one right sweep of transfer matrices through the cores (rank-1 TTs
/// `grad_i Phi` never formed) and returns `u = -u_max b / |b|` (the minus sign: moving
/// against `b` lowers the metric; the thesis writes it without). The step allocates
/// nothing: every buffer is sized at construction.
#[derive(Debug)]
pub struct ErgodicController {
    basis: Basis,
    params: ErgodicParams,
    coeffs: TensorTrain,
    lam: TensorTrain,
    /// `Lambda / D` (see [`Stats`]): what the gradient contracts with the stored `D (.) S`.
    lam_grad: TensorTrain,
    /// `Lambda (.) c`, rounded.
    target: TensorTrain,
    stats: Stats,
    since_round: usize,
    phi: Vec<f64>,
    dphi: Vec<f64>,
    slot: usize,
    lefts: Vec<f64>,
    rights: Vec<f64>,
    scratch: Vec<f64>,
    out: Vec<f64>,
    tslot: usize,
    tlefts: Vec<f64>,
    trights: Vec<f64>,
    grad: Vec<f64>,
}

impl ErgodicController {
    /// A controller for the reference density with the given coefficients: computes the
    /// weights TT (cross + rounding to `weights_tol`) and `Lambda (.) c`, and sizes all
    /// buffers.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParam`] for bad parameters (see [`ErgodicParams::validate`]); cross or
    /// rounding errors.
    pub fn new(coefficients: &Coefficients, params: &ErgodicParams) -> Result<Self> {
        let basis = coefficients.basis().clone();
        params.validate(&basis)?;
        let (d, n) = (basis.ndim(), basis.size());
        let lam = weights_tt(d, n, params.weights_tol)?;
        let coeffs = coefficients.tt().clone();
        let target = lam.hadamard(&coeffs)?.round(1e-10, usize::MAX)?;
        // Rounding weights D^2 = prod_i (1 + k_i^2)^{-(d+1)/(2d)} >= Lambda (AM-GM), so the
        // weighted rounding error bounds the error of the metric; the gradient then uses
        // Lambda / D against the stored D (.) S.
        let expo = -0.25 * (d as f64 + 1.0) / d as f64;
        let delta: Vec<f64> = (0..d)
            .flat_map(|_| (0..n).map(move |k| (1.0 + (k * k) as f64).powf(expo)))
            .collect();
        let mut data = Vec::with_capacity(lam.num_params());
        for j in 0..d {
            let c = lam.core(j);
            for b in 0..c.r1 {
                for k in 0..n {
                    for a in 0..c.r0 {
                        data.push(c.at(a, k, b) / delta[j * n + k]);
                    }
                }
            }
        }
        let lam_grad = TensorTrain::from_parts(lam.modes().to_vec(), lam.ranks().to_vec(), data)?;
        let stats = Stats::new(
            d,
            n,
            params.max_rank,
            params.round_period,
            params.round_tol,
            delta,
        );
        let ld = stats.ld();
        let slot = ld * lam.max_rank();
        let tslot = target.max_rank();
        Ok(ErgodicController {
            params: params.clone(),
            coeffs,
            lam,
            lam_grad,
            target,
            stats,
            since_round: 0,
            phi: vec![0.0; d * n],
            dphi: vec![0.0; d * n],
            slot,
            lefts: vec![0.0; (d + 1) * slot],
            rights: vec![0.0; (d + 1) * slot],
            scratch: vec![0.0; slot],
            out: vec![0.0; slot.max(tslot)],
            tslot,
            tlefts: vec![0.0; (d + 1) * tslot],
            trights: vec![0.0; (d + 1) * tslot],
            grad: vec![0.0; d],
            basis,
        })
    }

    /// The basis (and the box).
    pub fn basis(&self) -> &Basis {
        &self.basis
    }
    /// The parameters.
    pub fn params(&self) -> &ErgodicParams {
        &self.params
    }
    /// The weights TT `Lambda`.
    pub fn weights(&self) -> &TensorTrain {
        &self.lam
    }
    /// The coefficient TT of the reference density.
    pub fn coefficients(&self) -> &TensorTrain {
        &self.coeffs
    }
    /// Number of steps taken since construction or [`ErgodicController::reset`].
    pub fn steps(&self) -> usize {
        self.stats.count()
    }
    /// Ranks of the running statistics now.
    pub fn statistics_ranks(&self) -> &[usize] {
        self.stats.ranks()
    }
    /// The gradient `b` of the last step.
    pub fn gradient(&self) -> &[f64] {
        &self.grad
    }
    /// The time-averaged statistics `W(t)` as a TT (allocates).
    pub fn statistics(&self) -> TensorTrain {
        self.stats.average()
    }
    /// Forget the trajectory (`W = 0`, step count 0).
    pub fn reset(&mut self) {
        self.stats.reset();
        self.since_round = 0;
    }
    /// Parameter counts of the loop's tensors (thesis Table 3.1).
    pub fn param_counts(&self) -> ParamCounts {
        let (d, n) = (self.basis.ndim(), self.basis.size());
        let r = self.stats.ranks();
        ParamCounts {
            grad_phi: d * n,
            weights: self.lam.num_params(),
            coefficients: self.coeffs.num_params(),
            statistics: (0..d).map(|k| r[k] * n * r[k + 1]).sum(),
        }
    }

    /// One control step at `state` (position, then velocity for second-order dynamics): update
    /// `W`, compute `b`, write the command (velocity or acceleration, `d` numbers). Allocates
    /// nothing.
    ///
    /// # Errors
    /// [`crate::Error::Shape`] for wrong lengths, [`crate::Error::InvalidParam`] (`state`) for a
    /// non-finite state or a position outside the box. Nothing is updated on error.
    pub fn step(&mut self, state: &[f64], command: &mut [f64]) -> Result<()> {
        check_state(&self.basis, &self.params, state, command)?;
        self.basis
            .eval_point_with_derivative(state, &mut self.phi, &mut self.dphi);
        if self.stats.full() {
            self.stats.round();
            self.since_round = 0;
        }
        self.stats.append(&self.phi);
        self.since_round += 1;
        if self.since_round >= self.params.round_period {
            self.stats.round();
            self.since_round = 0;
        }
        self.gradient_into();
        command_from_gradient(&self.grad, &self.basis, &self.params, state, command);
        Ok(())
    }

    /// `grad = <Lambda (.) W, grad_i Phi> - <Lambda (.) c, grad_i Phi>` at the current
    /// `phi`, `dphi`.
    fn gradient_into(&mut self) {
        let (d, n) = (self.basis.ndim(), self.basis.size());
        let slot = self.slot;
        let pair = |k| self.stats.pair(k, self.lam_grad.core(k));
        self.lefts[0] = 1.0;
        for k in 0..d {
            let (a, b) = self.lefts.split_at_mut((k + 1) * slot);
            pair(k).left(
                &a[k * slot..],
                &self.phi[k * n..(k + 1) * n],
                &mut self.scratch,
                &mut b[..slot],
            );
        }
        self.rights[d * slot] = 1.0;
        for k in (0..d).rev() {
            let (a, b) = self.rights.split_at_mut((k + 1) * slot);
            pair(k).right(
                &b[..slot],
                &self.phi[k * n..(k + 1) * n],
                &mut self.scratch,
                &mut a[k * slot..],
            );
        }
        let inv = 1.0 / self.stats.count() as f64;
        let rs = self.stats.ranks();
        for i in 0..d {
            pair(i).left(
                &self.lefts[i * slot..],
                &self.dphi[i * n..(i + 1) * n],
                &mut self.scratch,
                &mut self.out,
            );
            let m = rs[i + 1] * self.lam_grad.ranks()[i + 1];
            self.grad[i] = inv
                * dot(
                    &self.out[..m],
                    &self.rights[(i + 1) * slot..(i + 1) * slot + m],
                );
        }
        // The target term: a single TT against the rank-1 TT.
        let ts = self.tslot;
        let tr = self.target.ranks();
        self.tlefts[0] = 1.0;
        for k in 0..d {
            let c = self.target.core(k);
            let (a, b) = self.tlefts.split_at_mut((k + 1) * ts);
            vec_core(
                &a[k * ts..k * ts + c.r0],
                c,
                &self.phi[k * n..(k + 1) * n],
                &mut b[..c.r1],
            );
        }
        self.trights[d * ts] = 1.0;
        for k in (0..d).rev() {
            let c = self.target.core(k);
            let (a, b) = self.trights.split_at_mut((k + 1) * ts);
            core_vec(
                c,
                &self.phi[k * n..(k + 1) * n],
                &b[..c.r1],
                &mut a[k * ts..k * ts + c.r0],
            );
        }
        for i in 0..d {
            let c = self.target.core(i);
            vec_core(
                &self.tlefts[i * ts..i * ts + c.r0],
                c,
                &self.dphi[i * n..(i + 1) * n],
                &mut self.out[..c.r1],
            );
            let h = dot(
                &self.out[..tr[i + 1]],
                &self.trights[(i + 1) * ts..(i + 1) * ts + tr[i + 1]],
            );
            self.grad[i] -= h;
        }
    }

    /// The ergodic metric `sum_k Lambda_k (W_k - c_k)^2` of the current statistics, exactly in
    /// TT form (a Hadamard product and a dot product; allocates, not for the hot path).
    pub fn metric(&self) -> f64 {
        let w = self.stats.average();
        let e = w.sub(&self.coeffs).expect("same modes");
        self.lam
            .hadamard(&e)
            .expect("same modes")
            .dot(&e)
            .expect("same modes")
    }

    /// The ergodic metric at `t = 0` for a trajectory starting at `state`, whatever the
    /// controller has recorded so far: the time average `(1/t) int_0^t Phi(x(s)) ds` of a
    /// trajectory that has just started tends to `Phi(x(0))`, so this is
    /// `sum_k Lambda_k (Phi_k(x(0)) - c_k)^2`, which is also [`ErgodicController::metric`]
    /// after the first step from a reset (the first update of `W` adds `Phi(x(0))`).
    /// Allocates, not for the hot path.
    ///
    /// # Errors
    /// As [`ErgodicController::step`] for a bad state.
    pub fn start_metric(&self, state: &[f64]) -> Result<f64> {
        let (d, n) = (self.basis.ndim(), self.basis.size());
        check_state(&self.basis, &self.params, state, &vec![0.0; d])?;
        let (mut phi, mut der) = (vec![0.0; d * n], vec![0.0; d * n]);
        self.basis
            .eval_point_with_derivative(state, &mut phi, &mut der);
        let w = TensorTrain::from_parts(vec![n; d], vec![1; d + 1], phi)?;
        let e = w.sub(&self.coeffs)?;
        Ok(self.lam.hadamard(&e)?.dot(&e)?)
    }

    /// Advance `state` by one step of the dynamics under `command` (clamped to the box).
    ///
    /// # Panics
    /// If the lengths do not fit the dynamics.
    pub fn advance(&self, state: &mut [f64], command: &[f64]) {
        integrate(&self.basis, &self.params, state, command);
    }

    /// Run `steps` closed-loop steps from `start`, recording the metric at the start and about
    /// 200 times more (every `max(steps / 200, 1)` steps and at the end).
    ///
    /// # Errors
    /// As [`ErgodicController::simulate_with`].
    pub fn simulate(&mut self, start: &[f64], steps: usize) -> Result<Trajectory> {
        self.simulate_with(start, steps, (steps / 200).max(1))
    }

    /// [`ErgodicController::simulate`] recording the metric at the start
    /// ([`ErgodicController::start_metric`]), then every `metric_every` steps (`0`: only at
    /// the end).
    ///
    /// # Errors
    /// As [`ErgodicController::step`] for a bad start; [`crate::Error::Tt`] (`TooLarge`,
    /// `steps`) when the trajectory would pass the memory limit.
    pub fn simulate_with(
        &mut self,
        start: &[f64],
        steps: usize,
        metric_every: usize,
    ) -> Result<Trajectory> {
        let d = self.basis.ndim();
        let mut x = start.to_vec();
        let mut u = vec![0.0; d];
        check_state(&self.basis, &self.params, &x, &u)?;
        let sl = x.len();
        // The trajectory: states and commands per step, a metric every `metric_every` steps.
        tensortrain::memory::check(
            "steps",
            tensortrain::memory::bytes(&[steps.saturating_add(1), sl + d + 2, 8]),
        )?;
        let mut traj = Trajectory {
            state_len: sl,
            states: Vec::with_capacity((steps + 1) * sl),
            commands: Vec::with_capacity(steps * d),
            metric_steps: vec![0],
            metric: vec![self.start_metric(&x)?],
        };
        traj.states.extend_from_slice(&x);
        for t in 1..=steps {
            self.step(&x, &mut u)?;
            self.advance(&mut x, &u);
            traj.states.extend_from_slice(&x);
            traj.commands.extend_from_slice(&u);
            if (metric_every > 0 && t % metric_every == 0) || t == steps {
                traj.metric_steps.push(t);
                traj.metric.push(self.metric());
            }
        }
        Ok(traj)
    }
}

/// `out[b] = sum_j v_j sum_a l[a] G[a, j, b]`.
fn vec_core(l: &[f64], g: tensortrain::CoreRef<'_>, v: &[f64], out: &mut [f64]) {
    let (r0, n) = (g.r0, g.n);
    for (b, o) in out.iter_mut().enumerate() {
        let mut s = 0.0;
        for j in 0..n {
            s += v[j] * dot(l, &g.data[r0 * (j + n * b)..r0 * (j + n * b) + r0]);
        }
        *o = s;
    }
}

/// `out[a] = sum_j v_j sum_b G[a, j, b] r[b]`.
fn core_vec(g: tensortrain::CoreRef<'_>, v: &[f64], r: &[f64], out: &mut [f64]) {
    let (r0, n) = (g.r0, g.n);
    out.iter_mut().for_each(|o| *o = 0.0);
    for (b, &rb) in r.iter().enumerate() {
        for j in 0..n {
            let f = v[j] * rb;
            if f == 0.0 {
                continue;
            }
            for (o, x) in out
                .iter_mut()
                .zip(&g.data[r0 * (j + n * b)..r0 * (j + n * b) + r0])
            {
                *o += f * x;
            }
        }
    }
}

impl From<&ErgodicController> for ParamCounts {
    fn from(c: &ErgodicController) -> Self {
        c.param_counts()
    }
}
