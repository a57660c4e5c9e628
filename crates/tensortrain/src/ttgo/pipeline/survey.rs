//! The survey that starts every build: the cost at uniform random points, the best of them
//! polished by the local solver. It gives the cross its first pivots and validation points
//! in the region that matters, and the transform its scale (the cost's observed range, so
//! that `beta` follows the cost instead of being a fixed 1) and its sign (a cost that takes
//! negative values must not go through `exp(-beta C^2)`, which peaks where `C = 0`).

use super::BuildParams;
use crate::domain::{Axis, Domain, Interp};
use crate::error::Result;
use crate::func::BatchFn;
use crate::ttgo::local::{minimize_box, FiniteDiff, LocalParams};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Evaluation budget of each local run of the pivot seeding.
const SEED_LOCAL_EVALS: usize = 20_000;
/// Iteration cap of each local run of the pivot seeding.
const SEED_LOCAL_ITERS: usize = 200;
/// Validation points added around each seed pivot.
const SEED_VALIDATION: usize = 64;
/// Random points drawn for the cost's statistics when seeding is off.
pub(super) const MIN_SURVEY_SAMPLES: usize = 256;

/// What the survey saw.
#[derive(Clone, Debug, Default)]
pub(super) struct Survey {
    /// Grid multi-indices of the polished seeds (distinct).
    pub pivots: Vec<Vec<usize>>,
    /// Validation points around the seeds.
    pub extra_validation: Vec<Vec<usize>>,
    /// Cost evaluations spent.
    pub evals: usize,
    /// Lowest finite cost seen (random points and polished seeds).
    pub min_cost: f64,
    /// Median of the finite costs at the random points.
    pub median_cost: f64,
    /// Number of random points with a finite cost.
    pub finite: usize,
}

/// Run the survey (see [`BuildParams::seed_starts`]).
pub(super) fn survey(cost: &dyn BatchFn, domain: &Domain, params: &BuildParams) -> Result<Survey> {
    let d = domain.ndim();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(params.cross.seed ^ 0x5eed_5eed);
    let seeding = params.seed_starts > 0 && params.seed_samples > 0;
    let n = if seeding {
        params.seed_samples
    } else {
        MIN_SURVEY_SAMPLES
    };
    let mut x = Vec::with_capacity(n * d);
    for _ in 0..n {
        for k in 0..d {
            let nodes = domain.nodes(k);
            let v = match domain.axis(k) {
                Axis::Discrete(_) | Axis::Points(_) => nodes[rng.random_range(0..nodes.len())],
                a => {
                    let (lo, hi) = a.bounds();
                    rng.random_range(lo..=hi)
                }
            };
            x.push(v);
        }
    }
    let mut c = vec![0.0; n];
    cost.eval_points(&x, &mut c)?;
    let mut order: Vec<usize> = (0..n).filter(|&i| c[i].is_finite()).collect();
    order.sort_by(|&a, &b| c[a].total_cmp(&c[b]).then(a.cmp(&b)));
    let finite = order.len();
    let mut out = Survey {
        evals: n,
        min_cost: order.first().map_or(f64::NAN, |&i| c[i]),
        median_cost: if finite == 0 {
            f64::NAN
        } else {
            c[order[finite / 2]]
        },
        finite,
        ..Survey::default()
    };
    if !seeding {
        return Ok(out);
    }
    order.truncate(params.seed_starts);
    let evals = AtomicUsize::new(n);
    let polished: Vec<(Vec<usize>, f64)> = order
        .par_iter()
        .map(|&i| {
            let (idx, value, _) = polish(cost, domain, &x[i * d..(i + 1) * d], c[i], &evals);
            (idx, value)
        })
        .collect();
    for (p, v) in polished {
        out.min_cost = out.min_cost.min(v);
        if !out.pivots.contains(&p) {
            out.pivots.push(p);
        }
    }
    // Validation points around the seeds: each seed with a few coordinates moved by up to a
    // tenth of their axis, so that the validation error sees the high-density region.
    let modes = domain.modes();
    out.extra_validation = Vec::with_capacity(out.pivots.len() * (SEED_VALIDATION + 1));
    for p in &out.pivots {
        out.extra_validation.push(p.clone());
        for _ in 0..SEED_VALIDATION {
            let mut q = p.clone();
            let moves = rng.random_range(1..=(d / 4).max(1));
            for _ in 0..moves {
                let k = rng.random_range(0..d);
                let reach = (modes[k] / 10).max(1) as i64;
                let v = q[k] as i64 + rng.random_range(-reach..=reach);
                q[k] = v.clamp(0, modes[k] as i64 - 1) as usize;
            }
            out.extra_validation.push(q);
        }
    }
    out.evals = evals.into_inner();
    Ok(out)
}

/// Polish `x0` (cost `c0`) by the local solver on the cost with finite differences, every
/// continuous variable free inside the domain's box and discrete ones fixed: the nearest grid
/// multi-index, the cost and the point reached (`x0` itself if the solver does not improve
/// on it). Counts the cost's evaluations in `evals`.
pub(super) fn polish(
    cost: &dyn BatchFn,
    domain: &Domain,
    x0: &[f64],
    c0: f64,
    evals: &AtomicUsize,
) -> (Vec<usize>, f64, Vec<f64>) {
    let d = domain.ndim();
    let point = |y: &[f64]| {
        evals.fetch_add(1, Ordering::Relaxed);
        let mut v = [0.0];
        match cost.eval_points(y, &mut v) {
            Ok(()) if v[0].is_finite() => v[0],
            _ => f64::INFINITY,
        }
    };
    let mut lo: Vec<f64> = (0..d).map(|k| domain.axis(k).bounds().0).collect();
    let mut hi: Vec<f64> = (0..d).map(|k| domain.axis(k).bounds().1).collect();
    for k in 0..d {
        if matches!(domain.axis(k), Axis::Discrete(_) | Axis::Points(_)) {
            // Discrete coordinates are not polished.
            lo[k] = x0[k];
            hi[k] = x0[k];
        }
    }
    let mut x = x0.to_vec();
    let mut value = c0;
    // No gradient tolerance: its absolute scale would stop the solver at once on a cost whose
    // values are tiny where it starts (the far tail of a narrow well); the relative decrease
    // test and the budget end the run instead.
    let local = LocalParams::default()
        .grad_tol(0.0)
        .max_iters(SEED_LOCAL_ITERS)
        .max_evals(SEED_LOCAL_EVALS);
    if let Ok(obj) = FiniteDiff::new(d, &point).with_bounds(&lo, &hi) {
        if let Ok(r) = minimize_box(&obj, x0, &lo, &hi, &local) {
            if r.value.is_finite() && r.value <= value {
                x = r.x;
                value = r.value;
            }
        }
    }
    (nearest_idx(domain, &x), value, x)
}

/// The multi-index of the grid node nearest to `x` on every axis (the stencil of
/// [`Interp::Nearest`]; `x` is inside the domain, the local solver keeps it there).
pub(super) fn nearest_idx(domain: &Domain, x: &[f64]) -> Vec<usize> {
    (0..domain.ndim())
        .map(|k| {
            let st =
                crate::domain::axis_stencil(domain.axis(k), domain.nodes(k), x[k], Interp::Nearest);
            let i = st.pairs().next().map_or(0, |(i, _)| i);
            i
        })
        .collect()
}
