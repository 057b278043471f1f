//! β-factor laws [42] (MODEL §5, paper Table 1):
//! `β = c0 · κ_eff^c1 · φf^c2 · τ^c3` (1/m) with `κ_eff = μ_f k_eq` (m²).

use serde::Serialize;

/// The ten published laws, by their stable names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum NamedBeta {
    ThauvinMohanty,
    Jones,
    Ergun,
    Geertsma,
    JanicekKatz,
    Pascal,
    Tek,
    ColesHartman,
    Li,
    Aminian,
}

impl NamedBeta {
    pub const ALL: [NamedBeta; 10] = [
        NamedBeta::ThauvinMohanty,
        NamedBeta::Jones,
        NamedBeta::Ergun,
        NamedBeta::Geertsma,
        NamedBeta::JanicekKatz,
        NamedBeta::Pascal,
        NamedBeta::Tek,
        NamedBeta::ColesHartman,
        NamedBeta::Li,
        NamedBeta::Aminian,
    ];

    /// The stable name used in case files, CSV files and the CLI.
    pub fn name(self) -> &'static str {
        match self {
            NamedBeta::ThauvinMohanty => "thauvin-mohanty",
            NamedBeta::Jones => "jones",
            NamedBeta::Ergun => "ergun",
            NamedBeta::Geertsma => "geertsma",
            NamedBeta::JanicekKatz => "janicek-katz",
            NamedBeta::Pascal => "pascal",
            NamedBeta::Tek => "tek",
            NamedBeta::ColesHartman => "coles-hartman",
            NamedBeta::Li => "li",
            NamedBeta::Aminian => "aminian",
        }
    }

    /// Who published it (for `biphasic laws`).
    pub fn authors(self) -> &'static str {
        match self {
            NamedBeta::ThauvinMohanty => "Thauvin & Mohanty",
            NamedBeta::Jones => "Jones",
            NamedBeta::Ergun => "Ergun",
            NamedBeta::Geertsma => "Geertsma",
            NamedBeta::JanicekKatz => "Janicek & Katz",
            NamedBeta::Pascal => "Pascal et al.",
            NamedBeta::Tek => "Tek et al.",
            NamedBeta::ColesHartman => "Coles & Hartman",
            NamedBeta::Li => "Li et al.",
            NamedBeta::Aminian => "Aminian et al.",
        }
    }

    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|l| l.name() == s)
    }

    /// `(c0, c1, c2)` of Table 1; `c3 = 0` for all of them.
    pub fn coefficients(self) -> (f64, f64, f64) {
        match self {
            NamedBeta::ThauvinMohanty => (2.6591e-6, -0.98, -0.29),
            NamedBeta::Jones => (4.9659e-8, -1.55, 0.0),
            NamedBeta::Ergun => (1.419e-2, -0.5, -5.5),
            NamedBeta::Geertsma => (1.581e-1, -0.5, -5.5),
            NamedBeta::JanicekKatz => (5.8737e-7, -1.25, -0.75),
            NamedBeta::Pascal => (3.6899e-2, -1.176, 0.0),
            NamedBeta::Tek => (2.9956e-4, -1.2, 0.0),
            NamedBeta::ColesHartman => (9.4324e-11, -1.88, -0.449),
            NamedBeta::Li => (1.1e-3, -1.0, -1.0),
            NamedBeta::Aminian => (3.7595, -0.85, 0.0),
        }
    }
}

/// A β law ready to evaluate (static dispatch in the hot loop).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum BetaLaw {
    /// `β = c0 κ^c1 φf^c2 τ^c3`, κ in m², β in 1/m.
    Power {
        c0: f64,
        c1: f64,
        c2: f64,
        c3: f64,
        tau: f64,
        mu_f: f64,
    },
    /// A constant β (1/m).
    Constant(f64),
}

impl BetaLaw {
    /// One of Table 1's laws with tortuosity `tau` and fluid viscosity `mu_f` (Pa·s).
    pub fn named(law: NamedBeta, tau: f64, mu_f: f64) -> Self {
        let (c0, c1, c2) = law.coefficients();
        BetaLaw::Power {
            c0,
            c1,
            c2,
            c3: 0.0,
            tau,
            mu_f,
        }
    }

    /// `(β, ∂β/∂k_eq, ∂β/∂φf)` at `k_eq` (m⁴/(N·s)) and porosity `φf`.
    pub fn evaluate(&self, k_eq: f64, phi_f: f64) -> (f64, f64, f64) {
        self.evaluate_ln(k_eq, self.ln_kappa(k_eq), phi_f)
    }

    /// `ln κ_eff = ln(μ_f k)` (0 for a constant β, which does not use it).
    #[inline]
    pub fn ln_kappa(&self, k: f64) -> f64 {
        match *self {
            BetaLaw::Power { mu_f, .. } => (mu_f * k).ln(),
            BetaLaw::Constant(_) => 0.0,
        }
    }

    /// [`BetaLaw::evaluate`] with `ln κ_eff` given: the 1D column knows it
    /// from the conductivity's own logarithm, and a logarithm less per flux
    /// point was 6% of the paper's 20-run study.
    #[inline]
    pub fn evaluate_ln(&self, k_eq: f64, ln_kappa: f64, phi_f: f64) -> (f64, f64, f64) {
        match *self {
            BetaLaw::Power {
                c0,
                c1,
                c2,
                c3,
                tau,
                ..
            } => {
                let mut log = c1 * ln_kappa; // κ_eff [42]
                if c2 != 0.0 {
                    log += c2 * phi_f.ln();
                }
                if c3 != 0.0 {
                    log += c3 * tau.ln();
                }
                let beta = c0 * log.exp();
                (beta, beta * c1 / k_eq, beta * c2 / phi_f)
            }
            BetaLaw::Constant(b) => (b, 0.0, 0.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::fd;

    #[test]
    fn names_round_trip_and_are_unique() {
        for l in NamedBeta::ALL {
            assert_eq!(NamedBeta::from_name(l.name()), Some(l));
        }
        assert_eq!(NamedBeta::from_name("darcy"), None);
    }

    #[test]
    fn derivatives_for_every_law() {
        let (keq, phi) = (3e-14, 0.7);
        for l in NamedBeta::ALL {
            let law = BetaLaw::named(l, 1.3, 2e-3);
            let (b, dk, dphi) = law.evaluate(keq, phi);
            assert!(b.is_finite() && b > 0.0, "{}", l.name());
            let nk = fd::central(|e| law.evaluate(keq + e, phi).0, 1e-6 * keq);
            let np = fd::central(|e| law.evaluate(keq, phi + e).0, 1e-6);
            // Power laws: relative O(ε²) truncation with ε = 1e-6.
            assert!((nk - dk).abs() < 1e-7 * dk.abs(), "{}: dβ/dk", l.name());
            if dphi != 0.0 {
                assert!((np - dphi).abs() < 1e-7 * dphi.abs(), "{}: dβ/dφ", l.name());
            }
        }
    }

    #[test]
    fn tek_value_by_hand() {
        // β = 2.9956e-4 · (2e-3 · 1e-13)^(−1.2) computed independently.
        let (b, _, _) = BetaLaw::named(NamedBeta::Tek, 1.0, 2e-3).evaluate(1e-13, 0.8);
        let expected = 2.9956e-4 * (-1.2f64 * (2e-16f64).ln()).exp();
        assert!((b - expected).abs() < 1e-12 * expected);
    }
}
