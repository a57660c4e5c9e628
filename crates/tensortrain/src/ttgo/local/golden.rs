//! Golden-section search of a scalar function on an interval.

/// Minimize `f` on `[a, b]` by golden-section search: at most `max_steps` steps, each
/// shrinking the bracket by `0.618`, stopping early once it is at rounding level. Returns
/// the better of the two interior points and its value. For a unimodal `f` this is the
/// minimizer to within the final bracket; otherwise a local minimizer. One evaluation per
/// step, no allocation.
pub fn golden_section(
    f: impl Fn(f64) -> f64,
    mut a: f64,
    mut b: f64,
    max_steps: usize,
) -> (f64, f64) {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..max_steps {
        if b - a <= 4.0 * f64::EPSILON * b.abs().max(1.0) {
            break;
        }
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    if fc < fd {
        (c, fc)
    } else {
        (d, fd)
    }
}

#[cfg(test)]
mod tests {
    use super::golden_section;

    #[test]
    fn finds_the_minimum_of_a_parabola_and_respects_the_step_cap() {
        let f = |x: f64| (x - 0.3).powi(2) + 1.0;
        let (x, v) = golden_section(f, -1.0, 2.0, 200);
        assert!((x - 0.3).abs() < 1e-7, "{x}");
        assert_eq!(v, f(x));
        // Ten steps leave a bracket of 3 * 0.618^10 = 0.024 around the minimizer.
        let (x, _) = golden_section(f, -1.0, 2.0, 10);
        assert!((x - 0.3).abs() < 3.0 * 0.618f64.powi(10), "{x}");
        // A monotone function: the end of the interval it decreases towards.
        let (x, _) = golden_section(|x| -x, 0.0, 1.0, 200);
        assert!(x > 1.0 - 1e-7);
    }
}
