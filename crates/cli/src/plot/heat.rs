//! Heatmaps: the colour ramp, the image of a grid of values (embedded in the SVG as a PNG,
//! composited directly into the PNG output), and the ticks of the colour bar.

use super::figure::{Color, Shading};

/// A sequential dark-to-light ramp, `u` in [0, 1]: 0 dark blue, 1 pale yellow (ColorBrewer's
/// YlGnBu, colour-blind safe and readable in grey). Its light end makes a calm background
/// for markers and trajectories, which gather where it is dark.
pub(crate) fn ramp(u: f64) -> Color {
    const STOPS: [(f64, f64, f64); 9] = [
        (8.0, 29.0, 88.0),
        (37.0, 52.0, 148.0),
        (34.0, 94.0, 168.0),
        (29.0, 145.0, 192.0),
        (65.0, 182.0, 196.0),
        (127.0, 205.0, 187.0),
        (199.0, 233.0, 180.0),
        (237.0, 248.0, 177.0),
        (255.0, 255.0, 217.0),
    ];
    let u = if u.is_finite() {
        u.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = u * (STOPS.len() - 1) as f64;
    let i = (s.floor() as usize).min(STOPS.len() - 2);
    let f = s - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    Color(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The map from values to the colour bar's coordinate `t` in [0, 1] (0 at the smallest
/// value shown, 1 at the largest), and from `t` to the ramp.
pub(crate) struct Scale {
    lo: f64,
    hi: f64,
    log: bool,
    dark_high: bool,
}

impl Scale {
    /// The scale of the finite `values` under `shading`.
    pub(crate) fn new(values: &[f64], shading: &Shading) -> Self {
        let finite = values.iter().copied().filter(|v| v.is_finite());
        let lo = finite.clone().fold(f64::INFINITY, f64::min);
        let hi = finite.fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
        Scale {
            lo,
            hi,
            log: shading.log,
            dark_high: shading.dark_high,
        }
    }

    fn g(&self, v: f64) -> f64 {
        if self.log {
            (v - self.lo).max(0.0).ln_1p()
        } else {
            v - self.lo
        }
    }

    /// Position of `v` along the colour bar, 0 (smallest) to 1 (largest).
    pub(crate) fn t(&self, v: f64) -> f64 {
        let span = self.g(self.hi);
        if span > 0.0 {
            (self.g(v) / span).clamp(0.0, 1.0)
        } else {
            0.5
        }
    }

    /// The colour at bar position `t`.
    pub(crate) fn color_at(&self, t: f64) -> Color {
        ramp(if self.dark_high { 1.0 - t } else { t })
    }

    /// About six round values to label a bar of `length` pixels with, and their positions.
    pub(crate) fn ticks(&self, length: f64) -> Vec<(f64, f64)> {
        let (lo, hi) = (self.lo, self.hi);
        if hi <= lo {
            return vec![(lo, 0.5)];
        }
        let mut out: Vec<(f64, f64)> = Vec::new();
        // Round linear values label a linear scale, and a logarithmic one that spans too
        // little for ln(1 + v) to differ much from v.
        if !self.log || hi - lo <= 10.0 {
            // A range that starts just above 0 (a density) is labelled from 0.
            if lo > 0.0 && lo < 0.02 * (hi - lo) {
                out.push((0.0, 0.0));
            }
            for v in super::axis::ticks(lo, hi) {
                out.push((v, self.t(v)));
            }
            out.dedup_by(|a, b| a.0 == b.0);
            return out;
        }
        // Round candidates, most round first (0 and the smallest value, rounded up, then
        // powers of ten; 2 and 5 times them only where the powers of ten are too few),
        // each kept when it is far enough from those already kept.
        let top = hi.abs().max(lo.abs()).log10().ceil() as i32;
        let bottom = ((hi - lo).log10().floor() as i32 - 2).min(-2);
        let min_gap = 22.0 / length.max(1.0);
        let keep = |v: f64, out: &mut Vec<(f64, f64)>| {
            if v < lo || v > hi || out.len() >= 7 {
                return;
            }
            let t = self.t(v);
            if out.iter().all(|&(_, u)| (u - t).abs() >= min_gap) {
                out.push((v, t));
            }
        };
        keep(0.0, &mut out);
        keep(ceil_sig(lo, 2), &mut out);
        for e in (bottom..=top).rev() {
            keep(10f64.powi(e), &mut out);
            keep(-(10f64.powi(e)), &mut out);
        }
        // The largest value, rounded down to one digit, labels the top.
        keep(-ceil_sig(-hi, 1), &mut out);
        for m in [2.0, 5.0] {
            if m > 1.0 && out.len() >= 4 {
                break;
            }
            for e in (bottom..=top).rev() {
                let v = m * 10f64.powi(e);
                keep(v, &mut out);
                keep(-v, &mut out);
            }
        }
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        out
    }
}

/// `v` rounded up to `sig` significant digits (so that it is not below `v`; the negative
/// of `ceil_sig(-v)` rounds down).
fn ceil_sig(v: f64, sig: i32) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    // Multiply or divide by an exact power of ten, so that round values stay exact.
    let k = sig - 1 - v.abs().log10().floor() as i32;
    let p = 10f64.powi(k.abs());
    if k >= 0 {
        (v * p).ceil() / p
    } else {
        (v / p).ceil() * p
    }
}

/// The grid as an image: RGBA bytes (premultiplied alpha; non-finite cells transparent),
/// `nx` wide and `ny` high, the first row at the top (the largest y).
pub(crate) fn rgba(values: &[f64], nx: usize, ny: usize, scale: &Scale) -> Vec<u8> {
    let mut px = Vec::with_capacity(4 * nx * ny);
    for row in 0..ny {
        let iy = ny - 1 - row;
        for ix in 0..nx {
            let v = values[iy * nx + ix];
            if v.is_finite() {
                let c = scale.color_at(scale.t(v));
                px.extend_from_slice(&[c.0, c.1, c.2, 255]);
            } else {
                px.extend_from_slice(&[0, 0, 0, 0]);
            }
        }
    }
    px
}

/// The image as a PNG file's bytes.
pub(crate) fn png(rgba: &[u8], nx: usize, ny: usize) -> Option<Vec<u8>> {
    use resvg::tiny_skia::{IntSize, Pixmap};
    let size = IntSize::from_wh(u32::try_from(nx).ok()?, u32::try_from(ny).ok()?)?;
    Pixmap::from_vec(rgba.to_vec(), size)?.encode_png().ok()
}

/// Standard base64 with padding (RFC 4648), for `data:` URLs.
pub(crate) fn base64(bytes: &[u8]) -> String {
    const ABC: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                s.push(ABC[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc_4648() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
        assert_eq!(base64(&[255, 254, 253]), "//79");
    }

    #[test]
    fn dark_means_low_cost_and_high_density() {
        let vals = [0.0, 1.0, 10.0, 100.0];
        let cost = Scale::new(&vals, &Shading::cost("cost"));
        let dark = ramp(0.0);
        assert_eq!(cost.color_at(cost.t(0.0)), dark);
        assert_eq!(cost.color_at(cost.t(100.0)), ramp(1.0));
        // Logarithmic: 10 sits about half-way between 0 and 100.
        assert!((cost.t(10.0) - 0.52).abs() < 0.01);
        let dens = Scale::new(&vals, &Shading::density("density"));
        assert_eq!(dens.color_at(dens.t(100.0)), dark);
        assert!((dens.t(10.0) - 0.1).abs() < 1e-12);
        let t = cost.ticks(300.0);
        assert!(t.len() >= 3 && t.iter().any(|&(v, _)| v == 10.0), "{t:?}");
        assert!(t.windows(2).all(|w| w[0].0 < w[1].0));
        assert_eq!(ceil_sig(0.00733, 2), 0.0074);
        let small = Scale::new(&[-1.0, 0.0], &Shading::cost("cost"));
        let t: Vec<f64> = small.ticks(300.0).iter().map(|p| p.0).collect();
        assert_eq!(t, vec![-1.0, -0.8, -0.6, -0.4, -0.2, 0.0]);
        assert_eq!(-ceil_sig(-891.2, 1), 800.0);
        let lin = dens.ticks(300.0);
        assert_eq!(lin.first().map(|p| p.0), Some(0.0));
    }

    #[test]
    fn images_are_top_row_first_with_blank_gaps() {
        let vals = [0.0, f64::NAN, 1.0, 2.0];
        let s = Scale::new(&vals, &Shading::density("p"));
        let px = rgba(&vals, 2, 2, &s);
        assert_eq!(px.len(), 16);
        // Top row is iy = 1: values 1 and 2; bottom row iy = 0: 0 and blank.
        assert_eq!(&px[4..8], &{
            let c = ramp(0.0);
            [c.0, c.1, c.2, 255]
        });
        assert_eq!(&px[12..16], &[0, 0, 0, 0]);
        let png = png(&px, 2, 2).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }
}
