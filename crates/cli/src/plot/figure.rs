//! [`Figure`]: one set of axes with heatmap, line, marker and reference-line layers. The SVG
//! writer is [`super::render`].

/// An RGB colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Color(pub u8, pub u8, pub u8);

impl Color {
    /// `#rrggbb`.
    pub(crate) fn hex(self) -> String {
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

/// Black, for outlines and text.
pub const BLACK: Color = Color(0, 0, 0);

/// White, for outlines on dark backgrounds.
pub const WHITE: Color = Color(255, 255, 255);

/// The shape of a point marker.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    /// A filled disc.
    Circle,
    /// A five-pointed star: the marker of a best solution.
    Star,
    /// A diamond: the marker of a start point.
    Diamond,
}

/// How markers are drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MarkerStyle {
    /// The shape.
    pub shape: Marker,
    /// Fill colour.
    pub color: Color,
    /// Radius in pixels (of the circumscribed circle for stars and diamonds).
    pub size: f64,
    /// Fill opacity in [0, 1].
    pub opacity: f64,
    /// Outline colour, if any (1 px).
    pub outline: Option<Color>,
}

impl MarkerStyle {
    /// Small semi-transparent dots for many samples.
    pub fn dots(color: Color, size: f64) -> Self {
        MarkerStyle {
            shape: Marker::Circle,
            color,
            size,
            opacity: 0.75,
            outline: None,
        }
    }

    /// A large outlined marker that stands out on any background.
    pub fn highlight(shape: Marker, color: Color) -> Self {
        MarkerStyle {
            shape,
            color,
            size: 9.0,
            opacity: 1.0,
            outline: Some(BLACK),
        }
    }
}

/// How a line is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stroke {
    /// Colour.
    pub color: Color,
    /// Width in pixels.
    pub width: f64,
    /// Opacity in [0, 1].
    pub opacity: f64,
    /// Dashed instead of solid.
    pub dashed: bool,
}

impl Stroke {
    /// A solid line of 1.8 px.
    pub fn solid(color: Color) -> Self {
        Stroke {
            color,
            width: 1.8,
            opacity: 1.0,
            dashed: false,
        }
    }

    /// A dashed line of 1.4 px (reference lines).
    pub fn dashed(color: Color) -> Self {
        Stroke {
            color,
            width: 1.4,
            opacity: 1.0,
            dashed: true,
        }
    }
}

/// How a heatmap's values map to colours: one colour ramp everywhere (viridis, dark to
/// light), with the end that is dark chosen so that dark always means "where the density is
/// high": low cost, or high density. A colour bar beside the axes shows the mapping.
#[derive(Clone, Debug, PartialEq)]
pub struct Shading {
    /// What the colour shows, written beside the colour bar.
    pub label: String,
    /// Colours follow `ln(1 + v - min v)` (costs spanning decades) instead of `v`.
    pub log: bool,
    /// High values are dark (densities) instead of low values (costs).
    pub dark_high: bool,
}

impl Shading {
    /// A cost: dark is low, on a logarithmic scale above the smallest value.
    pub fn cost(label: &str) -> Self {
        Shading {
            label: label.to_string(),
            log: true,
            dark_high: false,
        }
    }

    /// A density: dark is high, on a linear scale.
    pub fn density(label: &str) -> Self {
        Shading {
            label: label.to_string(),
            log: false,
            dark_high: true,
        }
    }
}

pub(crate) enum Layer {
    Heatmap {
        values: Vec<f64>,
        nx: usize,
        ny: usize,
        x: (f64, f64),
        y: (f64, f64),
        shading: Shading,
    },
    Line {
        xs: Vec<f64>,
        ys: Vec<f64>,
        stroke: Stroke,
        label: String,
    },
    Markers {
        xs: Vec<f64>,
        ys: Vec<f64>,
        style: MarkerStyle,
        label: String,
    },
    HLine {
        y: f64,
        stroke: Stroke,
        label: String,
    },
    Text {
        x: f64,
        y: f64,
        text: String,
    },
}

/// One set of axes. Build it with the chaining methods, add layers, then [`super::save`] it.
/// Labelled layers get a legend above the axes, outside the data; a heatmap gets a colour
/// bar on the right.
pub struct Figure {
    pub(crate) title: String,
    pub(crate) x_label: String,
    pub(crate) y_label: String,
    pub(crate) width: f64,
    pub(crate) height: f64,
    pub(crate) x_range: Option<(f64, f64)>,
    pub(crate) y_range: Option<(f64, f64)>,
    pub(crate) log_y: bool,
    pub(crate) layers: Vec<Layer>,
}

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

    /// A smoothly shaded grid of `nx x ny` values over `x` x `y`; `values` is row-major with
    /// the y index slowest (`values[iy * nx + ix]`, iy = 0 at `y.0`), the value of each cell
    /// at its centre. Non-finite cells are left blank. The colours follow `shading`, which
    /// also labels the colour bar.
    pub fn heatmap(
        &mut self,
        values: &[f64],
        nx: usize,
        ny: usize,
        x: (f64, f64),
        y: (f64, f64),
        shading: Shading,
    ) -> &mut Self {
        if nx > 0 && ny > 0 && values.len() == nx * ny {
            self.layers.push(Layer::Heatmap {
                values: values.to_vec(),
                nx,
                ny,
                x,
                y,
                shading,
            });
        }
        self
    }

    /// A solid polyline through the points in order; non-finite points break the line.
    pub fn line(&mut self, xs: &[f64], ys: &[f64], color: Color, label: &str) -> &mut Self {
        self.line_styled(xs, ys, Stroke::solid(color), label)
    }

    /// [`Figure::line`] with a chosen stroke.
    pub fn line_styled(
        &mut self,
        xs: &[f64],
        ys: &[f64],
        stroke: Stroke,
        label: &str,
    ) -> &mut Self {
        self.layers.push(Layer::Line {
            xs: xs.to_vec(),
            ys: ys.to_vec(),
            stroke,
            label: label.to_string(),
        });
        self
    }

    /// Semi-transparent dots of the given radius in pixels.
    pub fn scatter(
        &mut self,
        xs: &[f64],
        ys: &[f64],
        color: Color,
        radius: f64,
        label: &str,
    ) -> &mut Self {
        self.markers(xs, ys, MarkerStyle::dots(color, radius), label)
    }

    /// Markers at the points.
    pub fn markers(
        &mut self,
        xs: &[f64],
        ys: &[f64],
        style: MarkerStyle,
        label: &str,
    ) -> &mut Self {
        self.layers.push(Layer::Markers {
            xs: xs.to_vec(),
            ys: ys.to_vec(),
            style,
            label: label.to_string(),
        });
        self
    }

    /// A horizontal reference line across the axes at `y`.
    pub fn hline(&mut self, y: f64, stroke: Stroke, label: &str) -> &mut Self {
        self.layers.push(Layer::HLine {
            y,
            stroke,
            label: label.to_string(),
        });
        self
    }

    /// A small note next to the point (`x`, `y`): above and to the right, or to the left
    /// near the right edge.
    pub fn note(&mut self, x: f64, y: f64, text: &str) -> &mut Self {
        self.layers.push(Layer::Text {
            x,
            y,
            text: text.to_string(),
        });
        self
    }

    /// The data ranges of the axes, in axis units (log10 of y on a logarithmic axis).
    pub(crate) fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let mut xr = (f64::INFINITY, f64::NEG_INFINITY);
        let mut yr = (f64::INFINITY, f64::NEG_INFINITY);
        let grow = |r: &mut (f64, f64), v: f64| {
            if v.is_finite() {
                r.0 = r.0.min(v);
                r.1 = r.1.max(v);
            }
        };
        let ty = |b: f64| if self.log_y { b.log10() } else { b };
        let usable = |b: f64| b.is_finite() && !(self.log_y && b <= 0.0);
        let mut has_heat = false;
        for l in &self.layers {
            match l {
                Layer::Heatmap { x, y, .. } => {
                    has_heat = true;
                    grow(&mut xr, x.0);
                    grow(&mut xr, x.1);
                    grow(&mut yr, y.0);
                    grow(&mut yr, y.1);
                }
                Layer::Line { xs, ys, .. } | Layer::Markers { xs, ys, .. } => {
                    for (&a, &b) in xs.iter().zip(ys) {
                        if a.is_finite() && usable(b) {
                            grow(&mut xr, a);
                            grow(&mut yr, ty(b));
                        }
                    }
                }
                Layer::HLine { y, .. } => {
                    if usable(*y) {
                        grow(&mut yr, ty(*y));
                    }
                }
                Layer::Text { .. } => {}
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
                    // Whole decades, with a little room when a point sits on one.
                    let lo = (r.0 - 0.05).floor();
                    let hi = (r.1 + 0.05).ceil();
                    (lo, hi.max(lo + 1.0))
                } else if has_heat {
                    r
                } else {
                    let pad = 0.04 * (r.1 - r.0);
                    (r.0 - pad, r.1 + pad)
                }
            }
        };
        (fix(xr), fix(yr))
    }
}
