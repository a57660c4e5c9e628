//! `Policy::act_with` allocates nothing (a counting global allocator; this test binary runs
//! one test, so no other thread allocates while counting).

use robotics::ttpi::{train, Policy, Pushing, System, TtpiParams};
use std::alloc::{GlobalAlloc, Layout, System as Sys};
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicUsize, Ordering};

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
        unsafe { Sys.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { Sys.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if counting() {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { Sys.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations of this thread while `f` runs.
fn allocations(f: impl FnOnce()) -> usize {
    ALLOCS.store(0, Ordering::SeqCst);
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCS.load(Ordering::SeqCst)
}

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
