//! Least-squares regression by ALS ([`regress`]; the method is in the module docs of
//! [`crate::fit`]).

use super::cache::{cache_bytes, AutoStage, Cache, LocalSolve, LocalSolver};
use super::local::{move_left, move_right, rank_caps, BatchWs, Featurizer};
use super::{
    at_cap, check_enough, check_memory, check_points, groups, grow, initial_cores,
    orthogonalize_to_first, ranks_of, split, stop, FitObserver, FitParams, FitReport, FitStop,
    SweepRecord,
};
use crate::domain::Domain;
use crate::error::{Error, Result};
use crate::memory;
use crate::tt::Core;
use crate::TtFunction;
use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::linalg::solvers::Solve;
use faer::{Accum, Mat, MatMut, MatRef, Par, Side};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::ops::ControlFlow;
use std::time::Instant;

/// `A^T A` (column-major `P x P`, lower triangle only) and `A^T y` of core `k` over `rows`.
fn normal_equations(
    feat: &Featurizer,
    cores: &[Core],
    k: usize,
    x: &[f64],
    y: &[f64],
    rows: &[usize],
    batch: usize,
) -> (Vec<f64>, Vec<f64>) {
    let c = &cores[k];
    let p = c.r0 * c.n * c.r1;
    let partial = |g: &[usize]| {
        let mut ws = BatchWs::default();
        let mut gram = vec![0.0; p * p];
        let mut rhs = vec![0.0; p];
        let mut yb = Vec::with_capacity(batch);
        for b in g.chunks(batch) {
            ws.load(feat, x, b);
            ws.design(cores, k);
            let m = b.len();
            let a = MatRef::from_column_major_slice(&ws.a[..m * p], m, p);
            // The lower triangle only (the Cholesky solve reads no more): half the flops.
            triangular::matmul(
                MatMut::from_column_major_slice_mut(&mut gram, p, p),
                BlockStructure::TriangularLower,
                Accum::Add,
                a.transpose(),
                BlockStructure::Rectangular,
                a,
                BlockStructure::Rectangular,
                1.0,
                Par::Seq,
            );
            yb.clear();
            yb.extend(b.iter().map(|&r| y[r]));
            let yv = MatRef::from_column_major_slice(&yb, m, 1);
            matmul(
                MatMut::from_column_major_slice_mut(&mut rhs, p, 1),
                Accum::Add,
                a.transpose(),
                yv,
                1.0,
                Par::Seq,
            );
        }
        (gram, rhs)
    };
    let gs = groups(rows, batch);
    let mut gram = vec![0.0; p * p];
    let mut rhs = vec![0.0; p];
    // Waves of as many groups as threads; partial sums are added in group order, so the
    // result does not depend on the thread count.
    let wave = rayon::current_num_threads().max(1);
    for w in gs.chunks(wave) {
        let parts: Vec<(Vec<f64>, Vec<f64>)> = w.par_iter().map(|g| partial(g)).collect();
        for (pg, pr) in parts {
            for (t, v) in gram.iter_mut().zip(&pg) {
                *t += v;
            }
            for (t, v) in rhs.iter_mut().zip(&pr) {
                *t += v;
            }
        }
    }
    (gram, rhs)
}

/// Solve `(G + lambda I) g = rhs` (`G` given by its lower triangle),
/// `lambda = ridge * mean(diag G)`; if the Cholesky
/// factorization fails (a singular `G` with `ridge = 0`), the ridge grows tenfold from
/// `eps`, at most 12 times.
pub(crate) fn solve_ridge(gram: &[f64], rhs: &[f64], p: usize, ridge: f64) -> Result<Vec<f64>> {
    let mean_diag = (0..p).map(|i| gram[i * p + i]).sum::<f64>() / p as f64;
    let scale = if mean_diag > 0.0 { mean_diag } else { 1.0 };
    let mut rel = ridge;
    for _ in 0..13 {
        let mut m = Mat::<f64>::zeros(p, p);
        for j in 0..p {
            for i in 0..p {
                m[(i, j)] = gram[i + p * j];
            }
            m[(j, j)] += rel * scale;
        }
        if let Ok(llt) = m.llt(Side::Lower) {
            let mut sol = Mat::<f64>::zeros(p, 1);
            for i in 0..p {
                sol[(i, 0)] = rhs[i];
            }
            llt.solve_in_place(sol.as_mut());
            let g: Vec<f64> = (0..p).map(|i| sol[(i, 0)]).collect();
            crate::linalg::clear_avx_upper();
            if g.iter().all(|v| v.is_finite()) {
                return Ok(g);
            }
        }
        rel = if rel == 0.0 { f64::EPSILON } else { rel * 10.0 };
    }
    Err(Error::Linalg(format!(
        "the {p} x {p} normal equations stay singular with a ridge of {rel:e}; the data may \
         not determine the model (too few distinct samples per axis)"
    )))
}

/// Largest target magnitude a regression takes: its square summed over 10^7 rows stays
/// far below `f64::MAX`.
pub const MAX_TARGET: f64 = 1e150;

/// Relative RMSE of the cores on `rows` (absolute when the targets there are all 0).
fn rel_rmse(
    feat: &Featurizer,
    cores: &[Core],
    x: &[f64],
    y: &[f64],
    rows: &[usize],
    batch: usize,
) -> f64 {
    let gs = groups(rows, batch);
    let sums: Vec<(f64, f64)> = gs
        .par_iter()
        .map(|g| {
            let mut ws = BatchWs::default();
            let mut out = vec![0.0; batch];
            let (mut e, mut t) = (0.0, 0.0);
            for b in g.chunks(batch) {
                ws.load(feat, x, b);
                ws.values(cores, &mut out);
                for (s, &r) in b.iter().enumerate() {
                    e += (out[s] - y[r]).powi(2);
                    t += y[r] * y[r];
                }
            }
            (e, t)
        })
        .collect();
    let sums = sums
        .iter()
        .fold((0.0, 0.0), |acc, v| (acc.0 + v.0, acc.1 + v.1));
    relative(sums, rows.len())
}

/// Relative RMSE `sqrt(e / t)` from `(sum (F - y)^2, sum y^2)` over `rows` rows (absolute
/// RMSE when the targets are all 0).
fn relative((e, t): (f64, f64), rows: usize) -> f64 {
    if t > 0.0 {
        (e / t).sqrt()
    } else {
        (e / rows.max(1) as f64).sqrt()
    }
}

/// Least-squares TT regression of `y` on the points `x` (row-major `N x d`) over `domain`,
/// by ALS with rank growth and early stopping (see the module docs).
///
/// # Errors
/// [`Error::InvalidParam`]: parameters out of range; no samples, or a non-finite value
/// or a target beyond [`MAX_TARGET`] (`data`, naming row and column); too few training samples for the largest core
/// (`samples`, naming the minimum). [`Error::Shape`] for `x`/`y` lengths that disagree
/// with `domain`; [`Error::OutOfDomain`] for a point outside the domain (naming the row);
/// [`Error::TooLarge`] when the local problems exceed the memory limit;
/// [`Error::Linalg`] if a local problem stays singular.
pub fn regress(
    domain: &Domain,
    x: &[f64],
    y: &[f64],
    params: &FitParams,
) -> Result<(TtFunction, FitReport)> {
    regress_observed(domain, x, y, params, None)
}

/// [`regress`] with an observer called after every sweep.
///
/// # Errors
/// As [`regress`].
pub fn regress_observed(
    domain: &Domain,
    x: &[f64],
    y: &[f64],
    params: &FitParams,
    observer: Option<FitObserver<'_>>,
) -> Result<(TtFunction, FitReport)> {
    regress_with(domain, x, y, params, observer, true)
}

/// [`regress_observed`], with the interface cache allowed (when it fits in memory) or not
/// (the per-batch path, for tests that compare the two).
pub(crate) fn regress_with(
    domain: &Domain,
    x: &[f64],
    y: &[f64],
    params: &FitParams,
    mut observer: Option<FitObserver<'_>>,
    allow_cache: bool,
) -> Result<(TtFunction, FitReport)> {
    let start = Instant::now();
    params.validate()?;
    if params.smoothness > 0.0 {
        return Err(Error::param(
            "smoothness",
            "the roughness penalty applies to density fits only; use ridge for a regression",
        ));
    }
    let n = check_points(domain, x)?;
    if y.len() != n {
        return Err(Error::shape(format!(
            "{n} samples but {} targets; give one target per sample",
            y.len()
        )));
    }
    if let Some(r) = y.iter().position(|v| !v.is_finite()) {
        return Err(Error::param(
            "data",
            format!("the target of row {r} is {}; remove or impute it", y[r]),
        ));
    }
    // Squared errors and targets are summed over up to 10^7 rows in f64.
    if let Some(r) = y.iter().position(|v| v.abs() > MAX_TARGET) {
        return Err(Error::param(
            "data",
            format!(
                "the target of row {r} is {:e}; targets beyond {MAX_TARGET:e} in magnitude \
                 overflow the squared errors: rescale the targets (the model scales with them)",
                y[r]
            ),
        ));
    }
    let modes = domain.modes();
    let (train, val) = split(n, params.validation, params.seed);
    check_enough(&modes, params, n, train.len())?;
    check_memory(&modes, params)?;
    let val_rows: &[usize] = if val.is_empty() { &train } else { &val };
    let feat = Featurizer::new(domain, vec![None; domain.ndim()]);
    let caps = rank_caps(&modes, params.max_rank);
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let mut cores = initial_cores(domain, params, &mut rng)?;
    orthogonalize_to_first(&mut cores);
    let d = cores.len();
    let mut history = Vec::new();
    let (mut losses, mut grown) = (Vec::new(), Vec::new());
    let mut best: Option<(f64, f64, Vec<Core>)> = None;
    // The interface cache (cache.rs) when it fits in half the memory limit; otherwise the
    // interfaces are recomputed per mini-batch (memory O(batch P + P^2)).
    let cached = allow_cache && cache_bytes(n, &caps, &modes) <= memory::limit() / 2;
    let mut cache = cached.then(|| Cache::new(&feat, x, y, &train, &val, &cores));
    let mut local_iterations = 0;
    // Auto's stage: CG solves may end early until the fit would stop at its largest ranks.
    let mut stage = AutoStage::Early;
    let solve = |cores: &mut Vec<Core>,
                 k: usize,
                 cache: &mut Option<Cache>,
                 stage: AutoStage|
     -> Result<usize> {
        let c = &cores[k];
        let p = c.r0 * c.n * c.r1;
        if let Some(cache) = cache {
            let solver = params.solver.pick(p, train.len(), stage);
            return cache.solve(cores, k, solver, params.ridge);
        }
        let (gram, rhs) = normal_equations(&feat, cores, k, x, y, &train, params.batch);
        let g = solve_ridge(&gram, &rhs, p, params.ridge)?;
        cores[k].data.copy_from_slice(&g);
        Ok(0)
    };
    // Whether the local problem of a core is solved by CG (the push that makes it the
    // centre then computes its statistics in the same pass).
    let uses_cg = |c: &Core, stage: AutoStage| {
        matches!(
            params.solver.pick(c.r0 * c.n * c.r1, train.len(), stage),
            LocalSolve::Cg { .. }
        )
    };
    let stop = loop {
        // One sweep: cores 0..d-1 left to right, then back to 1 (the centre ends at 0).
        for k in 0..d {
            local_iterations += solve(&mut cores, k, &mut cache, stage)?;
            if k + 1 < d {
                let rfac = move_right(&mut cores, k);
                if let Some(c) = cache.as_mut() {
                    c.push_left(&cores, k, &rfac, uses_cg(&cores[k + 1], stage));
                }
            }
        }
        for k in (1..d).rev() {
            if k + 1 < d {
                local_iterations += solve(&mut cores, k, &mut cache, stage)?;
            }
            let rfac = move_left(&mut cores, k);
            if let Some(c) = cache.as_mut() {
                c.push_right(&cores, k, &rfac, uses_cg(&cores[k - 1], stage));
            }
        }
        if d > 1 {
            local_iterations += solve(&mut cores, 0, &mut cache, stage)?;
        }
        let (tr, va) = if let Some(c) = cache.as_mut() {
            c.refresh_values(&cores, 0);
            let tr = relative(c.sums(false), train.len());
            let va = if val.is_empty() {
                tr
            } else {
                relative(c.sums(true), val.len())
            };
            (tr, va)
        } else {
            let tr = rel_rmse(&feat, &cores, x, y, &train, params.batch);
            let va = if val.is_empty() {
                tr
            } else {
                rel_rmse(&feat, &cores, x, y, val_rows, params.batch)
            };
            (tr, va)
        };
        let rec = SweepRecord {
            sweep: history.len() + 1,
            ranks: ranks_of(&cores),
            train: tr,
            validation: va,
            seconds: start.elapsed().as_secs_f64(),
        };
        if best.as_ref().is_none_or(|b| va < b.0) {
            best = Some((va, tr, cores.clone()));
        }
        losses.push(va);
        let flow = observer
            .as_mut()
            .map_or(ControlFlow::Continue(()), |o| o(&rec));
        history.push(rec);
        let mut decision = stop::decide(
            &losses,
            &grown,
            at_cap(&cores, &caps),
            va <= params.tolerance,
            params,
        );
        // A fit stops only at full CG accuracy: the first stall at the largest ranks ends
        // Auto's early stage instead (where a local problem of this sweep was solved by CG;
        // without the cache every local problem is solved exactly).
        if decision == stop::Decision::Stop(FitStop::NoImprovement)
            && params.solver == LocalSolver::Auto
            && stage == AutoStage::Early
            && cache.is_some()
            && cores.iter().any(|c| uses_cg(c, stage))
        {
            stage = AutoStage::Full;
            decision = stop::Decision::Continue;
        }
        if flow.is_break() {
            break FitStop::Observer;
        }
        match decision {
            stop::Decision::Stop(s) => break s,
            stop::Decision::Grow => {
                let g = grow(&mut cores, &caps, &mut rng);
                if g {
                    if let Some(c) = cache.as_mut() {
                        c.rebuild(&cores);
                    }
                }
                grown.push(g);
            }
            stop::Decision::Continue => grown.push(false),
        }
    };
    let (va, tr, cores) = best.expect("at least one sweep ran");
    let counts = [train.len(), val.len()];
    let kind = "regression";
    super::finish(
        cores,
        domain,
        kind,
        stop,
        [tr, va],
        counts,
        history,
        local_iterations,
        start,
    )
}
