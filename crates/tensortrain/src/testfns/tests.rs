use super::*;
use crate::domain::{Axis, Domain};
use crate::linalg::svd_thin;
use crate::test_util::{bits, in_pool};
use faer::MatRef;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const EPS: f64 = f64::EPSILON;

/// A `d` that each registered function supports.
fn valid_dims(name: &str) -> Vec<usize> {
    match name {
        "himmelblau" => vec![2],
        "himmelblau-task" => vec![4],
        "rosenbrock" => vec![2, 6],
        "rosenbrock-task" => vec![4, 6],
        "schaffer" => vec![2, 5],
        _ => vec![1, 2, 5],
    }
}

fn random_in(bounds: &[(f64, f64)], len: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..len)
        .flat_map(|_| {
            bounds
                .iter()
                .map(|&(lo, hi)| lo + (hi - lo) * rng.random::<f64>())
                .collect::<Vec<_>>()
        })
        .collect()
}

fn eval(f: &dyn TestFunction, x: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; x.len() / f.ndim()];
    f.eval_points(x, &mut out).unwrap();
    out
}

#[test]
fn registry_builds_every_name_with_consistent_metadata() {
    assert!(
        NAMES.windows(2).all(|w| w[0] < w[1]),
        "NAMES sorted and unique"
    );
    for &name in NAMES {
        for d in valid_dims(name) {
            let f = by_name(name, d).unwrap_or_else(|e| panic!("{name} d={d}: {e}"));
            assert_eq!(f.name(), name);
            assert_eq!(f.ndim(), d);
            let b = f.bounds();
            assert_eq!(b.len(), d);
            assert!(b
                .iter()
                .all(|&(lo, hi)| lo.is_finite() && hi.is_finite() && lo < hi));
            if let Some((x, _)) = f.optimum() {
                assert_eq!(x.len(), d);
                for (k, (&v, &(lo, hi))) in x.iter().zip(&b).enumerate() {
                    assert!(
                        v >= lo && v <= hi,
                        "{name} d={d}: optimum coordinate {k} = {v}"
                    );
                }
            }
        }
    }
}

#[test]
fn value_at_optimum_is_the_minimum_and_random_points_are_not_below() {
    for &name in NAMES {
        for d in valid_dims(name) {
            let f = by_name(name, d).unwrap();
            let Some((xs, fmin)) = f.optimum() else {
                continue;
            };
            let v = eval(f.as_ref(), &xs)[0];
            // Rounding in the formula: the terms are O(scale) (Schwefel ~420 per variable).
            let scale = match name {
                "schwefel" => 420.0 * d as f64,
                "qing" | "dixon-price" => 10.0 * d as f64 * d as f64,
                _ => 30.0 * d as f64,
            };
            let tol = 16.0 * EPS * scale;
            assert!(
                (v - fmin).abs() <= tol,
                "{name} d={d}: f(x*) = {v}, min {fmin}"
            );
            let x = random_in(&f.bounds(), 2000, 17);
            for (p, val) in x.chunks_exact(d).zip(eval(f.as_ref(), &x)) {
                assert!(val >= fmin - tol, "{name} d={d}: f({p:?}) = {val} < {fmin}");
            }
        }
    }
}

#[test]
fn batch_equals_per_point_and_threads_do_not_matter() {
    for &name in NAMES {
        let d = *valid_dims(name).last().unwrap();
        let f = by_name(name, d).unwrap();
        // 1200 rows: many parallel chunks, split differently by 1 and 2 threads.
        let x = random_in(&f.bounds(), 1200, 5);
        let batch = in_pool(1, || eval(f.as_ref(), &x));
        let two = in_pool(2, || eval(f.as_ref(), &x));
        assert_eq!(bits(&batch), bits(&two), "{name}");
        for (p, v) in x.chunks_exact(d).zip(&batch).step_by(13) {
            assert_eq!(eval(f.as_ref(), p)[0].to_bits(), v.to_bits(), "{name}");
        }
        let mut out = vec![0.0; 3];
        assert!(f.eval_points(&x[..3 * d + 1], &mut out).is_err(), "{name}");
    }
}

#[test]
fn unknown_names_and_unsupported_dims_are_errors() {
    let e = by_name("rosenbruck", 2).err().unwrap().to_string();
    assert!(
        e.contains("rosenbruck") && e.contains("ackley") && e.contains("sin-of-sum"),
        "{e}"
    );
    for (name, d) in [
        ("ackley", 0),
        ("himmelblau", 3),
        ("himmelblau-task", 2),
        ("rosenbrock", 3),
        ("rosenbrock-task", 2),
        ("rosenbrock-task", 5),
        ("schaffer", 1),
        ("gmm", MAX_DIM + 1),
    ] {
        assert!(by_name(name, d).is_err(), "{name} d={d}");
    }
}

#[test]
fn michalewicz_matches_published_minima() {
    // Surjanovic & Bingham / Jamil & Yang, given to the digits printed there.
    for (d, published, digits) in [(2, -1.8013, 4), (5, -4.687658, 6), (10, -9.66015, 5)] {
        let (x, v) = Michalewicz::new(d).unwrap().known_minimum();
        let half_ulp = 0.5 * 10f64.powi(-digits);
        assert!(
            (v - published).abs() <= half_ulp,
            "d={d}: {v} vs {published}"
        );
        assert!(x.iter().all(|&t| (0.0..=std::f64::consts::PI).contains(&t)));
    }
    let (x, _) = Michalewicz::new(2).unwrap().known_minimum();
    assert!((x[0] - 2.20290552).abs() < 1e-7, "{x:?}");
    assert!((x[1] - std::f64::consts::FRAC_PI_2).abs() < 1e-7, "{x:?}");
    assert!(Michalewicz::new(Michalewicz::MAX_OPT_DIM + 1)
        .unwrap()
        .optimum()
        .is_none());
}

#[test]
fn schwefel_constants_match_the_literature() {
    let (x, c) = Schwefel::new(1).unwrap().constants();
    assert!((x - 420.9687).abs() < 1e-4, "{x}");
    assert!((c - 418.9829).abs() < 1e-4, "{c}");
}

#[test]
fn thesis_task_forms_agree_with_fixed_parameter_forms() {
    let r = Rosenbrock::new(4, 0.7, 80.0).unwrap();
    let rt = RosenbrockTask::new(6).unwrap();
    let h = Himmelblau::new(2, 9.0, 4.0).unwrap();
    let ht = HimmelblauTask::new(4).unwrap();
    let y = random_in(&[(-2.0, 2.0); 4], 50, 3);
    for p in y.chunks_exact(4) {
        let xt = [0.7, 80.0, p[0], p[1], p[2], p[3]];
        assert_eq!(r.value(p), rt.value(&xt));
        assert_eq!(h.value(&p[..2]), ht.value(&[9.0, 4.0, p[0], p[1]]));
    }
    // Rosenbrock's minimizer moves with the task parameter a.
    let (x, v) = r.optimum().unwrap();
    assert_eq!(x, vec![0.7, 0.7 * 0.7, 0.7, 0.7 * 0.7]);
    assert!(r.value(&x).abs() <= 4.0 * EPS && v == 0.0);
    // The other three minima of the classical Himmelblau.
    let h = Himmelblau::new(2, 11.0, 7.0).unwrap();
    for p in [
        [-2.805118, 3.131312],
        [-3.779310, -3.283186],
        [3.584428, -1.848126],
    ] {
        assert!(h.value(&p) < 1e-9, "{p:?}");
    }
    // Densities: exp(-C) and exp(-C^2) peak at 1 at the minimizer.
    let p = NegExp::new(Himmelblau::new(2, 11.0, 7.0).unwrap(), 1.0, 2).unwrap();
    let mut out = [0.0; 2];
    p.eval_points(&[3.0, 2.0, 0.0, 0.0], &mut out).unwrap();
    assert_eq!(out[0], 1.0);
    assert!((out[1] - (-(170f64).powi(2)).exp()).abs() <= EPS);
    assert!(NegExp::new(Sinusoid::new(2).unwrap(), 0.0, 1).is_err());
    assert!(NegExp::new(Sinusoid::new(2).unwrap(), 1.0, 3).is_err());
    let s = Sinusoid::new(2).unwrap();
    assert!((s.density(&[0.125, 0.125]) - 1.0).abs() <= 4.0 * EPS);
}

/// Numerical ranks of all unfoldings of a C-order tensor.
fn numerical_ranks(full: &[f64], modes: &[usize]) -> Vec<usize> {
    let total: usize = modes.iter().product();
    let mut ranks = vec![1];
    let mut rows = 1;
    for &n in &modes[..modes.len() - 1] {
        rows *= n;
        // C order: the unfolding (rows x cols) row-major is the column-major (cols x rows).
        let a = MatRef::from_column_major_slice(full, total / rows, rows);
        let s = svd_thin(a).unwrap().s;
        let tol = 1e3 * EPS * s[0] * (total as f64).sqrt();
        ranks.push(s.iter().filter(|&&v| v > tol).count());
    }
    ranks.push(1);
    ranks
}

fn check_fixture(f: &dyn BatchFn, tt: &crate::TensorTrain, ranks: &[usize], dom: &Domain) {
    assert_eq!(tt.ranks(), ranks);
    let full = tt.full().unwrap();
    assert_eq!(numerical_ranks(&full, &dom.modes()), ranks);
    // Compare against the function at every grid point (C order).
    let modes = dom.modes();
    let mut idx = vec![0usize; modes.len()];
    let mut x = Vec::new();
    for _ in 0..full.len() {
        x.extend(dom.point(&idx));
        for k in (0..modes.len()).rev() {
            idx[k] += 1;
            if idx[k] < modes[k] {
                break;
            }
            idx[k] = 0;
        }
    }
    let mut vals = vec![0.0; full.len()];
    f.eval_points(&x, &mut vals).unwrap();
    for (a, b) in full.iter().zip(&vals) {
        assert!((a - b).abs() <= 64.0 * EPS * b.abs().max(1.0), "{a} vs {b}");
    }
}

#[test]
fn low_rank_fixtures_have_their_exact_ranks() {
    let dom = Domain::new(vec![
        Axis::uniform(-1.0, 1.0, 5).unwrap(),
        Axis::chebyshev(-1.0, 1.0, 6).unwrap(),
        Axis::gauss_legendre(-1.0, 1.0, 4).unwrap(),
        Axis::uniform(-1.0, 1.0, 7).unwrap(),
    ])
    .unwrap();
    let p = SeparableProduct::standard(4).unwrap();
    check_fixture(&p, &p.to_tt(&dom).unwrap(), &p.ranks(), &dom);
    assert_eq!(p.ranks(), vec![1; 5]);
    let s = SumOfTerms::standard(4).unwrap();
    check_fixture(&s, &s.to_tt(&dom).unwrap(), &s.ranks(), &dom);
    assert_eq!(s.ranks(), vec![1, 2, 2, 2, 1]);
    for t in [
        TrigOfSum::sin_of_sum(4).unwrap(),
        TrigOfSum::cos_of_sum(4).unwrap(),
    ] {
        check_fixture(&t, &t.to_tt(&dom).unwrap(), &t.ranks(), &dom);
    }
    // d = 1 and d = 2.
    for d in [1, 2] {
        let dom = Domain::uniform(d, -1.0, 1.0, 6).unwrap();
        let s = SumOfTerms::standard(d).unwrap();
        check_fixture(&s, &s.to_tt(&dom).unwrap(), &s.ranks(), &dom);
        let t = TrigOfSum::cos_of_sum(d).unwrap();
        check_fixture(&t, &t.to_tt(&dom).unwrap(), &t.ranks(), &dom);
    }
    assert!(s.to_tt(&Domain::uniform(3, -1.0, 1.0, 4).unwrap()).is_err());
    assert!(SeparableProduct::new(vec![], vec![]).is_err());
    assert!(SumOfTerms::new(vec![std::sync::Arc::new(|x| x)], vec![(1.0, 0.0)]).is_err());
}

/// Integral over a box by a tensor Gauss-Legendre rule of `n` nodes per axis.
fn box_integral(f: &dyn BatchFn, bounds: &[(f64, f64)], n: usize) -> f64 {
    let dom = Domain::new(
        bounds
            .iter()
            .map(|&(lo, hi)| Axis::gauss_legendre(lo, hi, n).unwrap())
            .collect(),
    )
    .unwrap();
    let d = bounds.len();
    let w = dom.quadrature_weights();
    let total = n.pow(d as u32);
    let mut x = Vec::with_capacity(total * d);
    let mut wt = Vec::with_capacity(total);
    for flat in 0..total {
        let (mut r, mut wprod) = (flat, 1.0);
        for (k, wk) in w.iter().enumerate() {
            let i = r % n;
            r /= n;
            x.push(dom.nodes(k)[i]);
            wprod *= wk[i];
        }
        wt.push(wprod);
    }
    let mut v = vec![0.0; total];
    f.eval_points(&x, &mut v).unwrap();
    v.iter().zip(&wt).map(|(a, b)| a * b).sum()
}

#[test]
fn gaussians_integrate_to_one_and_mixtures_to_their_weights() {
    // Full covariance with correlation; box of 10 standard deviations per side leaves mass
    // below 1e-20 outside, and 80 GL nodes resolve the Gaussian to rounding.
    let cov = [2.0, 0.6, 0.6, 0.5];
    let g = Gaussian::new(vec![0.3, -1.0], cov.to_vec()).unwrap();
    let b = [
        (0.3 - 10.0 * 2f64.sqrt(), 0.3 + 10.0 * 2f64.sqrt()),
        (-1.0 - 10.0 * 0.5f64.sqrt(), -1.0 + 10.0 * 0.5f64.sqrt()),
    ];
    let q = box_integral(&g, &b, 80);
    assert!((q - g.integral()).abs() < 1e-12, "{q}");
    // Full covariance sigma^2 I equals the isotropic form.
    let iso = Gaussian::isotropic(vec![0.1, 0.2, 0.3], 0.49).unwrap();
    let full = Gaussian::new(
        vec![0.1, 0.2, 0.3],
        vec![0.49, 0.0, 0.0, 0.0, 0.49, 0.0, 0.0, 0.0, 0.49],
    )
    .unwrap();
    for p in random_in(&[(-2.0, 2.0); 3], 40, 1).chunks_exact(3) {
        assert!((iso.density(p) - full.density(p)).abs() <= 16.0 * EPS * iso.density(p));
    }
    // Random mixture: integral = sum of weights = 1.
    let m = Gmm::random_reference(2, 3, 0.09, (-1.0, 1.0), 42).unwrap();
    assert!((m.integral() - 1.0).abs() <= 4.0 * EPS);
    assert_eq!(
        m,
        Gmm::random_reference(2, 3, 0.09, (-1.0, 1.0), 42).unwrap()
    );
    let q = box_integral(&m, &[(-5.0, 5.0); 2], 120);
    assert!((q - 1.0).abs() < 1e-10, "{q}");
    // The thesis's unnormalized form.
    let u = Gmm::b1_mixture(
        &[2.0, 0.5],
        &[3.0, 10.0],
        vec![vec![0.0, 0.5], vec![1.0, -1.0]],
    )
    .unwrap();
    for p in random_in(&[(-2.0, 2.0); 2], 40, 2).chunks_exact(2) {
        let direct = 2.0 * (-3.0 * (p[0] * p[0] + (p[1] - 0.5).powi(2))).exp()
            + 0.5 * (-10.0 * ((p[0] - 1.0).powi(2) + (p[1] + 1.0).powi(2))).exp();
        assert!(
            (u.density(p) - direct).abs() <= 64.0 * EPS * direct.max(1e-300),
            "{p:?}"
        );
    }
    let expected = 2.0 * std::f64::consts::PI / 3.0 + 0.5 * std::f64::consts::PI / 10.0;
    assert!((u.integral() - expected).abs() <= 8.0 * EPS * expected);
}

#[test]
fn bad_density_parameters_are_errors() {
    assert!(Gaussian::isotropic(vec![], 1.0).is_err());
    assert!(Gaussian::isotropic(vec![0.0], 0.0).is_err());
    assert!(Gaussian::isotropic(vec![f64::NAN], 1.0).is_err());
    assert!(Gaussian::new(vec![0.0, 0.0], vec![1.0, 2.0, 2.0, 1.0]).is_err()); // indefinite
    assert!(Gaussian::new(vec![0.0, 0.0], vec![1.0, 0.1, 0.2, 1.0]).is_err()); // asymmetric
    assert!(Gaussian::new(vec![0.0, 0.0], vec![1.0, 0.0, 0.0]).is_err()); // shape
    assert!(Gmm::new(vec![], vec![]).is_err());
    let g = Gaussian::isotropic(vec![0.0], 1.0).unwrap();
    assert!(Gmm::new(vec![-1.0], vec![g.clone()]).is_err());
    assert!(Gmm::new(vec![1.0, 1.0], vec![g.clone()]).is_err());
    assert!(Gmm::new(
        vec![1.0, 1.0],
        vec![g, Gaussian::isotropic(vec![0.0, 0.0], 1.0).unwrap()]
    )
    .is_err());
    assert!(Gmm::random_reference(2, 0, 0.09, (-1.0, 1.0), 0).is_err());
    assert!(Gmm::random_reference(2, 2, 0.09, (1.0, -1.0), 0).is_err());
    // issue 10: a billion components is an error before allocating, not an abort.
    let e = Gmm::random_reference(2, usize::MAX / 4, 0.09, (-1.0, 1.0), 0).unwrap_err();
    assert!(
        matches!(e, crate::Error::TooLarge(_)) && e.to_string().contains("`components`"),
        "{e}"
    );
}

#[test]
fn densities_and_preferred_transforms_are_properties_of_the_functions() {
    // What the CLI used to decide from the names: the densities are maximized, and the B.1
    // costs that grow fast (Himmelblau's, the mixture's -ln P) prefer exp(-beta C).
    for &name in NAMES {
        let d = valid_dims(name)[0];
        let f = by_name(name, d).unwrap();
        let density = matches!(name, "gaussian" | "gmm");
        assert_eq!(f.is_density(), density, "{name}");
        let want = if density {
            TransformKind::Negate
        } else if matches!(name, "himmelblau" | "himmelblau-task" | "gmm-modes") {
            TransformKind::ExpNeg
        } else {
            TransformKind::ExpNegSquared
        };
        assert_eq!(f.preferred_transform(), want, "{name}");
    }
    let neg = NegExp::new(Himmelblau::new(2, 11.0, 7.0).unwrap(), 1.0, 1).unwrap();
    assert!(neg.is_density());
    assert_eq!(neg.preferred_transform(), TransformKind::Negate);
    // The transforms the kinds stand for.
    use crate::ttgo::pipeline::Transform;
    assert!(matches!(
        TransformKind::ExpNeg.with_beta(Some(2.0)),
        Transform::ExpNeg { beta: Some(b) } if b == 2.0
    ));
    assert!(matches!(
        TransformKind::ExpNegSquared.with_beta(None),
        Transform::ExpNegSquared { beta: None }
    ));
    match TransformKind::Negate.with_beta(Some(2.0)) {
        Transform::Custom { f, .. } => assert_eq!(f(-0.5), 0.5),
        other => panic!("{other:?}"),
    }
}

#[test]
fn every_function_says_what_its_optimum_is_and_which_axes_are_tasks() {
    for name in NAMES {
        for d in valid_dims(name) {
            let f = by_name(name, d).unwrap();
            let task = f.task_dims();
            assert_eq!(task, if name.ends_with("-task") { 2 } else { 0 }, "{name}");
            match f.global_optimum() {
                KnownOptimum::Minimum { x, value, .. } => {
                    assert!(!f.is_density(), "{name}: a density reports a maximum");
                    assert_eq!(x.len(), d, "{name}");
                    assert_eq!(Some((x, value)), f.optimum(), "{name}");
                }
                KnownOptimum::Maximum { x, value } => {
                    assert!(f.is_density(), "{name}");
                    let v = eval(f.as_ref(), &x)[0];
                    assert!((v - value).abs() <= 1e-12 * value, "{name}: {v} vs {value}");
                    // No random point is higher.
                    let pts = random_in(&f.bounds(), 200, 5);
                    assert!(eval(f.as_ref(), &pts).iter().all(|&p| p <= value), "{name}");
                }
                KnownOptimum::TaskDependent { rule } => {
                    assert!(task > 0 && rule.contains("task"), "{name}: {rule}");
                }
                KnownOptimum::Unknown => {
                    assert!(f.optimum().is_none(), "{name}");
                }
            }
        }
    }
    // The standard normal density peaks at its mean with (2 pi)^(-d/2).
    let g = by_name("gaussian", 2).unwrap();
    let KnownOptimum::Maximum { x, value } = g.global_optimum() else {
        panic!("the gaussian's maximum is known")
    };
    assert_eq!(x, vec![0.0, 0.0]);
    assert!((value - 1.0 / std::f64::consts::TAU).abs() < 1e-15);
    // The task forms' bounds differ between task and decision axes.
    let r = by_name("rosenbrock-task", 6).unwrap();
    assert_eq!(&r.bounds()[..3], &[(-1.5, 1.5), (50.0, 150.0), (-2.0, 2.0)]);
    // A density of a cost with a known minimum peaks at the cost's minimizer.
    let p = NegExp::new(Rosenbrock::new(2, 1.0, 100.0).unwrap(), 1.0, 2).unwrap();
    assert_eq!(
        p.global_optimum(),
        KnownOptimum::Maximum {
            x: vec![1.0, 1.0],
            value: 1.0
        }
    );
}
