use super::*;
use crate::tt::tt_svd;

fn dense_min_max(tt: &TensorTrain) -> (f64, f64) {
    let full = tt.full().unwrap();
    let min = full.iter().copied().fold(f64::INFINITY, f64::min);
    let max = full.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (min, max)
}

/// Multi-indices of the smallest and the largest dense entry.
fn dense_argmin_argmax(tt: &TensorTrain) -> (Vec<usize>, Vec<usize>) {
    let full = tt.full().unwrap();
    let (mut lo, mut hi) = (0, 0);
    for (j, &v) in full.iter().enumerate() {
        if v < full[lo] {
            lo = j;
        }
        if v > full[hi] {
            hi = j;
        }
    }
    let unflat = |mut j: usize| {
        let mut idx = vec![0; tt.ndim()];
        for k in (0..tt.ndim()).rev() {
            idx[k] = j % tt.modes()[k];
            j /= tt.modes()[k];
        }
        idx
    };
    (unflat(lo), unflat(hi))
}

/// A beam that covers all prefixes of length `d - 1`, for exact searches; the shifted TT
/// has the same modes.
fn exact_params(tt: &TensorTrain) -> SearchParams {
    let m = tt.modes();
    SearchParams::default().beam(m[..m.len() - 1].iter().product::<usize>().max(1))
}

#[test]
fn extrema_equal_the_brute_force_min_and_max() {
    let shapes: &[(&[usize], &[usize])] = &[
        (&[9], &[]),
        (&[3, 4, 5], &[2, 3]),
        (&[1, 5, 4], &[1, 3]),
        (&[4, 3, 3, 4], &[3, 3, 2]),
    ];
    for &(modes, ranks) in shapes {
        for seed in 0..16 {
            // Random TTs have entries of both signs; the shift makes the maximum (seed even)
            // or the minimum (seed odd) the entry of largest magnitude.
            let base = TensorTrain::random(modes, ranks, seed).unwrap();
            let shift = if seed % 2 == 0 { 0.3 } else { -0.3 };
            let tt = base.add_scalar(shift * dense_min_max(&base).1.abs());
            let e = extrema(&tt, &exact_params(&tt)).unwrap();
            let (imin, imax) = dense_argmin_argmax(&tt);
            assert_eq!(e.min.idx, imin, "modes {modes:?} seed {seed}");
            assert_eq!(e.max.idx, imax, "modes {modes:?} seed {seed}");
            assert_eq!(e.min.value, tt.eval(&imin));
            assert_eq!(e.max.value, tt.eval(&imax));
        }
    }
}

#[test]
fn extrema_of_a_negative_tt() {
    let tt = TensorTrain::random(&[4, 5, 3], &[3, 2], 42).unwrap();
    let (_, max) = dense_min_max(&tt);
    let neg = tt.add_scalar(-(max.abs() + 1.0));
    let e = extrema(&neg, &exact_params(&neg)).unwrap();
    assert!(dense_min_max(&neg).1 < 0.0);
    let (imin, imax) = dense_argmin_argmax(&neg);
    assert_eq!((e.min.idx, e.max.idx), (imin, imax));
}

#[test]
fn argmax_abs_value_is_evaluated_on_the_tt() {
    let tt = TensorTrain::random(&[5, 6, 4], &[3, 3], 8).unwrap();
    let c = argmax_abs(&tt, &exact_params(&tt).top_k(3)).unwrap();
    let full = tt.full().unwrap();
    let want = full.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!((c.value.abs() - want).abs() <= 4.0 * f64::EPSILON * want);
    assert_eq!(c.value, tt.eval(&c.idx));
}

#[test]
fn normalize_maps_the_extrema_to_lo_and_hi() {
    for seed in 0..12 {
        let tt = TensorTrain::random(&[4, 5, 3, 4], &[3, 4, 3], 300 + seed).unwrap();
        let e = extrema(&tt, &exact_params(&tt)).unwrap();
        for (lo, hi) in [(1.0, 2.0), (0.0, 1.0), (-5.0, 1e3)] {
            let n = normalize(&tt, &e, lo, hi).unwrap();
            // Evaluation of s P + c through the cores of the sum: a few ulps per core and
            // rank, relative to the largest term, |s| max|P| or |c|.
            let s = (hi - lo) / (e.max.value - e.min.value);
            let c = lo - s * e.min.value;
            let scale = s.abs() * e.max.value.abs().max(e.min.value.abs()) + c.abs();
            let tol = 64.0 * f64::EPSILON * (n.ndim() * n.max_rank()) as f64 * scale;
            assert!((n.eval(&e.min.idx) - lo).abs() <= tol, "seed {seed}");
            assert!((n.eval(&e.max.idx) - hi).abs() <= tol, "seed {seed}");
            let full = n.full().unwrap();
            assert!(full.iter().all(|&v| v >= lo - tol && v <= hi + tol));
        }
    }
}

#[test]
fn normalize_rejects_bad_bounds_and_constant_tts() {
    let tt = TensorTrain::random(&[3, 3], &[2], 1).unwrap();
    let e = extrema(&tt, &SearchParams::default()).unwrap();
    let name = |r: Result<TensorTrain>| match r {
        Err(Error::InvalidParam { name, .. }) => name,
        other => panic!("expected a parameter error, got {other:?}"),
    };
    assert_eq!(name(normalize(&tt, &e, 1.0, 1.0)), "lo, hi");
    assert_eq!(name(normalize(&tt, &e, 2.0, 1.0)), "lo, hi");
    assert_eq!(name(normalize(&tt, &e, f64::NAN, 1.0)), "lo, hi");
    assert_eq!(name(normalize(&tt, &e, 0.0, f64::INFINITY)), "lo, hi");
    let flat = TensorTrain::constant(&[3, 4], 2.5).unwrap();
    let ef = extrema(&flat, &SearchParams::default()).unwrap();
    assert_eq!(ef.min.value, 2.5);
    assert_eq!(ef.max.value, 2.5);
    let err = normalize(&flat, &ef, 0.0, 1.0).unwrap_err();
    assert!(err.to_string().contains("constant"), "{err}");
}

#[test]
fn extrema_of_an_exact_rank_fixture() {
    // P(x, y) = x - y on a 5 x 5 grid (rank 2): min at (0, 4) = -4, max at (4, 0) = 4.
    let m: Vec<f64> = (0..25).map(|t| (t / 5) as f64 - (t % 5) as f64).collect();
    let tt = tt_svd(&m, &[5, 5], 0.0, 2).unwrap();
    let e = extrema(&tt, &SearchParams::default()).unwrap();
    assert_eq!(e.min.idx, vec![0, 4]);
    assert_eq!(e.max.idx, vec![4, 0]);
    assert!((e.min.value + 4.0).abs() < 1e-12 && (e.max.value - 4.0).abs() < 1e-12);
}
