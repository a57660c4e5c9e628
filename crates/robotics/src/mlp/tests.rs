use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `n` points uniform in `[-1, 1]^d` (row-major) and `f` at each.
fn data(n: usize, d: usize, seed: u64, f: impl Fn(&[f64]) -> f64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let x: Vec<f64> = (0..n * d).map(|_| rng.random_range(-1.0..1.0)).collect();
    let y = x.chunks_exact(d).map(f).collect();
    (x, y)
}

fn small() -> MlpParams {
    MlpParams {
        hidden: vec![32, 32],
        epochs: 150,
        batch: 32,
        learning_rate: 3e-3,
        seed: 7,
        ..MlpParams::default()
    }
}

#[test]
fn linear_target_small_relative_error() {
    let f = |x: &[f64]| 1.5 * x[0] - 2.0 * x[1] + 0.5 * x[2] + 1.0;
    let (x, y) = data(1500, 3, 1, f);
    let (mlp, report) = fit_mlp(&x, 3, &y, &small()).unwrap();
    // A linear map is inside the model class up to the curvature of SiLU, which the
    // optimizer flattens out; 1% of the signal is a loose bound on what 150 epochs reach
    // (observed about 2e-3).
    assert!(report.validation_error < 1e-2, "{report}");
    assert!(report.train_error < 1e-2, "{report}");
    let (xt, yt) = data(500, 3, 2, f);
    let err = relative_rmse(&mlp.predict(&xt).unwrap(), &yt);
    assert!(err < 1e-2, "held-out {err}");
    assert_eq!(mlp.dim(), 3);
    assert_eq!(mlp.widths(), vec![3, 32, 32, 1]);
}

#[test]
fn smooth_2d_target_order_of_magnitude_below_trivial() {
    let f = |x: &[f64]| (3.0 * x[0]).sin() * (2.0 * x[1]).cos() + 0.3;
    let (x, y) = data(3000, 2, 3, f);
    let (mlp, report) = fit_mlp(&x, 2, &y, &small()).unwrap();
    let (xt, yt) = data(1000, 2, 4, f);
    let mean = yt.iter().sum::<f64>() / yt.len() as f64;
    let trivial = relative_rmse(&vec![mean; yt.len()], &yt);
    let err = relative_rmse(&mlp.predict(&xt).unwrap(), &yt);
    assert!(
        err < 0.1 * trivial,
        "MLP {err} vs trivial {trivial} ({report})"
    );
    assert!(report.best_epoch <= report.epochs && report.best_epoch >= 1);
    assert_eq!(report.n_train + report.n_validation, 3000);
}

#[test]
fn same_seed_same_predictions_other_seed_different() {
    let f = |x: &[f64]| x[0] * x[1] - x[1];
    let (x, y) = data(400, 2, 5, f);
    let params = MlpParams {
        epochs: 10,
        ..small()
    };
    let (a, ra) = fit_mlp(&x, 2, &y, &params).unwrap();
    let (b, rb) = fit_mlp(&x, 2, &y, &params).unwrap();
    let pa = a.predict(&x).unwrap();
    let pb = b.predict(&x).unwrap();
    assert!(pa.iter().zip(&pb).all(|(p, q)| p.to_bits() == q.to_bits()));
    assert_eq!(ra.validation_error.to_bits(), rb.validation_error.to_bits());
    let other = MlpParams { seed: 8, ..params };
    let (c, _) = fit_mlp(&x, 2, &y, &other).unwrap();
    assert_ne!(c.predict(&x).unwrap(), pa);
}

#[test]
fn early_stopping_returns_the_best_validated_epoch() {
    // Pure noise targets: nothing generalizes, so the validation error stops improving
    // early and training stops after `patience` more epochs.
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let (x, _) = data(300, 2, 6, |_| 0.0);
    let y: Vec<f64> = (0..300).map(|_| rng.random_range(-1.0..1.0)).collect();
    let params = MlpParams {
        epochs: 500,
        patience: 5,
        ..small()
    };
    let (mlp, report) = fit_mlp(&x, 2, &y, &params).unwrap();
    assert!(report.epochs < 500, "{report}");
    assert_eq!(report.epochs, report.best_epoch + 5, "{report}");
    // The returned network is the best epoch's: its validation error is the report's, and
    // no epoch of the history did better.
    assert_eq!(report.history.len(), report.epochs);
    let best = &report.history[report.best_epoch - 1];
    assert_eq!(best.validation_error, report.validation_error);
    assert!(report
        .history
        .iter()
        .all(|e| e.validation_error >= report.validation_error));
    assert!(report
        .history
        .windows(2)
        .all(|w| w[1].learning_rate <= w[0].learning_rate));
    assert!(mlp.predict(&x).unwrap().iter().all(|v| v.is_finite()));
}

#[test]
fn constant_target_and_constant_column() {
    let (mut x, _) = data(200, 2, 10, |_| 0.0);
    for r in x.chunks_exact_mut(2) {
        r[1] = 4.0;
    }
    let y = vec![2.5; 200];
    let params = MlpParams {
        epochs: 50,
        ..small()
    };
    let (mlp, report) = fit_mlp(&x, 2, &y, &params).unwrap();
    // The standardized targets are all 0 (scale 1 for a constant), the constant column is
    // centred to 0 and not blown up: nothing is NaN, and Adam drives the output to the
    // constant (the initial output is O(1), i.e. 40% of 2.5; 1% is what is left of it).
    assert!(report.train_error < 1e-2, "{report}");
    assert!((mlp.predict(&[0.1, 4.0]).unwrap()[0] - 2.5).abs() < 2.5e-2);
}

#[test]
fn bad_inputs_are_errors() {
    let (x, y) = data(50, 2, 11, |x| x[0]);
    let p = small();
    let shape = |r: Result<(Mlp, MlpReport)>| matches!(r, Err(Error::Shape(_)));
    let param = |r: Result<(Mlp, MlpReport)>, name: &str| matches!(r, Err(Error::InvalidParam { name: n, .. }) if n == name);
    assert!(shape(fit_mlp(&x[..99], 2, &y, &p)));
    assert!(shape(fit_mlp(&x, 2, &y[..49], &p)));
    assert!(param(fit_mlp(&[], 2, &[], &p), "data"));
    assert!(param(fit_mlp(&x[..2], 2, &y[..1], &p), "data"));
    assert!(param(fit_mlp(&x, 0, &y, &p), "d"));
    let mut xn = x.clone();
    xn[7] = f64::NAN;
    let err = fit_mlp(&xn, 2, &y, &p).unwrap_err().to_string();
    assert!(err.contains("row 3, column 1"), "{err}");
    let mut yn = y.clone();
    yn[4] = f64::INFINITY;
    assert!(param(fit_mlp(&x, 2, &yn, &p), "y"));
    let bad = |q: MlpParams, name: &str| param(fit_mlp(&x, 2, &y, &q), name);
    assert!(bad(
        MlpParams {
            hidden: vec![8, 0],
            ..small()
        },
        "hidden"
    ));
    assert!(bad(
        MlpParams {
            epochs: 0,
            ..small()
        },
        "epochs"
    ));
    assert!(bad(
        MlpParams {
            batch: 0,
            ..small()
        },
        "batch"
    ));
    assert!(bad(
        MlpParams {
            learning_rate: f64::NAN,
            ..small()
        },
        "learning_rate"
    ));
    assert!(bad(
        MlpParams {
            min_learning_rate: 1.0,
            ..small()
        },
        "min_learning_rate"
    ));
    assert!(bad(
        MlpParams {
            weight_decay: -1.0,
            ..small()
        },
        "weight_decay"
    ));
    assert!(bad(
        MlpParams {
            validation: 1.0,
            ..small()
        },
        "validation"
    ));
    assert!(bad(
        MlpParams {
            patience: 0,
            ..small()
        },
        "patience"
    ));

    let (mlp, _) = fit_mlp(
        &x,
        2,
        &y,
        &MlpParams {
            epochs: 2,
            ..small()
        },
    )
    .unwrap();
    assert!(matches!(mlp.predict(&[0.0; 3]), Err(Error::Shape(_))));
    let err = mlp
        .predict(&[0.0, f64::NEG_INFINITY])
        .unwrap_err()
        .to_string();
    assert!(err.contains("row 0, column 1"), "{err}");
    assert!(mlp.predict(&[]).unwrap().is_empty());
}

#[test]
fn linear_model_without_hidden_layers() {
    let f = |x: &[f64]| 3.0 * x[0] - x[1];
    let (x, y) = data(500, 2, 12, f);
    let params = MlpParams {
        hidden: vec![],
        epochs: 100,
        ..small()
    };
    let (mlp, report) = fit_mlp(&x, 2, &y, &params).unwrap();
    // Exactly representable; Adam in f32 gets to 1e-3 well within 100 epochs.
    assert!(report.validation_error < 1e-3, "{report}");
    assert_eq!(mlp.widths(), vec![2, 1]);
}

#[test]
fn public_types_are_send_sync() {
    fn check<T: Send + Sync>() {}
    check::<Mlp>();
    check::<MlpParams>();
    check::<MlpReport>();
}
