//! The figures of `tt fit --plot` and the `--truth` error.

use super::FitArgs;
use crate::plot::{Figure, Shading, Stroke, PALETTE};
use anyhow::Result;
use tensortrain::fit::holdout;
use tensortrain::func::expr::Expr;

/// The learning curves and, for one input variable, the model over the data.
pub(super) fn figures(
    a: &FitArgs,
    report: &tensortrain::fit::FitReport,
    model: &tensortrain::TtFunction,
    x: &[f64],
    y: &[f64],
    d: usize,
    truth: Option<&Expr>,
) -> Result<Vec<Figure>> {
    let sweeps: Vec<f64> = report.history.iter().map(|h| h.sweep as f64).collect();
    let train: Vec<f64> = report.history.iter().map(|h| h.train).collect();
    let val: Vec<f64> = report.history.iter().map(|h| h.validation).collect();
    let (what, log) = if a.density {
        ("mean log-likelihood", false)
    } else {
        ("relative RMSE", true)
    };
    let mut curves = Figure::new("learning curves", "sweep", what)
        .size(640.0, 420.0)
        .log_y(log)
        .x_range(0.5, sweeps.len() as f64 + 0.5);
    curves.line(&sweeps, &train, PALETTE[0], "training");
    curves.line(&sweeps, &val, PALETTE[1], "validation");
    let mut figs = vec![curves];
    if d == 1 {
        let (lo, hi) = model.domain().axis(0).bounds();
        let grid: Vec<f64> = (0..400)
            .map(|i| lo + (hi - lo) * i as f64 / 399.0)
            .collect();
        let fitted =
            tensortrain::fit::fitted_values(model, &grid).map_err(crate::common::lib_err)?;
        let mut fig = Figure::new(
            if a.density {
                "fitted density"
            } else {
                "fitted model"
            },
            "x0",
            if a.density { "p(x0)" } else { "y" },
        )
        .size(640.0, 420.0)
        .x_range(lo, hi);
        // At most 2000 data points are drawn (every k-th row).
        let step = (x.len() / 2000).max(1);
        if a.density {
            // The data as a normalized histogram of 40 bins.
            let bins = 40;
            let mut h = vec![0.0; bins];
            for &v in x {
                let b = (((v - lo) / (hi - lo)) * bins as f64).floor() as usize;
                h[b.min(bins - 1)] += 1.0;
            }
            let w = (hi - lo) / bins as f64;
            let xs: Vec<f64> = (0..bins).map(|b| lo + (b as f64 + 0.5) * w).collect();
            let ys: Vec<f64> = h.iter().map(|c| c / (x.len() as f64 * w)).collect();
            fig.scatter(&xs, &ys, PALETTE[1], 3.0, "data (histogram)");
        } else {
            let xs: Vec<f64> = x.iter().step_by(step).copied().collect();
            let ys: Vec<f64> = y.iter().step_by(step).copied().collect();
            fig.scatter(&xs, &ys, PALETTE[1], 2.0, "data");
        }
        fig.line(&grid, &fitted, PALETTE[0], "TT model");
        draw_truth(&mut fig, truth, &grid, &grid);
        figs.push(fig);
    } else {
        figs.extend(slice_figures(a, model, x, y, d, truth)?);
    }
    Ok(figs)
}

/// Relative RMSE of the model against the true function on 10^4 uniform points of the
/// model's bounds (seeded by `--seed`).
pub(super) fn truth_error(model: &tensortrain::TtFunction, truth: &Expr, seed: u64) -> Result<f64> {
    use rand::{Rng, SeedableRng};
    let dom = model.domain();
    let d = dom.ndim();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x7275_7468);
    let count = 10_000;
    let pts: Vec<f64> = (0..count * d)
        .map(|i| {
            let axis = dom.axis(i % d);
            if axis.is_discrete() {
                rng.random_range(0..axis.len()) as f64
            } else {
                let (lo, hi) = axis.bounds();
                rng.random_range(lo..=hi)
            }
        })
        .collect();
    let fitted = tensortrain::fit::fitted_values(model, &pts).map_err(crate::common::lib_err)?;
    let mut tv = vec![0.0; count];
    truth.eval_batch(&pts, &mut tv);
    let (e, t) = fitted.iter().zip(&tv).fold((0.0, 0.0), |(e, t), (f, v)| {
        (e + (f - v).powi(2), t + v * v)
    });
    Ok(if t > 0.0 {
        (e / t).sqrt()
    } else {
        (e / count as f64).sqrt()
    })
}

/// The true function along a slice, dashed: `ts` the abscissae, `pts` the points (row-major).
fn draw_truth(fig: &mut Figure, truth: Option<&Expr>, ts: &[f64], pts: &[f64]) {
    if let Some(t) = truth {
        let mut tv = vec![0.0; ts.len()];
        t.eval_batch(pts, &mut tv);
        fig.line_styled(ts, &tv, Stroke::dashed(PALETTE[2]), "truth");
    }
}

/// The median of column `k` of the row-major `x` (`d` columns).
fn median(x: &[f64], d: usize, k: usize) -> f64 {
    let mut c: Vec<f64> = x.iter().skip(k).step_by(d).copied().collect();
    c.sort_by(f64::total_cmp);
    c[c.len() / 2]
}

/// For two or more variables: fitted against observed (regression), 1-D slices through the
/// data's median along up to four variables, a 2-D slice over the first two.
fn slice_figures(
    a: &FitArgs,
    model: &tensortrain::TtFunction,
    x: &[f64],
    y: &[f64],
    d: usize,
    truth: Option<&Expr>,
) -> Result<Vec<Figure>> {
    let eval =
        |pts: &[f64]| tensortrain::fit::fitted_values(model, pts).map_err(crate::common::lib_err);
    let centre: Vec<f64> = (0..d).map(|k| median(x, d, k)).collect();
    let mut figs = Vec::new();
    if !a.density {
        // The rows the fit did not train on (all rows when nothing was held out).
        let rows = x.len() / d;
        let (train, val) = holdout(rows, a.validation, a.seed);
        let mut idx = if val.is_empty() { train } else { val };
        idx.truncate(2000);
        let pts: Vec<f64> = idx
            .iter()
            .flat_map(|&r| x[r * d..r * d + d].iter().copied())
            .collect();
        let pred = eval(&pts)?;
        let obs: Vec<f64> = idx.iter().map(|&r| y[r]).collect();
        let (lo, hi) = obs
            .iter()
            .chain(&pred)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                (l.min(v), h.max(v))
            });
        let mut fig = Figure::new("fitted against observed", "observed y", "fitted F(x)")
            .size(640.0, 420.0)
            .x_range(lo, hi)
            .y_range(lo, hi);
        fig.line(&[lo, hi], &[lo, hi], PALETTE[2], "F = y");
        fig.scatter(&obs, &pred, PALETTE[1], 2.0, "validation rows");
        figs.push(fig);
    }
    let what = if a.density { "p" } else { "F" };
    for k in 0..d.min(4) {
        let (lo, hi) = model.domain().axis(k).bounds();
        let ts: Vec<f64> = (0..300)
            .map(|i| lo + (hi - lo) * i as f64 / 299.0)
            .collect();
        let pts: Vec<f64> = ts
            .iter()
            .flat_map(|&t| {
                let mut p = centre.clone();
                p[k] = t;
                p
            })
            .collect();
        let v = eval(&pts)?;
        let mut fig = Figure::new(
            &format!("slice along x{k} (others at the data's median)"),
            &format!("x{k}"),
            &format!("{what}(x)"),
        )
        .size(640.0, 420.0)
        .x_range(lo, hi);
        fig.line(&ts, &v, PALETTE[0], "TT model");
        draw_truth(&mut fig, truth, &ts, &pts);
        figs.push(fig);
    }
    let ((x0, x1), (y0, y1)) = (
        model.domain().axis(0).bounds(),
        model.domain().axis(1).bounds(),
    );
    let m = 120;
    let mut pts = Vec::with_capacity(m * m * d);
    for iy in 0..m {
        for ix in 0..m {
            let mut p = centre.clone();
            p[0] = x0 + (x1 - x0) * (ix as f64 + 0.5) / m as f64;
            p[1] = y0 + (y1 - y0) * (iy as f64 + 0.5) / m as f64;
            pts.extend(p);
        }
    }
    let v = eval(&pts)?;
    let title = if d == 2 {
        format!("{what}(x0, x1)")
    } else {
        format!("{what} over (x0, x1), others at the data's median")
    };
    let mut heat = vec![(title, v)];
    if let Some(t) = truth {
        let mut tv = vec![0.0; m * m];
        t.eval_batch(&pts, &mut tv);
        heat.push(("the truth on the same slice".to_string(), tv));
    }
    for (title, v) in heat {
        let mut fig = Figure::new(&title, "x0", "x1")
            .size(640.0, 520.0)
            .x_range(x0, x1)
            .y_range(y0, y1);
        let shading = if a.density {
            Shading::density("p(x)")
        } else {
            Shading {
                label: "F(x)".into(),
                log: false,
                dark_high: true,
            }
        };
        fig.heatmap(&v, m, m, (x0, x1), (y0, y1), shading);
        if d == 2 {
            let step = (x.len() / (2 * 1500)).max(1);
            let xs: Vec<f64> = x.chunks(2).step_by(step).map(|p| p[0]).collect();
            let ys: Vec<f64> = x.chunks(2).step_by(step).map(|p| p[1]).collect();
            fig.scatter(&xs, &ys, PALETTE[1], 1.5, "data");
        }
        figs.push(fig);
    }
    Ok(figs)
}
