//! The stopping and rank-growth rule: a pure function of the sweep history.

use super::params::FitParams;

/// Why a fit stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FitStop {
    /// Regression: the validation error reached [`FitParams::tolerance`].
    Converged,
    /// At the largest rank, `patience` sweeps brought no new best validation score.
    NoImprovement,
    /// [`FitParams::max_sweeps`] sweeps were run.
    MaxSweeps,
    /// The observer asked to stop.
    Observer,
}

impl FitStop {
    /// A short name for reports and JSON.
    pub fn name(&self) -> &'static str {
        match self {
            FitStop::Converged => "converged",
            FitStop::NoImprovement => "no-improvement",
            FitStop::MaxSweeps => "max-sweeps",
            FitStop::Observer => "observer",
        }
    }
}

/// What to do after a sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Decision {
    Continue,
    /// Grow every bond by one (below the rank cap).
    Grow,
    Stop(FitStop),
}

/// The decision after the sweeps so far. `loss[s]` is the validation loss after sweep `s`
/// (lower is better: relative RMSE, or minus the mean log-likelihood); `grown[s]` whether
/// the ranks grew right after sweep `s`; `at_max` whether the ranks are at their cap;
/// `converged` whether the last loss met the tolerance.
pub(crate) fn decide(
    loss: &[f64],
    grown: &[bool],
    at_max: bool,
    converged: bool,
    p: &FitParams,
) -> Decision {
    let s = loss.len();
    if converged {
        return Decision::Stop(FitStop::Converged);
    }
    if s >= p.max_sweeps {
        return Decision::Stop(FitStop::MaxSweeps);
    }
    if s < 2 {
        return Decision::Continue;
    }
    // Progress: the last loss improves on the best before it by the relative margin
    // (a margin on |best| so that negative losses — log-likelihoods — work as well).
    let best_before = loss[..s - 1].iter().copied().fold(f64::INFINITY, f64::min);
    let last = loss[s - 1];
    let progress = last < best_before - p.min_improvement * best_before.abs().max(1e-300);
    if progress {
        return Decision::Continue;
    }
    if !at_max {
        return Decision::Grow;
    }
    // At the cap: count the sweeps since the last growth or the best, whichever is later.
    let since_growth = grown.iter().rposition(|&g| g).map_or(s, |g| s - 1 - g);
    let best_at = loss
        .iter()
        .enumerate()
        .fold(
            (0, f64::INFINITY),
            |b, (i, &v)| if v < b.1 { (i, v) } else { b },
        )
        .0;
    let since_best = s - 1 - best_at;
    if since_best.min(since_growth) >= p.patience {
        Decision::Stop(FitStop::NoImprovement)
    } else {
        Decision::Continue
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> FitParams {
        FitParams::default().patience(2).max_sweeps(10)
    }

    #[test]
    fn converged_stops_first() {
        assert_eq!(
            decide(&[1.0], &[false], false, true, &p()),
            Decision::Stop(FitStop::Converged)
        );
    }

    #[test]
    fn max_sweeps() {
        let loss = vec![1.0; 10];
        assert_eq!(
            decide(&loss, &[false; 10], true, false, &p()),
            Decision::Stop(FitStop::MaxSweeps)
        );
    }

    #[test]
    fn progress_continues_and_stagnation_grows_below_the_cap() {
        assert_eq!(
            decide(&[1.0, 0.5], &[false; 2], false, false, &p()),
            Decision::Continue
        );
        assert_eq!(
            decide(&[1.0, 0.9999], &[false; 2], false, false, &p()),
            Decision::Grow
        );
        // Negative losses (minus log-likelihoods) use the margin on |best|.
        assert_eq!(
            decide(&[-1.0, -1.5], &[false; 2], false, false, &p()),
            Decision::Continue
        );
        assert_eq!(
            decide(&[-1.0, -1.0001], &[false; 2], false, false, &p()),
            Decision::Grow
        );
    }

    #[test]
    fn no_improvement_after_patience_at_the_cap() {
        // Grown after sweep 1; sweeps 2 and 3 bring nothing: patience 2 runs out at 4 sweeps.
        let grown = [false, true, false, false];
        assert_eq!(
            decide(&[1.0, 0.5, 0.6, 0.7][..3], &grown[..3], true, false, &p()),
            Decision::Continue
        );
        assert_eq!(
            decide(&[1.0, 0.5, 0.6, 0.7], &grown, true, false, &p()),
            Decision::Stop(FitStop::NoImprovement)
        );
    }
}
