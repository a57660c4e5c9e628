//! Orthogonalization, rounding and TT-SVD: dense references, exact-rank fixtures, bounds.

use super::algebra::{dense_norm, entry_tol, max_diff, pair_strategy, tt_strategy, EPS};
use super::*;
use proptest::prelude::*;

/// Householder QR gives `||Q^T Q - I||_max <= c m eps` for an `m`-row factor; `c = 32` covers
/// faer's blocked variant and the accumulation in the Gram check itself.
fn ortho_tol(m: usize) -> f64 {
    32.0 * m as f64 * EPS
}

/// Slack for comparing errors of size `tol ||T||`: the rounding itself and the dense
/// difference are accurate to a few `eps` per core and rank (backward-stable QR and SVD).
fn round_slack(t: &TensorTrain, nrm: f64) -> f64 {
    64.0 * (t.ndim() * (t.max_rank() + 1)) as f64 * EPS * nrm + 2.0 * entry_tol(t)
}

fn check_left(t: &TensorTrain, upto: usize) {
    for k in 0..upto {
        let c = t.core(k);
        assert!(
            t.is_left_orthogonal(k, ortho_tol(c.r0 * c.n)),
            "core {k} of {:?}",
            t.ranks()
        );
    }
}

fn check_right(t: &TensorTrain, from: usize) {
    for k in from..t.ndim() {
        let c = t.core(k);
        assert!(
            t.is_right_orthogonal(k, ortho_tol(c.n * c.r1)),
            "core {k} of {:?}",
            t.ranks()
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn orthogonalization_keeps_tensor(t in tt_strategy(), centre in 0usize..4) {
        let full = t.full().unwrap();
        let tol = 4.0 * entry_tol(&t) + 64.0 * (t.ndim() * (t.max_rank() + 1)) as f64 * EPS * dense_norm(&full);
        let d = t.ndim();
        let mut l = t.clone();
        l.orthogonalize_left();
        l.check_invariants().unwrap();
        check_left(&l, d - 1);
        prop_assert!(max_diff(&l.full().unwrap(), &full) <= tol);
        let mut r = t.clone();
        r.orthogonalize_right();
        check_right(&r, 1);
        prop_assert!(max_diff(&r.full().unwrap(), &full) <= tol);
        let k = centre % d;
        let mut c = t.clone();
        c.try_orthogonalize_to(k).unwrap();
        check_left(&c, k);
        check_right(&c, k + 1);
        prop_assert!(max_diff(&c.full().unwrap(), &full) <= tol);
        // The centre holds the norm; thin QR never grows a rank.
        let core_norm = dense_norm(c.core(k).data);
        prop_assert!((core_norm - dense_norm(&full)).abs() <= tol * (full.len() as f64).sqrt());
        for j in 0..=d {
            prop_assert!(c.ranks()[j] <= t.ranks()[j]);
        }
    }

    #[test]
    fn rounding_meets_its_bound(t in tt_strategy(), tol_exp in 0usize..4, cap in 1usize..4) {
        let tol = [0.0, 1e-8, 1e-3, 0.3][tol_exp];
        let full = t.full().unwrap();
        let nrm = dense_norm(&full);
        let slack = round_slack(&t, nrm);
        for max_rank in [usize::MAX, cap] {
            let (r, rep) = t.round_with_report(tol, max_rank).unwrap();
            r.check_invariants().unwrap();
            let err = dense_norm(&r.full().unwrap().iter().zip(&full).map(|(x, y)| x - y).collect::<Vec<_>>());
            // The certified error is the actual one, and it obeys tol unless capped.
            prop_assert!((err - rep.abs_error()).abs() <= slack, "err {} report {}", err, rep.abs_error());
            if max_rank == usize::MAX {
                prop_assert!(err <= tol * nrm + slack, "err {} > tol {} * {}", err, tol, nrm);
            }
            prop_assert!(r.max_rank() <= max_rank);
            prop_assert!((rep.norm - nrm).abs() <= slack);
            prop_assert_eq!(&rep.ranks_out, &r.ranks().to_vec());
            for k in 0..=t.ndim() {
                prop_assert!(r.ranks()[k] <= t.ranks()[k]);
            }
        }
    }

    #[test]
    fn sum_of_copies_rounds_back((a, _b) in pair_strategy(), c in 0.5f64..2.0) {
        // a + c a has the minimal ranks of a; rounding must find them.
        let base = a.round(1e-10, usize::MAX).unwrap();
        let s = a.add(&a.scale(c)).unwrap().round(1e-10, usize::MAX).unwrap();
        prop_assert_eq!(s.ranks(), base.ranks());
        let want: Vec<f64> = a.full().unwrap().iter().map(|x| (1.0 + c) * x).collect();
        prop_assert!(max_diff(&s.full().unwrap(), &want) <= 1e-10 * (1.0 + c) * a.norm() + 4.0 * round_slack(&a, a.norm()));
    }

    #[test]
    fn tt_svd_meets_its_bound(t in tt_strategy(), tol_exp in 0usize..3) {
        let tol = [1e-12, 1e-2, 0.3][tol_exp];
        let full = t.full().unwrap();
        let nrm = dense_norm(&full);
        let (s, rep) = tt_svd_with_report(&full, t.modes(), tol, usize::MAX).unwrap();
        s.check_invariants().unwrap();
        let err = dense_norm(&s.full().unwrap().iter().zip(&full).map(|(x, y)| x - y).collect::<Vec<_>>());
        let slack = 64.0 * (t.ndim() * full.len()) as f64 * EPS * nrm;
        prop_assert!(err <= tol * nrm + slack);
        prop_assert!((err - rep.abs_error()).abs() <= slack);
        if tol_exp == 0 {
            // Exact-rank input: the same minimal ranks as rounding the TT.
            let rounded = t.round(1e-12, usize::MAX).unwrap();
            prop_assert_eq!(s.ranks(), rounded.ranks());
        }
    }
}

/// A fixture with feasible (hence generically minimal) ranks.
fn fixture() -> TensorTrain {
    TensorTrain::random(&[3, 4, 5, 4], &[2, 3, 2], 42).unwrap()
}

#[test]
fn t_plus_t_rounds_to_rank_of_t() {
    let t = fixture();
    let (r, rep) = t
        .add(&t)
        .unwrap()
        .round_with_report(1e-10, usize::MAX)
        .unwrap();
    assert_eq!(r.ranks(), t.ranks());
    assert_eq!(rep.ranks_in, vec![1, 4, 6, 4, 1]);
    let want: Vec<f64> = t.full().unwrap().iter().map(|x| 2.0 * x).collect();
    assert!(max_diff(&r.full().unwrap(), &want) <= round_slack(&t, 2.0 * t.norm()));
    // Discarded singular values of an exact sum are rounding noise.
    assert!(rep.rel_error <= 64.0 * 4.0 * 7.0 * EPS);
}

#[test]
fn max_rank_caps_every_bond() {
    let t = TensorTrain::random(&[4; 6], &[4; 5], 3).unwrap();
    let (r, rep) = t.round_with_report(0.0, 2).unwrap();
    assert!(r.ranks().iter().all(|&x| x <= 2));
    assert!(rep.rel_error > 0.0);
    let err = t.sub(&r).unwrap().norm();
    assert!((err - rep.abs_error()).abs() <= round_slack(&t, t.norm()));
}

#[test]
fn zero_rounds_to_rank_one_zero() {
    for t in [
        fixture().scale(0.0),
        TensorTrain::constant(&[3, 2], 0.0).unwrap(),
    ] {
        let (r, rep) = t.round_with_report(1e-6, 10).unwrap();
        assert!(r.ranks().iter().all(|&x| x == 1));
        assert!(r.data().iter().all(|&x| x == 0.0));
        assert_eq!(rep.norm, 0.0);
        assert_eq!(rep.rel_error, 0.0);
    }
    let z = tt_svd(&[0.0; 24], &[2, 3, 4], 1e-6, 10).unwrap();
    assert!(z.ranks().iter().all(|&x| x == 1) && z.data().iter().all(|&x| x == 0.0));
}

#[test]
fn rounding_huge_scale() {
    let t = fixture();
    let big = t.add(&t).unwrap().scale(1e250);
    let (r, rep) = big.round_with_report(1e-10, usize::MAX).unwrap();
    assert_eq!(r.ranks(), t.ranks());
    assert!((rep.norm / (2e250 * t.norm()) - 1.0).abs() <= 64.0 * 4.0 * EPS);
    let back = r.scale(1e-250);
    let want = t.scale(2.0);
    assert!(
        back.sub(&want).unwrap().norm() <= 1e-10 * want.norm() + round_slack(&want, want.norm())
    );
}

#[test]
fn one_core_rounds_to_itself() {
    let t = TensorTrain::rank1(&[vec![1.0, -2.0, 3.0]]).unwrap();
    assert_eq!(t.round(0.1, 1).unwrap(), t);
    let s = tt_svd(&[1.0, -2.0, 3.0], &[3], 0.1, 1).unwrap();
    assert_eq!(s, t);
}

#[test]
fn tt_svd_exact_rank_fixtures() {
    // Rank 1: an outer product.
    let v = [
        vec![1.0, 2.0],
        vec![0.5, -1.0, 3.0],
        vec![2.0, 1.0, 0.0, -1.0],
    ];
    let r1 = TensorTrain::rank1(&v).unwrap();
    let full = r1.full().unwrap();
    let s = tt_svd(&full, &[2, 3, 4], 1e-12, usize::MAX).unwrap();
    assert_eq!(s.ranks(), &[1, 1, 1, 1]);
    let tol = 16.0 * 3.0 * full.len() as f64 * EPS * dense_norm(&full);
    assert!(max_diff(&s.full().unwrap(), &full) <= tol);
    // Rank 2: a sum of two outer products.
    let w = [
        vec![1.0, -1.0],
        vec![2.0, 0.0, 1.0],
        vec![1.0, 1.0, 1.0, 1.0],
    ];
    let two = r1.add(&TensorTrain::rank1(&w).unwrap()).unwrap();
    let full = two.full().unwrap();
    let s = tt_svd(&full, &[2, 3, 4], 1e-12, usize::MAX).unwrap();
    assert_eq!(s.ranks(), &[1, 2, 2, 1]);
    assert!(max_diff(&s.full().unwrap(), &full) <= tol * 2.0);
    // A capped TT-SVD reports the error it made.
    let (c, rep) = tt_svd_with_report(&full, &[2, 3, 4], 0.0, 1).unwrap();
    let err = dense_norm(
        &c.full()
            .unwrap()
            .iter()
            .zip(&full)
            .map(|(x, y)| x - y)
            .collect::<Vec<_>>(),
    );
    assert!((err - rep.abs_error()).abs() <= tol);
}

#[test]
fn tt_svd_random_dense_meets_bound() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let modes = [4, 3, 5, 2, 3];
    let data: Vec<f64> = (0..360).map(|_| standard_normal(&mut rng)).collect();
    let nrm = dense_norm(&data);
    for tol in [0.5, 0.2, 0.05, 1e-3] {
        let (s, rep) = tt_svd_with_report(&data, &modes, tol, usize::MAX).unwrap();
        let err = dense_norm(
            &s.full()
                .unwrap()
                .iter()
                .zip(&data)
                .map(|(x, y)| x - y)
                .collect::<Vec<_>>(),
        );
        let slack = 64.0 * 5.0 * 360.0 * EPS * nrm;
        assert!(err <= tol * nrm + slack, "tol {tol}: err {err}");
        assert!((err - rep.abs_error()).abs() <= slack);
    }
}

#[test]
fn bad_parameters_are_errors() {
    let t = fixture();
    for tol in [-1e-3, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            t.round(tol, 4),
            Err(Error::InvalidParam { name: "tol", .. })
        ));
        assert!(matches!(
            tt_svd(&[1.0; 4], &[2, 2], tol, 4),
            Err(Error::InvalidParam { name: "tol", .. })
        ));
    }
    assert!(matches!(
        t.round(0.1, 0),
        Err(Error::InvalidParam {
            name: "max_rank",
            ..
        })
    ));
    assert!(matches!(
        tt_svd(&[1.0; 5], &[2, 2], 0.1, 4),
        Err(Error::Shape(_))
    ));
    assert!(matches!(tt_svd(&[], &[2, 0], 0.1, 4), Err(Error::Shape(_))));
    assert!(matches!(tt_svd(&[], &[], 0.1, 4), Err(Error::Shape(_))));
    assert!(matches!(
        tt_svd(&[1.0, f64::NAN, 0.0, 1.0], &[2, 2], 0.1, 4),
        Err(Error::InvalidParam { name: "data", .. })
    ));
    let mut c = t.clone();
    assert!(c.try_orthogonalize_to(4).is_err());
    assert!(!t.is_left_orthogonal(9, 1.0));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// The workspace fast path is the same computation: bit-identical results, also when one
    /// workspace serves TTs of different shapes in turn.
    #[test]
    fn round_with_workspace_is_bit_identical((a, b) in pair_strategy(), t in tt_strategy(), cap in 1usize..4) {
        let mut ws = RoundWorkspace::new();
        for x in [&a, &t, &b, &a] {
            for max_rank in [usize::MAX, cap] {
                let want = x.round(1e-8, max_rank).unwrap();
                prop_assert_eq!(&x.round_with(1e-8, max_rank, &mut ws).unwrap(), &want);
            }
        }
    }
}

#[test]
fn round_with_rejects_bad_parameters() {
    let mut ws = RoundWorkspace::new();
    let t = fixture();
    assert!(t.round_with(-1.0, 3, &mut ws).is_err());
    assert!(t.round_with(f64::NAN, 3, &mut ws).is_err());
    assert!(t.round_with(0.1, 0, &mut ws).is_err());
    // The workspace is still usable afterwards.
    assert_eq!(
        t.round_with(0.0, 3, &mut ws).unwrap(),
        t.round(0.0, 3).unwrap()
    );
}

/// Bench-like shapes, larger than the proptest ones (ranks cross the QR panel width):
/// rounding `A + B` back to the rank of `A` reports the actual error, and `A + A` recovers
/// `A`'s ranks and `2 A` to working accuracy.
#[test]
fn sum_of_wide_rank_tts_rounds_with_certified_error() {
    let (d, n, r) = (5, 6, 20);
    let a = TensorTrain::random(&vec![n; d], &vec![r; d - 1], 3).unwrap();
    let b = TensorTrain::random(&vec![n; d], &vec![r; d - 1], 4).unwrap();
    let s = a.add(&b).unwrap();
    let (out, rep) = s.round_with_report(0.0, r).unwrap();
    let err = out.sub(&s).unwrap().norm();
    let nrm = s.norm();
    let slack = 64.0 * (d * (2 * r + 1)) as f64 * EPS * nrm;
    assert!(
        (err - rep.abs_error()).abs() <= slack,
        "err {err} report {}",
        rep.abs_error()
    );
    let aa = a.add(&a).unwrap();
    let back = aa.round(1e-12, usize::MAX).unwrap();
    let minimal = a.round(1e-12, usize::MAX).unwrap();
    assert_eq!(back.ranks(), minimal.ranks());
    assert!(back.sub(&aa).unwrap().norm() <= 1e-12 * aa.norm() + slack);
}
