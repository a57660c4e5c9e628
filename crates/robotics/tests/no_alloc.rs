//! The ergodic control steps allocate nothing (a counting global allocator).

use robotics::ergodic::{
    fourier_coefficients, Basis, CoefficientParams, Dynamics, ErgodicController, ErgodicParams,
    NaiveController,
};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use tensortrain::gmm::Gmm;

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    /// Whether allocations of this thread are counted: only the thread under test's, so that
    /// the test harness (which prints a "running for over 60 seconds" notice from its own
    /// thread on a slow machine) cannot spoil the count.
    static COUNTING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

fn counting() -> bool {
    COUNTING.try_with(|c| c.get()).unwrap_or(false)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if counting() {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if counting() {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f` on this thread.
fn count<F: FnMut()>(mut f: F) -> usize {
    ALLOCS.store(0, Ordering::SeqCst);
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCS.load(Ordering::SeqCst)
}

#[test]
fn control_steps_do_not_allocate() {
    // The counter sees allocations.
    assert!(count(|| drop(std::hint::black_box(vec![1u8; 10]))) > 0);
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
        let n = count(|| {
            for _ in 0..200 {
                ctl.step(&x, &mut u).unwrap();
                ctl.advance(&mut x, &u);
            }
        });
        assert_eq!(n, 0, "d={d}: {n} allocations in 200 TT steps");
        if d <= 4 {
            let mut naive = NaiveController::from_coefficients(&coeffs, &params).unwrap();
            naive.step(&x, &mut u).unwrap();
            let n = count(|| {
                for _ in 0..50 {
                    naive.step(&x, &mut u).unwrap();
                    naive.advance(&mut x, &u);
                }
            });
            assert_eq!(n, 0, "d={d}: {n} allocations in 50 naive steps");
        }
    }
}
