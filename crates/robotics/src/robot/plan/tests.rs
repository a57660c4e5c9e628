//! Tests of the planning costs: gradients, the pick-and-place legs, fixed-ends planning.

use super::super::{IkWeights, Orientation, Robot, Scene};
use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn planar() -> IkProblem {
    let r = Robot::builtin("planar2", None).unwrap();
    let mut w = IkWeights::thesis();
    w.margin = 0.05;
    IkProblem::new(
        r,
        Scene::builtin("planar-obstacles").unwrap(),
        Orientation::Free,
        w,
    )
    .unwrap()
}

/// The analytic gradient against central differences, for reaching and fixed ends.
#[test]
fn plan_gradient_matches_central_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let q0 = vec![
        2.1 * std::f64::consts::PI / 4.0,
        -1.5 * std::f64::consts::PI / 4.0,
    ];
    for task in [
        PlanTask::Reach { q0: q0.clone() },
        PlanTask::Fixed {
            q0: q0.clone(),
            q1: vec![-1.0, 1.2],
        },
        PlanTask::PickPlace { q0: q0.clone() },
    ] {
        let p = PlanProblem::new(planar(), Primitive::new(2, 20).unwrap(), task).unwrap();
        let (kt, nq) = (p.task_dims(), 2 * p.task.targets());
        assert_eq!(p.ndim(), kt + nq + 4 * p.motions());
        let mut ws = FkWorkspace::default();
        let mut checked = 0;
        while checked < 10 {
            let mut x: Vec<f64> = vec![];
            x.extend((0..kt).map(|_| rng.random_range(-0.8..0.8)));
            x.extend((0..nq).map(|_| rng.random_range(-2.5..2.5)));
            x.extend((0..4 * p.motions()).map(|_| rng.random_range(-1.0..1.0)));
            let mut g = vec![0.0; x.len()];
            let parts = p.eval(&x, &mut ws, Some(&mut g));
            if parts.obstacle == 0.0 {
                continue;
            }
            checked += 1;
            let h = 1e-6;
            for i in 0..x.len() {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[i] += h;
                xm[i] -= h;
                let fd =
                    (p.eval(&xp, &mut ws, None).cost - p.eval(&xm, &mut ws, None).cost) / (2.0 * h);
                assert!(
                    (fd - g[i]).abs() < 1e-5 * (1.0 + parts.cost),
                    "x{i}: fd {fd} vs {}",
                    g[i]
                );
            }
        }
    }
}

/// A pick-and-place plan is its three motions: its cost is the sum of the reaching
/// plans of each leg (pick from the start, place from the pick configuration, the return
/// as a fixed-ends motion), each with its own targets, over the same variables.
#[test]
fn pick_place_cost_is_the_sum_of_its_three_legs() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let prim = Primitive::new(2, 20).unwrap();
    let q0 = vec![0.4, -0.9];
    let pp = PlanProblem::new(
        planar(),
        prim.clone(),
        PlanTask::PickPlace { q0: q0.clone() },
    )
    .unwrap();
    assert_eq!(pp.ndim(), 4 + 4 + 12);
    assert_eq!(pp.task_dims(), 4);
    let mut ws = FkWorkspace::default();
    for _ in 0..20 {
        let x: Vec<f64> = (0..20)
            .map(|i| match i {
                0..4 => rng.random_range(-0.8..0.8),
                4..8 => rng.random_range(-2.5..2.5),
                _ => rng.random_range(-1.0..1.0),
            })
            .collect();
        let (t1, t2, q1, q2) = (&x[0..2], &x[2..4], &x[4..6], &x[6..8]);
        let (w01, w12, w20) = (&x[8..12], &x[12..16], &x[16..20]);
        let leg1 =
            PlanProblem::new(planar(), prim.clone(), PlanTask::Reach { q0: q0.clone() }).unwrap();
        let leg2 =
            PlanProblem::new(planar(), prim.clone(), PlanTask::Reach { q0: q1.to_vec() }).unwrap();
        let leg3 = PlanProblem::new(
            planar(),
            prim.clone(),
            PlanTask::Fixed {
                q0: q2.to_vec(),
                q1: q0.clone(),
            },
        )
        .unwrap();
        let a = leg1.eval(&[t1, q1, w01].concat(), &mut ws, None);
        let b = leg2.eval(&[t2, q2, w12].concat(), &mut ws, None);
        let c = leg3.eval(w20, &mut ws, None);
        let all = pp.eval(&x, &mut ws, None);
        let tol = 1e-12 * (1.0 + all.cost);
        assert!((all.cost - (a.cost + b.cost + c.cost)).abs() < tol);
        assert!((all.obstacle - (a.obstacle + b.obstacle + c.obstacle)).abs() < tol);
        assert!((all.control - (a.control + b.control + c.control)).abs() < tol);
        assert_eq!(all.position_error, a.position_error.max(b.position_error));
        let traj = pp.trajectory(&x).unwrap();
        let np = prim.points();
        assert_eq!(traj.len(), 3 * np * 2);
        // The legs join: pick, place, and back at the start.
        assert_eq!(&traj[2 * (np - 1)..2 * np], q1);
        assert_eq!(&traj[2 * np..2 * np + 2], q1);
        assert_eq!(&traj[2 * (2 * np - 1)..2 * 2 * np], q2);
        assert_eq!(&traj[2 * (3 * np - 1)..], &q0[..]);
    }
}

/// The smallest clearance along the trajectory of `x`.
fn min_clearance(p: &PlanProblem, x: &[f64]) -> f64 {
    let mut ws = FkWorkspace::default();
    let n = p.ik.robot.dof();
    p.trajectory(x)
        .unwrap()
        .chunks(n)
        .map(|q| p.ik.clearance(q, &mut ws))
        .fold(f64::INFINITY, f64::min)
}

/// Single-task planning (4.5.3) end to end on the planar arm: a TTGO model over the
/// weights alone, queried and refined, gives a motion between the fixed ends that clears
/// every obstacle, where the straight joint-space motion (weights 0) cuts 5.6 cm into
/// a disc.
#[test]
fn fixed_end_planning_finds_a_collision_free_motion() {
    use tensortrain::domain::{Axis, Domain};
    use tensortrain::ttgo::pipeline::{BuildParams, QueryParams, Transform, TtgoModel};
    let p = PlanProblem::new(
        planar(),
        Primitive::new(2, 20).unwrap(),
        PlanTask::Fixed {
            q0: vec![1.5, 0.0],
            q1: vec![2.5, -2.0],
        },
    )
    .unwrap();
    let straight = min_clearance(&p, &[0.0; 4]);
    assert!(
        straight < -0.05,
        "the straight motion must collide: {straight}"
    );
    let (lo, hi) = p.ik.robot.limits();
    let axes: Vec<Axis> = (0..4)
        .map(|i| Axis::uniform(lo[i / 2], hi[i / 2], 30).unwrap())
        .collect();
    let dom = Domain::new(axes).unwrap();
    let params = BuildParams::default()
        .transform(Transform::ExpNegSquared { beta: Some(1.0) })
        .fine_nodes(None);
    let (m, _) = TtgoModel::build(&p, &dom, &params, "plan", None).unwrap();
    let r = m.query(&[], &p, &QueryParams::default()).unwrap();
    let best = min_clearance(&p, &r.solutions[0].x);
    assert!(best > 0.0, "the planned motion collides: clearance {best}");
}

/// The refinement trades the end configuration against the motion: started on the set of
/// configurations that reach the target (position error 0) but at one whose motion from `q0`
/// swings the tip out and back, it slides along that set to a short motion. On the exact
/// cost, whose position norm is a cone along that set, the quasi-Newton steps cannot follow
/// it (the reason for [`PlanProblem::eval_smoothed`]).
#[test]
fn refinement_slides_the_end_configuration_along_the_target_set() {
    use tensortrain::ttgo::local::minimize_box;
    let r = Robot::builtin("planar3", None).unwrap();
    let l = 1.4 / 3.0;
    let ik = IkProblem::new(
        r,
        Scene::builtin("none").unwrap(),
        Orientation::Free,
        IkWeights::thesis(),
    )
    .unwrap();
    let q0 = vec![0.2, 0.6, 0.6];
    let near = [0.3, 0.7, 0.5];
    let tip = |q: &[f64]| {
        let (mut a, mut p) = (0.0, [0.0, 0.0]);
        for &qi in q {
            a += qi;
            p[0] += l * a.cos();
            p[1] += l * a.sin();
        }
        p
    };
    let target = tip(&near);
    // The same tip position with the last link turned by -1 rad: two-link IK of the wrist.
    let phi = near.iter().sum::<f64>() - 1.0;
    let w = [target[0] - l * phi.cos(), target[1] - l * phi.sin()];
    let c2 = (w[0] * w[0] + w[1] * w[1] - 2.0 * l * l) / (2.0 * l * l);
    let q2 = c2.acos();
    let q1 = w[1].atan2(w[0]) - (l * q2.sin()).atan2(l + l * q2.cos());
    let far = [q1, q2, phi - q1 - q2];
    let reached = tip(&far);
    assert!((reached[0] - target[0]).hypot(reached[1] - target[1]) < 1e-12);
    let lim = std::f64::consts::PI / 1.1;
    assert!(far.iter().all(|v| v.abs() < lim));
    let p = PlanProblem::new(
        ik,
        Primitive::new(2, 20).unwrap(),
        PlanTask::Reach { q0: q0.clone() },
    )
    .unwrap();
    let mut x = target.to_vec();
    x.extend(far);
    x.extend([0.0; 6]);
    let (mut lo, mut hi) = (vec![-lim; x.len()], vec![lim; x.len()]);
    lo[..2].copy_from_slice(&target);
    hi[..2].copy_from_slice(&target);
    let mut ws = FkWorkspace::default();
    let before = p.eval(&x, &mut ws, None);
    assert!(
        before.position_error < 1e-12 && before.control > 0.1,
        "{before:?}"
    );
    let r = minimize_box(&p, &x, &lo, &hi, &plan_local_params()).unwrap();
    let after = p.eval(&r.x, &mut ws, None);
    let moved = |q: &[f64]| q.iter().zip(&q0).map(|(a, b)| (a - b).abs()).sum::<f64>();
    assert!(after.position_error < 1e-3, "{after:?}");
    assert!(
        after.control < 0.2 * before.control,
        "{before:?} -> {after:?}"
    );
    assert!(
        moved(&r.x[2..5]) < 0.5 * moved(&far),
        "the end configuration stayed: {:?} (from {far:?})",
        &r.x[2..5]
    );
}

/// The plan seeds of a model's cross: multi-indices in range, deterministic, each a good
/// plan on the grid (far below the cost at random grid points), for reaching and
/// pick-and-place.
#[test]
fn plan_seeds_are_low_cost_grid_points() {
    use super::super::plan_model::PlanModel;
    use super::super::seeds::plan_seeds;
    let q0 = vec![1.65, -1.18];
    for task in [
        PlanTask::Reach { q0: q0.clone() },
        PlanTask::PickPlace { q0: q0.clone() },
    ] {
        let p = PlanProblem::new(planar(), Primitive::new(2, 20).unwrap(), task).unwrap();
        let boxes = vec![(-1.0, 1.0); p.task_dims()];
        let dom = PlanModel::domain(&p, &boxes, 11, 15).unwrap();
        let seeds = plan_seeds(&p, &dom, 48, 5).unwrap();
        assert_eq!(seeds, plan_seeds(&p, &dom, 48, 5).unwrap());
        assert!(
            seeds.len() >= 3,
            "{} seeds for {}",
            seeds.len(),
            p.task.name()
        );
        let mut ws = FkWorkspace::default();
        super::super::seeds::assert_low_cost(&dom, &seeds, 200, 2, |x| {
            p.eval(x, &mut ws, None).cost
        });
    }
}
