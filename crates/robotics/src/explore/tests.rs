use super::strategies::coverage_pitch;
use super::table_tests::binomial_central_interval;
use super::*;

/// Runs `f` in a rayon pool of `threads` threads.
fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// The same computation in pools of 1 and 2 threads gives the same bytes: `Debug` prints every
/// `f64` in its shortest round-trip form, so equal strings mean equal bits.
fn same_bytes_with_1_and_2_threads<T: std::fmt::Debug + Send>(
    f: impl Fn() -> T + Send + Sync,
) -> T {
    let one = in_pool(1, &f);
    let two = in_pool(2, &f);
    assert_eq!(format!("{one:?}"), format!("{two:?}"));
    one
}

/// A seeded random stream.
fn rng(seed: u64) -> rand_chacha::ChaCha8Rng {
    <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(seed)
}

/// The 2-D scene of the strategy tests: a mixture of six components, the default simulation,
/// the target radius of Table 3.2, one target drawn from the mixture and the thesis's start.
fn scene_2d() -> (crate::gmm::Gmm, SimParams, f64, Target, Vec<f64>) {
    let gmm = crate::gmm::Gmm::random_exploration(2, 6, 0.01, 1).unwrap();
    let r = target_radius(2, 0.005);
    let target = Target::sample(&gmm, r, &mut rng(3));
    (gmm, SimParams::default(), r, target, default_start(2))
}

/// A small ergodic controller from the closed-form coefficients of the mixture.
fn small_ergodic() -> ErgodicStrategyParams {
    ErgodicStrategyParams {
        basis: 6,
        closed_form: true,
        ..ErgodicStrategyParams::default()
    }
}

/// Length of the polyline from `start` through row-major `points` (`d` columns).
fn path_length(start: &[f64], points: &[f64]) -> f64 {
    let d = start.len();
    let mut prev = start;
    let mut len = 0.0;
    for p in points.chunks_exact(d) {
        len += dist2(prev, p).sqrt();
        prev = p;
    }
    len
}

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
    let (gmm, sim, r, target, start) = scene_2d();
    let mut spiral = PathStrategy::spiral(&start, coverage_pitch(2, r), 0.1, 0.01).unwrap();
    assert!(run_trial(&mut spiral, &start, &target, &sim).is_some());
    // A target centred within 2.5 std of a component lies in the region the ellipsoidal
    // spirals sweep with coverage pitch, so one pass along the path finds it: within the time
    // to travel the path at full speed, plus one step for the final approach.
    let es = PathStrategy::ellipsoidal_spirals(&gmm, coverage_pitch(2, r), 2.5, 0.1, 0.01).unwrap();
    let one_pass = path_length(&start, es.points()) / sim.speed + sim.dt;
    let std = gmm.components()[0].covariance()[0].sqrt();
    let mut swept = 0;
    for seed in 0..40 {
        let t = Target::sample(&gmm, r, &mut rng(seed));
        let near = gmm
            .components()
            .iter()
            .any(|c| dist2(c.mean(), &t.center).sqrt() < 2.5 * std);
        if !near {
            continue;
        }
        swept += 1;
        let mut es =
            PathStrategy::ellipsoidal_spirals(&gmm, coverage_pitch(2, r), 2.5, 0.1, 0.01).unwrap();
        let hit = run_trial(&mut es, &start, &t, &sim);
        assert!(
            hit.is_some_and(|h| h <= one_pass),
            "{t:?}: {hit:?}, one pass {one_pass} s"
        );
    }
    // A 2-D sample falls within 2.5 std of its own component with probability 96%.
    assert!(swept >= 30, "{swept}");
    let mut s = SamplingStrategy::new(gmm.clone(), 0.1, 0.01, 4);
    let a = run_trial(&mut s, &start, &target, &sim);
    let b = run_trial(&mut s, &start, &target, &sim);
    assert!(a.is_some());
    assert_eq!(a, b, "reset restarts the sample stream");
    // 3-D paths stay in the box.
    let g3 = crate::gmm::Gmm::random_exploration(3, 6, 0.01, 1).unwrap();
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
    // The ergodic controller's pre-processing (a parallel TT-cross) is in it too.
    let with_ergodic = CompareParams {
        gmms: 2,
        trials: 2,
        time_limit: 100.0,
        strategies: StrategyKind::ALL.to_vec(),
        ergodic: ErgodicStrategyParams {
            basis: 6,
            ..ErgodicStrategyParams::default()
        },
        ..small(2)
    };
    same_bytes_with_1_and_2_threads(|| compare(&with_ergodic).unwrap());
    let a = same_bytes_with_1_and_2_threads(|| compare(&p).unwrap());
    assert_eq!(a.records.len(), 3);
    for x in &a.records {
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
    for f in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(compare(&CompareParams {
            spiral_radius_factor: f,
            ..small(2)
        })
        .is_err());
    }
    // A pitch so fine that the path would not fit in memory is refused before allocating.
    let e = compare(&CompareParams {
        spiral_radius_factor: 1e-3,
        ..small(3)
    })
    .unwrap_err();
    assert!(e.to_string().contains("waypoints"), "{e}");
}

#[test]
fn cumulative_curves_are_averages() {
    let base = CompareParams {
        strategies: vec![StrategyKind::Sampling, StrategyKind::Spiral],
        ..small(2)
    };
    let p = CurveParams {
        base: base.clone(),
        attempts: 4,
        resample_target: false,
    };
    let r = same_bytes_with_1_and_2_threads(|| cumulative_curves(&p).unwrap());
    let first = compare(&base).unwrap();
    assert_eq!(r.total_runs, 9);
    for (c, rec) in r.curves.iter().zip(&first.records) {
        assert_eq!(c.times.len(), 9);
        assert!(c.times.iter().all(|t| t.len() == 4));
        // The first attempt of every run is the trial of `compare`.
        let firsts: Vec<Option<f64>> = c.times.iter().map(|t| t[0]).collect();
        assert_eq!(firsts, rec.times, "{}", c.strategy);
        // T_c / c recomputed here: over the runs whose first c attempts all hit, and over
        // all runs with failures at the limit.
        for k in 0..4 {
            let prefix = |t: &[Option<f64>]| -> f64 {
                t[..=k]
                    .iter()
                    .map(|v| v.unwrap_or(p.base.time_limit))
                    .sum::<f64>()
                    / (k + 1) as f64
            };
            let ok: Vec<f64> = c
                .times
                .iter()
                .filter(|t| t[..=k].iter().all(Option::is_some))
                .map(|t| prefix(t))
                .collect();
            let all = c.times.iter().map(|t| prefix(t)).sum::<f64>() / 9.0;
            // Sums of at most 9 x 4 terms in another order: a few ulps of the largest.
            let tol = 64.0 * f64::EPSILON * p.base.time_limit;
            assert!(
                (c.mean_censored[k] - all).abs() <= tol,
                "{} {k}",
                c.strategy
            );
            if ok.is_empty() {
                assert!(c.mean.len() <= k);
            } else {
                assert_eq!(c.runs[k], ok.len());
                let mean = ok.iter().sum::<f64>() / ok.len() as f64;
                assert!((c.mean[k] - mean).abs() <= tol, "{} {k}", c.strategy);
            }
        }
        assert!(c.runs.windows(2).all(|w| w[0] >= w[1]));
        if rec.successes > 0 {
            assert_eq!(c.mean[0], rec.mean_time.unwrap());
        }
    }
    assert!(r.direct_time > 0.0 && r.direct_time < 2f64.sqrt() / p.base.speed);
    assert!(cumulative_curves(&CurveParams { attempts: 0, ..p }).is_err());
}

/// Issue 10 (Figure 3.6): after the system is put back at the start, a baseline must not go
/// straight back to the target. A spiral restarts its path, so every attempt takes exactly
/// as long as the first (its curve is flat); a sampler draws a fresh sample, so its attempts
/// are exchangeable. Before the fix the spiral kept its place next to the target and the
/// sampler its last waypoint, and later attempts took a few seconds.
#[test]
fn issue10_restarted_baselines_do_not_return_to_the_target() {
    let attempts = 5;
    let p = CurveParams {
        base: CompareParams {
            gmms: 5,
            trials: 8,
            strategies: vec![StrategyKind::Sampling, StrategyKind::Spiral],
            ..CompareParams::thesis(2)
        },
        attempts,
        resample_target: false,
    };
    let r = cumulative_curves(&p).unwrap();
    let (sampling, spiral) = (&r.curves[0], &r.curves[1]);
    for t in &spiral.times {
        assert!(t.iter().all(|v| *v == t[0]), "{t:?}");
    }
    // Rank test: if a run's attempts are exchangeable, its first attempt is strictly the
    // longest with probability at most 1 / attempts (exactly that without ties; ties come
    // from failures), so over n runs the count is at most Binomial(n, 1 / attempts). Accept
    // unless it is in the upper 0.1% tail. Going straight back makes the first the longest
    // in most runs.
    let longest_first = sampling
        .times
        .iter()
        .filter(|t| {
            let a = |v: &Option<f64>| v.unwrap_or(f64::INFINITY);
            t[1..].iter().all(|v| a(v) < a(&t[0]))
        })
        .count() as u64;
    let n = sampling.times.len() as u64;
    let (_, hi) = binomial_central_interval(n, 1.0 / attempts as f64, 2e-3);
    assert!(
        longest_first <= hi,
        "the first attempt is the longest in {longest_first} of {n} runs (at most {hi})"
    );
}

/// The restart of each strategy, one by one.
#[test]
fn restart_keeps_memory_but_not_the_place() {
    let (gmm, sim, r, target, start) = scene_2d();
    let again = |s: &mut dyn Strategy| {
        s.restart(&start);
        let mut state = start.clone();
        Stepper::new(2).run_until_hit(s, &mut state, &target, &sim, sim.time_limit)
    };
    let mut spiral = PathStrategy::spiral(&start, coverage_pitch(2, r), 0.1, 0.01).unwrap();
    let first = run_trial(&mut spiral, &start, &target, &sim);
    assert!(first.is_some());
    assert_eq!(again(&mut spiral), first);
    // The sampler continues its stream: not a replay of the first attempt (that is `reset`).
    let mut s = SamplingStrategy::new(gmm.clone(), 0.1, 0.01, 4);
    let first = run_trial(&mut s, &start, &target, &sim);
    assert!(first.is_some());
    assert_ne!(again(&mut s), first);
    // The ergodic controller keeps its statistics across a restart and drops them on reset.
    let prep = ErgodicPrepared::new(&gmm, &small_ergodic(), 0.1, 0.01).unwrap();
    let mut e = ErgodicStrategy::new(prep.controller().unwrap());
    let hit = run_trial(&mut e, &start, &target, &sim).unwrap();
    // One controller step per simulation step, the last one the step of the hit.
    let steps = e.controller().steps();
    assert!(steps > 0 && (steps - 1) as f64 * sim.dt <= hit && hit <= steps as f64 * sim.dt);
    e.restart(&start);
    assert_eq!(e.controller().steps(), steps);
    e.reset(&start);
    assert_eq!(e.controller().steps(), 0);
}

#[test]
fn ergodic_strategy_runs_in_compare_and_curves() {
    let p = CompareParams {
        gmms: 1,
        trials: 2,
        time_limit: 200.0,
        strategies: vec![StrategyKind::Ergodic],
        ergodic: small_ergodic(),
        ..CompareParams::thesis(2)
    };
    let a = same_bytes_with_1_and_2_threads(|| compare(&p).unwrap());
    assert_eq!(a.records[0].strategy, "ergodic");
    let curves = CurveParams {
        base: p,
        attempts: 3,
        resample_target: true,
    };
    let c = same_bytes_with_1_and_2_threads(|| cumulative_curves(&curves).unwrap());
    assert_eq!(c.curves.len(), 1);
    assert_eq!(c.curves[0].times.len(), 2);
}

/// A state exactly on a face (the thesis's 3-D start) must not trap the controller there.
#[test]
fn ergodic_strategy_leaves_a_face() {
    let gmm = crate::gmm::Gmm::isotropic(vec![1.0], vec![vec![0.5, 0.5, 0.5]], 0.01).unwrap();
    let prep = ErgodicPrepared::new(&gmm, &small_ergodic(), 0.1, 0.01).unwrap();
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
    let a = same_bytes_with_1_and_2_threads(|| insertion(&p).unwrap());
    let names: Vec<&str> = a.records.iter().map(|r| r.strategy.as_str()).collect();
    assert_eq!(names, ["closed-loop", "open-loop", "gmm-sampling"]);
    for x in &a.records {
        assert_eq!(x.trials, 2);
    }
    assert!(insertion(&InsertionParams {
        block_prob: 2.0,
        ..p.clone()
    })
    .is_err());
    assert!(insertion(&InsertionParams { trials: 0, ..p }).is_err());
}
