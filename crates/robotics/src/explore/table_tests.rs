//! Table 3.2 against the thesis with exact tests, and the small statistics they use.

use super::compare::{compare, CompareParams, StrategyKind};

/// `ln C(n, k)`.
fn ln_choose(n: u64, k: u64) -> f64 {
    (1..=k).map(|i| ((n - k + i) as f64 / i as f64).ln()).sum()
}

/// The smallest interval `[lo, hi]` with `P(X < lo) <= alpha / 2` and `P(X > hi) <= alpha / 2`
/// for `X ~ Binomial(n, p)`.
pub(super) fn binomial_central_interval(n: u64, p: f64, alpha: f64) -> (u64, u64) {
    let pmf =
        |k: u64| (ln_choose(n, k) + k as f64 * p.ln() + (n - k) as f64 * (1.0 - p).ln()).exp();
    let (mut lo, mut below) = (0, 0.0);
    while below + pmf(lo) <= alpha / 2.0 {
        below += pmf(lo);
        lo += 1;
    }
    let (mut hi, mut above) = (n, 0.0);
    while above + pmf(hi) <= alpha / 2.0 {
        above += pmf(hi);
        hi -= 1;
    }
    (lo, hi)
}

/// Two-sided p-value of Fisher's exact test that `a` successes of `n` and `b` of `m` come from
/// the same success probability: given the `a + b` successes, `a` is hypergeometric; sum the
/// probabilities of the tables no more likely than the observed one.
fn fisher_exact(a: u64, n: u64, b: u64, m: u64) -> f64 {
    let total = a + b;
    let prob = |k: u64| (ln_choose(n, k) + ln_choose(m, total - k) - ln_choose(n + m, total)).exp();
    let observed = prob(a);
    (total.saturating_sub(m)..=total.min(n))
        .map(prob)
        .filter(|&q| q <= observed * (1.0 + 1e-9))
        .sum::<f64>()
        .min(1.0)
}

/// `mean(y - x) / (sd(y - x) / sqrt(n))` of paired samples, failures counted at `limit` (a
/// lower bound on the unknown time, so it understates the gap to a strategy that fails more).
fn paired_z(x: &[Option<f64>], y: &[Option<f64>], limit: f64) -> f64 {
    let d: Vec<f64> = x
        .iter()
        .zip(y)
        .map(|(a, b)| b.unwrap_or(limit) - a.unwrap_or(limit))
        .collect();
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n;
    let var = d.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0);
    mean / (var / n).sqrt()
}

#[test]
fn statistics_helpers() {
    // C(10, 3) = 120; Binomial(10, 1/2): P(X <= 1) = 11/1024, P(X <= 2) = 56/1024.
    assert!((ln_choose(10, 3) - 120f64.ln()).abs() < 1e-13);
    assert_eq!(binomial_central_interval(10, 0.5, 0.025), (2, 8));
    assert_eq!(binomial_central_interval(10, 0.5, 0.02), (1, 9));
    // Fisher: 3/3 against 0/3 has p = 2 / C(6, 3) = 0.1; identical tables have p = 1.
    assert!((fisher_exact(3, 3, 0, 3) - 0.1).abs() < 1e-12);
    assert!((fisher_exact(50, 100, 50, 100) - 1.0).abs() < 1e-9);
}

/// Table 3.2, 2-D, at the thesis's size (10 mixtures x 10 targets, seed 0): every strategy's
/// success count agrees with the thesis's by Fisher's exact test at the 1% level (an exact
/// test from the two counts of 100 trials, no tolerance to choose), and ergodic exploration
/// is faster on average than GMM sampling, as in the thesis, by a paired z-test at the one-sided 1% level (z >= 2.33). Our tuned spirals are not slower than
/// ergodic exploration (docs/ERGODIC_COMPARISON.md); with their pitch chosen for half the
/// target radius (a radius misjudged by 2x, erring on the safe side) they are, and stay as
/// successful as the thesis's; with the pitch for twice the radius they miss targets far
/// more often than the thesis's spirals (Fisher p < 1%).
#[test]
fn table_3_2_success_and_ordering_in_2d() {
    let p = CompareParams::thesis(2);
    let r = compare(&p).unwrap();
    // Thesis successes of 100: ergodic, sampling, spiral, ellipsoidal spirals.
    let thesis = [100, 96, 100, 98];
    for (rec, &t) in r.records.iter().zip(&thesis) {
        assert_eq!(rec.trials, 100);
        let pv = fisher_exact(rec.successes as u64, 100, t, 100);
        assert!(
            pv >= 0.01,
            "{}: {} of 100 against {t}: p = {pv}",
            rec.strategy,
            rec.successes
        );
    }
    let limit = p.time_limit;
    let (ergodic, sampling) = (&r.records[0].times, &r.records[1].times);
    let z = paired_z(ergodic, sampling, limit);
    assert!(z >= 2.33, "ergodic vs sampling: z = {z}");
    let spirals = |f: f64| {
        compare(&CompareParams {
            strategies: vec![StrategyKind::Spiral, StrategyKind::EllipsoidalSpirals],
            spiral_radius_factor: f,
            ..p.clone()
        })
        .unwrap()
    };
    let dense = spirals(0.5);
    for (rec, &t) in dense.records.iter().zip(&thesis[2..]) {
        assert!(fisher_exact(rec.successes as u64, 100, t, 100) >= 0.01);
    }
    // The times of 100 trials decide "slower" only at the 5% level for the ellipsoidal
    // spirals: the trajectories are chaotic in the last bits of the density (its rounding
    // moved z from 2.8 to 1.8), so the ordering is tested on 400 paired trials (20 mixtures x
    // 20 targets, the same seed), where it stands at the 1% level.
    let wide = compare(&CompareParams {
        gmms: 20,
        trials: 20,
        strategies: vec![
            StrategyKind::Ergodic,
            StrategyKind::Spiral,
            StrategyKind::EllipsoidalSpirals,
        ],
        spiral_radius_factor: 0.5,
        ..p.clone()
    })
    .unwrap();
    let ergodic = &wide.records[0].times;
    for rec in &wide.records[1..] {
        let z = paired_z(ergodic, &rec.times, limit);
        assert!(
            z >= 2.33,
            "ergodic vs {} at half the radius: z = {z}",
            rec.strategy
        );
    }
    let sparse = spirals(2.0);
    for (rec, &t) in sparse.records.iter().zip(&thesis[2..]) {
        let pv = fisher_exact(rec.successes as u64, 100, t, 100);
        assert!(
            pv < 0.01,
            "{} at twice the radius: {} of 100, p = {pv}",
            rec.strategy,
            rec.successes
        );
    }
}
