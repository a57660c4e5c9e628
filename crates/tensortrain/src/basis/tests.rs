use super::*;
use crate::domain::{Axis, Domain, Interp};
use crate::tt::TensorTrain;
use crate::TtFunction;

fn all_kinds() -> Vec<Basis> {
    vec![
        Basis::new(BasisKind::Legendre, -1.5, 2.0, 7).unwrap(),
        Basis::new(BasisKind::Chebyshev, 0.5, 3.0, 6).unwrap(),
        Basis::new(BasisKind::BSpline { degree: 3 }, -2.0, 1.0, 9).unwrap(),
        Basis::new(BasisKind::BSpline { degree: 1 }, 0.0, 1.0, 4).unwrap(),
        Basis::new(BasisKind::Fourier, 0.0, 2.0, 7).unwrap(),
    ]
}

/// Composite Gauss-Legendre quadrature with many panels: a reference independent of the
/// product rules (its error on these smooth piecewise polynomials is far below 1e-13).
fn reference_integral(b: &Basis, f: impl Fn(f64) -> f64) -> f64 {
    reference_panels(b, 64, f)
}

/// 20-point Gauss-Legendre on `per_span` panels per knot span (aligned with the spans).
fn reference_panels(b: &Basis, per_span: usize, f: impl Fn(f64) -> f64) -> f64 {
    let (t, w) = crate::domain::gauss_legendre(20);
    let panels = per_span * b.spans();
    let h = (b.hi() - b.lo()) / panels as f64;
    let mut s = 0.0;
    for p in 0..panels {
        let a = b.lo() + p as f64 * h;
        for (tq, wq) in t.iter().zip(&w) {
            s += 0.5 * h * wq * f(a + 0.5 * h * (tq + 1.0));
        }
    }
    s
}

#[test]
fn integrals_match_quadrature() {
    for b in all_kinds() {
        let ints = b.integrals();
        for (i, &v) in ints.iter().enumerate() {
            let r = reference_integral(&b, |x| b.value(i, x));
            // Each value is O(1/sqrt(L)) to O(1); 64 eps times the panel count bounds the sum.
            assert!((v - r).abs() < 1e-12, "{b:?} i={i}: {v} vs {r}");
        }
    }
}

#[test]
fn mass_matrix_matches_quadrature_and_orthonormal_kinds_are_identity() {
    for b in all_kinds() {
        let n = b.len();
        let m = mass_matrix(&Axis::Basis(b));
        for i in 0..n {
            for j in 0..n {
                let r = reference_integral(&b, |x| b.value(i, x) * b.value(j, x));
                assert!((m[i * n + j] - r).abs() < 1e-12, "{b:?} ({i},{j})");
                if matches!(b.kind(), BasisKind::Legendre | BasisKind::Fourier) {
                    let id = if i == j { 1.0 } else { 0.0 };
                    assert!((m[i * n + j] - id).abs() < 1e-13, "{b:?} ({i},{j})");
                }
            }
        }
    }
}

#[test]
fn derivatives_integrate_back_to_the_functions_and_match_differences() {
    for b in all_kinds() {
        let n = b.len();
        let mut d = vec![0.0; n];
        // Fundamental theorem on [lo, x]: int phi_i' = phi_i(x) - phi_i(lo), by 20-point
        // Gauss-Legendre on panels that refine the knot spans, so the piecewise
        // polynomials are smooth on every panel.
        let panels = 16 * b.spans();
        let (t, w) = crate::domain::gauss_legendre(20);
        for end in [panels / 3, panels / 2 + 1, panels] {
            let x = b.lo() + (b.hi() - b.lo()) * end as f64 / panels as f64;
            let h = (x - b.lo()) / end as f64;
            let mut ints = vec![0.0; n];
            for p in 0..end {
                let a = b.lo() + p as f64 * h;
                for (tq, wq) in t.iter().zip(&w) {
                    b.derivative_into(a + 0.5 * h * (tq + 1.0), &mut d);
                    for (s, v) in ints.iter_mut().zip(&d) {
                        *s += 0.5 * h * wq * v;
                    }
                }
            }
            for (i, s) in ints.iter().enumerate() {
                let want = b.value(i, x) - b.value(i, b.lo());
                assert!((s - want).abs() < 1e-10, "{b:?} i={i} x={x}: {s} vs {want}");
            }
        }
        // Central differences inside a span (step 1e-5: truncation about 1e-10 times the
        // third derivative, rounding about 1e-11).
        for j in 0..7 {
            let x = b.lo() + (b.hi() - b.lo()) * (j as f64 + 0.37) / 7.0;
            b.derivative_into(x, &mut d);
            let e = 1e-5;
            for (i, &di) in d.iter().enumerate() {
                let fd = (b.value(i, x + e) - b.value(i, x - e)) / (2.0 * e);
                assert!(
                    (di - fd).abs() < 1e-6 * (1.0 + di.abs()),
                    "{b:?} i={i} x={x}: {di} vs {fd}"
                );
            }
        }
    }
    // Degree-0 splines are piecewise constant: zero derivative.
    let b0 = Basis::new(BasisKind::BSpline { degree: 0 }, 0.0, 1.0, 3).unwrap();
    let mut d = vec![1.0; 3];
    b0.derivative_into(0.4, &mut d);
    assert_eq!(d, vec![0.0; 3]);
}

#[test]
fn roughness_matrix_matches_quadrature_and_is_diagonal_for_fourier() {
    for b in all_kinds() {
        let n = b.len();
        let s = roughness_matrix(&Axis::Basis(b));
        let deriv = |i: usize, x: f64| {
            let mut d = vec![0.0; n];
            b.derivative_into(x, &mut d);
            d[i]
        };
        for i in 0..n {
            for j in 0..n {
                let r = reference_integral(&b, |x| deriv(i, x) * deriv(j, x));
                let tol = 1e-12 * (1.0 + r.abs());
                assert!((s[i * n + j] - r).abs() < tol, "{b:?} ({i},{j})");
            }
        }
        if b.kind() == BasisKind::Fourier {
            let l = b.hi() - b.lo();
            for i in 0..n {
                for j in 0..n {
                    let m = i.div_ceil(2) as f64;
                    let w = 2.0 * std::f64::consts::PI * m / l;
                    let want = if i == j { w * w } else { 0.0 };
                    assert!(
                        (s[i * n + j] - want).abs() < 1e-11 * (1.0 + want),
                        "({i},{j})"
                    );
                }
            }
        }
    }
    let disc = roughness_matrix(&Axis::discrete(3).unwrap());
    assert_eq!(disc, vec![0.0; 9]);
}

#[test]
fn eval_into_agrees_with_value_and_bsplines_partition_unity() {
    for b in all_kinds() {
        for q in 0..=40 {
            let x = b.lo() + (b.hi() - b.lo()) * q as f64 / 40.0;
            let v = b.eval(x);
            for (i, &vi) in v.iter().enumerate() {
                assert!((vi - b.value(i, x)).abs() < 1e-13 * (1.0 + vi.abs()));
            }
            if let BasisKind::BSpline { .. } = b.kind() {
                let s: f64 = v.iter().sum();
                assert!((s - 1.0).abs() < 1e-14, "{x}: {s}");
                assert!(v.iter().all(|&p| p >= 0.0));
            }
        }
    }
}

#[test]
fn eval_columns_is_eval_into_point_by_point_bit_for_bit() {
    for b in all_kinds() {
        // Inside the interval and past its ends (extrapolation).
        let xs: Vec<f64> = (0..37)
            .map(|q| b.lo() + (b.hi() - b.lo()) * (q as f64 / 30.0 - 0.1))
            .collect();
        let n = b.len();
        let mut cols = vec![f64::NAN; xs.len() * n];
        b.eval_columns(&xs, &mut cols);
        for (s, &x) in xs.iter().enumerate() {
            let v = b.eval(x);
            for i in 0..n {
                assert_eq!(
                    cols[s + xs.len() * i].to_bits(),
                    v[i].to_bits(),
                    "{b:?} at {x}, function {i}"
                );
            }
        }
    }
}

#[test]
fn chebyshev_is_cos_of_acos() {
    let b = Basis::new(BasisKind::Chebyshev, -1.0, 1.0, 9).unwrap();
    for q in 0..=20 {
        let x = -1.0 + q as f64 / 10.0;
        for i in 0..9 {
            let r = (i as f64 * x.clamp(-1.0, 1.0).acos()).cos();
            assert!((b.value(i, x) - r).abs() < 1e-13);
        }
    }
}

/// A random TT on a mixed domain (every basis kind, a nodal and a discrete axis) against
/// the dense sum `sum_I W[I] prod_k phi_k(x_k)[i_k]`.
fn mixed() -> (TtFunction, Vec<Axis>) {
    let mut axes: Vec<Axis> = all_kinds().into_iter().map(Axis::Basis).collect();
    axes.push(Axis::discrete(3).unwrap());
    axes.push(Axis::uniform(0.0, 1.0, 5).unwrap());
    let modes: Vec<usize> = axes.iter().map(Axis::len).collect();
    let tt = TensorTrain::random(&modes, &[2, 3, 2, 3, 2, 2], 7).unwrap();
    (
        TtFunction::new(tt, Domain::new(axes.clone()).unwrap()).unwrap(),
        axes,
    )
}

fn dense_value(f: &TtFunction, axes: &[Axis], x: &[f64]) -> f64 {
    let w: Vec<Vec<f64>> = axes
        .iter()
        .zip(x)
        .enumerate()
        .map(|(k, (a, &v))| match a {
            Axis::Basis(b) => b.eval(v),
            _ => {
                let st = f.domain().stencil(k, v, Interp::Linear).unwrap();
                let mut d = vec![0.0; a.len()];
                for (i, wi) in st.pairs() {
                    d[i] += wi;
                }
                d
            }
        })
        .collect();
    f.tt().integrate(&w).unwrap()
}

#[test]
fn eval_points_matches_dense_contraction_and_single_point_path() {
    let (f, axes) = mixed();
    let mut x = Vec::new();
    for p in 0..300 {
        for (k, a) in axes.iter().enumerate() {
            let (lo, hi) = a.bounds();
            let u = ((p * 7 + k * 13) % 29) as f64 / 28.0;
            x.push(if a.is_discrete() {
                ((p + k) % 3) as f64
            } else {
                lo + u * (hi - lo)
            });
        }
    }
    let v = f.eval_points(&x).unwrap();
    let d = axes.len();
    let r = f.tt().max_rank();
    let (mut a, mut b) = (vec![0.0; r], vec![0.0; r]);
    for (p, xp) in x.chunks_exact(d).enumerate() {
        let dense = dense_value(&f, &axes, xp);
        let tol = 1e-12 * (1.0 + dense.abs());
        assert!((v[p] - dense).abs() < tol, "{p}: {} vs {dense}", v[p]);
        let one = f
            .tt()
            .eval_point_with(f.domain(), xp, Interp::Linear, &mut a, &mut b);
        assert!((one - dense).abs() < tol);
    }
}

#[test]
fn integral_condition_project_and_roundtrip() {
    let (f, axes) = mixed();
    // The integral with int phi_i weights against a product quadrature of the dense value is
    // too costly in 7-D; the identity int F = <W, int phi> is checked per axis instead by
    // integrating out one basis axis and comparing at points.
    let g = f.integrate_axes(&[2]).unwrap();
    let b = match &axes[2] {
        Axis::Basis(b) => *b,
        _ => unreachable!(),
    };
    let y = [0.3, 1.2, 0.0, 1.0, 2.0, 0.25];
    let r = reference_integral(&b, |t| {
        let mut x = y.to_vec();
        x.insert(2, t);
        dense_value(&f, &axes, &x)
    });
    let gv = g.eval_points(&y).unwrap()[0];
    assert!((gv - r).abs() < 1e-11 * (1.0 + r.abs()), "{gv} vs {r}");
    // Conditioning on a basis axis is evaluation.
    let c = f.condition(&[(0, 0.7), (4, 1.5)]).unwrap();
    let full = [0.7, 1.2, -0.5, 0.3, 1.5, 2.0, 0.6];
    let z = [1.2, -0.5, 0.3, 2.0, 0.6];
    let want = dense_value(&f, &axes, &full);
    assert!((c.eval_points(&z).unwrap()[0] - want).abs() < 1e-12 * (1.0 + want.abs()));
    // Projection is exact at its nodes.
    let p = f.projected().unwrap();
    assert!(!p.domain().has_basis());
    // (every projected axis at one of its nodes, the others exact anyway)
    let mut xn: Vec<f64> = (0..5).map(|k| p.domain().nodes(k)[17 + k]).collect();
    xn.extend([2.0, 0.5]);
    let want = dense_value(&f, &axes, &xn);
    assert!((p.eval_points(&xn).unwrap()[0] - want).abs() < 1e-12 * (1.0 + want.abs()));
    // Files keep the basis axes (version 3) and the values.
    let back = TtFunction::from_bytes(&f.to_bytes()).unwrap();
    assert_eq!(back, f);
    assert_eq!(
        u32::from_le_bytes(f.to_bytes()[8..12].try_into().unwrap()),
        3
    );
    assert!(f
        .save(std::env::temp_dir().join("basis-refused.npz"))
        .is_err());
}

/// `int F^2` in closed form against the squared values integrated by quadrature (a
/// rank-2, 2-D model on two different kinds: the double integral is a product rule).
#[test]
fn squared_integral_matches_quadrature() {
    for (a0, a1) in [
        (all_kinds()[1], all_kinds()[2]),
        (all_kinds()[0], all_kinds()[4]),
        (all_kinds()[3], all_kinds()[1]),
    ] {
        let tt = TensorTrain::random(&[a0.len(), a1.len()], &[2], 3).unwrap();
        let dom = Domain::new(vec![Axis::Basis(a0), Axis::Basis(a1)]).unwrap();
        let f = TtFunction::new(tt, dom).unwrap();
        let z = f.squared_integral().unwrap();
        // 4 panels per span with 20 points: exact for the polynomial kinds and the spline
        // pieces, and for trigonometric products of frequency <= 6 far below 1e-13.
        let q = reference_panels(&a0, 4, |x| {
            reference_panels(&a1, 4, |y| f.eval_points(&[x, y]).unwrap()[0].powi(2))
        });
        assert!((z - q).abs() < 1e-11 * q, "{z} vs {q}");
    }
}

#[test]
fn bad_bases_are_refused() {
    assert!(Basis::new(BasisKind::Legendre, 1.0, 1.0, 3).is_err());
    assert!(Basis::new(BasisKind::Legendre, 0.0, f64::NAN, 3).is_err());
    assert!(Basis::new(BasisKind::Fourier, 0.0, 1.0, 0).is_err());
    assert!(Basis::new(BasisKind::BSpline { degree: 3 }, 0.0, 1.0, 3).is_err());
    assert!(Basis::new(BasisKind::BSpline { degree: 9 }, 0.0, 1.0, 30).is_err());
    let f = mixed().0;
    assert!(f.eval_points(&[9.0, 1.0, 0.0, 0.5, 1.0, 0.0, 0.5]).is_err());
}
