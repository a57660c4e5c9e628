use super::*;
use faer::Mat;

fn rand_mat(m: usize, n: usize, seed: u64) -> Mat<f64> {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    Mat::from_fn(m, n, |_, _| {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    })
}

fn max_abs_diff(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> f64 {
    let mut m = 0.0f64;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            m = m.max((a[(i, j)] - b[(i, j)]).abs());
        }
    }
    m
}

#[test]
fn qr_reconstructs() {
    for &(m, n) in &[(7, 3), (3, 7), (5, 5), (1, 4)] {
        let a = rand_mat(m, n, (m * 10 + n) as u64);
        let (q, r) = qr_thin(a.as_ref());
        let tol = 32.0 * f64::EPSILON * (m.max(n) as f64);
        assert!(max_abs_diff((&q * &r).as_ref(), a.as_ref()) < tol);
    }
}

#[test]
fn svd_and_fallbacks_reconstruct() {
    let a = rand_mat(9, 4, 3);
    let tol = 64.0 * f64::EPSILON * 9.0;
    for svd in [
        svd_thin(a.as_ref()).unwrap(),
        svd_via_qr(a.as_ref()).unwrap(),
        svd_via_qr(a.transpose())
            .map(|s| Svd {
                u: s.v,
                s: s.s,
                v: s.u,
            })
            .unwrap(),
    ] {
        let us = Mat::from_fn(9, 4, |i, j| svd.u[(i, j)] * svd.s[j]);
        assert!(max_abs_diff((&us * svd.v.transpose()).as_ref(), a.as_ref()) < tol);
        assert!(svd.s.windows(2).all(|w| w[0] >= w[1]));
    }
    let g = svd_via_gram(a.as_ref()).unwrap();
    let us = Mat::from_fn(9, 4, |i, j| g.u[(i, j)] * g.s[j]);
    assert!(max_abs_diff((&us * g.v.transpose()).as_ref(), a.as_ref()) < 1e-10);
}

#[test]
fn svd_rejects_nan() {
    let mut a = rand_mat(3, 3, 1);
    a[(1, 2)] = f64::NAN;
    assert!(matches!(svd_thin(a.as_ref()), Err(Error::Linalg(_))));
}

#[test]
fn truncation_rule() {
    let s = [4.0, 2.0, 1.0, 0.5];
    assert_eq!(truncation_rank(&s, 0.0, 10), 4);
    assert_eq!(truncation_rank(&s, 0.5, 10), 3);
    // sqrt(1 + 0.25) = 1.118
    assert_eq!(truncation_rank(&s, 1.12, 10), 2);
    assert_eq!(truncation_rank(&s, 1.11, 10), 3);
    assert_eq!(truncation_rank(&s, 100.0, 10), 1);
    assert_eq!(truncation_rank(&s, 0.0, 2), 2);
    assert_eq!(truncation_rank(&[], 0.0, 2), 0);
}
