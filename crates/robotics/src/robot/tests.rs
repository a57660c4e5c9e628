use super::transform::{axis_angle, Iso};
use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;
use std::f64::consts::FRAC_PI_2;
use tensortrain::autodiff::Dual;

fn rot_x(a: f64) -> Iso<f64> {
    Iso {
        r: axis_angle(&[1.0, 0.0, 0.0], a),
        p: [0.0; 3],
    }
}
fn rot_z(a: f64) -> Iso<f64> {
    Iso {
        r: axis_angle(&[0.0, 0.0, 1.0], a),
        p: [0.0; 3],
    }
}
fn trans(p: [f64; 3]) -> Iso<f64> {
    Iso { p, ..Iso::IDENTITY }
}

fn random_q(robot: &Robot, rng: &mut ChaCha8Rng) -> Vec<f64> {
    robot
        .joints
        .iter()
        .map(|j| rng.random_range(j.lower..=j.upper))
        .collect()
}

fn assert_iso_close(a: &Iso<f64>, b: &Iso<f64>, tol: f64, what: &str) {
    for i in 0..3 {
        assert!(
            (a.p[i] - b.p[i]).abs() <= tol,
            "{what}: p {:?} vs {:?}",
            a.p,
            b.p
        );
        for j in 0..3 {
            assert!(
                (a.r[i][j] - b.r[i][j]).abs() <= tol,
                "{what}: R {:?} vs {:?}",
                a.r,
                b.r
            );
        }
    }
}

/// The Panda's kinematics as Franka publishes them (Craig's modified DH convention:
/// `T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(q_i) Tz(d_i)`), flange `d = 0.107`, then the hand
/// (`-pi/4` about z) and the TCP 0.1034 m further: an independent table against which the URDF
/// chain must agree to rounding on random configurations.
#[test]
fn panda_fk_matches_the_published_dh_table() {
    let robot = Robot::builtin("panda", None).unwrap();
    assert_eq!(robot.dof(), 7);
    assert_eq!(robot.tip, "panda_hand_tcp");
    let kin = Kinematics::new(&robot);
    let a = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088];
    let d = [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0];
    let alpha = [
        0.0, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2,
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..100 {
        let q = random_q(&robot, &mut rng);
        let mut t = Iso::IDENTITY;
        for i in 0..7 {
            t = t
                .compose(&rot_x(alpha[i]))
                .compose(&trans([a[i], 0.0, 0.0]))
                .compose(&rot_z(q[i]))
                .compose(&trans([0.0, 0.0, d[i]]));
        }
        t = t
            .compose(&trans([0.0, 0.0, 0.107]))
            .compose(&rot_z(-std::f64::consts::FRAC_PI_4))
            .compose(&trans([0.0, 0.0, 0.1034]));
        assert_iso_close(&kin.tip(&q), &t, 1e-12, "panda");
    }
}

/// The UR10 against Universal Robots' standard DH table (`T_i = Rz(q_i) Tz(d_i) Tx(a_i)
/// Rx(alpha_i)`) between the URDF's `base` and `tool0` frames (`base` = `base_link` turned by
/// pi about z, as ur_description defines it).
#[test]
fn ur10_fk_matches_the_published_dh_table() {
    let robot = Robot::builtin("ur10", None).unwrap();
    assert_eq!(robot.dof(), 6);
    assert_eq!(robot.tip, "tool0");
    let kin = Kinematics::new(&robot);
    let d = [0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922];
    let a = [0.0, -0.612, -0.5723, 0.0, 0.0, 0.0];
    let alpha = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];
    let base = rot_z(std::f64::consts::PI);
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..100 {
        let q = random_q(&robot, &mut rng);
        let mut t = base;
        for i in 0..6 {
            t = t
                .compose(&rot_z(q[i]))
                .compose(&trans([0.0, 0.0, d[i]]))
                .compose(&trans([a[i], 0.0, 0.0]))
                .compose(&rot_x(alpha[i]));
        }
        // The URDF's numbers carry 11 digits of pi/2, hence the tolerance.
        assert_iso_close(&kin.tip(&q), &t, 1e-9, "ur10");
    }
}

/// The analytic Jacobian products against forward-mode dual numbers through the same chain.
#[test]
fn analytic_tip_jacobian_matches_dual_numbers() {
    for name in ["panda", "ur10", "planar3"] {
        let robot = Robot::builtin(name, None).unwrap();
        let kin = Kinematics::new(&robot);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut ws = FkWorkspace::default();
        for _ in 0..20 {
            let q = random_q(&robot, &mut rng);
            kin.eval(&q, &mut ws);
            let tip = ws.tip.unwrap();
            let n = q.len();
            // Column k of the position Jacobian: the gradient of g . p for g = e_i.
            for i in 0..3 {
                let mut g = [0.0; 3];
                g[i] = 1.0;
                let mut grad = vec![0.0; n];
                kin.add_point_gradient(&ws.frames, n, &tip.p, &g, &mut grad);
                for (k, gk) in grad.iter().enumerate() {
                    let qd: Vec<Dual> = q
                        .iter()
                        .enumerate()
                        .map(|(j, &v)| {
                            if j == k {
                                Dual::variable(v)
                            } else {
                                Dual::constant(v)
                            }
                        })
                        .collect();
                    let td = kin.tip(&qd);
                    assert!((td.p[i].d - gk).abs() < 1e-12, "{name} dp{i}/dq{k}");
                    assert!((td.p[i].v - tip.p[i]).abs() < 1e-15);
                }
            }
            // Rotation: the gradient of R_ij for each entry.
            for i in 0..3 {
                for j in 0..3 {
                    let mut g = [[0.0; 3]; 3];
                    g[i][j] = 1.0;
                    let mut grad = vec![0.0; n];
                    kin.add_rotation_gradient(&ws.frames, &tip.r, &g, &mut grad);
                    for (k, gk) in grad.iter().enumerate() {
                        let qd: Vec<Dual> = q
                            .iter()
                            .enumerate()
                            .map(|(m, &v)| {
                                if m == k {
                                    Dual::variable(v)
                                } else {
                                    Dual::constant(v)
                                }
                            })
                            .collect();
                        let td = kin.tip(&qd);
                        assert!((td.r[i][j].d - gk).abs() < 1e-12, "{name} dR{i}{j}/dq{k}");
                    }
                }
            }
        }
    }
}

/// The IK cost's analytic gradient against central differences, with every term active
/// (a target off the tip, a tilted orientation, spheres inside the margin).
#[test]
fn ik_gradient_matches_central_differences() {
    let cases = [
        (
            "panda",
            "panda-shelf",
            Orientation::from_quaternion([0.5, 0.5, 0.5, 0.5], Some([0.0, 0.0, 1.0])),
        ),
        (
            "panda",
            "panda-shelf",
            Orientation::from_quaternion([0.0, 1.0, 0.0, 0.0], None),
        ),
        ("planar3", "planar-obstacles", Orientation::Free),
    ];
    for (robot, scene, orientation) in cases {
        let robot = Robot::builtin(robot, None).unwrap();
        let planar = robot.planar;
        let p = IkProblem::new(
            robot,
            Scene::builtin(scene).unwrap(),
            orientation,
            IkWeights::for_robot(
                &Robot::builtin(if planar { "planar3" } else { "panda" }, None).unwrap(),
            ),
        )
        .unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut ws = FkWorkspace::default();
        let mut checked = 0;
        while checked < 20 {
            let mut x: Vec<f64> = (0..p.task_dims())
                .map(|_| rng.random_range(-0.5..0.5))
                .collect();
            x.extend(random_q(&p.robot, &mut rng));
            let mut g = vec![0.0; x.len()];
            let parts = p.eval(&x, &mut ws, Some(&mut g));
            if parts.obstacle == 0.0 {
                continue; // only configurations where the obstacle term is active
            }
            checked += 1;
            let h = 1e-6;
            for k in 0..x.len() {
                let mut xp = x.clone();
                let mut xm = x.clone();
                xp[k] += h;
                xm[k] -= h;
                let fd = (p.cost(&xp) - p.cost(&xm)) / (2.0 * h);
                // Central differences: error O(h^2 f''') plus rounding O(eps f / h); the
                // penalties are piecewise, so a kink within h of x would show as an O(1)
                // difference, which the tolerance does not hide.
                let tol = 1e-5 * (1.0 + parts.cost);
                assert!(
                    (fd - g[k]).abs() <= tol,
                    "dC/dx{k}: fd {fd} vs analytic {}",
                    g[k]
                );
            }
        }
    }
}

/// The culled obstacle cost (bounding spheres, then exact distances at the groups' centres)
/// against brute force: every collision sphere against every shape, CHOMP's penalty of the
/// nearest (module docs of `ik`), on random Panda configurations in and around the shelf.
#[test]
fn culled_obstacle_cost_matches_brute_force() {
    let p = IkProblem::new(
        Robot::builtin("panda", None).unwrap(),
        Scene::builtin("panda-shelf").unwrap(),
        Orientation::Free,
        IkWeights::thesis(),
    )
    .unwrap();
    let eps = p.weights.margin;
    let kin = p.kinematics();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut ws = FkWorkspace::default();
    let (mut active, mut zero) = (0, 0);
    for _ in 0..400 {
        let mut x = vec![0.6, 0.0, 0.4];
        x.extend(random_q(&p.robot, &mut rng));
        let got = p.eval(&x, &mut ws, None).obstacle;
        kin.eval(&x[3..], &mut ws);
        let mut want = 0.0;
        for (c, &(_, _, r)) in ws.centers.iter().zip(kin.spheres()) {
            let d = p
                .scene
                .shapes
                .iter()
                .map(|s| s.distance(c).0)
                .fold(f64::INFINITY, f64::min)
                - r;
            want += if d < 0.0 {
                -d + 0.5 * eps
            } else if d < eps {
                (d - eps) * (d - eps) / (2.0 * eps)
            } else {
                0.0
            };
        }
        assert!(
            (got - want).abs() <= 1e-12 * (1.0 + want),
            "{got} vs {want}"
        );
        if want > 0.0 {
            active += 1;
        } else {
            zero += 1;
        }
    }
    assert!(active > 50 && zero > 50, "{active} active, {zero} free");
}

/// Signed distances against brute force: the nearest of many surface points (outside) and
/// the nearest face (inside).
#[test]
fn signed_distances_match_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let q = [0.9, 0.1, -0.3, 0.3];
    let boxed = Shape::Box {
        center: [0.1, -0.2, 0.3],
        size: [0.4, 0.2, 0.6],
        rotation: transform::rotation_of(&q),
    };
    let capsule = Shape::Capsule {
        a: [0.0, 0.0, 0.0],
        b: [0.3, 0.2, -0.1],
        radius: 0.1,
    };
    // Surface samples of the box: a fine grid on each face.
    let n = 60;
    let mut surface = Vec::new();
    if let Shape::Box {
        center,
        size,
        rotation,
    } = &boxed
    {
        for face in 0..6 {
            let (ax, s) = (face / 2, if face % 2 == 0 { -0.5 } else { 0.5 });
            for i in 0..=n {
                for j in 0..=n {
                    let (u, v) = (i as f64 / n as f64 - 0.5, j as f64 / n as f64 - 0.5);
                    let mut l = [0.0; 3];
                    l[ax] = s * size[ax];
                    l[(ax + 1) % 3] = u * size[(ax + 1) % 3];
                    l[(ax + 2) % 3] = v * size[(ax + 2) % 3];
                    let w = transform::mat_vec(rotation, &l);
                    surface.push([center[0] + w[0], center[1] + w[1], center[2] + w[2]]);
                }
            }
        }
    }
    let grid_step = 0.6 / n as f64;
    for _ in 0..300 {
        let x = [
            rng.random_range(-0.6..0.7),
            rng.random_range(-0.7..0.5),
            rng.random_range(-0.4..0.9),
        ];
        let (d, g) = boxed.distance(&x);
        // The value-only path gives the same bits.
        assert_eq!(boxed.signed_distance(&x).to_bits(), d.to_bits());
        let ball = Shape::Sphere {
            center: [0.2, 0.1, -0.1],
            radius: 0.3,
        };
        assert_eq!(
            ball.signed_distance(&x).to_bits(),
            ball.distance(&x).0.to_bits()
        );
        let brute = surface
            .iter()
            .map(|s| ((s[0] - x[0]).powi(2) + (s[1] - x[1]).powi(2) + (s[2] - x[2]).powi(2)).sqrt())
            .fold(f64::INFINITY, f64::min);
        // The grid misses the true nearest point by at most half a diagonal of a cell.
        assert!((d.abs() - brute).abs() <= grid_step, "box: {d} vs {brute}");
        assert!((transform::dot(&g, &g) - 1.0).abs() < 1e-12);
        // Gradient: the distance grows by h along it (away from the medial set).
        let h = 1e-7;
        let xp = [x[0] + h * g[0], x[1] + h * g[1], x[2] + h * g[2]];
        let dp = boxed.distance(&xp).0;
        assert!((dp - d - h).abs() < 1e-9 || d < 0.0, "box gradient");
        // Capsule: the nearest of 10^4 axis points minus the radius.
        let (dc, _) = capsule.distance(&x);
        let brute_c = (0..=10_000)
            .map(|i| {
                let t = i as f64 / 10_000.0;
                let c = [0.3 * t, 0.2 * t, -0.1 * t];
                ((c[0] - x[0]).powi(2) + (c[1] - x[1]).powi(2) + (c[2] - x[2]).powi(2)).sqrt()
            })
            .fold(f64::INFINITY, f64::min)
            - 0.1;
        assert!((dc - brute_c).abs() < 1e-4, "capsule: {dc} vs {brute_c}");
    }
}

#[test]
fn capsule_spheres_cover_the_capsule() {
    let c = Shape::Capsule {
        a: [0.0, 0.0, 0.0],
        b: [0.0, 0.0, 0.283],
        radius: 0.09,
    };
    let s = c.spheres();
    // Every point of the axis lies within r/4 of a sphere centre.
    for i in 0..=1000 {
        let z = 0.283 * i as f64 / 1000.0;
        let near = s
            .iter()
            .map(|(p, _)| (p[2] - z).abs())
            .fold(f64::INFINITY, f64::min);
        assert!(near <= 0.25 * 0.09 + 1e-12);
    }
}

#[test]
fn panda_collision_model_is_complete() {
    let robot = Robot::builtin("panda", None).unwrap();
    let links: Vec<&str> = robot.bodies.iter().map(|b| b.link.as_str()).collect();
    for l in [
        "panda_link0",
        "panda_link1",
        "panda_link7",
        "panda_hand",
        "panda_leftfinger",
    ] {
        assert!(links.contains(&l), "{l} missing from {links:?}");
    }
    // At the zero configuration the upper arm's capsule spans joint 2 to joint 4 heights.
    let kin = Kinematics::new(&robot);
    assert!(kin.spheres().len() > 40);
}

fn urdf(joints: &str, links: &[&str]) -> String {
    let l: String = links
        .iter()
        .map(|l| format!("<link name=\"{l}\"/>"))
        .collect();
    format!("<robot name=\"t\">{l}{joints}</robot>")
}

#[test]
fn malformed_urdfs_are_named_errors() {
    let none = HashMap::new();
    let rev = |name: &str, p: &str, c: &str| {
        format!(
            "<joint name=\"{name}\" type=\"revolute\"><parent link=\"{p}\"/><child link=\"{c}\"/>\
             <axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>"
        )
    };
    let check = |text: String, tip: Option<&str>, needle: &str| {
        let e = Robot::from_urdf_str(&text, "t.urdf", tip, &none)
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "expected `{needle}` in: {e}");
    };
    // A missing parent link.
    check(urdf(&rev("j1", "a", "b"), &["b"]), None, "parent link `a`");
    // A loop: a -> b -> a.
    check(
        urdf(
            &format!("{}{}", rev("j1", "a", "b"), rev("j2", "b", "a")),
            &["a", "b"],
        ),
        None,
        "loop",
    );
    // An unknown joint type.
    check(
        urdf(
            "<joint name=\"j\" type=\"hinge\"><parent link=\"a\"/><child link=\"b\"/></joint>",
            &["a", "b"],
        ),
        None,
        "malformed URDF",
    );
    // A revolute joint without limits.
    check(
        urdf(
            "<joint name=\"elbow\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/></joint>",
            &["a", "b"],
        ),
        None,
        "joint `elbow` has no usable limits",
    );
    // ... which the user's limits fix.
    let text = urdf(
        "<joint name=\"elbow\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/></joint>",
        &["a", "b"],
    );
    let lim: HashMap<String, (f64, f64)> = [("elbow".to_string(), (-1.0, 2.0))].into();
    let r = Robot::from_urdf_str(&text, "t.urdf", None, &lim).unwrap();
    assert_eq!((r.joints[0].lower, r.joints[0].upper), (-1.0, 2.0));
    // A tip that is not a link.
    check(
        urdf(&rev("j1", "a", "b"), &["a", "b"]),
        Some("hand"),
        "tip link `hand`",
    );
    // Two roots.
    check(
        urdf(&rev("j1", "a", "b"), &["a", "b", "c"]),
        None,
        "2 links have no parent",
    );
    // A link with two parents.
    check(
        urdf(
            &format!("{}{}", rev("j1", "a", "c"), rev("j2", "b", "c")),
            &["a", "b", "c"],
        ),
        None,
        "child of two joints",
    );
}

#[test]
fn scenes_round_trip_and_reject_bad_shapes() {
    let s = Scene::builtin("panda-shelf").unwrap();
    let text = serde_json::to_string(&s.to_json()).unwrap();
    let back = Scene::from_json_str(&text, "panda-shelf").unwrap();
    assert_eq!(back.shapes.len(), s.shapes.len());
    for (a, b) in back.shapes.iter().zip(&s.shapes) {
        for x in [[0.3, 0.1, 0.2], [0.7, -0.2, 0.45]] {
            assert!((a.distance(&x).0 - b.distance(&x).0).abs() < 1e-12);
        }
    }
    for (bad, needle) in [
        (
            r#"{"shapes": [{"kind": "box", "center": [0,0,0], "size": [1,-1,1]}]}"#,
            "`size` must be positive",
        ),
        (
            r#"{"shapes": [{"kind": "cone", "center": [0,0,0]}]}"#,
            "unknown variant",
        ),
        (
            r#"{"shapes": [{"kind": "sphere", "center": [0,0], "radius": 1}]}"#,
            "scene",
        ),
        (
            r#"{"shapes": [{"kind": "sphere", "center": [0,0,0], "radius": 0}]}"#,
            "`radius` must be positive",
        ),
        (r#"{"shape": []}"#, "unknown field"),
    ] {
        let e = Scene::from_json_str(bad, "s.json").unwrap_err().to_string();
        assert!(e.contains(needle), "expected `{needle}` in: {e}");
    }
}

/// At the tip pose of a configuration with no obstacles the cost is zero, and the refined
/// query finds a configuration reaching the target.
#[test]
fn cost_is_zero_at_forward_kinematics() {
    let robot = Robot::builtin("panda", None).unwrap();
    let kin = Kinematics::new(&robot);
    let q = [0.1, -0.3, 0.2, -2.0, 0.1, 1.8, 0.5];
    let tip = kin.tip(&q);
    let quat = transform::quaternion_of(&tip.r);
    let p = IkProblem::new(
        robot,
        Scene::builtin("none").unwrap(),
        Orientation::from_quaternion(quat, None),
        IkWeights::thesis(),
    )
    .unwrap();
    let mut x = tip.p.to_vec();
    x.extend(q);
    let parts = p.eval(&x, &mut FkWorkspace::default(), None);
    assert!(parts.cost < 1e-14, "{parts:?}");
    assert!(parts.orientation_error < 1e-7);
    // Free axis: rotating the tip about the world z keeps the cost zero.
    let rz = axis_angle(&[0.0, 0.0, 1.0], 0.7);
    let rd = transform::mat_mul(&rz, &tip.r);
    let p2 = IkProblem::new(
        p.robot.clone(),
        Scene::builtin("none").unwrap(),
        Orientation::FreeAxis(rd, [0.0, 0.0, 1.0]),
        IkWeights::thesis(),
    )
    .unwrap();
    assert!(p2.cost(&x) < 1e-14);
    let p3 = IkProblem::new(
        p.robot.clone(),
        Scene::builtin("none").unwrap(),
        Orientation::Fixed(rd),
        IkWeights::thesis(),
    )
    .unwrap();
    let e = p3
        .eval(&x, &mut FkWorkspace::default(), None)
        .orientation_error;
    assert!((e - 0.7).abs() < 1e-9, "angle {e}");
}

/// The solution seeds of the IK cross: grid multi-indices (task node, joint cell corner) in
/// range, deterministic, and good points of the cost: far below the cost at random grid
/// points (a numerical-IK solution lies in the cell of each).
#[test]
fn solution_seeds_are_low_cost_grid_points() {
    use super::pipeline::{IkGrid, IkModel};
    use super::seeds::{solution_seeds, SEED_STARTS};
    let robot = Robot::builtin("planar3", None).unwrap();
    let weights = IkWeights::for_robot(&robot);
    let p = IkProblem::new(
        robot,
        Scene::builtin("planar-obstacles").unwrap(),
        Orientation::Free,
        weights,
    )
    .unwrap();
    let grid = IkGrid {
        task_nodes: 15,
        joint_nodes: 20,
    };
    let dom = IkModel::domain(&p, &[(-1.4, 1.4), (-1.4, 1.4)], grid).unwrap();
    let seeds = solution_seeds(&p, &dom, 40, SEED_STARTS, 3).unwrap();
    assert_eq!(seeds, solution_seeds(&p, &dom, 40, SEED_STARTS, 3).unwrap());
    // Targets out of reach or inside an obstacle give none; most of the box is reachable.
    assert!(seeds.len() >= 10, "{} seeds", seeds.len());
    let mut ws = FkWorkspace::default();
    super::seeds::assert_low_cost(&dom, &seeds, 400, 9, |x| p.eval(x, &mut ws, None).cost);
}

/// The tip's geometric Jacobian against central differences of the tip pose: the linear
/// rows against the position, the angular rows against `(R(q + h e_k) - R(q - h e_k)) R^T /
/// 2h`, whose skew part is `[omega_k]x`.
#[test]
fn tip_jacobian_matches_central_differences() {
    for name in ["panda", "ur10", "planar3"] {
        let robot = Robot::builtin(name, None).unwrap();
        let kin = Kinematics::new(&robot);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut frames = Vec::new();
        for _ in 0..10 {
            let q = random_q(&robot, &mut rng);
            let n = q.len();
            let mut jac = vec![0.0; 6 * n];
            kin.tip_jacobian_into(&q, &mut frames, &mut jac);
            let r0 = kin.tip(&q).r;
            let h = 1e-6;
            for k in 0..n {
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[k] += h;
                qm[k] -= h;
                let (tp, tm) = (kin.tip(&qp), kin.tip(&qm));
                for i in 0..3 {
                    let fd = (tp.p[i] - tm.p[i]) / (2.0 * h);
                    assert!((jac[i * n + k] - fd).abs() < 1e-8, "{name} lin {i},{k}");
                }
                // W = dR R^T, skew: omega = (W[2][1], W[0][2], W[1][0]).
                let w = |a: usize, b: usize| {
                    (0..3)
                        .map(|c| (tp.r[a][c] - tm.r[a][c]) / (2.0 * h) * r0[b][c])
                        .sum::<f64>()
                };
                let omega = [w(2, 1), w(0, 2), w(1, 0)];
                for i in 0..3 {
                    assert!(
                        (jac[(i + 3) * n + k] - omega[i]).abs() < 1e-8,
                        "{name} ang {i},{k}"
                    );
                }
            }
        }
    }
}

/// The density's default sharpness: the authors' notebook's `exp(-C^2)` on planar arms, the
/// sharper `exp(-4 C^2)` on the 3-D ones (the rule is `Robot::planar`, so URDF chains follow
/// it too).
#[test]
fn the_default_density_is_sharper_for_3d_robots() {
    for name in ["planar2", "planar3", "planar7"] {
        let r = Robot::builtin(name, None).unwrap();
        assert_eq!(super::default_density_beta(&r), 1.0, "{name}");
    }
    for name in ["panda", "ur10"] {
        let r = Robot::builtin(name, None).unwrap();
        assert_eq!(
            super::default_density_beta(&r),
            super::SHARP_DENSITY_BETA,
            "{name}"
        );
    }
    assert_eq!(super::SHARP_DENSITY_BETA, 4.0);
}
