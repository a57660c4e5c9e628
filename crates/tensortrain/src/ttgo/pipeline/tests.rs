use super::*;
use crate::testfns::{HimmelblauTask, RosenbrockTask};
use crate::ttgo::local::{FiniteDiff, Objective};

/// A cost as an [`Objective`] with central finite differences.
fn objective(f: &(dyn BatchFn + Sync)) -> impl Objective + '_ {
    FiniteDiff::new(f.ndim(), move |x: &[f64]| {
        let mut out = [0.0];
        f.eval_points(x, &mut out)
            .map(|_| out[0])
            .unwrap_or(f64::NAN)
    })
}

fn himmelblau_model() -> (HimmelblauTask, TtgoModel) {
    let f = HimmelblauTask::new(4).unwrap();
    let dom = Domain::new(vec![
        Axis::uniform(0.0, 15.0, 40).unwrap(),
        Axis::uniform(0.0, 15.0, 40).unwrap(),
        Axis::uniform(-5.0, 5.0, 80).unwrap(),
        Axis::uniform(-5.0, 5.0, 80).unwrap(),
    ])
    .unwrap();
    let params = BuildParams::default()
        .task_dims(2)
        .transform(Transform::ExpNeg { beta: Some(1.0) })
        .fine_nodes(Some(200));
    let (m, report) = TtgoModel::build(&f, &dom, &params, "himmelblau-task", None).unwrap();
    assert!(report.density_range.1 > 0.5, "{report}");
    (f, m)
}

/// The four global minima of Himmelblau's function with (a, b) = (11, 7).
const HIMMELBLAU_MINIMA: [(f64, f64); 4] = [
    (3.0, 2.0),
    (-2.805_118, 3.131_312),
    (-3.779_310, -3.283_186),
    (3.584_428, -1.848_126),
];

#[test]
fn himmelblau_query_finds_all_four_global_minima_one_per_mode() {
    let (f, m) = himmelblau_model();
    let obj = objective(&f);
    let q = QueryParams::default()
        .search(SearchMethod::TopK { k: 50, beam: 100 })
        .keep(50)
        .diversity(Some(0.01));
    let r = m.query(&[11.0, 7.0], &obj, &q).unwrap();
    let good: Vec<&Solution> = r.solutions.iter().filter(|s| s.cost < 1e-10).collect();
    assert_eq!(good.len(), 4, "{r}: {:?}", r.solutions);
    for (a, b) in HIMMELBLAU_MINIMA {
        assert!(
            good.iter()
                .any(|s| (s.x[0] - a).abs() < 1e-4 && (s.x[1] - b).abs() < 1e-4),
            "minimum ({a}, {b}) not found: {:?}",
            good
        );
    }
    // Sorted by cost; decision axes only.
    assert!(r.solutions.windows(2).all(|w| w[0].cost <= w[1].cost));
    assert!(r.solutions.iter().all(|s| s.x.len() == 2));
}

#[test]
fn sampling_query_is_reproducible_and_unrefined_candidates_are_grid_nodes() {
    let (f, m) = himmelblau_model();
    let obj = objective(&f);
    let q = QueryParams::default()
        .search(SearchMethod::Sample {
            alpha: 0.9,
            samples: 200,
            seed: 3,
        })
        .keep(5)
        .refine(false);
    let a = m.query(&[11.0, 7.0], &obj, &q).unwrap();
    let b = m.query(&[11.0, 7.0], &obj, &q).unwrap();
    assert_eq!(a.solutions, b.solutions);
    let dom = m.domain();
    for s in &a.solutions {
        assert_eq!(s.x, s.initial_x);
        for (j, &v) in s.x.iter().enumerate() {
            assert!(dom.nodes(2 + j).contains(&v), "{v} is not a node");
        }
    }
    // With a high priority the best sample is already near a global minimum (the cost at
    // uniform random points has median above 100 on this box).
    assert!(a.solutions[0].cost < 1.0, "{:?}", a.solutions[0]);
    // The linear density max(P, 0) (a cross model, so with small negative lobes): as
    // reproducible, also near a minimum, and refined onto one.
    let lin = q.clone().density(crate::sample::DensityKind::Linear);
    // Preparing the distribution first changes nothing but when it is made.
    let fresh = m.clone();
    fresh.prepare(crate::sample::DensityKind::Linear).unwrap();
    let c = m.query(&[11.0, 7.0], &obj, &lin).unwrap();
    assert_eq!(
        fresh.query(&[11.0, 7.0], &obj, &lin).unwrap().solutions,
        c.solutions
    );
    assert_eq!(
        c.solutions,
        m.query(&[11.0, 7.0], &obj, &lin).unwrap().solutions
    );
    assert_ne!(c.solutions, a.solutions);
    assert!(c.solutions[0].cost < 1.0, "{:?}", c.solutions[0]);
    let r = m.query(&[11.0, 7.0], &obj, &lin.refine(true)).unwrap();
    assert!(r.solutions[0].cost < 1e-10, "{:?}", r.solutions[0]);
}

#[test]
fn rosenbrock_task_adapts_to_the_task_parameters() {
    let f = RosenbrockTask::new(4).unwrap();
    let dom = Domain::new(vec![
        Axis::uniform(-1.5, 1.5, 31).unwrap(),
        Axis::uniform(50.0, 150.0, 11).unwrap(),
        Axis::uniform(-2.0, 2.0, 61).unwrap(),
        Axis::uniform(-2.0, 2.0, 61).unwrap(),
    ])
    .unwrap();
    let params = BuildParams::default().task_dims(2).fine_nodes(Some(200));
    let (m, _) = TtgoModel::build(&f, &dom, &params, "rosenbrock-task", None).unwrap();
    let obj = objective(&f);
    for (a, b) in [(1.0, 100.0), (-0.7, 80.0), (0.4, 130.0)] {
        let r = m.query(&[a, b], &obj, &QueryParams::default()).unwrap();
        let s = &r.solutions[0];
        assert!(s.cost < 1e-8, "task ({a}, {b}): {s:?}");
        assert!(
            (s.x[0] - a).abs() < 1e-3 && (s.x[1] - a * a).abs() < 2e-3,
            "{s:?}"
        );
    }
}

#[test]
fn save_and_load_give_the_same_answers() {
    let (f, m) = himmelblau_model();
    let dir = std::env::temp_dir().join(format!("ttgo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("h.ttm");
    m.save(&path).unwrap();
    let back = TtgoModel::load(&path).unwrap();
    assert_eq!(back.task_dims(), 2);
    assert_eq!(back.label(), "himmelblau-task");
    assert_eq!(back.transform(), "exp(-1*C)");
    let obj = objective(&f);
    let q = QueryParams::default();
    let a = m.query(&[11.0, 7.0], &obj, &q).unwrap();
    let b = back.query(&[11.0, 7.0], &obj, &q).unwrap();
    assert_eq!(a.solutions, b.solutions);
    // A plain model needs the task count, and a wrong one is refused.
    let plain = crate::TtFunction::new(m.tt().clone(), m.domain().clone()).unwrap();
    assert!(TtgoModel::from_function(plain.clone(), None).is_err());
    assert!(TtgoModel::from_function(plain, Some(2)).is_ok());
    assert!(TtgoModel::from_function(m.function().clone(), Some(1)).is_err());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_queries_and_builds_are_clear_errors() {
    let (f, m) = himmelblau_model();
    let obj = objective(&f);
    let q = QueryParams::default();
    let msg = |r: Result<QueryReport>| r.unwrap_err().to_string();
    assert!(msg(m.query(&[11.0], &obj, &q)).contains("task"));
    assert!(msg(m.query(&[11.0, 70.0], &obj, &q)).contains("70"));
    let bad_alpha = q.clone().search(SearchMethod::Sample {
        alpha: 1.0,
        samples: 10,
        seed: 0,
    });
    assert!(msg(m.query(&[11.0, 7.0], &obj, &bad_alpha)).contains("alpha"));
    let k0 = q.clone().search(SearchMethod::TopK { k: 0, beam: 10 });
    assert!(msg(m.query(&[11.0, 7.0], &obj, &k0)).contains('k'));
    let narrow = q.clone().search(SearchMethod::TopK { k: 10, beam: 5 });
    assert!(msg(m.query(&[11.0, 7.0], &obj, &narrow)).contains("beam"));
    assert!(msg(m.query(&[11.0, 7.0], &obj, &q.clone().keep(0))).contains("keep"));
    let dom = Domain::uniform(4, 0.0, 1.0, 5).unwrap();
    let p = BuildParams::default().task_dims(4);
    assert!(TtgoModel::build(&f, &dom, &p, "", None).is_err());
    let p = BuildParams::default().transform(Transform::ExpNeg { beta: Some(-1.0) });
    assert!(TtgoModel::build(&f, &dom, &p, "", None).is_err());
    let wrong = Domain::uniform(3, 0.0, 1.0, 5).unwrap();
    assert!(TtgoModel::build(&f, &wrong, &BuildParams::default(), "", None).is_err());
}

#[test]
fn sinusoid_optima_lie_on_the_circles_of_zero_cost() {
    // C(x) = 1 - (1 + sin(4 pi |x| / sqrt(d))) / 2 on [-2, 2]^2 is 0 wherever
    // 4 pi |x| / sqrt(2) = pi / 2 + 2 pi k, i.e. |x| = sqrt(2) (1/8 + k/2).
    let f = crate::testfns::Sinusoid::new(2).unwrap();
    let dom = Domain::uniform(2, -2.0, 2.0, 101).unwrap();
    let (m, _) = TtgoModel::build(&f, &dom, &BuildParams::default(), "sinusoid", None).unwrap();
    let obj = objective(&f);
    let q = QueryParams::default()
        .search(SearchMethod::Sample {
            alpha: 0.5,
            samples: 200,
            seed: 1,
        })
        .keep(10);
    let r = m.query(&[], &obj, &q).unwrap();
    assert!(r.solutions.len() >= 5, "{r}");
    for s in &r.solutions {
        assert!(s.cost < 1e-9, "{s:?}");
        let radius = s.x.iter().map(|v| v * v).sum::<f64>().sqrt() / 2f64.sqrt();
        let k = (radius - 0.125) / 0.5;
        assert!(
            (k - k.round()).abs() < 1e-4,
            "|x| = {radius} is not on a circle of optima"
        );
    }
}

#[test]
fn mixture_with_competing_modes_gives_the_heaviest_component() {
    // -ln of a mixture of three narrow Gaussians; the heaviest (weight 1) at (0.5, .., 0.5)
    // is the global minimum, the others (0.8, 0.6) compete.
    let d = 6;
    let centers = [vec![0.5; d], vec![-1.0; d], {
        let mut c = vec![1.2; d];
        c[0] = -1.2;
        c
    }];
    let weights = [1.0f64, 0.8, 0.6];
    let cost = crate::func::PointFn::new(d, move |x: &[f64]| {
        let p: f64 = centers
            .iter()
            .zip(&weights)
            .map(|(c, w)| {
                w * (-25.0 * c.iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum::<f64>()).exp()
            })
            .sum();
        -(p + 1e-300).ln()
    });
    let dom = Domain::uniform(d, -2.0, 2.0, 41).unwrap();
    let params = BuildParams::default()
        .transform(Transform::ExpNeg { beta: Some(1.0) })
        .fine_nodes(Some(201));
    let (m, _) = TtgoModel::build(&cost, &dom, &params, "mixture", None).unwrap();
    let obj = objective(&cost);
    let r = m
        .query(&[], &obj, &QueryParams::default().diversity(Some(0.05)))
        .unwrap();
    let best = &r.solutions[0];
    assert!(best.x.iter().all(|v| (v - 0.5).abs() < 1e-4), "{best:?}");
    assert!(best.cost.abs() < 1e-8, "{best:?}");
}

/// The zeros of Himmelblau's cost for task (a, b) inside [-5, 5]^2: the real solutions of
/// `x^2 + y = a`, `x + y^2 = b`, by Newton's method from a dense grid of starts (brute force),
/// merged within 1e-6.
fn himmelblau_zeros(a: f64, b: f64) -> Vec<(f64, f64)> {
    let mut zeros: Vec<(f64, f64)> = Vec::new();
    for i in 0..=40 {
        for j in 0..=40 {
            let (mut x, mut y) = (-5.0 + 0.25 * i as f64, -5.0 + 0.25 * j as f64);
            for _ in 0..60 {
                let (f1, f2) = (x * x + y - a, x + y * y - b);
                // Jacobian [[2x, 1], [1, 2y]].
                let det = 4.0 * x * y - 1.0;
                if det.abs() < 1e-12 {
                    break;
                }
                let dx = (2.0 * y * f1 - f2) / det;
                let dy = (2.0 * x * f2 - f1) / det;
                x -= dx;
                y -= dy;
            }
            let ok = (x * x + y - a).abs() < 1e-10 && (x + y * y - b).abs() < 1e-10;
            if ok
                && x.abs() <= 5.0
                && y.abs() <= 5.0
                && !zeros
                    .iter()
                    .any(|z| (z.0 - x).abs() < 1e-6 && (z.1 - y).abs() < 1e-6)
            {
                zeros.push((x, y));
            }
        }
    }
    zeros
}

fn himmelblau_auto() -> (HimmelblauTask, TtgoModel, BuildReport) {
    let f = HimmelblauTask::new(4).unwrap();
    let dom = Domain::new(vec![
        Axis::uniform(0.0, 15.0, 60).unwrap(),
        Axis::uniform(0.0, 15.0, 60).unwrap(),
        Axis::uniform(-5.0, 5.0, 100).unwrap(),
        Axis::uniform(-5.0, 5.0, 100).unwrap(),
    ])
    .unwrap();
    let params = BuildParams::default()
        .task_dims(2)
        .transform(Transform::ExpNeg { beta: None })
        .fine_nodes(Some(300));
    let (m, report) = TtgoModel::build(&f, &dom, &params, "himmelblau-task", None).unwrap();
    (f, m, report)
}

#[test]
fn issue_10_default_query_finds_every_himmelblau_minimum_for_tasks_with_four() {
    let (f, m, report) = himmelblau_auto();
    // beta follows the cost's scale: 5 / (median - min) with a median cost above 100 here.
    assert!(report.transform.starts_with("exp(-0.0"), "{report}");
    assert!(report.notes.iter().any(|n| n.contains("beta")), "{report}");
    assert!(report.model_error <= DEFAULT_MODEL_TOLERANCE, "{report}");
    let obj = objective(&f);
    let mut tasks_with_four = 0;
    for ia in 0..6 {
        for ib in 0..6 {
            let (a, b) = (1.5 + 2.4 * ia as f64, 1.5 + 2.4 * ib as f64);
            let zeros = himmelblau_zeros(a, b);
            if zeros.len() != 4 {
                continue;
            }
            tasks_with_four += 1;
            let r = m.query(&[a, b], &obj, &QueryParams::default()).unwrap();
            for z in &zeros {
                assert!(
                    r.solutions.iter().any(|s| s.cost < 1e-10
                        && (s.x[0] - z.0).abs() < 1e-4
                        && (s.x[1] - z.1).abs() < 1e-4),
                    "task ({a}, {b}): minimum {z:?} not among {:?}",
                    r.solutions
                );
            }
            // One solution per basin: no two solutions at the same point.
            for (i, s) in r.solutions.iter().enumerate() {
                for t in &r.solutions[i + 1..] {
                    assert!(
                        s.x.iter().zip(&t.x).any(|(p, q)| (p - q).abs() > 1e-5),
                        "duplicate solutions {s:?} {t:?}"
                    );
                }
            }
        }
    }
    assert!(
        tasks_with_four >= 10,
        "only {tasks_with_four} tasks with four minima"
    );
}

#[test]
fn issue_10_negative_costs_switch_the_transform_and_find_the_maximum() {
    // The issue's case: minimize the negative of a 10-D mixture of five narrow Gaussians on
    // a 64-node grid. exp(-beta C^2) would peak where the mixture is 0; the survey's random
    // points see a mixture of about 1e-12 at best, so the scale must come from the cross.
    let d = 10;
    // The centres of the command-line reproduction (README of the issue's closing note).
    let centers: Vec<Vec<f64>> = vec![
        vec![
            -0.31, 0.05, -0.16, 0.12, 0.15, -0.52, -0.58, 0.4, -0.29, -0.32,
        ],
        vec![0.59, -0.04, 0.4, -0.03, 0.17, -0.42, 0.16, 0.44, 0.03, 0.29],
        vec![
            0.21, -0.52, 0.31, 0.11, -0.24, -0.56, 0.44, -0.03, 0.26, 0.45,
        ],
        vec![
            0.26, 0.51, -0.13, 0.36, -0.07, 0.52, 0.45, -0.48, -0.44, -0.34,
        ],
        vec![0.56, -0.08, 0.15, -0.24, 0.01, -0.14, -0.18, 0.1, 0.1, 0.49],
    ];
    let heights = [1.0, 0.9, 0.8, 0.7, 0.6];
    let top = centers[0].clone();
    let cost = crate::func::PointFn::new(d, move |x: &[f64]| {
        -centers
            .iter()
            .zip(&heights)
            .map(|(c, h)| {
                h * (-c.iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum::<f64>() / 0.02).exp()
            })
            .sum::<f64>()
    });
    let dom = Domain::uniform(d, -1.0, 1.0, 64).unwrap();
    let params = BuildParams::default().fine_nodes(None);
    let (m, report) = TtgoModel::build(&cost, &dom, &params, "neg", None).unwrap();
    assert!(report.transform.contains("(C + "), "{report}");
    assert!(
        report.notes.iter().any(|n| n.contains("negative values")),
        "{report}"
    );
    assert!(report.model_error <= DEFAULT_MODEL_TOLERANCE, "{report}");
    let obj = objective(&cost);
    let r = m.query(&[], &obj, &QueryParams::default()).unwrap();
    let best = &r.solutions[0];
    assert!(best.cost < -0.999, "{r}: {best:?}");
    assert!(
        best.x.iter().zip(&top).all(|(a, b)| (a - b).abs() < 1e-3),
        "{best:?}"
    );
    // Points of the flat background are not reported as solutions.
    assert!(
        r.solutions.iter().all(|s| s.cost < -0.1),
        "{:?}",
        r.solutions
    );
}

#[test]
fn the_build_report_speaks_plainly() {
    let (_, _, report) = himmelblau_auto();
    let text = report.to_string();
    assert!(
        text.contains("relative error where the density is high"),
        "{text}"
    );
    assert!(!text.contains("stalled") && !text.contains("e-1"), "{text}");
}

#[test]
fn a_density_that_underflows_everywhere_is_an_error_naming_the_seed_points() {
    // exp(-C^2) with C = 100 everywhere is 0 in floating point: no model to normalize.
    let cost = crate::func::FnBatch::new(3, |x: &[f64], out: &mut [f64]| {
        assert_eq!(x.len(), 3 * out.len());
        out.iter_mut().for_each(|o| *o = 100.0);
        Ok(())
    });
    let dom = Domain::new(vec![Axis::uniform(-1.0, 1.0, 12).unwrap(); 3]).unwrap();
    let params = BuildParams::default().transform(Transform::ExpNegSquared { beta: Some(1.0) });
    let Err(e) = TtgoModel::build(&cost, &dom, &params, "flat", None) else {
        panic!("a zero density was accepted");
    };
    let msg = e.to_string();
    assert!(
        msg.contains("not positive anywhere") && msg.contains("seed points"),
        "{msg}"
    );
}

#[test]
fn a_budget_that_ends_before_the_first_sweep_is_blamed_not_the_cost() {
    // A zero TT from no finished sweep was reported as "the density is not positive
    // anywhere: rescale the cost or use a smaller beta". A budget that runs out in a rerun
    // keeps the model the rerun went on from.
    let f = crate::testfns::Himmelblau::new(2, 11.0, 7.0).unwrap();
    let dom = Domain::new(vec![Axis::uniform(-5.0, 5.0, 50).unwrap(); 2]).unwrap();
    let (mut failed, mut built) = (0, 0);
    for budget in [10, 100, 400, 1_000, 1_500, 2_000, 3_000, 5_000] {
        let mut params = BuildParams::default();
        params.cross.max_evals = budget;
        match TtgoModel::build(&f, &dom, &params, "himmelblau", None) {
            Ok((_, report)) => {
                assert!(report.density_range.1 > 0.0, "{budget}: {report}");
                built += 1;
            }
            Err(e) => {
                let msg = e.to_string();
                assert!(
                    msg.contains("`max_evals`") && msg.contains("before the first sweep"),
                    "{budget}: {msg}"
                );
                failed += 1;
            }
        }
    }
    assert!(failed > 0 && built > 0, "{failed} failed, {built} built");
}

#[test]
fn rounding_below_zero_keeps_the_squared_transform_and_the_given_beta() {
    // A cost whose minimum is 0 up to rounding (a straight motion's path-length excess comes
    // out as -8e-17): exp(-beta C^2) and the user's beta stay. A cost that is negative for
    // real (-1e-3 against a median of about 0.7) still switches to exp(-beta (C - C_min)).
    let dom = Domain::uniform(2, -1.0, 1.0, 33).unwrap();
    let params = BuildParams::default()
        .fine_nodes(None)
        .transform(Transform::ExpNegSquared { beta: Some(2.0) });
    for (shift, switches) in [(1e-17, false), (1e-3, true)] {
        let cost = crate::func::PointFn::new(2, move |x: &[f64]| x[0] * x[0] + x[1] * x[1] - shift);
        let (_, report) = TtgoModel::build(&cost, &dom, &params, "bowl", None).unwrap();
        let noted = report.notes.iter().any(|n| n.contains("negative values"));
        assert_eq!(noted, switches, "shift {shift}: {report}");
        assert_eq!(
            report.transform.contains("C^2"),
            !switches,
            "shift {shift}: {report}"
        );
        if !switches {
            // Nor does the cross start over when it meets the rounding at the bowl's bottom.
            let restarted = report.notes.iter().any(|n| n.contains("started over"));
            assert!(!restarted, "{report}");
        }
    }
}
