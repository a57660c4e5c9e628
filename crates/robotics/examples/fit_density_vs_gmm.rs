//! Thesis appendix B.5, the density part: a TT density fitted to samples (`p = F^2 / Z`,
//! `tensortrain::fit::fit_density`) against a Gaussian mixture fitted by EM with its number
//! of components chosen by BIC, on non-Gaussian densities of bounded support; score: the mean
//! log-likelihood of held-out samples (higher is better), and wall time.
//!
//! `cargo run --release -p tt-robotics --example fit_density_vs_gmm -- [train] [test] [seed]`
//! (defaults 4000, 4000, 1). Environment knobs: `TT_NS` (the numbers of B-spline functions
//! per axis tried, default `40,56` in 2-D and `19,28` in 4-D; `TT_N` for one) and `TT_SMOOTH` (the roughness
//! penalties `lambda` tried, default `1e-4,1e-3`; `0` for plain maximum likelihood): every
//! pair is fitted and the best validation log-likelihood is kept; `TT_RANK` (largest rank,
//! 24, lowered to what the training samples allow for a core), `TT_SWEEPS` (most sweeps, 150), `TT_STEPS` (ascent steps per core, 4),
//! `TT_PATIENCE` (2), `TT_RESTARTS` (fits per basis size and penalty, from different random
//! starts, 1; the best validation score is kept as for the other choices), `TT_REFIT` (1: refit the chosen basis size, penalty, ranks and sweep
//! count on all the training samples, as the GMM uses all of them; 0: keep the model fitted
//! on 80%), `TT_DEGREE` (the B-splines' degree, 3), `TT_VERBOSE` (print every fit tried; `2`: and its
//! sweeps),
//! `GMM_KMAX` (largest number of components tried, 20), `CASES` (a comma-separated subset
//! of the densities' names, e.g. `banana`), `TT_DIAG` (where the true density is known:
//! the per-sample log-likelihood gaps of the TT and the GMM to it, mean, worst 1% and 10%,
//! median, and the TT's eight worst test points). The last column is the true density's mean
//! log-likelihood on the same test samples, where it is known in closed form.
//!
//! Densities (all inside `[-1, 1]^d`, so the TT's box `[-1.05, 1.05]^d` holds every sample):
//! - `ring` (2-D): angle uniform, radius uniform on `[0.7, 0.9]`;
//! - `banana` (2-D): `x0 ~ U(-0.9, 0.9)`, `x1 = 0.9 x0^2 - 0.45 + 0.08 (2u - 1)`;
//! - `arcs` (2-D): two interleaved half circles of radius 0.5 (upper at `(-0.25, -0.1)`, lower
//!   at `(0.25, 0.1)`), radial spread `0.06 (2u - 1)`;
//! - `ring x banana` (4-D): the product of the first two;
//! - `ring x banana x arcs` (6-D): the product of the first three (no closed-form `log p`);
//! - `twisted gaussian` (2-D): the classic "banana" (Haario et al.): `x0 ~ N(0, 0.35^2)`,
//!   `x1 = 1.2 (x0^2 - 0.35^2) + N(0, 0.08^2)`, kept when inside `[-1, 1]^2` (about 0.5% of
//!   the draws fall outside and are drawn again), smooth where `banana` has sharp edges.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robotics::gmm::{fit_em, EmParams};
use std::time::Instant;
use tensortrain::basis::BasisKind;
use tensortrain::fit::{fit_density, Density, FitParams};
use tensortrain::{Axis, Domain};

fn ring(r: &mut ChaCha8Rng, out: &mut Vec<f64>) {
    let t = r.random_range(0.0..std::f64::consts::TAU);
    let rad = r.random_range(0.7..0.9);
    out.extend([rad * t.cos(), rad * t.sin()]);
}

fn banana(r: &mut ChaCha8Rng, out: &mut Vec<f64>) {
    let x0: f64 = r.random_range(-0.9..0.9);
    out.extend([
        x0,
        0.9 * x0 * x0 - 0.45 + 0.08 * (2.0 * r.random::<f64>() - 1.0),
    ]);
}

/// A standard normal draw (Box-Muller; one of the pair).
fn normal(r: &mut ChaCha8Rng) -> f64 {
    let u: f64 = 1.0 - r.random::<f64>();
    let v: f64 = r.random::<f64>();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

fn twisted_gaussian(r: &mut ChaCha8Rng, out: &mut Vec<f64>) {
    loop {
        let x0 = 0.35 * normal(r);
        let x1 = 1.2 * (x0 * x0 - 0.35 * 0.35) + 0.08 * normal(r);
        if x0.abs() <= 1.0 && x1.abs() <= 1.0 {
            out.extend([x0, x1]);
            return;
        }
    }
}

fn arcs(r: &mut ChaCha8Rng, out: &mut Vec<f64>) {
    let t = r.random_range(0.0..std::f64::consts::PI);
    let rad = 0.5 + 0.06 * (2.0 * r.random::<f64>() - 1.0);
    if r.random::<bool>() {
        out.extend([-0.25 + rad * t.cos(), -0.1 + rad * t.sin()]);
    } else {
        out.extend([0.25 - rad * t.cos(), 0.1 - rad * t.sin()]);
    }
}

type Sampler = fn(&mut ChaCha8Rng, &mut Vec<f64>);

fn ln_normal(v: f64, s: f64) -> f64 {
    -0.5 * (v / s).powi(2) - (s * std::f64::consts::TAU.sqrt()).ln()
}

/// True `log p` of a 2-D part at `x` (`accept`: the twisted Gaussian's share of draws
/// inside the box).
type LogDensity = fn(&[f64], f64) -> f64;

fn ring_log_p(_: &[f64], _: f64) -> f64 {
    -(std::f64::consts::PI * (0.9f64.powi(2) - 0.7f64.powi(2))).ln()
}

fn banana_log_p(_: &[f64], _: f64) -> f64 {
    -(1.8f64 * 0.16).ln()
}

fn twisted_log_p(x: &[f64], accept: f64) -> f64 {
    let (x0, x1) = (x[0], x[1]);
    ln_normal(x0, 0.35) + ln_normal(x1 - 1.2 * (x0 * x0 - 0.35 * 0.35), 0.08) - accept.ln()
}

/// One 2-D factor of a test density: its sampler and, where known in closed form, its
/// `log p` (not for the arcs, whose two bands overlap).
struct Part(Sampler, Option<LogDensity>);

/// The twisted Gaussian's share of untruncated draws inside `[-1, 1]^2` (Monte Carlo,
/// `10^6` draws: standard error below `10^-4`).
fn twisted_acceptance() -> f64 {
    let mut r = ChaCha8Rng::seed_from_u64(77);
    let n = 1_000_000;
    let inside = (0..n)
        .filter(|_| {
            let x0 = 0.35 * normal(&mut r);
            let x1 = 1.2 * (x0 * x0 - 0.35 * 0.35) + 0.08 * normal(&mut r);
            x0.abs() <= 1.0 && x1.abs() <= 1.0
        })
        .count();
    inside as f64 / n as f64
}

fn draw(parts: &[Sampler], n: usize, seed: u64) -> Vec<f64> {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    let mut x = Vec::new();
    for _ in 0..n {
        for p in parts {
            p(&mut r, &mut x);
        }
    }
    x
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse())
        .collect::<Result<_, _>>()?;
    let ntrain = args.first().copied().unwrap_or(4000);
    let ntest = args.get(1).copied().unwrap_or(4000);
    let seed = args.get(2).copied().unwrap_or(1) as u64;
    let ring_part = || Part(ring, Some(ring_log_p));
    let banana_part = || Part(banana, Some(banana_log_p));
    let cases: [(&str, Vec<Part>); 6] = [
        ("ring", vec![ring_part()]),
        ("banana", vec![banana_part()]),
        ("arcs", vec![Part(arcs, None)]),
        ("ring x banana", vec![ring_part(), banana_part()]),
        (
            "ring x banana x arcs",
            vec![ring_part(), banana_part(), Part(arcs, None)],
        ),
        (
            "twisted gaussian",
            vec![Part(twisted_gaussian, Some(twisted_log_p))],
        ),
    ];
    println!(
        "| density | d | TT basis, ranks | TT test loglik | TT s | GMM k (BIC) | GMM test loglik | GMM s | true test loglik |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let accept = twisted_acceptance();
    let only: Option<Vec<String>> = std::env::var("CASES")
        .ok()
        .map(|s| s.split(',').map(|t| t.trim().to_string()).collect());
    for (name, parts) in cases {
        if only.as_ref().is_some_and(|o| !o.iter().any(|c| c == name)) {
            continue;
        }
        let d = 2 * parts.len();
        let samplers: Vec<Sampler> = parts.iter().map(|p| p.0).collect();
        let train = draw(&samplers, ntrain, seed);
        let test = draw(&samplers, ntest, seed + 1000);
        let env = |k: &str, v: usize| {
            std::env::var(k)
                .ok()
                .and_then(|s| s.parse().ok())
                .unwrap_or(v)
        };
        // TT: B-splines (cubic unless TT_DEGREE) on equal spans, ranks grown up to TT_RANK;
        // the number of splines (TT_NS) and the penalty (TT_SMOOTH) chosen by the fit's own
        // validation log-likelihood (its 20% hold-out of the training samples, never the
        // test set), as the GMM's k is chosen by BIC. The time counts every fit tried and
        // the refit.
        let t0 = Instant::now();
        let sizes: Vec<usize> = std::env::var("TT_NS")
            .ok()
            .map(|s| s.split(',').filter_map(|t| t.trim().parse().ok()).collect())
            .filter(|v: &Vec<usize>| !v.is_empty())
            .unwrap_or_else(
                || match std::env::var("TT_N").ok().and_then(|s| s.parse().ok()) {
                    Some(n) => vec![n],
                    // 4-D: a rank-r middle core has r n r weights and must stay below the
                    // training samples, so smaller bases.
                    None if d > 2 => vec![19, 28],
                    None => vec![40, 56],
                },
            );
        let smooths: Vec<f64> = std::env::var("TT_SMOOTH")
            .ok()
            .map(|s| s.split(',').filter_map(|t| t.trim().parse().ok()).collect())
            .filter(|v: &Vec<f64>| !v.is_empty())
            .unwrap_or_else(|| vec![1e-4, 1e-3]);
        let mut chosen: Option<(f64, usize, f64, tensortrain::TtFunction, usize, u64)> = None;
        let restarts = env("TT_RESTARTS", 1).max(1) as u64;
        for ((&nb, &lambda), restart) in sizes
            .iter()
            .flat_map(|n| smooths.iter().map(move |l| (n, l)))
            .flat_map(|c| (0..restarts).map(move |r| (c, r)))
        {
            // Restart `r` > 0: another seed of the fit's random start (the data stay).
            let fit_seed = seed + 7919 * restart;
            let axis = Axis::basis(basis_kind(), -1.05, 1.05, nb)?;
            let dom = Domain::new(vec![axis; d])?;
            // The largest rank the training samples (80%) allow for the middle cores.
            let fit_rows = ntrain * 4 / 5;
            let cap = if d > 2 {
                ((fit_rows / nb) as f64).sqrt() as usize
            } else {
                fit_rows / nb
            };
            let p = FitParams::default()
                .max_rank(env("TT_RANK", 24).min(cap.max(1)))
                .density_steps(env("TT_STEPS", 4))
                .patience(env("TT_PATIENCE", 2))
                .max_sweeps(env("TT_SWEEPS", 150))
                .smoothness(lambda)
                .seed(fit_seed);
            let (model, rep) = fit_density(&dom, &train, &p, None)?;
            if std::env::var("TT_VERBOSE").is_ok() {
                eprintln!(
                    "{name}: n {nb} lambda {lambda:e} restart {restart}: validation {:.4}, \
                     ranks {:?}, {:.1} s",
                    rep.validation, rep.ranks, rep.seconds
                );
                if std::env::var("TT_VERBOSE").as_deref() == Ok("2") {
                    for h in &rep.history {
                        eprintln!(
                            "  sweep {}: ranks {:?}, train {:.4}, validation {:.4}",
                            h.sweep, h.ranks, h.train, h.validation
                        );
                    }
                }
            }
            if chosen.as_ref().is_none_or(|c| rep.validation > c.0) {
                // The sweep that gave the best validation score (the model kept).
                let best = rep
                    .history
                    .iter()
                    .position(|h| h.validation == rep.validation)
                    .map_or(rep.sweeps, |i| i + 1);
                chosen = Some((rep.validation, nb, lambda, model, best, fit_seed));
            }
        }
        let (_, nb, lambda, mut model, sweeps, fit_seed) = chosen.expect("at least one basis size");
        if env("TT_REFIT", 1) == 1 {
            // The chosen basis size, penalty, ranks and sweep count, refitted on all the
            // training samples (the GMM, too, is fitted on all of them).
            let r = model.ranks().iter().copied().max().unwrap_or(1);
            let axis = Axis::basis(basis_kind(), -1.05, 1.05, nb)?;
            let dom = Domain::new(vec![axis; d])?;
            let p = FitParams::default()
                .max_rank(r)
                .initial_rank(r)
                .validation(0.0)
                .max_sweeps(sweeps)
                .density_steps(env("TT_STEPS", 4))
                .smoothness(lambda)
                .seed(fit_seed);
            model = fit_density(&dom, &train, &p, None)?.0;
        }
        let ranks = model.ranks().to_vec();
        let density = Density::from_model(model)?;
        let tt_ll = density.mean_log_likelihood(&test)?;
        let tt_s = t0.elapsed().as_secs_f64();
        // GMM: EM for k = 1..=GMM_KMAX (20), BIC = -2 ln L + params ln N.
        let t0 = Instant::now();
        let mut best: Option<(f64, usize, robotics::gmm::Gmm)> = None;
        for k in 1..=env("GMM_KMAX", 20) {
            let em = EmParams {
                prior_variance: 1e-6,
                seed,
                ..EmParams::default()
            };
            let (g, rep) = fit_em(&train, d, k, &em)?;
            let params = (k - 1) + k * d + k * d * (d + 1) / 2;
            let bic =
                -2.0 * rep.log_likelihood * ntrain as f64 + params as f64 * (ntrain as f64).ln();
            if best.as_ref().is_none_or(|b| bic < b.0) {
                best = Some((bic, k, g));
            }
        }
        let (_, k, g) = best.expect("k = 1 ran");
        let gmm_ll = test.chunks(d).map(|x| g.log_density(x)).sum::<f64>() / ntest as f64;
        let gmm_s = t0.elapsed().as_secs_f64();
        // The true density's mean log-likelihood on the same test samples (a product of the
        // parts' densities), where every part's is known.
        let truth = test
            .chunks(d)
            .map(|x| {
                parts
                    .iter()
                    .zip(x.chunks(2))
                    .map(|(p, xp)| p.1.map(|f| f(xp, accept)))
                    .sum::<Option<f64>>()
            })
            .sum::<Option<f64>>()
            .map_or("-".to_string(), |s| format!("{:.3}", s / ntest as f64));
        if std::env::var("TT_DIAG").is_ok() && parts.iter().all(|p| p.1.is_some()) {
            let mut dt = Vec::new();
            let mut dg = Vec::new();
            for x in test.chunks(d) {
                let lt: f64 = parts
                    .iter()
                    .zip(x.chunks(2))
                    .map(|(p, xp)| p.1.map_or(0.0, |f| f(xp, accept)))
                    .sum();
                dt.push((density.mean_log_likelihood(x)? - lt, x.to_vec()));
                dg.push(g.log_density(x) - lt);
            }
            dt.sort_by(|a, b| a.0.total_cmp(&b.0));
            dg.sort_by(|a, b| a.total_cmp(b));
            let n = dt.len() as f64;
            let low = |v: &[f64], k: usize| v[..k].iter().sum::<f64>() / n;
            let dtv: Vec<f64> = dt.iter().map(|t| t.0).collect();
            eprintln!(
                "diag: TT-true mean {:.4}, worst 1% {:.4}, worst 10% {:.4}, median {:.4}; GMM-true mean {:.4}, worst 1% {:.4}, worst 10% {:.4}, median {:.4}",
                dtv.iter().sum::<f64>() / n,
                low(&dtv, dt.len() / 100),
                low(&dtv, dt.len() / 10),
                dtv[dt.len() / 2],
                dg.iter().sum::<f64>() / n,
                low(&dg, dg.len() / 100),
                low(&dg, dg.len() / 10),
                dg[dg.len() / 2]
            );
            for t in dt.iter().take(8) {
                eprintln!("  worst TT: {:.3} at {:?}", t.0, t.1);
            }
        }
        println!(
            "| {name} | {d} | {}:{nb}, {ranks:?}, lambda {lambda:e} | {tt_ll:.3} | {tt_s:.1} | {k} | {gmm_ll:.3} | {gmm_s:.1} | {truth} |",
            basis_kind().name()
        );
    }
    Ok(())
}

/// The TT's basis: cubic B-splines, or `TT_KIND` (`legendre`, `chebyshev`, `fourier`,
/// `bspline`), B-splines of degree `TT_DEGREE` (3).
fn basis_kind() -> BasisKind {
    let degree = std::env::var("TT_DEGREE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    match std::env::var("TT_KIND").as_deref() {
        Ok("legendre") => BasisKind::Legendre,
        Ok("chebyshev") => BasisKind::Chebyshev,
        Ok("fourier") => BasisKind::Fourier,
        _ => BasisKind::BSpline { degree },
    }
}
