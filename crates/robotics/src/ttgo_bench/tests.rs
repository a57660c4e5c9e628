//! Tests of the TTGO-against-uniform comparison on Himmelblau's function.

use super::*;
use tensortrain::testfns::{by_name, TestFunction};
use tensortrain::ttgo::local::BatchObjective;
use tensortrain::ttgo::pipeline::BuildParams;
use tensortrain::Domain;

/// Himmelblau (2-D, no task axes) on a 48-node grid refined to 200 nodes.
fn himmelblau() -> (BatchObjective<Box<dyn TestFunction>>, TtgoModel) {
    let f = by_name("himmelblau", 2).unwrap();
    let transform = f.preferred_transform().with_beta(Some(1.0));
    let cost = BatchObjective::minimize(f, vec![-5.0; 2], vec![5.0; 2]).unwrap();
    let coarse = Domain::uniform(2, -5.0, 5.0, 48).unwrap();
    let params = BuildParams::default()
        .transform(transform)
        .fine_nodes(Some(200));
    let (model, _) = TtgoModel::build(&cost, &coarse, &params, "himmelblau", None).unwrap();
    (cost, model)
}

/// The comparison on `cost` and its model, scored on `cost` itself.
fn plain<'a>(cost: &'a dyn Objective, model: &'a TtgoModel) -> BenchProblem<'a> {
    BenchProblem {
        exact: None,
        tasks: None,
        label: "himmelblau",
        model,
        cost,
        maximized: false,
    }
}

fn without_times(mut r: BenchReport) -> BenchReport {
    r.rows
        .iter_mut()
        .for_each(|row| row.mean_query_seconds = 0.0);
    r
}

#[test]
fn ttgo_candidates_beat_a_single_uniform_point_and_runs_repeat() {
    let (cost, model) = himmelblau();
    let problem = plain(&cost, &model);
    let params = BenchParams {
        cases: 3,
        alphas: vec![0.0, 0.9],
        samples: vec![1, 10],
        ..BenchParams::default()
    };
    let report = run(&problem, &params).unwrap();
    let shape: Vec<(Method, usize, Option<f64>)> = report
        .rows
        .iter()
        .map(|r| (r.method, r.samples, r.alpha))
        .collect();
    assert_eq!(
        shape,
        [
            (Method::Uniform, 1, None),
            (Method::Ttgo, 1, Some(0.0)),
            (Method::Ttgo, 1, Some(0.9)),
            (Method::Uniform, 10, None),
            (Method::Ttgo, 10, Some(0.0)),
            (Method::Ttgo, 10, Some(0.9)),
        ]
    );
    assert_eq!(report.threshold, DEFAULT_THRESHOLD);
    for r in &report.rows {
        assert_eq!(r.runs, 3);
        assert!((0.0..=1.0).contains(&r.success_rate), "{r:?}");
        assert!(r.mean_final_cost <= r.mean_initial_cost, "{r:?}");
    }
    // Re-scoring the per-case costs at the run's threshold gives the run's own rates.
    for (i, r) in report.rows.iter().enumerate() {
        assert_eq!(r.case_final_costs.len(), 3);
        assert_eq!(report.success_at(i, report.threshold), r.best_success_rate);
    }
    // Ten samples of the model land in the basins of the four minima: every case is
    // solved, and the candidates start lower than ten uniform points.
    for r in &report.rows[4..] {
        assert_eq!(r.best_success_rate, 1.0, "{r:?}");
        assert!(
            r.mean_initial_cost < report.rows[3].mean_initial_cost,
            "{r:?}"
        );
    }
    // The table: a caption, a header, a rule and one line per row.
    let text = report.to_string();
    assert_eq!(text.lines().count(), 3 + report.rows.len());
    assert!(text.starts_with("himmelblau (d = 2, 0 task axes), 3 cases"));
    assert!(text.contains("| uniform | - | 1 |"));
    // Every draw is seeded: the same parameters give the same numbers.
    let again = run(&problem, &params).unwrap();
    assert_eq!(without_times(again), without_times(report));
}

#[test]
fn results_are_scored_by_the_exact_cost_where_one_is_given() {
    // The solver minimizes `cost`; the table scores `exact` = cost + 1 at the same
    // points: the same runs, every mean cost one higher, and no success (the
    // threshold 1e-3 is below every exact value).
    let (cost, model) = himmelblau();
    let shifted = |x: &[f64]| cost.value(x) + 1.0;
    let problem = |exact: Option<&ExactCost<'_>>| {
        let p = BenchProblem {
            exact,
            ..plain(&cost, &model)
        };
        let params = BenchParams {
            cases: 3,
            alphas: vec![0.9],
            samples: vec![1, 10],
            ..BenchParams::default()
        };
        run(&p, &params).unwrap()
    };
    let plain = problem(None);
    let scored = problem(Some(&shifted));
    assert_eq!(plain.rows.len(), scored.rows.len());
    assert!(plain.rows.iter().any(|r| r.best_success_rate > 0.0));
    for (p, s) in plain.rows.iter().zip(&scored.rows) {
        assert!((s.mean_initial_cost - p.mean_initial_cost - 1.0).abs() < 1e-9);
        assert!((s.mean_final_cost - p.mean_final_cost - 1.0).abs() < 1e-9);
        assert_eq!((s.success_rate, s.best_success_rate), (0.0, 0.0), "{s:?}");
    }
}

#[test]
fn bad_parameters_are_errors_naming_the_parameter() {
    let cases: [(BenchParams, &str); 6] = [
        (
            BenchParams {
                cases: 0,
                ..BenchParams::default()
            },
            "cases",
        ),
        (
            BenchParams {
                refine_best: 0,
                ..BenchParams::default()
            },
            "refine_best",
        ),
        (
            BenchParams {
                samples: vec![],
                ..BenchParams::default()
            },
            "samples",
        ),
        (
            BenchParams {
                samples: vec![10, 0],
                ..BenchParams::default()
            },
            "samples",
        ),
        (
            BenchParams {
                alphas: vec![1.0],
                ..BenchParams::default()
            },
            "alphas",
        ),
        (
            BenchParams {
                threshold: Some(f64::NAN),
                ..BenchParams::default()
            },
            "threshold",
        ),
    ];
    for (p, name) in cases {
        match p.validate() {
            Err(Error::InvalidParam { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{p:?}: {other:?}"),
        }
    }
    assert!(BenchParams::default().validate().is_ok());
    // Absurd sizes are an error before anything is allocated (they aborted on the
    // allocation before 2026-12-25).
    for (p, name) in [
        (
            BenchParams {
                cases: 100_000_000_000,
                ..BenchParams::default()
            },
            "cases",
        ),
        (
            BenchParams {
                samples: vec![1, 100_000_000_000],
                ..BenchParams::default()
            },
            "samples",
        ),
    ] {
        match p.validate() {
            Err(Error::Tt(tensortrain::Error::TooLarge(m))) => {
                assert!(m.contains(&format!("`{name}`")), "{m}")
            }
            other => panic!("{p:?}: {other:?}"),
        }
    }
}

#[test]
fn the_authors_union_scoring_counts_only_cases_either_method_solved() {
    let row = |method, samples, costs: &[f64]| BenchRow {
        method,
        samples,
        alpha: (method == Method::Ttgo).then_some(0.9),
        runs: costs.len(),
        success_rate: 0.0,
        best_success_rate: 0.0,
        mean_initial_cost: 0.0,
        mean_final_cost: 0.0,
        mean_query_seconds: 0.0,
        case_final_costs: costs.to_vec(),
    };
    let inf = f64::INFINITY;
    let report = BenchReport {
        function: "hand".into(),
        ndim: 2,
        task_dims: 0,
        cases: 5,
        refine_best: 1,
        maximized: false,
        threshold: 0.25,
        rows: vec![
            row(Method::Uniform, 1, &[0.1, 0.5, 0.3, 0.9, inf]),
            row(Method::Ttgo, 1, &[0.2, 0.1, 0.9, 0.8, 0.3]),
            row(Method::Ttgo, 10, &[0.0; 5]),
        ],
    };
    // At 0.25: TTGO solves cases 0 and 1, uniform 0; either: 0 and 1 -> 2 and 1 of 2.
    assert_eq!(report.union_success(1, 0.25), Some((1.0, 0.5)));
    assert_eq!(report.success_at(1, 0.25), 0.4);
    // At 0.33: TTGO 0, 1, 4; uniform 0, 2; either 0, 1, 2, 4 -> 3 and 2 of 4.
    assert_eq!(report.union_success(1, 0.33), Some((0.75, 0.5)));
    let table = report.authors_table();
    assert!(table.contains("| 0.9 | 75.0% | - |"), "{table}");
    assert!(table.contains("| uniform | 50.0% | - |"), "{table}");
    // Below every cost: nothing solved, no rate.
    assert_eq!(report.union_success(1, 0.01), None);
    // Uniform rows, and a TTGO row without a uniform row of its N, have none.
    assert_eq!(report.union_success(0, 0.25), None);
    assert_eq!(report.union_success(2, 0.25), None);
}
