//! The fused Khatri-Rao product of the cache passes, with run-time CPU-feature dispatch.
//!
//! # What is computed
//! For column-major blocks `U` (`B x np`, or ones with `np = 1`) and `V` (`B x nq`) and a
//! weight array `W` read through strides `(sp, sq, so)`,
//!
//! ```text
//! out[s, o] = sum_p sum_q (U[s, p] V[s, q]) W[p sp + q sq + o so],   s < B, o < no,
//! ```
//!
//! into the column-major `B x no` block `out`. With `U = L` (the left interface), `V = phi`
//! and `W` the core (strides `1, r0, r0 n`) this is `(L .* phi) G`, the model's partial
//! contraction at the rows; with `U = R` (the right interface), `V = phi` and the core read
//! as `(b, i, a)` (strides `r0 n, r0, 1`) it is the new right interface. The Khatri-Rao
//! block `L .* phi` is never stored: each product `U[s, p] V[s, q]` is formed in a register
//! and used for all `no` outputs.
//!
//! # Arithmetic, and why it is deterministic
//! Each output accumulates over `(p, q)` in increasing order (`p` outer), the product
//! `U V` rounded once before it is multiplied by the weight; the AVX2 path fuses that multiply
//! with the addition (rows four at a time, the `B mod 4` last rows with the same scalar
//! fused operations), the portable path rounds both. A value depends only on its row, never
//! on the block's other rows or on threads. The AVX-512 path (CPUs with `avx512f`, eight rows
//! per register) performs the same operations in the same order for every row, so its
//! products are the AVX2 path's bytes; its sums over rows ([`atb_add`]) use eight lanes and
//! round differently. [`Path::detected`] picks the path once per machine (the environment
//! variable `TT_FIT_KERNEL=avx2` or `portable` forces a slower one, for benchmarks).

use crate::tt::kernels::EvalKernel;
use std::sync::OnceLock;

/// The implementation of the products.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Path {
    /// Plain Rust (products rounded before the addition).
    Portable,
    /// AVX2 + FMA, four rows per register.
    Avx2,
    /// AVX-512F (+ AVX2 + FMA), eight rows per register.
    Avx512,
}

impl Path {
    /// The fastest path this CPU runs, unless `TT_FIT_KERNEL` names a slower one (detected
    /// once, then cached).
    pub(crate) fn detected() -> Path {
        static DETECTED: OnceLock<Path> = OnceLock::new();
        *DETECTED.get_or_init(|| {
            let best = Path::all().into_iter().last().unwrap_or(Path::Portable);
            match std::env::var("TT_FIT_KERNEL").as_deref() {
                Ok("portable") => Path::Portable,
                Ok("avx2") if best == Path::Avx512 => Path::Avx2,
                _ => best,
            }
        })
    }

    /// Whether this CPU runs the path (no allocation: checked on every product).
    pub(crate) fn is_available(self) -> bool {
        match self {
            Path::Portable => true,
            Path::Avx2 => EvalKernel::Avx2Fma.is_available(),
            Path::Avx512 => EvalKernel::Avx2Fma.is_available() && avx512_available(),
        }
    }

    /// Every path this CPU runs, slowest first.
    pub(crate) fn all() -> Vec<Path> {
        [Path::Portable, Path::Avx2, Path::Avx512]
            .into_iter()
            .filter(|p| p.is_available())
            .collect()
    }
}

#[cfg(target_arch = "x86_64")]
fn avx512_available() -> bool {
    std::arch::is_x86_feature_detected!("avx512f")
}

#[cfg(not(target_arch = "x86_64"))]
fn avx512_available() -> bool {
    false
}

/// The operands of one product (see the module docs).
pub(in crate::fit) struct KrProduct<'a> {
    pub(in crate::fit) rows: usize,
    /// `B x np` column-major, or `None` for ones (`np` must then be 1).
    pub(in crate::fit) u: Option<&'a [f64]>,
    pub(in crate::fit) np: usize,
    pub(in crate::fit) v: &'a [f64],
    pub(in crate::fit) nq: usize,
    pub(in crate::fit) w: &'a [f64],
    /// Strides of `p`, `q` and `o` in `w`.
    pub(in crate::fit) strides: [usize; 3],
    pub(in crate::fit) no: usize,
}

impl KrProduct<'_> {
    /// `out[..B no]` = the product.
    ///
    /// # Panics
    /// If an operand is shorter than its shape needs (a bug in the caller).
    pub(in crate::fit) fn run(&self, out: &mut [f64]) {
        self.run_on(Path::detected(), out);
    }

    /// [`KrProduct::run`] on the given path (one of [`Path::all`]).
    pub(super) fn run_on(&self, path: Path, out: &mut [f64]) {
        let b = self.rows;
        let [sp, sq, so] = self.strides;
        assert!(self.u.is_none_or(|u| u.len() >= b * self.np));
        assert!(self.u.is_some() || self.np == 1);
        assert!(self.v.len() >= b * self.nq && out.len() >= b * self.no);
        if b == 0 || self.no == 0 {
            return;
        }
        let last = (self.np - 1) * sp + (self.nq - 1) * sq + (self.no - 1) * so;
        assert!(last < self.w.len(), "weights too short for the strides");
        assert!(path.is_available(), "{path:?} is not available on this CPU");
        match path {
            #[cfg(target_arch = "x86_64")]
            Path::Avx2 => {
                // SAFETY: the features were detected at run time (Path::all), and the
                // asserts above bound every index the kernel reads or writes.
                unsafe { avx2::run(self, out) }
            }
            #[cfg(target_arch = "x86_64")]
            Path::Avx512 => {
                // SAFETY: as above.
                unsafe { avx512::run(self, out) }
            }
            _ => self.portable(out),
        }
    }

    fn portable(&self, out: &mut [f64]) {
        let b = self.rows;
        let [sp, sq, so] = self.strides;
        out[..b * self.no].fill(0.0);
        for p in 0..self.np {
            for q in 0..self.nq {
                for o in 0..self.no {
                    let w = self.w[p * sp + q * sq + o * so];
                    let col = &mut out[o * b..(o + 1) * b];
                    let v = &self.v[q * b..(q + 1) * b];
                    match self.u {
                        None => {
                            for (c, x) in col.iter_mut().zip(v) {
                                *c += x * w;
                            }
                        }
                        Some(u) => {
                            let u = &u[p * b..(p + 1) * b];
                            for ((c, x), y) in col.iter_mut().zip(u).zip(v) {
                                *c += (x * y) * w;
                            }
                        }
                    }
                }
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2;

/// The columns of `K` in [`atb_add`]: `K[s, p + np q] = U[s, p] V[s, q]` (the Khatri-Rao
/// block, never stored), or `K = V` without `U` (`np = 1`).
#[derive(Clone, Copy)]
pub(in crate::fit) struct KrCols<'a> {
    pub(in crate::fit) u: Option<&'a [f64]>,
    pub(in crate::fit) np: usize,
    pub(in crate::fit) v: &'a [f64],
    pub(in crate::fit) nq: usize,
}

/// `out[i + m j] += sum_s X[s, i] K[s, j]` (`out = X^T K` added into the column-major
/// `m x (np nq)` block) for the column-major `B x m` block `X` and the columns `k`: the
/// adjoint products and Gram matrices of the passes, long reductions over the rows. Each
/// output is summed over the rows in four lanes (row `s` in lane `s mod 4`, the last
/// `B mod 4` rows in a fifth scalar sum), combined as `((l0 + l1) + (l2 + l3)) + tail`,
/// then added to `out`: the same order on any thread. `K`'s entries are the rounded products
/// `U V`, multiplied into the sums with fused operations on the AVX2 path.
///
/// With `upper`, only the outputs `i <= j` are guaranteed (Gram matrices, `X = K`: the
/// register tiles strictly below the diagonal are skipped; see [`symmetrize`]).
///
/// # Panics
/// If an operand is shorter than its shape needs.
pub(in crate::fit) fn atb_add(
    b: usize,
    x: &[f64],
    m: usize,
    k: KrCols<'_>,
    out: &mut [f64],
    upper: bool,
) {
    atb_add_on(Path::detected(), b, x, m, k, out, upper);
}

/// [`atb_add`] on the given path (one of [`Path::all`]).
pub(super) fn atb_add_on(
    path: Path,
    b: usize,
    x: &[f64],
    m: usize,
    k: KrCols<'_>,
    out: &mut [f64],
    upper: bool,
) {
    let nk = k.np * k.nq;
    assert!(x.len() >= b * m && k.v.len() >= b * k.nq && out.len() >= m * nk);
    assert!(k.u.map_or(k.np == 1, |u| u.len() >= b * k.np));
    assert!(path.is_available(), "{path:?} is not available on this CPU");
    match path {
        #[cfg(target_arch = "x86_64")]
        Path::Avx2 => {
            // SAFETY: the features were detected at run time, and the asserts above bound
            // every index the kernel touches.
            unsafe {
                if k.u.is_some() {
                    avx2_atb::run::<true>(b, x, m, k, out, upper)
                } else {
                    avx2_atb::run::<false>(b, x, m, k, out, upper)
                }
            }
        }
        #[cfg(target_arch = "x86_64")]
        Path::Avx512 => {
            // SAFETY: as above.
            unsafe {
                if k.u.is_some() {
                    avx512_atb::run::<true>(b, x, m, k, out, upper)
                } else {
                    avx512_atb::run::<false>(b, x, m, k, out, upper)
                }
            }
        }
        _ => atb_portable(b, x, m, k, out, upper),
    }
}

/// The portable path of [`atb_add`] (sums in row order, products rounded).
fn atb_portable(b: usize, x: &[f64], m: usize, k: KrCols<'_>, out: &mut [f64], upper: bool) {
    for j in 0..k.np * k.nq {
        let (p, q) = (j % k.np, j / k.np);
        let v = &k.v[q * b..(q + 1) * b];
        for i in 0..if upper { m.min(j + 1) } else { m } {
            let xi = &x[i * b..(i + 1) * b];
            out[i + m * j] += match k.u {
                None => xi.iter().zip(v).map(|(a, c)| a * c).sum::<f64>(),
                Some(u) => {
                    let u = &u[p * b..(p + 1) * b];
                    xi.iter()
                        .zip(u)
                        .zip(v)
                        .map(|((a, c), e)| a * (c * e))
                        .sum::<f64>()
                }
            };
        }
    }
}

/// The register tiles `[i0, mi, j0, nj]` (at most `tile = [MI, NJ]`) of an `m x nk` output
/// of [`atb_add`], columns outer; with `upper`, the tiles strictly below the diagonal are
/// skipped.
#[cfg(target_arch = "x86_64")]
fn for_tiles(
    m: usize,
    nk: usize,
    upper: bool,
    [mi_max, nj_max]: [usize; 2],
    mut f: impl FnMut([usize; 4]),
) {
    let mut j0 = 0;
    while j0 < nk {
        let nj = (nk - j0).min(nj_max);
        // With `upper`, rows past the tile's last column are below the diagonal.
        let rows = if upper { m.min(j0 + nj) } else { m };
        let mut i0 = 0;
        while i0 < rows {
            let mi = (m - i0).min(mi_max);
            f([i0, mi, j0, nj]);
            i0 += mi;
        }
        j0 += nj;
    }
}

/// Copy the upper triangle of the column-major `w x w` matrix `f` onto its lower one.
pub(super) fn symmetrize(f: &mut [f64], w: usize) {
    for j in 0..w {
        for i in j + 1..w {
            f[i + w * j] = f[j + w * i];
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2_atb;

#[cfg(target_arch = "x86_64")]
mod avx512;

#[cfg(target_arch = "x86_64")]
mod avx512_atb;

#[cfg(test)]
mod tests {
    use super::*;

    fn data(len: usize, seed: f64) -> Vec<f64> {
        (0..len).map(|i| (i as f64 * seed + 0.3).sin()).collect()
    }

    /// `out[s, o]` by the definition, in plain f64.
    fn naive(k: &KrProduct<'_>) -> Vec<f64> {
        let b = k.rows;
        let [sp, sq, so] = k.strides;
        let mut out = vec![0.0; b * k.no];
        for s in 0..b {
            for o in 0..k.no {
                let mut acc = 0.0;
                for p in 0..k.np {
                    let u = k.u.map_or(1.0, |u| u[s + b * p]);
                    for q in 0..k.nq {
                        acc += u * k.v[s + b * q] * k.w[p * sp + q * sq + o * so];
                    }
                }
                out[s + b * o] = acc;
            }
        }
        out
    }

    #[test]
    fn the_kr_product_is_its_definition_and_a_row_does_not_depend_on_its_block() {
        for (b, np, nq, no, ones) in [
            (13, 3, 4, 10, false),
            (29, 1, 5, 7, true),
            (8, 10, 4, 13, false),
            (37, 4, 2, 1, false),
            (5, 6, 3, 6, false),
        ] {
            let u = data(b * np, 0.37);
            let v = data(b * nq, 0.11);
            let w = data(np * nq * no * 2, 0.7);
            // Both orders of the weights' strides (the forward product and the right
            // interface read the core differently).
            for strides in [[1, np, np * nq], [nq * no, no, 1]] {
                let k = KrProduct {
                    rows: b,
                    u: (!ones).then_some(&u[..]),
                    np,
                    v: &v,
                    nq,
                    w: &w,
                    strides,
                    no,
                };
                let want = naive(&k);
                let scale = (np * nq) as f64;
                let mut fused: Option<Vec<f64>> = None;
                for path in Path::all() {
                    let mut out = vec![f64::NAN; b * no];
                    k.run_on(path, &mut out);
                    for (x, y) in out.iter().zip(&want) {
                        assert!((x - y).abs() <= 1e-14 * scale, "{path:?}: {x} vs {y}");
                    }
                    // Row s alone (a block of one row, the scalar tail) gives the same bytes.
                    for s in [0, b / 2, b - 1] {
                        let u1: Vec<f64> = (0..np).map(|p| u[s + b * p]).collect();
                        let v1: Vec<f64> = (0..nq).map(|q| v[s + b * q]).collect();
                        let one = KrProduct {
                            rows: 1,
                            u: (!ones).then_some(&u1[..]),
                            v: &v1,
                            ..k
                        };
                        let mut o1 = vec![0.0; no];
                        one.run_on(path, &mut o1);
                        for o in 0..no {
                            assert_eq!(o1[o].to_bits(), out[s + b * o].to_bits(), "row {s}");
                        }
                    }
                    // The AVX2 and AVX-512 paths perform the same operations per row.
                    if path != Path::Portable {
                        match &fused {
                            None => fused = Some(out),
                            Some(f) => assert!(
                                f.iter().zip(&out).all(|(a, c)| a.to_bits() == c.to_bits()),
                                "{path:?} differs from AVX2"
                            ),
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn atb_adds_the_transposed_product_on_every_path() {
        for (b, m, np, nq) in [
            (13, 10, 3, 4),
            (1024, 4, 1, 3),
            (7, 1, 1, 1),
            (9, 5, 2, 7),
            (1021, 10, 10, 4),
            (37, 12, 1, 12),
        ] {
            let x = data(b * m, 0.29);
            let u = data(b * np, 0.17);
            let v = data(b * nq, 0.13);
            let start = data(m * (np * nq).max(m), 0.5);
            for (ones, upper) in [(false, false), (true, false), (true, true)] {
                // The Gram case (`upper`) multiplies X by itself.
                let (cu, cnp, cv, cnq) = if upper {
                    (None, 1, &x[..], m)
                } else if ones {
                    (None, 1, &v[..], nq)
                } else {
                    (Some(&u[..]), np, &v[..], nq)
                };
                let cols = KrCols {
                    u: cu,
                    np: cnp,
                    v: cv,
                    nq: cnq,
                };
                let nk = cnp * cnq;
                let outs: Vec<Vec<f64>> = Path::all()
                    .into_iter()
                    .map(|path| {
                        let mut o = start[..m * nk].to_vec();
                        atb_add_on(path, b, &x, m, cols, &mut o, upper);
                        o
                    })
                    .collect();
                for i in 0..m {
                    for j in 0..nk {
                        if upper && i > j {
                            continue;
                        }
                        let (p, q) = (j % cnp, j / cnp);
                        let kcol = |s: usize| cu.map_or(1.0, |u| u[s + b * p]) * cv[s + b * q];
                        let want: f64 =
                            start[i + m * j] + (0..b).map(|s| x[s + b * i] * kcol(s)).sum::<f64>();
                        for got in outs.iter().map(|o| o[i + m * j]) {
                            assert!((got - want).abs() <= 1e-13 * b as f64, "{got} vs {want}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    #[ignore = "timing, run by hand"]
    fn kernel_rates() {
        let (b, np, nq, no) = (1024, 10, 4, 10);
        let u: Vec<f64> = (0..b * np).map(|i| (i as f64 * 0.37).sin()).collect();
        let v: Vec<f64> = (0..b * nq).map(|i| (i as f64 * 0.11).cos()).collect();
        let w: Vec<f64> = (0..np * nq * no).map(|i| (i as f64 * 0.7).sin()).collect();
        let mut out = vec![0.0; b * no];
        let k = KrProduct {
            rows: b,
            u: Some(&u),
            np,
            v: &v,
            nq,
            w: &w,
            strides: [1, np, np * nq],
            no,
        };
        // The best of 10 rounds of 2000 products each: this VM's rate drifts over seconds,
        // and the best round is the kernel's, not its neighbours'.
        let (rounds, reps) = (10, 2000);
        let flops = 2.0 * (b * np * nq * no * reps) as f64;
        let best = |f: &mut dyn FnMut()| {
            (0..rounds)
                .map(|_| {
                    let t = std::time::Instant::now();
                    for _ in 0..reps {
                        f();
                    }
                    flops / t.elapsed().as_secs_f64() / 1e9
                })
                .fold(0.0, f64::max)
        };
        for path in Path::all().into_iter().filter(|&p| p != Path::Portable) {
            let kr = best(&mut || {
                k.run_on(path, &mut out);
                std::hint::black_box(&mut out);
            });
            let mut acc = vec![0.0; no * np * nq];
            let cols = KrCols {
                u: Some(&u),
                np,
                v: &v,
                nq,
            };
            let atb = best(&mut || {
                atb_add_on(path, b, &out, no, cols, &mut acc, false);
                std::hint::black_box(&mut acc);
            });
            println!(
                "{path:?}: kr product {kr:.1} GFLOP/s, atb {atb:.1} GFLOP/s (best of {rounds} rounds)"
            );
        }
    }
}
