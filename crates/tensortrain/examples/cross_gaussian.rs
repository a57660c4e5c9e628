//! Approximate a 10-D Gaussian mixture by TT-cross, check it on fresh random points, round it,
//! and integrate it. Run: `cargo run --release -p tensortrain --example cross_gaussian`.

use rand::{Rng, SeedableRng};
use tensortrain::cross::{cross_on_domain, CrossParams};
use tensortrain::func::PointFn;
use tensortrain::{Domain, Result};

fn main() -> Result<()> {
    let d = 10;
    let centers = [
        vec![-0.4; d],
        vec![0.3; d],
        (0..d).map(|k| 0.05 * k as f64 - 0.2).collect(),
    ];
    let g = |x: &[f64]| -> f64 {
        centers
            .iter()
            .map(|c| {
                let r2: f64 = x.iter().zip(c).map(|(a, b)| (a - b) * (a - b)).sum();
                (-r2 / (2.0 * 0.25)).exp()
            })
            .sum()
    };
    let f = PointFn::new(d, &g);
    let domain = Domain::uniform(d, -1.0, 1.0, 64)?;
    let params = CrossParams::default().tolerance(1e-8).seed(1);
    let (tt, report) = cross_on_domain(&domain, &f, &params, None)?;
    println!("cross: {report}");

    // Independent check on 2000 random grid points.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let idx: Vec<usize> = (0..2000 * d).map(|_| rng.random_range(0..64)).collect();
    let approx = tt.try_eval_batch(&idx)?;
    let (mut num, mut den) = (0.0, 0.0);
    for (row, a) in idx.chunks_exact(d).zip(&approx) {
        let y = g(&domain.point(row));
        num += (y - a) * (y - a);
        den += y * y;
    }
    println!(
        "relative error on 2000 fresh points: {:.2e}",
        (num / den).sqrt()
    );

    let rounded = tt.round(1e-6, usize::MAX)?;
    println!(
        "rounded to 1e-6: ranks {:?} -> {:?}",
        tt.ranks(),
        rounded.ranks()
    );

    // Trapezoid integral over [-1, 1]^10.
    let weights: Vec<Vec<f64>> = domain.axes().iter().map(|a| a.weights()).collect();
    println!("integral over [-1, 1]^{d}: {:.6}", tt.integrate(&weights)?);
    Ok(())
}
