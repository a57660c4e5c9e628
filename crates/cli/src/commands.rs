//! The subcommands. Each parses and validates its arguments, runs the library, prints a human
//! summary, and with `--json` one JSON object as the last line of stdout.

use crate::args::*;
use crate::plot;
use crate::progress::Bar;
use anyhow::{bail, Context, Result};
use serde_json::json;
use std::path::Path;
use std::time::Instant;
use tensortrain::cross::{self, CrossParams, Method, StopReason};
use tensortrain::func::BatchFn;
use tensortrain::io::{self, Model};
use tensortrain::testfns;
use tensortrain::{Axis, Domain, Interp};
use tensortrain::func::expr::Expr;

/// `println!` that treats a closed stdout (e.g. `tt info m.ttm | head`) as a normal end of
/// output instead of a panic.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let mut out = std::io::stdout().lock();
        if let Err(e) = writeln!(out, $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
            eprintln!("error: cannot write to stdout: {e}");
            std::process::exit(1);
        }
    }};
}

/// Invalid arguments: exit code 2.
#[derive(Debug)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

pub(crate) fn usage(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(UsageError(msg.into()))
}

/// Library errors that come from the caller's arguments are usage errors (exit code 2).
pub(crate) fn lib_err(e: tensortrain::Error) -> anyhow::Error {
    match e {
        tensortrain::Error::InvalidParam { .. } | tensortrain::Error::Shape(_) => {
            usage(e.to_string())
        }
        other => anyhow::Error::new(other),
    }
}

pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Cross(a) => cmd_cross(a),
        Command::Demo(a) => cmd_demo(a),
        Command::Info(a) => cmd_info(a),
        Command::Eval(a) => cmd_eval(a),
        Command::Round(a) => cmd_round(a),
        Command::Convert(a) => cmd_convert(a),
        Command::Functions(a) => cmd_functions(a),
        Command::Sample(a) => crate::ttgo_cmd::cmd_sample(a),
        Command::Optimize(a) => crate::ttgo_cmd::cmd_optimize(a),
        Command::Plot(a) => crate::ttgo_cmd::cmd_plot(a),
        Command::Search(a) => crate::ttgo_cmd::cmd_search(a),
        Command::Benchmark(a) => crate::ttgo_bench::cmd_benchmark(a),
        Command::Ergodic(a) => crate::ergodic::run(a),
    }
}

/// A comma-separated list of numbers.
pub(crate) fn parse_list<T: std::str::FromStr>(s: &str, name: &str) -> Result<Vec<T>> {
    s.split(',')
        .filter(|t| !t.trim().is_empty())
        .map(|t| {
            t.trim()
                .parse::<T>()
                .map_err(|_| usage(format!("{name}: '{}' is not a number (in '{s}')", t.trim())))
        })
        .collect()
}

fn parse_bounds(s: &str) -> Result<(f64, f64)> {
    let (lo, hi) = s
        .split_once(':')
        .ok_or_else(|| usage(format!("--bounds expects LO:HI, got '{s}'")))?;
    let p = |v: &str| {
        v.trim()
            .parse::<f64>()
            .map_err(|_| usage(format!("--bounds: '{v}' is not a number (in '{s}')")))
    };
    let (lo, hi) = (p(lo)?, p(hi)?);
    if !(lo.is_finite() && hi.is_finite()) || lo >= hi {
        return Err(usage(format!(
            "--bounds {s}: need finite LO < HI (swap them if inverted)"
        )));
    }
    Ok((lo, hi))
}

/// Per-axis values from an option given once (all axes) or `dim` times.
fn per_axis<T: Clone>(
    vals: &[T],
    dim: usize,
    name: &str,
    default: impl Fn(usize) -> T,
) -> Result<Vec<T>> {
    match vals.len() {
        0 => Ok((0..dim).map(default).collect()),
        1 => Ok(vec![vals[0].clone(); dim]),
        n if n == dim => Ok(vals.to_vec()),
        n => Err(usage(format!(
            "{name} given {n} times: give it once (all axes) or --dim = {dim} times (one per axis)"
        ))),
    }
}

pub(crate) fn build_domain(
    dim: usize,
    bounds: &[String],
    grid: &[usize],
    kind: AxisKindArg,
    default_bounds: &[(f64, f64)],
    default_grid: usize,
) -> Result<Domain> {
    let parsed: Vec<(f64, f64)> = bounds
        .iter()
        .map(|s| parse_bounds(s))
        .collect::<Result<_>>()?;
    let bounds = per_axis(&parsed, dim, "--bounds", |k| default_bounds[k])?;
    let grid = per_axis(grid, dim, "--grid", |_| default_grid)?;
    let axes = bounds
        .iter()
        .zip(&grid)
        .map(|(&(lo, hi), &n)| match kind {
            AxisKindArg::Uniform => Axis::uniform(lo, hi, n),
            AxisKindArg::Chebyshev => Axis::chebyshev(lo, hi, n),
            AxisKindArg::GaussLegendre => Axis::gauss_legendre(lo, hi, n),
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(lib_err)?;
    Domain::new(axes).map_err(lib_err)
}

pub fn load_model(path: &Path) -> Result<Model> {
    let m = if has_ext(path, "npz") {
        io::import_npz(path)
    } else {
        io::load(path)
    };
    m.with_context(|| format!("cannot read model '{}'", path.display()))
}

pub fn save_model(model: &Model, path: &Path) -> Result<()> {
    let r = if has_ext(path, "npz") {
        io::export_npz(model, path)
    } else {
        io::save(model, path)
    };
    r.with_context(|| format!("cannot write model '{}'", path.display()))
}

pub(crate) fn has_ext(path: &Path, ext: &str) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

fn stop_name(s: StopReason) -> &'static str {
    match s {
        StopReason::Converged => "converged",
        StopReason::Stalled => "stalled",
        StopReason::MaxRank => "max_rank",
        StopReason::MaxSweeps => "max_sweeps",
        StopReason::MaxEvals => "max_evals",
        StopReason::Observer => "observer",
        #[allow(unreachable_patterns)]
        _ => "other",
    }
}

struct CrossJob<'a> {
    f: &'a dyn BatchFn,
    label: String,
    domain: Domain,
    params: CrossParams,
    output: &'a Path,
    plot: Option<&'a Path>,
    json: bool,
}

fn run_cross(job: CrossJob<'_>) -> Result<()> {
    let start = Instant::now();
    let mut bar = Bar::new(job.params.max_sweeps);
    let result = cross::cross_on_domain(&job.domain, job.f, &job.params, Some(&mut bar));
    bar.finish();
    let (tt, report) = result.map_err(lib_err)?;
    if report.sweeps == 0 {
        eprintln!(
            "warning: the evaluation budget ({} evaluations) ran out before the first sweep \
             finished, so the model is zero; raise --max-evals",
            report.evals
        );
    }
    let model = Model::new(tt, job.domain).map_err(lib_err)?;
    save_model(&model, job.output)?;
    let seconds = start.elapsed().as_secs_f64();
    let tt = &model.tt;
    outln!(
        "{}: d = {}, ranks {:?}, {} parameters",
        job.label,
        tt.ndim(),
        tt.ranks(),
        tt.num_params()
    );
    outln!(
        "stop: {} after {} sweeps; {} evaluations ({} cache hits); validation error {:.3e}; {:.3} s",
        stop_name(report.stop),
        report.sweeps,
        report.evals,
        report.cache_hits,
        report.validation_error,
        report.seconds
    );
    outln!("wrote {}", job.output.display());
    if let Some(path) = job.plot {
        let pts: Vec<plot::Point> = report
            .history
            .iter()
            .map(|h| plot::Point {
                x: h.evals as f64,
                y: h.validation_error,
                label: format!("r={}", h.max_rank),
            })
            .collect();
        let svg = plot::log_line_chart(
            &format!("TT-cross of {}", job.label),
            "function evaluations",
            "relative validation error",
            &pts,
        );
        for written in plot::save_svg(&svg, path)? {
            outln!("wrote {}", written.display());
        }
    }
    if job.json {
        let v = json!({
            "function": job.label,
            "output": job.output.display().to_string(),
            "ndim": tt.ndim(),
            "modes": tt.modes(),
            "evals": report.evals,
            "cache_hits": report.cache_hits,
            "sweeps": report.sweeps,
            "ranks": report.ranks,
            "max_rank": tt.max_rank(),
            "parameters": tt.num_params(),
            "validation_error": report.validation_error,
            "stop": stop_name(report.stop),
            "seconds": report.seconds,
            "total_seconds": seconds,
            "history": report.history.iter().map(|h| json!({
                "sweep": h.sweep,
                "validation_error": h.validation_error,
                "change": h.change,
                "max_rank": h.max_rank,
                "pivots_added": h.pivots_added,
                "evals": h.evals,
                "seconds": h.seconds,
            })).collect::<Vec<_>>(),
        });
        outln!("{v}");
    }
    Ok(())
}

fn cross_params(a: &CrossArgs) -> Result<CrossParams> {
    let mut p = CrossParams {
        tolerance: a.tol,
        max_rank: a.max_rank,
        seed: a.seed,
        ..CrossParams::default()
    };
    if let Some(m) = a.max_evals {
        p.max_evals = m;
    }
    if let Some(k) = a.kick_rank {
        p.kick_rank = k;
    }
    if let Some(v) = a.start_pivots {
        p.start_pivots = Some(v);
    }
    if let Some(v) = a.validation_size {
        p.validation_size = v;
    }
    if let Some(s) = a.max_sweeps {
        p.max_sweeps = s;
    }
    if let Some(m) = a.method {
        p.method = match m {
            MethodArg::TwoSite => Method::TwoSite,
            MethodArg::OneSite => Method::OneSite,
        };
    }
    if !(a.tol.is_finite() && a.tol > 0.0) {
        return Err(usage(format!(
            "--tol must be a positive number, got {}",
            a.tol
        )));
    }
    Ok(p)
}

fn cmd_cross(a: CrossArgs) -> Result<()> {
    if a.dim == 0 {
        return Err(usage("--dim must be at least 1"));
    }
    let params = cross_params(&a)?;
    if let Some(name) = &a.function {
        let f = testfns::by_name(name, a.dim).map_err(lib_err)?;
        let domain = build_domain(a.dim, &a.bounds, &a.grid, a.axis, &f.bounds(), 64)?;
        run_cross(CrossJob {
            f: f.as_ref(),
            label: name.clone(),
            domain,
            params,
            output: &a.output,
            plot: a.plot.as_deref(),
            json: a.json,
        })
    } else {
        let src = a
            .expr
            .as_deref()
            .ok_or_else(|| usage("give --function or --expr"))?;
        let f = Expr::parse(src, a.dim).map_err(|e| usage(format!("--expr: {e}")))?;
        let domain = build_domain(
            a.dim,
            &a.bounds,
            &a.grid,
            a.axis,
            &vec![(-1.0, 1.0); a.dim],
            64,
        )?;
        run_cross(CrossJob {
            f: &f,
            label: src.to_string(),
            domain,
            params,
            output: &a.output,
            plot: a.plot.as_deref(),
            json: a.json,
        })
    }
}

fn cmd_demo(a: DemoArgs) -> Result<()> {
    let name = "gmm";
    let dim = 10;
    let f = testfns::by_name(name, dim).map_err(lib_err)?;
    let domain = build_domain(dim, &[], &[64], AxisKindArg::Uniform, &f.bounds(), 64)?;
    outln!("demo: TT-cross of a {dim}-D Gaussian mixture on a 64^{dim} grid");
    run_cross(CrossJob {
        f: f.as_ref(),
        label: name.into(),
        domain,
        params: CrossParams {
            tolerance: 1e-6,
            ..CrossParams::default()
        },
        output: &a.output,
        plot: None,
        json: a.json,
    })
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
    }
}

fn axis_text(a: &Axis) -> String {
    match a {
        Axis::Uniform { lo, hi, n } => format!("uniform [{lo}, {hi}] x {n}"),
        Axis::Chebyshev { lo, hi, n } => format!("chebyshev [{lo}, {hi}] x {n}"),
        Axis::GaussLegendre { lo, hi, n } => format!("gauss-legendre [{lo}, {hi}] x {n}"),
        Axis::Points(p) => format!("points [{}, {}] x {}", p[0], p[p.len() - 1], p.len()),
        Axis::Discrete(k) => format!("discrete {k}"),
    }
}

fn cmd_info(a: InfoArgs) -> Result<()> {
    let m = load_model(&a.model)?;
    let tt = &m.tt;
    let norm = tt.norm();
    outln!("model: {}", a.model.display());
    outln!("ndim: {}", tt.ndim());
    outln!("modes: {:?}", tt.modes());
    outln!("ranks: {:?} (max {})", tt.ranks(), tt.max_rank());
    outln!("parameters: {}", tt.num_params());
    outln!("norm: {norm:.6e}");
    for (k, ax) in m.domain.axes().iter().enumerate() {
        outln!("axis {k}: {}", axis_text(ax));
    }
    for (key, value) in &m.metadata {
        outln!("{key}: {value}");
    }
    if a.json {
        let axes: Vec<_> = m.domain.axes().iter().map(axis_json).collect();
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
                "metadata": m.metadata,
            })
        );
    }
    Ok(())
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

fn read_table(path: &Path) -> Result<(usize, usize, Vec<f64>)> {
    if has_ext(path, "npy") {
        let (shape, data) =
            io::npy::read_npy(path).with_context(|| format!("cannot read '{}'", path.display()))?;
        match shape.len() {
            1 => Ok((shape[0], 1, data)),
            2 => Ok((shape[0], shape[1], data)),
            n => bail!(
                "'{}' holds a {n}-dimensional array; give a 2-D (rows x D) array",
                path.display()
            ),
        }
    } else {
        io::csv::read_csv(path).with_context(|| format!("cannot read '{}'", path.display()))
    }
}

fn cmd_eval(a: EvalArgs) -> Result<()> {
    let m = load_model(&a.model)?;
    let d = m.tt.ndim();
    let interp = match a.interp {
        InterpArg::Nearest => Interp::Nearest,
        InterpArg::Linear => Interp::Linear,
        InterpArg::Cubic => Interp::Cubic,
    };
    let (values, rows) = if let Some(s) = &a.indices {
        let idx = flatten_rows(parse_rows::<usize>(s, "--indices")?, d, "--indices")?;
        (m.tt.try_eval_batch(&idx).map_err(lib_err)?, idx.len() / d)
    } else if let Some(s) = &a.points {
        let x = flatten_rows(parse_rows::<f64>(s, "--points")?, d, "--points")?;
        (
            m.tt.eval_points(&m.domain, &x, interp).map_err(lib_err)?,
            x.len() / d,
        )
    } else if let Some(p) = &a.input {
        let (rows, cols, data) = read_table(p)?;
        if cols != d {
            return Err(usage(format!(
                "'{}' has {cols} columns but the model has {d} axes",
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
            (m.tt.try_eval_batch(&idx).map_err(lib_err)?, rows)
        } else {
            (
                m.tt.eval_points(&m.domain, &data, interp)
                    .map_err(lib_err)?,
                rows,
            )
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
        for v in &values {
            outln!("{v:e}");
        }
    }
    if a.json {
        outln!("{}", json!({ "values": values }));
    }
    Ok(())
}

fn cmd_round(a: RoundArgs) -> Result<()> {
    let m = load_model(&a.model)?;
    let start = Instant::now();
    let before = m.tt.ranks().to_vec();
    let rounded =
        m.tt.round(a.tol, a.max_rank.unwrap_or(usize::MAX))
            .map_err(lib_err)?;
    let seconds = start.elapsed().as_secs_f64();
    let rel_change = {
        let diff = rounded.sub(&m.tt).map_err(lib_err)?;
        let n = m.tt.norm();
        if n > 0.0 {
            diff.norm() / n
        } else {
            0.0
        }
    };
    outln!("ranks {:?} -> {:?}", before, rounded.ranks());
    outln!(
        "parameters {} -> {}; relative change {rel_change:.3e}; {seconds:.4} s",
        m.tt.num_params(),
        rounded.num_params()
    );
    let out = Model::new(rounded, m.domain).map_err(lib_err)?;
    save_model(&out, &a.output)?;
    outln!("wrote {}", a.output.display());
    if a.json {
        outln!(
            "{}",
            json!({
                "ranks_before": before,
                "ranks": out.tt.ranks(),
                "parameters": out.tt.num_params(),
                "relative_change": rel_change,
                "seconds": seconds,
            })
        );
    }
    Ok(())
}

fn cmd_convert(a: ConvertArgs) -> Result<()> {
    for p in [&a.input, &a.output] {
        if !(has_ext(p, "npz") || has_ext(p, "ttm")) {
            return Err(usage(format!(
                "'{}': use the extension .ttm (native) or .npz (numpy)",
                p.display()
            )));
        }
    }
    let m = load_model(&a.input)?;
    save_model(&m, &a.output)?;
    outln!("wrote {}", a.output.display());
    Ok(())
}

fn cmd_functions(a: FunctionsArgs) -> Result<()> {
    let mut list = Vec::new();
    for name in testfns::NAMES {
        match testfns::by_name(name, a.dim) {
            Ok(f) => {
                let b = f.bounds();
                let opt = f.optimum();
                if !a.json {
                    let dom = b
                        .first()
                        .map(|(lo, hi)| format!("[{lo}, {hi}]^{}", a.dim))
                        .unwrap_or_default();
                    let o = opt
                        .as_ref()
                        .map(|(_, v)| format!("minimum {v}"))
                        .unwrap_or_else(|| "minimum unknown".into());
                    outln!("{name:<16} {dom:<28} {o}");
                }
                list.push(json!({
                    "name": name,
                    "bounds": b,
                    "argmin": opt.as_ref().map(|o| o.0.clone()),
                    "minimum": opt.as_ref().map(|o| o.1),
                }));
            }
            Err(e) => {
                if !a.json {
                    outln!("{name:<16} (not available in {} dimensions: {e})", a.dim);
                }
            }
        }
    }
    if a.json {
        outln!("{}", json!({ "functions": list }));
    }
    Ok(())
}
