//! Gauss-Legendre nodes and weights (thesis 2.3: quadrature for integrals of TT models).
//!
//! The `n`-point rule integrates polynomials of degree `<= 2n - 1` exactly on `[-1, 1]`:
//!
//! ```text
//! int_{-1}^{1} f(t) dt ~= sum_i w_i f(t_i),   P_n(t_i) = 0,   w_i = 2 / ((1 - t_i^2) P_n'(t_i)^2)
//! ```
//!
//! The roots of the Legendre polynomial `P_n` are found by Newton's method on the three-term
//! recurrence `(k + 1) P_{k+1} = (2k + 1) t P_k - k P_{k-1}`, started from Tricomi's
//! asymptotic approximation `cos(pi (i + 3/4) / (n + 1/2)) (1 - 1/(8 n^2) + 1/(8 n^3))`,
//! which lies in the basin of the intended root for every `n`. Only the non-negative half is
//! computed; the other half is its mirror image, so the rule is exactly symmetric. The cost is
//! `O(n^2)` for the first call with a given `n` (about a millisecond at `n = 1000`); rules are
//! cached process-wide, so later calls cost one copy (or nothing, via [`gauss_legendre_rule`]).

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// Nodes and weights of one rule.
pub(crate) type Rule = Arc<(Vec<f64>, Vec<f64>)>;

/// Rules with more nodes than this are computed but not cached (they are rare and large).
const MAX_CACHED_NODES: usize = 1 << 16;

/// Nodes (increasing, on `[-1, 1]`) and weights of the `n`-point Gauss-Legendre rule.
///
/// `n = 0` gives two empty vectors. Accurate to a few units of `f64::EPSILON` in the nodes
/// and relative to the weights for `n` up to several thousand.
///
/// # Examples
/// ```
/// let (t, w) = tensortrain::domain::gauss_legendre(2);
/// let s = 1.0 / 3f64.sqrt();
/// assert!((t[0] + s).abs() < 1e-15 && (t[1] - s).abs() < 1e-15);
/// assert!((w[0] - 1.0).abs() < 1e-15 && (w[1] - 1.0).abs() < 1e-15);
/// ```
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let r = gauss_legendre_rule(n);
    (r.0.clone(), r.1.clone())
}

/// The cached `n`-point rule as a shared `(nodes, weights)` pair (no copy).
pub(crate) fn gauss_legendre_rule(n: usize) -> Rule {
    static CACHE: OnceLock<Mutex<HashMap<usize, Rule>>> = OnceLock::new();
    let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(r) = cache.lock().unwrap_or_else(|e| e.into_inner()).get(&n) {
        return Arc::clone(r);
    }
    // Compute outside the lock: other threads may compute the same rule concurrently, which
    // is harmless (the result is deterministic).
    let rule = Arc::new(compute(n));
    if n <= MAX_CACHED_NODES {
        cache
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .entry(n)
            .or_insert_with(|| Arc::clone(&rule));
    }
    rule
}

/// `(P_n(t), P_n'(t))` by the three-term recurrence (`n >= 1`, `|t| < 1`).
#[inline]
fn legendre(n: usize, t: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, t);
    for k in 1..n {
        let kf = k as f64;
        let p2 = ((2.0 * kf + 1.0) * t * p1 - kf * p0) / (kf + 1.0);
        p0 = p1;
        p1 = p2;
    }
    // P_n'(t) = n (t P_n - P_{n-1}) / (t^2 - 1).
    let dp = (n as f64) * (t * p1 - p0) / (t * t - 1.0);
    (p1, dp)
}

fn compute(n: usize) -> (Vec<f64>, Vec<f64>) {
    if n == 0 {
        return (Vec::new(), Vec::new());
    }
    let mut t = vec![0.0; n];
    let mut w = vec![0.0; n];
    let nf = n as f64;
    // Roots in decreasing order: root i (0-based) is the i-th largest. Compute the largest
    // half, i < ceil(n / 2), and mirror.
    let half = n.div_ceil(2);
    for i in 0..half {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (nf + 0.5)).cos()
            * (1.0 - 1.0 / (8.0 * nf * nf) + 1.0 / (8.0 * nf * nf * nf));
        let mut dp = 0.0;
        if n % 2 == 1 && i == half - 1 {
            // The middle root of an odd rule is exactly 0.
            x = 0.0;
            dp = legendre(n, 0.0).1;
        } else {
            // Quadratic convergence from the Tricomi guess: a handful of steps; stop once the
            // step is below rounding, then take one more for the derivative at the root.
            for _ in 0..100 {
                let (p, d) = legendre(n, x);
                let dx = p / d;
                x -= dx;
                dp = d;
                if dx.abs() <= 4.0 * f64::EPSILON * x.abs().max(f64::MIN_POSITIVE) {
                    dp = legendre(n, x).1;
                    break;
                }
            }
        }
        let wi = 2.0 / ((1.0 - x * x) * dp * dp);
        // Increasing order: root i (i-th largest) goes to position n - 1 - i, its mirror -x to i.
        t[i] = -x;
        t[n - 1 - i] = x;
        w[i] = wi;
        w[n - 1 - i] = wi;
    }
    (t, w)
}
