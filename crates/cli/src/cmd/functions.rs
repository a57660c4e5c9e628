//! `tt functions`: the built-in test functions with their standard domains and known optima.

use crate::common::output::DIGITS_FULL;
use crate::common::{num_full, num_sig, outln, usage};
use anyhow::Result;
use clap::Args;
use serde_json::json;
use tensortrain::testfns::{self, KnownOptimum, TestFunction};

/// Arguments of `tt functions`.
#[derive(Args, Debug)]
pub struct FunctionsArgs {
    /// Number of variables to describe the functions in (a function that needs another
    /// number is shown in the smallest it takes, marked with its d).
    #[arg(long, short = 'd', default_value_t = 2)]
    pub dim: usize,
    /// Print one JSON object as the last line of stdout (only the functions available in
    /// --dim variables).
    #[arg(long)]
    pub json: bool,
}

/// The largest number of variables tried for a function that does not take `--dim`.
const FALLBACK_DIMS: usize = 8;

/// The domain per axis, runs of equal axes compressed: `[-1.5, 1.5] x [50, 150] x [-2, 2]^2`.
pub fn domain_text(bounds: &[(f64, f64)]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < bounds.len() {
        let mut j = i + 1;
        while j < bounds.len() && bounds[j] == bounds[i] {
            j += 1;
        }
        let (lo, hi) = bounds[i];
        let run = j - i;
        let axis = format!("[{}, {}]", num_full(lo), num_full(hi));
        parts.push(if run > 1 {
            format!("{axis}^{run}")
        } else {
            axis
        });
        i = j;
    }
    parts.join(" x ")
}

/// A point, compactly: all of it up to four coordinates, `(v, .., v)` when all are equal,
/// otherwise the first three and the last.
pub fn point_text(x: &[f64]) -> String {
    let f = |v: f64| num_sig(v, DIGITS_FULL);
    let items: Vec<String> = if x.len() <= 4 {
        x.iter().map(|&v| f(v)).collect()
    } else if x.iter().all(|&v| v == x[0]) {
        vec![f(x[0]), "..".into(), f(x[0])]
    } else {
        let mut v: Vec<String> = x[..3].iter().map(|&v| f(v)).collect();
        v.push("..".into());
        v.push(f(x[x.len() - 1]));
        v
    };
    format!("({})", items.join(", "))
}

/// What is known about the optimum, in words, and a note to print under it.
pub fn optimum_text(f: &dyn TestFunction) -> (String, Option<String>) {
    match f.global_optimum() {
        KnownOptimum::Minimum { x, value, note } => (
            format!("minimum {} at {}", num_full(value), point_text(&x)),
            note.map(str::to_string),
        ),
        KnownOptimum::Maximum { x, value } => (
            format!("maximum {} at {}", num_full(value), point_text(&x)),
            None,
        ),
        KnownOptimum::TaskDependent { rule } => {
            ("task-dependent".to_string(), Some(rule.to_string()))
        }
        KnownOptimum::Unknown if f.is_density() => {
            ("maximum not known in closed form".into(), None)
        }
        _ => ("minimum not known in closed form".into(), None),
    }
}

/// Runs `tt functions`.
///
/// # Errors
/// A usage error for `--dim 0`; a failure to write stdout.
pub fn run(a: FunctionsArgs) -> Result<()> {
    if a.dim == 0 {
        return Err(usage("--dim must be at least 1"));
    }
    let mut list = Vec::new();
    let mut rows: Vec<[String; 3]> = Vec::new();
    let mut notes: Vec<Option<String>> = Vec::new();
    for name in testfns::NAMES {
        let at_dim = testfns::by_name(name, a.dim);
        if let Ok(f) = &at_dim {
            let opt = f.optimum();
            list.push(json!({
                "name": name,
                "bounds": f.bounds(),
                "argmin": opt.as_ref().map(|o| o.0.clone()),
                "minimum": opt.as_ref().map(|o| o.1),
            }));
        }
        if a.json {
            continue;
        }
        // A function that does not take --dim is shown in the smallest number it takes.
        let shown = at_dim.map(|f| (f, None)).or_else(|e| {
            (1..=FALLBACK_DIMS)
                .find_map(|d| testfns::by_name(name, d).ok().map(|f| (f, Some(d))))
                .ok_or(e)
        });
        match shown {
            Ok((f, other_dim)) => {
                let mut dom = domain_text(&f.bounds());
                let mut extra = Vec::new();
                if let Some(d) = other_dim {
                    extra.push(format!("d = {d}"));
                }
                if f.task_dims() > 0 {
                    let t: Vec<String> = (0..f.task_dims()).map(|k| format!("x{k}")).collect();
                    extra.push(format!("task: {}", t.join(", ")));
                }
                if !extra.is_empty() {
                    dom = format!("{dom} ({})", extra.join("; "));
                }
                let (opt, note) = optimum_text(f.as_ref());
                rows.push([name.to_string(), dom, opt]);
                notes.push(note);
            }
            Err(e) => {
                rows.push([
                    name.to_string(),
                    format!("(not available: {e})"),
                    String::new(),
                ]);
                notes.push(None);
            }
        }
    }
    if a.json {
        outln!("{}", json!({ "functions": list }));
        return Ok(());
    }
    outln!(
        "Built-in test functions in d = {} variables (--dim D for another d; \"d = ..\" marks one \
         that needs a particular d), their standard domains per axis and known optima:",
        a.dim
    );
    let w0 = rows.iter().map(|r| r[0].chars().count()).max().unwrap_or(0);
    let w1 = rows.iter().map(|r| r[1].chars().count()).max().unwrap_or(0);
    outln!("{:<w0$}  {:<w1$}  optimum", "name", "domain");
    for (r, note) in rows.iter().zip(&notes) {
        outln!("{:<w0$}  {:<w1$}  {}", r[0], r[1], r[2]);
        if let Some(n) = note {
            outln!("{:<w0$}    {n}", "");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn domains_and_points_read_compactly() {
        assert_eq!(
            domain_text(&[(-1.5, 1.5), (50.0, 150.0), (-2.0, 2.0), (-2.0, 2.0)]),
            "[-1.5, 1.5] x [50, 150] x [-2, 2]^2"
        );
        assert_eq!(domain_text(&[(0.0, std::f64::consts::PI)]), "[0, 3.14159]");
        assert_eq!(domain_text(&[]), "");
        assert_eq!(point_text(&[3.0, 2.0]), "(3, 2)");
        assert_eq!(point_text(&[0.0; 10]), "(0, .., 0)");
        let q: Vec<f64> = (1..=10).map(|i| f64::from(i).sqrt()).collect();
        assert_eq!(point_text(&q), "(1, 1.41421, 1.73205, .., 3.16228)");
    }
}
