//! Helpers shared by the crate's unit tests.

/// Run `f` in a fresh rayon pool of `threads` worker threads.
///
/// The global pool has as many threads as the machine has cores (or `RAYON_NUM_THREADS`),
/// possibly one; a test of "threads do not matter" compares `in_pool(1, ..)` with
/// `in_pool(2, ..)`, which differ on every machine.
pub(crate) fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a rayon pool for a test")
        .install(f)
}

/// The bit patterns of `v`, to compare floats exactly (`-0` and `+0`, NaN payloads).
pub(crate) fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}
