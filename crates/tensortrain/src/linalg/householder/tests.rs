//! Blocked Householder QR against its defining identities on shapes that cross the panel width.

use super::*;
use faer::Mat;
use rand::{Rng, SeedableRng};

/// Backward-stable Householder QR: `||A - Q R||_max` and `||Q^T Q - I||_max` are
/// `O(m eps)` times `||A||`; 32 covers the blocking and the checks' own accumulation.
fn tol(m: usize, scale: f64) -> f64 {
    32.0 * m as f64 * f64::EPSILON * scale
}

fn random(m: usize, c: usize, seed: u64) -> Vec<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..m * c).map(|_| rng.random_range(-1.0..1.0)).collect()
}

/// Factor `a`, rebuild `Q` (thin) by applying it to `[I; 0]`, check `Q R = A`, `Q^T Q = I`.
fn check(a: &[f64], m: usize, c: usize) {
    let mut qr = Qr::default();
    qr.input(m, c).copy_from_slice(a);
    qr.factor();
    let k = qr.k();
    let mut r = Mat::<f64>::zeros(k, c);
    qr.r_into(r.as_mut());
    let mut q = Mat::<f64>::zeros(m, k);
    for j in 0..k {
        q[(j, j)] = 1.0;
    }
    qr.apply_q(q.as_mut());
    let scale = a
        .iter()
        .fold(0.0f64, |s, x| s.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    let am = MatRef::from_column_major_slice(a, m, c);
    let back = &q * &r;
    let err = (0..c)
        .flat_map(|j| (0..m).map(move |i| (i, j)))
        .fold(0.0f64, |e, (i, j)| e.max((back[(i, j)] - am[(i, j)]).abs()));
    assert!(
        err <= tol(m, scale) * c as f64,
        "{m}x{c}: ||QR - A|| = {err:e}"
    );
    let g = q.transpose() * &q;
    for j in 0..k {
        for i in 0..k {
            let want = if i == j { 1.0 } else { 0.0 };
            assert!(
                (g[(i, j)] - want).abs() <= tol(m, 1.0),
                "{m}x{c}: Q^T Q at ({i},{j})"
            );
        }
        for i in j + 1..k {
            assert_eq!(r[(i, j)], 0.0);
        }
    }
}

#[test]
fn qr_reconstructs_and_is_orthogonal() {
    let shapes = [
        (1, 1),
        (5, 1),
        (1, 5),
        (7, 3),
        (3, 7),
        (16, 16),
        (40, 17),
        (17, 40),
        (100, 33),
        (300, 48),
        (64, 64),
    ];
    for (s, &(m, c)) in shapes.iter().enumerate() {
        check(&random(m, c, s as u64), m, c);
    }
}

#[test]
fn qr_of_rank_deficient_and_zero_columns() {
    // Exact rank 2 in 40 x 20 (columns repeat), plus zero columns: reflectors for the
    // vanished columns must be identities, Q must stay orthogonal.
    let (m, c) = (40, 20);
    let base = random(m, 2, 7);
    let mut a = vec![0.0; m * c];
    for j in 0..c {
        if j % 5 == 4 {
            continue;
        }
        for i in 0..m {
            a[i + m * j] = base[i + m * (j % 2)] * (1.0 + j as f64);
        }
    }
    check(&a, m, c);
    check(&vec![0.0; m * c], m, c);
}

#[test]
fn qr_of_tiny_and_huge_entries() {
    // Norms below the plain sum-of-squares range and above sqrt(f64::MAX).
    let (m, c) = (50, 20);
    for scale in [1e-170, 1e-300, 1e160] {
        let a: Vec<f64> = random(m, c, 3).iter().map(|x| x * scale).collect();
        check(&a, m, c);
    }
}

#[test]
fn transpose_matches_definition() {
    for (rows, cols) in [(1, 1), (3, 70), (70, 3), (33, 65)] {
        let src = random(rows, cols, 1);
        let mut dst = vec![0.0; rows * cols];
        transpose_into(&src, rows, cols, &mut dst);
        for j in 0..cols {
            for i in 0..rows {
                assert_eq!(dst[j + cols * i], src[i + rows * j]);
            }
        }
    }
}
