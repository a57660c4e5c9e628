//! `Policy::act_with` allocates nothing (a counting global allocator; this test binary runs
//! one test, so no other thread allocates while counting).

use robotics::ttpi::{train, Policy, Pushing, System, TtpiParams};
use std::ops::ControlFlow;

mod support;

use support::allocations;

#[test]
fn acting_on_one_state_does_not_allocate() {
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8; 10]))) > 0);
    let sys = Pushing::new();
    let params = TtpiParams::for_system("pushing")
        .max_iterations(2)
        .test_starts(0);
    let rep = train(&sys, &params, None, None, &mut |_, _| {
        ControlFlow::Continue(())
    })
    .unwrap();
    let mut p = Policy::new(rep.state.advantage, sys.state_axes().len(), params.beam).unwrap();
    let mut ws = p.workspace(1);
    let mut a = [0.0; 3];
    let states = [
        [0.1, -0.2, 0.3, -0.065, 0.01, 1.0],
        [-0.45, 0.33, -2.9, -0.09, -0.05, 3.0],
    ];
    // Grid actions, then with the continuous actions refined between nodes (each after one
    // uncounted call).
    for refine in [false, true] {
        p.set_refine(refine);
        p.act_with(&states[0], &mut ws, &mut a);
        let n = allocations(|| {
            for _ in 0..100 {
                for s in &states {
                    std::hint::black_box(p.act_with(s, &mut ws, &mut a));
                }
            }
        });
        assert_eq!(n, 0, "refine {refine}");
    }
}
