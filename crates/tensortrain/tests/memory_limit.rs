//! Issue 10: sizes checked against the process-wide memory limit before allocating.
//!
//! The limit is process-wide, so these tests live in a test binary of their own, where every
//! test sets the same small limit (64 MiB) and none depends on the machine's memory. The
//! unit tests beside the code use sizes above any machine's limit instead.

use tensortrain::memory;
use tensortrain::sample::{DensityKind, SampleParams, TtDistribution};
use tensortrain::ttgo::search::{top_k, SearchParams};
use tensortrain::{Error, TensorTrain};

const LIMIT: usize = 64 << 20;

fn small_limit() {
    memory::set_limit(Some(LIMIT)).unwrap();
    assert_eq!(memory::limit(), LIMIT);
}

fn too_large(r: Result<impl std::fmt::Debug, Error>, name: &str) {
    let e = r.unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, Error::TooLarge(_)), "{msg}");
    assert!(
        msg.contains(&format!("`{name}`")) && msg.contains("64 MiB"),
        "{msg}"
    );
}

#[test]
fn the_sampler_workspace_of_a_fine_grid_is_checked() {
    small_limit();
    // 128 samples per chunk times 10^5 nodes times (rank + 1) numbers: 195 MiB per chunk.
    let tt = TensorTrain::random(&[100_000], &[], 1).unwrap();
    let dist = TtDistribution::new(&tt, DensityKind::Squared).unwrap();
    too_large(dist.sample(1000, &SampleParams::default()), "grid");
    // A few samples need a proportionally smaller workspace and fit.
    assert_eq!(dist.sample(8, &SampleParams::default()).unwrap().len(), 8);
}

#[test]
fn the_beam_of_the_top_k_search_is_checked() {
    small_limit();
    let tt = TensorTrain::random(&[1000, 1000, 1000], &[8, 8], 2).unwrap();
    // At the last axis 10^4 parents times 1000 children times 2 numbers: 153 MiB.
    let wide = SearchParams::default().beam(10_000);
    too_large(top_k(&tt, &wide), "beam");
    assert_eq!(top_k(&tt, &SearchParams::default()).unwrap().len(), 1);
}
