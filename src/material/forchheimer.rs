//! The Darcy–Forchheimer friction factor [24], [47] and the choice of flow law.

use super::beta::BetaLaw;
use serde::Serialize;

/// `f(s) = 2 / (1 + sqrt(1 + 4s))` with `s = A |q_D|` [24], and `df/ds`.
/// `0 < f ≤ 1`, `f(0) = 1`. Written as `2/(1+r)` so that large `s` loses
/// no digits.
#[inline]
pub fn friction_factor(s: f64) -> (f64, f64) {
    let r = (1.0 + 4.0 * s).sqrt();
    let f = 2.0 / (1.0 + r);
    let df = -4.0 / ((1.0 + r) * (1.0 + r) * r); // MODEL §5
    (f, df)
}

/// How the fluid flows through the matrix.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum FlowLaw {
    /// Darcy's law: `f ≡ 1`.
    Darcy,
    /// Darcy–Forchheimer with a β law and the fluid's true density ρf (kg/m³).
    Forchheimer { beta: BetaLaw, rho_f: f64 },
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::fd;

    #[test]
    fn limits() {
        assert_eq!(friction_factor(0.0).0, 1.0);
        for &s in &[1e-8, 1e-5, 1e-3] {
            // f = 1 − s + 2s² − … : the remainder of f ≈ 1 − s is ≈ 2 s².
            let (f, _) = friction_factor(s);
            assert!((f - (1.0 - s)).abs() < 3.0 * s * s, "s = {s}");
        }
        for &s in &[1e6, 1e10, 1e14] {
            // f = s^(−1/2) (1 − 1/(2√s) + …): relative remainder ≈ 1/(2√s).
            let (f, _) = friction_factor(s);
            let rel = (f * s.sqrt() - 1.0).abs();
            assert!(rel < 1.0 / s.sqrt(), "s = {s}: rel {rel}");
        }
        for &s in &[0.0, 0.3, 1.0, 50.0, 1e6] {
            let (f, df) = friction_factor(s);
            assert!(f > 0.0 && f <= 1.0);
            let h = 1e-6 * s.max(1e-3);
            let num = fd::central(|e| friction_factor(s + e).0, h);
            assert!((num - df).abs() < 1e-7 * df.abs(), "s = {s}: {num} vs {df}");
        }
    }
}
