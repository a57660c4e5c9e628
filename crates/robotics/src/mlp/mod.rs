//! A multilayer-perceptron regression baseline on [`candle`](https://docs.rs/candle-core)
//! (thesis 2.10 and appendix B.5: the neural-network peer of the TT regression
//! [`tensortrain::fit::regress`]).
//!
//! # Model
//!
//! `f(x) = m_y + s_y * (W_L h_{L-1} + b_L)`, `h_l = silu(W_l h_{l-1} + b_l)`,
//! `h_0 = (x - m_x) / s_x` (per input column), with `hidden = [n_1, .., n_{L-1}]` units
//! ([`MlpParams::hidden`], default two layers of 128) and one linear output. Inputs and
//! targets are standardized inside (means and standard deviations of the *training* split;
//! a constant column gets scale 1), so [`Mlp::predict`] takes and returns raw values.
//!
//! **Activation**: SiLU `t * sigmoid(t)` by default ([`Activation`]). It is smooth (`C^inf`),
//! so the network is a smooth function like the targets it is compared on, and it does not
//! saturate for large positive inputs as `tanh` does; ReLU fits a smooth target with a
//! piecewise-linear surface whose kinks cost accuracy. `tanh` and ReLU stay available for
//! comparison.
//!
//! # Training
//!
//! Mean squared error on standardized targets, minimized by Adam (candle-nn's `AdamW`:
//! decoupled weight decay [`MlpParams::weight_decay`], 0 by default, `beta = (0.9, 0.999)`,
//! `eps = 1e-8`) over shuffled mini-batches of [`MlpParams::batch`] samples, with a cosine
//! learning-rate schedule from [`MlpParams::learning_rate`] down to
//! [`MlpParams::min_learning_rate`] over [`MlpParams::epochs`]. A share
//! [`MlpParams::validation`] of the samples (drawn by the seed) is held out; after every
//! epoch the validation relative RMSE is computed and the weights of the best epoch are kept.
//! Weights are Glorot-uniform, biases zero, all drawn from a ChaCha8 generator of
//! [`MlpParams::seed`] (candle's own CPU generator cannot be seeded).
//!
//! # Stopping (in this order, after each epoch)
//! 1. [`MlpParams::patience`] epochs without a new best validation error;
//! 2. [`MlpParams::epochs`] epochs.
//!
//! Either way the best-validated weights are returned.
//!
//! # Layout and types
//!
//! Samples are row-major `N x d` `f64` slices, one target per row, as in
//! [`tensortrain::fit`]. Inside, the network computes in `f32` (candle's CPU backend, the
//! `gemm` crate's kernels: twice the SIMD width of `f64` and the precision every MLP library
//! trains in; the relative errors reached, `>= 1e-4`, are far above `f32` rounding). Weight
//! `l` is a row-major `n_{l-1} x n_l` tensor so that a batch `B x n_{l-1}` times it is
//! `B x n_l`.
//!
//! # Determinism
//!
//! Same seed, same bytes: the data order, the split and the initial weights come from the
//! seed; candle's CPU matmul (`gemm`) splits the output, not the inner dimension, across its
//! threads, and its reductions run in a fixed order, so the result does not depend on
//! `RAYON_NUM_THREADS` (1 and 2 threads give the same predictions bit for bit,
//! tested in `tests/mlp_threads.rs`).
//!
//! Errors are relative RMSE `||f - y|| / ||y||` (absolute RMSE when every target is 0), the
//! measure of [`tensortrain::fit::FitReport`].
//!
//! # Example
//!
//! ```
//! use robotics::mlp::{fit_mlp, MlpParams};
//!
//! // y = 2 x0 - x1 + 0.5 on a 20 x 20 grid of [-1, 1]^2.
//! let mut x = Vec::new();
//! let mut y = Vec::new();
//! for i in 0..400 {
//!     let (a, b) = ((i % 20) as f64 / 9.5 - 1.0, (i / 20) as f64 / 9.5 - 1.0);
//!     x.extend([a, b]);
//!     y.push(2.0 * a - b + 0.5);
//! }
//! let params = MlpParams { hidden: vec![16], epochs: 200, batch: 32, ..MlpParams::default() };
//! let (mlp, report) = fit_mlp(&x, 2, &y, &params)?;
//! assert!(report.validation_error < 0.05, "{report}");
//! assert!((mlp.predict(&[0.5, -0.5])?[0] - 2.0).abs() < 0.1);
//! # Ok::<(), robotics::Error>(())
//! ```

mod train;

pub use train::fit_mlp;

use crate::error::{Error, Result};
use candle_core::{DType, Device, Tensor};

/// Default hidden layers: two of 128 units (the issue's baseline).
pub const DEFAULT_HIDDEN: [usize; 2] = [128, 128];
/// Default maximum number of epochs (passes over the training split).
pub const DEFAULT_EPOCHS: usize = 300;
/// Default mini-batch size: small enough for many Adam steps per epoch on `10^4` samples,
/// large enough that the matmuls, not candle's per-operation overhead, dominate.
pub const DEFAULT_BATCH: usize = 128;
/// Default initial learning rate (Adam's usual `1e-3`).
pub const DEFAULT_LEARNING_RATE: f64 = 1e-3;
/// Default final learning rate of the cosine schedule.
pub const DEFAULT_MIN_LEARNING_RATE: f64 = 1e-5;
/// Default held-out share for early stopping (the TT regression's default too).
pub const DEFAULT_VALIDATION: f64 = 0.2;
/// Default patience: epochs without a new best validation error before stopping.
pub const DEFAULT_PATIENCE: usize = 30;
/// Rows per forward pass in [`Mlp::predict`] (bounds the activations' memory).
const PREDICT_CHUNK: usize = 8192;

/// The hidden layers' nonlinearity.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Activation {
    /// `t * sigmoid(t)`: smooth and non-saturating (the default).
    #[default]
    Silu,
    /// `tanh(t)`: smooth, saturating.
    Tanh,
    /// `max(t, 0)`: piecewise linear.
    Relu,
}

impl Activation {
    /// The name used in reports (`silu`, `tanh`, `relu`).
    pub fn name(self) -> &'static str {
        match self {
            Activation::Silu => "silu",
            Activation::Tanh => "tanh",
            Activation::Relu => "relu",
        }
    }

    fn apply(self, t: &Tensor) -> candle_core::Result<Tensor> {
        match self {
            Activation::Silu => t.silu(),
            Activation::Tanh => t.tanh(),
            Activation::Relu => t.relu(),
        }
    }
}

/// Parameters of [`fit_mlp`]; validated before training starts.
#[derive(Clone, Debug, PartialEq)]
pub struct MlpParams {
    /// Units of each hidden layer (each `>= 1`; empty means a linear model).
    pub hidden: Vec<usize>,
    /// Maximum number of epochs, `>= 1`.
    pub epochs: usize,
    /// Mini-batch size, `>= 1` (capped at the training-split size).
    pub batch: usize,
    /// Initial Adam learning rate, finite and `> 0`.
    pub learning_rate: f64,
    /// Decoupled weight decay (AdamW), finite and `>= 0`.
    pub weight_decay: f64,
    /// Held-out share of the samples for early stopping, in `(0, 1)`.
    pub validation: f64,
    /// Epochs without a new best validation error before stopping, `>= 1`.
    pub patience: usize,
    /// Seed of the split, the batch order and the initial weights.
    pub seed: u64,
    /// Final learning rate of the cosine schedule, in `(0, learning_rate]` (equal to
    /// `learning_rate` for a constant rate).
    pub min_learning_rate: f64,
    /// The hidden layers' nonlinearity.
    pub activation: Activation,
}

impl Default for MlpParams {
    fn default() -> Self {
        MlpParams {
            hidden: DEFAULT_HIDDEN.to_vec(),
            epochs: DEFAULT_EPOCHS,
            batch: DEFAULT_BATCH,
            learning_rate: DEFAULT_LEARNING_RATE,
            weight_decay: 0.0,
            validation: DEFAULT_VALIDATION,
            patience: DEFAULT_PATIENCE,
            seed: 0,
            min_learning_rate: DEFAULT_MIN_LEARNING_RATE,
            activation: Activation::Silu,
        }
    }
}

impl MlpParams {
    /// Check every field; the message names the field and its allowed range.
    pub fn validate(&self) -> Result<()> {
        if let Some(k) = self.hidden.iter().position(|&n| n == 0) {
            return Err(Error::param(
                "hidden",
                format!("hidden layer {k} has 0 units; every layer needs at least 1"),
            ));
        }
        if self.epochs == 0 {
            return Err(Error::param("epochs", "must be at least 1"));
        }
        if self.batch == 0 {
            return Err(Error::param("batch", "must be at least 1"));
        }
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return Err(Error::param(
                "learning_rate",
                format!("{} is not finite and > 0", self.learning_rate),
            ));
        }
        if !(self.min_learning_rate.is_finite()
            && self.min_learning_rate > 0.0
            && self.min_learning_rate <= self.learning_rate)
        {
            return Err(Error::param(
                "min_learning_rate",
                format!(
                    "{} is not in (0, learning_rate = {}]",
                    self.min_learning_rate, self.learning_rate
                ),
            ));
        }
        if !(self.weight_decay.is_finite() && self.weight_decay >= 0.0) {
            return Err(Error::param(
                "weight_decay",
                format!("{} is not finite and >= 0", self.weight_decay),
            ));
        }
        if !(self.validation > 0.0 && self.validation < 1.0) {
            return Err(Error::param(
                "validation",
                format!("{} is not in (0, 1)", self.validation),
            ));
        }
        if self.patience == 0 {
            return Err(Error::param("patience", "must be at least 1"));
        }
        Ok(())
    }
}

/// What [`fit_mlp`] returns beside the network.
#[derive(Clone, Debug, PartialEq)]
pub struct MlpReport {
    /// Epochs run (the returned weights are those of the best validated epoch).
    pub epochs: usize,
    /// Relative RMSE of the returned network on the training split.
    pub train_error: f64,
    /// Relative RMSE of the returned network on the held-out split.
    pub validation_error: f64,
    /// Wall time in seconds (standardization, training and the final errors).
    pub seconds: f64,
    /// The epoch (from 1) whose weights were returned.
    pub best_epoch: usize,
    /// Training and held-out sample counts.
    pub n_train: usize,
    /// Held-out samples.
    pub n_validation: usize,
    /// Every epoch, in order (learning curves).
    pub history: Vec<MlpEpoch>,
}

/// One epoch of [`fit_mlp`], as kept in [`MlpReport::history`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MlpEpoch {
    /// Epoch number, from 1.
    pub epoch: usize,
    /// Learning rate used during the epoch.
    pub learning_rate: f64,
    /// Mean squared error of the epoch's mini-batches, on standardized targets (as trained).
    pub train_loss: f64,
    /// Relative RMSE on the held-out split after the epoch.
    pub validation_error: f64,
    /// Seconds since the start of the fit.
    pub seconds: f64,
}

impl std::fmt::Display for MlpReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} epochs (best {}), train {:.3e}, validation {:.3e}, {} + {} samples, {:.2} s",
            self.epochs,
            self.best_epoch,
            self.train_error,
            self.validation_error,
            self.n_train,
            self.n_validation,
            self.seconds
        )
    }
}

/// A trained multilayer perceptron `R^d -> R` with its input and target standardization.
#[derive(Clone, Debug)]
pub struct Mlp {
    /// `(weight n_{l-1} x n_l, bias 1 x n_l)` per layer, `f32` on the CPU.
    layers: Vec<(Tensor, Tensor)>,
    activation: Activation,
    /// Per input column: mean and scale.
    x_mean: Vec<f64>,
    x_scale: Vec<f64>,
    y_mean: f64,
    y_scale: f64,
}

impl Mlp {
    /// Input dimension `d`.
    pub fn dim(&self) -> usize {
        self.x_mean.len()
    }

    /// Units per layer, input and output included (`[d, 128, 128, 1]` by default).
    pub fn widths(&self) -> Vec<usize> {
        let mut w = vec![self.dim()];
        w.extend(self.layers.iter().map(|(wt, _)| wt.dims()[1]));
        w
    }

    /// The hidden layers' nonlinearity.
    pub fn activation(&self) -> Activation {
        self.activation
    }

    /// Predictions at the rows of `x` (row-major `N x d`); an empty `x` gives an empty
    /// vector.
    ///
    /// # Errors
    /// [`Error::Shape`] when `x.len()` is not a multiple of [`Mlp::dim`];
    /// [`Error::InvalidParam`] naming the row and column of a NaN or infinite value.
    pub fn predict(&self, x: &[f64]) -> Result<Vec<f64>> {
        let d = self.dim();
        let n = check_rows("x", x, d)?;
        let mut out = Vec::with_capacity(n);
        for chunk in x.chunks(PREDICT_CHUNK * d) {
            let z = self.standardize(chunk);
            let rows = chunk.len() / d;
            let t = Tensor::from_vec(z, (rows, d), &Device::Cpu).map_err(backend)?;
            let f = forward(&self.layers, self.activation, &t)
                .and_then(|f| f.flatten_all()?.to_vec1::<f32>())
                .map_err(backend)?;
            out.extend(f.iter().map(|&v| self.y_mean + self.y_scale * v as f64));
        }
        Ok(out)
    }

    /// Standardized `f32` copy of row-major inputs.
    fn standardize(&self, x: &[f64]) -> Vec<f32> {
        let d = self.dim();
        x.iter()
            .enumerate()
            .map(|(i, &v)| ((v - self.x_mean[i % d]) / self.x_scale[i % d]) as f32)
            .collect()
    }
}

/// The network on a standardized batch `B x d`: `B x 1` standardized outputs.
fn forward(
    layers: &[(Tensor, Tensor)],
    activation: Activation,
    x: &Tensor,
) -> candle_core::Result<Tensor> {
    let mut h = x.clone();
    for (l, (w, b)) in layers.iter().enumerate() {
        h = h.matmul(w)?.broadcast_add(b)?;
        if l + 1 < layers.len() {
            h = activation.apply(&h)?;
        }
    }
    Ok(h)
}

/// A candle failure as the crate's error (candle's types stay out of the public API).
fn backend(e: candle_core::Error) -> Error {
    Error::Backend(format!("candle: {e}"))
}

/// Check a row-major batch: `x.len()` a multiple of `d`, every value finite. Returns the
/// row count.
fn check_rows(name: &'static str, x: &[f64], d: usize) -> Result<usize> {
    if !x.len().is_multiple_of(d) {
        return Err(Error::shape(format!(
            "`{name}` has {} values, not a multiple of the input dimension {d}",
            x.len()
        )));
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(Error::param(
            name,
            format!(
                "row {}, column {} is {}; remove or impute non-finite values",
                i / d,
                i % d,
                x[i]
            ),
        ));
    }
    Ok(x.len() / d)
}

/// `||f - y|| / ||y||`, or the RMSE when every target is 0.
fn relative_rmse(f: &[f64], y: &[f64]) -> f64 {
    let num: f64 = f.iter().zip(y).map(|(a, b)| (a - b) * (a - b)).sum();
    let den: f64 = y.iter().map(|b| b * b).sum();
    if den > 0.0 {
        (num / den).sqrt()
    } else {
        (num / y.len().max(1) as f64).sqrt()
    }
}

const DTYPE: DType = DType::F32;

#[cfg(test)]
mod tests;
