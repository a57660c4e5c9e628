//! Evaluation helpers of the IK pipeline: reachability of a task box, the test targets of
//! Table 4.1's protocol, and the multistart baseline (an independent numerical IK from many
//! starts). Re-exported from [`super::pipeline`].

use super::fk::FkWorkspace;
use super::ik::IkProblem;
use super::pipeline::ik_local_params;
use crate::error::{Error, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Fraction of `samples` random configurations whose tip lies in the box.
pub fn reachable_fraction(
    problem: &IkProblem,
    task_box: &[(f64, f64)],
    samples: usize,
    seed: u64,
) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (lo, hi) = problem.robot.limits();
    let kin = problem.kinematics();
    let mut q = vec![0.0; lo.len()];
    let mut inside = 0;
    for _ in 0..samples {
        for (j, qj) in q.iter_mut().enumerate() {
            *qj = rng.random_range(lo[j]..=hi[j]);
        }
        let p = kin.tip(&q).p;
        if task_box
            .iter()
            .enumerate()
            .all(|(i, &(a, b))| (a..=b).contains(&p[i]))
        {
            inside += 1;
        }
    }
    inside as f64 / samples.max(1) as f64
}

/// Clearance from the scene of the test targets of 3-D robots (m).
pub const TARGET_CLEARANCE: f64 = 0.08;

/// Test targets, `count` of them from at most `max_tries` draws, seeded:
/// - planar arms (the authors' notebook): tips of random configurations in the task box
///   whose obstacle cost is zero, so that each has a collision-free solution;
/// - 3-D robots (Table 4.1: "sufficiently away from the surface of the obstacles but not
///   guaranteed to be feasible"): uniform points of the task box at least
///   [`TARGET_CLEARANCE`] from every obstacle.
///
/// # Errors
/// [`Error::Robot`] when fewer than `count` were found.
pub fn test_targets(
    problem: &IkProblem,
    task_box: &[(f64, f64)],
    count: usize,
    seed: u64,
    max_tries: usize,
) -> Result<Vec<Vec<f64>>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (lo, hi) = problem.robot.limits();
    let k = problem.task_dims();
    let mut ws = FkWorkspace::default();
    let mut x = vec![0.0; problem.ndim()];
    tensortrain::memory::check("count", tensortrain::memory::bytes(&[count, k + 3, 8]))?;
    let mut out = Vec::with_capacity(count);
    let in_box = |p: &[f64]| {
        task_box
            .iter()
            .enumerate()
            .all(|(i, &(a, b))| (a..=b).contains(&p[i]))
    };
    for _ in 0..max_tries {
        if out.len() == count {
            break;
        }
        if problem.robot.planar {
            for j in 0..lo.len() {
                x[k + j] = rng.random_range(lo[j]..=hi[j]);
            }
            let tip = problem.kinematics().tip(&x[k..]).p;
            if !in_box(&tip) {
                continue;
            }
            x[..k].copy_from_slice(&tip[..k]);
            if problem.eval(&x, &mut ws, None).obstacle == 0.0 {
                out.push(tip[..k].to_vec());
            }
        } else {
            let t: Vec<f64> = task_box
                .iter()
                .map(|&(a, b)| rng.random_range(a..=b))
                .collect();
            let p = [t[0], t[1], t.get(2).copied().unwrap_or(0.0)];
            if problem.scene.distance(&p).0 >= TARGET_CLEARANCE {
                out.push(t);
            }
        }
    }
    if out.len() < count {
        return Err(Error::robot(format!(
            "found only {} test targets in the task box {} from {max_tries} draws (wanted \
             {count}): the box may be mostly blocked or out of reach",
            out.len(),
            fmt_box(task_box)
        )));
    }
    Ok(out)
}

/// `[x0, x1] x [y0, y1] ...`.
pub fn fmt_box(b: &[(f64, f64)]) -> String {
    b.iter()
        .map(|(lo, hi)| format!("[{lo}, {hi}]"))
        .collect::<Vec<_>>()
        .join(" x ")
}

/// Numerical IK without a model: the local solver from `starts` uniform random
/// configurations (seeded), refining the smoothed cost with the target frozen as the queries
/// do; the converged ones (exact cost at most `tol`) merged into distinct solutions (no two closer than `radius` rad in every
/// joint, max-norm), sorted by cost. The independent reference for what a TTGO query should
/// find (all the solution branches of a 6-joint arm, for instance).
///
/// # Errors
/// A target of the wrong length; the solver's errors.
pub fn multistart(
    problem: &IkProblem,
    target: &[f64],
    starts: usize,
    seed: u64,
    tol: f64,
    radius: f64,
) -> Result<Vec<(Vec<f64>, f64)>> {
    use tensortrain::ttgo::local::minimize_many;
    let k = problem.task_dims();
    if target.len() != k {
        return Err(Error::shape(format!(
            "the target needs {k} coordinates, got {}",
            target.len()
        )));
    }
    let (lo, hi) = problem.robot.limits();
    let mut lower = target.to_vec();
    lower.extend(&lo);
    let mut upper = target.to_vec();
    upper.extend(&hi);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x0 = Vec::with_capacity(starts * problem.ndim());
    for _ in 0..starts {
        x0.extend_from_slice(target);
        for j in 0..lo.len() {
            x0.push(rng.random_range(lo[j]..=hi[j]));
        }
    }
    let params = ik_local_params();
    let reports = minimize_many(problem, &x0, &lower, &upper, &params)?;
    // The solver minimized the smoothed cost (`Objective for IkProblem`); the solutions are
    // kept and sorted by the exact one.
    let mut found: Vec<(Vec<f64>, f64)> = reports
        .into_iter()
        .map(|r| {
            let c = super::ik::with_workspace(|ws| problem.eval(&r.x, ws, None).cost);
            (r.x[k..].to_vec(), c)
        })
        .filter(|(_, c)| *c <= tol)
        .collect();
    found.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut distinct: Vec<(Vec<f64>, f64)> = Vec::new();
    for (q, c) in found {
        let near = distinct
            .iter()
            .any(|(p, _)| p.iter().zip(&q).all(|(a, b)| (a - b).abs() <= radius));
        if !near {
            distinct.push((q, c));
        }
    }
    Ok(distinct)
}
