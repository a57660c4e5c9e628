//! `tt eval`: evaluate a model at points or multi-indices (a density fitted by
//! `tt fit --density` gives its normalized `p(x)` at points).

use crate::common::{has_ext, lib_err, load_model, num_full, outln, read_table, usage};
use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use serde_json::json;
use std::path::PathBuf;
use tensortrain::io;
use tensortrain::Interp;

/// `--interp`.
#[derive(Copy, Clone, Debug, ValueEnum)]
pub enum InterpArg {
    /// Nearest grid node.
    Nearest,
    /// Piecewise linear.
    Linear,
    /// Cubic Catmull-Rom.
    Cubic,
}

/// Arguments of `tt eval`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct EvalArgs {
    /// Model file (.ttm or .npz).
    pub model: PathBuf,
    /// Points as "x0,x1,..;x0,x1,.." (semicolon between points).
    #[arg(long, allow_hyphen_values = true, conflicts_with_all = ["indices", "input"])]
    pub points: Option<String>,
    /// Multi-indices as "i0,i1,..;i0,i1,..".
    #[arg(long, conflicts_with = "input")]
    pub indices: Option<String>,
    /// A .npy or .csv file with one point (or multi-index, with --as-indices) per row.
    #[arg(long)]
    pub input: Option<PathBuf>,
    /// Read --input rows as multi-indices instead of points.
    #[arg(long, requires = "input")]
    pub as_indices: bool,
    /// Interpolation along continuous axes.
    #[arg(long, value_enum, default_value = "linear")]
    pub interp: InterpArg,
    /// Write the values to a .npy or .csv file instead of stdout (full precision; stdout shows
    /// six significant digits, --json all of them).
    #[arg(long, short = 'o')]
    pub output: Option<PathBuf>,
    /// Evaluate points outside the model's bounds by extending it (polynomial, spline and
    /// Fourier bases continue; nodal axes extend their end segment) instead of refusing them.
    /// Discrete coordinates must still be categories.
    #[arg(long)]
    pub extrapolate: bool,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

/// The values of a model at points: `F(x)`, or for a fitted density (`tt fit --density`)
/// the normalized `p(x) = F(x)^2 / Z`; with `extrapolate`, points outside the bounds are
/// evaluated by the model's continuation.
fn point_values(
    m: &tensortrain::TtFunction,
    x: &[f64],
    interp: Interp,
    extrapolate: bool,
) -> Result<Vec<f64>> {
    let d = m.ndim();
    let density = m.meta(tensortrain::fit::META_FIT_KIND) == Some("density");
    let mut v = if extrapolate {
        for (i, &c) in x.iter().enumerate() {
            let axis = m.domain().axis(i % d);
            let ok = if axis.is_discrete() {
                c >= 0.0 && c.fract() == 0.0 && c < axis.len() as f64
            } else {
                c.is_finite()
            };
            if !ok {
                return Err(usage(format!(
                    "row {} column {}: {c} is not {}",
                    i / d,
                    i % d,
                    if axis.is_discrete() {
                        "a category of its discrete axis"
                    } else {
                        "a finite number"
                    }
                )));
            }
        }
        let r = m.tt().max_rank();
        let (mut s0, mut s1) = (vec![0.0; r], vec![0.0; r]);
        x.chunks_exact(d)
            .map(|p| {
                m.tt()
                    .eval_point_with(m.domain(), p, interp, &mut s0, &mut s1)
            })
            .collect()
    } else {
        m.tt()
            .eval_points(m.domain(), x, interp)
            .map_err(|e| match e {
                // --extrapolate takes finite coordinates only: no hint for NaN or inf.
                tensortrain::Error::OutOfDomain(msg) if x.iter().all(|c| c.is_finite()) => usage(
                    format!("{msg} (give --extrapolate to evaluate outside the model's bounds)"),
                ),
                tensortrain::Error::OutOfDomain(msg) => usage(msg),
                e => lib_err(e),
            })?
    };
    if let Some(i) = v.iter().position(|f| !f.is_finite()) {
        let (row, value) = (&x[i * d..(i + 1) * d], v[i]);
        let msg = format!("row {i} (point {row:?}): the model's value is {value}");
        return Err(if extrapolate {
            usage(format!(
                "{msg}: the point is too far outside the bounds for the model's continuation; \
                 give points nearer the bounds"
            ))
        } else {
            anyhow::anyhow!("{msg}: the model's cores overflow there")
        });
    }
    if density {
        let z = m.squared_integral().map_err(lib_err)?;
        v.iter_mut().for_each(|f| *f = *f * *f / z);
    }
    Ok(v)
}

/// Parse "a,b,c;d,e,f" into rows.
fn parse_rows<T: std::str::FromStr>(s: &str, what: &str) -> Result<Vec<Vec<T>>> {
    s.split(';')
        .filter(|r| !r.trim().is_empty())
        .enumerate()
        .map(|(i, row)| {
            row.split(',')
                .map(|v| {
                    v.trim().parse::<T>().map_err(|_| {
                        usage(format!(
                            "{what}: row {i}: '{}' is not a valid number",
                            v.trim()
                        ))
                    })
                })
                .collect()
        })
        .collect()
}

fn flatten_rows<T: Copy>(rows: Vec<Vec<T>>, d: usize, what: &str) -> Result<Vec<T>> {
    if rows.is_empty() {
        return Err(usage(format!(
            "{what}: no rows given (values separated by ',', rows by ';', e.g. \"0.1,0.2;0.3,0.4\")"
        )));
    }
    let mut out = Vec::with_capacity(rows.len() * d);
    for (i, r) in rows.iter().enumerate() {
        if r.len() != d {
            return Err(usage(format!(
                "{what}: row {i} has {} values but the model has {d} axes",
                r.len()
            )));
        }
        out.extend_from_slice(r);
    }
    Ok(out)
}

/// Runs `tt eval`.
///
/// # Errors
/// Usage errors for malformed points, indices or tables; the files' errors.
pub fn run(a: EvalArgs) -> Result<()> {
    if let Some(out) = &a.output {
        crate::common::check_table_path(out, "--output")?;
    }
    let m = load_model(&a.model)?;
    let d = m.tt().ndim();
    let interp = match a.interp {
        InterpArg::Nearest => Interp::Nearest,
        InterpArg::Linear => Interp::Linear,
        InterpArg::Cubic => Interp::Cubic,
    };
    let (values, rows) = if let Some(s) = &a.indices {
        let idx = flatten_rows(parse_rows::<usize>(s, "--indices")?, d, "--indices")?;
        (m.tt().try_eval_batch(&idx).map_err(lib_err)?, idx.len() / d)
    } else if let Some(s) = &a.points {
        let x = flatten_rows(parse_rows::<f64>(s, "--points")?, d, "--points")?;
        (point_values(&m, &x, interp, a.extrapolate)?, x.len() / d)
    } else if let Some(p) = &a.input {
        let (shape, data) = read_table(p, "--input")?;
        // A 1-D array is a column: one value per row.
        let (rows, cols) = (shape[0], shape.get(1).copied().unwrap_or(1));
        if cols != d {
            return Err(usage(format!(
                "--input '{}' has {cols} columns but the model has {d} axes",
                p.display()
            )));
        }
        if a.as_indices {
            let idx = data
                .iter()
                .enumerate()
                .map(|(i, &v)| {
                    if v >= 0.0 && v.fract() == 0.0 && v < usize::MAX as f64 {
                        Ok(v as usize)
                    } else {
                        Err(usage(format!(
                            "row {} column {}: {v} is not a valid index",
                            i / d,
                            i % d
                        )))
                    }
                })
                .collect::<Result<Vec<_>>>()?;
            (m.tt().try_eval_batch(&idx).map_err(lib_err)?, rows)
        } else {
            (point_values(&m, &data, interp, a.extrapolate)?, rows)
        }
    } else {
        return Err(usage("give --points, --indices or --input"));
    };
    if let Some(out) = &a.output {
        if has_ext(out, "npy") {
            io::npy::write_npy_f64(out, &[rows], &values)
        } else {
            let text: String = values.iter().map(|v| format!("{v:e}\n")).collect();
            std::fs::write(out, text).map_err(tensortrain::Error::from)
        }
        .with_context(|| format!("cannot write '{}'", out.display()))?;
        outln!("wrote {} values to {}", values.len(), out.display());
    } else if !a.json {
        for &v in &values {
            outln!("{}", num_full(v));
        }
    }
    if a.json {
        outln!("{}", json!({ "values": values }));
    }
    Ok(())
}
