//! Solution seeds for the IK cross: numerical IK at task-grid nodes spread over the task
//! box, snapped to the grid, as starting pivots and validation points.
//!
//! # Why
//! `exp(-C^2)` of a 7-joint arm in a cluttered scene is a thin sheet over (target, q): for
//! most targets the good configurations fill a tiny share of the joint box. The cross only
//! learns a region where one of its pivots or validation points lands; the generic survey
//! ([`tensortrain::ttgo::pipeline::BuildParams::seed_starts`]) polishes the best of a
//! thousand random points with the target free, which puts all its seeds in the easiest part
//! of the box. Measured on the Panda in the shelf (`docs/ROBOTICS.md`, "Where the failures
//! are"): for every target that the model failed, the grid had a cell corner near a
//! numerical-IK solution with cost 0.06-0.77 (`exp(-C^2)` 0.55-0.996), where the model's
//! value was 1e-11 to 1e-5 of its peak: the cross had never visited the region. Seeding the
//! cross with solutions all over the box gives it a foothold in each region.
//!
//! # What
//! For `count` task-grid nodes drawn at random (seeded), [`super::pipeline::multistart`]
//! from `starts` random configurations; the best converged solution `q*` (exact cost at most
//! [`SEED_MAX_COST`]) is snapped to the corner of its grid cell with the lowest cost (the
//! `2^n` corners of the joints' cell, `n` joints, evaluated exactly) and the multi-index
//! (task node, corner) becomes a seed. Targets without a converged solution (inside an
//! obstacle, out of reach) give none.

use super::ik::{with_workspace, IkProblem};
use super::pipeline::multistart;
use super::plan::PlanProblem;
use crate::error::Result;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use tensortrain::domain::Domain;

/// Largest exact cost of a numerical-IK solution kept as a seed (Table 4.1's success
/// threshold).
pub const SEED_MAX_COST: f64 = 0.25;
/// Largest exact cost of a refined plan kept as a seed: a seed need not be a solution, only
/// a point where the density is high (`exp(-1)`, 37% of its peak; the refined plans from
/// the seeds' simple starts reach 0.08-0.6 on the planar arm's reaching and 0.5-2 on its
/// pick-and-place, where 0.25 would have kept none).
pub const PLAN_SEED_MAX_COST: f64 = 1.0;
/// Random starts of the numerical IK at each seed target.
pub const SEED_STARTS: usize = 16;
/// Joints above which the best cell corner is searched coordinate by coordinate instead of
/// over all `2^n` corners.
const FULL_CORNER_JOINTS: usize = 10;

/// Seeds of the cross over `domain` (task axes first, then the joints, as
/// [`super::pipeline::IkModel::domain`]): see the module docs. Deterministic for a seed
/// (targets in parallel, results in target order).
///
/// # Errors
/// The numerical IK's errors.
pub fn solution_seeds(
    problem: &IkProblem,
    domain: &Domain,
    count: usize,
    starts: usize,
    seed: u64,
) -> Result<Vec<Vec<usize>>> {
    let k = problem.task_dims();
    let modes = domain.modes();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x005e_ed1c);
    let targets: Vec<Vec<usize>> = (0..count)
        .map(|_| (0..k).map(|j| rng.random_range(0..modes[j])).collect())
        .collect();
    let found: Vec<Option<Vec<usize>>> = targets
        .par_iter()
        .enumerate()
        .map(|(i, ti)| -> Result<Option<Vec<usize>>> {
            let t: Vec<f64> = ti
                .iter()
                .enumerate()
                .map(|(j, &n)| domain.nodes(j)[n])
                .collect();
            let sols = multistart(
                problem,
                &t,
                starts,
                seed.wrapping_add(i as u64),
                SEED_MAX_COST,
                0.1,
            )?;
            Ok(sols.first().map(|(q, _)| {
                let mut idx = ti.clone();
                idx.extend(best_corner(problem, domain, &t, q));
                idx
            }))
        })
        .collect::<Result<_>>()?;
    let mut out: Vec<Vec<usize>> = Vec::new();
    for s in found.into_iter().flatten() {
        if !out.contains(&s) {
            out.push(s);
        }
    }
    Ok(out)
}

/// The grid indices of the joints' cell corner around `q` with the lowest exact cost at
/// target `t`.
fn best_corner(problem: &IkProblem, domain: &Domain, t: &[f64], q: &[f64]) -> Vec<usize> {
    let k = t.len();
    snap(domain, k, q, |idx| {
        let x: Vec<f64> = t
            .iter()
            .copied()
            .chain(idx.iter().enumerate().map(|(j, &i)| domain.nodes(k + j)[i]))
            .collect();
        with_workspace(|ws| problem.eval(&x, ws, None).cost)
    })
}

/// The corner of the grid cell around `x` (the axes from `first` on) with the lowest
/// `cost` (of the corner's indices along those axes): all `2^n` corners for up to
/// [`FULL_CORNER_JOINTS`] axes, otherwise axis by axis (each to the better of its two
/// nodes, the others as chosen so far).
fn snap(domain: &Domain, first: usize, x: &[f64], cost: impl Fn(&[usize]) -> f64) -> Vec<usize> {
    let n = x.len();
    let lo: Vec<usize> = (0..n)
        .map(|j| {
            let nodes = domain.nodes(first + j);
            nodes
                .partition_point(|&v| v <= x[j])
                .clamp(1, nodes.len() - 1)
                - 1
        })
        .collect();
    let mut best: Vec<usize> = lo.clone();
    if n <= FULL_CORNER_JOINTS {
        let mut best_c = f64::INFINITY;
        let mut idx = lo.clone();
        for mask in 0..(1usize << n) {
            for j in 0..n {
                idx[j] = lo[j] + ((mask >> j) & 1);
            }
            let c = cost(&idx);
            if c < best_c {
                best_c = c;
                best.copy_from_slice(&idx);
            }
        }
    } else {
        for j in 0..n {
            let c0 = cost(&best);
            best[j] = lo[j] + 1;
            if cost(&best) >= c0 {
                best[j] = lo[j];
            }
        }
    }
    best
}

/// Seeds of a plan model's cross over `domain` ([`super::plan::PlanModel::domain`]): for
/// `count` random task-grid nodes, numerical IK ([`SEED_STARTS`] starts) at each target the
/// plan must reach, the weights of every motion at the midpoint of its two ends, the whole
/// plan refined by the local solver with the task fixed (as a query refines), and a plan of
/// exact cost at most [`PLAN_SEED_MAX_COST`] snapped to its grid cell (axis by axis, each to the better of its two
/// nodes).
/// Deterministic for a seed.
///
/// # Errors
/// The numerical IK's and the solver's errors.
pub fn plan_seeds(
    problem: &PlanProblem,
    domain: &Domain,
    count: usize,
    seed: u64,
) -> Result<Vec<Vec<usize>>> {
    use tensortrain::ttgo::local::minimize_many;
    let k = problem.task_dims();
    let ik = &problem.ik;
    let kt = ik.task_dims();
    let n = ik.robot.joints.len();
    let kb = problem.primitive.basis();
    let targets = problem.task.targets();
    let modes = domain.modes();
    let d = domain.ndim();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x0917_a45e);
    let tasks: Vec<Vec<usize>> = (0..count)
        .map(|_| (0..k).map(|j| rng.random_range(0..modes[j])).collect())
        .collect();
    // The start of each seed's refinement (None where a target has no IK solution).
    let starts: Vec<Option<Vec<f64>>> = tasks
        .par_iter()
        .enumerate()
        .map(|(i, ti)| -> Result<Option<Vec<f64>>> {
            let t: Vec<f64> = ti
                .iter()
                .enumerate()
                .map(|(j, &v)| domain.nodes(j)[v])
                .collect();
            let mut x = t.clone();
            for r in 0..targets {
                let sols = multistart(
                    ik,
                    &t[r * kt..(r + 1) * kt],
                    SEED_STARTS,
                    seed.wrapping_add((i * targets + r) as u64),
                    SEED_MAX_COST,
                    0.1,
                )?;
                match sols.first() {
                    Some((q, _)) => x.extend_from_slice(q),
                    None => return Ok(None),
                }
            }
            // The ends of the motions: start -> q_1 (-> q_2 -> start for pick-and-place).
            let q0 = problem.task.start().to_vec();
            let ends: Vec<Vec<f64>> = std::iter::once(q0.clone())
                .chain((0..targets).map(|r| x[k + r * n..k + (r + 1) * n].to_vec()))
                .chain((targets > 1).then(|| q0.clone()))
                .collect();
            for m in 0..problem.motions() {
                for (a, b) in ends[m].iter().zip(&ends[m + 1]) {
                    x.extend(std::iter::repeat_n(0.5 * (a + b), kb));
                }
            }
            Ok((x.len() == d).then_some(x))
        })
        .collect::<Result<_>>()?;
    let x0: Vec<f64> = starts.iter().flatten().flatten().copied().collect();
    if x0.is_empty() {
        return Ok(Vec::new());
    }
    let (mut lower, mut upper): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
    let rows = x0.len() / d;
    for r in 0..rows {
        for j in 0..d {
            let (lo, hi) = if j < k {
                (x0[r * d + j], x0[r * d + j])
            } else {
                domain.axis(j).bounds()
            };
            lower.push(lo);
            upper.push(hi);
        }
    }
    // One box per row is what minimize_many takes when the task differs between rows: run
    // each row with its own bounds.
    let refined: Vec<Vec<f64>> = (0..rows)
        .into_par_iter()
        .map(|r| -> Result<Vec<f64>> {
            let rep = minimize_many(
                problem,
                &x0[r * d..(r + 1) * d],
                &lower[r * d..(r + 1) * d],
                &upper[r * d..(r + 1) * d],
                &super::plan::plan_local_params(),
            )?;
            Ok(rep.into_iter().next().map_or_else(Vec::new, |rp| rp.x))
        })
        .collect::<Result<_>>()?;
    let mut out: Vec<Vec<usize>> = Vec::new();
    for x in refined {
        if x.len() != d {
            continue;
        }
        let exact = with_workspace(|ws| problem.eval(&x, ws, None).cost);
        if exact > PLAN_SEED_MAX_COST {
            continue;
        }
        let t = &x[..k];
        let mut idx: Vec<usize> = t
            .iter()
            .enumerate()
            .map(|(j, &v)| {
                let nodes = domain.nodes(j);
                nodes
                    .iter()
                    .enumerate()
                    .min_by(|a, b| (a.1 - v).abs().total_cmp(&(b.1 - v).abs()))
                    .map_or(0, |(i, _)| i)
            })
            .collect();
        idx.extend(snap(domain, k, &x[k..], |c| {
            let y: Vec<f64> = t
                .iter()
                .copied()
                .chain(c.iter().enumerate().map(|(j, &i)| domain.nodes(k + j)[i]))
                .collect();
            with_workspace(|ws| problem.eval(&y, ws, None).cost)
        }));
        if !out.contains(&idx) {
            out.push(idx);
        }
    }
    Ok(out)
}
