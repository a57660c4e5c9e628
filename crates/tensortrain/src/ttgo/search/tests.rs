use super::*;
use crate::tt::tt_svd;

/// All multi-indices in C order with their values, from the dense tensor.
fn brute(tt: &TensorTrain) -> Vec<(Vec<usize>, f64)> {
    let full = tt.full().unwrap();
    let modes = tt.modes();
    let mut idx = vec![0usize; modes.len()];
    let mut out = Vec::with_capacity(full.len());
    for &v in &full {
        out.push((idx.clone(), v));
        for k in (0..modes.len()).rev() {
            idx[k] += 1;
            if idx[k] < modes[k] {
                break;
            }
            idx[k] = 0;
        }
    }
    out
}

/// Brute-force ranking by `|value|` descending, ties by multi-index.
fn brute_sorted(tt: &TensorTrain) -> Vec<(Vec<usize>, f64)> {
    let mut all = brute(tt);
    all.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()).then_with(|| a.0.cmp(&b.0)));
    all
}

/// Rounding of values recomputed from the right-orthogonalized cores: relative to the norm
/// of the whole tensor (QR is backward stable in the Frobenius norm), a few ulps per core and
/// rank.
fn value_tol(tt: &TensorTrain) -> f64 {
    64.0 * f64::EPSILON * (tt.ndim() * tt.max_rank() * tt.max_rank()) as f64 * tt.norm()
}

const SHAPES: &[(&[usize], &[usize])] = &[
    (&[7], &[]),
    (&[1], &[]),
    (&[3, 4, 5], &[2, 3]),
    (&[5, 6], &[3]),
    (&[1, 4, 1, 3], &[1, 2, 2]),
    (&[2, 3, 2, 2, 3], &[2, 3, 3, 2]),
    (&[4, 1, 6], &[3, 2]),
];

#[test]
fn argmax_is_exact_when_the_beam_covers_all_prefixes() {
    for &(modes, ranks) in SHAPES {
        let nprefix: usize = modes[..modes.len() - 1].iter().product();
        for seed in 0..24 {
            let tt = TensorTrain::random(modes, ranks, seed).unwrap();
            let truth = &brute_sorted(&tt)[0];
            for cs in [0, 1] {
                let params = SearchParams::default()
                    .beam(nprefix.max(1))
                    .coordinate_sweeps(cs);
                let got = top_k(&tt, &params).unwrap();
                assert_eq!(got.len(), 1);
                assert_eq!(got[0].idx, truth.0, "modes {modes:?} seed {seed} cs {cs}");
                assert!((got[0].value - truth.1).abs() <= value_tol(&tt));
            }
        }
    }
}

#[test]
fn top_k_list_is_exact_when_the_beam_covers_all_entries() {
    for &(modes, ranks) in SHAPES {
        let numel: usize = modes.iter().product();
        for seed in 100..112 {
            let tt = TensorTrain::random(modes, ranks, seed).unwrap();
            let truth = brute_sorted(&tt);
            let k = numel.min(10);
            let params = SearchParams::default().beam(numel).top_k(k);
            let got = top_k(&tt, &params).unwrap();
            let got_idx: Vec<_> = got.iter().map(|c| c.idx.clone()).collect();
            let want_idx: Vec<_> = truth[..k].iter().map(|c| c.0.clone()).collect();
            assert_eq!(got_idx, want_idx, "modes {modes:?} seed {seed}");
            for (c, t) in got.iter().zip(&truth) {
                assert!((c.value - t.1).abs() <= value_tol(&tt));
            }
        }
    }
}

#[test]
fn results_are_sorted_distinct_and_exact_values() {
    let tt = TensorTrain::random(&[6, 5, 7, 4], &[3, 4, 3], 7).unwrap();
    for sweeps in [1, 2, 4] {
        let params = SearchParams::default().beam(30).top_k(30).sweeps(sweeps);
        let got = top_k(&tt, &params).unwrap();
        assert_eq!(got.len(), 30);
        for w in got.windows(2) {
            assert!(w[0].value.abs() >= w[1].value.abs());
        }
        let mut idx: Vec<_> = got.iter().map(|c| c.idx.clone()).collect();
        idx.sort();
        idx.dedup();
        assert_eq!(idx.len(), got.len(), "duplicates with sweeps = {sweeps}");
        for c in &got {
            assert!((c.value - tt.eval(&c.idx)).abs() <= value_tol(&tt));
        }
    }
}

#[test]
fn fewer_candidates_than_asked_when_the_grid_is_small() {
    let tt = TensorTrain::random(&[2, 2], &[2], 1).unwrap();
    let got = top_k(&tt, &SearchParams::default().beam(10).top_k(10)).unwrap();
    assert_eq!(got.len(), 4);
}

#[test]
fn a_moderate_beam_usually_finds_the_argmax() {
    let mut hits = 0;
    let trials = 60;
    for seed in 0..trials {
        let tt = TensorTrain::random(&[8, 8, 8, 8, 8], &[4, 4, 4, 4], 1000 + seed).unwrap();
        let truth = &brute_sorted(&tt)[0];
        let got = top_k(&tt, &SearchParams::default().beam(32)).unwrap();
        hits += usize::from(got[0].idx == truth.0);
    }
    // A beam of 32 out of 4096 prefixes of length 4: measured 54 / 60 when written (the
    // search is deterministic, so this only moves when the algorithm does).
    assert!(hits * 10 >= trials as usize * 8, "{hits} / {trials}");
}

#[test]
fn coordinate_sweeps_never_make_a_candidate_worse_and_end_at_a_coordinate_maximum() {
    for seed in 0..16 {
        let tt = TensorTrain::random(&[6, 7, 5, 6], &[3, 4, 3], 500 + seed).unwrap();
        let p = PreparedTt::new(&tt).unwrap();
        let params = SearchParams::default()
            .beam(8)
            .top_k(8)
            .coordinate_sweeps(0);
        let mut ws = SearchWorkspace::new();
        let before = top_k_prepared(&p, &params, &mut ws).unwrap();
        let mut idx: Vec<usize> = before.iter().flat_map(|c| c.idx.clone()).collect();
        let mut vals = Vec::new();
        coord::improve(&p, 0, &[1.0], &mut idx, &mut vals, 100, &mut ws);
        let tol = value_tol(&tt);
        for (j, c) in before.iter().enumerate() {
            let after = &idx[j * 4..(j + 1) * 4];
            let v = with_exp(vals[j], p.scale_exponent());
            assert!(v.abs() >= c.value.abs() - tol, "seed {seed} candidate {j}");
            assert!((v - tt.eval(after)).abs() <= tol);
            for k in 0..4 {
                let mut x = after.to_vec();
                for i in 0..tt.modes()[k] {
                    x[k] = i;
                    assert!(tt.eval(&x).abs() <= v.abs() + tol, "axis {k} improves");
                }
            }
        }
    }
}

/// Rows 1..=3 of axis 0 are a wide bump of large mass spread evenly over axis 1; row 5 is a
/// narrower secondary bump whose mass sits on one entry, the global maximum `P(5, 0) = 2.9`.
fn two_bumps() -> TensorTrain {
    let (n0, n1) = (7, 10);
    let mut m = vec![0.1; n0 * n1];
    for (row, w) in [(1, 1.0), (2, 0.99), (3, 0.98)] {
        m[row * n1..(row + 1) * n1].fill(w);
    }
    m[5 * n1..6 * n1].fill(0.0);
    m[5 * n1] = 2.9;
    tt_svd(&m, &[n0, n1], 0.0, 10).unwrap()
}

#[test]
fn the_peak_priority_keeps_a_secondary_peak_that_plain_ranking_drops() {
    let tt = two_bumps();
    let base = SearchParams::default().beam(2).coordinate_sweeps(0);
    let plain = top_k(&tt, &base.clone().peak_epsilon(1.0)).unwrap();
    assert_eq!(plain[0].idx[0], 1, "plain ranking keeps rows 1 and 2");
    assert!((plain[0].value - 1.0).abs() < 1e-12);
    let peaked = top_k(&tt, &base.clone()).unwrap();
    assert_eq!(peaked[0].idx, vec![5, 0]);
    assert!((peaked[0].value - 2.9).abs() < 1e-12);
    // A discrete first axis has no neighbours, so it ranks by mass alone.
    let discrete = top_k(&tt, &base.continuous(Some(vec![false, true]))).unwrap();
    assert_eq!(discrete[0].idx[0], 1);
}

#[test]
fn conditioned_search_equals_brute_force_on_the_slice() {
    for seed in 0..12 {
        let tt = TensorTrain::random(&[3, 4, 5, 4], &[3, 4, 3], 900 + seed).unwrap();
        let p = PreparedTt::new(&tt).unwrap();
        let mut ws = SearchWorkspace::new();
        for prefix in [vec![], vec![2], vec![1, 3], vec![0, 2, 4]] {
            let params = SearchParams::default().beam(240).top_k(3);
            let got = top_k_conditioned(&p, &prefix, &params, &mut ws).unwrap();
            let mut slice: Vec<_> = brute(&tt)
                .into_iter()
                .filter(|(x, _)| x[..prefix.len()] == prefix[..])
                .map(|(x, v)| (x[prefix.len()..].to_vec(), v))
                .collect();
            slice.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()).then_with(|| a.0.cmp(&b.0)));
            for (c, t) in got.iter().zip(&slice) {
                assert_eq!(c.idx, t.0, "seed {seed} prefix {prefix:?}");
                assert!((c.value - t.1).abs() <= value_tol(&tt));
            }
        }
    }
}

#[test]
fn search_is_deterministic_and_workspace_reuse_changes_nothing() {
    let params = SearchParams::default()
        .beam(40)
        .top_k(12)
        .sweeps(3)
        .coordinate_sweeps(2);
    let a = TensorTrain::random(&[9, 8, 7, 6, 5], &[5, 6, 6, 5], 3).unwrap();
    let b = TensorTrain::random(&[4, 12, 3], &[4, 3], 4).unwrap();
    let fresh_a = top_k(&a, &params).unwrap();
    let fresh_b = top_k(&b, &params).unwrap();
    let mut ws = SearchWorkspace::new();
    for _ in 0..2 {
        assert_eq!(top_k_with(&a, &params, &mut ws).unwrap(), fresh_a);
        assert_eq!(top_k_with(&b, &params, &mut ws).unwrap(), fresh_b);
    }
}

#[test]
fn prepared_tt_is_right_orthogonal_and_represents_the_same_tensor() {
    let tt = TensorTrain::random(&[5, 6, 4], &[4, 3], 11)
        .unwrap()
        .scale(1e200);
    let p = PreparedTt::new(&tt).unwrap();
    assert!(p.is_right_orthogonal(64.0 * f64::EPSILON * 24.0));
    let m = p
        .tt()
        .core(0)
        .data
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    assert!((1.0..2.0).contains(&m));
    let x = [3, 2, 1];
    let want = tt.eval(&x);
    assert!((p.value(&x).unwrap() - want).abs() <= value_tol(&tt));
    let got = top_k(&tt, &SearchParams::default()).unwrap();
    assert!(got[0].value.abs() > 1e199);
}

#[test]
fn bad_parameters_are_rejected_by_name() {
    let tt = TensorTrain::random(&[3, 3], &[2], 0).unwrap();
    let name = |p: SearchParams| match top_k(&tt, &p) {
        Err(Error::InvalidParam { name, .. }) => name,
        other => panic!("expected a parameter error, got {other:?}"),
    };
    let d = SearchParams::default;
    assert_eq!(name(d().beam(0)), "beam");
    assert_eq!(name(d().top_k(0)), "top_k");
    assert_eq!(name(d().beam(5).top_k(6)), "top_k");
    assert_eq!(name(d().sweeps(0)), "sweeps");
    assert_eq!(name(d().peak_epsilon(0.0)), "peak_epsilon");
    assert_eq!(name(d().peak_epsilon(1.5)), "peak_epsilon");
    assert_eq!(name(d().peak_epsilon(f64::NAN)), "peak_epsilon");
    assert_eq!(name(d().continuous(Some(vec![true]))), "continuous");
    let msg = top_k(&tt, &d().beam(5).top_k(6)).unwrap_err().to_string();
    assert!(msg.contains("1..=beam"), "{msg}");
    let p = PreparedTt::new(&tt).unwrap();
    let mut ws = SearchWorkspace::new();
    let long = top_k_conditioned(&p, &[0, 0], &d(), &mut ws);
    assert!(matches!(long, Err(Error::Shape(_))));
    let out = top_k_conditioned(&p, &[3], &d(), &mut ws);
    assert!(matches!(out, Err(Error::Shape(_))));
}

#[test]
fn non_finite_cores_are_an_error() {
    let mut tt = TensorTrain::random(&[3, 3], &[2], 0).unwrap();
    tt.core_mut(1).data[0] = f64::NAN;
    assert!(matches!(
        top_k(&tt, &SearchParams::default()),
        Err(Error::Linalg(_))
    ));
}

#[test]
fn pruning_skips_parents_of_a_concentrated_distribution_and_stays_exact() {
    // A positive rank-1 TT with one dominant entry per axis: prefix masses fall off fast, so
    // most parents are never expanded. With plain ranking (epsilon = 1) a beam of K is exact
    // for the top K of a positive product (every top-K entry has top-K prefixes).
    for seed in 0..8u64 {
        let vecs: Vec<Vec<f64>> = (0..5)
            .map(|k| {
                (0..9)
                    .map(|i| {
                        let h = (seed * 31 + k * 7 + i * 13) % 17;
                        if (i + k + seed) % 9 == 4 {
                            50.0
                        } else {
                            1.0 + h as f64 / 17.0
                        }
                    })
                    .collect()
            })
            .collect();
        let tt = TensorTrain::rank1(&vecs).unwrap();
        let k = 5;
        let params = SearchParams::default()
            .beam(k)
            .top_k(k)
            .peak_epsilon(1.0)
            .coordinate_sweeps(0);
        let mut ws = SearchWorkspace::new();
        let got = top_k_with(&tt, &params, &mut ws).unwrap();
        assert!(
            ws.expanded < ws.parents,
            "{} of {}",
            ws.expanded,
            ws.parents
        );
        let truth = brute_sorted(&tt);
        // The factors repeat across axes, so equal values occur: compare the values.
        for (c, t) in got.iter().zip(&truth) {
            let tol = 64.0 * f64::EPSILON * t.1.abs();
            assert!((c.value - t.1).abs() <= tol, "seed {seed}: {c:?} vs {t:?}");
            assert!((c.value - tt.eval(&c.idx)).abs() <= tol);
        }
    }
}

/// CPU time of this thread in seconds (Linux `schedstat`), to time under machine load.
fn thread_cpu_s() -> f64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap_or_default();
    s.split_whitespace()
        .next()
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or(0.0)
        * 1e-9
}

#[test]
#[ignore = "timing, run by hand: cargo test --release -p tensortrain cpu_timing -- --ignored --nocapture"]
fn cpu_timing() {
    let tt = TensorTrain::random(&[50; 7], &[60; 6], 1).unwrap();
    let time = |label: &str, reps: usize, f: &mut dyn FnMut()| {
        f();
        let t0 = thread_cpu_s();
        for _ in 0..reps {
            f();
        }
        eprintln!(
            "{label}: {:.3} ms CPU",
            (thread_cpu_s() - t0) / reps as f64 * 1e3
        );
    };
    let mut ws = SearchWorkspace::new();
    time("prepare", 5, &mut || drop(PreparedTt::new(&tt).unwrap()));
    let p = PreparedTt::new(&tt).unwrap();
    for cs in [0, 1] {
        let params = SearchParams::default()
            .beam(100)
            .top_k(100)
            .coordinate_sweeps(cs);
        time(&format!("search cs={cs}"), 20, &mut || {
            drop(top_k_prepared(&p, &params, &mut ws).unwrap())
        });
    }
}
