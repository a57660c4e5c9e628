//! The convergence chart of `tt cross --plot`: the validation error after each sweep
//! against the evaluations spent, on a logarithmic axis, with the target tolerance.

use super::figure::{Color, Figure, MarkerStyle, Stroke, PALETTE};

/// One sweep of a cross.
pub struct SweepPoint {
    /// Function evaluations so far.
    pub evals: f64,
    /// Relative validation error after the sweep.
    pub error: f64,
    /// Largest rank after the sweep.
    pub max_rank: usize,
}

/// The chart: one marker per sweep (labelled with its number and rank), joined in order, and
/// the target tolerance as a dashed line, so that even a single sweep reads as "this far
/// below (or above) the target".
pub fn convergence_chart(title: &str, sweeps: &[SweepPoint], tolerance: f64) -> Figure {
    let xs: Vec<f64> = sweeps.iter().map(|p| p.evals).collect();
    let ys: Vec<f64> = sweeps.iter().map(|p| p.error).collect();
    let xmax = xs
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let mut fig = Figure::new(title, "function evaluations", "relative validation error")
        .size(720.0, 460.0)
        .log_y(true)
        .x_range(0.0, if xmax > 0.0 { 1.08 * xmax } else { 1.0 });
    let blue = PALETTE[0];
    fig.line(&xs, &ys, blue, "");
    fig.markers(
        &xs,
        &ys,
        MarkerStyle {
            opacity: 1.0,
            outline: Some(Color(255, 255, 255)),
            ..MarkerStyle::dots(blue, 4.5)
        },
        "validation error after each sweep",
    );
    if tolerance.is_finite() && tolerance > 0.0 {
        fig.hline(
            tolerance,
            Stroke::dashed(PALETTE[3]),
            &format!("target (--tol {})", super::axis::tick_label(tolerance)),
        );
    }
    // Label every sweep when there are few, otherwise about eight of them and the last.
    let every = sweeps.len().div_ceil(8).max(1);
    for (i, p) in sweeps.iter().enumerate() {
        if i % every == 0 || i + 1 == sweeps.len() {
            fig.note(
                p.evals,
                p.error,
                &format!("sweep {}, rank {}", i + 1, p.max_rank),
            );
        }
    }
    fig
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_sweep_is_a_marker_against_the_target() {
        let fig = convergence_chart(
            "TT-cross of f: converged after 1 sweep",
            &[SweepPoint {
                evals: 13690.0,
                error: 7e-14,
                max_rank: 3,
            }],
            1e-8,
        );
        let svg = super::super::render::document(&[fig], 1).svg;
        assert!(svg.contains("1 sweep") && svg.contains("sweep 1, rank 3"));
        assert!(svg.contains("target (--tol 1e-8)"));
        assert!(svg.contains("stroke-dasharray"));
        // The axis spans the point and the target: 10^-14 .. 10^-8.
        assert!(svg.contains("10⁻¹⁴") && svg.contains("10⁻⁸"));
    }
}
