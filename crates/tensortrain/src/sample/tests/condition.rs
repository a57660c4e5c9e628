//! Tests of conditioning: against dense slicing, `eval_points`, and row-by-row conditioning.

use super::*;
use crate::sample::dist::unravel;
use crate::test_util::{bits, in_pool};
use crate::{Axis, Domain, Error, Interp, TensorTrain};
use rand::{Rng, SeedableRng};

const EPS: f64 = f64::EPSILON;

/// Fixed-axis sets: prefix, suffix, interior, scattered, single.
fn subsets() -> Vec<Vec<usize>> {
    vec![
        vec![0, 1],
        vec![3, 4],
        vec![2],
        vec![1, 2],
        vec![0, 2, 4],
        vec![1, 3],
        vec![4, 0],
        vec![0],
        vec![4],
        vec![0, 1, 3, 4],
    ]
}

fn domain() -> Domain {
    Domain::new(vec![
        Axis::uniform(-1.0, 1.0, 5).unwrap(),
        Axis::chebyshev(0.0, 2.0, 6).unwrap(),
        Axis::discrete(3).unwrap(),
        Axis::points(vec![0.0, 0.1, 0.5, 2.0, 2.5]).unwrap(),
        Axis::gauss_legendre(-2.0, 1.0, 4).unwrap(),
    ])
    .unwrap()
}

fn tt() -> TensorTrain {
    TensorTrain::random(&domain().modes(), &[3, 4, 3, 2], 17).unwrap()
}

/// A random value inside axis `k` (a category on discrete axes).
fn value(dom: &Domain, k: usize, rng: &mut impl Rng) -> f64 {
    let a = dom.axis(k);
    if a.is_discrete() {
        return rng.random_range(0..a.len()) as f64;
    }
    let (lo, hi) = a.bounds();
    lo + (hi - lo) * rng.random::<f64>()
}

/// `rows` rows of [`value`]s on `axes`, row-major (row by row, axis by axis).
fn values(dom: &Domain, axes: &[usize], rows: usize, rng: &mut impl Rng) -> Vec<f64> {
    (0..rows)
        .flat_map(|_| axes.iter().map(|&k| value(dom, k, rng)).collect::<Vec<_>>())
        .collect()
}

#[test]
fn condition_idx_equals_dense_slicing() {
    let tt = tt();
    let modes = tt.modes().to_vec();
    let full = tt.full().unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let tol = 64.0 * EPS * (tt.ndim() * tt.max_rank()) as f64;
    for axes in subsets() {
        let fixed: Vec<(usize, usize)> = axes
            .iter()
            .map(|&k| (k, rng.random_range(0..modes[k])))
            .collect();
        let c = tt.condition_idx(&fixed).unwrap();
        let free: Vec<usize> = (0..5).filter(|k| !axes.contains(k)).collect();
        assert_eq!(
            c.modes(),
            free.iter().map(|&k| modes[k]).collect::<Vec<_>>()
        );
        let cf = c.full().unwrap();
        let mut seen = 0;
        for (flat, &v) in full.iter().enumerate() {
            let idx = unravel(flat, &modes);
            if fixed.iter().all(|&(k, i)| idx[k] == i) {
                let y: Vec<usize> = free.iter().map(|&k| idx[k]).collect();
                let f = y.iter().zip(c.modes()).fold(0, |f, (&i, &n)| f * n + i);
                assert!((cf[f] - v).abs() < tol, "{axes:?}: {} vs {v}", cf[f]);
                seen += 1;
            }
        }
        assert_eq!(seen, cf.len());
    }
}

#[test]
fn condition_equals_eval_points() {
    let (tt, dom) = (tt(), domain());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    let tol = 256.0 * EPS * (tt.ndim() * tt.max_rank()) as f64;
    for interp in [Interp::Nearest, Interp::Linear, Interp::Cubic] {
        for axes in subsets() {
            let fixed: Vec<(usize, f64)> = axes
                .iter()
                .map(|&k| (k, value(&dom, k, &mut rng)))
                .collect();
            let (c, cdom) = tt.condition(&dom, &fixed, interp).unwrap();
            let free: Vec<usize> = (0..5).filter(|k| !axes.contains(k)).collect();
            assert_eq!(
                cdom.axes(),
                free.iter()
                    .map(|&k| dom.axis(k).clone())
                    .collect::<Vec<_>>()
            );
            for _ in 0..20 {
                let mut x = vec![0.0; 5];
                for &(k, v) in &fixed {
                    x[k] = v;
                }
                let y: Vec<f64> = free.iter().map(|&k| value(&dom, k, &mut rng)).collect();
                for (j, &k) in free.iter().enumerate() {
                    x[k] = y[j];
                }
                let want = tt.eval_points(&dom, &x, interp).unwrap()[0];
                let got = c.eval_points(&cdom, &y, interp).unwrap()[0];
                assert!(
                    (got - want).abs() < tol,
                    "{interp:?} {axes:?}: {got} vs {want}"
                );
            }
        }
    }
}

#[test]
fn conditioned_batch_equals_row_by_row() {
    let (tt, dom) = (tt(), domain());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let rows = 300;
    let tol = 256.0 * EPS * (tt.ndim() * tt.max_rank()) as f64;
    for axes in subsets() {
        let values = values(&dom, &axes, rows, &mut rng);
        let batch = ConditionedBatch::new(&tt, &dom, &axes, &values, Interp::Cubic).unwrap();
        // Budget 0: interior runs stay as stencils (the path of very large batches).
        let lazy = ConditionedBatch::with_block_budget(&tt, &dom, &axes, &values, Interp::Cubic, 0)
            .unwrap();
        assert_eq!(batch.rows(), rows);
        let free: Vec<usize> = (0..5).filter(|k| !axes.contains(k)).collect();
        assert_eq!(batch.free_axes(), &free[..]);
        let idx: Vec<usize> = (0..rows)
            .flat_map(|_| {
                free.iter()
                    .map(|&k| rng.random_range(0..dom.axis(k).len()))
                    .collect::<Vec<_>>()
            })
            .collect();
        let got = batch.eval(&idx).unwrap();
        let got_lazy = lazy.eval(&idx).unwrap();
        let nf = free.len();
        for l in 0..rows {
            let fixed: Vec<(usize, f64)> = axes
                .iter()
                .zip(&values[l * axes.len()..(l + 1) * axes.len()])
                .map(|(&k, &v)| (k, v))
                .collect();
            let (c, _) = tt.condition(&dom, &fixed, Interp::Cubic).unwrap();
            let y = &idx[l * nf..(l + 1) * nf];
            let want = c.eval(y);
            assert!(
                (got[l] - want).abs() < tol,
                "{axes:?} row {l}: {} vs {want}",
                got[l]
            );
            assert!((batch.eval_row(l, y).unwrap() - want).abs() < tol);
            assert!((got_lazy[l] - want).abs() < tol, "lazy {axes:?} row {l}");
            if l % 50 == 0 {
                let b = c.full().unwrap();
                for rt in [batch.row_tt(l).unwrap(), lazy.row_tt(l).unwrap()] {
                    let a = rt.full().unwrap();
                    assert!(
                        a.iter().zip(&b).all(|(u, v)| (u - v).abs() < tol),
                        "{axes:?} {l}"
                    );
                }
            }
        }
    }
}

#[test]
fn conditioned_batch_is_deterministic_across_thread_counts() {
    let (tt, dom) = (tt(), domain());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    let rows = 1000;
    let axes = [3, 0, 1];
    let values = values(&dom, &axes, rows, &mut rng);
    let idx: Vec<usize> = (0..rows)
        .flat_map(|_| [rng.random_range(0..3), rng.random_range(0..4)])
        .collect();
    let run = |threads: usize| {
        in_pool(threads, || {
            let b = ConditionedBatch::new(&tt, &dom, &axes, &values, Interp::Linear).unwrap();
            bits(&b.eval(&idx).unwrap())
        })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn conditioning_rejects_bad_input() {
    let (tt, dom) = (tt(), domain());
    let shape = |r: crate::Result<TensorTrain>| matches!(r, Err(Error::Shape(_)));
    // condition_idx: duplicate, out-of-range axis, index, all axes.
    assert!(shape(tt.condition_idx(&[(1, 0), (1, 2)])));
    assert!(shape(tt.condition_idx(&[(5, 0)])));
    assert!(shape(tt.condition_idx(&[(2, 3)])));
    let all: Vec<(usize, usize)> = (0..5).map(|k| (k, 0)).collect();
    let e = tt.condition_idx(&all).unwrap_err().to_string();
    assert!(e.contains("use eval"), "{e}");
    // condition: out of domain (names axis, value and bounds), non-category, NaN, bad domain.
    let e = tt
        .condition(&dom, &[(0, 1.5)], Interp::Linear)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("axis 0") && e.contains("1.5") && e.contains("[-1, 1]"),
        "{e}"
    );
    let e = tt
        .condition(&dom, &[(2, 0.5)], Interp::Linear)
        .unwrap_err()
        .to_string();
    assert!(e.contains("axis 2") && e.contains("category"), "{e}");
    assert!(tt
        .condition(&dom, &[(1, f64::NAN)], Interp::Linear)
        .is_err());
    assert!(tt
        .condition(&dom, &[(1, 1.0), (1, 1.0)], Interp::Linear)
        .is_err());
    assert!(tt.condition(&dom, &[(9, 1.0)], Interp::Linear).is_err());
    let other = Domain::uniform(5, 0.0, 1.0, 3).unwrap();
    assert!(tt.condition(&other, &[(0, 0.5)], Interp::Linear).is_err());
    // ConditionedBatch: wrong values length, no axes, duplicate, out of range, all, bad row.
    let b =
        |axes: &[usize], vals: &[f64]| ConditionedBatch::new(&tt, &dom, axes, vals, Interp::Linear);
    assert!(matches!(b(&[0, 1], &[0.0, 1.0, 0.5]), Err(Error::Shape(_))));
    assert!(b(&[], &[]).is_err());
    assert!(b(&[1, 1], &[1.0, 1.0]).is_err());
    assert!(b(&[7], &[1.0]).is_err());
    assert!(b(&[0, 1, 2, 3, 4], &[0.0, 1.0, 1.0, 1.0, 0.0]).is_err());
    let e = b(&[0, 1], &[0.0, 1.0, 0.5, 9.0]).unwrap_err().to_string();
    assert!(
        e.contains("row 1") && e.contains("axis 1") && e.contains('9'),
        "{e}"
    );
    let ok = b(&[0, 1], &[0.0, 1.0, 0.5, 1.5]).unwrap();
    assert!(ok.row_tt(2).is_err());
    assert!(ok.eval(&[0, 0, 0]).is_err());
    assert!(ok.eval(&[0, 0, 0, 0, 0, 9]).is_err());
    assert!(ok.eval_row(0, &[3, 0, 0]).is_err());
    assert!(ok.eval_row(5, &[0, 0, 0]).is_err());
}

/// Sampling with the leading axes fixed in place draws what sampling the conditioned TT
/// draws: for each kind, the same indices from the same seed (the conditionals agree to
/// rounding, so only a uniform draw within ~1e-15 of a bin edge could differ).
#[test]
fn sample_conditioned_equals_sampling_the_conditioned_tt() {
    let dom = domain();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    for kind in [DensityKind::Squared, DensityKind::Linear] {
        let t = match kind {
            DensityKind::Squared => tt(),
            // A positive TT for the linear density: squares of a random TT's entries do not
            // give one, a rank-1 positive TT plus a small perturbation does.
            DensityKind::Linear => {
                let one = TensorTrain::random(&dom.modes(), &[1, 1, 1, 1], 3).unwrap();
                let mut c = one.cores();
                for core in &mut c {
                    core.data.iter_mut().for_each(|v| *v = v.abs() + 0.5);
                }
                TensorTrain::from_cores(c).unwrap()
            }
        };
        let mut ortho = t.clone();
        ortho.orthogonalize_right();
        let full = TtDistribution::new(&ortho, kind).unwrap();
        for k in 1..=3 {
            for alpha in [0.0, 0.75] {
                let vals: Vec<f64> = (0..k).map(|j| value(&dom, j, &mut rng)).collect();
                let fixed: Vec<(usize, f64)> = vals.iter().copied().enumerate().collect();
                let (cond, _) = ortho.condition(&dom, &fixed, Interp::Linear).unwrap();
                let params = SampleParams::default().alpha(alpha).seed(5);
                let direct = TtDistribution::new(&cond, kind)
                    .unwrap()
                    .sample(700, &params)
                    .unwrap();
                let inplace = full
                    .sample_conditioned(&dom, &vals, Interp::Linear, 700, &params)
                    .unwrap();
                assert_eq!(direct.len(), inplace.len());
                let differ = direct.iter().zip(&inplace).filter(|(a, b)| a != b).count();
                assert!(
                    differ == 0,
                    "{kind:?} k = {k} alpha = {alpha}: {differ} indices differ"
                );
            }
        }
    }
    // Every axis fixed, a value outside its axis: errors.
    let full = TtDistribution::new(&tt(), DensityKind::Squared).unwrap();
    let p = SampleParams::default();
    assert!(full
        .sample_conditioned(&dom, &[0.0, 1.0, 1.0, 0.5, 0.0], Interp::Linear, 1, &p)
        .is_err());
    assert!(matches!(
        full.sample_conditioned(&dom, &[3.0], Interp::Linear, 1, &p),
        Err(Error::OutOfDomain(_))
    ));
}
