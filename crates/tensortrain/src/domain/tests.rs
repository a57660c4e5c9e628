use super::*;

#[test]
fn uniform_includes_both_ends() {
    let a = Axis::uniform(-2.0, 3.0, 6).unwrap();
    assert_eq!(a.nodes(), vec![-2.0, -1.0, 0.0, 1.0, 2.0, 3.0]);
}

#[test]
fn bad_bounds_are_rejected() {
    assert!(Axis::uniform(1.0, 1.0, 5).is_err());
    assert!(Axis::uniform(2.0, 1.0, 5).is_err());
    assert!(Axis::uniform(f64::NAN, 1.0, 5).is_err());
    assert!(Axis::uniform(0.0, 1.0, 0).is_err());
    assert!(Axis::points(vec![0.0, 0.0]).is_err());
    assert!(Axis::discrete(0).is_err());
    assert!(Domain::new(vec![]).is_err());
}

#[test]
fn issue_10_bounds_too_wide_for_f64_nodes_are_rejected() {
    // (hi - lo) * i overflowed: every node past the middle was infinite.
    let e = Axis::uniform(1e308, 1.7e308, 64).unwrap_err().to_string();
    assert!(e.contains("`bounds`") && e.contains("overflow"), "{e}");
    assert!(Axis::chebyshev(-1e308, 1e308, 8).is_err());
    let wide = Axis::uniform(-1e300, 1e300, 64).unwrap();
    assert!(wide.nodes().iter().all(|x| x.is_finite()));
}

#[test]
fn issue_10_gauss_legendre_axes_are_capped_before_their_quadratic_rule() {
    let e = Axis::gauss_legendre(0.0, 1.0, MAX_GAUSS_LEGENDRE_NODES + 1)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`grid`") && e.contains("uniform or Chebyshev"),
        "{e}"
    );
    assert!(Axis::uniform(0.0, 1.0, MAX_GAUSS_LEGENDRE_NODES + 1).is_ok());
}

#[test]
fn issue_10_a_domain_whose_nodes_exceed_the_memory_limit_is_an_error_before_allocating() {
    // 10^5 axes of 2^24 nodes: 13 TB of coordinates, far above any machine's limit.
    let axes = vec![Axis::uniform(0.0, 1.0, MAX_AXIS_NODES).unwrap(); 100_000];
    let e = Domain::new(axes).unwrap_err();
    assert!(
        matches!(e, Error::TooLarge(_)) && e.to_string().contains("`grid`"),
        "{e}"
    );
}

mod interp;

/// Exact integral of t^k over [-1, 1].
fn monomial_integral(k: usize) -> f64 {
    if k % 2 == 1 {
        0.0
    } else {
        2.0 / (k as f64 + 1.0)
    }
}

#[test]
fn gauss_legendre_matches_closed_forms_for_small_n() {
    let s30 = 30f64.sqrt();
    let s70 = 70f64.sqrt();
    let a4 = (3.0 / 7.0 - 2.0 / 7.0 * (6.0f64 / 5.0).sqrt()).sqrt();
    let b4 = (3.0 / 7.0 + 2.0 / 7.0 * (6.0f64 / 5.0).sqrt()).sqrt();
    let a5 = (5.0 - 2.0 * (10.0f64 / 7.0).sqrt()).sqrt() / 3.0;
    let b5 = (5.0 + 2.0 * (10.0f64 / 7.0).sqrt()).sqrt() / 3.0;
    let cases: Vec<(Vec<f64>, Vec<f64>)> = vec![
        (vec![0.0], vec![2.0]),
        (vec![-1.0 / 3f64.sqrt(), 1.0 / 3f64.sqrt()], vec![1.0, 1.0]),
        (
            vec![-(0.6f64.sqrt()), 0.0, 0.6f64.sqrt()],
            vec![5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0],
        ),
        (
            vec![-b4, -a4, a4, b4],
            vec![
                (18.0 - s30) / 36.0,
                (18.0 + s30) / 36.0,
                (18.0 + s30) / 36.0,
                (18.0 - s30) / 36.0,
            ],
        ),
        (
            vec![-b5, -a5, 0.0, a5, b5],
            vec![
                (322.0 - 13.0 * s70) / 900.0,
                (322.0 + 13.0 * s70) / 900.0,
                128.0 / 225.0,
                (322.0 + 13.0 * s70) / 900.0,
                (322.0 - 13.0 * s70) / 900.0,
            ],
        ),
    ];
    // Closed forms are themselves rounded: allow a few ulps.
    let tol = 8.0 * f64::EPSILON;
    for (n, (t_ref, w_ref)) in cases.iter().enumerate() {
        let (t, w) = gauss_legendre(n + 1);
        for i in 0..=n {
            assert!(
                (t[i] - t_ref[i]).abs() <= tol,
                "n={} node {i}: {} vs {}",
                n + 1,
                t[i],
                t_ref[i]
            );
            assert!(
                (w[i] - w_ref[i]).abs() <= tol,
                "n={} weight {i}: {} vs {}",
                n + 1,
                w[i],
                w_ref[i]
            );
        }
    }
}

#[test]
fn gauss_legendre_is_symmetric_increasing_and_sums_to_two() {
    for n in [1, 2, 3, 6, 7, 31, 64, 200, 513, 1000] {
        let (t, w) = gauss_legendre(n);
        assert_eq!(t.len(), n);
        assert!(t.windows(2).all(|p| p[0] < p[1]), "n={n}: not increasing");
        assert!(t[0] > -1.0 && t[n - 1] < 1.0);
        for i in 0..n {
            assert_eq!(t[i], -t[n - 1 - i], "n={n}");
            assert_eq!(w[i], w[n - 1 - i], "n={n}");
            assert!(w[i] > 0.0);
        }
        // Sum of n positive terms of size ~2/n: rounding grows like n eps.
        let s: f64 = w.iter().sum();
        assert!(
            (s - 2.0).abs() <= 4.0 * n as f64 * f64::EPSILON,
            "n={n}: sum {s}"
        );
    }
}

#[test]
fn gauss_legendre_integrates_monomials_up_to_degree_2n_minus_1() {
    for n in 1..=24 {
        let (t, w) = gauss_legendre(n);
        for k in 0..2 * n {
            let q: f64 = t.iter().zip(&w).map(|(t, w)| w * t.powi(k as i32)).sum();
            let tol = 16.0 * n as f64 * f64::EPSILON;
            assert!((q - monomial_integral(k)).abs() <= tol, "n={n} k={k}: {q}");
        }
    }
}

#[test]
fn gauss_legendre_is_accurate_for_large_n() {
    // int_{-1}^{1} cos(50 t) dt = 2 sin(50) / 50 and int t^100 = 2 / 101: both resolved by
    // n = 1000, so the error is the rule's rounding alone.
    let (t, w) = gauss_legendre(1000);
    let q: f64 = t.iter().zip(&w).map(|(t, w)| w * (50.0 * t).cos()).sum();
    assert!((q - 2.0 * 50f64.sin() / 50.0).abs() < 1e-14, "{q}");
    let q: f64 = t.iter().zip(&w).map(|(t, w)| w * t.powi(100)).sum();
    assert!((q - 2.0 / 101.0).abs() < 1e-14, "{q}");
    // The nodes are roots of P_1000: compare with the n = 999 rule interlacing.
    let (t2, _) = gauss_legendre(999);
    for i in 0..999 {
        assert!(t[i] < t2[i] && t2[i] < t[i + 1]);
    }
}

#[test]
fn gauss_legendre_axis_nodes_and_weights() {
    let a = Axis::gauss_legendre(1.0, 3.0, 5).unwrap();
    let nodes = a.nodes();
    for (i, &x) in nodes.iter().enumerate() {
        assert_eq!(a.node(i), x);
    }
    // Integrates x^9 over [1, 3] exactly: (3^10 - 1) / 10.
    let q: f64 = nodes
        .iter()
        .zip(a.weights())
        .map(|(x, w)| w * x.powi(9))
        .sum();
    let exact = (3f64.powi(10) - 1.0) / 10.0;
    assert!((q - exact).abs() <= 64.0 * f64::EPSILON * exact);
    let d = Domain::new(vec![a.clone(), Axis::discrete(3).unwrap()]).unwrap();
    let w = d.quadrature_weights();
    assert_eq!(w[0], a.weights());
    assert_eq!(w[1], vec![1.0; 3]);
}

#[test]
fn huge_coordinates_are_named_in_scientific_notation() {
    let a = Axis::uniform(0.0, 1.0, 5).unwrap();
    let e = check_coord(&a, 2, 1e300).unwrap_err().to_string();
    assert!(
        e.contains("coordinate 1e300 on axis 2 is outside [0, 1]"),
        "{e}"
    );
    let e = check_coord(&a, 0, 5.0).unwrap_err().to_string();
    assert!(e.contains("coordinate 5 on axis 0"), "{e}");
    assert_eq!(fmt_value(-2.5e16), "-2.5e16");
    assert_eq!(fmt_value(123456.25), "123456.25");
    assert_eq!(fmt_value(f64::INFINITY), "inf");
}
