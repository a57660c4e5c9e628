//! Timing of the ergodic controllers for thesis Table 3.1: pre-processing (cross +
//! coefficients + weights) and time per control step, with and without TT.

use super::basis::Basis;
use super::coeffs::{fourier_coefficients, CoefficientParams};
use super::controller::{ErgodicController, ParamCounts};
use super::naive::NaiveController;
use super::params::ErgodicParams;
use crate::Result;
use std::time::Instant;
use tensortrain::gmm::Gmm;

/// Variance of the isotropic components in Table 3.1.
pub const TABLE_VARIANCE: f64 = 0.005;
/// Largest `K^d` for which [`bench_dim`] times the naive controller.
pub const NAIVE_LIMIT: usize = 1_000_000;

/// What to time.
#[derive(Clone, Debug)]
pub struct BenchSpec {
    /// Dimension.
    pub dim: usize,
    /// Basis functions per axis.
    pub basis: usize,
    /// Isotropic components of variance [`TABLE_VARIANCE`], means uniform in `[0.2, 0.8]^d`.
    pub components: usize,
    /// Seed of the mixture.
    pub seed: u64,
    /// Timed TT steps (after as many warm-up steps).
    pub steps: usize,
    /// Timed naive steps (if `K^d <= NAIVE_LIMIT`; 0 to skip).
    pub naive_steps: usize,
    /// Controller parameters.
    pub params: ErgodicParams,
}

/// One row of Table 3.1.
#[derive(Clone, Debug)]
pub struct BenchRecord {
    /// Dimension.
    pub dim: usize,
    /// Median seconds per TT control step.
    pub step_seconds: f64,
    /// Mean seconds per TT control step (roundings included).
    pub step_mean_seconds: f64,
    /// Seconds of pre-processing: cross + coefficients + weights + controller set-up.
    pub preprocess_seconds: f64,
    /// Seconds of the cross and coefficient contraction alone.
    pub coefficients_seconds: f64,
    /// Parameter counts of the TT tensors.
    pub parameters: ParamCounts,
    /// Ranks of the coefficient TT.
    pub coefficient_ranks: Vec<usize>,
    /// Ranks of the weights TT.
    pub weight_ranks: Vec<usize>,
    /// Density evaluations of the cross.
    pub evals: usize,
    /// Validation error of the cross.
    pub cross_error: f64,
    /// Entries of each dense tensor without TT (`K^d`).
    pub dense_parameters: f64,
    /// Median seconds per naive step, when timed.
    pub naive_step_seconds: Option<f64>,
    /// Ergodic metric after the timed steps.
    pub metric: f64,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Time the TT controller (and the naive one where it fits) on a Table 3.1 mixture.
///
/// # Errors
/// Parameter, cross and controller errors.
pub fn bench_dim(spec: &BenchSpec) -> Result<BenchRecord> {
    let d = spec.dim;
    let gmm = Gmm::random_reference(d, spec.components, TABLE_VARIANCE, (0.2, 0.8), spec.seed)?;
    let basis = Basis::cube(d, 0.0, 1.0, spec.basis)?;
    let t0 = Instant::now();
    let mut cp = CoefficientParams::for_basis(spec.basis);
    // Table 3.1 approximates every TT to 1e-2; 1e-3 here.
    cp.cross = cp.cross.tolerance(1e-3).seed(spec.seed);
    // Start the cross at the grid nodes nearest to the component means: in high dimension a
    // narrow component is a needle that random validation points rarely hit.
    let dom = super::coeffs::quadrature_domain(&basis, cp.nodes)?;
    cp.cross.init_pivots = gmm
        .components()
        .iter()
        .map(|c| {
            (0..d)
                .map(|i| {
                    let nodes = dom.axis(i).nodes();
                    let m = c.mean()[i];
                    (0..nodes.len())
                        .min_by(|&a, &b| (nodes[a] - m).abs().total_cmp(&(nodes[b] - m).abs()))
                        .unwrap_or(0)
                })
                .collect()
        })
        .collect();
    cp.round_tol = 1e-3;
    let (coeffs, rep) = fourier_coefficients(&gmm, &basis, &cp)?;
    let coefficients_seconds = t0.elapsed().as_secs_f64();
    let mut ctl = ErgodicController::new(&coeffs, &spec.params)?;
    let preprocess_seconds = t0.elapsed().as_secs_f64();
    let mut x = vec![0.5; spec.params.state_len(d)];
    x[d..].iter_mut().for_each(|v| *v = 0.0);
    let mut u = vec![0.0; d];
    for _ in 0..spec.steps {
        ctl.step(&x, &mut u)?;
        ctl.advance(&mut x, &u);
    }
    let mut times = Vec::with_capacity(spec.steps);
    let all = Instant::now();
    for _ in 0..spec.steps {
        let t = Instant::now();
        ctl.step(&x, &mut u)?;
        times.push(t.elapsed().as_secs_f64());
        ctl.advance(&mut x, &u);
    }
    let step_mean_seconds = all.elapsed().as_secs_f64() / spec.steps.max(1) as f64;
    let step_seconds = median(&mut times);
    let dense = (spec.basis as f64).powi(d as i32);
    let naive_step_seconds = if spec.naive_steps > 0 && dense <= NAIVE_LIMIT as f64 {
        let mut naive = NaiveController::from_coefficients(&coeffs, &spec.params)?;
        let mut y = vec![0.5; spec.params.state_len(d)];
        y[d..].iter_mut().for_each(|v| *v = 0.0);
        let mut t = Vec::with_capacity(spec.naive_steps);
        for _ in 0..spec.naive_steps {
            let s = Instant::now();
            naive.step(&y, &mut u)?;
            t.push(s.elapsed().as_secs_f64());
            naive.advance(&mut y, &u);
        }
        Some(median(&mut t))
    } else {
        None
    };
    Ok(BenchRecord {
        dim: d,
        step_seconds,
        step_mean_seconds,
        preprocess_seconds,
        coefficients_seconds,
        parameters: ctl.param_counts(),
        coefficient_ranks: ctl.coefficients().ranks().to_vec(),
        weight_ranks: ctl.weights().ranks().to_vec(),
        evals: rep.evals,
        cross_error: rep.validation_error,
        dense_parameters: dense,
        naive_step_seconds,
        metric: ctl.metric(),
    })
}
