//! Algebra and reductions against dense references (`full()`), on small random shapes.

use super::*;
use proptest::prelude::*;

pub(super) const EPS: f64 = f64::EPSILON;

/// Random TT with d in 1..=4, modes in 1..=4, inner ranks in 1..=3 (seeded by proptest).
pub(super) fn tt_strategy() -> impl Strategy<Value = TensorTrain> {
    (1usize..=4)
        .prop_flat_map(|d| {
            (
                prop::collection::vec(1usize..=4, d),
                prop::collection::vec(1usize..=3, d - 1),
                any::<u64>(),
            )
        })
        .prop_map(|(m, r, s)| TensorTrain::random(&m, &r, s).unwrap())
}

/// Two random TTs of the same modes (independent ranks and seeds).
pub(super) fn pair_strategy() -> impl Strategy<Value = (TensorTrain, TensorTrain)> {
    (1usize..=4)
        .prop_flat_map(|d| {
            (
                prop::collection::vec(1usize..=4, d),
                prop::collection::vec(1usize..=3, d - 1),
                prop::collection::vec(1usize..=3, d - 1),
                any::<u64>(),
            )
        })
        .prop_map(|(m, ra, rb, s)| {
            (
                TensorTrain::random(&m, &ra, s).unwrap(),
                TensorTrain::random(&m, &rb, s.wrapping_add(1)).unwrap(),
            )
        })
}

/// Rounding-error scale of evaluating `tt` entrywise: each entry is a chain of `d`
/// vector-matrix products of length <= r, so its error is at most `gamma_{d (r+1)}` times the
/// same chain on absolute values (Higham, ch. 3); we take the max of that chain over entries,
/// times a factor 4 for the dense reference computed on the other side of the comparison.
pub(super) fn entry_tol(tt: &TensorTrain) -> f64 {
    let abs_cores: Vec<Core> = tt
        .cores()
        .into_iter()
        .map(|mut c| {
            c.data.iter_mut().for_each(|x| *x = x.abs());
            c
        })
        .collect();
    let abs = TensorTrain::from_cores(abs_cores).unwrap().full().unwrap();
    let scale = abs.iter().fold(0.0f64, |m, x| m.max(*x));
    let work = (tt.ndim() * (tt.max_rank() + 1)) as f64;
    4.0 * work * EPS * scale.max(f64::MIN_POSITIVE)
}

pub(super) fn dense_norm(a: &[f64]) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

pub(super) fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

/// C-order multi-index of flat position `p`.
pub(super) fn unravel(mut p: usize, modes: &[usize]) -> Vec<usize> {
    let mut idx = vec![0; modes.len()];
    for k in (0..modes.len()).rev() {
        idx[k] = p % modes[k];
        p /= modes[k];
    }
    idx
}

/// Dense weighted contraction over `axes` (weights[j] on axes[j]), C order over the rest.
fn dense_contract(full: &[f64], modes: &[usize], axes: &[usize], weights: &[Vec<f64>]) -> Vec<f64> {
    let kept: Vec<usize> = (0..modes.len()).filter(|k| !axes.contains(k)).collect();
    let kept_modes: Vec<usize> = kept.iter().map(|&k| modes[k]).collect();
    let mut out = vec![0.0; kept_modes.iter().product()];
    for (p, v) in full.iter().enumerate() {
        let idx = unravel(p, modes);
        let w: f64 = axes
            .iter()
            .zip(weights)
            .map(|(&k, wk)| wk[idx[k]])
            .product();
        let q = kept.iter().fold(0usize, |acc, &k| acc * modes[k] + idx[k]);
        out[q] += w * v;
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn add_sub_scale_match_dense((a, b) in pair_strategy(), c in -3.0f64..3.0) {
        let (fa, fb) = (a.full().unwrap(), b.full().unwrap());
        let tol = entry_tol(&a) + entry_tol(&b);
        let s = a.add(&b).unwrap();
        s.check_invariants().unwrap();
        let want: Vec<f64> = fa.iter().zip(&fb).map(|(x, y)| x + y).collect();
        prop_assert!(max_diff(&s.full().unwrap(), &want) <= tol);
        let want: Vec<f64> = fa.iter().zip(&fb).map(|(x, y)| x - y).collect();
        prop_assert!(max_diff(&a.sub(&b).unwrap().full().unwrap(), &want) <= tol);
        let want: Vec<f64> = fa.iter().map(|x| c * x).collect();
        prop_assert!(max_diff(&a.scale(c).full().unwrap(), &want) <= c.abs() * tol);
        let mut m = a.clone();
        m.scale_in_place(c);
        prop_assert_eq!(&m, &a.scale(c));
        let want: Vec<f64> = fa.iter().map(|x| x + c).collect();
        let p = a.add_scalar(c);
        prop_assert!(max_diff(&p.full().unwrap(), &want) <= tol + 4.0 * EPS * c.abs());
        // Ranks: add sums inner ranks, add_scalar adds one.
        for k in 1..a.ndim() {
            prop_assert_eq!(s.ranks()[k], a.ranks()[k] + b.ranks()[k]);
            prop_assert_eq!(p.ranks()[k], a.ranks()[k] + 1);
        }
    }

    #[test]
    fn hadamard_matches_dense((a, b) in pair_strategy()) {
        let h = a.hadamard(&b).unwrap();
        h.check_invariants().unwrap();
        let want: Vec<f64> = a.full().unwrap().iter().zip(&b.full().unwrap()).map(|(x, y)| x * y).collect();
        prop_assert!(max_diff(&h.full().unwrap(), &want) <= entry_tol(&h));
        for k in 0..=a.ndim() {
            prop_assert_eq!(h.ranks()[k], a.ranks()[k] * b.ranks()[k]);
        }
    }

    #[test]
    fn dot_norm_sum_mean_match_dense((a, b) in pair_strategy()) {
        let (fa, fb) = (a.full().unwrap(), b.full().unwrap());
        let n = fa.len() as f64;
        // A reduction of N entries each within entry_tol, plus N-term summation error.
        let scale_a = fa.iter().map(|x| x.abs()).sum::<f64>() + n * entry_tol(&a);
        let want_dot: f64 = fa.iter().zip(&fb).map(|(x, y)| x * y).sum();
        let abs_dot: f64 = fa.iter().zip(&fb).map(|(x, y)| (x * y).abs()).sum();
        let tol_dot = n * (entry_tol(&a) * fb.iter().fold(0.0f64, |m, x| m.max(x.abs()))
            + entry_tol(&b) * fa.iter().fold(0.0f64, |m, x| m.max(x.abs())))
            + 4.0 * n * EPS * abs_dot;
        prop_assert!((a.dot(&b).unwrap() - want_dot).abs() <= tol_dot);
        prop_assert!((a.dot(&b).unwrap() - b.dot(&a).unwrap()).abs() <= 2.0 * tol_dot);
        let nrm = dense_norm(&fa);
        prop_assert!((a.norm() - nrm).abs() <= n.sqrt() * entry_tol(&a) + 16.0 * EPS * nrm * a.ndim() as f64);
        prop_assert!((a.log_norm() - nrm.ln()).abs() <= 1e-12 * (1.0 + nrm.ln().abs()) + (n.sqrt() * entry_tol(&a)) / nrm);
        let sum: f64 = fa.iter().sum();
        prop_assert!((a.sum() - sum).abs() <= 2.0 * n * EPS * scale_a + n * entry_tol(&a));
        prop_assert!((a.mean() - sum / n).abs() <= (2.0 * n * EPS * scale_a + n * entry_tol(&a)) / n);
    }

    #[test]
    fn norm_of_difference_with_itself_is_tiny(a in tt_strategy()) {
        // A Gram recursion would leave sqrt(eps) ||a||; the QR sweep leaves O(eps d r) ||a||.
        let z = a.sub(&a).unwrap();
        prop_assert!(z.norm() <= 32.0 * (a.ndim() * (2 * a.max_rank() + 1)) as f64 * EPS * a.norm());
    }

    #[test]
    fn contractions_match_dense(a in tt_strategy(), mask in any::<u8>(), wseed in any::<u64>()) {
        let d = a.ndim();
        let mut axes: Vec<usize> = (0..d).filter(|k| mask & (1 << k) != 0).collect();
        if axes.len() == d {
            axes.pop();
        }
        axes.reverse(); // any order is allowed
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(wseed);
        let weights: Vec<Vec<f64>> = axes.iter().map(|&k| (0..a.modes()[k]).map(|_| standard_normal(&mut rng)).collect()).collect();
        let full = a.full().unwrap();
        let abs_full: Vec<f64> = full.iter().map(|x| x.abs()).collect();
        let absw: Vec<Vec<f64>> = weights.iter().map(|w| w.iter().map(|x| x.abs()).collect()).collect();
        let ones: Vec<Vec<f64>> = axes.iter().map(|&k| vec![1.0; a.modes()[k]]).collect();
        let n = full.len() as f64;
        for (w, aw) in [(&weights, &absw), (&ones, &ones)] {
            let got = if std::ptr::eq(w, &ones) { a.sum_axes(&axes).unwrap() } else { a.contract_axes(&axes, w).unwrap() };
            got.check_invariants().unwrap();
            let want = dense_contract(&full, a.modes(), &axes, w);
            let scale = dense_contract(&abs_full, a.modes(), &axes, aw);
            let wmax: f64 = aw.iter().map(|v| v.iter().sum::<f64>()).product();
            let tol = n * EPS * 4.0 * scale.iter().fold(0.0f64, |m, x| m.max(*x)) + wmax * entry_tol(&a) + entry_tol(&got);
            prop_assert!(max_diff(&got.full().unwrap(), &want) <= tol, "axes {:?}", axes);
        }
        // Full quadrature equals dense weighted sum; sum of a marginal equals the sum.
        let all_w: Vec<Vec<f64>> = (0..d).map(|k| (0..a.modes()[k]).map(|i| 0.5 + i as f64).collect()).collect();
        let all_axes: Vec<usize> = (0..d).collect();
        let want: f64 = dense_contract(&full, a.modes(), &all_axes, &all_w)[0];
        let scale: f64 = dense_contract(&abs_full, a.modes(), &all_axes, &all_w)[0];
        let wsum: f64 = all_w.iter().map(|v| v.iter().sum::<f64>()).product();
        prop_assert!((a.integrate(&all_w).unwrap() - want).abs() <= 4.0 * n * EPS * scale + wsum * entry_tol(&a));
        if !axes.is_empty() {
            let marg = a.sum_axes(&axes).unwrap();
            prop_assert!((marg.sum() - a.sum()).abs() <= 8.0 * n * EPS * scale.max(1.0) + n * entry_tol(&a));
        }
    }
}

#[test]
fn huge_and_tiny_norms_do_not_overflow() {
    let t = TensorTrain::random(&[3, 4, 5, 3], &[2, 3, 2], 5).unwrap();
    let base = t.norm();
    // All of the scale in one core: its entries are ~1e200, squares overflow.
    for c in [1e200, 1e-200, 1e300] {
        let big = t.scale(c);
        let rel = (big.norm() / (c * base) - 1.0).abs();
        assert!(rel <= 64.0 * EPS, "scale {c}: relative error {rel}");
    }
    // The scale spread over 10 cores (1e40 each): the norm 1e400 overflows f64, its log not.
    let mut cores = TensorTrain::random(&[3; 10], &[2; 9], 8).unwrap().cores();
    let base_log = TensorTrain::from_cores(cores.clone()).unwrap().log_norm();
    for c in &mut cores {
        c.data.iter_mut().for_each(|x| *x *= 1e40);
    }
    let spread = TensorTrain::from_cores(cores).unwrap();
    let want = base_log + 400.0 * std::f64::consts::LN_10;
    assert!((spread.log_norm() - want).abs() <= 64.0 * EPS * want.abs());
    assert_eq!(spread.norm(), f64::INFINITY);
    // 1e200 spread over 10 cores: representable, finite and accurate.
    let mut cores = TensorTrain::random(&[3; 10], &[2; 9], 8).unwrap().cores();
    let base = TensorTrain::from_cores(cores.clone()).unwrap().norm();
    for c in &mut cores {
        c.data.iter_mut().for_each(|x| *x *= 1e20);
    }
    let n = TensorTrain::from_cores(cores).unwrap().norm();
    assert!((n / (base * 1e200) - 1.0).abs() <= 64.0 * 10.0 * EPS);
    assert_eq!(TensorTrain::constant(&[2, 3], 0.0).unwrap().norm(), 0.0);
    assert_eq!(
        TensorTrain::constant(&[2, 3], 0.0).unwrap().log_norm(),
        f64::NEG_INFINITY
    );
}

#[test]
fn mean_of_many_axes_does_not_overflow() {
    // prod n = 50^200 overflows f64, the mean of a constant does not.
    let t = TensorTrain::constant(&[50; 200], 2.5).unwrap();
    assert!((t.mean() - 2.5).abs() <= 200.0 * 4.0 * EPS * 2.5);
    assert_eq!(t.sum(), f64::INFINITY);
}

#[test]
fn bad_inputs_are_errors() {
    let a = TensorTrain::random(&[2, 3, 4], &[2, 2], 1).unwrap();
    let b = TensorTrain::random(&[2, 3, 5], &[2, 2], 1).unwrap();
    let c = TensorTrain::random(&[2, 3], &[2], 1).unwrap();
    for other in [&b, &c] {
        assert!(matches!(a.add(other), Err(Error::Shape(_))));
        assert!(matches!(a.sub(other), Err(Error::Shape(_))));
        assert!(matches!(a.hadamard(other), Err(Error::Shape(_))));
        assert!(matches!(a.dot(other), Err(Error::Shape(_))));
    }
    let msg = a.add(&b).unwrap_err().to_string();
    assert!(
        msg.contains("[2, 3, 4]") && msg.contains("[2, 3, 5]"),
        "{msg}"
    );
    assert!(a.sum_axes(&[3]).unwrap_err().to_string().contains("axis 3"));
    assert!(a
        .sum_axes(&[1, 1])
        .unwrap_err()
        .to_string()
        .contains("twice"));
    assert!(a
        .sum_axes(&[0, 1, 2])
        .unwrap_err()
        .to_string()
        .contains("sum()"));
    assert!(a
        .contract_axes(&[0, 1, 2], &[vec![1.0; 2], vec![1.0; 3], vec![1.0; 4]])
        .unwrap_err()
        .to_string()
        .contains("integrate()"));
    assert!(a
        .contract_axes(&[1], &[vec![1.0; 2]])
        .unwrap_err()
        .to_string()
        .contains("axis 1"));
    assert!(a.contract_axes(&[1], &[]).is_err());
    assert!(matches!(
        a.contract_axes(&[0], &[vec![f64::NAN, 1.0]]),
        Err(Error::InvalidParam {
            name: "weights",
            ..
        })
    ));
    assert!(a.integrate(&[vec![1.0; 2], vec![1.0; 3]]).is_err());
    assert!(a
        .integrate(&[vec![1.0; 2], vec![1.0; 3], vec![1.0; 3]])
        .is_err());
    // Empty axis list: the same tensor.
    assert_eq!(a.sum_axes(&[]).unwrap(), a);
}
