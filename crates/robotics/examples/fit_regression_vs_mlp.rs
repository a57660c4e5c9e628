//! Thesis 2.10 / appendix B.5, the regression part (issue 11): TT regression
//! (`tensortrain::fit::regress`, ALS on a TT of Legendre weights) against an MLP with two
//! hidden layers of 128 (`robotics::mlp::fit_mlp`, candle) on the same samples of smooth
//! functions of 6, 8 and 10 variables; score: relative RMSE on held-out samples, and wall
//! time (each method's whole fit, validation split and early stopping included).
//!
//! `cargo run --release -p tt-robotics --example fit_regression_vs_mlp -- [train] [test] [seed]`
//! (defaults 20000, 10000, 1). Environment knobs: `FUNCS` (comma-separated names, default
//! all), `DIMS` (default `6,8,10`), `TT_N` (Legendre functions per axis, 8), `TT_RANK`
//! (largest rank, 6), `TT_INIT` (starting rank, 2), `MLP_EPOCHS` (300), `MLP_LR` (3e-3, the
//! best of the rates tried, see docs/FIT.md), `MLP_BATCH` (128), `MLP_PATIENCE` (30),
//! `MLP_ACT` (`silu`, `tanh` or `relu`), `NPY_DIR` (where the data sets are written, default
//! `target/fit_regression_data`; empty: none), `METHODS` (`tt`, `mlp` or both, the default;
//! the other's columns print `-`).
//!
//! Every data set is written as `NAME_dD_train.npy` and `NAME_dD_test.npy`, `(N, d + 1)`
//! `f64` with the target in the last column (the layout `tt fit --data` reads), so that
//! `scripts/fit_mlp_peer.py` trains scikit-learn's `MLPRegressor` on identical data.
//!
//! Functions on `[-1, 1]^d`, samples `x ~ U[-1, 1]^d`:
//! - `gauss_cos`: `exp(-|x|^2 / d) cos(x_0 - x_{d-1})`;
//! - `chain`: `sum_i x_i x_{i+1}` (TT rank 3 exactly);
//! - `rational`: `1 / (1 + |x|^2)`;
//! - `friedman`: `sin(pi x_0 x_1) + 2 (x_2 - 0.5)^2 + x_3 + 0.5 x_4` (Friedman 1 moved to
//!   `[-1, 1]`; the other variables do not matter).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robotics::mlp::{fit_mlp, Activation, MlpParams};
use std::time::Instant;
use tensortrain::basis::BasisKind;
use tensortrain::fit::{regress, FitParams};
use tensortrain::io::npy::write_npy_f64;
use tensortrain::{Axis, Domain};

type Target = fn(&[f64]) -> f64;

fn gauss_cos(x: &[f64]) -> f64 {
    let d = x.len() as f64;
    let r2: f64 = x.iter().map(|v| v * v).sum();
    (-r2 / d).exp() * (x[0] - x[x.len() - 1]).cos()
}

fn chain(x: &[f64]) -> f64 {
    x.windows(2).map(|w| w[0] * w[1]).sum()
}

fn rational(x: &[f64]) -> f64 {
    1.0 / (1.0 + x.iter().map(|v| v * v).sum::<f64>())
}

fn friedman(x: &[f64]) -> f64 {
    (std::f64::consts::PI * x[0] * x[1]).sin() + 2.0 * (x[2] - 0.5).powi(2) + x[3] + 0.5 * x[4]
}

/// `n` points uniform in `[-1, 1]^d` and the target at each.
fn draw(f: Target, n: usize, d: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    let x: Vec<f64> = (0..n * d).map(|_| r.random_range(-1.0..1.0)).collect();
    let y = x.chunks_exact(d).map(f).collect();
    (x, y)
}

fn rel_rmse(f: &[f64], y: &[f64]) -> f64 {
    let num: f64 = f.iter().zip(y).map(|(a, b)| (a - b) * (a - b)).sum();
    let den: f64 = y.iter().map(|b| b * b).sum();
    (num / den).sqrt()
}

/// `(N, d + 1)` rows: the inputs, then the target.
fn with_targets(x: &[f64], y: &[f64], d: usize) -> Vec<f64> {
    x.chunks_exact(d)
        .zip(y)
        .flat_map(|(r, &t)| r.iter().copied().chain([t]))
        .collect()
}

fn env<T: std::str::FromStr>(k: &str, v: T) -> T {
    std::env::var(k)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(v)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse())
        .collect::<Result<_, _>>()?;
    let ntrain = args.first().copied().unwrap_or(20_000);
    let ntest = args.get(1).copied().unwrap_or(10_000);
    let seed = args.get(2).copied().unwrap_or(1) as u64;
    let all: [(&str, Target); 4] = [
        ("gauss_cos", gauss_cos),
        ("chain", chain),
        ("rational", rational),
        ("friedman", friedman),
    ];
    let funcs: String = env("FUNCS", String::new());
    let dims: String = env("DIMS", "6,8,10".to_string());
    let dims: Vec<usize> = dims
        .split(',')
        .map(|s| s.trim().parse())
        .collect::<Result<_, _>>()?;
    let npy_dir: String = env("NPY_DIR", "target/fit_regression_data".to_string());
    if !npy_dir.is_empty() {
        std::fs::create_dir_all(&npy_dir)?;
    }
    let (tt_n, tt_rank, tt_init) = (env("TT_N", 8), env("TT_RANK", 6), env("TT_INIT", 2));
    let methods: String = env("METHODS", "tt,mlp".to_string());
    let run_tt = methods.split(',').any(|m| m.trim() == "tt");
    let run_mlp = methods.split(',').any(|m| m.trim() == "mlp");
    let act = match env("MLP_ACT", "silu".to_string()).as_str() {
        "tanh" => Activation::Tanh,
        "relu" => Activation::Relu,
        _ => Activation::Silu,
    };
    let mlp_params = MlpParams {
        epochs: env("MLP_EPOCHS", 300),
        learning_rate: env("MLP_LR", 3e-3),
        batch: env("MLP_BATCH", 128),
        patience: env("MLP_PATIENCE", 30),
        activation: act,
        seed,
        ..MlpParams::default()
    };
    println!(
        "TT: legendre:{tt_n}, ranks {tt_init}..{tt_rank}; MLP: {:?} {}, {} epochs max, batch {}, lr {:e}; {ntrain} train, {ntest} test, seed {seed}",
        mlp_params.hidden,
        act.name(),
        mlp_params.epochs,
        mlp_params.batch,
        mlp_params.learning_rate
    );
    println!(
        "| function | d | TT ranks | TT test err | TT s | MLP epochs | MLP test err | MLP s | err TT/MLP | time TT/MLP |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for &d in &dims {
        for (name, f) in all {
            if !funcs.is_empty() && !funcs.split(',').any(|s| s.trim() == name) {
                continue;
            }
            if name == "friedman" && d < 5 {
                continue;
            }
            let (x, y) = draw(f, ntrain, d, seed + d as u64);
            let (xt, yt) = draw(f, ntest, d, seed + 1000 + d as u64);
            if !npy_dir.is_empty() {
                let base = format!("{npy_dir}/{name}_d{d}");
                write_npy_f64(
                    format!("{base}_train.npy"),
                    &[ntrain, d + 1],
                    &with_targets(&x, &y, d),
                )?;
                write_npy_f64(
                    format!("{base}_test.npy"),
                    &[ntest, d + 1],
                    &with_targets(&xt, &yt, d),
                )?;
            }

            let tt = if run_tt {
                let t0 = Instant::now();
                let axis = Axis::basis(BasisKind::Legendre, -1.0, 1.0, tt_n)?;
                let dom = Domain::new(vec![axis; d])?;
                let p = FitParams::default()
                    .max_rank(tt_rank)
                    .initial_rank(tt_init.min(tt_rank))
                    .seed(seed);
                let (model, _) = regress(&dom, &x, &y, &p)?;
                let tt_s = t0.elapsed().as_secs_f64();
                let tt_err = rel_rmse(&model.eval_points(&xt)?, &yt);
                Some((format!("{:?}", model.ranks()), tt_err, tt_s))
            } else {
                None
            };
            let mlp = if run_mlp {
                let t0 = Instant::now();
                let (mlp, rep) = fit_mlp(&x, d, &y, &mlp_params)?;
                let mlp_s = t0.elapsed().as_secs_f64();
                let mlp_err = rel_rmse(&mlp.predict(&xt)?, &yt);
                Some((
                    format!("{} (best {})", rep.epochs, rep.best_epoch),
                    mlp_err,
                    mlp_s,
                ))
            } else {
                None
            };
            let cols = |m: &Option<(String, f64, f64)>| match m {
                Some((a, e, s)) => format!("{a} | {e:.2e} | {s:.1}"),
                None => "- | - | -".to_string(),
            };
            let ratios = match (&tt, &mlp) {
                (Some((_, te, ts)), Some((_, me, ms))) => {
                    format!("{:.3} | {:.2}", te / me, ts / ms)
                }
                _ => "- | -".to_string(),
            };
            println!(
                "| {name} | {d} | {} | {} | {ratios} |",
                cols(&tt),
                cols(&mlp)
            );
        }
    }
    Ok(())
}
