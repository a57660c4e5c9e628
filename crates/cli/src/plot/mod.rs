//! Plots for the CLI, written as SVG and PNG (a person would rather look than read).
//!
//! A [`Figure`] is one set of axes with layers drawn in order: filled [`Figure::heatmap`]s
//! (cost contours, densities), [`Figure::line`]s and [`Figure::scatter`]s. [`save`] lays one or
//! more figures out in a grid of panels and writes `PATH.svg` and `PATH.png` (the extension of
//! `PATH`, if any, is replaced). The SVG is produced by our own writer; the PNG is the same SVG
//! rasterized by `resvg` (pure Rust), with text set in a system sans-serif font when the
//! machine has one (without fonts the PNG has no text, the SVG is unaffected).

mod chart;
mod figure;

pub use chart::{log_line_chart, Point};
#[allow(unused_imports)] // used by the commands that draw figures
pub use figure::{Color, Figure, PALETTE};

use anyhow::Context;
use std::path::{Path, PathBuf};

/// Lays `figures` out in `columns` panels per row and writes `path` with both the `.svg` and
/// the `.png` extension. Returns the two paths written.
pub fn save(figures: &[Figure], columns: usize, path: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let svg = figure::panels_svg(figures, columns.max(1));
    save_svg(&svg, path)
}

/// Writes an SVG document to `path.svg` and its rasterization to `path.png`.
pub fn save_svg(svg: &str, path: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let svg_path = path.with_extension("svg");
    let png_path = path.with_extension("png");
    std::fs::write(&svg_path, svg)
        .with_context(|| format!("cannot write the plot {}", svg_path.display()))?;
    let png = svg_to_png(svg)?;
    std::fs::write(&png_path, png)
        .with_context(|| format!("cannot write the plot {}", png_path.display()))?;
    Ok(vec![svg_path, png_path])
}

/// Rasterizes an SVG document to PNG bytes at its own size.
pub fn svg_to_png(svg: &str) -> anyhow::Result<Vec<u8>> {
    use resvg::{tiny_skia, usvg};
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
    let tree =
        usvg::Tree::from_str(svg, &opt).context("internal error: the plot is not valid SVG")?;
    let size = tree.size().to_int_size();
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height())
        .context("the plot has an empty size")?;
    resvg::render(&tree, tiny_skia::Transform::default(), &mut pixmap.as_mut());
    pixmap
        .encode_png()
        .map_err(|e| anyhow::anyhow!("cannot encode the plot as PNG: {e}"))
}
