//! Tests of TT distributions: normalizers, marginals, sampling (against dense references).

use super::dist::unravel;
use super::*;
use crate::test_util::{bits, in_pool};
use crate::tt::Core;
use crate::{Axis, Domain, Error, TensorTrain};

const EPS: f64 = f64::EPSILON;

/// Upper `1e-6` quantile of the standard normal.
const Z_1E6: f64 = 4.753_424_308_822_899;

/// Wilson-Hilferty approximation of the chi-square quantile with `k` degrees of freedom at
/// standard-normal quantile `z`: `k (1 - 2/(9k) + z sqrt(2/(9k)))^3`.
pub(super) fn chi2_quantile(k: usize, z: f64) -> f64 {
    let k = k as f64;
    let h = 2.0 / (9.0 * k);
    k * (1.0 - h + z * h.sqrt()).powi(3)
}

/// Pearson's statistic of `counts` (of `n` draws) against probabilities `p`, pooling the
/// cells of expected count below 5 into one; returns (statistic, degrees of freedom).
pub(super) fn chi2(counts: &[usize], p: &[f64], n: usize) -> (f64, usize) {
    let (mut stat, mut cells) = (0.0, 0usize);
    let (mut pool_e, mut pool_o) = (0.0, 0.0);
    for (&c, &pi) in counts.iter().zip(p) {
        let e = pi * n as f64;
        if e < 5.0 {
            pool_e += e;
            pool_o += c as f64;
        } else {
            stat += (c as f64 - e).powi(2) / e;
            cells += 1;
        }
    }
    if pool_e > 0.0 {
        stat += (pool_o - pool_e).powi(2) / pool_e;
        cells += 1;
    } else {
        assert_eq!(pool_o, 0.0, "a zero-probability cell was sampled");
    }
    (stat, cells - 1)
}

/// Histogram of row-major multi-indices over a C-order grid.
pub(super) fn histogram(samples: &[usize], modes: &[usize]) -> Vec<usize> {
    let numel: usize = modes.iter().product();
    let mut h = vec![0usize; numel];
    for row in samples.chunks_exact(modes.len()) {
        let flat = row.iter().zip(modes).fold(0, |f, (&i, &n)| {
            assert!(i < n);
            f * n + i
        });
        h[flat] += 1;
    }
    h
}

/// The dense normalized distribution.
pub(super) fn dense(tt: &TensorTrain, kind: DensityKind) -> Vec<f64> {
    let f = tt.full().unwrap();
    let w: Vec<f64> = match kind {
        DensityKind::Squared => f.iter().map(|v| v * v).collect(),
        DensityKind::Linear => f,
    };
    let z: f64 = w.iter().sum();
    w.iter().map(|v| v / z).collect()
}

/// Dense marginal over the sorted `kept` axes, C order.
fn dense_marginal(p: &[f64], modes: &[usize], kept: &[usize]) -> Vec<f64> {
    let km: Vec<usize> = kept.iter().map(|&k| modes[k]).collect();
    let mut out = vec![0.0; km.iter().product()];
    for (flat, &v) in p.iter().enumerate() {
        let idx = unravel(flat, modes);
        let f = kept.iter().fold(0, |f, &k| f * modes[k] + idx[k]);
        out[f] += v;
    }
    out
}

/// The prioritized product of conditionals (Algorithm 4) of a dense distribution.
fn dense_prioritized(p: &[f64], modes: &[usize], alpha: f64) -> Vec<f64> {
    let d = modes.len();
    let mut q = vec![1.0; p.len()];
    for k in 0..d {
        let prefix: Vec<usize> = (0..=k).collect();
        let sigma = dense_marginal(p, modes, &prefix);
        let n = modes[k];
        let mut cond = vec![0.0; sigma.len()];
        for (pre, block) in sigma.chunks_exact(n).enumerate() {
            let mx = block.iter().fold(0.0f64, |m, &v| m.max(v));
            if mx == 0.0 {
                continue;
            }
            let t: Vec<f64> = block
                .iter()
                .map(|v| (v / mx).powf(1.0 / (1.0 - alpha)))
                .collect();
            let s: f64 = t.iter().sum();
            for i in 0..n {
                cond[pre * n + i] = t[i] / s;
            }
        }
        for (flat, qv) in q.iter_mut().enumerate() {
            let idx = unravel(flat, modes);
            let f = idx[..=k].iter().zip(modes).fold(0, |f, (&i, &m)| f * m + i);
            *qv *= cond[f];
        }
    }
    q
}

/// A TT with strictly positive cores (entries in `[0.1, 1.1)`-ish), hence a valid Linear TT.
pub(super) fn positive_tt(modes: &[usize], ranks: &[usize], seed: u64) -> TensorTrain {
    let t = TensorTrain::random(modes, ranks, seed).unwrap();
    let cores = t
        .cores()
        .into_iter()
        .map(|c| Core {
            data: c.data.iter().map(|v| v.abs() + 0.1).collect(),
            ..c
        })
        .collect();
    TensorTrain::from_cores(cores).unwrap()
}

const MODES: [usize; 4] = [3, 4, 2, 3];
const RANKS: [usize; 3] = [2, 3, 2];

fn fixtures() -> Vec<(TensorTrain, DensityKind)> {
    vec![
        (
            TensorTrain::random(&MODES, &RANKS, 11).unwrap(),
            DensityKind::Squared,
        ),
        (positive_tt(&MODES, &RANKS, 12), DensityKind::Linear),
    ]
}

// False alarm rate: each goodness-of-fit test compares against the chi-square quantile at
// upper tail 1e-6 (Wilson-Hilferty), so a correct sampler fails with probability about 1e-6
// per seed; the seeds are fixed, so the outcome is deterministic.
#[test]
fn exact_sampling_fits_dense_distribution() {
    for (tt, kind) in fixtures() {
        let dist = TtDistribution::new(&tt, kind).unwrap();
        let n = 200_000;
        let s = dist.sample(n, &SampleParams::default().seed(5)).unwrap();
        let p = dense(&tt, kind);
        let (stat, dof) = chi2(&histogram(&s, &MODES), &p, n);
        let q = chi2_quantile(dof, Z_1E6);
        assert!(stat < q, "{kind:?}: chi2 = {stat} >= {q} (dof {dof})");
    }
}

#[test]
fn issue_10_absurd_sample_counts_are_an_error_before_allocating() {
    let (tt, kind) = fixtures().remove(0);
    let dist = TtDistribution::new(&tt, kind).unwrap();
    let p = SampleParams::default();
    let e = dist.sample(usize::MAX / 2, &p).unwrap_err();
    assert!(
        matches!(e, Error::TooLarge(_)) && e.to_string().contains("`count`"),
        "{e}"
    );
    let axes = MODES.iter().map(|&n| Axis::uniform(0.0, 1.0, n).unwrap());
    let dom = Domain::new(axes.collect()).unwrap();
    let e = dist.sample_points(&dom, usize::MAX / 2, &p).unwrap_err();
    assert!(matches!(e, Error::TooLarge(_)), "{e}");
}

#[test]
fn prioritized_sampling_fits_dense_product_of_conditionals() {
    for (tt, kind) in fixtures() {
        let dist = TtDistribution::new(&tt, kind).unwrap();
        for alpha in [0.3, 0.75] {
            let n = 200_000;
            let params = SampleParams::default().seed(9).alpha(alpha);
            let s = dist.sample(n, &params).unwrap();
            let q = dense_prioritized(&dense(&tt, kind), &MODES, alpha);
            let qs: f64 = q.iter().sum();
            assert!((qs - 1.0).abs() < 1e3 * EPS);
            let (stat, dof) = chi2(&histogram(&s, &MODES), &q, n);
            let lim = chi2_quantile(dof, Z_1E6);
            assert!(stat < lim, "{kind:?} alpha {alpha}: chi2 = {stat} >= {lim}");
        }
    }
}

#[test]
fn normalizer_and_prob_match_dense() {
    for (tt, kind) in fixtures() {
        let dist = TtDistribution::new(&tt, kind).unwrap();
        let f = tt.full().unwrap();
        let z: f64 = match kind {
            DensityKind::Squared => f.iter().map(|v| v * v).sum(),
            DensityKind::Linear => f.iter().sum(),
        };
        let d = MODES.len() as f64;
        assert!((dist.log_normalizer() - z.ln()).abs() < 64.0 * EPS * d);
        assert!((dist.normalizer() / z - 1.0).abs() < 64.0 * EPS * d);
        let p = dense(&tt, kind);
        for (flat, &pv) in p.iter().enumerate() {
            let got = dist.prob(&unravel(flat, &MODES)).unwrap();
            assert!(
                (got - pv).abs() < 64.0 * EPS * d,
                "{kind:?} {flat}: {got} vs {pv}"
            );
        }
        assert_eq!(dist.ndim(), 4);
        assert_eq!(dist.modes(), &MODES);
        assert_eq!(dist.kind(), kind);
        assert!(dist.prob(&[0, 0, 0]).is_err());
        assert!(dist.prob(&[0, 4, 0, 0]).is_err());
    }
}

#[test]
fn log_normalizer_survives_overflow() {
    let base = TensorTrain::random(&MODES, &RANKS, 3).unwrap();
    let cores: Vec<Core> = base
        .cores()
        .into_iter()
        .map(|c| Core {
            data: c.data.iter().map(|v| v * 1e100).collect(),
            ..c
        })
        .collect();
    let big = TensorTrain::from_cores(cores).unwrap();
    let (a, b) = (
        TtDistribution::squared(&base).unwrap(),
        TtDistribution::squared(&big).unwrap(),
    );
    let shift = 2.0 * 4.0 * 100.0 * std::f64::consts::LN_10;
    assert!(b.log_normalizer().is_finite());
    assert!((b.log_normalizer() - a.log_normalizer() - shift).abs() < 1e-12 * shift);
    let pos = positive_tt(&MODES, &RANKS, 4);
    let cores: Vec<Core> = pos
        .cores()
        .into_iter()
        .map(|c| Core {
            data: c.data.iter().map(|v| v * 1e-200).collect(),
            ..c
        })
        .collect();
    let tiny = TensorTrain::from_cores(cores).unwrap();
    let (a, b) = (
        TtDistribution::linear(&pos).unwrap(),
        TtDistribution::linear(&tiny).unwrap(),
    );
    let shift = -4.0 * 200.0 * std::f64::consts::LN_10;
    assert!((b.log_normalizer() - a.log_normalizer() - shift).abs() < 1e-12 * shift.abs());
    assert!((b.prob(&[1, 2, 1, 0]).unwrap() - a.prob(&[1, 2, 1, 0]).unwrap()).abs() < 1e-14);
}

#[test]
fn marginals_match_dense() {
    /// (modes, inner ranks, kept-axis sets)
    type Case = (Vec<usize>, Vec<usize>, Vec<Vec<usize>>);
    let cases: Vec<Case> = vec![
        (
            MODES.to_vec(),
            RANKS.to_vec(),
            vec![
                vec![0],
                vec![1],
                vec![3],
                vec![0, 2],
                vec![1, 3],
                vec![3, 0],
                vec![1, 2],
                vec![0, 1, 2, 3],
            ],
        ),
        (
            vec![2, 3, 2, 3, 2],
            vec![2, 3, 3, 2],
            vec![vec![0, 4], vec![1, 3], vec![2], vec![0, 2, 4], vec![4]],
        ),
    ];
    for (modes, ranks, keeps) in cases {
        for kind in [DensityKind::Squared, DensityKind::Linear] {
            let tt = match kind {
                DensityKind::Squared => TensorTrain::random(&modes, &ranks, 21).unwrap(),
                DensityKind::Linear => positive_tt(&modes, &ranks, 22),
            };
            let dist = TtDistribution::new(&tt, kind).unwrap();
            let p = dense(&tt, kind);
            // Rounding budget 64 eps r sqrt(d) (relative Frobenius), probabilities <= 1.
            let r = tt.max_rank() as f64;
            let tol = 256.0 * EPS * r * r * (modes.len() as f64).sqrt();
            for keep in &keeps {
                let mut sorted = keep.clone();
                sorted.sort_unstable();
                let want = dense_marginal(&p, &modes, &sorted);
                let m = dist.marginal(keep).unwrap();
                let km: Vec<usize> = sorted.iter().map(|&k| modes[k]).collect();
                assert_eq!(m.modes(), &km[..]);
                let got = m.full().unwrap();
                for (g, w) in got.iter().zip(&want) {
                    assert!((g - w).abs() < tol, "{kind:?} keep {keep:?}: {g} vs {w}");
                }
            }
        }
    }
}

#[test]
fn marginal_rejects_bad_axes() {
    let dist = TtDistribution::squared(&TensorTrain::random(&MODES, &RANKS, 1).unwrap()).unwrap();
    for keep in [vec![], vec![0, 0], vec![4], vec![1, 7]] {
        assert!(
            matches!(dist.marginal(&keep), Err(Error::Shape(_))),
            "{keep:?}"
        );
    }
}

#[test]
fn sampling_is_deterministic_across_thread_counts() {
    let dom = Domain::uniform(4, -1.0, 1.0, 6).unwrap();
    for kind in [DensityKind::Squared, DensityKind::Linear] {
        let tt = match kind {
            DensityKind::Squared => TensorTrain::random(&[6; 4], &[3, 4, 3], 2).unwrap(),
            DensityKind::Linear => positive_tt(&[6; 4], &[3, 4, 3], 2),
        };
        let dist = TtDistribution::new(&tt, kind).unwrap();
        let params = SampleParams::default().seed(42).alpha(0.2).spread(true);
        let count = 5 * SAMPLE_CHUNK + 17;
        let a = in_pool(1, || dist.sample(count, &params).unwrap());
        let b = in_pool(2, || dist.sample(count, &params).unwrap());
        assert_eq!(a, b);
        let pa = in_pool(1, || dist.sample_points(&dom, count, &params).unwrap());
        let pb = in_pool(2, || dist.sample_points(&dom, count, &params).unwrap());
        assert_eq!(bits(&pa), bits(&pb));
        let other = dist.sample(count, &params.seed(43)).unwrap();
        assert_ne!(a, other);
    }
}

#[test]
fn sampling_in_high_dimension_stays_finite() {
    let d = 100;
    let tt = TensorTrain::random(&vec![8; d], &vec![4; d - 1], 5).unwrap();
    let dist = TtDistribution::squared(&tt).unwrap();
    assert!(dist.log_normalizer().is_finite());
    let s = dist
        .sample(300, &SampleParams::default().alpha(0.5))
        .unwrap();
    assert!(s.iter().all(|&i| i < 8));
    let pos = positive_tt(&vec![8; d], &vec![4; d - 1], 6);
    let lin = TtDistribution::linear(&pos).unwrap();
    assert!(lin.log_normalizer().is_finite() && lin.log_normalizer() > 100.0);
    let s = lin.sample(300, &SampleParams::default()).unwrap();
    assert!(s.iter().all(|&i| i < 8));
}

#[test]
fn spread_points_stay_in_their_cells() {
    let dom = Domain::new(vec![
        Axis::uniform(-1.0, 1.0, 5).unwrap(),
        Axis::chebyshev(0.0, 2.0, 6).unwrap(),
        Axis::discrete(3).unwrap(),
        Axis::points(vec![0.0, 0.1, 0.5, 2.0]).unwrap(),
    ])
    .unwrap();
    let tt = TensorTrain::random(&dom.modes(), &[3, 3, 3], 8).unwrap();
    let dist = TtDistribution::squared(&tt).unwrap();
    let count = 3000;
    let base = SampleParams::default().seed(3);
    let idx = dist.sample(count, &base).unwrap();
    let nodes = dist.sample_points(&dom, count, &base).unwrap();
    let spread = dist.sample_points(&dom, count, &base.spread(true)).unwrap();
    let mut moved = 0;
    for (l, row) in idx.chunks_exact(4).enumerate() {
        for (k, &i) in row.iter().enumerate() {
            let (x0, xs) = (nodes[l * 4 + k], spread[l * 4 + k]);
            let axis = dom.axis(k);
            let ns = dom.nodes(k);
            assert_eq!(x0, ns[i]);
            if axis.is_discrete() {
                assert_eq!(xs, i as f64);
                continue;
            }
            let (lo, hi) = axis.bounds();
            let left = if i == 0 {
                lo
            } else {
                0.5 * (ns[i - 1] + ns[i])
            };
            let right = if i + 1 == ns.len() {
                hi
            } else {
                0.5 * (ns[i] + ns[i + 1])
            };
            assert!(
                xs >= left && xs <= right,
                "axis {k} node {i}: {xs} not in [{left}, {right}]"
            );
            moved += usize::from(xs != x0);
        }
    }
    assert!(moved > count);
    assert!(matches!(
        dist.sample_points(&Domain::uniform(4, 0.0, 1.0, 5).unwrap(), 10, &base),
        Err(Error::Shape(_))
    ));
}

#[test]
fn bad_parameters_are_rejected() {
    let tt = TensorTrain::random(&MODES, &RANKS, 1).unwrap();
    let dist = TtDistribution::squared(&tt).unwrap();
    for alpha in [1.0, f64::NAN, -0.1, 2.0, f64::INFINITY] {
        let e = dist
            .sample(10, &SampleParams::default().alpha(alpha))
            .unwrap_err();
        assert!(
            matches!(&e, Error::InvalidParam { name: "alpha", .. }),
            "{alpha}: {e}"
        );
    }
    let e = dist.sample(0, &SampleParams::default()).unwrap_err();
    assert!(matches!(e, Error::InvalidParam { name: "count", .. }));
    assert!(TtDistribution::squared(&TensorTrain::zeros(&MODES).unwrap()).is_err());
    assert!(TtDistribution::with_tolerance(&tt, DensityKind::Linear, -1.0).is_err());
}

#[test]
fn linear_rejects_negative_tensors() {
    // Small: a random TT has negative entries.
    let tt = TensorTrain::random(&MODES, &RANKS, 1).unwrap();
    let e = TtDistribution::linear(&tt).unwrap_err();
    assert!(e.to_string().contains("not nonnegative") || e.to_string().contains("sums to"));
    // Large (2^24 entries): only the univariate marginals are checked; one is negative.
    let mut v = vec![1.0; 64];
    v[5] = -1.0;
    let big = TensorTrain::rank1(&[vec![1.0; 64], v, vec![1.0; 64], vec![1.0; 64]]).unwrap();
    let e = TtDistribution::linear(&big).unwrap_err().to_string();
    assert!(e.contains("axis 1") && e.contains("index 5"), "{e}");
    // Large with positive marginals but negative entries: 1 + f(x) g(y) with zero-mean f, g.
    let n = 1500;
    let f: Vec<f64> = (0..n)
        .map(|i| if i % 2 == 0 { 3.0 } else { -3.0 })
        .collect();
    let c0 = Core {
        r0: 1,
        n,
        r1: 2,
        data: [vec![1.0; n], f.clone()].concat(),
    };
    let mut c1 = Core::zeros(2, n, 1);
    for (i, &fi) in f.iter().enumerate() {
        *c1.at_mut(0, i, 0) = 1.0;
        *c1.at_mut(1, i, 0) = fi;
    }
    let tt = TensorTrain::from_cores(vec![c0, c1]).unwrap();
    let dist = TtDistribution::linear(&tt).unwrap();
    let e = dist
        .sample(100, &SampleParams::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("axis 1"), "{e}");
    // A positive TT is accepted, and its probabilities sum to one.
    let pos = positive_tt(&MODES, &RANKS, 2);
    let d = TtDistribution::linear(&pos).unwrap();
    let total: f64 = (0..72).map(|f| d.prob(&unravel(f, &MODES)).unwrap()).sum();
    assert!((total - 1.0).abs() < 1e3 * EPS);
}

/// The product of the clamped conditionals of `linear_clamped` for a signed dense tensor:
/// `max(sigma, 0)` normalized, or `|sigma|` where no entry is positive, `sigma` the signed
/// prefix marginals.
fn dense_clamped(f: &[f64], modes: &[usize]) -> Vec<f64> {
    let mut q = vec![1.0; f.len()];
    for k in 0..modes.len() {
        let prefix: Vec<usize> = (0..=k).collect();
        let sigma = dense_marginal(f, modes, &prefix);
        let n = modes[k];
        let mut cond = vec![0.0; sigma.len()];
        for (pre, block) in sigma.chunks_exact(n).enumerate() {
            let pos = block.iter().any(|&v| v > 0.0);
            let t: Vec<f64> = block
                .iter()
                .map(|&v| if pos { v.max(0.0) } else { v.abs() })
                .collect();
            let s: f64 = t.iter().sum();
            for i in 0..n {
                cond[pre * n + i] = t[i] / s;
            }
        }
        for (flat, qv) in q.iter_mut().enumerate() {
            let idx = unravel(flat, modes);
            let f = idx[..=k].iter().zip(modes).fold(0, |f, (&i, &m)| f * m + i);
            *qv *= cond[f];
        }
    }
    q
}

#[test]
fn linear_clamped_equals_linear_on_nonnegative_tensors_and_clamps_signed_ones() {
    let pos = positive_tt(&MODES, &RANKS, 4);
    let sp = SampleParams::default().seed(9).alpha(0.5);
    let a = TtDistribution::linear(&pos)
        .unwrap()
        .sample(500, &sp)
        .unwrap();
    let b = TtDistribution::linear_clamped(&pos)
        .unwrap()
        .sample(500, &sp)
        .unwrap();
    assert_eq!(a, b);
    // A signed TT (a positive one minus a random one: about a third of the entries are
    // negative), whose sum is positive.
    let neg = TensorTrain::random(&MODES, &RANKS, 21).unwrap();
    let neg = neg.scale(0.8 * pos.full().unwrap().iter().sum::<f64>() / 72.0);
    let tt = pos.sub(&neg).unwrap();
    let f = tt.full().unwrap();
    let negatives = f.iter().filter(|&&v| v < 0.0).count();
    assert!(negatives >= 5, "{negatives} negative entries");
    assert!(TtDistribution::linear(&tt).is_err());
    let dist = TtDistribution::linear_clamped(&tt).unwrap();
    let n = 200_000;
    let s = dist.sample(n, &SampleParams::default().seed(5)).unwrap();
    let p = dense_clamped(&f, &MODES);
    let h = histogram(&s, &MODES);
    for (flat, (&c, &pi)) in h.iter().zip(&p).enumerate() {
        assert!(
            pi > 0.0 || c == 0,
            "index {flat} of probability 0 drawn {c} times"
        );
    }
    let (stat, dof) = chi2(&h, &p, n);
    let q = chi2_quantile(dof, Z_1E6);
    assert!(stat < q, "chi2 = {stat} >= {q} (dof {dof})");
}

#[test]
fn public_types_are_send_sync() {
    fn check<T: Send + Sync>() {}
    check::<TtDistribution>();
    check::<ConditionedBatch>();
    check::<SampleParams>();
}

/// The goodness-of-fit test has power: samples of `P^2` fail against `|P|` (and the stats of
/// the right distribution are far below the threshold).
#[test]
fn chi2_detects_a_wrong_distribution() {
    let tt = TensorTrain::random(&MODES, &RANKS, 11).unwrap();
    let dist = TtDistribution::squared(&tt).unwrap();
    let n = 200_000;
    let s = dist.sample(n, &SampleParams::default().seed(5)).unwrap();
    let h = histogram(&s, &MODES);
    let f = tt.full().unwrap();
    let z: f64 = f.iter().map(|v| v.abs()).sum();
    let wrong: Vec<f64> = f.iter().map(|v| v.abs() / z).collect();
    let (stat, dof) = chi2(&h, &wrong, n);
    assert!(dof > 40);
    assert!(stat > 10.0 * chi2_quantile(dof, Z_1E6), "{stat}");
    let (ok, dof) = chi2(&h, &dense(&tt, DensityKind::Squared), n);
    assert!(ok < chi2_quantile(dof, Z_1E6), "{ok}");
}

#[test]
fn prepared_squared_distribution_equals_the_general_one() {
    // A right-orthogonal TT scaled far from 1 in core 0: skipping the orthogonalization
    // must give the same normalizer, probabilities and samples up to rounding.
    let mut tt = TensorTrain::random(&MODES, &[3, 4, 2], 11)
        .unwrap()
        .scale(1e150);
    tt.orthogonalize_right();
    let a = TtDistribution::squared(&tt).unwrap();
    let b = TtDistribution::squared_right_orthogonal(&tt).unwrap();
    let d = MODES.len() as f64;
    // log Z is about 690 here, so its rounding is relative to that.
    assert!((a.log_normalizer() - b.log_normalizer()).abs() < 64.0 * EPS * d * 690.0);
    for flat in 0..MODES.iter().product::<usize>() {
        let idx = unravel(flat, &MODES);
        let (pa, pb) = (a.prob(&idx).unwrap(), b.prob(&idx).unwrap());
        assert!((pa - pb).abs() < 64.0 * EPS * d, "{flat}: {pa} vs {pb}");
    }
    // A TT that is not right-orthogonal gives a different (wrong) normalizer: the
    // precondition matters.
    let raw = TensorTrain::random(&MODES, &[3, 4, 2], 11).unwrap();
    let z = raw.full().unwrap().iter().map(|v| v * v).sum::<f64>().ln();
    let wrong = TtDistribution::squared_right_orthogonal(&raw).unwrap();
    assert!((wrong.log_normalizer() - z).abs() > 1e-6);
}

mod condition;
