use super::*;
use proptest::prelude::*;

/// Round-off bound for a few products, a trig call and a division on unit-size numbers.
const TOL: f64 = 64.0 * f64::EPSILON;

fn close(a: Quaternion, b: Quaternion, tol: f64) -> bool {
    (a.w - b.w).abs() <= tol
        && (a.x - b.x).abs() <= tol
        && (a.y - b.y).abs() <= tol
        && (a.z - b.z).abs() <= tol
}

/// Same rotation: equal up to sign.
fn same_rotation(a: Quaternion, b: Quaternion, tol: f64) -> bool {
    close(a, b, tol) || close(a, -b, tol)
}

fn unit_strategy() -> impl Strategy<Value = Quaternion> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
        .prop_filter("not too small", |(w, x, y, z)| {
            w * w + x * x + y * y + z * z > 0.01
        })
        .prop_map(|(w, x, y, z)| Quaternion::new(w, x, y, z).normalized().unwrap())
}

/// Tangent vectors strictly inside the short-way ball `|v| < pi/2`.
fn tangent_strategy() -> impl Strategy<Value = [f64; 3]> {
    // The cube [-1, 1]^3 scaled by 0.99 (pi/2) / sqrt(3) fits in the ball.
    let s = 0.99 * std::f64::consts::FRAC_PI_2 / 3f64.sqrt();
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0).prop_map(move |(a, b, c)| [a * s, b * s, c * s])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn exp_log_round_trip(base in unit_strategy(), q in unit_strategy()) {
        let v = log_map(base, q);
        prop_assert!(norm3(v) <= std::f64::consts::FRAC_PI_2 + TOL);
        let back = exp_map(base, v);
        prop_assert!(same_rotation(back, q, TOL), "{back:?} vs {q:?}");
        // The short way lands in the hemisphere of the base.
        prop_assert!(back.dot(base) >= -TOL);
    }

    #[test]
    fn log_exp_round_trip(base in unit_strategy(), v in tangent_strategy()) {
        let l = log_map(base, exp_map(base, v));
        for k in 0..3 {
            prop_assert!((l[k] - v[k]).abs() <= TOL, "{l:?} vs {v:?}");
        }
    }

    #[test]
    fn antipodal_inputs_give_the_same_tangent(base in unit_strategy(), q in unit_strategy()) {
        prop_assume!(base.dot(q).abs() > 1e-6);
        let a = log_map(base, q);
        let b = log_map(base, -q);
        let c = log_map(-base, q);
        for k in 0..3 {
            prop_assert!((a[k] - b[k]).abs() <= TOL);
            prop_assert!((a[k] - c[k]).abs() <= TOL);
        }
    }

    #[test]
    fn product_composes_rotations(a in unit_strategy(), b in unit_strategy(),
                                  v in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)) {
        let v = [v.0, v.1, v.2];
        let lhs = (a * b).rotate(v);
        let rhs = a.rotate(b.rotate(v));
        for k in 0..3 {
            prop_assert!((lhs[k] - rhs[k]).abs() <= TOL);
        }
        // Rotation preserves length; conj is the inverse.
        prop_assert!((norm3(a.rotate(v)) - norm3(v)).abs() <= TOL);
        prop_assert!(close(a * a.conj(), Quaternion::IDENTITY, TOL));
    }
}

#[test]
fn identity_cases() {
    let i = Quaternion::IDENTITY;
    assert_eq!(log(i), [0.0; 3]);
    assert_eq!(exp([0.0; 3]), i);
    assert_eq!(log(-i), [0.0; 3]);
    let q = Quaternion::from_axis_angle([1.0, 2.0, 3.0], 0.7).unwrap();
    assert!(close(exp_map(q, [0.0; 3]), q, TOL));
    assert!(norm3(log_map(q, q)) <= TOL);
    assert_eq!(i.rotate([1.0, 2.0, 3.0]), [1.0, 2.0, 3.0]);
    // Tiny tangent vectors take the Taylor branch and still round-trip.
    let v = [1e-10, -2e-10, 3e-10];
    let l = log(exp(v));
    for k in 0..3 {
        assert!((l[k] - v[k]).abs() <= TOL * 1e-10);
    }
}

#[test]
fn known_rotation_values() {
    // 90 degrees about z maps x to y; its log is (0, 0, pi/4) (half the angle).
    let q = Quaternion::from_axis_angle([0.0, 0.0, 2.0], std::f64::consts::FRAC_PI_2).unwrap();
    let r = q.rotate([1.0, 0.0, 0.0]);
    assert!((r[0]).abs() <= TOL && (r[1] - 1.0).abs() <= TOL && r[2].abs() <= TOL);
    let l = log(q);
    assert!((l[2] - std::f64::consts::FRAC_PI_4).abs() <= TOL);
    assert!((q.angle_to(Quaternion::IDENTITY) - std::f64::consts::FRAC_PI_2).abs() <= TOL);
}

/// A set symmetric about the identity in the tangent space (+-a along each axis, and the
/// identity itself) has the identity as its mean; rotating every sample by `g` on the left
/// rotates the mean to `g` (the geodesic distance is bi-invariant).
#[test]
fn mean_of_rotated_symmetric_set_is_the_rotation() {
    let a = 0.3;
    let mut tangent = vec![[0.0; 3]];
    for k in 0..3 {
        for s in [-a, a] {
            let mut v = [0.0; 3];
            v[k] = s;
            tangent.push(v);
        }
    }
    let g = Quaternion::from_axis_angle([0.3, -1.0, 0.5], 2.1).unwrap();
    let qs: Vec<Quaternion> = tangent.iter().map(|&v| g * exp(v)).collect();
    let (mu, rep) = karcher_mean(&qs, MeanParams::default()).unwrap();
    assert!(rep.converged, "{rep:?}");
    assert!(same_rotation(mu, g, 1e3 * TOL), "{mu:?} vs {g:?}");
    // Sign flips of individual samples change nothing.
    let flipped: Vec<Quaternion> = qs
        .iter()
        .enumerate()
        .map(|(i, &q)| if i % 2 == 1 { -q } else { q })
        .collect();
    let (mu2, _) = karcher_mean(&flipped, MeanParams::default()).unwrap();
    assert!(same_rotation(mu2, g, 1e3 * TOL));
    // Tangent data at the mean is the symmetric set again.
    let v = to_tangent(mu, &flipped).unwrap();
    for (vi, ti) in v.iter().zip(&tangent) {
        for k in 0..3 {
            assert!((vi[k] - ti[k]).abs() <= 1e3 * TOL);
        }
    }
}

#[test]
fn mean_of_one_sample_and_iteration_cap() {
    let q = Quaternion::from_axis_angle([1.0, 0.0, 0.0], 1.0).unwrap();
    let (mu, rep) = karcher_mean(&[q], MeanParams::default()).unwrap();
    assert!(close(mu, q, TOL) && rep.converged && rep.iters == 1);
    let qs = [
        q,
        Quaternion::IDENTITY,
        Quaternion::from_axis_angle([0.0, 1.0, 0.0], 1.0).unwrap(),
    ];
    let (_, rep) = karcher_mean(
        &qs,
        MeanParams {
            tol: 0.0,
            max_iters: 2,
        },
    )
    .unwrap();
    assert_eq!(rep.iters, 2);
    assert!(!rep.converged);
}

#[test]
fn desired_orientation_follows_the_command() {
    let mu = Quaternion::from_axis_angle([0.0, 1.0, 1.0], 0.4).unwrap();
    let q = desired_orientation(mu, [0.1, 0.0, 0.0], [0.0, 1.0, 0.0], 0.5);
    let v = log_map(mu, q);
    assert!((v[0] - 0.1).abs() <= TOL && (v[1] - 0.5).abs() <= TOL && v[2].abs() <= TOL);
    let chart = PoseChart::new(mu).unwrap();
    let p = Pose {
        position: [1.0, 2.0, 3.0],
        orientation: q,
    };
    let x = chart.to_tangent(&p);
    let back = chart.from_tangent(&x);
    assert_eq!(back.position, p.position);
    assert!(same_rotation(back.orientation, q, TOL));
}

#[test]
fn errors() {
    match Quaternion::try_unit(1.0, 0.1, 0.0, 0.0) {
        Err(Error::NonUnitQuaternion { norm, .. }) => {
            assert!((norm - 1.01f64.sqrt()).abs() < 1e-15)
        }
        other => panic!("{other:?}"),
    }
    let msg = Quaternion::try_unit(2.0, 0.0, 0.0, 0.0)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("norm 2"), "{msg}");
    assert!(Quaternion::try_unit(f64::NAN, 0.0, 0.0, 0.0).is_err());
    // Within the single-precision tolerance: accepted and renormalized.
    let q = Quaternion::try_unit(1.0 + 1e-7, 0.0, 0.0, 0.0).unwrap();
    assert_eq!(q, Quaternion::IDENTITY);
    assert!(Quaternion::new(0.0, 0.0, 0.0, 0.0).normalized().is_err());
    assert!(Quaternion::from_axis_angle([0.0; 3], 1.0).is_err());
    assert!(karcher_mean(&[], MeanParams::default()).is_err());
    assert!(karcher_mean(
        &[Quaternion::new(2.0, 0.0, 0.0, 0.0)],
        MeanParams::default()
    )
    .is_err());
    assert!(to_tangent(Quaternion::IDENTITY, &[Quaternion::new(0.5, 0.0, 0.0, 0.0)]).is_err());
    assert!(PoseChart::new(Quaternion::new(0.0, 0.0, 0.0, 0.0)).is_err());
}
