//! The SVG writer of [`Figure`]s. Each figure is laid out as: title; the legend in rows
//! under it (outside the data); the axes; a colour bar on the right when there is a heatmap.
//! A heatmap is one embedded PNG image in the SVG (a few kilobytes, however fine the grid);
//! for the PNG output the same image is composited under the rasterized SVG
//! ([`Document::rasters`]), because the rasterizer is built without image decoding.

use super::axis::{log_ticks, power_of_ten, tick_label, ticks};
use super::figure::{Color, Figure, Layer, Marker, MarkerStyle, Stroke};
use super::heat::{self, Scale};
use super::shapes::{escape, line_svg, marker_group, stroke_attrs};
use std::fmt::Write as _;

const MARGIN_LEFT: f64 = 72.0;
const MARGIN_RIGHT: f64 = 22.0;
const MARGIN_TOP: f64 = 38.0;
const MARGIN_BOTTOM: f64 = 50.0;
const LEGEND_ROW: f64 = 17.0;
const BAR_GAP: f64 = 14.0;
const BAR_WIDTH: f64 = 14.0;

/// An image to composite into the PNG output, under everything else drawn.
pub(crate) struct Raster {
    /// The image's rectangle in document pixels: x, y, width, height.
    pub rect: (f64, f64, f64, f64),
    /// The visible part (the axes' area) in document pixels.
    pub clip: (f64, f64, f64, f64),
    /// Image width and height in pixels.
    pub nx: usize,
    pub ny: usize,
    /// Premultiplied RGBA, top row first.
    pub rgba: Vec<u8>,
}

/// A laid-out set of panels: the SVG file, and what the PNG is drawn from.
pub(crate) struct Document {
    /// The SVG file's text (heatmaps embedded as PNG images).
    pub svg: String,
    /// The same drawing without backgrounds and images, to rasterize over `rasters`.
    pub png_svg: String,
    /// The heatmaps, to draw first on a white canvas.
    pub rasters: Vec<Raster>,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Target {
    Svg,
    Png,
}

/// The panels of `figures`, `columns` per row.
pub(crate) fn document(figures: &[Figure], columns: usize) -> Document {
    let mut rasters = Vec::new();
    let svg = panels(figures, columns, Target::Svg, &mut Vec::new());
    let png_svg = panels(figures, columns, Target::Png, &mut rasters);
    Document {
        svg,
        png_svg,
        rasters,
    }
}

fn panels(figures: &[Figure], columns: usize, target: Target, rasters: &mut Vec<Raster>) -> String {
    let columns = columns.min(figures.len()).max(1);
    let rows = figures.len().div_ceil(columns).max(1);
    let cw = figures.iter().map(|f| f.width).fold(160.0, f64::max);
    let ch = figures.iter().map(|f| f.height).fold(120.0, f64::max);
    let (w, h) = (cw * columns as f64, ch * rows as f64);
    let mut s = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#
    );
    if target == Target::Svg {
        let _ = write!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    }
    for (i, f) in figures.iter().enumerate() {
        let (r, c) = (i / columns, i % columns);
        s.push_str(&svg_at(f, c as f64 * cw, r as f64 * ch, i, target, rasters));
    }
    s.push_str("</svg>\n");
    s
}

/// Approximate width in pixels of `text` at `size` (sans-serif).
fn text_width(text: &str, size: f64) -> f64 {
    0.6 * size * text.chars().count() as f64
}

enum Symbol {
    Line(Stroke),
    Marker(MarkerStyle),
}

/// The legend's entries and their rows (each row a list of entry indices) for `width`.
fn legend(fig: &Figure, width: f64) -> (Vec<(Symbol, String)>, Vec<Vec<usize>>) {
    let mut entries = Vec::new();
    for l in &fig.layers {
        match l {
            Layer::Line { stroke, label, .. } | Layer::HLine { stroke, label, .. }
                if !label.is_empty() =>
            {
                entries.push((Symbol::Line(*stroke), label.clone()));
            }
            Layer::Markers { style, label, .. } if !label.is_empty() => {
                entries.push((Symbol::Marker(*style), label.clone()));
            }
            _ => {}
        }
    }
    let mut rows: Vec<Vec<usize>> = Vec::new();
    let mut used = f64::INFINITY;
    for (i, (_, label)) in entries.iter().enumerate() {
        let w = entry_width(label);
        if used + w > width {
            rows.push(Vec::new());
            used = 0.0;
        }
        rows.last_mut().expect("a row was pushed").push(i);
        used += w;
    }
    (entries, rows)
}

fn entry_width(label: &str) -> f64 {
    24.0 + text_width(label, 11.0) + 16.0
}

/// The title and its font size, shrunk (down to 10 px) and then shortened with an ellipsis
/// to fit `width`.
fn fit_title(title: &str, width: f64) -> (String, f64) {
    let size = (width / text_width(title, 1.0)).clamp(10.0, 14.0);
    if text_width(title, size) <= width {
        return (title.to_string(), size);
    }
    let keep = ((width / (0.6 * size)) as usize).saturating_sub(1);
    let short: String = title.chars().take(keep).collect();
    (format!("{short}…"), size)
}

/// One figure as an SVG element at (`ox`, `oy`); `id` makes its clip and gradient ids unique.
fn svg_at(
    fig: &Figure,
    ox: f64,
    oy: f64,
    id: usize,
    target: Target,
    rasters: &mut Vec<Raster>,
) -> String {
    let (w, h) = (fig.width, fig.height);
    let heat = fig.layers.iter().find_map(|l| match l {
        Layer::Heatmap {
            values, shading, ..
        } => Some((Scale::new(values, shading), shading)),
        _ => None,
    });
    let (entries, rows) = legend(fig, w - MARGIN_LEFT - MARGIN_RIGHT);
    let top = MARGIN_TOP + LEGEND_ROW * rows.len() as f64;
    let ph = h - top - MARGIN_BOTTOM;
    let bar_ticks = heat
        .as_ref()
        .map(|(sc, _)| sc.ticks(ph))
        .unwrap_or_default();
    let bar_labels: Vec<String> = bar_ticks.iter().map(|&(v, _)| tick_label(v)).collect();
    let bar_space = if heat.is_some() {
        let lw = bar_labels
            .iter()
            .map(|l| text_width(l, 11.0))
            .fold(0.0, f64::max);
        BAR_GAP + BAR_WIDTH + 8.0 + lw + 22.0
    } else {
        0.0
    };
    let pw = w - MARGIN_LEFT - MARGIN_RIGHT - bar_space;
    let left = MARGIN_LEFT;
    let ((x0, x1), (y0, y1)) = fig.ranges();
    let px = |x: f64| left + (x - x0) / (x1 - x0) * pw;
    let py = |y: f64| top + (y1 - y) / (y1 - y0) * ph;
    let ty = |y: f64| if fig.log_y { y.log10() } else { y };
    let visible = |y: f64| y.is_finite() && !(fig.log_y && y <= 0.0);
    let mut s = String::new();
    let _ = write!(
        s,
        r#"<svg x="{ox}" y="{oy}" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="DejaVu Sans, Arial, sans-serif" font-size="12">"#
    );
    if target == Target::Svg {
        let _ = write!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    }
    let (title, title_size) = fit_title(&fig.title, w - 16.0);
    let _ = write!(
        s,
        r#"<text x="{:.1}" y="24" text-anchor="middle" font-size="{title_size}">{}</text>"#,
        (left + pw / 2.0).clamp(w / 2.0 - 40.0, w / 2.0 + 40.0),
        escape(&title)
    );
    // Legend rows, centred over the axes.
    for (r, row) in rows.iter().enumerate() {
        let total: f64 = row.iter().map(|&i| entry_width(&entries[i].1)).sum::<f64>() - 16.0;
        let mut x = left + (pw - total).max(0.0) / 2.0;
        let y = MARGIN_TOP - 6.0 + LEGEND_ROW * (r as f64 + 0.5);
        for &i in row {
            let (sym, label) = &entries[i];
            match sym {
                Symbol::Line(st) => {
                    let _ = write!(
                        s,
                        r#"<line x1="{x:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}"{}/>"#,
                        x + 18.0,
                        stroke_attrs(st, 2.0)
                    );
                }
                Symbol::Marker(m) => {
                    let light =
                        u32::from(m.color.0) + u32::from(m.color.1) + u32::from(m.color.2) > 600;
                    let shown = MarkerStyle {
                        outline: m.outline.or(light.then_some(Color(90, 90, 90))),
                        size: if m.shape == Marker::Circle {
                            4.0
                        } else {
                            m.size.min(7.0)
                        },
                        opacity: 1.0,
                        ..*m
                    };
                    s.push_str(&marker_group(&shown, &[(x + 9.0, y)]));
                }
            }
            let _ = write!(
                s,
                r#"<text x="{:.1}" y="{:.1}" font-size="11">{}</text>"#,
                x + 24.0,
                y + 4.0,
                escape(label)
            );
            x += entry_width(label);
        }
    }
    let cid = format!("c{id}");
    let _ = write!(
        s,
        r#"<clipPath id="{cid}"><rect x="{left}" y="{top}" width="{pw}" height="{ph}"/></clipPath>"#
    );
    let xt = ticks(x0, x1);
    let yt = if fig.log_y {
        log_ticks(y0, y1)
    } else {
        ticks(y0, y1)
    };
    // Light grid lines behind line charts (a heatmap is its own background).
    if heat.is_none() {
        s.push_str(r##"<g stroke="#e4e4e4" stroke-width="1">"##);
        for &v in &yt {
            let _ = write!(
                s,
                r#"<line x1="{left}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}"/>"#,
                left + pw,
                y = py(v)
            );
        }
        for &v in &xt {
            let _ = write!(
                s,
                r#"<line x1="{x:.1}" y1="{top}" x2="{x:.1}" y2="{:.1}"/>"#,
                top + ph,
                x = px(v)
            );
        }
        s.push_str("</g>");
    }
    let _ = write!(s, r#"<g clip-path="url(#{cid})">"#);
    for l in &fig.layers {
        match l {
            Layer::Heatmap {
                values,
                nx,
                ny,
                x,
                y,
                shading,
            } => {
                let scale = Scale::new(values, shading);
                let rgba = heat::rgba(values, *nx, *ny, &scale);
                let (xa, xb, ya, yb) = (px(x.0), px(x.1), py(y.1), py(y.0));
                let rect = (xa, ya, xb - xa, yb - ya);
                match target {
                    Target::Svg => {
                        if let Some(png) = heat::png(&rgba, *nx, *ny) {
                            let _ = write!(
                                s,
                                r#"<image x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" preserveAspectRatio="none" xlink:href="data:image/png;base64,{}"/>"#,
                                rect.0,
                                rect.1,
                                rect.2,
                                rect.3,
                                heat::base64(&png)
                            );
                        }
                    }
                    Target::Png => {
                        let cx0 = rect.0.max(left);
                        let cy0 = rect.1.max(top);
                        let cx1 = (rect.0 + rect.2).min(left + pw);
                        let cy1 = (rect.1 + rect.3).min(top + ph);
                        rasters.push(Raster {
                            rect: (ox + rect.0, oy + rect.1, rect.2, rect.3),
                            clip: (ox + cx0, oy + cy0, cx1 - cx0, cy1 - cy0),
                            nx: *nx,
                            ny: *ny,
                            rgba,
                        });
                    }
                }
            }
            Layer::Line { xs, ys, stroke, .. } => {
                line_svg(&mut s, xs, ys, stroke, |a, b| {
                    (a.is_finite() && visible(b)).then(|| (px(a), py(ty(b))))
                });
            }
            Layer::Markers { xs, ys, style, .. } => {
                let pts: Vec<(f64, f64)> = xs
                    .iter()
                    .zip(ys)
                    .filter(|(&a, &b)| a.is_finite() && visible(b))
                    .map(|(&a, &b)| (px(a), py(ty(b))))
                    .collect();
                s.push_str(&marker_group(style, &pts));
            }
            Layer::HLine { y, stroke, .. } => {
                if visible(*y) {
                    let _ = write!(
                        s,
                        r#"<line x1="{left}" y1="{yy:.1}" x2="{:.1}" y2="{yy:.1}"{}/>"#,
                        left + pw,
                        stroke_attrs(stroke, stroke.width),
                        yy = py(ty(*y))
                    );
                }
            }
            Layer::Text { x, y, text } => {
                if x.is_finite() && visible(*y) {
                    let (a, b) = (px(*x), py(ty(*y)));
                    let right = a + 8.0 + text_width(text, 10.0) > left + pw;
                    let _ = write!(
                        s,
                        r#"<text x="{:.1}" y="{:.1}" font-size="10" text-anchor="{}">{}</text>"#,
                        if right { a - 8.0 } else { a + 8.0 },
                        b - 8.0,
                        if right { "end" } else { "start" },
                        escape(text)
                    );
                }
            }
        }
    }
    s.push_str("</g>");
    // Frame, ticks and labels.
    let _ = write!(
        s,
        r#"<rect x="{left}" y="{top}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
    );
    for v in xt {
        let x = px(v);
        let _ = write!(
            s,
            r#"<line x1="{x:.1}" y1="{b}" x2="{x:.1}" y2="{:.1}" stroke="black"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            top + ph + 5.0,
            top + ph + 18.0,
            tick_label(v),
            b = top + ph
        );
    }
    let mut y_label_width: f64 = 0.0;
    for v in yt {
        let y = py(v);
        let label = if fig.log_y {
            power_of_ten(v)
        } else {
            tick_label(v)
        };
        y_label_width = y_label_width.max(text_width(&label, 12.0));
        let _ = write!(
            s,
            r#"<line x1="{:.1}" y1="{y:.1}" x2="{left}" y2="{y:.1}" stroke="black"/><text x="{:.1}" y="{:.1}" text-anchor="end">{label}</text>"#,
            left - 5.0,
            left - 7.0,
            y + 4.0,
        );
    }
    let _ = write!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
        left + pw / 2.0,
        h - 12.0,
        escape(&fig.x_label)
    );
    let _ = write!(
        s,
        r#"<text transform="translate({:.1} {:.1}) rotate(-90)" text-anchor="middle">{}</text>"#,
        (left - 7.0 - y_label_width - 10.0).max(14.0),
        top + ph / 2.0,
        escape(&fig.y_label)
    );
    if let Some((scale, shading)) = &heat {
        let bx = left + pw + BAR_GAP;
        let gid = format!("g{id}");
        let _ = write!(
            s,
            r#"<linearGradient id="{gid}" x1="0" y1="1" x2="0" y2="0">"#
        );
        for k in 0..=16 {
            let t = f64::from(k) / 16.0;
            let _ = write!(
                s,
                r#"<stop offset="{t:.4}" stop-color="{}"/>"#,
                scale.color_at(t).hex()
            );
        }
        let _ = write!(
            s,
            r#"</linearGradient><rect x="{bx:.1}" y="{top}" width="{BAR_WIDTH}" height="{ph}" fill="url(#{gid})" stroke="black"/>"#
        );
        let mut lw: f64 = 0.0;
        for (&(_, t), label) in bar_ticks.iter().zip(&bar_labels) {
            let y = top + ph * (1.0 - t);
            lw = lw.max(text_width(label, 11.0));
            let _ = write!(
                s,
                r#"<line x1="{:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="black"/><text x="{:.1}" y="{:.1}" font-size="11">{label}</text>"#,
                bx + BAR_WIDTH,
                bx + BAR_WIDTH + 4.0,
                bx + BAR_WIDTH + 6.0,
                y + 4.0
            );
        }
        let _ = write!(
            s,
            r#"<text transform="translate({:.1} {:.1}) rotate(-90)" text-anchor="middle">{}</text>"#,
            bx + BAR_WIDTH + 8.0 + lw + 12.0,
            top + ph / 2.0,
            escape(&shading.label)
        );
    }
    s.push_str("</svg>");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::figure::{Shading, BLACK, PALETTE};

    #[test]
    fn panels_render_to_svg_and_png() {
        let mut a = Figure::new("cost <x>", "x1", "x2");
        let vals: Vec<f64> = (0..100)
            .map(|i| f64::from(i % 10) + f64::from(i / 10))
            .collect();
        a.heatmap(
            &vals,
            10,
            10,
            (-1.0, 1.0),
            (-2.0, 2.0),
            Shading::cost("cost"),
        );
        a.scatter(&[0.0, 0.5], &[0.0, 1.0], PALETTE[0], 2.0, "samples");
        a.markers(
            &[0.2],
            &[0.2],
            MarkerStyle::highlight(Marker::Star, PALETTE[3]),
            "best",
        );
        let mut b = Figure::new("metric", "t", "e").log_y(true);
        b.line(&[0.0, 1.0, 2.0], &[1.0, 0.1, 0.0], PALETTE[1], "");
        b.hline(1e-3, Stroke::dashed(BLACK), "target");
        let doc = document(&[a, b], 2);
        let svg = &doc.svg;
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("cost &lt;x&gt;"));
        assert_eq!(
            svg.matches("<circle").count(),
            3,
            "two samples and a legend dot"
        );
        assert_eq!(svg.matches("<image").count(), 1);
        assert!(svg.contains("<linearGradient") && svg.contains(">cost</text>"));
        assert!(!doc.png_svg.contains("<image"));
        assert_eq!(doc.rasters.len(), 1);
        let png = super::super::rasterize(&doc).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }

    #[test]
    fn long_titles_shrink_then_shorten() {
        assert_eq!(fit_title("short", 500.0), ("short".to_string(), 14.0));
        let long = "x".repeat(70);
        let (t, size) = fit_title(&long, 500.0);
        assert!(t == long && (10.0..14.0).contains(&size));
        let (t, size) = fit_title(&"y".repeat(200), 500.0);
        assert!(t.ends_with('…') && size == 10.0 && text_width(&t, size) <= 500.0);
    }

    #[test]
    fn long_lines_are_thinned_without_losing_their_ends() {
        let xs: Vec<f64> = (0..10_000).map(|i| f64::from(i) * 1e-4).collect();
        let mut f = Figure::new("t", "x", "y");
        f.line(&xs, &xs, PALETTE[0], "");
        let svg = document(&[f], 1).svg;
        let pts = svg
            .split("points=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        let n = pts.split(' ').count();
        assert!(n < 1500, "{n} points kept");
        assert!(n > 100);
    }
}
