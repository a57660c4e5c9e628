//! TTPI for stochastic systems (thesis 5.3.2): the transition model `P(s', s, a)` and the
//! reward `R(s, a)` given as TTs, the expectation over the next state computed by TT
//! contraction instead of a simulator call.
//!
//! ```text
//! W^k(s, a) = sum_{s'} P(s', s, a) V^k(s')              (expected_value: exact contraction)
//! V^k       = cross(R(s, pi^k(s)) + gamma W^{k-1}(s, pi^k(s)))   (n_v times, warm-started)
//! A^k       = round(R + gamma W^k - V^k)                 (TT algebra, no cross needed)
//! pi^k(s)   = argmax_a A^{k-1}(s, a)                     (super::policy)
//! ```
//!
//! `P` is a probability mass over the grid nodes of `s'`: for every `(s, a)` on the grid,
//! `sum_{s'} P(s', s, a) = 1` (the thesis normalizes the TT so; continuous `s'` axes are summed
//! over their nodes, not integrated). The axes of `s'` must be the value's: the state axes of
//! `P`'s `(s, a)` part, in the same order with the same nodes.

use super::params::TtpiParams;
use super::policy::Policy;
use crate::error::{Error, Result};
use tensortrain::cross::{CrossParams, WarmStart};
use tensortrain::func::FnBatch;
use tensortrain::tt::Core;
use tensortrain::{Domain, Interp, TensorTrain, TtFunction};

/// A Markov decision process in TT form.
#[derive(Clone, Debug)]
pub struct StochasticMdp {
    /// `R(s, a)`: state axes, then action axes.
    pub reward: TtFunction,
    /// `P(s', s, a)`: the next-state axes (the state axes again), then `R`'s axes.
    pub transition: TtFunction,
    /// Number of state axes.
    pub state_dim: usize,
}

impl StochasticMdp {
    /// Check that the axes fit together.
    ///
    /// # Errors
    /// [`Error::Shape`] naming what differs.
    pub fn validate(&self) -> Result<()> {
        let ds = self.state_dim;
        let r = self.reward.domain().axes();
        let p = self.transition.domain().axes();
        if ds == 0 || ds >= r.len() {
            return Err(Error::shape(format!(
                "state_dim {ds} must be in 1..{} (the reward's axes)",
                r.len()
            )));
        }
        if p.len() != ds + r.len() || p[ds..] != *r || p[..ds] != r[..ds] {
            return Err(Error::shape(
                "the transition's axes must be the state axes (s') followed by the reward's axes (s, a)",
            ));
        }
        Ok(())
    }
}

/// `W(s, a) = sum_{s'} P(s', s, a) V(s')`: contracts the first `V.ndim()` axes of `P` with `V`
/// over their grid nodes. The result has `P`'s remaining cores (ranks at most `P`'s).
///
/// # Errors
/// [`Error::Shape`] if `V`'s modes are not `P`'s first modes or nothing remains.
pub fn expected_value(p: &TtFunction, v: &TtFunction) -> Result<TtFunction> {
    let ds = v.ndim();
    let (pt, vt) = (p.tt(), v.tt());
    if ds >= p.ndim() || pt.modes()[..ds] != *vt.modes() {
        return Err(Error::shape(format!(
            "expected_value: the value's modes {:?} must be the first modes of the transition's {:?}",
            vt.modes(),
            pt.modes()
        )));
    }
    // acc (rP x rV, column-major): the contraction of the first k axes.
    let mut acc = vec![1.0];
    for k in 0..ds {
        let (pc, vc) = (pt.core(k), vt.core(k));
        let (pr0, n, pr1, vr0, vr1) = (pc.r0, pc.n, pc.r1, vc.r0, vc.r1);
        let mut next = vec![0.0; pr1 * vr1];
        for i in 0..n {
            // t = acc * V_k[:, i, :]   (pr0 x vr1), then next += P_k[:, i, :]^T t.
            let mut t = vec![0.0; pr0 * vr1];
            for d in 0..vr1 {
                for c in 0..vr0 {
                    let vv = vc.at(c, i, d);
                    for a in 0..pr0 {
                        t[a + pr0 * d] += acc[a + pr0 * c] * vv;
                    }
                }
            }
            for d in 0..vr1 {
                for b in 0..pr1 {
                    let mut s = 0.0;
                    for a in 0..pr0 {
                        s += pc.at(a, i, b) * t[a + pr0 * d];
                    }
                    next[b + pr1 * d] += s;
                }
            }
        }
        acc = next;
    }
    // V's last rank is 1: acc is a vector over P's bond ds; fold it into P's next core.
    let pc = pt.core(ds);
    let mut first = Core::zeros(1, pc.n, pc.r1);
    for i in 0..pc.n {
        for b in 0..pc.r1 {
            *first.at_mut(0, i, b) = (0..pc.r0).map(|a| acc[a] * pc.at(a, i, b)).sum();
        }
    }
    let mut cores = vec![first];
    cores.extend((ds + 1..p.ndim()).map(|k| pt.core(k).to_owned()));
    let axes = p.domain().axes()[ds..].to_vec();
    Ok(
        TtFunction::new(TensorTrain::from_cores(cores)?, Domain::new(axes)?)?
            .with_interp(Interp::Cubic),
    )
}

/// `V(s)` as a function of `(s, a)`: `V`'s cores followed by rank-1 cores of ones.
fn extend_over_actions(v: &TensorTrain, action_modes: &[usize]) -> Result<TensorTrain> {
    let d = v.ndim();
    let mut cores: Vec<Core> = (0..d).map(|k| v.core(k).to_owned()).collect();
    for &n in action_modes {
        cores.push(Core {
            r0: 1,
            n,
            r1: 1,
            data: vec![1.0; n],
        });
    }
    Ok(TensorTrain::from_cores(cores)?)
}

/// What [`train_stochastic`] returns.
#[derive(Clone, Debug)]
pub struct StochasticReport {
    /// The final advantage (the policy's model).
    pub advantage: TtFunction,
    /// The final value.
    pub value: TtFunction,
    /// Iterations done.
    pub iterations: usize,
    /// `|V^k - V^{k-1}| / |V^{k-1}|` per iteration (infinite at the first).
    pub deltas: Vec<f64>,
}

/// TTPI on a stochastic MDP in TT form (see the module docs). Uses `params`' discount, value
/// updates, tolerances, ranks, beam, iteration budget and convergence threshold.
///
/// # Errors
/// [`Error::Shape`] for an MDP whose axes do not fit; invalid parameters; cross errors.
pub fn train_stochastic(mdp: &StochasticMdp, params: &TtpiParams) -> Result<StochasticReport> {
    params.validate()?;
    mdp.validate()?;
    let ds = mdp.state_dim;
    let sdom = Domain::new(mdp.reward.domain().axes()[..ds].to_vec())?;
    let action_modes = mdp.reward.modes()[ds..].to_vec();
    let da = action_modes.len();
    let round = |tt: TensorTrain, tol: f64, r: usize| tt.round(tol, r);
    let mut advantage = mdp.reward.clone().with_interp(Interp::Cubic);
    let mut value: Option<TtFunction> = None;
    let mut deltas = Vec::new();
    let mut pivots: Option<tensortrain::cross::Pivots> = None;
    let mut iterations = 0;
    while iterations < params.max_iterations {
        let k = iterations + 1;
        let policy = Policy::new(advantage.clone(), ds, params.beam)?;
        let mut v_cur = value.clone();
        for j in 0..params.value_sweeps {
            let w = match &v_cur {
                Some(v) => Some(expected_value(&mdp.transition, v)?),
                None => None,
            };
            let f = FnBatch::new(ds, |x: &[f64], out: &mut [f64]| {
                let mut a = vec![0.0; out.len() * da];
                let mut q = vec![0.0; out.len()];
                policy.act_batch(x, &mut a, &mut q);
                let mut sa = Vec::with_capacity(out.len() * (ds + da));
                for (s, act) in x.chunks_exact(ds).zip(a.chunks_exact(da)) {
                    sa.extend_from_slice(s);
                    sa.extend_from_slice(act);
                }
                mdp.reward.eval_points_into(&sa, out)?;
                if let Some(w) = &w {
                    let mut wv = vec![0.0; out.len()];
                    w.eval_points_into(&sa, &mut wv)?;
                    for (o, x) in out.iter_mut().zip(&wv) {
                        *o += params.gamma * x;
                    }
                }
                Ok(())
            });
            let mut cp = CrossParams::default()
                .tolerance(params.value_tolerance)
                .max_rank(params.value_max_rank)
                .max_sweeps(params.cross_sweeps)
                .seed(params.seed ^ ((k as u64) << 20) ^ ((j as u64) << 8));
            cp.warm_start = match (&pivots, &v_cur) {
                (Some(p), _) => Some(WarmStart::Pivots(p.clone())),
                (None, Some(v)) => Some(WarmStart::Tt(v.tt().clone())),
                (None, None) => None,
            };
            let (v, rep) = TtFunction::cross(&f, sdom.clone(), &cp)?;
            pivots = Some(rep.pivots);
            v_cur = Some(v.with_interp(Interp::Cubic));
        }
        let v = v_cur.expect("value_sweeps >= 1");
        let v = v.clone().with_tt(round(
            v.tt().clone(),
            params.value_round,
            params.value_max_rank,
        )?)?;
        let w = expected_value(&mdp.transition, &v)?;
        let a = mdp
            .reward
            .tt()
            .add(&w.tt().scale(params.gamma))?
            .sub(&extend_over_actions(v.tt(), &action_modes)?)?;
        let a = round(a, params.advantage_round, params.advantage_max_rank)?;
        advantage = advantage.with_tt(a)?;
        let delta = match &value {
            None => f64::INFINITY,
            Some(prev) => {
                let pn = prev.tt().norm();
                let dn = v.tt().sub(prev.tt())?.norm();
                if pn > 0.0 {
                    dn / pn
                } else {
                    f64::INFINITY
                }
            }
        };
        deltas.push(delta);
        value = Some(v);
        iterations = k;
        if delta <= params.convergence {
            break;
        }
    }
    let value = match value {
        Some(v) => v,
        None => TtFunction::new(TensorTrain::zeros(sdom.modes().as_slice())?, sdom)?,
    };
    Ok(StochasticReport {
        advantage,
        value,
        iterations,
        deltas,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use tensortrain::tt::tt_svd;
    use tensortrain::Axis;

    fn discrete(modes: &[usize]) -> Domain {
        Domain::new(modes.iter().map(|&n| Axis::discrete(n).unwrap()).collect()).unwrap()
    }

    #[test]
    fn the_expectation_is_the_dense_sum() {
        // P over (s'_0, s'_1, s_0, s_1, a), V over (s'_0, s'_1): random TTs.
        let modes = [3, 4, 3, 4, 2];
        let p = TtFunction::new(
            TensorTrain::random(&modes, &[2, 3, 3, 2], 1).unwrap(),
            discrete(&modes),
        )
        .unwrap();
        let v = TtFunction::new(
            TensorTrain::random(&modes[..2], &[2], 2).unwrap(),
            discrete(&modes[..2]),
        )
        .unwrap();
        let w = expected_value(&p, &v).unwrap();
        assert_eq!(w.modes(), &modes[2..]);
        for s0 in 0..3 {
            for s1 in 0..4 {
                for a in 0..2 {
                    let mut want = 0.0;
                    for t0 in 0..3 {
                        for t1 in 0..4 {
                            want += p.tt().eval(&[t0, t1, s0, s1, a]) * v.tt().eval(&[t0, t1]);
                        }
                    }
                    let got = w.tt().eval(&[s0, s1, a]);
                    assert!(
                        (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                        "{got} {want}"
                    );
                }
            }
        }
        let bad = TtFunction::new(
            TensorTrain::random(&[4, 4], &[2], 2).unwrap(),
            discrete(&[4, 4]),
        )
        .unwrap();
        assert!(expected_value(&p, &bad).is_err());
    }

    /// A noisy walk on 8 cells: action 0 left, 1 stay, 2 right; the move happens with
    /// probability 0.8 (else the walker stays); reward `-|s - 5| - 0.1 [a != 1]`.
    fn walk() -> (StochasticMdp, Vec<f64>, Vec<f64>) {
        let (n, na) = (8usize, 3usize);
        let mut p = vec![0.0; n * n * na];
        let mut r = vec![0.0; n * na];
        for s in 0..n {
            for a in 0..na {
                let t = (s as i64 + a as i64 - 1).clamp(0, n as i64 - 1) as usize;
                p[(t * n + s) * na + a] += 0.8;
                p[(s * n + s) * na + a] += 0.2;
                r[s * na + a] = -((s as f64) - 5.0).abs() - if a == 1 { 0.0 } else { 0.1 };
            }
        }
        let pt = tt_svd(&p, &[n, n, na], 1e-14, 64).unwrap();
        let rt = tt_svd(&r, &[n, na], 1e-14, 64).unwrap();
        let mdp = StochasticMdp {
            reward: TtFunction::new(rt, discrete(&[n, na])).unwrap(),
            transition: TtFunction::new(pt, discrete(&[n, n, na])).unwrap(),
            state_dim: 1,
        };
        (mdp, p, r)
    }

    #[test]
    fn policy_iteration_finds_the_dense_optimum_of_a_noisy_walk() {
        let (mdp, p, r) = walk();
        let (n, na, gamma) = (8usize, 3usize, 0.9);
        // Dense value iteration to convergence.
        let mut v = vec![0.0; n];
        for _ in 0..2000 {
            v = (0..n)
                .map(|s| {
                    (0..na)
                        .map(|a| {
                            r[s * na + a]
                                + gamma
                                    * (0..n).map(|t| p[(t * n + s) * na + a] * v[t]).sum::<f64>()
                        })
                        .fold(f64::NEG_INFINITY, f64::max)
                })
                .collect();
        }
        let best: Vec<usize> = (0..n)
            .map(|s| {
                (0..na)
                    .max_by(|&a, &b| {
                        let q = |a: usize| {
                            r[s * na + a]
                                + gamma
                                    * (0..n).map(|t| p[(t * n + s) * na + a] * v[t]).sum::<f64>()
                        };
                        q(a).total_cmp(&q(b))
                    })
                    .unwrap()
            })
            .collect();
        assert_eq!(best, vec![2, 2, 2, 2, 2, 1, 0, 0]);
        let params = TtpiParams::default()
            .gamma(gamma)
            .value_sweeps(5)
            .max_iterations(60)
            .convergence(1e-9)
            .value_tolerance(1e-10)
            .value_round(1e-12)
            .advantage_round(1e-12)
            .beam(3);
        let rep = train_stochastic(&mdp, &params).unwrap();
        let pol = Policy::new(rep.advantage.clone(), 1, 3).unwrap();
        for s in 0..n {
            let (a, _) = pol.try_act(&[s as f64]).unwrap();
            assert_eq!(a[0] as usize, best[s], "state {s}");
            let got = rep.value.tt().eval(&[s]);
            assert!(
                (got - v[s]).abs() <= 1e-6 * v[s].abs().max(1.0),
                "V({s}) = {got}, dense {}",
                v[s]
            );
        }
        assert!(rep.iterations < 60, "{:?}", rep.deltas);
        // Axes that do not fit are refused.
        let mut bad = mdp.clone();
        bad.state_dim = 2;
        assert!(train_stochastic(&bad, &params).is_err());
    }
}
