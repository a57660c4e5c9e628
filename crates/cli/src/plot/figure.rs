//! [`Figure`]: one set of axes with heatmap, line and scatter layers, written as SVG.

use super::chart::escape;
use std::fmt::Write as _;

/// An RGB colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Color(pub u8, pub u8, pub u8);

impl Color {
    fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
}

/// Ten distinguishable colours (the usual categorical palette), for series in turn.
pub const PALETTE: [Color; 10] = [
    Color(31, 119, 180),
    Color(255, 127, 14),
    Color(44, 160, 44),
    Color(214, 39, 40),
    Color(148, 103, 189),
    Color(140, 86, 75),
    Color(227, 119, 194),
    Color(127, 127, 127),
    Color(188, 189, 34),
    Color(23, 190, 207),
];

enum Layer {
    Heatmap {
        values: Vec<f64>,
        nx: usize,
        ny: usize,
        x: (f64, f64),
        y: (f64, f64),
        dark_low: bool,
    },
    Line {
        xs: Vec<f64>,
        ys: Vec<f64>,
        color: Color,
        width: f64,
        label: String,
    },
    Scatter {
        xs: Vec<f64>,
        ys: Vec<f64>,
        color: Color,
        radius: f64,
        label: String,
    },
}

/// One set of axes. Build it with the chaining methods, add layers, then [`super::save`] it.
pub struct Figure {
    title: String,
    x_label: String,
    y_label: String,
    width: f64,
    height: f64,
    x_range: Option<(f64, f64)>,
    y_range: Option<(f64, f64)>,
    log_y: bool,
    layers: Vec<Layer>,
}

const MARGIN_LEFT: f64 = 70.0;
const MARGIN_RIGHT: f64 = 20.0;
const MARGIN_TOP: f64 = 36.0;
const MARGIN_BOTTOM: f64 = 50.0;

impl Figure {
    /// An empty figure of 520 x 440 pixels.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Figure {
            title: title.to_string(),
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            width: 520.0,
            height: 440.0,
            x_range: None,
            y_range: None,
            log_y: false,
            layers: Vec::new(),
        }
    }

    /// Size in pixels.
    pub fn size(mut self, width: f64, height: f64) -> Self {
        self.width = width.max(160.0);
        self.height = height.max(120.0);
        self
    }

    /// Fixes the x range (otherwise it is taken from the data).
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    /// Fixes the y range (otherwise it is taken from the data).
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// Logarithmic y axis (non-positive values are not drawn).
    pub fn log_y(mut self, on: bool) -> Self {
        self.log_y = on;
        self
    }

    /// A filled grid of `nx x ny` cells over `x` x `y`; `values` is row-major with the y index
    /// slowest (`values[iy * nx + ix]`). With `dark_low`, low values are dark (cost contours,
    /// like the thesis's figures); otherwise high values are dark (densities). Non-finite cells
    /// are left blank.
    pub fn heatmap(
        &mut self,
        values: &[f64],
        nx: usize,
        ny: usize,
        x: (f64, f64),
        y: (f64, f64),
        dark_low: bool,
    ) -> &mut Self {
        if nx > 0 && ny > 0 && values.len() == nx * ny {
            self.layers.push(Layer::Heatmap {
                values: values.to_vec(),
                nx,
                ny,
                x,
                y,
                dark_low,
            });
        }
        self
    }

    /// A polyline through the points in order; non-finite points break the line.
    pub fn line(&mut self, xs: &[f64], ys: &[f64], color: Color, label: &str) -> &mut Self {
        self.layers.push(Layer::Line {
            xs: xs.to_vec(),
            ys: ys.to_vec(),
            color,
            width: 1.8,
            label: label.to_string(),
        });
        self
    }

    /// Dots of the given radius in pixels.
    pub fn scatter(
        &mut self,
        xs: &[f64],
        ys: &[f64],
        color: Color,
        radius: f64,
        label: &str,
    ) -> &mut Self {
        self.layers.push(Layer::Scatter {
            xs: xs.to_vec(),
            ys: ys.to_vec(),
            color,
            radius,
            label: label.to_string(),
        });
        self
    }

    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let mut xr = (f64::INFINITY, f64::NEG_INFINITY);
        let mut yr = (f64::INFINITY, f64::NEG_INFINITY);
        let grow = |r: &mut (f64, f64), v: f64| {
            if v.is_finite() {
                r.0 = r.0.min(v);
                r.1 = r.1.max(v);
            }
        };
        for l in &self.layers {
            match l {
                Layer::Heatmap { x, y, .. } => {
                    grow(&mut xr, x.0);
                    grow(&mut xr, x.1);
                    grow(&mut yr, y.0);
                    grow(&mut yr, y.1);
                }
                Layer::Line { xs, ys, .. } | Layer::Scatter { xs, ys, .. } => {
                    for (&a, &b) in xs.iter().zip(ys) {
                        if !a.is_finite() || !b.is_finite() || (self.log_y && b <= 0.0) {
                            continue;
                        }
                        grow(&mut xr, a);
                        grow(&mut yr, if self.log_y { b.log10() } else { b });
                    }
                }
            }
        }
        let fix = |r: (f64, f64)| {
            if !r.0.is_finite() {
                (0.0, 1.0)
            } else if r.1 > r.0 {
                r
            } else {
                (r.0 - 0.5, r.0 + 0.5)
            }
        };
        let xr = self.x_range.unwrap_or(fix(xr));
        let yr = match self.y_range {
            Some((a, b)) if self.log_y => (a.max(f64::MIN_POSITIVE).log10(), b.log10()),
            Some(r) => r,
            None => {
                let r = fix(yr);
                if self.log_y {
                    (r.0.floor(), r.1.ceil().max(r.0.floor() + 1.0))
                } else {
                    let pad = 0.04 * (r.1 - r.0);
                    let has_heat = self
                        .layers
                        .iter()
                        .any(|l| matches!(l, Layer::Heatmap { .. }));
                    if has_heat {
                        r
                    } else {
                        (r.0 - pad, r.1 + pad)
                    }
                }
            }
        };
        (fix(xr), fix(yr))
    }

    /// The figure as a standalone SVG element at offset (`ox`, `oy`).
    pub(crate) fn svg_at(&self, ox: f64, oy: f64) -> String {
        let (w, h) = (self.width, self.height);
        let pw = w - MARGIN_LEFT - MARGIN_RIGHT;
        let ph = h - MARGIN_TOP - MARGIN_BOTTOM;
        let ((x0, x1), (y0, y1)) = self.ranges();
        let px = |x: f64| MARGIN_LEFT + (x - x0) / (x1 - x0) * pw;
        let py = |y: f64| MARGIN_TOP + (y1 - y) / (y1 - y0) * ph;
        let ty = |y: f64| if self.log_y { y.log10() } else { y };
        let mut s = String::new();
        let _ = write!(
            s,
            r#"<svg x="{ox}" y="{oy}" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="DejaVu Sans, Arial, sans-serif" font-size="12">"#
        );
        let _ = write!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
        let _ = write!(
            s,
            r#"<text x="{}" y="22" text-anchor="middle" font-size="14">{}</text>"#,
            w / 2.0,
            escape(&self.title)
        );
        let _ = write!(
            s,
            r#"<clipPath id="c{}"><rect x="{MARGIN_LEFT}" y="{MARGIN_TOP}" width="{pw}" height="{ph}"/></clipPath><g clip-path="url(#c{})">"#,
            clip_id(ox, oy),
            clip_id(ox, oy)
        );
        let mut legend: Vec<(Color, String)> = Vec::new();
        for l in &self.layers {
            match l {
                Layer::Heatmap {
                    values,
                    nx,
                    ny,
                    x,
                    y,
                    dark_low,
                } => {
                    let finite = values.iter().copied().filter(|v| v.is_finite());
                    let lo = finite.clone().fold(f64::INFINITY, f64::min);
                    let hi = finite.fold(f64::NEG_INFINITY, f64::max);
                    let span = if hi > lo { hi - lo } else { 1.0 };
                    let cw = (x.1 - x.0) / *nx as f64;
                    let chh = (y.1 - y.0) / *ny as f64;
                    for iy in 0..*ny {
                        for ix in 0..*nx {
                            let v = values[iy * nx + ix];
                            if !v.is_finite() {
                                continue;
                            }
                            let t = (v - lo) / span;
                            let t = if *dark_low { t } else { 1.0 - t };
                            let c = shade(t);
                            let xa = px(x.0 + cw * ix as f64);
                            let xb = px(x.0 + cw * (ix + 1) as f64);
                            let ya = py(y.0 + chh * (iy + 1) as f64);
                            let yb = py(y.0 + chh * iy as f64);
                            let _ = write!(
                                s,
                                r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="{}"/>"#,
                                xa,
                                ya,
                                (xb - xa) + 0.4,
                                (yb - ya) + 0.4,
                                c.hex()
                            );
                        }
                    }
                }
                Layer::Line {
                    xs,
                    ys,
                    color,
                    width,
                    label,
                } => {
                    let mut seg: Vec<String> = Vec::new();
                    let flush = |s: &mut String, seg: &mut Vec<String>| {
                        if seg.len() > 1 {
                            let _ = write!(
                                s,
                                r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="{width}"/>"#,
                                seg.join(" "),
                                color.hex()
                            );
                        }
                        seg.clear();
                    };
                    for (&a, &b) in xs.iter().zip(ys) {
                        if a.is_finite() && b.is_finite() && !(self.log_y && b <= 0.0) {
                            seg.push(format!("{:.2},{:.2}", px(a), py(ty(b))));
                        } else {
                            flush(&mut s, &mut seg);
                        }
                    }
                    flush(&mut s, &mut seg);
                    if !label.is_empty() {
                        legend.push((*color, label.clone()));
                    }
                }
                Layer::Scatter {
                    xs,
                    ys,
                    color,
                    radius,
                    label,
                } => {
                    let _ = write!(s, r#"<g fill="{}" fill-opacity="0.8">"#, color.hex());
                    for (&a, &b) in xs.iter().zip(ys) {
                        if a.is_finite() && b.is_finite() && !(self.log_y && b <= 0.0) {
                            let _ = write!(
                                s,
                                r#"<circle cx="{:.2}" cy="{:.2}" r="{radius}"/>"#,
                                px(a),
                                py(ty(b))
                            );
                        }
                    }
                    s.push_str("</g>");
                    if !label.is_empty() {
                        legend.push((*color, label.clone()));
                    }
                }
            }
        }
        s.push_str("</g>");
        // Frame, ticks and labels.
        let _ = write!(
            s,
            r#"<rect x="{MARGIN_LEFT}" y="{MARGIN_TOP}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
        );
        for v in ticks(x0, x1) {
            let x = px(v);
            let _ = write!(
                s,
                r#"<line x1="{x:.2}" y1="{}" x2="{x:.2}" y2="{}" stroke="black"/><text x="{x:.2}" y="{}" text-anchor="middle">{}</text>"#,
                MARGIN_TOP + ph,
                MARGIN_TOP + ph + 5.0,
                MARGIN_TOP + ph + 18.0,
                tick_label(v, false)
            );
        }
        for v in ticks(y0, y1) {
            let y = py(v);
            let _ = write!(
                s,
                r#"<line x1="{}" y1="{y:.2}" x2="{MARGIN_LEFT}" y2="{y:.2}" stroke="black"/><text x="{}" y="{:.2}" text-anchor="end">{}</text>"#,
                MARGIN_LEFT - 5.0,
                MARGIN_LEFT - 7.0,
                y + 4.0,
                tick_label(v, self.log_y)
            );
        }
        let _ = write!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            MARGIN_LEFT + pw / 2.0,
            h - 12.0,
            escape(&self.x_label)
        );
        let _ = write!(
            s,
            r#"<text transform="translate(16 {}) rotate(-90)" text-anchor="middle">{}</text>"#,
            MARGIN_TOP + ph / 2.0,
            escape(&self.y_label)
        );
        for (i, (c, label)) in legend.iter().enumerate() {
            let y = MARGIN_TOP + 14.0 + 16.0 * i as f64;
            let x = MARGIN_LEFT + pw - 8.0;
            let _ = write!(
                s,
                r#"<rect x="{}" y="{}" width="10" height="10" fill="{}"/><text x="{}" y="{}" text-anchor="end" font-size="11">{}</text>"#,
                x,
                y - 9.0,
                c.hex(),
                x - 4.0,
                y,
                escape(label)
            );
        }
        s.push_str("</svg>");
        s
    }
}

fn clip_id(ox: f64, oy: f64) -> String {
    format!("{}_{}", ox as i64, oy as i64)
}

/// The panels of `figures`, `columns` per row, as one SVG document.
pub(crate) fn panels_svg(figures: &[Figure], columns: usize) -> String {
    let columns = columns.min(figures.len()).max(1);
    let rows = figures.len().div_ceil(columns).max(1);
    let cw = figures.iter().map(|f| f.width).fold(160.0, f64::max);
    let ch = figures.iter().map(|f| f.height).fold(120.0, f64::max);
    let (w, h) = (cw * columns as f64, ch * rows as f64);
    let mut s = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}"><rect width="{w}" height="{h}" fill="white"/>"#
    );
    for (i, f) in figures.iter().enumerate() {
        let (r, c) = (i / columns, i % columns);
        s.push_str(&f.svg_at(c as f64 * cw, r as f64 * ch));
    }
    s.push_str("</svg>\n");
    s
}

/// A perceptually ordered dark-to-light ramp (viridis-like), `t` in [0, 1].
fn shade(t: f64) -> Color {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let u = t * (STOPS.len() - 1) as f64;
    let i = (u.floor() as usize).min(STOPS.len() - 2);
    let f = u - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    Color(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// About six round tick values covering [lo, hi].
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = hi - lo;
    if span.is_nan() || span <= 0.0 || !span.is_finite() {
        return vec![lo];
    }
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= 6.5)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() * step;
    let mut out = Vec::new();
    for k in 0..20 {
        let v = first + step * f64::from(k);
        if v > hi + 1e-9 * span {
            break;
        }
        out.push(if v.abs() < 1e-12 * span { 0.0 } else { v });
    }
    out
}

fn tick_label(v: f64, log: bool) -> String {
    if log {
        return format!("1e{}", v.round() as i64);
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.3}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" {
            "0".to_string()
        } else {
            s.to_string()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panels_render_to_svg_and_png() {
        let mut a = Figure::new("cost <x>", "x1", "x2");
        let vals: Vec<f64> = (0..100)
            .map(|i| f64::from(i % 10) + f64::from(i / 10))
            .collect();
        a.heatmap(&vals, 10, 10, (-1.0, 1.0), (-2.0, 2.0), true);
        a.scatter(&[0.0, 0.5], &[0.0, 1.0], PALETTE[0], 2.0, "samples");
        let mut b = Figure::new("metric", "t", "e").log_y(true);
        b.line(&[0.0, 1.0, 2.0], &[1.0, 0.1, 0.0], PALETTE[1], "");
        let svg = panels_svg(&[a, b], 2);
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("cost &lt;x&gt;"));
        assert_eq!(svg.matches("<circle").count(), 2);
        let png = super::super::svg_to_png(&svg).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        let t = ticks(0.0, 1.0);
        assert_eq!(t.len(), 6);
        assert!(t
            .iter()
            .enumerate()
            .all(|(i, v)| (v - 0.2 * i as f64).abs() < 1e-12));
        let t = ticks(-2.0, 2.0);
        assert!(t.contains(&0.0) && t.len() >= 3);
        assert_eq!(tick_label(0.25, false), "0.25");
        assert_eq!(tick_label(-3.0, true), "1e-3");
    }
}
