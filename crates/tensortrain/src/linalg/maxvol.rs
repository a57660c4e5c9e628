//! maxvol and rectangular maxvol (Goreinov, Oseledets, Savostyanov, Tyrtyshnikov, Zamarashkin
//! 2010; Mikhalev and Oseledets 2018), the pivot selection of TT-cross (thesis 2.1.2).
//!
//! For a tall `n x r` matrix `A` of full column rank, [`maxvol`] returns `r` rows `I` such
//! that the submatrix `A[I, :]` has locally maximal volume `|det A[I, :]|`: every coefficient
//! of `B = A A[I, :]^{-1}` is at most `1 + tol` in modulus (swapping any row in would grow the
//! volume by at most that factor). The start is the row order of Gaussian elimination with
//! partial pivoting; each iteration swaps in the largest coefficient `B[i, j]` and updates `B`
//! by a rank-1 formula (`O(n r)` per swap).
//!
//! [`rect_maxvol`] then adds rows greedily, each time the row of `C = A A[I, :]^+` with the
//! largest Euclidean norm, with the rank-1 update of Mikhalev and Oseledets.
//!
//! Matrices here are small dense column-major buffers; faer is not needed.

use crate::error::{Error, Result};
use faer::{Mat, MatRef};

/// Default stopping tolerance: stop when no coefficient exceeds `1 + tol` in modulus.
pub const DEFAULT_MAXVOL_TOL: f64 = 1.05 - 1.0;

/// Default iteration cap of [`maxvol`] (swaps; each is `O(n r)`).
pub const DEFAULT_MAXVOL_ITERS: usize = 100;

/// Parameters of [`maxvol`] / [`rect_maxvol`].
#[derive(Clone, Debug)]
pub struct MaxvolParams {
    /// Stop when every coefficient is at most `1 + tol` in modulus (`tol >= 0`).
    pub tol: f64,
    /// Iteration cap.
    pub max_iters: usize,
}

impl Default for MaxvolParams {
    fn default() -> Self {
        MaxvolParams {
            tol: DEFAULT_MAXVOL_TOL,
            max_iters: DEFAULT_MAXVOL_ITERS,
        }
    }
}

/// Rows of a tall `n x r` matrix spanning a submatrix of (locally) maximal volume.
///
/// On return (unless `max_iters` swaps were exhausted first) every entry of
/// `A A[I, :]^{-1}` is at most `1 + tol` in modulus. Rows are returned in the column order
/// of the submatrix (row `I[j]` is the pivot of column `j`).
///
/// # Errors
/// [`Error::InvalidParam`] if `r == 0`, `n < r` or `tol` is negative or not finite;
/// [`Error::Linalg`] if `A` holds non-finite entries or is numerically rank-deficient.
pub fn maxvol(a: MatRef<'_, f64>, params: &MaxvolParams) -> Result<Vec<usize>> {
    maxvol_coeffs(a, params).map(|(rows, _)| rows)
}

/// [`maxvol`] returning also the coefficients `B = A A[I, :]^{-1}` (`n x r`, with
/// `B[I, :] = identity`): the interpolation matrix that cross approximation needs.
///
/// # Errors
/// As [`maxvol`].
pub fn maxvol_coeffs(a: MatRef<'_, f64>, params: &MaxvolParams) -> Result<(Vec<usize>, Mat<f64>)> {
    let (n, r) = (a.nrows(), a.ncols());
    check_input(a, params)?;
    let mut rows = lu_rows(a)?;
    let mut b = coefficients(a, &rows)?;
    let lim = 1.0 + params.tol;
    let mut bi = vec![0.0; r];
    let mut bj = vec![0.0; n];
    for _ in 0..params.max_iters {
        let (mut ib, mut jb, mut vb) = (0, 0, 0.0f64);
        for j in 0..r {
            let col = b.col(j);
            for i in 0..n {
                let v = col[i].abs();
                if v > vb {
                    (ib, jb, vb) = (i, j, v);
                }
            }
        }
        if vb <= lim {
            break;
        }
        // Swap row ib in for pivot jb; B <- B - (B[:, jb]) (B[ib, :] - e_jb) / B[ib, jb].
        let piv = b[(ib, jb)];
        for (j, v) in bi.iter_mut().enumerate() {
            *v = b[(ib, j)] / piv;
        }
        bi[jb] -= 1.0 / piv;
        for (i, v) in bj.iter_mut().enumerate() {
            *v = b[(i, jb)];
        }
        for (j, &s) in bi.iter().enumerate() {
            if s != 0.0 {
                let col = b.col_mut(j);
                for (c, &x) in col.iter_mut().zip(&bj) {
                    *c -= x * s;
                }
            }
        }
        rows[jb] = ib;
    }
    // The rank-1 updates accumulate rounding; a fresh solve restores B[I, :] = identity.
    let b = coefficients(a, &rows)?;
    Ok((rows, b))
}

/// Rectangular maxvol: between `r` and `k` rows (`r <= k <= n`).
///
/// Starts from the [`maxvol`] rows and adds rows greedily, each time the row with the largest
/// Euclidean norm in the coefficient matrix `C = A A[I, :]^+` (`n x r`). It stops at `k` rows,
/// or earlier once every row of `C` has norm at most `1 + tol`. Guarantees on return: all rows
/// of `C` have norm at most `sqrt(r) (1 + tol)` (adding rows never grows a row norm), and
/// either `k` rows were chosen or all row norms are at most `1 + tol`.
///
/// # Errors
/// As [`maxvol`], and [`Error::InvalidParam`] if `k < r` or `k > n`.
pub fn rect_maxvol(a: MatRef<'_, f64>, k: usize, params: &MaxvolParams) -> Result<Vec<usize>> {
    let (n, r) = (a.nrows(), a.ncols());
    check_input(a, params)?;
    if k < r || k > n {
        return Err(Error::param(
            "k",
            format!("must satisfy ncols = {r} <= k <= nrows = {n}, got {k}"),
        ));
    }
    let (mut rows, b) = maxvol_coeffs(a, params)?;
    // Row-major copy of C for cheap row access.
    let mut c: Vec<f64> = (0..n)
        .flat_map(|i| (0..r).map(move |j| (i, j)))
        .map(|(i, j)| b[(i, j)])
        .collect();
    let mut norms: Vec<f64> = c
        .chunks_exact(r)
        .map(|row| row.iter().map(|v| v * v).sum())
        .collect();
    let mut chosen = vec![false; n];
    for &i in &rows {
        chosen[i] = true;
    }
    let lim = (1.0 + params.tol) * (1.0 + params.tol);
    let mut ci = vec![0.0; r];
    let mut proj = vec![0.0; n];
    while rows.len() < k {
        let (mut ib, mut vb) = (usize::MAX, -1.0f64);
        for (i, &v) in norms.iter().enumerate() {
            if !chosen[i] && v > vb {
                (ib, vb) = (i, v);
            }
        }
        if ib == usize::MAX || vb <= lim {
            break;
        }
        // Adding row c_i: C <- C - (C c_i^T) c_i / (1 + |c_i|^2), norms updated alike.
        ci.copy_from_slice(&c[ib * r..(ib + 1) * r]);
        let den = 1.0 + vb;
        for (p, row) in proj.iter_mut().zip(c.chunks_exact(r)) {
            *p = row.iter().zip(&ci).map(|(x, y)| x * y).sum();
        }
        for ((row, &p), nm) in c.chunks_exact_mut(r).zip(&proj).zip(norms.iter_mut()) {
            let s = p / den;
            for (x, &y) in row.iter_mut().zip(&ci) {
                *x -= s * y;
            }
            *nm = (*nm - p * p / den).max(0.0);
        }
        chosen[ib] = true;
        rows.push(ib);
    }
    Ok(rows)
}

fn check_input(a: MatRef<'_, f64>, params: &MaxvolParams) -> Result<()> {
    let (n, r) = (a.nrows(), a.ncols());
    if r == 0 {
        return Err(Error::param("ncols", "maxvol needs at least one column"));
    }
    if n < r {
        return Err(Error::param(
            "nrows",
            format!("maxvol needs a tall matrix (nrows >= ncols = {r}), got {n} rows"),
        ));
    }
    if !(params.tol >= 0.0 && params.tol.is_finite()) {
        return Err(Error::param(
            "tol",
            format!("must be finite and >= 0, got {}", params.tol),
        ));
    }
    for j in 0..r {
        if let Some(i) = (0..n).find(|&i| !a[(i, j)].is_finite()) {
            return Err(Error::Linalg(format!(
                "maxvol input holds a non-finite entry at ({i}, {j})"
            )));
        }
    }
    Ok(())
}

/// Pivot rows of Gaussian elimination with partial pivoting on the columns of `A`.
fn lu_rows(a: MatRef<'_, f64>) -> Result<Vec<usize>> {
    let (n, r) = (a.nrows(), a.ncols());
    let mut w = a.to_owned();
    let scale = (0..r)
        .flat_map(|j| (0..n).map(move |i| (i, j)))
        .fold(0.0f64, |m, (i, j)| m.max(w[(i, j)].abs()));
    // A pivot below this is zero up to the rounding of the elimination.
    let tiny = scale * f64::EPSILON * (n.max(r) as f64) * 4.0;
    let mut perm: Vec<usize> = (0..n).collect();
    for j in 0..r {
        let (mut p, mut vp) = (j, -1.0f64);
        for i in j..n {
            let v = w[(perm[i], j)].abs();
            if v > vp {
                (p, vp) = (i, v);
            }
        }
        if scale == 0.0 || vp <= tiny {
            return Err(Error::Linalg(format!(
                "maxvol input ({n} x {r}) is numerically rank-deficient: column {j} has no \
                 pivot above {tiny:e}; reduce the rank or check the data"
            )));
        }
        perm.swap(j, p);
        let pr = perm[j];
        let pv = w[(pr, j)];
        for &i in &perm[j + 1..] {
            let l = w[(i, j)] / pv;
            if l != 0.0 {
                for c in j + 1..r {
                    let t = w[(pr, c)];
                    w[(i, c)] -= l * t;
                }
            }
        }
    }
    perm.truncate(r);
    Ok(perm)
}

/// `A A[rows, :]^{-1}` by an LU solve of the small square system `A[rows, :]^T X^T = A^T`.
fn coefficients(a: MatRef<'_, f64>, rows: &[usize]) -> Result<Mat<f64>> {
    let (n, r) = (a.nrows(), a.ncols());
    let sub = Mat::from_fn(r, r, |i, j| a[(rows[i], j)]);
    let lu = SmallLu::new(sub.transpose())?;
    let mut out = Mat::zeros(n, r);
    let mut rhs = vec![0.0; r];
    for i in 0..n {
        for (j, v) in rhs.iter_mut().enumerate() {
            *v = a[(i, j)];
        }
        lu.solve_in_place(&mut rhs);
        for (j, &v) in rhs.iter().enumerate() {
            out[(i, j)] = v;
        }
    }
    Ok(out)
}

/// LU with partial pivoting of a small square matrix (row-major `L\U` in one buffer).
pub(crate) struct SmallLu {
    r: usize,
    lu: Vec<f64>,
    perm: Vec<usize>,
}

impl SmallLu {
    /// Factor `m` (square).
    ///
    /// # Errors
    /// [`Error::Linalg`] if `m` is numerically singular.
    pub(crate) fn new(m: MatRef<'_, f64>) -> Result<Self> {
        let r = m.nrows();
        let mut lu: Vec<f64> = (0..r * r).map(|t| m[(t / r, t % r)]).collect();
        let mut perm: Vec<usize> = (0..r).collect();
        let scale = lu.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let tiny = scale * f64::EPSILON * (r as f64);
        for j in 0..r {
            let p = (j..r)
                .max_by(|&x, &y| lu[x * r + j].abs().total_cmp(&lu[y * r + j].abs()))
                .unwrap_or(j);
            if scale == 0.0 || lu[p * r + j].abs() <= tiny {
                return Err(Error::Linalg(format!(
                    "a {r} x {r} pivot submatrix is numerically singular (column {j})"
                )));
            }
            if p != j {
                for c in 0..r {
                    lu.swap(p * r + c, j * r + c);
                }
                perm.swap(p, j);
            }
            let pv = lu[j * r + j];
            for i in j + 1..r {
                let l = lu[i * r + j] / pv;
                lu[i * r + j] = l;
                if l != 0.0 {
                    for c in j + 1..r {
                        lu[i * r + c] -= l * lu[j * r + c];
                    }
                }
            }
        }
        Ok(SmallLu { r, lu, perm })
    }

    /// Overwrite `x` (length `r`) with `M^{-1} x`.
    pub(crate) fn solve_in_place(&self, x: &mut [f64]) {
        let r = self.r;
        let mut y: Vec<f64> = self.perm.iter().map(|&p| x[p]).collect();
        for i in 0..r {
            let s: f64 = (0..i).map(|c| self.lu[i * r + c] * y[c]).sum();
            y[i] -= s;
        }
        for i in (0..r).rev() {
            let s: f64 = (i + 1..r).map(|c| self.lu[i * r + c] * y[c]).sum();
            y[i] = (y[i] - s) / self.lu[i * r + i];
        }
        x.copy_from_slice(&y);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn rand_mat(n: usize, r: usize, seed: u64) -> Mat<f64> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        Mat::from_fn(n, r, |_, _| rng.random::<f64>() - 0.5)
    }

    #[test]
    fn maxvol_coefficients_bounded_on_random_tall() {
        let p = MaxvolParams::default();
        for (s, &(n, r)) in [(50, 5), (200, 17), (33, 1), (64, 30), (10, 10)]
            .iter()
            .enumerate()
        {
            let a = rand_mat(n, r, s as u64);
            let (rows, b) = maxvol_coeffs(a.as_ref(), &p).unwrap();
            assert_eq!(rows.len(), r);
            let mut sorted = rows.clone();
            sorted.sort();
            sorted.dedup();
            assert_eq!(sorted.len(), r, "distinct rows");
            // The fresh solve is backward stable: rounding of order eps * r * cond.
            let slack = 1e3 * f64::EPSILON * r as f64;
            let bmax = (0..r)
                .flat_map(|j| (0..n).map(move |i| (i, j)))
                .fold(0.0f64, |m, (i, j)| m.max(b[(i, j)].abs()));
            assert!(
                bmax <= 1.0 + p.tol + slack,
                "n={n} r={r}: max coefficient {bmax}"
            );
            for (j, &i) in rows.iter().enumerate() {
                for c in 0..r {
                    let want = if c == j { 1.0 } else { 0.0 };
                    assert!((b[(i, c)] - want).abs() < slack);
                }
            }
        }
    }

    #[test]
    fn maxvol_finds_planted_identity() {
        // Rows 3..6 hold 10 * I, all others are small: the max-volume rows are planted.
        let mut a = rand_mat(40, 3, 7);
        for j in 0..3 {
            for c in 0..3 {
                a[(3 + j, c)] = if c == j { 10.0 } else { 0.0 };
            }
        }
        let mut rows = maxvol(a.as_ref(), &MaxvolParams::default()).unwrap();
        rows.sort();
        assert_eq!(rows, vec![3, 4, 5]);
    }

    #[test]
    fn maxvol_degenerate_inputs_are_errors() {
        let p = MaxvolParams::default();
        let a = rand_mat(3, 5, 1);
        assert!(matches!(
            maxvol(a.as_ref(), &p),
            Err(Error::InvalidParam { name: "nrows", .. })
        ));
        let z = Mat::<f64>::zeros(5, 0);
        assert!(matches!(
            maxvol(z.as_ref(), &p),
            Err(Error::InvalidParam { .. })
        ));
        // Rank 1 matrix with 2 columns.
        let mut d = rand_mat(20, 2, 2);
        for i in 0..20 {
            d[(i, 1)] = 2.0 * d[(i, 0)];
        }
        let e = maxvol(d.as_ref(), &p).unwrap_err();
        assert!(matches!(e, Error::Linalg(_)), "{e}");
        assert!(e.to_string().contains("rank-deficient"));
        let mut nan = rand_mat(6, 2, 3);
        nan[(4, 1)] = f64::NAN;
        assert!(matches!(maxvol(nan.as_ref(), &p), Err(Error::Linalg(_))));
        let bad = MaxvolParams { tol: -1.0, ..p };
        assert!(matches!(
            maxvol(rand_mat(6, 2, 3).as_ref(), &bad),
            Err(Error::InvalidParam { name: "tol", .. })
        ));
    }

    #[test]
    fn maxvol_square_returns_all_rows() {
        let a = rand_mat(6, 6, 11);
        let mut rows = maxvol(a.as_ref(), &MaxvolParams::default()).unwrap();
        rows.sort();
        assert_eq!(rows, (0..6).collect::<Vec<_>>());
    }

    #[test]
    fn rect_maxvol_bounds() {
        let p = MaxvolParams::default();
        for (s, &(n, r, k)) in [(100, 5, 12), (60, 4, 4), (30, 3, 30), (200, 8, 20)]
            .iter()
            .enumerate()
        {
            let a = rand_mat(n, r, 100 + s as u64);
            let rows = rect_maxvol(a.as_ref(), k, &p).unwrap();
            assert!(rows.len() >= r && rows.len() <= k);
            let mut sorted = rows.clone();
            sorted.sort();
            sorted.dedup();
            assert_eq!(sorted.len(), rows.len(), "distinct rows");
            // C = A A[I]^+ computed independently through the normal equations.
            let sub = Mat::from_fn(rows.len(), r, |i, j| a[(rows[i], j)]);
            let g = sub.transpose() * &sub;
            let lu = SmallLu::new(g.as_ref()).unwrap();
            let mut max_norm = 0.0f64;
            for i in 0..n {
                let mut x: Vec<f64> = (0..r).map(|j| a[(i, j)]).collect();
                lu.solve_in_place(&mut x);
                // row of C = x^T sub^T
                let cn: f64 = (0..rows.len())
                    .map(|t| (0..r).map(|j| x[j] * sub[(t, j)]).sum::<f64>().powi(2))
                    .sum::<f64>()
                    .sqrt();
                max_norm = max_norm.max(cn);
            }
            let slack = 1e-8;
            assert!(
                max_norm <= (r as f64).sqrt() * (1.0 + p.tol) + slack,
                "{max_norm}"
            );
            assert!(rows.len() == k || max_norm <= 1.0 + p.tol + slack);
        }
        let a = rand_mat(10, 3, 5);
        assert!(matches!(
            rect_maxvol(a.as_ref(), 2, &p),
            Err(Error::InvalidParam { name: "k", .. })
        ));
        assert!(matches!(
            rect_maxvol(a.as_ref(), 11, &p),
            Err(Error::InvalidParam { name: "k", .. })
        ));
    }
}
