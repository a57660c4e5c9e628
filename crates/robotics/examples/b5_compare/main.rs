//! Thesis appendix B.5 (figures B.8, B.9): a known Gaussian mixture approximated by TT-cross
//! from evaluations, by mixtures fitted to its samples (EM with `k` components, variational
//! Bayes with `2k`), and by an MLP regression on the same evaluation budget as the cross.
//!
//! `cargo run --release -p tt-robotics --example b5_compare` (the full grid, see
//! `docs/B5.md` for the run time). Writes the table to stdout, `target/b5/results.json`,
//! `target/b5/targets.json` (the targets and test points, for `scripts/b5_peers.py`) and the
//! heat maps `docs/figures/b5_tt_vs_{vb,mlp,em}.{svg,png}` (another folder: `B5_FIGURES`;
//! a sub-grid run should set it, not to overwrite the full grid's). `B5_REPLOT=PATH` redraws the
//! heat maps of an earlier run from its `results.json` and runs nothing else.
//!
//! # Targets
//!
//! For each `d` in `B5_DIMS` (default `2,4,8,16,32`), `k` in `B5_KS` (`2,4,8`) and seed
//! `0..B5_SEEDS` (3): `k` components of weight `1/k`, means uniform in `[-0.4, 0.4]^d`,
//! covariances `Q diag(s^2) Q^T` with `Q` a random rotation (Gram-Schmidt of a Gaussian
//! matrix) and axis standard deviations `s_j = sigma exp(u_j - mean(u))`,
//! `u_j ~ U(-ln(a) / 2, ln(a) / 2)`, `sigma = 0.1`, `a = B5_ANISO` (1.5): every component
//! has the same volume (`det Sigma = sigma^(2d)`, geometric-mean standard deviation 0.1) and
//! principal axes up to about `a` times as long as each other (`a = 1`: isotropic, TT rank
//! `k`). The domain is `[-1, 1]^d`: at least 0.6 from every mean, which is at least
//! `0.6 / (sigma a) = 4` standard deviations along any axis for the default `a`, so the
//! mass outside it is negligible (the JSON records the share of target test samples
//! outside, `outside_share`).
//!
//! # Methods (the time of each is its fit only)
//!
//! - **TT**: TT-cross (`tensortrain::cross`, one-site) of the pdf on a uniform grid of
//!   `B5_N` (64) nodes per axis, relative tolerance `B5_TT_TOL` (`1e-3`), ranks at most
//!   `B5_TT_RANK` (48), at most `B5_TT_EVALS` (`4e6`) evaluations. Evaluations off the grid use cubic (Catmull-Rom) interpolation of the
//!   cores. A random grid point of a peaked `d`-variate density is zero to double precision,
//!   so the cross also validates on 256 target samples rounded to the grid and starts from
//!   the grid points nearest the means. `E` is its number of distinct pdf evaluations.
//! - **EM**: `fit_em` with `k` components on `B5_SAMPLES_PER_DIM` (1000) `* d` samples drawn
//!   from the target ("scaled with the dimensionality", as the thesis says), at most
//!   `B5_ITERS` (100, scikit-learn's `max_iter`) iterations, `prior_variance = 1e-6`
//!   (scikit-learn's `reg_covar`).
//! - **VB**: `fit_vb` with `2k` components (the thesis's upper bound) on the same samples,
//!   Dirichlet-process prior and the other scikit-learn defaults, at most `B5_ITERS`
//!   iterations; the pdf is that of the posterior-mean mixture.
//! - **MLP**: `robotics::mlp::fit_mlp` (two hidden layers of 128, SiLU, Adam) on
//!   `min(E, B5_MLP_POINTS)` (20000) inputs uniform in the domain with the pdf values as
//!   targets (as the thesis: the quantity compared is the pdf, and a network trained on
//!   `ln p` turns every nat of error into a factor `e` on the pdf), at most
//!   `B5_MLP_EPOCHS` (100) epochs; `B5_MLP=0` skips it.
//!
//! # Errors
//!
//! On `B5_TEST` (1000) held-out points drawn from the target: the relative L2 error of the
//! pdf values, `||p_hat - p|| / ||p||`; on as many points uniform in the domain: the RMS
//! error `sqrt(mean (p_hat - p)^2)` in units of the RMS pdf on the target points (a
//! relative error on uniform points alone would divide by almost nothing in high `d`,
//! where the pdf there is negligible). For each `(d, k)` the errors and times are averaged
//! over the seeds, and the ratios TT/VB (B.8), TT/MLP (B.9) and TT/EM are of those means.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robotics::gmm::{fit_em, fit_vb, standard_normal, EmParams, Gmm, VbParams};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::time::Instant;
use tensortrain::cross::CrossParams;
use tensortrain::{Domain, Interp, TtFunction};

mod figures;

use figures::draw_figures;

type Res<T> = Result<T, Box<dyn std::error::Error>>;

/// Domain `[LO, HI]^d`.
const LO: f64 = -1.0;
const HI: f64 = 1.0;
/// Means uniform in `[-MEAN_BOX, MEAN_BOX]^d`.
const MEAN_BOX: f64 = 0.4;
/// Geometric-mean standard deviation of every component.
const SIGMA: f64 = 0.1;
/// Target samples (rounded to the grid) added to the cross's validation set.
const EXTRA_VALIDATION: usize = 256;

fn env<T: std::str::FromStr>(key: &str, default: T) -> T {
    std::env::var(key)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn env_list(key: &str, default: &[usize]) -> Res<Vec<usize>> {
    match std::env::var(key) {
        Ok(s) => Ok(s
            .split(',')
            .map(|v| v.trim().parse())
            .collect::<Result<_, _>>()?),
        Err(_) => Ok(default.to_vec()),
    }
}

/// The knobs (environment variables, see the module docs).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Knobs {
    dims: Vec<usize>,
    ks: Vec<usize>,
    seeds: u64,
    n: usize,
    tt_tol: f64,
    tt_rank: usize,
    tt_evals: usize,
    aniso: f64,
    samples_per_dim: usize,
    iters: usize,
    test: usize,
    mlp: bool,
    mlp_points: usize,
    mlp_epochs: usize,
}

impl Knobs {
    fn from_env() -> Res<Self> {
        Ok(Knobs {
            dims: env_list("B5_DIMS", &[2, 4, 8, 16, 32])?,
            ks: env_list("B5_KS", &[2, 4, 8])?,
            seeds: env("B5_SEEDS", 3),
            n: env("B5_N", 64),
            tt_tol: env("B5_TT_TOL", 1e-3),
            tt_rank: env("B5_TT_RANK", 48),
            tt_evals: env("B5_TT_EVALS", 4_000_000),
            aniso: env("B5_ANISO", 1.5),
            samples_per_dim: env("B5_SAMPLES_PER_DIM", 1000),
            iters: env("B5_ITERS", 100),
            test: env("B5_TEST", 1000),
            mlp: env("B5_MLP", 1) != 0,
            mlp_points: env("B5_MLP_POINTS", 20_000),
            mlp_epochs: env("B5_MLP_EPOCHS", 100),
        })
    }
}

/// The target mixture of `(d, k, seed)` (see the module docs).
fn target(d: usize, k: usize, seed: u64, aniso: f64) -> Res<Gmm> {
    // Half-width of the uniform log axis scales before centring.
    let spread = aniso.ln() / 2.0;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ ((d as u64) << 32) ^ ((k as u64) << 48));
    let mut means = Vec::with_capacity(k);
    let mut covs = Vec::with_capacity(k);
    for _ in 0..k {
        means.push(
            (0..d)
                .map(|_| rng.random_range(-MEAN_BOX..MEAN_BOX))
                .collect::<Vec<f64>>(),
        );
        // Rotation: modified Gram-Schmidt on d Gaussian vectors (columns q_j).
        let mut q: Vec<Vec<f64>> = Vec::with_capacity(d);
        while q.len() < d {
            let mut v: Vec<f64> = (0..d).map(|_| standard_normal(&mut rng)).collect();
            for u in &q {
                let dot: f64 = v.iter().zip(u).map(|(a, b)| a * b).sum();
                v.iter_mut().zip(u).for_each(|(a, b)| *a -= dot * b);
            }
            let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
            // A (measure-zero) dependent draw is simply drawn again.
            if norm > 1e-8 {
                v.iter_mut().for_each(|a| *a /= norm);
                q.push(v);
            }
        }
        let u: Vec<f64> = (0..d).map(|_| rng.random_range(-spread..=spread)).collect();
        let mean_u = u.iter().sum::<f64>() / d as f64;
        let var: Vec<f64> = u
            .iter()
            .map(|v| (SIGMA * (v - mean_u).exp()).powi(2))
            .collect();
        let mut cov = vec![0.0; d * d];
        for a in 0..d {
            for b in 0..=a {
                let v: f64 = (0..d).map(|j| var[j] * q[j][a] * q[j][b]).sum();
                cov[a * d + b] = v;
                cov[b * d + a] = v;
            }
        }
        covs.push(cov);
    }
    Ok(Gmm::full(vec![1.0 / k as f64; k], means, covs)?)
}

fn uniform_points(d: usize, n: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n * d).map(|_| rng.random_range(LO..HI)).collect()
}

fn pdf(g: &Gmm, x: &[f64]) -> Vec<f64> {
    x.chunks_exact(g.ndim()).map(|p| g.density(p)).collect()
}

/// The two error measures of the module docs.
fn errors(pred_t: &[f64], true_t: &[f64], pred_u: &[f64], true_u: &[f64]) -> (f64, f64) {
    let sq = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>();
    let norm_t = true_t.iter().map(|v| v * v).sum::<f64>();
    let rel = (sq(pred_t, true_t) / norm_t).sqrt();
    let rms_t = (norm_t / true_t.len() as f64).sqrt();
    let rms_u = (sq(pred_u, true_u) / true_u.len() as f64).sqrt();
    (rel, rms_u / rms_t)
}

/// One method on one target.
#[derive(Clone, Debug, Serialize)]
struct Outcome {
    err_target: f64,
    err_uniform: f64,
    seconds: f64,
    /// Method-specific facts (evaluations, ranks, iterations, ...).
    info: BTreeMap<String, serde_json::Value>,
}

#[derive(Clone, Debug, Serialize)]
struct Case {
    d: usize,
    k: usize,
    seed: u64,
    outside_share: f64,
    methods: BTreeMap<String, Outcome>,
}

/// What `scripts/b5_peers.py` needs to fit the same target.
#[derive(Serialize)]
struct PeerTarget<'a> {
    d: usize,
    k: usize,
    seed: u64,
    weights: &'a [f64],
    means: Vec<&'a [f64]>,
    covariances: Vec<Vec<f64>>,
    samples: usize,
    budget: usize,
    mlp_points: usize,
    test_target: &'a [f64],
    pdf_target: &'a [f64],
    test_uniform: &'a [f64],
    pdf_uniform: &'a [f64],
}

fn main() -> Res<()> {
    if let Ok(path) = std::env::var("B5_REPLOT") {
        // Redraw the figures of an earlier run from its results.json.
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path)?)?;
        let kn: Knobs = serde_json::from_value(v["knobs"].clone())?;
        let summary: Vec<Summary> = serde_json::from_value(v["summary"].clone())?;
        print_summary(&summary);
        return draw_figures(&kn, &summary);
    }
    let kn = Knobs::from_env()?;
    eprintln!("b5_compare: {kn:?}");
    let mut cases = Vec::new();
    let mut peers = Vec::new();
    for &d in &kn.dims {
        for &k in &kn.ks {
            for seed in 0..kn.seeds {
                let (case, peer) = run_case(&kn, d, k, seed)?;
                print_case(&case);
                cases.push(case);
                peers.push(peer);
            }
        }
    }
    let summary = summarize(&kn, &cases);
    print_summary(&summary);
    std::fs::create_dir_all("target/b5")?;
    let results = serde_json::json!({ "knobs": kn, "cases": cases, "summary": summary });
    std::fs::write(
        "target/b5/results.json",
        serde_json::to_string_pretty(&results)?,
    )?;
    std::fs::write(
        "target/b5/targets.json",
        serde_json::to_string(&serde_json::json!({ "lo": LO, "hi": HI, "targets": peers }))?,
    )?;
    draw_figures(&kn, &summary)?;
    eprintln!("wrote target/b5/results.json and target/b5/targets.json");
    Ok(())
}

fn run_case(kn: &Knobs, d: usize, k: usize, seed: u64) -> Res<(Case, serde_json::Value)> {
    let g = target(d, k, seed, kn.aniso)?;
    let base = 1_000_003 * seed + 1009 * d as u64 + k as u64;
    let test_t = g.sample(kn.test, base + 1);
    let test_u = uniform_points(d, kn.test, base + 2);
    let (true_t, true_u) = (pdf(&g, &test_t), pdf(&g, &test_u));
    let outside = test_t
        .chunks_exact(d)
        .filter(|x| x.iter().any(|v| !(LO..=HI).contains(v)))
        .count() as f64
        / kn.test as f64;
    let mut methods = BTreeMap::new();

    // (a) TT-cross.
    let domain = Domain::uniform(d, LO, HI, kn.n)?;
    let to_idx = |x: &[f64]| -> Vec<usize> {
        x.iter()
            .map(|v| {
                let s = ((v - LO) / (HI - LO) * (kn.n - 1) as f64).round();
                s.clamp(0.0, (kn.n - 1) as f64) as usize
            })
            .collect()
    };
    let val = g.sample(EXTRA_VALIDATION, base + 3);
    let params = CrossParams::default()
        .tolerance(kn.tt_tol)
        .max_rank(kn.tt_rank)
        .max_evals(kn.tt_evals)
        .seed(seed);
    let params = CrossParams {
        extra_validation: val.chunks_exact(d).map(to_idx).collect(),
        init_pivots: g.components().iter().map(|c| to_idx(c.mean())).collect(),
        ..params
    };
    let t0 = Instant::now();
    let (tt, rep) = TtFunction::cross(&g, domain, &params)?;
    let tt_s = t0.elapsed().as_secs_f64();
    let tt = tt.with_interp(Interp::Cubic);
    let (et, eu) = errors(
        &tt.eval_points(&test_t)?,
        &true_t,
        &tt.eval_points(&test_u)?,
        &true_u,
    );
    let evals = rep.evals;
    let info = BTreeMap::from([
        ("evals".into(), evals.into()),
        ("max_rank".into(), tt.tt().max_rank().into()),
        ("stop".into(), rep.stop.name().into()),
        ("sweeps".into(), rep.sweeps.into()),
        ("grid_validation_error".into(), rep.validation_error.into()),
    ]);
    methods.insert("tt".into(), outcome(et, eu, tt_s, info));

    // (b) EM and VB on samples.
    let n_samples = kn.samples_per_dim * d;
    let train = g.sample(n_samples, base + 4);
    let em = EmParams {
        max_iters: kn.iters,
        tol: 1e-6,
        prior_variance: 1e-6,
        seed,
    };
    let t0 = Instant::now();
    let (fit, rep) = fit_em(&train, d, k, &em)?;
    let em_s = t0.elapsed().as_secs_f64();
    let (et, eu) = errors(&pdf(&fit, &test_t), &true_t, &pdf(&fit, &test_u), &true_u);
    let info = BTreeMap::from([
        ("iters".into(), rep.iters.into()),
        ("samples".into(), n_samples.into()),
    ]);
    methods.insert("em".into(), outcome(et, eu, em_s, info));
    let vb = VbParams {
        max_iters: kn.iters,
        seed,
        ..VbParams::default()
    };
    let t0 = Instant::now();
    let (fit, rep) = fit_vb(&train, d, 2 * k, &vb)?;
    let vb_s = t0.elapsed().as_secs_f64();
    let (et, eu) = errors(&pdf(&fit, &test_t), &true_t, &pdf(&fit, &test_u), &true_u);
    let info = BTreeMap::from([
        ("iters".into(), rep.iters.into()),
        (
            "effective_components".into(),
            rep.effective_components.into(),
        ),
        ("samples".into(), n_samples.into()),
    ]);
    methods.insert("vb".into(), outcome(et, eu, vb_s, info));

    // (c) MLP on the cross's evaluation budget.
    let mlp_points = evals.min(kn.mlp_points);
    if kn.mlp {
        methods.insert(
            "mlp".into(),
            mlp_case(
                kn,
                &g,
                mlp_points,
                base,
                seed,
                [&test_t, &true_t, &test_u, &true_u],
            )?,
        );
    }

    let covs: Vec<Vec<f64>> = g
        .components()
        .iter()
        .map(|c| c.covariance().to_vec())
        .collect();
    let peer = serde_json::to_value(PeerTarget {
        d,
        k,
        seed,
        weights: g.weights(),
        means: g.components().iter().map(|c| c.mean()).collect(),
        covariances: covs,
        samples: n_samples,
        budget: evals,
        mlp_points,
        test_target: &test_t,
        pdf_target: &true_t,
        test_uniform: &test_u,
        pdf_uniform: &true_u,
    })?;
    let case = Case {
        d,
        k,
        seed,
        outside_share: outside,
        methods,
    };
    Ok((case, peer))
}

fn mlp_case(
    kn: &Knobs,
    g: &Gmm,
    points: usize,
    base: u64,
    seed: u64,
    [test_t, true_t, test_u, true_u]: [&[f64]; 4],
) -> Res<Outcome> {
    let d = g.ndim();
    let x = uniform_points(d, points, base + 5);
    let y = pdf(g, &x);
    let params = robotics::mlp::MlpParams {
        epochs: kn.mlp_epochs,
        seed,
        ..robotics::mlp::MlpParams::default()
    };
    let t0 = Instant::now();
    let (mlp, rep) = robotics::mlp::fit_mlp(&x, d, &y, &params)?;
    let s = t0.elapsed().as_secs_f64();
    let (et, eu) = errors(&mlp.predict(test_t)?, true_t, &mlp.predict(test_u)?, true_u);
    let info = BTreeMap::from([
        ("points".into(), points.into()),
        ("epochs".into(), rep.epochs.into()),
        ("validation_error".into(), rep.validation_error.into()),
    ]);
    Ok(outcome(et, eu, s, info))
}

fn outcome(
    err_target: f64,
    err_uniform: f64,
    seconds: f64,
    info: BTreeMap<String, serde_json::Value>,
) -> Outcome {
    Outcome {
        err_target,
        err_uniform,
        seconds,
        info,
    }
}

fn print_case(c: &Case) {
    let mut line = format!("d={:<2} k={} seed={}", c.d, c.k, c.seed);
    for (name, o) in &c.methods {
        let _ = write!(
            line,
            " | {name}: err {:.2e} (unif {:.1e}) {:.2}s",
            o.err_target, o.err_uniform, o.seconds
        );
    }
    let tt = &c.methods["tt"].info;
    let _ = write!(
        line,
        " | tt evals {} rank {} {}",
        tt["evals"], tt["max_rank"], tt["stop"]
    );
    if c.outside_share > 0.0 {
        let _ = write!(line, " | outside {:.1e}", c.outside_share);
    }
    println!("{line}");
}

/// Means over the seeds of one `(d, k)`.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Summary {
    d: usize,
    k: usize,
    /// method -> (mean err_target, mean err_uniform, mean seconds)
    methods: BTreeMap<String, (f64, f64, f64)>,
    /// peer -> (TT error / peer error, TT seconds / peer seconds)
    ratios: BTreeMap<String, (f64, f64)>,
}

fn summarize(kn: &Knobs, cases: &[Case]) -> Vec<Summary> {
    let mut out = Vec::new();
    for &d in &kn.dims {
        for &k in &kn.ks {
            let group: Vec<&Case> = cases.iter().filter(|c| c.d == d && c.k == k).collect();
            let mut methods = BTreeMap::new();
            for name in group[0].methods.keys() {
                let m = group.len() as f64;
                let mean = |f: fn(&Outcome) -> f64| {
                    group.iter().map(|c| f(&c.methods[name])).sum::<f64>() / m
                };
                methods.insert(
                    name.clone(),
                    (
                        mean(|o| o.err_target),
                        mean(|o| o.err_uniform),
                        mean(|o| o.seconds),
                    ),
                );
            }
            let tt = methods["tt"];
            let ratios = methods
                .iter()
                .filter(|(n, _)| n.as_str() != "tt")
                .map(|(n, m)| (n.clone(), (tt.0 / m.0, tt.2 / m.2)))
                .collect();
            out.push(Summary {
                d,
                k,
                methods,
                ratios,
            });
        }
    }
    out
}

fn print_summary(summary: &[Summary]) {
    let names: Vec<&String> = summary[0].methods.keys().collect();
    let mut head = String::from("| d | k |");
    let mut rule = String::from("|---|---|");
    for n in &names {
        let _ = write!(head, " {n} err | {n} unif | {n} s |");
        rule.push_str("---|---|---|");
    }
    for n in names.iter().filter(|n| n.as_str() != "tt") {
        let _ = write!(head, " TT/{n} err | TT/{n} time |");
        rule.push_str("---|---|");
    }
    println!("\nMeans over seeds:\n{head}\n{rule}");
    for s in summary {
        let mut line = format!("| {} | {} |", s.d, s.k);
        for n in &names {
            let (e, u, t) = s.methods[*n];
            let _ = write!(line, " {e:.2e} | {u:.1e} | {t:.2} |");
        }
        for n in names.iter().filter(|n| n.as_str() != "tt") {
            let (e, t) = s.ratios[*n];
            let _ = write!(line, " {e:.1e} | {t:.1e} |");
        }
        println!("{line}");
    }
}
