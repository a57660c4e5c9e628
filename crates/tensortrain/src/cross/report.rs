//! What a cross run returns besides the TT, with `Display`.

use super::{CrossReport, StopReason};
use std::fmt;

impl fmt::Display for StopReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            StopReason::Converged => "converged (validation error below tolerance)",
            StopReason::Stalled => "stalled (the TT stopped changing)",
            StopReason::MaxRank => "max rank reached without convergence",
            StopReason::MaxSweeps => "max sweeps reached",
            StopReason::MaxEvals => "evaluation budget exhausted",
            StopReason::Observer => "stopped by the observer",
        })
    }
}

impl fmt::Display for CrossReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let rmax = self.ranks.iter().copied().max().unwrap_or(0);
        writeln!(f, "stop:             {}", self.stop)?;
        writeln!(f, "sweeps:           {}", self.sweeps)?;
        writeln!(
            f,
            "evals:            {} (+{} cache hits)",
            self.evals, self.cache_hits
        )?;
        writeln!(f, "max rank:         {rmax} (ranks {:?})", self.ranks)?;
        writeln!(f, "validation error: {:.3e}", self.validation_error)?;
        write!(f, "seconds:          {:.3}", self.seconds)
    }
}
