//! Numbers with units, as a researcher writes them.

/// `value` in the SI prefix that leaves 1 ≤ |mantissa| < 1000, with four
/// significant digits: `si(4.07e5, "Pa")` is "407 kPa", `si(2e-3, "m")`
/// "2 mm". Zero, NaN and values outside the prefixes fall back to `{:e}`.
pub fn si(value: f64, unit: &str) -> String {
    const PREFIXES: [(f64, &str); 9] = [
        (1e9, "G"),
        (1e6, "M"),
        (1e3, "k"),
        (1.0, ""),
        (1e-3, "m"),
        (1e-6, "µ"),
        (1e-9, "n"),
        (1e-12, "p"),
        (1e-15, "f"),
    ];
    let a = value.abs();
    if value == 0.0 || !value.is_finite() {
        return format!("{value} {unit}");
    }
    match PREFIXES.iter().find(|(s, _)| a >= *s * 0.9995) {
        Some((s, p)) if a < 1e12 => format!("{} {p}{unit}", sig4(value / s)),
        _ => format!("{value:e} {unit}"),
    }
}

/// Four significant digits without trailing zeros: 407, 19.63, 0.1.
pub fn sig4(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = (3 - x.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let s = format!("{x:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// An area (m²) in mm², the unit of cartilage samples.
pub fn mm2(area: f64) -> String {
    format!("{} mm²", sig4(area * 1e6))
}

/// A list of seconds as the run takes them: sorted, once each, every digit
/// the case gave ("10, 100 s"). Four digits showed 50, 50.00001 and 50.001
/// as "50, 50, 50", and the case's order and repeats were echoed although
/// the run steps onto each time once, in order (the user trials of
/// 2026-12-20).
pub fn seconds(times: &[f64]) -> String {
    let mut sorted: Vec<f64> = times.iter().copied().filter(|t| t.is_finite()).collect();
    sorted.sort_by(f64::total_cmp);
    sorted.dedup();
    if sorted.is_empty() {
        return "none".into();
    }
    let shown: Vec<String> = sorted
        .iter()
        .map(|&t| crate::app::setup::short(t))
        .collect();
    format!("{} s", shown.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefixes_and_digits() {
        assert_eq!(si(4.07e5, "Pa"), "407 kPa");
        assert_eq!(si(-99923.8, "Pa"), "-99.92 kPa");
        assert_eq!(si(2e-3, "m"), "2 mm");
        assert_eq!(si(3.8e-8, "m"), "38 nm");
        assert_eq!(si(0.0, "Pa"), "0 Pa");
        assert_eq!(sig4(0.1), "0.1");
        assert_eq!(sig4(1.105), "1.105");
        assert_eq!(seconds(&[10.0, 100.0]), "10, 100 s");
        assert_eq!(
            seconds(&[50.001, 50.0, 50.00001, 50.0, 1e-5]),
            "1e-5, 50, 50.00001, 50.001 s"
        );
    }
}
