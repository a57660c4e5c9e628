use super::strategies::coverage_pitch;
use super::*;

#[test]
fn ball_volumes_and_radii() {
    let pi = std::f64::consts::PI;
    assert!((unit_ball_volume(2) - pi).abs() < 1e-15);
    assert!((unit_ball_volume(3) - 4.0 * pi / 3.0).abs() < 1e-15);
    assert!((unit_ball_volume(6) - pi.powi(3) / 6.0).abs() < 1e-14);
    for d in [2, 3, 6] {
        let r = target_radius(d, 0.005);
        assert!((unit_ball_volume(d) * r.powi(d as i32) - 0.005).abs() < 1e-15);
    }
}

#[test]
fn segment_hits() {
    let t = Target {
        center: vec![0.5, 0.5],
        radius: 0.1,
    };
    // Enters at x = 0.4 of a segment from 0.2 to 0.6: s = 0.5.
    let s = t.segment_hit(&[0.2, 0.5], &[0.6, 0.5]).unwrap();
    assert!((s - 0.5).abs() < 1e-15);
    assert_eq!(t.segment_hit(&[0.5, 0.5], &[0.9, 0.9]), Some(0.0));
    assert_eq!(t.segment_hit(&[0.2, 0.8], &[0.8, 0.8]), None);
    assert_eq!(t.segment_hit(&[0.2, 0.5], &[0.3, 0.5]), None);
    // A segment that passes through entirely within one step is detected.
    assert!(t.segment_hit(&[0.0, 0.5], &[1.0, 0.5]).is_some());
}

/// A strategy that always moves in a fixed direction.
struct Straight(Vec<f64>);
impl Strategy for Straight {
    fn reset(&mut self, _start: &[f64]) {}
    fn command(&mut self, _state: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&self.0);
    }
}

#[test]
fn trial_time_speed_limit_and_box() {
    let sim = SimParams::default();
    let t = Target {
        center: vec![0.9, 0.5],
        radius: 0.05,
    };
    // 10x too fast: the harness limits the speed to 0.1, so 0.35 units take 3.5 s.
    let mut s = Straight(vec![1.0, 0.0]);
    let hit = run_trial(&mut s, &[0.5, 0.5], &t, &sim).unwrap();
    assert!((hit - 3.5).abs() < 1e-9, "{hit}");
    // Moving away, the clamp keeps the state in the box and the limit ends the trial.
    let mut s = Straight(vec![-1.0, 0.0]);
    let short = SimParams {
        time_limit: 20.0,
        ..sim
    };
    assert_eq!(run_trial(&mut s, &[0.5, 0.5], &t, &short), None);
    assert!(SimParams { dt: 0.0, ..sim }.validate().is_err());
}

fn segment_dist(a: &[f64], b: &[f64], x: &[f64]) -> f64 {
    let e = [b[0] - a[0], b[1] - a[1]];
    let ee = e[0] * e[0] + e[1] * e[1];
    let s = if ee == 0.0 {
        0.0
    } else {
        (((x[0] - a[0]) * e[0] + (x[1] - a[1]) * e[1]) / ee).clamp(0.0, 1.0)
    };
    dist2(&[a[0] + s * e[0], a[1] + s * e[1]], x).sqrt()
}

#[test]
fn spiral_covers_the_square() {
    let r = target_radius(2, 0.005);
    let p = PathStrategy::spiral(&[0.5, 0.5], coverage_pitch(2, r), 0.1, 0.01).unwrap();
    let pts = p.points();
    assert!(pts.chunks_exact(2).all(in_unit_box));
    // Every point of a grid on the square is within the target radius of the path.
    let n = 41;
    for i in 0..n {
        for j in 0..n {
            let x = [i as f64 / (n - 1) as f64, j as f64 / (n - 1) as f64];
            let best = pts
                .chunks_exact(2)
                .zip(pts.chunks_exact(2).skip(1))
                .map(|(a, b)| segment_dist(a, b, &x))
                .fold(f64::INFINITY, f64::min);
            assert!(best <= r, "{x:?}: {best}");
        }
    }
    assert!(PathStrategy::spiral(&[0.5; 4], 0.1, 0.1, 0.01).is_none());
}

#[test]
fn spirals_and_sampling_find_targets() {
    let gmm = crate::gmm::Gmm::random(2, 6, 0.01, 1).unwrap();
    let sim = SimParams::default();
    let r = target_radius(2, 0.005);
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(3);
    let target = Target::sample(&gmm, r, &mut rng);
    let start = default_start(2);
    let mut spiral = PathStrategy::spiral(&start, coverage_pitch(2, r), 0.1, 0.01).unwrap();
    assert!(run_trial(&mut spiral, &start, &target, &sim).is_some());
    let mut es =
        PathStrategy::ellipsoidal_spirals(&gmm, coverage_pitch(2, r), 2.5, 0.1, 0.01).unwrap();
    let _ = run_trial(&mut es, &start, &target, &sim);
    let mut s = SamplingStrategy::new(gmm.clone(), 0.1, 0.01, 4);
    let a = run_trial(&mut s, &start, &target, &sim);
    let b = run_trial(&mut s, &start, &target, &sim);
    assert_eq!(a, b, "reset restarts the sample stream");
    // 3-D paths stay in the box.
    let g3 = crate::gmm::Gmm::random(3, 6, 0.01, 1).unwrap();
    let r3 = target_radius(3, 0.005);
    let c = PathStrategy::spiral(&default_start(3), coverage_pitch(3, r3), 0.1, 0.01).unwrap();
    assert!(c.points().chunks_exact(3).all(in_unit_box));
    let e = PathStrategy::ellipsoidal_spirals(&g3, coverage_pitch(3, r3), 2.5, 0.1, 0.01).unwrap();
    assert!(e.points().chunks_exact(3).all(in_unit_box));
}

fn small(dim: usize) -> CompareParams {
    CompareParams {
        gmms: 3,
        trials: 3,
        time_limit: 300.0,
        strategies: vec![
            StrategyKind::Sampling,
            StrategyKind::Spiral,
            StrategyKind::EllipsoidalSpirals,
        ],
        ..CompareParams::thesis(dim)
    }
}

#[test]
fn compare_is_deterministic_and_well_formed() {
    let p = small(2);
    let a = compare(&p).unwrap();
    let b = compare(&p).unwrap();
    assert_eq!(a.records.len(), 3);
    for (x, y) in a.records.iter().zip(&b.records) {
        assert_eq!(x.times, y.times);
        assert_eq!(x.trials, 9);
        assert!((0.0..=1.0).contains(&x.success_rate));
        if let Some(t) = x.mean_time {
            assert!(t >= 0.0 && t <= p.time_limit);
            assert!(x.mean_time_censored >= t - 1e-9);
        }
    }
    // In 6-D the spirals are skipped.
    let r6 = compare(&CompareParams {
        gmms: 2,
        trials: 2,
        ..small(6)
    })
    .unwrap();
    assert_eq!(r6.records.len(), 1);
    assert_eq!(r6.records[0].strategy, "sampling");
    let text = a.to_string();
    assert!(text.contains("ellipsoidal-spirals"), "{text}");
}

#[test]
fn compare_errors() {
    assert!(compare(&CompareParams { dim: 0, ..small(2) }).is_err());
    assert!(compare(&CompareParams {
        gmms: 0,
        ..small(2)
    })
    .is_err());
    assert!(compare(&CompareParams {
        speed: -1.0,
        ..small(2)
    })
    .is_err());
    assert!(compare(&CompareParams {
        start: Some(vec![2.0, 0.5]),
        ..small(2)
    })
    .is_err());
    assert!(compare(&CompareParams {
        strategies: vec![StrategyKind::Spiral],
        ..small(6)
    })
    .is_err());
}

#[test]
fn cumulative_curves_are_averages() {
    let p = CurveParams {
        base: small(2),
        attempts: 4,
        resample_target: false,
    };
    let r = cumulative_curves(&p).unwrap();
    assert_eq!(r.total_runs, 9);
    for c in &r.curves {
        assert!(c.mean.len() <= 4);
        assert!(c.runs.windows(2).all(|w| w[0] >= w[1]));
        assert!(c.mean.iter().all(|v| v.is_finite() && *v >= 0.0));
    }
    assert!(cumulative_curves(&CurveParams { attempts: 0, ..p }).is_err());
}

#[test]
fn ergodic_strategy_runs_in_compare_and_curves() {
    let p = CompareParams {
        gmms: 1,
        trials: 2,
        time_limit: 200.0,
        strategies: vec![StrategyKind::Ergodic],
        ergodic: ErgodicStrategyParams {
            basis: 6,
            closed_form: true,
            ..ErgodicStrategyParams::default()
        },
        ..CompareParams::thesis(2)
    };
    let a = compare(&p).unwrap();
    assert_eq!(a.records[0].strategy, "ergodic");
    assert_eq!(a.records[0].times, compare(&p).unwrap().records[0].times);
    let c = cumulative_curves(&CurveParams {
        base: p,
        attempts: 3,
        resample_target: true,
    })
    .unwrap();
    assert_eq!(c.curves.len(), 1);
}

/// A state exactly on a face (the thesis's 3-D start) must not trap the controller there.
#[test]
fn ergodic_strategy_leaves_a_face() {
    let gmm = crate::gmm::Gmm::isotropic(vec![1.0], vec![vec![0.5, 0.5, 0.5]], 0.01).unwrap();
    let params = ErgodicStrategyParams {
        basis: 6,
        closed_form: true,
        ..ErgodicStrategyParams::default()
    };
    let prep = ErgodicPrepared::new(&gmm, &params, 0.1, 0.01).unwrap();
    let mut s = prep.strategy().unwrap();
    let sim = SimParams::default();
    let target = Target {
        center: vec![0.5, 0.5, 0.5],
        radius: 0.1,
    };
    let hit = run_trial(s.as_mut(), &[0.5, 0.5, 0.0], &target, &sim);
    assert!(hit.is_some_and(|t| t < 100.0), "{hit:?}");
}

#[test]
fn insertion_is_deterministic_and_well_formed() {
    use super::insertion::{insertion, InsertionParams};
    let p = InsertionParams {
        trials: 2,
        sim: SimParams {
            time_limit: 5.0,
            ..SimParams::default()
        },
        ergodic: ErgodicStrategyParams {
            basis: 4,
            ..ErgodicStrategyParams::default()
        },
        ..InsertionParams::default()
    };
    let a = insertion(&p).unwrap();
    let b = insertion(&p).unwrap();
    let names: Vec<&str> = a.records.iter().map(|r| r.strategy.as_str()).collect();
    assert_eq!(names, ["closed-loop", "open-loop", "gmm-sampling"]);
    for (x, y) in a.records.iter().zip(&b.records) {
        assert_eq!(x.times, y.times);
        assert_eq!(x.trials, 2);
    }
    assert!(insertion(&InsertionParams {
        block_prob: 2.0,
        ..p.clone()
    })
    .is_err());
    assert!(insertion(&InsertionParams { trials: 0, ..p }).is_err());
}
