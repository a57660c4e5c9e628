//! Axis ticks and their labels.

/// About six round tick values covering [lo, hi].
pub(crate) fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = hi - lo;
    if span.is_nan() || span <= 0.0 || !span.is_finite() {
        return vec![lo];
    }
    // step = m 10^e; ticks n m 10^e computed as (n m) scaled by an exact power of ten, so
    // that round ticks are exactly round (-0.6, not -0.6000000000000001).
    let e = (span / 5.0).log10().floor() as i32;
    let scale = |x: f64| {
        if e >= 0 {
            x * 10f64.powi(e)
        } else {
            x / 10f64.powi(-e)
        }
    };
    let m = [1.0, 2.0, 2.5, 5.0, 10.0]
        .into_iter()
        .find(|&m| span / scale(m) <= 6.5)
        .unwrap_or(10.0);
    let step = scale(m);
    let first = (lo / step).ceil();
    let mut out = Vec::new();
    for k in 0..20 {
        let v = scale((first + f64::from(k)) * m);
        if v > hi + 1e-9 * span {
            break;
        }
        out.push(if v.abs() < 1e-12 * span { 0.0 } else { v });
    }
    out
}

/// Whole decades in [lo, hi] (log10 units), at most about eight.
pub(crate) fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi < lo {
        return Vec::new();
    }
    let step = ((hi - lo) / 8.0).ceil().max(1.0);
    let mut v = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while v <= hi + 1e-9 && out.len() < 40 {
        out.push(v);
        v += step;
    }
    out
}

/// `10` with the exponent `e` in superscript digits: `10⁻³`.
pub(crate) fn power_of_ten(e: f64) -> String {
    const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let e = e.round() as i64;
    let mut s = String::from("10");
    if e < 0 {
        s.push('⁻');
    }
    for d in e.unsigned_abs().to_string().bytes() {
        s.push(SUP[usize::from(d - b'0')]);
    }
    s
}

/// A round tick value: plain from 0.001 to below 1e6, otherwise `2.5e-7`.
pub(crate) fn tick_label(v: f64) -> String {
    let a = v.abs();
    let trim = |s: String| {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    if a != 0.0 && !(1e-3..1e6).contains(&a) {
        let s = format!("{v:.2e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        format!("{}e{e}", trim(m.to_string()))
    } else {
        let s = trim(format!("{v:.4}"));
        if s == "-0" {
            "0".to_string()
        } else {
            s
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert_eq!(tick_label(0.25), "0.25");
        assert_eq!(tick_label(150000.0), "150000");
        assert_eq!(tick_label(2.5e6), "2.5e6");
        assert_eq!(tick_label(-0.0), "0");
        assert_eq!(power_of_ten(-13.0), "10⁻¹³");
        assert_eq!(power_of_ten(0.0), "10⁰");
        assert_eq!(
            log_ticks(-14.0, -8.0),
            vec![-14.0, -13.0, -12.0, -11.0, -10.0, -9.0, -8.0]
        );
        assert!(log_ticks(-30.0, 0.0).len() <= 11);
    }
}
