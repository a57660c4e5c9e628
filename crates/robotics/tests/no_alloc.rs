//! The ergodic control steps allocate nothing (a counting global allocator).

use robotics::ergodic::{
    fourier_coefficients, Basis, CoefficientParams, Dynamics, ErgodicController, ErgodicParams,
    NaiveController,
};
use tensortrain::gmm::Gmm;

mod support;

use support::allocations;

#[test]
fn control_steps_do_not_allocate() {
    // The counter sees allocations.
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8; 10]))) > 0);
    for (d, dynamics) in [
        (2, Dynamics::FirstOrder),
        (4, Dynamics::SecondOrder { damping: 5.0 }),
        (6, Dynamics::FirstOrder),
    ] {
        let gmm = Gmm::random_reference(d, 3, 0.01, (0.3, 0.7), 5).unwrap();
        let basis = Basis::cube(d, 0.0, 1.0, 8).unwrap();
        let (coeffs, _) =
            fourier_coefficients(&gmm, &basis, &CoefficientParams::for_basis(8)).unwrap();
        let params = ErgodicParams {
            dynamics,
            ..ErgodicParams::default()
        };
        let mut ctl = ErgodicController::new(&coeffs, &params).unwrap();
        let mut x = vec![0.5; params.state_len(d)];
        x[d..].iter_mut().for_each(|v| *v = 0.0);
        let mut u = vec![0.0; d];
        // Warm-up covers several roundings (rank growth to the cap).
        for _ in 0..100 {
            ctl.step(&x, &mut u).unwrap();
            ctl.advance(&mut x, &u);
        }
        let n = allocations(|| {
            for _ in 0..200 {
                ctl.step(&x, &mut u).unwrap();
                ctl.advance(&mut x, &u);
            }
        });
        assert_eq!(n, 0, "d={d}: {n} allocations in 200 TT steps");
        if d <= 4 {
            let mut naive = NaiveController::from_coefficients(&coeffs, &params).unwrap();
            naive.step(&x, &mut u).unwrap();
            let n = allocations(|| {
                for _ in 0..50 {
                    naive.step(&x, &mut u).unwrap();
                    naive.advance(&mut x, &u);
                }
            });
            assert_eq!(n, 0, "d={d}: {n} allocations in 50 naive steps");
        }
    }
}
