//! SVG shapes: strokes, thinned polylines, marker groups, escaped text.

use super::figure::{Marker, MarkerStyle, Stroke};
use std::fmt::Write as _;

/// ` stroke=".." stroke-width=".." ...` for a stroke of `width` pixels.
pub(crate) fn stroke_attrs(st: &Stroke, width: f64) -> String {
    let mut a = format!(
        r#" stroke="{}" stroke-width="{width}" fill="none""#,
        st.color.hex()
    );
    if st.opacity < 1.0 {
        let _ = write!(a, r#" stroke-opacity="{}""#, st.opacity);
    }
    if st.dashed {
        a.push_str(r#" stroke-dasharray="6 4""#);
    }
    a
}

/// Polylines through the visible points (`pos` maps a data point to pixels, `None` breaks
/// the line), dropping points within 0.4 px of the last one kept: long trajectories stay
/// small without a visible change.
pub(crate) fn line_svg(
    s: &mut String,
    xs: &[f64],
    ys: &[f64],
    st: &Stroke,
    pos: impl Fn(f64, f64) -> Option<(f64, f64)>,
) {
    let mut seg: Vec<(f64, f64)> = Vec::new();
    let flush = |s: &mut String, seg: &mut Vec<(f64, f64)>| {
        if seg.len() > 1 {
            let pts: Vec<String> = seg.iter().map(|(a, b)| format!("{a:.1},{b:.1}")).collect();
            let _ = write!(
                s,
                r#"<polyline points="{}" stroke-linejoin="round"{}/>"#,
                pts.join(" "),
                stroke_attrs(st, st.width)
            );
        }
        seg.clear();
    };
    let n = xs.len().min(ys.len());
    for (i, (&a, &b)) in xs.iter().zip(ys).enumerate() {
        match pos(a, b) {
            Some(p) => {
                let far = seg
                    .last()
                    .is_none_or(|q| (p.0 - q.0).hypot(p.1 - q.1) >= 0.4);
                if far || i + 1 == n {
                    seg.push(p);
                }
            }
            None => flush(s, &mut seg),
        }
    }
    flush(s, &mut seg);
}

/// The markers at pixel positions `pts`, as one group.
pub(crate) fn marker_group(m: &MarkerStyle, pts: &[(f64, f64)]) -> String {
    let mut s = format!(r#"<g fill="{}""#, m.color.hex());
    if m.opacity < 1.0 {
        let _ = write!(s, r#" fill-opacity="{}""#, m.opacity);
    }
    if let Some(o) = m.outline {
        let _ = write!(
            s,
            r#" stroke="{}" stroke-width="1.2" stroke-linejoin="round""#,
            o.hex()
        );
    }
    s.push('>');
    let r = m.size;
    for &(x, y) in pts {
        match m.shape {
            Marker::Circle => {
                let _ = write!(s, r#"<circle cx="{x:.1}" cy="{y:.1}" r="{r}"/>"#);
            }
            Marker::Star => {
                let pts: Vec<String> = (0..10)
                    .map(|k| {
                        let a =
                            -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * k as f64 / 5.0;
                        let rr = if k % 2 == 0 { r } else { 0.45 * r };
                        format!("{:.1},{:.1}", x + rr * a.cos(), y + rr * a.sin())
                    })
                    .collect();
                let _ = write!(s, r#"<polygon points="{}"/>"#, pts.join(" "));
            }
            Marker::Diamond => {
                let _ = write!(
                    s,
                    r#"<polygon points="{:.1},{y:.1} {x:.1},{:.1} {:.1},{y:.1} {x:.1},{:.1}"/>"#,
                    x - r,
                    y - r,
                    x + r,
                    y + r
                );
            }
        }
    }
    s.push_str("</g>");
    s
}

/// `<`, `>` and `&` escaped for SVG text.
pub(crate) fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
