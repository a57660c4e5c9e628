use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tensortrain::basis::BasisKind;
use tensortrain::fit::{fit_density, FitParams};
use tensortrain::{Axis, Domain};
fn main() {
    let mut r = ChaCha8Rng::seed_from_u64(1);
    let mut x = Vec::new();
    for _ in 0..4000 {
        let x0: f64 = r.random_range(-0.9..0.9);
        x.extend([
            x0,
            0.9 * x0 * x0 - 0.45 + 0.08 * (2.0 * r.random::<f64>() - 1.0),
        ]);
    }
    let lam: f64 = std::env::args().nth(1).unwrap().parse().unwrap();
    let dom = Domain::new(vec![
        Axis::basis(
            BasisKind::BSpline { degree: 3 },
            -1.05,
            1.05,
            40
        )
        .unwrap();
        2
    ])
    .unwrap();
    let p = FitParams::default().max_rank(12).smoothness(lam).seed(1);
    let (_, rep) = fit_density(&dom, &x, &p, None).unwrap();
    for h in &rep.history {
        println!(
            "sweep {} ranks {:?} train {:.4} val {:.4}",
            h.sweep, h.ranks, h.train, h.validation
        );
    }
}
