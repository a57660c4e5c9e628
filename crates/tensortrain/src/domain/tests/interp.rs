//! Interpolation, batch evaluation at points and refinement.

use super::super::*;
use crate::test_util::{bits, in_pool};
use crate::tt::{Core, TensorTrain};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const EPS: f64 = f64::EPSILON;

/// The rank-2 TT of `sum_k g(k, x_k)` on `dom` (rank 1 if `d == 1`).
fn sum_tt(dom: &Domain, g: &dyn Fn(usize, f64) -> f64) -> TensorTrain {
    let d = dom.ndim();
    let vals: Vec<Vec<f64>> = (0..d)
        .map(|k| dom.nodes(k).iter().map(|&x| g(k, x)).collect())
        .collect();
    if d == 1 {
        return TensorTrain::rank1(&vals).unwrap();
    }
    let mut cores = Vec::new();
    for (k, v) in vals.iter().enumerate() {
        let n = v.len();
        let (r0, r1) = (if k == 0 { 1 } else { 2 }, if k == d - 1 { 1 } else { 2 });
        let mut c = Core::zeros(r0, n, r1);
        for (i, &gi) in v.iter().enumerate() {
            if k == 0 {
                *c.at_mut(0, i, 0) = gi;
                *c.at_mut(0, i, 1) = 1.0;
            } else if k == d - 1 {
                *c.at_mut(0, i, 0) = 1.0;
                *c.at_mut(1, i, 0) = gi;
            } else {
                *c.at_mut(0, i, 0) = 1.0;
                *c.at_mut(1, i, 0) = gi;
                *c.at_mut(1, i, 1) = 1.0;
            }
        }
        cores.push(c);
    }
    TensorTrain::from_cores(cores).unwrap()
}

/// Continuous axes of every kind on different intervals.
fn continuous_domain() -> Domain {
    Domain::new(vec![
        Axis::uniform(-1.0, 2.0, 9).unwrap(),
        Axis::chebyshev(0.0, 1.0, 7).unwrap(),
        Axis::gauss_legendre(-3.0, -1.0, 6).unwrap(),
        Axis::points(vec![0.0, 0.1, 0.35, 0.4, 1.0, 1.7]).unwrap(),
    ])
    .unwrap()
}

fn mixed_domain() -> Domain {
    Domain::new(vec![
        Axis::uniform(-1.0, 2.0, 9).unwrap(),
        Axis::discrete(4).unwrap(),
        Axis::chebyshev(0.0, 1.0, 7).unwrap(),
        Axis::discrete(1).unwrap(),
        Axis::points(vec![0.0, 0.1, 0.35, 0.4, 1.0, 1.7]).unwrap(),
    ])
    .unwrap()
}

/// Uniformly random points of `dom` (integer categories on discrete axes), row-major.
fn random_points(dom: &Domain, len: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x = Vec::with_capacity(len * dom.ndim());
    for _ in 0..len {
        for a in dom.axes() {
            let (lo, hi) = a.bounds();
            x.push(match a {
                Axis::Discrete(k) => rng.random_range(0..*k) as f64,
                _ => lo + (hi - lo) * rng.random::<f64>(),
            });
        }
    }
    x
}

fn random_tt(dom: &Domain, seed: u64) -> TensorTrain {
    let d = dom.ndim();
    TensorTrain::random(&dom.modes(), &vec![3; d - 1], seed).unwrap()
}

const SCHEMES: [Interp; 3] = [Interp::Nearest, Interp::Linear, Interp::Cubic];

#[test]
fn interpolation_is_exact_at_nodes() {
    for dom in [continuous_domain(), mixed_domain()] {
        let tt = random_tt(&dom, 7);
        let modes = dom.modes();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut idx = Vec::new();
        let mut x = Vec::new();
        for _ in 0..300 {
            let i: Vec<usize> = modes.iter().map(|&n| rng.random_range(0..n)).collect();
            x.extend(dom.point(&i));
            idx.extend(i);
        }
        let exact = tt.try_eval_batch(&idx).unwrap();
        for s in SCHEMES {
            let v = tt.eval_points(&dom, &x, s).unwrap();
            for (a, b) in v.iter().zip(&exact) {
                assert!(
                    (a - b).abs() <= 4.0 * EPS * b.abs().max(1.0),
                    "{s:?}: {a} vs {b}"
                );
            }
        }
    }
}

#[test]
fn stencils_are_partitions_of_unity_and_local() {
    let dom = continuous_domain();
    let x = random_points(&dom, 200, 3);
    for s in SCHEMES {
        for p in x.chunks_exact(dom.ndim()) {
            for (k, &v) in p.iter().enumerate() {
                let st = dom.stencil(k, v, s).unwrap();
                assert!(st.len >= 1 && st.len <= 4);
                let sum: f64 = st.pairs().map(|(_, w)| w).sum();
                assert!(
                    (sum - 1.0).abs() <= 16.0 * EPS,
                    "{s:?} axis {k} x={v}: {sum}"
                );
                assert!(st.pairs().all(|(i, _)| i < dom.axis(k).len()));
            }
        }
    }
    // Nearest picks the closest node (ties to the lower index).
    let a = Axis::uniform(0.0, 1.0, 3).unwrap();
    let dom = Domain::new(vec![a]).unwrap();
    assert_eq!(dom.stencil(0, 0.2, Interp::Nearest).unwrap().idx[0], 0);
    assert_eq!(dom.stencil(0, 0.25, Interp::Nearest).unwrap().idx[0], 0);
    assert_eq!(dom.stencil(0, 0.3, Interp::Nearest).unwrap().idx[0], 1);
    assert_eq!(dom.stencil(0, 0.9, Interp::Nearest).unwrap().idx[0], 2);
}

#[test]
fn linear_is_exact_for_affine_functions() {
    let dom = continuous_domain();
    let coef = [1.5, -2.0, 0.75, 3.0];
    let g = |k: usize, x: f64| coef[k] * x + if k == 0 { 0.5 } else { 0.0 };
    let tt = sum_tt(&dom, &g);
    let x = random_points(&dom, 500, 11);
    for s in [Interp::Linear, Interp::Cubic] {
        let v = tt.eval_points(&dom, &x, s).unwrap();
        for (p, val) in x.chunks_exact(4).zip(&v) {
            let f: f64 = (0..4).map(|k| g(k, p[k])).sum();
            // Terms of size up to ~6, four axes, a few roundings each.
            assert!(
                (val - f).abs() <= 256.0 * EPS * 8.0,
                "{s:?} at {p:?}: {val} vs {f}"
            );
        }
    }
}

#[test]
fn cubic_is_exact_for_quadratics_on_every_axis_kind() {
    // The tangents are parabola derivatives (module docs), so degree <= 2 is reproduced on
    // uniform and non-uniform nodes, interior and end segments alike.
    let dom = continuous_domain();
    let g = |k: usize, x: f64| (k as f64 + 1.0) * x * x - 0.5 * x + k as f64;
    let tt = sum_tt(&dom, &g);
    let x = random_points(&dom, 500, 12);
    let v = tt.eval_points(&dom, &x, Interp::Cubic).unwrap();
    for (p, val) in x.chunks_exact(4).zip(&v) {
        let f: f64 = (0..4).map(|k| g(k, p[k])).sum();
        assert!(
            (val - f).abs() <= 1e-12 * f.abs().max(1.0),
            "at {p:?}: {val} vs {f}"
        );
    }
    // ... but not cubics: the scheme is exactly of order 3.
    let c = Domain::uniform(1, 0.0, 1.0, 5).unwrap();
    let tt = sum_tt(&c, &|_, x| x * x * x);
    let v = tt.eval_point(&c, &[0.4], Interp::Cubic).unwrap();
    assert!((v - 0.064).abs() > 1e-6);
}

fn max_error_1d(n: usize, s: Interp, f: fn(f64) -> f64) -> f64 {
    let dom = Domain::uniform(1, 0.0, 2.0, n).unwrap();
    let tt = sum_tt(&dom, &|_, x| f(x));
    let x: Vec<f64> = (0..=2000).map(|i| 2.0 * i as f64 / 2000.0).collect();
    let v = tt.eval_points(&dom, &x, s).unwrap();
    x.iter()
        .zip(&v)
        .map(|(x, v)| (f(*x) - v).abs())
        .fold(0.0, f64::max)
}

#[test]
fn convergence_orders_on_a_smooth_function() {
    let f = |x: f64| (3.0 * x).sin() + (0.5 * x).exp();
    for (s, lo, hi) in [(Interp::Linear, 3.5, 4.5), (Interp::Cubic, 7.0, 9.0)] {
        let e: Vec<f64> = [17, 33, 65, 129]
            .iter()
            .map(|&n| max_error_1d(n, s, f))
            .collect();
        for w in e.windows(2) {
            let ratio = w[0] / w[1];
            assert!(ratio > lo && ratio < hi, "{s:?}: errors {e:?}");
        }
    }
    // Nearest converges at first order.
    let e1 = max_error_1d(33, Interp::Nearest, f);
    let e2 = max_error_1d(65, Interp::Nearest, f);
    assert!(e1 / e2 > 1.7 && e1 / e2 < 2.3);
}

#[test]
fn batch_equals_single_points_and_threads_do_not_matter() {
    let dom = mixed_domain();
    let tt = random_tt(&dom, 5);
    // Two and a half parallel chunks: split between 1 and 2 threads differently.
    let len = 5 * crate::tt::kernels::chunk_len(tt.max_rank()) / 2;
    let x = random_points(&dom, len, 9);
    for s in SCHEMES {
        let v = in_pool(1, || tt.eval_points(&dom, &x, s).unwrap());
        let two = in_pool(2, || tt.eval_points(&dom, &x, s).unwrap());
        assert_eq!(bits(&v), bits(&two), "{s:?}");
        for (p, val) in x.chunks_exact(dom.ndim()).zip(&v).step_by(37) {
            let one = tt.eval_point(&dom, p, s).unwrap();
            assert_eq!(val.to_bits(), one.to_bits(), "{s:?} at {p:?}");
        }
    }
}

#[test]
fn discrete_axes_select_slices() {
    // f(x0, c) = x0 * (c + 1): linear in x0 on each category.
    let dom = Domain::new(vec![
        Axis::uniform(0.0, 1.0, 4).unwrap(),
        Axis::discrete(3).unwrap(),
    ])
    .unwrap();
    let tt = TensorTrain::rank1(&[dom.nodes(0).to_vec(), vec![1.0, 2.0, 3.0]]).unwrap();
    let v = tt
        .eval_points(&dom, &[0.3, 2.0, 0.9, 0.0], Interp::Linear)
        .unwrap();
    assert!((v[0] - 0.9).abs() <= 4.0 * EPS && (v[1] - 0.9).abs() <= 4.0 * EPS);
    assert!(tt.eval_point(&dom, &[0.3, 1.5], Interp::Linear).is_err());
    assert!(tt.eval_point(&dom, &[0.3, 3.0], Interp::Linear).is_err());
    assert!(tt.eval_point(&dom, &[0.3, -1.0], Interp::Linear).is_err());
}

#[test]
fn bad_points_and_shapes_are_errors() {
    let dom = continuous_domain();
    let tt = random_tt(&dom, 1);
    let mut p = vec![0.0, 0.5, -2.0, 0.2];
    assert!(tt.eval_point(&dom, &p, Interp::Linear).is_ok());
    for (k, bad) in [(0, 2.5), (1, -0.1), (2, f64::NAN), (3, f64::INFINITY)] {
        let old = p[k];
        p[k] = bad;
        assert!(
            tt.eval_point(&dom, &p, Interp::Cubic).is_err(),
            "axis {k} value {bad}"
        );
        let err = tt.eval_points(
            &dom,
            &[0.0, 0.5, -2.0, 0.2, p[0], p[1], p[2], p[3]],
            Interp::Linear,
        );
        assert!(err.unwrap_err().to_string().contains("row 1"));
        p[k] = old;
    }
    // Batch not a multiple of d, wrong point length, mismatched modes or axis count.
    assert!(tt.eval_points(&dom, &[0.0; 5], Interp::Linear).is_err());
    assert!(tt.eval_point(&dom, &[0.0; 3], Interp::Linear).is_err());
    let other = dom.refined(2).unwrap();
    assert!(tt
        .eval_points(&other, &[0.0, 0.5, -2.0, 0.2], Interp::Linear)
        .is_err());
    let fewer = Domain::uniform(3, 0.0, 1.0, 9).unwrap();
    assert!(tt.eval_point(&fewer, &[0.0; 3], Interp::Linear).is_err());
    assert!(dom.stencil(9, 0.0, Interp::Linear).is_err());
    // Empty batches are fine.
    assert!(tt
        .eval_points(&dom, &[], Interp::Linear)
        .unwrap()
        .is_empty());
}

#[test]
fn refine_agrees_with_interpolation_at_new_nodes() {
    for dom in [continuous_domain(), mixed_domain()] {
        let tt = random_tt(&dom, 21);
        let fine = dom.refined(3).unwrap();
        assert_eq!(fine.modes()[0], 25);
        for s in SCHEMES {
            let rt = tt.refine(&dom, &fine, s).unwrap();
            assert_eq!(rt.modes(), &fine.modes()[..]);
            assert_eq!(rt.ranks(), tt.ranks());
            let mut rng = ChaCha8Rng::seed_from_u64(2);
            let modes = fine.modes();
            let mut idx = Vec::new();
            let mut x = Vec::new();
            for _ in 0..200 {
                let i: Vec<usize> = modes.iter().map(|&n| rng.random_range(0..n)).collect();
                x.extend(fine.point(&i));
                idx.extend(i);
            }
            let a = rt.try_eval_batch(&idx).unwrap();
            let b = tt.eval_points(&dom, &x, s).unwrap();
            for (u, v) in a.iter().zip(&b) {
                assert!(
                    (u - v).abs() <= 1e-13 * v.abs().max(1.0),
                    "{s:?}: {u} vs {v}"
                );
            }
        }
    }
}

#[test]
fn refine_of_a_quadratic_is_exact_and_keeps_old_nodes() {
    let dom = Domain::uniform(3, -1.0, 1.0, 6).unwrap();
    let g = |k: usize, x: f64| x * x + k as f64 * x;
    let tt = sum_tt(&dom, &g);
    let fine = dom.with_modes(&[11, 16, 21]).unwrap();
    let rt = tt.refine(&dom, &fine, Interp::Cubic).unwrap();
    let reference = sum_tt(&fine, &g).full().unwrap();
    for (a, b) in rt.full().unwrap().iter().zip(&reference) {
        assert!((a - b).abs() <= 1e-13, "{a} vs {b}");
    }
    // A uniform refinement by an integer factor keeps the old nodes: entries are copied.
    let fine = dom.refined(2).unwrap();
    let rt = tt.refine(&dom, &fine, Interp::Linear).unwrap();
    for i in 0..6 {
        assert_eq!(rt.eval(&[2 * i, 2 * i, 2 * i]), tt.eval(&[i, i, i]));
    }
}

#[test]
fn refine_rejects_incompatible_domains() {
    let dom = mixed_domain();
    let tt = random_tt(&dom, 3);
    // Discrete axis changed.
    let mut axes = dom.axes().to_vec();
    axes[1] = Axis::discrete(5).unwrap();
    let bad = Domain::new(axes.clone()).unwrap();
    assert!(tt.refine(&dom, &bad, Interp::Linear).is_err());
    // Continuous axis replaced by a discrete one.
    axes[1] = Axis::discrete(4).unwrap();
    axes[0] = Axis::discrete(9).unwrap();
    let bad = Domain::new(axes.clone()).unwrap();
    assert!(tt.refine(&dom, &bad, Interp::Linear).is_err());
    // Wider interval.
    axes[0] = Axis::uniform(-1.0, 2.5, 9).unwrap();
    let bad = Domain::new(axes).unwrap();
    assert!(tt.refine(&dom, &bad, Interp::Linear).is_err());
    // Different number of axes; TT not on the old domain.
    let bad = Domain::uniform(2, 0.0, 1.0, 3).unwrap();
    assert!(tt.refine(&dom, &bad, Interp::Linear).is_err());
    assert!(tt.refine(&bad, &dom, Interp::Linear).is_err());
}

#[test]
fn with_modes_and_refined_keep_kinds() {
    let dom = mixed_domain();
    let m = dom.with_modes(&[5, 4, 3, 1, 6]).unwrap();
    assert_eq!(m.modes(), vec![5, 4, 3, 1, 6]);
    assert!(matches!(m.axis(2), Axis::Chebyshev { lo, hi, n: 3 } if *lo == 0.0 && *hi == 1.0));
    assert_eq!(m.axis(1), dom.axis(1));
    assert!(dom.with_modes(&[5, 5, 3, 1, 6]).is_err());
    assert!(dom.with_modes(&[5, 4, 3, 1, 7]).is_err());
    assert!(dom.with_modes(&[5, 4, 3]).is_err());
    assert!(dom.with_modes(&[0, 4, 3, 1, 6]).is_err());
    assert!(dom.refined(0).is_err());
    assert_eq!(dom.refined(1).unwrap(), dom);
    assert_eq!(dom.refined(2).unwrap().modes(), vec![17, 4, 14, 1, 6]);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(32))]
    /// The TT contraction of interpolated slices equals the interpolation of the dense tensor
    /// (sum over the product stencil), for random shapes, ranks and points.
    #[test]
    fn contraction_matches_dense_interpolation(
        modes in proptest::collection::vec(1usize..6, 1..4),
        rank in 1usize..4,
        seed in 0u64..1000,
    ) {
        let d = modes.len();
        let axes: Vec<Axis> = modes
            .iter()
            .enumerate()
            .map(|(k, &n)| match k % 3 {
                0 => Axis::uniform(-1.0, 1.0, n).unwrap(),
                1 => Axis::chebyshev(0.0, 2.0, n).unwrap(),
                _ => Axis::discrete(n).unwrap(),
            })
            .collect();
        let dom = Domain::new(axes).unwrap();
        let tt = TensorTrain::random(&modes, &vec![rank; d - 1], seed).unwrap();
        let full = tt.full().unwrap();
        let x = random_points(&dom, 8, seed + 1);
        for s in SCHEMES {
            let v = tt.eval_points(&dom, &x, s).unwrap();
            for (p, val) in x.chunks_exact(d).zip(&v) {
                let st: Vec<InterpWeights> =
                    (0..d).map(|k| dom.stencil(k, p[k], s).unwrap()).collect();
                // Sum over all combinations of stencil entries (C-order flat index).
                let mut reference = 0.0;
                let total: usize = st.iter().map(|w| w.len).product();
                for flat in 0..total {
                    let (mut r, mut w, mut off) = (flat, 1.0, 0);
                    for k in 0..d {
                        let l = r % st[k].len;
                        r /= st[k].len;
                        w *= st[k].w[l];
                        off = off * modes[k] + st[k].idx[l];
                    }
                    reference += w * full[off];
                }
                let scale: f64 = full.iter().map(|v| v.abs()).sum::<f64>().max(1.0);
                proptest::prop_assert!((val - reference).abs() <= 64.0 * EPS * scale * 8.0);
            }
        }
    }
}

#[test]
fn issue_10_refining_to_cores_beyond_the_memory_limit_is_an_error_before_allocating() {
    // Ranks of 2^16 on two 2-node axes refined to 2^20 nodes each: 1 TiB of cores.
    let r = 1 << 16;
    let tt = TensorTrain::from_cores(vec![Core::zeros(1, 2, r), Core::zeros(r, 2, 1)]).unwrap();
    let dom = Domain::uniform(2, 0.0, 1.0, 2).unwrap();
    let fine = dom.with_modes(&[1 << 20, 1 << 20]).unwrap();
    let e = tt.refine(&dom, &fine, Interp::Linear).unwrap_err();
    assert!(
        matches!(e, Error::TooLarge(_)) && e.to_string().contains("`new_domain`"),
        "{e}"
    );
}
