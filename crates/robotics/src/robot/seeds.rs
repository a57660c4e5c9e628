//! Solution seeds for the IK and planning crosses: numerical IK (and, for plans, refined
//! plans) at task-grid nodes spread over the task box, snapped to the grid, as starting
//! pivots and validation points ([`seed_ik_cross`], [`seed_plan_cross`]).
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
use tensortrain::cross::CrossParams;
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

/// Validation points added around each IK seed (the seed itself and this many neighbours,
/// one or two joints moved by one node).
pub const IK_SEED_NEIGHBOURS: usize = 8;

/// Seed the IK cross `cross` over `domain` with [`solution_seeds`] at `count` task-grid
/// nodes ([`SEED_STARTS`] starts each, the cross's seed), each with [`IK_SEED_NEIGHBOURS`]
/// validation neighbours; returns the build report's note.
///
/// # Errors
/// As [`solution_seeds`].
pub fn seed_ik_cross(
    problem: &IkProblem,
    domain: &Domain,
    count: usize,
    cross: &mut CrossParams,
) -> Result<String> {
    let t0 = std::time::Instant::now();
    let (found, solved) = counted_solution_seeds(problem, domain, count, SEED_STARTS, cross.seed)?;
    let n = found.len();
    add_to_cross(
        cross,
        found,
        domain,
        problem.task_dims(),
        IK_SEED_NEIGHBOURS,
    );
    Ok(format!(
        "solution seeds: {n} distinct from numerical IK at {count} task-grid nodes ({:.1} s){}",
        t0.elapsed().as_secs_f64(),
        unsolved_note(count, solved)
    ))
}

/// What the seed search says of the task box when some of its nodes had no solution: the
/// share it found none for (out of reach, or every solution in collision), so that a user
/// whose box is partly out of reach learns it from the build.
fn unsolved_note(count: usize, solved: usize) -> String {
    if solved >= count || count == 0 {
        return String::new();
    }
    let pct = 100.0 * (count - solved) as f64 / count as f64;
    format!(
        "; {} of the {count} nodes ({pct:.0}%) have no solution of cost <= {SEED_MAX_COST} \
         from {SEED_STARTS} starts: out of reach, in collision, or hard to reach{}",
        count - solved,
        if pct > 50.0 {
            " (most of the task box: check it; queries there return the best \
             configurations found, with their costs)"
        } else {
            ""
        }
    )
}

/// Seed a plan model's cross `cross` over `domain` with [`plan_seeds`] at `count`
/// task-grid nodes (the cross's seed; no validation neighbours); returns the build
/// report's note.
///
/// # Errors
/// As [`plan_seeds`].
pub fn seed_plan_cross(
    problem: &PlanProblem,
    domain: &Domain,
    count: usize,
    cross: &mut CrossParams,
) -> Result<String> {
    let t0 = std::time::Instant::now();
    let found = plan_seeds(problem, domain, count, cross.seed)?;
    let n = found.len();
    add_to_cross(cross, found, domain, problem.task_dims(), 0);
    Ok(format!(
        "plan seeds: {n} distinct from numerical IK and refined plans at {count} task-grid \
         nodes ({:.1} s)",
        t0.elapsed().as_secs_f64()
    ))
}

/// Add `seeds` to the cross's starting pivots and validation points, each with
/// `neighbours` more validation points (one or two of the axes from `first` on moved by
/// one node, drawn from the cross's seed).
fn add_to_cross(
    cross: &mut CrossParams,
    seeds: Vec<Vec<usize>>,
    domain: &Domain,
    first: usize,
    neighbours: usize,
) {
    let modes = domain.modes();
    let d = modes.len();
    let mut rng = ChaCha8Rng::seed_from_u64(cross.seed ^ 0x05ee_d7a1);
    for p in seeds {
        for _ in 0..neighbours {
            let mut q = p.clone();
            for _ in 0..rng.random_range(1..=2) {
                let j = rng.random_range(first..d);
                q[j] = if rng.random_bool(0.5) {
                    q[j].saturating_sub(1)
                } else {
                    (q[j] + 1).min(modes[j] - 1)
                };
            }
            cross.extra_validation.push(q);
        }
        cross.extra_validation.push(p.clone());
        if !cross.init_pivots.contains(&p) {
            cross.init_pivots.push(p);
        }
    }
}

/// `count` random task-grid multi-indices over the first `k` axes of `domain`.
fn random_task_nodes(
    domain: &Domain,
    k: usize,
    count: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<Vec<usize>> {
    let modes = domain.modes();
    (0..count)
        .map(|_| (0..k).map(|j| rng.random_range(0..modes[j])).collect())
        .collect()
}

/// The point `prefix` followed by the nodes `idx` of the axes from `prefix.len()` on.
pub fn grid_point(domain: &Domain, prefix: &[f64], idx: &[usize]) -> Vec<f64> {
    let k = prefix.len();
    prefix
        .iter()
        .copied()
        .chain(idx.iter().enumerate().map(|(j, &i)| domain.nodes(k + j)[i]))
        .collect()
}

/// The distinct seeds of `found`, in order.
fn distinct(found: impl IntoIterator<Item = Vec<usize>>) -> Vec<Vec<usize>> {
    let mut out: Vec<Vec<usize>> = Vec::new();
    for s in found {
        if !out.contains(&s) {
            out.push(s);
        }
    }
    out
}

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
    Ok(counted_solution_seeds(problem, domain, count, starts, seed)?.0)
}

/// [`solution_seeds`] and the number of task-grid nodes that had a solution.
fn counted_solution_seeds(
    problem: &IkProblem,
    domain: &Domain,
    count: usize,
    starts: usize,
    seed: u64,
) -> Result<(Vec<Vec<usize>>, usize)> {
    let k = problem.task_dims();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x005e_ed1c);
    let targets = random_task_nodes(domain, k, count, &mut rng);
    let found: Vec<Option<Vec<usize>>> = targets
        .par_iter()
        .enumerate()
        .map(|(i, ti)| -> Result<Option<Vec<usize>>> {
            let t = grid_point(domain, &[], ti);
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
                idx.extend(snap(domain, k, q, |c| {
                    with_workspace(|ws| problem.eval(&grid_point(domain, &t, c), ws, None).cost)
                }));
                idx
            }))
        })
        .collect::<Result<_>>()?;
    let solved = found.iter().filter(|f| f.is_some()).count();
    Ok((distinct(found.into_iter().flatten()), solved))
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
        let mut best_c = cost(&best);
        for j in 0..n {
            best[j] = lo[j] + 1;
            let c = cost(&best);
            if c >= best_c {
                best[j] = lo[j];
            } else {
                best_c = c;
            }
        }
    }
    best
}

/// Seeds of a plan model's cross over `domain` ([`super::plan::PlanModel::domain`]): for
/// `count` random task-grid nodes, numerical IK ([`SEED_STARTS`] starts) at each target the
/// plan must reach, the weights of every motion at the midpoint of its two ends, the whole
/// plan refined by the local solver with the task fixed (as a query refines), and a plan of
/// exact cost at most [`PLAN_SEED_MAX_COST`] snapped to its grid cell (axis by axis, each
/// to the better of its two nodes). Deterministic for a seed (task nodes in parallel,
/// results in their order).
///
/// # Errors
/// The numerical IK's and the solver's errors.
pub fn plan_seeds(
    problem: &PlanProblem,
    domain: &Domain,
    count: usize,
    seed: u64,
) -> Result<Vec<Vec<usize>>> {
    use tensortrain::ttgo::local::minimize_box;
    let k = problem.task_dims();
    let ik = &problem.ik;
    let kt = ik.task_dims();
    let n = ik.robot.joints.len();
    let kb = problem.primitive.basis();
    let targets = problem.task.targets();
    let d = domain.ndim();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x0917_a45e);
    let tasks = random_task_nodes(domain, k, count, &mut rng);
    let found: Vec<Option<Vec<usize>>> = tasks
        .par_iter()
        .enumerate()
        .map(|(i, ti)| -> Result<Option<Vec<usize>>> {
            let t = grid_point(domain, &[], ti);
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
            if x.len() != d {
                return Ok(None);
            }
            // The task fixed, every other variable within its axis.
            let (lower, upper): (Vec<f64>, Vec<f64>) = (0..d)
                .map(|j| {
                    if j < k {
                        (t[j], t[j])
                    } else {
                        domain.axis(j).bounds()
                    }
                })
                .unzip();
            let x = minimize_box(
                problem,
                &x,
                &lower,
                &upper,
                &super::plan::plan_local_params(),
            )?
            .x;
            if with_workspace(|ws| problem.eval(&x, ws, None).cost) > PLAN_SEED_MAX_COST {
                return Ok(None);
            }
            let mut idx = ti.clone();
            idx.extend(snap(domain, k, &x[k..], |c| {
                with_workspace(|ws| problem.eval(&grid_point(domain, &t, c), ws, None).cost)
            }));
            Ok(Some(idx))
        })
        .collect::<Result<_>>()?;
    Ok(distinct(found.into_iter().flatten()))
}

/// For tests: every seed is a multi-index of `domain` with a cost (`cost` of its grid point)
/// below a quarter of the median cost at `samples` random grid points (drawn from
/// `rng_seed`).
#[cfg(test)]
pub(crate) fn assert_low_cost(
    domain: &Domain,
    seeds: &[Vec<usize>],
    samples: usize,
    rng_seed: u64,
    mut cost: impl FnMut(&[f64]) -> f64,
) {
    let modes = domain.modes();
    let mut rng = ChaCha8Rng::seed_from_u64(rng_seed);
    let mut random: Vec<f64> = (0..samples)
        .map(|_| {
            let idx: Vec<usize> = modes.iter().map(|&n| rng.random_range(0..n)).collect();
            cost(&grid_point(domain, &[], &idx))
        })
        .collect();
    random.sort_by(f64::total_cmp);
    let median = random[samples / 2];
    for s in seeds {
        assert_eq!(s.len(), modes.len());
        assert!(s.iter().zip(&modes).all(|(&i, &n)| i < n));
        let c = cost(&grid_point(domain, &[], s));
        assert!(
            c < median / 4.0,
            "seed {s:?}: cost {c} against the median {median}"
        );
    }
}

#[cfg(test)]
mod note_tests {
    use super::unsolved_note;

    #[test]
    fn the_seed_note_names_the_share_of_the_box_without_a_solution() {
        assert_eq!(unsolved_note(200, 200), "");
        let n = unsolved_note(200, 50);
        assert!(
            n.contains("150 of the 200 nodes (75%)") && n.contains("check it"),
            "{n}"
        );
        let n = unsolved_note(200, 180);
        assert!(
            n.contains("20 of the 200 nodes (10%)") && !n.contains("check it"),
            "{n}"
        );
    }
}
