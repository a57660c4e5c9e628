//! `ln Gamma` and the digamma function for positive arguments, as the variational Bayesian
//! mixture needs them (Wishart and Dirichlet normalizers, expected log-determinants).

/// Lanczos coefficients for `g = 7`, nine terms (relative error below `2e-15` for `x > 0`).
const LANCZOS: [f64; 9] = [
    0.999_999_999_999_809_9,
    676.520_368_121_885_1,
    -1_259.139_216_722_402_8,
    771.323_428_777_653_1,
    -176.615_029_162_140_6,
    12.507_343_278_686_905,
    -0.138_571_095_265_720_12,
    9.984_369_578_019_572e-6,
    1.505_632_735_149_311_6e-7,
];

/// `ln Gamma(x)` for `x > 0` (Lanczos; reflection below `1/2`).
pub(crate) fn ln_gamma(x: f64) -> f64 {
    if x < 0.5 {
        // Gamma(x) Gamma(1 - x) = pi / sin(pi x), positive for 0 < x < 1.
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = LANCZOS[0];
    let t = x + 7.5;
    for (i, c) in LANCZOS.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The digamma function `psi(x) = d ln Gamma(x) / dx` for `x > 0`: the recurrence
/// `psi(x) = psi(x + 1) - 1/x` up to `x >= 10`, then the asymptotic series to `x^-12`
/// (truncation error below `1e-15` there).
pub(crate) fn digamma(mut x: f64) -> f64 {
    let mut acc = 0.0;
    while x < 10.0 {
        acc -= 1.0 / x;
        x += 1.0;
    }
    let z = 1.0 / (x * x);
    let series = z
        * (1.0 / 12.0
            - z * (1.0 / 120.0
                - z * (1.0 / 252.0
                    - z * (1.0 / 240.0 - z * (1.0 / 132.0 - z * (691.0 / 32760.0 - z / 12.0))))));
    acc + x.ln() - 0.5 / x - series
}

/// `ln B(a, b) = ln Gamma(a) + ln Gamma(b) - ln Gamma(a + b)`.
pub(crate) fn ln_beta(a: f64, b: f64) -> f64 {
    ln_gamma(a) + ln_gamma(b) - ln_gamma(a + b)
}

/// The Wishart normalizer `ln B(W, nu) = -nu/2 ln |W| - nu D/2 ln 2 - ln Gamma_D(nu/2)` from `ln |W^-1|`.
pub(crate) fn ln_wishart_norm(ln_det_winv: f64, nu: f64, d: usize) -> f64 {
    let df = d as f64;
    let ln_gamma_d = 0.25 * df * (df - 1.0) * std::f64::consts::PI.ln()
        + (1..=d)
            .map(|i| ln_gamma(0.5 * (nu + 1.0 - i as f64)))
            .sum::<f64>();
    0.5 * nu * ln_det_winv - 0.5 * nu * df * std::f64::consts::LN_2 - ln_gamma_d
}

/// `ln C(a) = ln Gamma(sum a) - sum ln Gamma(a_k)`, the Dirichlet normalizer.
pub(crate) fn ln_dirichlet_norm(a: &[f64]) -> f64 {
    ln_gamma(a.iter().sum()) - a.iter().map(|&v| ln_gamma(v)).sum::<f64>()
}

/// `KL(Beta(a, b) || Beta(a0, b0))`.
pub(crate) fn kl_beta(a: f64, b: f64, a0: f64, b0: f64) -> f64 {
    ln_beta(a0, b0) - ln_beta(a, b)
        + (a - a0) * digamma(a)
        + (b - b0) * digamma(b)
        + (a0 - a + b0 - b) * digamma(a + b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_values() {
        // ln (n-1)! and ln sqrt(pi); psi(1) = -Euler's gamma, psi(1/2) = -gamma - 2 ln 2.
        let euler = 0.577_215_664_901_532_9;
        let cases = [
            (ln_gamma(1.0), 0.0),
            (ln_gamma(2.0), 0.0),
            (ln_gamma(0.5), 0.5 * std::f64::consts::PI.ln()),
            (ln_gamma(10.0), 362_880f64.ln()),
            (ln_gamma(0.1), 2.252_712_651_734_206),
            (ln_gamma(171.0), 706.573_062_245_787_4),
            (digamma(1.0), -euler),
            (digamma(0.5), -euler - 2.0 * 2f64.ln()),
            (
                digamma(10.0),
                -euler + (1..10).map(|k| 1.0 / k as f64).sum::<f64>(),
            ),
            (digamma(0.01), -100.560_885_457_868_6),
        ];
        for (i, (got, want)) in cases.into_iter().enumerate() {
            // A few ulps of the larger of the value and the terms that cancel in it.
            let tol = 64.0 * f64::EPSILON * want.abs().max(1.0);
            assert!((got - want).abs() <= tol, "case {i}: {got} vs {want}");
        }
    }

    #[test]
    fn recurrences_hold_over_a_range() {
        for i in 1..400 {
            let x = 0.05 * i as f64;
            let lg = ln_gamma(x + 1.0) - ln_gamma(x) - x.ln();
            assert!(
                lg.abs() <= 1e-13 * ln_gamma(x + 1.0).abs().max(1.0),
                "x = {x}"
            );
            let dg = digamma(x + 1.0) - digamma(x) - 1.0 / x;
            assert!(dg.abs() <= 1e-13 * (1.0 / x).max(1.0), "x = {x}");
            let b = ln_beta(x, 2.0) + (x * (x + 1.0)).ln();
            assert!(
                b.abs() <= 1e-12 * (x * (x + 1.0)).ln().abs().max(1.0),
                "x = {x}"
            );
        }
    }
}
