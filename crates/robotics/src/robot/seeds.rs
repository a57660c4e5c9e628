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
use crate::error::Result;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use tensortrain::domain::Domain;

/// Largest exact cost of a numerical-IK solution kept as a seed (Table 4.1's success
/// threshold).
pub const SEED_MAX_COST: f64 = 0.25;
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
    let n = q.len();
    // The cell of each joint: nodes lo[j] and lo[j] + 1 around q[j].
    let lo: Vec<usize> = (0..n)
        .map(|j| {
            let nodes = domain.nodes(k + j);
            nodes
                .partition_point(|&v| v <= q[j])
                .clamp(1, nodes.len() - 1)
                - 1
        })
        .collect();
    let cost = |idx: &[usize]| -> f64 {
        let x: Vec<f64> = t
            .iter()
            .copied()
            .chain(idx.iter().enumerate().map(|(j, &i)| domain.nodes(k + j)[i]))
            .collect();
        with_workspace(|ws| problem.eval(&x, ws, None).cost)
    };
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
        // Coordinate by coordinate: each joint to the better of its two nodes.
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
