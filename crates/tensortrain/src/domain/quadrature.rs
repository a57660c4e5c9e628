//! Gauss-Legendre nodes and weights. OWNED BY THE DOMAIN WORK: to be implemented.

/// Nodes (increasing, on `[-1, 1]`) and weights of the `n`-point Gauss-Legendre rule.
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let _ = n;
    todo!("gauss_legendre")
}
