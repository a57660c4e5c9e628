//! The heat maps of figures B.8 and B.9 (SVG, rasterized to PNG by resvg).

use crate::{Knobs, Res, Summary};
use std::fmt::Write as _;

/// The heat maps of every peer in the summary, into `B5_FIGURES/b5_tt_vs_PEER.{svg,png}`
/// (default `docs/figures`).
pub fn draw_figures(kn: &Knobs, summary: &[Summary]) -> Res<()> {
    let dir = std::env::var("B5_FIGURES").unwrap_or_else(|_| "docs/figures".into());
    std::fs::create_dir_all(&dir)?;
    for (peer, title) in [
        ("vb", "TT-cross / variational Bayesian GMM (2k components)"),
        ("mlp", "TT-cross / MLP regression (min(E, cap) pdf values)"),
        ("em", "TT-cross / EM GMM (k components)"),
    ] {
        if summary.iter().any(|s| s.methods.contains_key(peer)) {
            let svg = heat_maps(kn, summary, peer, title);
            let path = format!("{dir}/b5_tt_vs_{peer}");
            std::fs::write(format!("{path}.svg"), &svg)?;
            std::fs::write(format!("{path}.png"), rasterize(&svg)?)?;
            eprintln!("wrote {path}.svg and .png");
        }
    }
    Ok(())
}

/// Two heat maps side by side (error ratio, time ratio): `d` across, `k` down, each cell
/// coloured by `log10(ratio)` (blue: TT better, red: TT worse) with the value written in.
fn heat_maps(kn: &Knobs, summary: &[Summary], peer: &str, title: &str) -> String {
    let (cell_w, cell_h) = (78.0, 54.0);
    let (left, top, gap) = (60.0, 70.0, 60.0);
    let nx = kn.dims.len() as f64;
    let ny = kn.ks.len() as f64;
    let panel_w = nx * cell_w;
    let width = left + 2.0 * panel_w + gap + 20.0;
    let height = top + ny * cell_h + 60.0;
    let mut s = String::new();
    let _ = write!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="sans-serif">"#
    );
    let _ = write!(
        s,
        r#"<rect width="100%" height="100%" fill="white"/><text x="{}" y="24" font-size="16" text-anchor="middle">{title}</text>"#,
        width / 2.0
    );
    for (p, label) in ["log10 error ratio", "log10 time ratio"].iter().enumerate() {
        let x0 = left + p as f64 * (panel_w + gap);
        let _ = write!(
            s,
            r#"<text x="{}" y="{}" font-size="13" text-anchor="middle">{label}</text>"#,
            x0 + panel_w / 2.0,
            top - 22.0
        );
        for (i, &d) in kn.dims.iter().enumerate() {
            let _ = write!(
                s,
                r#"<text x="{}" y="{}" font-size="12" text-anchor="middle">d={d}</text>"#,
                x0 + (i as f64 + 0.5) * cell_w,
                top + ny * cell_h + 18.0
            );
        }
        for (j, &k) in kn.ks.iter().enumerate() {
            let _ = write!(
                s,
                r#"<text x="{}" y="{}" font-size="12" text-anchor="end">k={k}</text>"#,
                x0 - 6.0,
                top + (j as f64 + 0.5) * cell_h + 4.0
            );
            for (i, &d) in kn.dims.iter().enumerate() {
                let Some(r) = summary
                    .iter()
                    .find(|c| c.d == d && c.k == k)
                    .and_then(|c| c.ratios.get(peer))
                else {
                    continue;
                };
                let v = if p == 0 { r.0 } else { r.1 }.log10();
                let (x, y) = (x0 + i as f64 * cell_w, top + j as f64 * cell_h);
                let _ = write!(
                    s,
                    r#"<rect x="{x}" y="{y}" width="{cell_w}" height="{cell_h}" fill="{}" stroke="white"/>"#,
                    colour(v)
                );
                let ink = if v.abs() > 2.5 { "white" } else { "black" };
                let _ = write!(
                    s,
                    r#"<text x="{}" y="{}" font-size="15" text-anchor="middle" fill="{ink}">{v:+.1}</text>"#,
                    x + cell_w / 2.0,
                    y + cell_h / 2.0 + 5.0
                );
            }
        }
    }
    let _ = write!(
        s,
        r#"<text x="{}" y="{}" font-size="11" text-anchor="middle">blue: TT smaller (better / faster); means over {} seed(s) per cell</text></svg>"#,
        width / 2.0,
        height - 12.0,
        kn.seeds
    );
    s
}

/// Diverging ramp for `log10` ratios, saturating at `+-4`: blue below 0, red above.
fn colour(v: f64) -> String {
    let t = if v.is_finite() {
        (v / 4.0).clamp(-1.0, 1.0)
    } else {
        0.0
    };
    let fade = |c: f64, a: f64| (255.0 + (c - 255.0) * a).round() as u8;
    let (r, g, b) = if t < 0.0 {
        (33.0, 102.0, 172.0)
    } else {
        (178.0, 24.0, 43.0)
    };
    let a = t.abs();
    format!("rgb({},{},{})", fade(r, a), fade(g, a), fade(b, a))
}

/// The SVG as PNG bytes (text in a system sans-serif font when there is one).
fn rasterize(svg: &str) -> Res<Vec<u8>> {
    use resvg::tiny_skia::{Pixmap, Transform};
    use resvg::usvg;
    let mut opt = usvg::Options::default();
    let db = opt.fontdb_mut();
    db.load_system_fonts();
    // fontdb maps `sans-serif` to Arial; use a sans-serif font that exists here.
    let found = ["DejaVu Sans", "Liberation Sans", "Arial", "Noto Sans"]
        .into_iter()
        .find(|name| {
            db.faces()
                .any(|f| f.families.iter().any(|(n, _)| n == name))
        });
    if let Some(name) = found {
        db.set_sans_serif_family(name);
        opt.font_family = name.to_string();
    }
    let tree = usvg::Tree::from_str(svg, &opt)?;
    let size = tree.size().to_int_size();
    let mut pixmap = Pixmap::new(size.width(), size.height()).ok_or("empty figure")?;
    resvg::render(&tree, Transform::default(), &mut pixmap.as_mut());
    Ok(pixmap.encode_png()?)
}
