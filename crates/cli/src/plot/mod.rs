//! Plots for the CLI, written as SVG and PNG (a person would rather look than read).
//!
//! A [`Figure`] is one set of axes with layers drawn in order: shaded [`Figure::heatmap`]s
//! (cost landscapes, densities) with a colour bar, [`Figure::line`]s, [`Figure::markers`]
//! and reference lines. Labelled layers are listed in a legend above the axes, never over
//! the data. One colour ramp is used everywhere, and dark always means where the density is
//! high: low cost, or high density ([`Shading`]). [`save`] lays one or more figures out in
//! a grid of panels and writes `PATH.svg` and `PATH.png` (the extension of `PATH`, if any,
//! is replaced). The SVG is produced by our own writer ([`render`]); the PNG is the same
//! drawing rasterized by `resvg` (pure Rust), with text set in a system sans-serif font when
//! the machine has one (without fonts the PNG has no text, the SVG is unaffected).

mod axis;
mod chart;
mod figure;
mod heat;
mod render;
mod shapes;
pub mod viewer;

pub use chart::{convergence_chart, SweepPoint};
#[allow(unused_imports)] // used by the commands that draw figures
pub use figure::{Color, Figure, Marker, MarkerStyle, Shading, Stroke, BLACK, PALETTE, WHITE};

use anyhow::Context;
use std::path::{Path, PathBuf};

/// Lays `figures` out in `columns` panels per row and writes `path` with both the `.svg` and
/// the `.png` extension. Returns the two paths written.
pub fn save(figures: &[Figure], columns: usize, path: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let doc = render::document(figures, columns.max(1));
    let svg_path = path.with_extension("svg");
    let png_path = path.with_extension("png");
    std::fs::write(&svg_path, &doc.svg)
        .with_context(|| format!("cannot write the plot {}", svg_path.display()))?;
    let png = rasterize(&doc)?;
    std::fs::write(&png_path, png)
        .with_context(|| format!("cannot write the plot {}", png_path.display()))?;
    Ok(vec![svg_path, png_path])
}

/// The document as PNG bytes at its own size: a white canvas, the heatmap images smoothly
/// scaled into their axes, then everything else rasterized from the SVG.
fn rasterize(doc: &render::Document) -> anyhow::Result<Vec<u8>> {
    use resvg::tiny_skia::{
        FilterQuality, IntSize, Paint, Pattern, Pixmap, Rect, SpreadMode, Transform,
    };
    use resvg::usvg;
    let mut opt = usvg::Options::default();
    let family = {
        let db = opt.fontdb_mut();
        db.load_system_fonts();
        // Map the generic family to a font that exists here (fontdb's default is Arial).
        let families: Vec<String> = db
            .faces()
            .flat_map(|f| f.families.iter().map(|(name, _)| name.clone()))
            .collect();
        let preferred = [
            "DejaVu Sans",
            "Liberation Sans",
            "Arial",
            "Helvetica",
            "Noto Sans",
        ];
        let found = preferred
            .iter()
            .find(|p| families.iter().any(|f| f == *p))
            .map(|p| p.to_string())
            .or_else(|| families.first().cloned());
        if let Some(name) = &found {
            db.set_sans_serif_family(name.clone());
        }
        found
    };
    if let Some(name) = family {
        opt.font_family = name;
    }
    let tree = usvg::Tree::from_str(&doc.png_svg, &opt)
        .context("internal error: the plot is not valid SVG")?;
    let size = tree.size().to_int_size();
    let mut pixmap =
        Pixmap::new(size.width(), size.height()).context("the plot has an empty size")?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    for r in &doc.rasters {
        let (Ok(w), Ok(h)) = (u32::try_from(r.nx), u32::try_from(r.ny)) else {
            continue;
        };
        let Some(img) = IntSize::from_wh(w, h).and_then(|s| Pixmap::from_vec(r.rgba.clone(), s))
        else {
            continue;
        };
        let (x, y, rw, rh) = r.rect;
        let to_axes = Transform::from_row(
            (rw / r.nx as f64) as f32,
            0.0,
            0.0,
            (rh / r.ny as f64) as f32,
            x as f32,
            y as f32,
        );
        let paint = Paint {
            shader: Pattern::new(
                img.as_ref(),
                SpreadMode::Pad,
                FilterQuality::Bilinear,
                1.0,
                to_axes,
            ),
            ..Paint::default()
        };
        let (cx, cy, cw, ch) = r.clip;
        if let Some(rect) = Rect::from_xywh(cx as f32, cy as f32, cw as f32, ch as f32) {
            pixmap.fill_rect(rect, &paint, Transform::identity(), None);
        }
    }
    resvg::render(&tree, Transform::default(), &mut pixmap.as_mut());
    pixmap
        .encode_png()
        .map_err(|e| anyhow::anyhow!("cannot encode the plot as PNG: {e}"))
}
