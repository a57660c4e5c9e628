//! Dense symmetric positive definite helpers of the variational Bayesian mixture
//! (row-major `d x d` matrices; `d` is a point's dimension, small).

pub(super) fn weighted_mean(
    points: &[f64],
    d: usize,
    w: impl Fn(usize) -> f64,
    total: f64,
) -> Vec<f64> {
    let mut mu = vec![0.0; d];
    for (i, x) in points.chunks_exact(d).enumerate() {
        let wi = w(i);
        if wi != 0.0 {
            mu.iter_mut().zip(x).for_each(|(m, v)| *m += wi * v);
        }
    }
    mu.iter_mut().for_each(|v| *v /= total);
    mu
}

/// `sum_i w_i (x_i - mu)(x_i - mu)^T`, row-major and exactly symmetric.
pub(super) fn scatter(points: &[f64], d: usize, mu: &[f64], w: impl Fn(usize) -> f64) -> Vec<f64> {
    let mut s = vec![0.0; d * d];
    let mut dx = vec![0.0; d];
    for (i, x) in points.chunks_exact(d).enumerate() {
        let wi = w(i);
        if wi == 0.0 {
            continue;
        }
        for a in 0..d {
            dx[a] = x[a] - mu[a];
        }
        for a in 0..d {
            let da = wi * dx[a];
            for b in 0..=a {
                s[a * d + b] += da * dx[b];
            }
        }
    }
    symmetrize(&mut s, d);
    s
}

/// Copy the lower triangle onto the upper one.
pub(super) fn symmetrize(m: &mut [f64], d: usize) {
    for a in 0..d {
        for b in 0..a {
            m[b * d + a] = m[a * d + b];
        }
    }
}

/// Lower Cholesky factor of a symmetric positive definite row-major matrix.
pub(super) fn cholesky(a: &[f64], d: usize) -> std::result::Result<Vec<f64>, String> {
    let mut l = vec![0.0; d * d];
    let scale = (0..d).map(|i| a[i * d + i].abs()).fold(0.0, f64::max);
    for j in 0..d {
        let mut s = a[j * d + j];
        for p in 0..j {
            s -= l[j * d + p] * l[j * d + p];
        }
        // NaN fails the finiteness test; a pivot at rounding level means singular.
        if !s.is_finite() || s <= d as f64 * f64::EPSILON * scale {
            return Err(format!(
                "not positive definite (pivot {j} is {s:e}, largest diagonal {scale:e})"
            ));
        }
        let ljj = s.sqrt();
        l[j * d + j] = ljj;
        for i in j + 1..d {
            let mut s = a[i * d + j];
            for p in 0..j {
                s -= l[i * d + p] * l[j * d + p];
            }
            l[i * d + j] = s / ljj;
        }
    }
    Ok(l)
}

/// `ln |A|` from the Cholesky factor of `A`.
pub(super) fn ln_det_chol(l: &[f64], d: usize) -> f64 {
    2.0 * (0..d).map(|i| l[i * d + i].ln()).sum::<f64>()
}

/// `A^-1 = L^-T L^-1` from the lower Cholesky factor `L` of `A`.
pub(super) fn spd_inverse(l: &[f64], d: usize) -> Vec<f64> {
    // Columns of L^-1 by forward substitution, then the product.
    let mut linv = vec![0.0; d * d];
    for j in 0..d {
        for i in j..d {
            let mut v = if i == j { 1.0 } else { 0.0 };
            for p in j..i {
                v -= l[i * d + p] * linv[p * d + j];
            }
            linv[i * d + j] = v / l[i * d + i];
        }
    }
    let mut inv = vec![0.0; d * d];
    for a in 0..d {
        for b in 0..=a {
            let v: f64 = (a..d).map(|p| linv[p * d + a] * linv[p * d + b]).sum();
            inv[a * d + b] = v;
            inv[b * d + a] = v;
        }
    }
    inv
}

/// `tr(A B)` of two symmetric row-major matrices.
pub(super) fn trace_product(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `v^T A v`.
pub(super) fn quad_form(a: &[f64], v: &[f64], d: usize) -> f64 {
    (0..d)
        .map(|i| v[i] * (0..d).map(|j| a[i * d + j] * v[j]).sum::<f64>())
        .sum()
}
