//! candle's CPU matmul reads its thread count from `RAYON_NUM_THREADS` at every call; this
//! file is its own process with a single test, so setting the variable races with nothing.
//! The fit must give the same bytes on 1 and 2 threads.

use robotics::mlp::{fit_mlp, MlpParams};

#[test]
fn same_bytes_on_one_and_two_threads() {
    // Large enough layers and batches that gemm really splits the work across threads.
    let n = 2000;
    let d = 4;
    let x: Vec<f64> = (0..n * d)
        .map(|i| ((i * 7919) % 1000) as f64 / 500.0 - 1.0)
        .collect();
    let y: Vec<f64> = x
        .chunks_exact(d)
        .map(|r| (r[0] * r[1]).sin() + r[2] * r[3])
        .collect();
    let params = MlpParams {
        hidden: vec![128, 128],
        epochs: 3,
        batch: 256,
        seed: 3,
        ..MlpParams::default()
    };
    let run = |threads: &str| {
        std::env::set_var("RAYON_NUM_THREADS", threads);
        let (mlp, report) = fit_mlp(&x, d, &y, &params).unwrap();
        (mlp.predict(&x).unwrap(), report.validation_error)
    };
    let (p1, v1) = run("1");
    let (p2, v2) = run("2");
    std::env::remove_var("RAYON_NUM_THREADS");
    assert_eq!(v1.to_bits(), v2.to_bits());
    assert!(p1.iter().zip(&p2).all(|(a, b)| a.to_bits() == b.to_bits()));
}
