//! Gradient fitting with Adam for losses other than squared error ([`regress_loss`]).
//!
//! The model starts from the least-squares fit of [`super::regress`] at the largest rank
//! ([`FitParams::max_rank`], capped by the modes), then
//! every core is updated at once by Adam on mini-batches of the training rows (reshuffled
//! each epoch from the seed): for a batch, `f_s = F(x_s)`, `g_s = loss'(f_s - y_s)`, and the
//! gradient of core `k` is `A_k^T g / B` with `A_k` the local design block of the batch
//! (the layout of the module docs of [`crate::fit`]), `O(B d (d n r^2 + n r^2))` per batch.
//! After each epoch the validation loss is measured; the fit stops after
//! [`AdamParams::patience`] epochs without a new best, or after [`AdamParams::epochs`], and
//! returns the best-validated model. Everything runs in a fixed order on the calling thread,
//! so the same seed gives the same bytes.

use super::local::{BatchWs, Featurizer};
use super::{check_points, regress, split, FitParams, FitReport, FitStop, SweepRecord};
use crate::domain::Domain;
use crate::error::{Error, Result};
use crate::tt::Core;
use crate::TtFunction;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

/// A regression loss of the residual `e = F(x) - y`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Loss {
    /// `e^2 / 2` (what ALS minimizes; Adam refines it).
    Squared,
    /// Huber: `e^2 / 2` for `|e| <= delta`, `delta (|e| - delta / 2)` beyond (robust to
    /// outliers, smooth).
    Huber(f64),
    /// `|e|` (least absolute deviations; the median regression).
    Absolute,
}

impl std::str::FromStr for Loss {
    type Err = Error;

    /// `l2` ([`Loss::Squared`]), `l1` ([`Loss::Absolute`]) or `huber:DELTA` with `DELTA > 0`,
    /// case-insensitive.
    fn from_str(s: &str) -> Result<Self> {
        let bad = || {
            Error::param(
                "loss",
                format!("'{s}': expected l2, l1 or huber:DELTA with DELTA > 0"),
            )
        };
        match s.trim().to_ascii_lowercase().as_str() {
            "l2" => Ok(Loss::Squared),
            "l1" => Ok(Loss::Absolute),
            t => {
                let d: f64 = t
                    .strip_prefix("huber:")
                    .ok_or_else(bad)?
                    .trim()
                    .parse()
                    .map_err(|_| bad())?;
                if d.is_finite() && d > 0.0 {
                    Ok(Loss::Huber(d))
                } else {
                    Err(bad())
                }
            }
        }
    }
}

impl Loss {
    fn value(&self, e: f64) -> f64 {
        match *self {
            Loss::Squared => 0.5 * e * e,
            Loss::Huber(d) => {
                if e.abs() <= d {
                    0.5 * e * e
                } else {
                    d * (e.abs() - 0.5 * d)
                }
            }
            Loss::Absolute => e.abs(),
        }
    }
    fn derivative(&self, e: f64) -> f64 {
        match *self {
            Loss::Squared => e,
            Loss::Huber(d) => e.clamp(-d, d),
            Loss::Absolute => e.signum() * if e == 0.0 { 0.0 } else { 1.0 },
        }
    }
}

/// Default learning rate: Adam's steps are about this size per weight of the model of
/// `y / rms(y)`, whose orthogonalized cores have entries of order 1.
pub const DEFAULT_LEARNING_RATE: f64 = 2e-3;
/// Default epoch limit.
pub const DEFAULT_EPOCHS: usize = 200;
/// Default epochs without a new best validation loss before stopping.
pub const DEFAULT_ADAM_PATIENCE: usize = 10;
/// Default least number of Adam steps ([`AdamParams::min_steps`]): 200 epochs of a training
/// set of 20 batches (10^4 rows at the default batch).
pub const DEFAULT_MIN_STEPS: usize = 4000;

/// Parameters of [`regress_loss`] beyond [`FitParams`] (which set the split, the batch, the
/// seed and the least-squares start).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdamParams {
    /// The loss.
    pub loss: Loss,
    /// Learning rate (> 0), relative to the targets' RMS: Adam runs on `y / rms(y)` (see
    /// [`regress_loss`]).
    pub learning_rate: f64,
    /// Most epochs (>= 1), unless [`AdamParams::min_steps`] asks for more.
    pub epochs: usize,
    /// Least number of Adam steps (mini-batches) the budget allows: a training set of `B`
    /// batches gets `max(epochs, ceil(min_steps / B))` epochs, so that small data sets,
    /// whose epochs are a step or two, are not stopped far from the optimum (early stopping
    /// on the validation loss applies either way). 0: `epochs` alone.
    pub min_steps: usize,
    /// Epochs without a new best validation loss before stopping (>= 1).
    pub patience: usize,
}

impl Default for AdamParams {
    fn default() -> Self {
        AdamParams {
            loss: Loss::Huber(1.0),
            learning_rate: DEFAULT_LEARNING_RATE,
            epochs: DEFAULT_EPOCHS,
            min_steps: DEFAULT_MIN_STEPS,
            patience: DEFAULT_ADAM_PATIENCE,
        }
    }
}

impl AdamParams {
    /// Check the fields.
    ///
    /// # Errors
    /// [`Error::InvalidParam`] naming the field out of range.
    pub fn validate(&self) -> Result<()> {
        if let Loss::Huber(d) = self.loss {
            if !(d.is_finite() && d > 0.0) {
                return Err(Error::param(
                    "loss",
                    format!("the Huber threshold must be finite and > 0, got {d}"),
                ));
            }
        }
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return Err(Error::param(
                "learning_rate",
                format!("must be finite and > 0, got {}", self.learning_rate),
            ));
        }
        if self.epochs == 0 {
            return Err(Error::param("epochs", "must be at least 1"));
        }
        if self.patience == 0 {
            return Err(Error::param("patience", "must be at least 1"));
        }
        Ok(())
    }
}

/// Mean loss over `rows`.
fn mean_loss(
    feat: &Featurizer,
    cores: &[Core],
    x: &[f64],
    y: &[f64],
    rows: &[usize],
    batch: usize,
    loss: Loss,
) -> f64 {
    let mut ws = BatchWs::default();
    let mut out = vec![0.0; batch];
    let mut s = 0.0;
    for b in rows.chunks(batch) {
        ws.load(feat, x, b);
        ws.values(cores, &mut out);
        s += b
            .iter()
            .enumerate()
            .map(|(i, &r)| loss.value(out[i] - y[r]))
            .sum::<f64>();
    }
    s / rows.len().max(1) as f64
}

/// Regression of `y` on `x` under `adam.loss`: the least-squares fit of [`regress`] refined by
/// Adam (see the module docs of this file). The report's scores are the mean losses
/// (training and validation) by epoch; `sweeps` counts epochs.
///
/// # Errors
/// As [`regress`]; [`Error::InvalidParam`] for bad `adam` fields.
pub fn regress_loss(
    domain: &Domain,
    x: &[f64],
    y: &[f64],
    params: &FitParams,
    adam: &AdamParams,
) -> Result<(TtFunction, FitReport)> {
    let start = Instant::now();
    adam.validate()?;
    // Adam's steps are absolute, so it runs on the targets in units of their RMS `s` (the
    // Huber threshold likewise) and the model is scaled back at the end: the learning rate
    // is relative to the data's scale and the fit does not depend on the targets' units
    // (least squares, the start, is linear in them). Non-finite targets leave `s = 1` and
    // are reported by `regress` with their row.
    let s = {
        let ms = y.iter().map(|v| v * v).sum::<f64>() / y.len().max(1) as f64;
        if ms.is_finite() && ms > 0.0 {
            ms.sqrt()
        } else {
            1.0
        }
    };
    let scaled: Vec<f64> = y.iter().map(|v| v / s).collect();
    let y = &scaled[..];
    let loss = match adam.loss {
        Loss::Huber(d) => Loss::Huber(d / s),
        l => l,
    };
    // A mean loss of the scaled problem in the targets' units.
    let unscale = |l: f64| match loss {
        Loss::Absolute => l * s,
        Loss::Squared | Loss::Huber(_) => l * s * s,
    };
    // The start is the least-squares fit at the largest rank: growing ranks by the squared
    // validation error is exactly what outliers would spoil.
    let ls = params.clone().initial_rank(params.max_rank);
    let (start_model, _) = regress(domain, x, y, &ls)?;
    let n = check_points(domain, x)?;
    let (mut train, val) = split(n, params.validation, params.seed);
    let val_rows: Vec<usize> = if val.is_empty() {
        train.clone()
    } else {
        val.clone()
    };
    let feat = Featurizer::new(domain, vec![None; domain.ndim()]);
    let mut cores = start_model.tt().cores();
    let (mut m1, mut m2): (Vec<Vec<f64>>, Vec<Vec<f64>>) = cores
        .iter()
        .map(|c| (vec![0.0; c.data.len()], vec![0.0; c.data.len()]))
        .unzip();
    let (b1, b2, eps) = (0.9f64, 0.999f64, 1e-8);
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed ^ 0xada0);
    let mut best = (
        mean_loss(&feat, &cores, x, y, &val_rows, params.batch, loss),
        cores.clone(),
        0usize,
    );
    let mut history = Vec::new();
    let mut ws = BatchWs::default();
    let mut f = vec![0.0; params.batch];
    let mut g = vec![0.0; params.batch];
    let mut step = 0i32;
    let mut stop = FitStop::MaxSweeps;
    let batches = train.len().div_ceil(params.batch).max(1);
    let epochs = adam.epochs.max(adam.min_steps.div_ceil(batches));
    for epoch in 1..=epochs {
        for i in (1..train.len()).rev() {
            let j = rng.random_range(0..=i);
            train.swap(i, j);
        }
        for b in train.chunks(params.batch) {
            let m = b.len();
            ws.load(&feat, x, b);
            ws.values(&cores, &mut f);
            for (s, &r) in b.iter().enumerate() {
                g[s] = loss.derivative(f[s] - y[r]) / m as f64;
            }
            step += 1;
            let (c1, c2) = (1.0 - b1.powi(step), 1.0 - b2.powi(step));
            // Gradients of every core at the same point, then one Adam step for all.
            let grads: Vec<Vec<f64>> = (0..cores.len())
                .map(|k| {
                    ws.design(&cores, k);
                    let p = cores[k].data.len();
                    (0..p)
                        .map(|j| {
                            let col = &ws.a[j * m..j * m + m];
                            col.iter().zip(&g[..m]).map(|(a, gs)| a * gs).sum()
                        })
                        .collect()
                })
                .collect();
            for (k, grad) in grads.iter().enumerate() {
                for (j, &gj) in grad.iter().enumerate() {
                    m1[k][j] = b1 * m1[k][j] + (1.0 - b1) * gj;
                    m2[k][j] = b2 * m2[k][j] + (1.0 - b2) * gj * gj;
                    let upd = adam.learning_rate * (m1[k][j] / c1) / ((m2[k][j] / c2).sqrt() + eps);
                    cores[k].data[j] -= upd;
                }
            }
        }
        let tr = mean_loss(&feat, &cores, x, y, &train, params.batch, loss);
        let va = mean_loss(&feat, &cores, x, y, &val_rows, params.batch, loss);
        history.push(SweepRecord {
            sweep: epoch,
            ranks: start_model.ranks().to_vec(),
            train: unscale(tr),
            validation: unscale(va),
            seconds: start.elapsed().as_secs_f64(),
        });
        if va < best.0 {
            best = (va, cores.clone(), epoch);
        } else if epoch - best.2 >= adam.patience {
            stop = FitStop::NoImprovement;
            break;
        }
    }
    let (va, mut cores, at) = best;
    let tr = if at == 0 {
        unscale(mean_loss(&feat, &cores, x, y, &train, params.batch, loss))
    } else {
        history[at - 1].train
    };
    let va = unscale(va);
    cores[0].data.iter_mut().for_each(|w| *w *= s);
    let counts = [train.len(), val.len()];
    super::finish(
        cores,
        domain,
        "regression",
        stop,
        [tr, va],
        counts,
        history,
        0,
        start,
    )
}
