//! Training: the split, standardization, initialization, the Adam epochs and early stopping.

use super::{
    backend, check_rows, forward, relative_rmse, Mlp, MlpEpoch, MlpParams, MlpReport, DTYPE,
};
use crate::error::{Error, Result};
use candle_core::{Device, Tensor, Var};
use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

/// Fit an MLP to samples `x` (row-major `N x d`) and targets `y` (`N`).
///
/// See the [module docs](super) for the model, the training and the stopping rules.
/// Returns the network of the best validation error and its [`MlpReport`].
///
/// # Errors
/// - [`Error::InvalidParam`] for a parameter outside its range ([`MlpParams::validate`]),
///   `d = 0`, fewer than 2 samples, or a NaN or infinite input or target (naming the row);
/// - [`Error::Shape`] when `x.len() != N d` or `y.len() != N`;
/// - [`Error::Backend`] if candle fails (out of memory).
pub fn fit_mlp(x: &[f64], d: usize, y: &[f64], params: &MlpParams) -> Result<(Mlp, MlpReport)> {
    let start = Instant::now();
    params.validate()?;
    if d == 0 {
        return Err(Error::param("d", "the input dimension must be at least 1"));
    }
    if x.is_empty() || y.is_empty() {
        return Err(Error::param("data", "no samples"));
    }
    let n = check_rows("x", x, d)?;
    if y.len() != n {
        return Err(Error::shape(format!(
            "{n} input rows but {} targets",
            y.len()
        )));
    }
    if let Some(i) = y.iter().position(|v| !v.is_finite()) {
        return Err(Error::param(
            "y",
            format!("target {i} is {}; remove or impute non-finite values", y[i]),
        ));
    }
    if n < 2 {
        return Err(Error::param(
            "data",
            "1 sample; at least 2 are needed (one to train on, one to validate on)",
        ));
    }

    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let mut order: Vec<usize> = (0..n).collect();
    order.shuffle(&mut rng);
    let n_val = ((params.validation * n as f64).round() as usize).clamp(1, n - 1);
    let (val_idx, train_idx) = order.split_at(n_val);
    let n_train = train_idx.len();

    let (x_mean, x_scale) = column_moments(x, d, train_idx);
    let ty: Vec<f64> = train_idx.iter().map(|&i| y[i]).collect();
    let (y_mean, y_scale) = moments(&ty);
    let mut mlp = Mlp {
        layers: Vec::new(),
        activation: params.activation,
        x_mean,
        x_scale,
        y_mean,
        y_scale,
    };
    let gather = |idx: &[usize]| -> (Vec<f32>, Vec<f32>) {
        let mut xs = Vec::with_capacity(idx.len() * d);
        for &i in idx {
            xs.extend(mlp.standardize(&x[i * d..(i + 1) * d]));
        }
        let ys = idx
            .iter()
            .map(|&i| ((y[i] - y_mean) / y_scale) as f32)
            .collect();
        (xs, ys)
    };
    let (train_x, train_y) = gather(train_idx);
    let (val_x, _) = gather(val_idx);
    let val_t = Tensor::from_vec(val_x, (n_val, d), &Device::Cpu).map_err(backend)?;
    let val_y: Vec<f64> = val_idx.iter().map(|&i| y[i]).collect();

    let vars = init_layers(d, &params.hidden, &mut rng)?;
    // The Vars' tensors for the graph, and detached views of the same storage for
    // evaluation without recording operations.
    let live: Vec<(Tensor, Tensor)> = vars
        .iter()
        .map(|(w, b)| (w.as_tensor().clone(), b.as_tensor().clone()))
        .collect();
    let view: Vec<(Tensor, Tensor)> = live.iter().map(|(w, b)| (w.detach(), b.detach())).collect();
    let mut opt = AdamW::new(
        vars.iter()
            .flat_map(|(w, b)| [w.clone(), b.clone()])
            .collect(),
        ParamsAdamW {
            lr: params.learning_rate,
            weight_decay: params.weight_decay,
            ..ParamsAdamW::default()
        },
    )
    .map_err(backend)?;

    let batch = params.batch.min(n_train);
    let mut perm: Vec<usize> = (0..n_train).collect();
    let mut bx = vec![0f32; n_train * d];
    let mut by = vec![0f32; n_train];
    let mut best = (f64::INFINITY, 0usize, snapshot(&view)?);
    let mut epochs = 0;
    let mut history = Vec::with_capacity(params.epochs);
    for epoch in 0..params.epochs {
        epochs = epoch + 1;
        let lr = cosine(params, epoch);
        opt.set_learning_rate(lr);
        let mut loss_sum = 0.0;
        perm.shuffle(&mut rng);
        for (k, &i) in perm.iter().enumerate() {
            bx[k * d..(k + 1) * d].copy_from_slice(&train_x[i * d..(i + 1) * d]);
            by[k] = train_y[i];
        }
        let ex = Tensor::from_slice(&bx, (n_train, d), &Device::Cpu).map_err(backend)?;
        let ey = Tensor::from_slice(&by, (n_train, 1), &Device::Cpu).map_err(backend)?;
        let mut s = 0;
        while s < n_train {
            let len = batch.min(n_train - s);
            let mut step = || -> candle_core::Result<f32> {
                let f = forward(&live, params.activation, &ex.narrow(0, s, len)?)?;
                let loss = (f - ey.narrow(0, s, len)?)?.sqr()?.mean_all()?;
                opt.backward_step(&loss)?;
                loss.to_scalar::<f32>()
            };
            loss_sum += step().map_err(backend)? as f64 * len as f64;
            s += len;
        }
        mlp.layers = view.clone();
        let val_err = relative_rmse(&predict_standardized(&mlp, &val_t)?, &val_y);
        history.push(MlpEpoch {
            epoch: epochs,
            learning_rate: lr,
            train_loss: loss_sum / n_train as f64,
            validation_error: val_err,
            seconds: start.elapsed().as_secs_f64(),
        });
        if !val_err.is_finite() {
            return Err(Error::param(
                "learning_rate",
                format!(
                    "training diverged at epoch {epochs} (validation error {val_err}); lower it"
                ),
            ));
        }
        if val_err < best.0 {
            best = (val_err, epochs, snapshot(&view)?);
        } else if epochs - best.1 >= params.patience {
            break;
        }
    }

    let (validation_error, best_epoch, layers) = best;
    mlp.layers = layers;
    let train_t = Tensor::from_vec(train_x, (n_train, d), &Device::Cpu).map_err(backend)?;
    let train_error = relative_rmse(&predict_standardized(&mlp, &train_t)?, &ty);
    let report = MlpReport {
        epochs,
        train_error,
        validation_error,
        seconds: start.elapsed().as_secs_f64(),
        best_epoch,
        n_train,
        n_validation: n_val,
        history,
    };
    Ok((mlp, report))
}

/// Raw-scale predictions at already standardized inputs.
fn predict_standardized(mlp: &Mlp, x: &Tensor) -> Result<Vec<f64>> {
    let f = forward(&mlp.layers, mlp.activation, x)
        .and_then(|f| f.flatten_all()?.to_vec1::<f32>())
        .map_err(backend)?;
    Ok(f.iter()
        .map(|&v| mlp.y_mean + mlp.y_scale * v as f64)
        .collect())
}

/// Cosine decay from `learning_rate` at epoch 0 to `min_learning_rate` at the last epoch.
fn cosine(params: &MlpParams, epoch: usize) -> f64 {
    let t = if params.epochs > 1 {
        epoch as f64 / (params.epochs - 1) as f64
    } else {
        0.0
    };
    let (hi, lo) = (params.learning_rate, params.min_learning_rate);
    lo + 0.5 * (hi - lo) * (1.0 + (std::f64::consts::PI * t).cos())
}

/// Independent copies of the current weights (not tracked by autograd).
fn snapshot(view: &[(Tensor, Tensor)]) -> Result<Vec<(Tensor, Tensor)>> {
    view.iter()
        .map(|(w, b)| Ok((w.copy()?.detach(), b.copy()?.detach())))
        .collect::<candle_core::Result<_>>()
        .map_err(backend)
}

/// Glorot-uniform weights `U(-a, a)`, `a = sqrt(6 / (fan_in + fan_out))`, zero biases.
fn init_layers(d: usize, hidden: &[usize], rng: &mut ChaCha8Rng) -> Result<Vec<(Var, Var)>> {
    let mut widths = vec![d];
    widths.extend_from_slice(hidden);
    widths.push(1);
    widths
        .windows(2)
        .map(|w| {
            let (fan_in, fan_out) = (w[0], w[1]);
            let a = (6.0 / (fan_in + fan_out) as f64).sqrt();
            let values: Vec<f32> = (0..fan_in * fan_out)
                .map(|_| (a * (2.0 * rng.random::<f64>() - 1.0)) as f32)
                .collect();
            let wt = Var::from_vec(values, (fan_in, fan_out), &Device::Cpu)?;
            let b = Var::zeros((1, fan_out), DTYPE, &Device::Cpu)?;
            Ok((wt, b))
        })
        .collect::<candle_core::Result<_>>()
        .map_err(backend)
}

/// Mean and standard deviation of a sample (scale 1 for a constant one).
fn moments(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|a| (a - mean) * (a - mean)).sum::<f64>() / n;
    let sd = var.sqrt();
    // A column constant up to rounding carries no information; scaling it up would only
    // amplify rounding noise.
    let scale = if sd > 1e3 * f64::EPSILON * mean.abs().max(f64::MIN_POSITIVE) {
        sd
    } else {
        1.0
    };
    (mean, scale)
}

/// Per-column [`moments`] of the rows `idx` of a row-major `N x d` matrix.
fn column_moments(x: &[f64], d: usize, idx: &[usize]) -> (Vec<f64>, Vec<f64>) {
    (0..d)
        .map(|k| {
            let col: Vec<f64> = idx.iter().map(|&i| x[i * d + k]).collect();
            moments(&col)
        })
        .unzip()
}
