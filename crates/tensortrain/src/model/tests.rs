use super::*;
use crate::sample::{DensityKind, SampleParams};
use crate::ttgo::search::SearchParams;

/// `f(x) = (1 + x0) (2 + x1^2) (3 - x2)`: rank 1 on any grid, with an exact integral.
fn product() -> TtFunction {
    let dom = Domain::new(vec![
        Axis::uniform(-1.0, 1.0, 21).unwrap(),
        Axis::gauss_legendre(0.0, 2.0, 12).unwrap(),
        Axis::uniform(0.0, 1.0, 11).unwrap(),
    ])
    .unwrap();
    let vecs: Vec<Vec<f64>> = vec![
        dom.nodes(0).iter().map(|x| 1.0 + x).collect(),
        dom.nodes(1).iter().map(|x| 2.0 + x * x).collect(),
        dom.nodes(2).iter().map(|x| 3.0 - x).collect(),
    ];
    TtFunction::new(TensorTrain::rank1(&vecs).unwrap(), dom).unwrap()
}

fn exact(x: &[f64]) -> f64 {
    (1.0 + x[0]) * (2.0 + x[1] * x[1]) * (3.0 - x[2])
}

#[test]
fn parts_must_agree_and_be_finite() {
    let f = product();
    let wrong = Domain::uniform(3, 0.0, 1.0, 5).unwrap();
    assert!(matches!(
        TtFunction::new(f.tt().clone(), wrong),
        Err(Error::Shape(_))
    ));
    let mut data = f.tt().data().to_vec();
    data[3] = f64::NAN;
    let bad = TensorTrain::from_parts(f.modes().to_vec(), f.ranks().to_vec(), data).unwrap();
    let e = TtFunction::new(bad, f.domain().clone()).unwrap_err();
    assert!(e.to_string().contains("not finite"), "{e}");
    assert!(f.clone().set_meta("tt.interp", "cubic").is_err());
    assert!(f.clone().set_meta("", "x").is_err());
}

#[test]
fn evaluation_is_exact_where_the_interpolation_is() {
    // Linear in x0 and x2: linear interpolation is exact there; x1 on its nodes.
    let f = product();
    let n1 = f.domain().nodes(1).to_vec();
    let mut x = Vec::new();
    for (t, &y) in n1.iter().enumerate() {
        x.extend_from_slice(&[-0.93 + 0.1 * t as f64, y, 0.37]);
    }
    let v = f.eval_points(&x).unwrap();
    for (row, got) in x.chunks(3).zip(&v) {
        let want = exact(row);
        assert!((got - want).abs() <= 1e-13 * want.abs(), "{got} vs {want}");
    }
    // The BatchFn view gives the same bytes.
    let mut out = vec![0.0; v.len()];
    BatchFn::eval_points(&f, &x, &mut out).unwrap();
    assert_eq!(out, v);
    // NaN and out-of-domain points are named as such.
    let e = f.eval_points(&[0.0, f64::NAN, 0.5]).unwrap_err();
    assert!(
        matches!(e, Error::OutOfDomain(_)) && e.to_string().contains("NaN"),
        "{e}"
    );
    let e = f.eval_points(&[0.0, 1.0, 1.5]).unwrap_err();
    assert!(
        matches!(e, Error::OutOfDomain(_)) && e.to_string().contains("axis 2"),
        "{e}"
    );
}

#[test]
fn integral_matches_the_analytic_value() {
    // int_{-1}^{1} (1 + x) = 2; int_0^2 (2 + x^2) = 4 + 8/3 (Gauss-Legendre: exact);
    // int_0^1 (3 - x) = 2.5 (trapezoid exact for linear).
    let f = product();
    let want = 2.0 * (4.0 + 8.0 / 3.0) * 2.5;
    assert!((f.integral().unwrap() - want).abs() < 1e-12 * want);
    let g = f.integrate_axes(&[0, 2]).unwrap();
    assert_eq!(g.ndim(), 1);
    let y = g.domain().nodes(0).to_vec();
    for (i, &yi) in y.iter().enumerate() {
        let want = 2.0 * (2.0 + yi * yi) * 2.5;
        assert!((g.eval_idx(&[i]).unwrap()[0] - want).abs() < 1e-12 * want);
    }
}

#[test]
fn conditioning_any_subset_agrees_with_evaluation() {
    let f = product().with_interp(Interp::Cubic);
    let c = f.condition(&[(2, 0.45), (0, -0.2)]).unwrap();
    assert_eq!(c.ndim(), 1);
    assert_eq!(c.interp(), Interp::Cubic);
    for &y in &[0.3, 1.1, 1.9] {
        let a = c.eval_points(&[y]).unwrap()[0];
        let b = f.eval_points(&[-0.2, y, 0.45]).unwrap()[0];
        assert!((a - b).abs() < 1e-13 * b.abs(), "{a} vs {b}");
    }
    let ci = f.condition_idx(&[(1, 3)]).unwrap();
    assert_eq!(ci.modes(), &[21, 11]);
    assert_eq!(ci.eval_idx(&[4, 7]).unwrap()[0], f.tt().eval(&[4, 3, 7]));
    let batch = f.condition_batch(&[0], &[-0.2, 0.5]).unwrap();
    assert_eq!(batch.rows(), 2);
    assert!(f.condition(&[(0, 2.0)]).is_err());
}

#[test]
fn right_orthogonal_form_is_kept_only_by_leading_conditioning() {
    let mut f = product();
    assert!(!f.is_right_orthogonal());
    let before = f.eval_points(&[0.5, 1.0, 0.5]).unwrap()[0];
    f.orthogonalize_right();
    assert!(f.is_right_orthogonal());
    assert!(f.tt().is_right_orthogonal(1, 1e-12));
    let after = f.eval_points(&[0.5, 1.0, 0.5]).unwrap()[0];
    assert!((before - after).abs() < 1e-13 * before.abs());
    assert!(f.condition(&[(0, 0.1)]).unwrap().is_right_orthogonal());
    assert!(f
        .condition(&[(1, 0.7), (0, 0.1)])
        .unwrap()
        .is_right_orthogonal());
    assert!(!f.condition(&[(1, 0.7)]).unwrap().is_right_orthogonal());
    let g = f.clone().with_tt(f.tt().scale(2.0)).unwrap();
    assert!(!g.is_right_orthogonal());
    // The squared distribution of the orthogonal form equals the one computed from scratch.
    let p = SampleParams::default().seed(3);
    let a = f.sample_idx(500, DensityKind::Squared, &p).unwrap();
    let b = product().sample_idx(500, DensityKind::Squared, &p).unwrap();
    assert_eq!(a, b);
}

#[test]
fn search_finds_the_known_extrema() {
    // Largest at x0 = 1, x1 = the last GL node, x2 = 0; smallest at x0 = -1 (zero).
    let f = product();
    let best = f.argmax_abs(&SearchParams::default()).unwrap();
    assert_eq!(best.idx, vec![20, 11, 0]);
    assert_eq!(best.x, f.point(&best.idx));
    assert_eq!(best.value, f.tt().eval(&best.idx));
    let r = f.extrema(&SearchParams::default()).unwrap();
    assert_eq!(r.max.idx, best.idx);
    assert_eq!(r.min.idx[0], 0);
    assert!(r.min.value.abs() < 1e-12);
    let top = f.top_k(&SearchParams::default().top_k(3)).unwrap();
    assert_eq!(top.len(), 3);
    assert!(top.windows(2).all(|w| w[0].value.abs() >= w[1].value.abs()));
}

#[test]
fn samples_are_points_of_the_domain_and_sizes_are_checked() {
    let f = product();
    let x = f
        .sample(200, DensityKind::Linear, &SampleParams::default().seed(1))
        .unwrap();
    assert_eq!(x.len(), 600);
    assert!(f.domain().check_point(&x[..3]).is_ok());
    let e = f
        .sample(
            usize::MAX / 2,
            DensityKind::Squared,
            &SampleParams::default(),
        )
        .unwrap_err();
    assert!(
        matches!(e, Error::TooLarge(_)) && e.to_string().contains("`count`"),
        "{e}"
    );
}

#[test]
fn files_keep_everything_and_load_tells_formats_apart() {
    let f = product()
        .with_interp(Interp::Cubic)
        .with_meta("function", "product")
        .unwrap();
    let back = TtFunction::from_bytes(&f.to_bytes()).unwrap();
    assert_eq!(back, f);
    assert_eq!(back.interp(), Interp::Cubic);
    assert_eq!(back.meta("function"), Some("product"));
    assert!(back.metadata().keys().all(|k| !k.starts_with("tt.")));
    let dir = std::env::temp_dir().join(format!("ttfunction-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (ttm, npz) = (dir.join("f.ttm"), dir.join("f.npz"));
    f.save(&ttm).unwrap();
    f.save(&npz).unwrap();
    assert_eq!(TtFunction::load(&ttm).unwrap(), f);
    let from_npz = TtFunction::load(&npz).unwrap();
    assert_eq!(from_npz.tt(), f.tt());
    assert_eq!(from_npz.domain(), f.domain());
    std::fs::write(dir.join("junk.ttm"), b"hello").unwrap();
    assert!(matches!(
        TtFunction::load(dir.join("junk.ttm")),
        Err(Error::Format(_))
    ));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_function_is_the_black_box_of_another_cross() {
    // Cross of g(x) = f(x)^2 through f's BatchFn: rank 1 again, exact on the nodes.
    let f = product();
    let sq = crate::func::FnBatch::new(3, |x: &[f64], out: &mut [f64]| {
        BatchFn::eval_points(&f, x, out)?;
        out.iter_mut().for_each(|v| *v *= *v);
        Ok(())
    });
    let (g, rep) = TtFunction::cross(
        &sq,
        f.domain().clone(),
        &crate::cross::CrossParams::default(),
    )
    .unwrap();
    assert!(rep.validation_error < 1e-10, "{rep}");
    let idx = [7, 5, 3];
    let want = f.tt().eval(&idx).powi(2);
    assert!((g.eval_idx(&idx).unwrap()[0] - want).abs() < 1e-10 * want);
}
