//! The convergence chart of `tt cross --plot`: a line chart with a logarithmic y axis.

use std::fmt::Write as _;

/// One series point.
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub label: String,
}

/// A line chart with a logarithmic y axis: `points` joined in order, each marked and labelled.
pub fn log_line_chart(title: &str, x_label: &str, y_label: &str, points: &[Point]) -> String {
    let (w, h) = (720.0, 440.0);
    let (ml, mr, mt, mb) = (80.0, 30.0, 40.0, 60.0);
    let pw = w - ml - mr;
    let ph = h - mt - mb;
    let finite: Vec<&Point> = points
        .iter()
        .filter(|p| p.x.is_finite() && p.y.is_finite() && p.y > 0.0)
        .collect();
    let mut s = String::new();
    let _ = write!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = write!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    let _ = write!(
        s,
        r#"<text x="{}" y="24" text-anchor="middle" font-size="15">{}</text>"#,
        w / 2.0,
        escape(title)
    );
    if finite.is_empty() {
        let _ = write!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">no data</text></svg>"#,
            w / 2.0,
            h / 2.0
        );
        return s;
    }
    let xmin = finite
        .iter()
        .map(|p| p.x)
        .fold(f64::INFINITY, f64::min)
        .min(0.0);
    let xmax = finite.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max);
    let xmax = if xmax > xmin { xmax } else { xmin + 1.0 };
    let ly: Vec<f64> = finite.iter().map(|p| p.y.log10()).collect();
    let ymin = ly.iter().copied().fold(f64::INFINITY, f64::min).floor();
    let ymax = ly.iter().copied().fold(f64::NEG_INFINITY, f64::max).ceil();
    let ymax = if ymax > ymin { ymax } else { ymin + 1.0 };
    let px = |x: f64| ml + (x - xmin) / (xmax - xmin) * pw;
    let py = |l: f64| mt + (ymax - l) / (ymax - ymin) * ph;
    // Axes and grid.
    let _ = write!(
        s,
        r#"<rect x="{ml}" y="{mt}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
    );
    let step = ((ymax - ymin) / 8.0).ceil().max(1.0);
    let mut e = ymin;
    while e <= ymax + 1e-9 {
        let y = py(e);
        let _ = write!(
            s,
            r##"<line x1="{ml}" y1="{y}" x2="{}" y2="{y}" stroke="#ddd"/><text x="{}" y="{}" text-anchor="end">1e{}</text>"##,
            ml + pw,
            ml - 6.0,
            y + 4.0,
            e as i64
        );
        e += step;
    }
    for t in 0..=5 {
        let xv = xmin + (xmax - xmin) * f64::from(t) / 5.0;
        let x = px(xv);
        let _ = write!(
            s,
            r#"<text x="{x}" y="{}" text-anchor="middle">{}</text>"#,
            mt + ph + 18.0,
            short(xv)
        );
    }
    let _ = write!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
        ml + pw / 2.0,
        h - 16.0,
        escape(x_label)
    );
    let _ = write!(
        s,
        r#"<text transform="translate(18 {}) rotate(-90)" text-anchor="middle">{}</text>"#,
        mt + ph / 2.0,
        escape(y_label)
    );
    // Series.
    let path: Vec<String> = finite
        .iter()
        .zip(&ly)
        .map(|(p, &l)| format!("{:.1},{:.1}", px(p.x), py(l)))
        .collect();
    let _ = write!(
        s,
        r##"<polyline points="{}" fill="none" stroke="#1f77b4" stroke-width="2"/>"##,
        path.join(" ")
    );
    for (p, &l) in finite.iter().zip(&ly) {
        let (x, y) = (px(p.x), py(l));
        // Labels near the right edge go to the left of their marker.
        let (tx, anchor) = if x > ml + pw - 50.0 {
            (x - 6.0, "end")
        } else {
            (x + 6.0, "start")
        };
        let _ = write!(
            s,
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="4" fill="#1f77b4"/><text x="{tx:.1}" y="{:.1}" font-size="10" text-anchor="{anchor}">{}</text>"##,
            y - 6.0,
            escape(&p.label)
        );
    }
    s.push_str("</svg>\n");
    s
}

fn short(v: f64) -> String {
    let a = v.abs();
    if a >= 1e6 {
        format!("{:.1}M", v / 1e6)
    } else if a >= 1e3 {
        format!("{:.0}k", v / 1e3)
    } else {
        format!("{v:.0}")
    }
}

pub(crate) fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chart_is_well_formed_svg() {
        let pts = vec![
            Point {
                x: 100.0,
                y: 1e-2,
                label: "r=2".into(),
            },
            Point {
                x: 900.0,
                y: 1e-7,
                label: "r=4".into(),
            },
            Point {
                x: 1500.0,
                y: f64::NAN,
                label: "skip".into(),
            },
        ];
        let s = log_line_chart("a <b>", "evals", "error", &pts);
        assert!(s.starts_with("<svg") && s.trim_end().ends_with("</svg>"));
        assert!(s.contains("a &lt;b&gt;"));
        assert_eq!(s.matches("<circle").count(), 2);
        let empty = log_line_chart("t", "x", "y", &[]);
        assert!(empty.contains("no data"));
    }
}
