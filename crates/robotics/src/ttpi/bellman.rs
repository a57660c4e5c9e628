//! The black boxes the crosses of the TTPI iteration see ([`super::train`]): the reward
//! `R(s, a)`, the Bellman operator under a policy, and the advantage target. Each steps
//! the system on a batch of points, checks the result for NaN (an error naming the state
//! and action) and clamps the next states into the domain.

use super::policy::Policy;
use super::system::{check_finite, clamp_to, System};
use crate::error::Error;
use tensortrain::func::BatchFn;
use tensortrain::TtFunction;

/// `R(s, a)` over state-action points (the reward of one step).
pub struct RewardFn<'a> {
    /// The system.
    pub sys: &'a dyn System,
}

fn split(x: &[f64], ds: usize, da: usize) -> (Vec<f64>, Vec<f64>) {
    let len = x.len() / (ds + da);
    let mut s = Vec::with_capacity(len * ds);
    let mut a = Vec::with_capacity(len * da);
    for row in x.chunks_exact(ds + da) {
        s.extend_from_slice(&row[..ds]);
        a.extend_from_slice(&row[ds..]);
    }
    (s, a)
}

fn to_tt_err(e: Error) -> tensortrain::Error {
    match e {
        Error::Tt(t) => t,
        other => tensortrain::Error::Function(other.to_string()),
    }
}

/// One checked step of a batch: next states (clamped into the domain) and rewards.
fn step_batch(sys: &dyn System, s: &[f64], a: &[f64]) -> tensortrain::Result<(Vec<f64>, Vec<f64>)> {
    let ds = sys.state_axes().len();
    let len = s.len() / ds;
    let mut next = vec![0.0; s.len()];
    let mut r = vec![0.0; len];
    sys.step(s, a, &mut next, &mut r);
    check_finite(sys, s, a, &next, &r).map_err(to_tt_err)?;
    for row in next.chunks_exact_mut(ds) {
        clamp_to(sys.state_axes(), row);
    }
    Ok((next, r))
}

impl BatchFn for RewardFn<'_> {
    fn ndim(&self) -> usize {
        self.sys.state_axes().len() + self.sys.action_axes().len()
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> tensortrain::Result<()> {
        let (ds, da) = (self.sys.state_axes().len(), self.sys.action_axes().len());
        let (s, a) = split(x, ds, da);
        let (_, r) = step_batch(self.sys, &s, &a)?;
        out.copy_from_slice(&r);
        Ok(())
    }
}

/// The Bellman operator under a policy: `R(s, pi(s)) + gamma V(f(s, pi(s)))` over states
/// (`V = 0` when `value` is `None`).
pub struct BellmanFn<'a> {
    /// The system.
    pub sys: &'a dyn System,
    /// The policy.
    pub policy: &'a Policy,
    /// The previous value.
    pub value: Option<&'a TtFunction>,
    /// Discount.
    pub gamma: f64,
}

impl BatchFn for BellmanFn<'_> {
    fn ndim(&self) -> usize {
        self.sys.state_axes().len()
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> tensortrain::Result<()> {
        let da = self.sys.action_axes().len();
        let mut a = vec![0.0; out.len() * da];
        let mut q = vec![0.0; out.len()];
        self.policy.act_batch(x, &mut a, &mut q);
        let (next, r) = step_batch(self.sys, x, &a)?;
        match self.value {
            None => out.copy_from_slice(&r),
            Some(v) => {
                v.eval_points_into(&next, out)?;
                for (o, r) in out.iter_mut().zip(&r) {
                    *o = r + self.gamma * *o;
                }
            }
        }
        Ok(())
    }
}

/// The advantage target `R(s, a) + gamma V(f(s, a)) - V(s)` over state-action points.
pub struct AdvantageFn<'a> {
    /// The system.
    pub sys: &'a dyn System,
    /// The value.
    pub value: &'a TtFunction,
    /// Discount.
    pub gamma: f64,
    /// State dimension.
    pub ds: usize,
}

impl BatchFn for AdvantageFn<'_> {
    fn ndim(&self) -> usize {
        self.ds + self.sys.action_axes().len()
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> tensortrain::Result<()> {
        let (s, a) = split(x, self.ds, self.sys.action_axes().len());
        let (next, r) = step_batch(self.sys, &s, &a)?;
        let mut vs = vec![0.0; out.len()];
        self.value.eval_points_into(&s, &mut vs)?;
        self.value.eval_points_into(&next, out)?;
        for ((o, r), v) in out.iter_mut().zip(&r).zip(&vs) {
            *o = r + self.gamma * *o - v;
        }
        Ok(())
    }
}
