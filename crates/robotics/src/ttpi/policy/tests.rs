use super::*;
use tensortrain::{Domain, TensorTrain};

/// A random advantage on 2 state axes (continuous, discrete) and 3 action axes (discrete,
/// continuous, continuous).
fn model(seed: u64, ranks: &[usize]) -> TtFunction {
    let axes = vec![
        Axis::uniform(-1.0, 1.0, 6).unwrap(),
        Axis::discrete(3).unwrap(),
        Axis::discrete(3).unwrap(),
        Axis::uniform(0.0, 1.0, 4).unwrap(),
        Axis::uniform(-2.0, 2.0, 5).unwrap(),
    ];
    let dom = Domain::new(axes).unwrap();
    let tt = TensorTrain::random(&dom.modes(), ranks, seed).unwrap();
    TtFunction::new(tt, dom).unwrap().with_interp(Interp::Cubic)
}

/// The grid argmax over the actions by enumeration, values from the model's own evaluation.
fn brute_force(m: &TtFunction, s: &[f64]) -> (Vec<f64>, f64) {
    let dom = m.domain();
    let mut best = (Vec::new(), f64::NEG_INFINITY);
    for i in 0..3 {
        for j in 0..4 {
            for l in 0..5 {
                let a = vec![i as f64, dom.nodes(3)[j], dom.nodes(4)[l]];
                let x: Vec<f64> = s.iter().chain(&a).copied().collect();
                let v = m.eval_points(&x).unwrap()[0];
                if v > best.1 {
                    best = (a, v);
                }
            }
        }
    }
    best
}

fn states() -> Vec<f64> {
    // Off-grid continuous coordinates, every category, the ends of the axis.
    let mut s = Vec::new();
    for (t, x) in [-1.0, -0.83, -0.1, 0.37, 0.999, 1.0].iter().enumerate() {
        s.extend_from_slice(&[*x, (t % 3) as f64]);
    }
    s
}

#[test]
fn a_wide_beam_finds_the_grid_argmax() {
    for seed in 0..5 {
        let m = model(seed, &[3, 4, 5, 3]);
        // Prefixes of length 1 and 2: 3 and 12; a beam of 12 is exact.
        let p = Policy::new(m.clone(), 2, 12).unwrap();
        let st = states();
        let mut ws = p.workspace(1);
        for s in st.chunks_exact(2) {
            let (want_a, want_v) = brute_force(&m, s);
            let mut a = [0.0; 3];
            let v = p.act_with(s, &mut ws, &mut a);
            assert_eq!(a.to_vec(), want_a, "seed {seed}, state {s:?}");
            assert!(
                (v - want_v).abs() <= 1e-12 * want_v.abs().max(1.0),
                "{v} {want_v}"
            );
        }
    }
}

#[test]
fn a_narrow_beam_returns_a_consistent_candidate() {
    let m = model(7, &[4, 4, 4, 4]);
    let p = Policy::new(m.clone(), 2, 1).unwrap();
    let mut ws = p.workspace(1);
    let mut hits = 0;
    let st = states();
    for s in st.chunks_exact(2) {
        let mut a = [0.0; 3];
        let v = p.act_with(s, &mut ws, &mut a);
        let x: Vec<f64> = s.iter().chain(&a).copied().collect();
        let direct = m.eval_points(&x).unwrap()[0];
        assert!((v - direct).abs() <= 1e-12 * direct.abs().max(1.0));
        let (_, best) = brute_force(&m, s);
        assert!(v <= best + 1e-12);
        hits += usize::from(v == best);
    }
    // The mean-completion ranking is a heuristic: a greedy beam need not be exact, but it
    // should not be hopeless either.
    assert!(hits >= 1, "greedy beam never found the argmax");
}

#[test]
fn the_batch_agrees_with_single_states_and_any_thread_count() {
    let m = model(3, &[5, 6, 6, 5]);
    let p = Policy::new(m, 2, 4).unwrap();
    // More states than one chunk, so that several chunks and the matrix products run.
    let mut st = Vec::new();
    for t in 0..(2 * BATCH_CHUNK + 17) {
        let x = -1.0 + 2.0 * ((t * 37) % 101) as f64 / 100.0;
        st.extend_from_slice(&[x, (t % 3) as f64]);
    }
    let len = st.len() / 2;
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut a = vec![0.0; len * 3];
            let mut v = vec![0.0; len];
            p.act_batch(&st, &mut a, &mut v);
            (a, v)
        })
    };
    let (a1, v1) = run(1);
    let (a2, v2) = run(2);
    assert_eq!(a1, a2);
    assert_eq!(
        v1.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        v2.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    );
    let mut ws = p.workspace(1);
    for (j, s) in st.chunks_exact(2).enumerate() {
        let mut a = [0.0; 3];
        let v = p.act_with(s, &mut ws, &mut a);
        assert!((v - v1[j]).abs() <= 1e-12 * v.abs().max(1.0), "state {j}");
        assert_eq!(&a[..], &a1[j * 3..j * 3 + 3], "state {j}");
    }
}

#[test]
fn untrusted_states_are_checked() {
    let p = Policy::new(model(1, &[2, 2, 2, 2]), 2, 3).unwrap();
    let e = p.try_act(&[0.0]).unwrap_err().to_string();
    assert!(e.contains("has 1 coordinates"), "{e}");
    let e = p.try_act(&[1.5, 0.0]).unwrap_err().to_string();
    assert!(e.contains("1.5") && e.contains("[-1, 1]"), "{e}");
    let e = p.try_act(&[0.0, 0.5]).unwrap_err().to_string();
    assert!(e.contains("0.5"), "{e}");
    let e = p
        .try_act_batch(&[0.0, 1.0, f64::NAN, 0.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("row 1") && e.contains("NaN"), "{e}");
    assert!(Policy::new(model(1, &[2, 2, 2, 2]), 0, 3).is_err());
    assert!(Policy::new(model(1, &[2, 2, 2, 2]), 2, 0).is_err());
}

/// The refined action: discrete coordinates kept, continuous ones inside their axes, its
/// value the model's own evaluation there, never below the grid action's, and a local
/// maximum along each continuous coordinate (no step of 1e-4 either way gains).
#[test]
fn refined_actions_are_local_maxima_of_the_interpolant_and_never_worse() {
    for seed in 0..5 {
        let m = model(seed, &[3, 4, 5, 3]);
        let p = Policy::new(m.clone(), 2, 12).unwrap();
        let mut ws = p.workspace(1);
        let dom = m.domain().clone();
        let eval = |s: &[f64], a: &[f64]| {
            let x: Vec<f64> = s.iter().chain(a).copied().collect();
            m.eval_points(&x).unwrap()[0]
        };
        let mut moved = 0;
        for s in states().chunks_exact(2) {
            let mut a = [0.0; 3];
            let v_grid = p.act_with(s, &mut ws, &mut a);
            let grid = a;
            let v = p.refine_action(s, &mut ws, &mut a);
            assert_eq!(a[0], grid[0], "the discrete coordinate stays");
            let want = eval(s, &a);
            assert!(
                (v - want).abs() <= 1e-12 * want.abs().max(1.0),
                "{v} {want}"
            );
            assert!(
                v >= v_grid - 1e-12,
                "seed {seed}: refined {v} < grid {v_grid}"
            );
            if a != grid {
                moved += 1;
            }
            for k in 1..3 {
                let (lo, hi) = dom.axis(2 + k).bounds();
                assert!((lo..=hi).contains(&a[k]));
                for h in [-1e-4, 1e-4] {
                    let mut b = a;
                    b[k] = (a[k] + h).clamp(lo, hi);
                    assert!(
                        eval(s, &b) <= v + 1e-9 * v.abs().max(1.0),
                        "seed {seed}, axis {k}: a step of {h} gains"
                    );
                }
            }
        }
        assert!(moved > 0, "seed {seed}: no action moved off the grid");
    }
}

/// One continuous action: the refined coordinate is the maximum of the interpolant over the
/// two cells around the grid argmax (a dense scan), and a quadratic advantage sampled on the
/// nodes is maximized near its true peak, between nodes.
#[test]
fn refinement_finds_the_peak_between_nodes() {
    let axes = vec![
        Axis::uniform(-1.0, 1.0, 3).unwrap(),
        Axis::uniform(0.0, 1.0, 11).unwrap(),
    ];
    let dom = Domain::new(axes).unwrap();
    let peak = 0.37;
    // A(s, a) = -(a - peak)^2, the same for every state: rank 1.
    let mut c0 = tensortrain::Core::zeros(1, 3, 1);
    for i in 0..3 {
        *c0.at_mut(0, i, 0) = 1.0;
    }
    let mut c1 = tensortrain::Core::zeros(1, 11, 1);
    for (i, a) in dom.nodes(1).iter().enumerate() {
        *c1.at_mut(0, i, 0) = -(a - peak) * (a - peak);
    }
    let tt = TensorTrain::from_cores(vec![c0, c1]).unwrap();
    let m = TtFunction::new(tt, dom.clone())
        .unwrap()
        .with_interp(Interp::Cubic);
    let p = Policy::new(m.clone(), 1, 4).unwrap();
    let mut ws = p.workspace(1);
    let mut a = [0.0];
    p.act_with(&[0.2], &mut ws, &mut a);
    assert!((a[0] - 0.4).abs() < 1e-12, "grid argmax {a:?}");
    let v = p.refine_action(&[0.2], &mut ws, &mut a);
    let scan = (0..=20_000)
        .map(|i| 0.3 + 0.2 * i as f64 / 20_000.0)
        .map(|x| (x, m.eval_points(&[0.2, x]).unwrap()[0]))
        .fold(
            (0.0, f64::NEG_INFINITY),
            |b, c| if c.1 > b.1 { c } else { b },
        );
    assert!(
        (a[0] - scan.0).abs() < 2e-5,
        "refined {} scan {}",
        a[0],
        scan.0
    );
    assert!(v >= scan.1 - 1e-12);
    assert!(
        (a[0] - peak).abs() < 0.01,
        "refined {} against the peak {peak}",
        a[0]
    );
}

/// The register-blocked vector-matrix sum gives the bytes of the axpy sequence it replaced
/// (`out = 0`, then one axpy per stencil weight and row), for every width's tail.
#[test]
fn vecmat_into_gives_the_bytes_of_the_axpys() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    for r0 in [1, 2, 3, 5, 11, 17] {
        for r1 in (1..=20).chain([26, 30]) {
            for nb in 1..=4 {
                let data: Vec<Vec<f64>> = (0..nb)
                    .map(|_| (0..r0 * r1).map(|_| rng.random_range(-1.0..1.0)).collect())
                    .collect();
                let w: Vec<f64> = (0..nb).map(|_| rng.random_range(-1.0..1.0)).collect();
                let v: Vec<f64> = (0..r0).map(|_| rng.random_range(-1.0..1.0)).collect();
                let blocks: Vec<(&[f64], f64)> = data
                    .iter()
                    .zip(&w)
                    .map(|(d, &wi)| (d.as_slice(), wi))
                    .collect();
                let mut want = vec![0.0; r1];
                for &(block, wi) in &blocks {
                    for (row, &va) in block.chunks_exact(r1).zip(&v) {
                        for (o, x) in want.iter_mut().zip(row) {
                            *o += wi * va * x;
                        }
                    }
                }
                let mut got = vec![f64::NAN; r1];
                super::kernels::vecmat_into(&blocks, &v, r1, &mut got);
                let same = want
                    .iter()
                    .zip(&got)
                    .all(|(a, b)| a.to_bits() == b.to_bits());
                assert!(same, "r0 {r0} r1 {r1} blocks {nb}: {want:?} vs {got:?}");
            }
        }
    }
}
