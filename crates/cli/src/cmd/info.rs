//! `tt info`: a model's dimensions, modes, ranks, parameter count, norm and axes.

use crate::common::{load_model, num_full, outln};
use anyhow::Result;
use clap::Args;
use serde_json::json;
use std::path::PathBuf;
use tensortrain::Axis;

/// Arguments of `tt info`.
#[derive(Args, Debug)]
pub struct InfoArgs {
    /// Model file (.ttm or .npz).
    pub model: PathBuf,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

fn axis_json(a: &Axis) -> serde_json::Value {
    match a {
        Axis::Uniform { lo, hi, n } => json!({"kind": "uniform", "lo": lo, "hi": hi, "n": n}),
        Axis::Chebyshev { lo, hi, n } => json!({"kind": "chebyshev", "lo": lo, "hi": hi, "n": n}),
        Axis::GaussLegendre { lo, hi, n } => {
            json!({"kind": "gauss-legendre", "lo": lo, "hi": hi, "n": n})
        }
        Axis::Points(p) => {
            json!({"kind": "points", "n": p.len(), "lo": p[0], "hi": p[p.len() - 1]})
        }
        Axis::Discrete(k) => json!({"kind": "discrete", "n": k}),
        Axis::Basis(b) => {
            let mut j = json!({"kind": b.kind().name(), "basis": true, "lo": b.lo(),
                               "hi": b.hi(), "n": b.len()});
            if let tensortrain::basis::BasisKind::BSpline { degree } = b.kind() {
                j["degree"] = json!(degree);
            }
            j
        }
    }
}

fn axis_text(a: &Axis) -> String {
    let b = |lo: f64, hi: f64| format!("[{}, {}]", num_full(lo), num_full(hi));
    match a {
        Axis::Uniform { lo, hi, n } => format!("uniform {}, {n} nodes", b(*lo, *hi)),
        Axis::Chebyshev { lo, hi, n } => format!("chebyshev {}, {n} nodes", b(*lo, *hi)),
        Axis::GaussLegendre { lo, hi, n } => {
            format!("gauss-legendre {}, {n} nodes", b(*lo, *hi))
        }
        Axis::Points(p) => format!("points {}, {} nodes", b(p[0], p[p.len() - 1]), p.len()),
        Axis::Discrete(k) => format!("discrete, {k} values"),
        Axis::Basis(bs) => {
            let deg = match bs.kind() {
                tensortrain::basis::BasisKind::BSpline { degree } => format!(" degree {degree}"),
                _ => String::new(),
            };
            format!(
                "{}{deg} basis {}, {} functions",
                bs.kind().name(),
                b(bs.lo(), bs.hi()),
                bs.len()
            )
        }
    }
}

/// Runs `tt info`.
///
/// # Errors
/// The model file's errors.
pub fn run(a: InfoArgs) -> Result<()> {
    let m = load_model(&a.model)?;
    let tt = m.tt();
    let norm = tt.norm();
    outln!("model: {}", a.model.display());
    outln!("ndim: {}", tt.ndim());
    outln!("modes: {:?}", tt.modes());
    outln!("ranks: {:?} (max {})", tt.ranks(), tt.max_rank());
    outln!("parameters: {}", tt.num_params());
    outln!("norm: {}", num_full(norm));
    for (k, ax) in m.domain().axes().iter().enumerate() {
        outln!("axis {k}: {}", axis_text(ax));
    }
    for (key, value) in m.metadata() {
        outln!("{key}: {value}");
    }
    if a.json {
        let axes: Vec<_> = m.domain().axes().iter().map(axis_json).collect();
        outln!(
            "{}",
            json!({
                "ndim": tt.ndim(),
                "modes": tt.modes(),
                "ranks": tt.ranks(),
                "max_rank": tt.max_rank(),
                "parameters": tt.num_params(),
                "norm": norm,
                "axes": axes,
                "metadata": m.metadata(),
            })
        );
    }
    Ok(())
}
