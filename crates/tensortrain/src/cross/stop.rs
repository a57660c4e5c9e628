//! The stopping rule: a pure function of the sweep history (unit-tested on its own).

use super::StopReason;

/// What one sweep (one pass in one direction) left behind, as the stopping rule sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepRecord {
    /// Sweep number, from 1.
    pub sweep: usize,
    /// Relative error on the validation set.
    pub validation_error: f64,
    /// Relative change from the previous sweep's TT on the validation set (infinite for the
    /// first sweep).
    pub change: f64,
    /// Largest TT rank after the sweep.
    pub max_rank: usize,
    /// Pivots added by the global search after this sweep.
    pub pivots_added: usize,
    /// Distinct evaluations so far.
    pub evals: usize,
    /// Seconds since the start.
    pub seconds: f64,
}

/// The thresholds the rule compares against.
#[derive(Clone, Copy, Debug)]
pub(crate) struct StopRule {
    pub tolerance: f64,
    pub stall_tolerance: f64,
    pub stall_sweeps: usize,
    pub max_rank: usize,
    pub max_sweeps: usize,
}

/// The reason to stop after the last sweep of `history`, if any. In order of precedence:
/// - `Converged`: validation error `<= tolerance`;
/// - `Stalled`: the TT changed by less than `stall_tolerance` (relative) and the global
///   search added no pivot;
/// - `MaxRank`: the last two sweeps both ran at `max_rank` and the last error is not below
///   half the best error before it;
/// - `Stalled`: the best error of the last `stall_sweeps` sweeps is not 10% below the best
///   error before them (pivots added by the search did not help either);
/// - `MaxSweeps`: `max_sweeps` sweeps done.
pub(crate) fn decide(history: &[SweepRecord], rule: &StopRule) -> Option<StopReason> {
    let last = history.last()?;
    if last.validation_error <= rule.tolerance {
        return Some(StopReason::Converged);
    }
    if last.pivots_added == 0 && last.change < rule.stall_tolerance {
        return Some(StopReason::Stalled);
    }
    let best = |h: &[SweepRecord]| {
        h.iter()
            .map(|r| r.validation_error)
            .fold(f64::INFINITY, f64::min)
    };
    // At max_rank new pivots cannot be taken in, so they do not count as progress here.
    if history.len() >= 2 {
        let prev = &history[history.len() - 2];
        if last.max_rank >= rule.max_rank
            && prev.max_rank >= rule.max_rank
            && last.validation_error > 0.5 * best(&history[..history.len() - 1])
        {
            return Some(StopReason::MaxRank);
        }
    }
    let w = rule.stall_sweeps;
    if history.len() > w {
        let (before, recent) = history.split_at(history.len() - w);
        if best(recent) > 0.9 * best(before) {
            return Some(StopReason::Stalled);
        }
    }
    if last.sweep >= rule.max_sweeps {
        return Some(StopReason::MaxSweeps);
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(sweep: usize, err: f64, change: f64, rank: usize) -> SweepRecord {
        SweepRecord {
            sweep,
            validation_error: err,
            change,
            max_rank: rank,
            pivots_added: 0,
            evals: 0,
            seconds: 0.0,
        }
    }

    const RULE: StopRule = StopRule {
        tolerance: 1e-6,
        stall_tolerance: 1e-10,
        stall_sweeps: 3,
        max_rank: 8,
        max_sweeps: 5,
    };

    #[test]
    fn empty_history_continues() {
        assert_eq!(decide(&[], &RULE), None);
    }

    #[test]
    fn each_reason() {
        assert_eq!(
            decide(&[rec(1, 1e-7, f64::INFINITY, 3)], &RULE),
            Some(StopReason::Converged)
        );
        assert_eq!(
            decide(&[rec(1, 1e-2, 1.0, 3), rec(2, 1e-2, 1e-12, 3)], &RULE),
            Some(StopReason::Stalled)
        );
        assert_eq!(
            decide(&[rec(1, 1e-2, 1.0, 8), rec(2, 0.9e-2, 1e-3, 8)], &RULE),
            Some(StopReason::MaxRank)
        );
        assert_eq!(
            decide(&[rec(5, 1e-2, 1e-3, 4)], &RULE),
            Some(StopReason::MaxSweeps)
        );
        assert_eq!(
            decide(&[rec(1, 1e-2, 1.0, 8), rec(2, 1e-3, 1e-3, 8)], &RULE),
            None,
            "still improving"
        );
    }

    #[test]
    fn no_progress_window_stalls() {
        let h: Vec<_> = [1e-2, 5e-3, 4.8e-3, 4.9e-3, 4.7e-3]
            .iter()
            .enumerate()
            .map(|(s, &e)| rec(s + 1, e, 1e-3, 4))
            .collect();
        assert_eq!(decide(&h[..4], &RULE), None);
        assert_eq!(decide(&h, &RULE), Some(StopReason::Stalled));
    }

    #[test]
    fn new_pivots_prevent_stall() {
        let mut r = rec(2, 1e-2, 0.0, 3);
        r.pivots_added = 1;
        assert_eq!(decide(&[rec(1, 1e-2, 1.0, 3), r], &RULE), None);
    }

    #[test]
    fn converged_wins_over_max_sweeps() {
        assert_eq!(
            decide(&[rec(5, 1e-9, 0.0, 8)], &RULE),
            Some(StopReason::Converged)
        );
    }
}
