//! Evaluation kernels against naive references, both paths, and determinism.

use super::EvalKernel;
use crate::domain::interp::nonzero;
use crate::domain::{axis_stencil, Axis, Domain, Interp};
use crate::test_util::{bits, in_pool};
use crate::tt::TensorTrain;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const EPS: f64 = f64::EPSILON;

/// The kernels this CPU runs (the SIMD one only where it is available).
fn kernels() -> Vec<EvalKernel> {
    let all = [EvalKernel::Scalar, EvalKernel::Avx2Fma];
    let ks: Vec<_> = all.into_iter().filter(|k| k.is_available()).collect();
    if ks.len() < all.len() {
        eprintln!("AVX2+FMA not available: testing the scalar kernel only");
    }
    ks
}

/// A random TT with `d` cores, modes in `1..=max_n` and inner ranks in `1..=40`.
fn random_shape(rng: &mut ChaCha8Rng, d: usize, max_n: usize) -> TensorTrain {
    let modes: Vec<usize> = (0..d).map(|_| rng.random_range(1..=max_n)).collect();
    let ranks: Vec<usize> = (1..d).map(|_| rng.random_range(1..=40)).collect();
    TensorTrain::random(&modes, &ranks, rng.random()).unwrap()
}

/// Naive chain of vector-matrix products with the slices `sum_l w_l G_k[:, i_l, :]` (triple
/// loop, no blocking); also returns the same chain on absolute values, which bounds the
/// rounding error: `|fl(P) - P| <= ~ d * r * eps * scale`.
fn reference(tt: &TensorTrain, stencils: &[Vec<(usize, f64)>]) -> (f64, f64) {
    let (mut v, mut va) = (vec![1.0], vec![1.0]);
    for (k, st) in stencils.iter().enumerate() {
        let c = tt.core(k);
        let (mut u, mut ua) = (vec![0.0; c.r1], vec![0.0; c.r1]);
        for b in 0..c.r1 {
            for &(i, w) in st {
                for a in 0..c.r0 {
                    let g = c.data[a + c.r0 * (i + c.n * b)];
                    u[b] += w * v[a] * g;
                    ua[b] += (w * va[a] * g).abs();
                }
            }
        }
        (v, va) = (u, ua);
    }
    (v[0], va[0])
}

fn tol(tt: &TensorTrain, scale: f64) -> f64 {
    8.0 * EPS * tt.max_rank() as f64 * tt.ndim() as f64 * scale
}

/// The order of operations that the module docs of `kernels` promise, as a plain loop over
/// one point and its stencils `(index, weight)`: entry `a` of slice `s` goes to lane
/// `a mod 4` in increasing `(s, a)`, the weighted entry `w_s v[a]` is rounded before the
/// product (unweighted when `weights` is false), the lanes are summed as
/// `(l0 + l1) + (l2 + l3)`; `fused` (the AVX2+FMA path) fuses each product with its
/// addition. Any kernel that keeps this contract gives these bits.
fn lane_order(tt: &TensorTrain, stencils: &[Vec<(usize, f64)>], weights: bool, fused: bool) -> f64 {
    let mut v = vec![1.0];
    for (k, st) in stencils.iter().enumerate() {
        let c = tt.core(k);
        let mut u = vec![0.0; c.r1];
        for (b, ub) in u.iter_mut().enumerate() {
            let mut lane = [0.0f64; 4];
            for &(i, w) in st {
                for a in 0..c.r0 {
                    let x = if weights { w * v[a] } else { v[a] };
                    let g = c.data[a + c.r0 * (i + c.n * b)];
                    let l = &mut lane[a % 4];
                    *l = if fused { x.mul_add(g, *l) } else { *l + x * g };
                }
            }
            *ub = (lane[0] + lane[1]) + (lane[2] + lane[3]);
        }
        v = u;
    }
    v[0]
}

/// [`lane_order`] at a multi-index: one unweighted slice per core.
fn lane_order_idx(tt: &TensorTrain, row: &[usize], kernel: EvalKernel) -> f64 {
    let st: Vec<_> = row.iter().map(|&i| vec![(i, 1.0)]).collect();
    lane_order(tt, &st, false, kernel == EvalKernel::Avx2Fma)
}

/// [`lane_order`] at a point: the nonzero weights of each axis's stencil, as evaluation
/// passes them to the kernel.
fn lane_order_point(
    tt: &TensorTrain,
    dom: &Domain,
    p: &[f64],
    interp: Interp,
    kernel: EvalKernel,
) -> f64 {
    let st: Vec<Vec<(usize, f64)>> = (0..p.len())
        .map(|k| {
            nonzero(axis_stencil(dom.axis(k), dom.nodes(k), p[k], interp))
                .pairs()
                .collect()
        })
        .collect();
    lane_order(tt, &st, true, kernel == EvalKernel::Avx2Fma)
}

fn random_batch(rng: &mut ChaCha8Rng, tt: &TensorTrain, len: usize) -> Vec<usize> {
    let mut idx = Vec::with_capacity(len * tt.ndim());
    for _ in 0..len {
        idx.extend(tt.modes().iter().map(|&n| rng.random_range(0..n)));
    }
    idx
}

/// A domain of one axis of each interpolated kind and a discrete one, and random points in it.
fn mixed_domain_and_points(
    rng: &mut ChaCha8Rng,
    tt: &TensorTrain,
    len: usize,
) -> (Domain, Vec<f64>) {
    let axes: Vec<Axis> = tt
        .modes()
        .iter()
        .enumerate()
        .map(|(k, &n)| match k % 3 {
            0 => Axis::uniform(-1.0, 2.0, n).unwrap(),
            1 => Axis::chebyshev(0.0, 1.0, n).unwrap(),
            _ => Axis::discrete(n).unwrap(),
        })
        .collect();
    let dom = Domain::new(axes).unwrap();
    let mut x = Vec::with_capacity(len * tt.ndim());
    for _ in 0..len {
        for ax in dom.axes() {
            let (lo, hi) = ax.bounds();
            x.push(if ax.is_discrete() {
                rng.random_range(0..ax.len()) as f64
            } else {
                rng.random_range(lo..=hi)
            });
        }
    }
    (dom, x)
}

#[test]
fn eval_batch_matches_naive_reference_on_random_shapes() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for case in 0..40 {
        let d = rng.random_range(1..=7);
        let tt = random_shape(&mut rng, d, 7);
        // Short batches, one chunk, and several chunks across threads.
        let len = [1, 5, 300, 2500][case % 4];
        let idx = random_batch(&mut rng, &tt, len);
        for kernel in kernels() {
            let mut out = vec![0.0; len];
            tt.eval_batch_kernel(kernel, &idx, &mut out);
            let (mut a, mut b) = (vec![0.0; tt.max_rank()], vec![0.0; tt.max_rank()]);
            for (row, &got) in idx.chunks_exact(d).zip(&out) {
                let st: Vec<_> = row.iter().map(|&i| vec![(i, 1.0)]).collect();
                let (want, scale) = reference(&tt, &st);
                assert!(
                    (got - want).abs() <= tol(&tt, scale),
                    "{kernel:?} case {case}: {got} vs {want} (ranks {:?})",
                    tt.ranks()
                );
                // One point alone takes exactly the same operations as in a batch.
                let one = tt.eval_with_kernel(kernel, row, &mut a, &mut b);
                assert_eq!(one.to_bits(), got.to_bits(), "{kernel:?} case {case}");
            }
        }
    }
}

#[test]
fn scalar_and_simd_kernels_agree() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let ks = kernels();
    for _ in 0..8 {
        let tt = random_shape(&mut rng, 5, 9);
        let idx = random_batch(&mut rng, &tt, 400);
        let outs: Vec<Vec<f64>> = ks
            .iter()
            .map(|&k| {
                let mut o = vec![0.0; 400];
                tt.eval_batch_kernel(k, &idx, &mut o);
                o
            })
            .collect();
        for o in &outs[1..] {
            for (row, (x, y)) in idx.chunks_exact(5).zip(o.iter().zip(&outs[0])) {
                let st: Vec<_> = row.iter().map(|&i| vec![(i, 1.0)]).collect();
                let (_, scale) = reference(&tt, &st);
                assert!((x - y).abs() <= 2.0 * tol(&tt, scale), "{x} vs {y}");
            }
        }
    }
}

#[test]
fn long_modes_use_the_sorting_fallback() {
    // 3 points and 500 indices per mode: grouping sorts instead of counting.
    let tt = TensorTrain::random(&[500, 3, 500], &[7, 5], 3).unwrap();
    let idx = [499, 2, 0, 17, 0, 499, 499, 1, 3];
    for kernel in kernels() {
        let mut out = [0.0; 3];
        tt.eval_batch_kernel(kernel, &idx, &mut out);
        for (row, got) in idx.chunks_exact(3).zip(out) {
            let st: Vec<_> = row.iter().map(|&i| vec![(i, 1.0)]).collect();
            let (want, scale) = reference(&tt, &st);
            assert!((got - want).abs() <= tol(&tt, scale));
        }
    }
}

#[test]
fn batch_values_do_not_depend_on_the_thread_count() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let tt = TensorTrain::random(&[6, 5, 7, 4], &[13, 33, 6], 5).unwrap();
    let idx = random_batch(&mut rng, &tt, 3000);
    let dom = Domain::new(vec![
        Axis::uniform(0.0, 1.0, 6).unwrap(),
        Axis::chebyshev(-1.0, 1.0, 5).unwrap(),
        Axis::uniform(-2.0, 2.0, 7).unwrap(),
        Axis::discrete(4).unwrap(),
    ])
    .unwrap();
    let x: Vec<f64> = (0..3000)
        .flat_map(|_| {
            [
                rng.random_range(0.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-2.0..2.0),
                rng.random_range(0..4) as f64,
            ]
        })
        .collect();
    for kernel in kernels() {
        let run = || {
            let mut o = vec![0.0; 3000];
            tt.eval_batch_kernel(kernel, &idx, &mut o);
            let mut p = vec![0.0; 3000];
            tt.eval_points_kernel(kernel, &dom, &x, Interp::Cubic, &mut p)
                .unwrap();
            (o, p)
        };
        let one = in_pool(1, run);
        let two = in_pool(2, run);
        assert_eq!(bits(&one.0), bits(&two.0), "{kernel:?}");
        assert_eq!(bits(&one.1), bits(&two.1), "{kernel:?}");
    }
}

#[test]
fn eval_points_matches_naive_interpolation() {
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    for case in 0..24 {
        let d = rng.random_range(1..=5);
        let tt = random_shape(&mut rng, d, 9);
        let len = [3, 700][case % 2];
        let (dom, x) = mixed_domain_and_points(&mut rng, &tt, len);
        for interp in [Interp::Nearest, Interp::Linear, Interp::Cubic] {
            for kernel in kernels() {
                let mut out = vec![0.0; len];
                tt.eval_points_kernel(kernel, &dom, &x, interp, &mut out)
                    .unwrap();
                for (p, &got) in x.chunks_exact(d).zip(&out) {
                    let st: Vec<Vec<(usize, f64)>> = (0..d)
                        .map(|k| {
                            axis_stencil(dom.axis(k), dom.nodes(k), p[k], interp)
                                .pairs()
                                .collect()
                        })
                        .collect();
                    let (want, scale) = reference(&tt, &st);
                    // Each stencil adds at most 4 terms per entry.
                    assert!(
                        (got - want).abs() <= 4.0 * tol(&tt, scale),
                        "{kernel:?} {interp:?} case {case}: {got} vs {want}"
                    );
                }
            }
        }
    }
}

#[test]
fn points_at_nodes_give_the_index_values_bit_for_bit() {
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    let tt = TensorTrain::random(&[5, 8, 3], &[9, 17], 2).unwrap();
    let dom = Domain::new(vec![
        Axis::uniform(0.0, 1.0, 5).unwrap(),
        Axis::chebyshev(-1.0, 1.0, 8).unwrap(),
        Axis::uniform(0.0, 3.0, 3).unwrap(),
    ])
    .unwrap();
    let idx = random_batch(&mut rng, &tt, 500);
    let x: Vec<f64> = idx.chunks_exact(3).flat_map(|i| dom.point(i)).collect();
    for kernel in kernels() {
        let mut want = vec![0.0; 500];
        tt.eval_batch_kernel(kernel, &idx, &mut want);
        for interp in [Interp::Nearest, Interp::Linear, Interp::Cubic] {
            let mut got = vec![0.0; 500];
            tt.eval_points_kernel(kernel, &dom, &x, interp, &mut got)
                .unwrap();
            for (g, w) in got.iter().zip(&want) {
                assert_eq!(g.to_bits(), w.to_bits(), "{kernel:?} {interp:?}");
            }
        }
    }
}

#[test]
fn kernels_keep_the_documented_order_of_operations_bit_for_bit() {
    let mut rng = ChaCha8Rng::seed_from_u64(16);
    for case in 0..16 {
        // Ranks 1..=40 cover every `r mod 4` of the lane tails and of the column blocks.
        let d = rng.random_range(1..=5);
        let tt = random_shape(&mut rng, d, 7);
        let len = [7, 600][case % 2];
        let idx = random_batch(&mut rng, &tt, len);
        let (dom, x) = mixed_domain_and_points(&mut rng, &tt, len);
        for kernel in kernels() {
            let mut out = vec![0.0; len];
            tt.eval_batch_kernel(kernel, &idx, &mut out);
            let (mut a, mut b) = (vec![0.0; tt.max_rank()], vec![0.0; tt.max_rank()]);
            for (row, got) in idx.chunks_exact(d).zip(&out) {
                let want = lane_order_idx(&tt, row, kernel).to_bits();
                assert_eq!(got.to_bits(), want, "{kernel:?} case {case} at {row:?}");
                let one = tt.eval_with_kernel(kernel, row, &mut a, &mut b);
                assert_eq!(one.to_bits(), want, "{kernel:?} case {case} at {row:?}");
            }
            for interp in [Interp::Nearest, Interp::Linear, Interp::Cubic] {
                tt.eval_points_kernel(kernel, &dom, &x, interp, &mut out)
                    .unwrap();
                for (p, got) in x.chunks_exact(d).zip(&out) {
                    let want = lane_order_point(&tt, &dom, p, interp, kernel);
                    assert_eq!(
                        got.to_bits(),
                        want.to_bits(),
                        "{kernel:?} {interp:?} case {case}"
                    );
                }
            }
        }
    }
}

#[test]
fn detected_kernel_is_what_the_cpu_supports_and_the_default_entry_points_use_it() {
    // Independently of `is_available`: std's own feature detection.
    #[cfg(target_arch = "x86_64")]
    let fma =
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma");
    #[cfg(not(target_arch = "x86_64"))]
    let fma = false;
    let want = if fma {
        EvalKernel::Avx2Fma
    } else {
        EvalKernel::Scalar
    };
    assert_eq!(EvalKernel::detected(), want);
    assert!(EvalKernel::Scalar.is_available());
    assert_eq!(EvalKernel::Avx2Fma.is_available(), fma);
    // eval, eval_batch, eval_points and eval_point give the bits of that kernel's contract.
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let tt = TensorTrain::random(&[5, 4, 6], &[7, 10], 8).unwrap();
    let idx = random_batch(&mut rng, &tt, 300);
    let mut out = vec![0.0; 300];
    tt.eval_batch(&idx, &mut out);
    for (row, got) in idx.chunks_exact(3).zip(&out) {
        let want = lane_order_idx(&tt, row, want).to_bits();
        assert_eq!((got.to_bits(), tt.eval(row).to_bits()), (want, want));
    }
    let (dom, x) = mixed_domain_and_points(&mut rng, &tt, 300);
    let vals = tt.eval_points(&dom, &x, Interp::Cubic).unwrap();
    for (p, got) in x.chunks_exact(3).zip(&vals) {
        let w = lane_order_point(&tt, &dom, p, Interp::Cubic, want).to_bits();
        let one = tt.eval_point(&dom, p, Interp::Cubic).unwrap().to_bits();
        assert_eq!((got.to_bits(), one), (w, w));
    }
}
