//! Holmes–Mow strain energy [7], its stress and its material tangent (MODEL §2).
//!
//! `W = α0 (e^Q − 1)`, `Q = α1(I1−3) + α2(I2−3) − b ln I3`.
#![allow(non_snake_case)]

use super::kinematics::Kinematics;
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

/// Holmes–Mow constants. Build with [`HolmesMow::from_hm_nu`] or
/// [`HolmesMow::from_febio`]; both give the same material for the same
/// Lamé constants, so FEBio users can reuse their values.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct HolmesMow {
    /// α0 (Pa)
    pub alpha0: f64,
    /// α1 (dimensionless)
    pub alpha1: f64,
    /// α2 (dimensionless)
    pub alpha2: f64,
    /// exponential stiffening `b = α1 + 2 α2` (dimensionless)
    pub b: f64,
}

/// Stress and tangent at one point. The tangent is kept in its closed form
/// and applied as a contraction, never stored as a 4th-order array.
#[derive(Clone, Debug)]
pub struct HolmesMowPoint {
    /// Strain energy density W (Pa)
    pub W: f64,
    /// Second Piola–Kirchhoff stress S (Pa)
    pub S: Matrix3<f64>,
    /// `4 α0 e^Q` (Pa)
    scale: f64,
    G: Matrix3<f64>,
    alpha2: f64,
    b: f64,
    C_inv: Matrix3<f64>,
}

impl HolmesMowPoint {
    /// `ℂ : E` for a symmetric `E`, with
    /// `ℂ = 4 α0 e^Q [G⊗G + α2 (I⊗I − 𝕀) + b C⁻¹⊙C⁻¹]` (MODEL §2).
    pub fn tangent_contract(&self, E: &Matrix3<f64>) -> Matrix3<f64> {
        let gg = self.G * self.G.dot(E);
        let ii = Matrix3::identity() * E.trace() - E;
        let cc = self.C_inv * E * self.C_inv;
        (gg + ii * self.alpha2 + cc * self.b) * self.scale
    }
}

impl HolmesMow {
    /// From the aggregate modulus `Hm` (Pa), Poisson's ratio `nu` and `b`.
    pub fn from_hm_nu(hm: f64, nu: f64, b: f64) -> Self {
        // λ = Hm ν/(1−ν), μ = Hm (1−2ν)/(2(1−ν)), so that λ + 2μ = Hm.
        let lambda = hm * nu / (1.0 - nu);
        let mu = hm * (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu));
        Self::from_lame(lambda, mu, b)
    }

    /// FEBio's "Holmes-Mow" parameters: Young's modulus `E` (Pa), `v`, `beta`.
    pub fn from_febio(e: f64, v: f64, beta: f64) -> Self {
        let lambda = e * v / ((1.0 + v) * (1.0 - 2.0 * v));
        let mu = e / (2.0 * (1.0 + v));
        Self::from_lame(lambda, mu, beta)
    }

    /// `α0 = Hm/(4b)`, `α1 = b(2μ − λ)/Hm`, `α2 = bλ/Hm` (MODEL §2).
    pub fn from_lame(lambda: f64, mu: f64, b: f64) -> Self {
        let hm = lambda + 2.0 * mu;
        Self {
            alpha0: hm / (4.0 * b),
            alpha1: b * (2.0 * mu - lambda) / hm,
            alpha2: b * lambda / hm,
            b,
        }
    }

    /// Aggregate modulus `Hm = 4 α0 b` (Pa).
    pub fn hm(&self) -> f64 {
        4.0 * self.alpha0 * self.b
    }

    /// W, S and the tangent at one point.
    pub fn evaluate(&self, k: &Kinematics) -> HolmesMowPoint {
        let I3 = k.J * k.J;
        let Q = self.alpha1 * (k.I1 - 3.0) + self.alpha2 * (k.I2 - 3.0) - self.b * I3.ln();
        let eQ = Q.exp();
        let I = Matrix3::identity();
        // G = α1 I + α2 (I1 I − C) − b C⁻¹
        let G = I * self.alpha1 + (I * k.I1 - k.C) * self.alpha2 - k.C_inv * self.b;
        HolmesMowPoint {
            W: self.alpha0 * (eQ - 1.0),
            S: G * (2.0 * self.alpha0 * eQ), // S = 2 α0 e^Q G
            scale: 4.0 * self.alpha0 * eQ,
            G,
            alpha2: self.alpha2,
            b: self.b,
            C_inv: k.C_inv,
        }
    }

    /// Poisson's ratio of the small-strain limit, `ν = λ/(2(λ + μ))`, from
    /// `λ = α2 Hm/b` and `2μ = (α1 + α2) Hm/b`.
    pub fn poisson(&self) -> f64 {
        let lambda = self.alpha2 / self.b;
        let two_mu = (self.alpha1 + self.alpha2) / self.b;
        lambda / (2.0 * lambda + two_mu)
    }

    /// The smallest eigenvalue (Pa) of the acoustic tensor
    /// `Q(n)_ik = A_iJkL n_J n_L`, `A = ∂P/∂F`, `P = F S`, over unit
    /// directions `n` (reference configuration), with the `n` that gives
    /// it; `None` for an inverted `F`.
    ///
    /// DESIGN: strong ellipticity (every such eigenvalue positive) is what
    /// makes the quasi-static problem well posed. Where it fails the law
    /// admits shear bands, and the discrete tangent turns singular: Newton's
    /// residual reaches round-off while its corrections stop shrinking.
    /// With `α1 = b(2μ − λ)/Hm` negative (ν above 1/3) Holmes–Mow loses it
    /// in compression: in uniaxial strain below J = 0.24 at ν = 0.34, 0.71 at
    /// 0.4, 0.88 at 0.45 and 0.98 at 0.49, for any b, and ν ≤ 1/3 keeps it
    /// down to J = 0.05 (the user trial of 2026-12-20:
    /// the confined cylinder stopped at ν ≥ 0.45 with no named cause).
    /// `Q(n) m = (nᵀS n) m + F (ℂ : sym(Fᵀ m nᵀ)) n` (from dP = dF S + F dS,
    /// dS = ℂ : sym(Fᵀ dF)), three contractions per direction; the
    /// directions are 1,200 points spread over the half sphere (±n give
    /// the same tensor): within 2e-4 Hm of the minimum over 40,000
    /// directions, at 30 random F with ν from 0 to 0.49.
    pub fn acoustic_minimum(&self, F: &Matrix3<f64>) -> Option<(f64, Vector3<f64>)> {
        let k = Kinematics::new(*F)?;
        let point = self.evaluate(&k);
        const N: usize = 1200;
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        let mut best = (f64::INFINITY, Vector3::z());
        for i in 0..N {
            // Fibonacci points on the upper half sphere: z from 1 to 0.
            let z = 1.0 - (i as f64 + 0.5) / N as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            let n = Vector3::new(r * phi.cos(), r * phi.sin(), z);
            let sn = (n.transpose() * point.S * n)[0];
            let mut q = Matrix3::zeros();
            for c in 0..3 {
                let m = Vector3::ith(c, 1.0);
                let dfe = F.transpose() * m * n.transpose();
                let e = (dfe + dfe.transpose()) * 0.5;
                let col = m * sn + F * point.tangent_contract(&e) * n;
                q.set_column(c, &col);
            }
            let q = (q + q.transpose()) * 0.5;
            let lowest = q.symmetric_eigenvalues().min();
            if lowest < best.0 {
                best = (lowest, n);
            }
        }
        Some(best)
    }

    /// The largest J below 1, down to `j_floor`, at which the law loses
    /// strong ellipticity in uniaxial strain `F = diag(1, 1, J)` (see
    /// [`Self::acoustic_minimum`]), to 1e-4; `None` if it keeps it.
    pub fn uniaxial_ellipticity_limit(&self, j_floor: f64) -> Option<f64> {
        let elliptic = |j: f64| {
            let f = super::kinematics::uniaxial(j);
            self.acoustic_minimum(&f).is_some_and(|(q, _)| q > 0.0)
        };
        let step = 0.01;
        let mut above: f64 = 1.0;
        loop {
            let j = (above - step).max(j_floor);
            if !elliptic(j) {
                let mut below = j;
                while above - below > 1e-4 {
                    let mid = 0.5 * (above + below);
                    if elliptic(mid) {
                        above = mid;
                    } else {
                        below = mid;
                    }
                }
                return Some(0.5 * (above + below));
            }
            if j <= j_floor {
                return None;
            }
            above = j;
        }
    }

    /// Uniaxial-strain nominal stress `Psc_zZ(J)` [45] and `dPsc/dJ`, for
    /// `F = diag(1,1,J)`. Only `b` and `Hm` matter.
    pub fn uniaxial_stress(&self, J: f64) -> (f64, f64) {
        let b = self.b;
        let hm2 = 0.5 * self.hm();
        // Psc = (Hm/2) (J² − 1) w, w = J^−(2b+1) exp(b(J² − 1)) as one exp.
        let w = (b * (J * J - 1.0) - (2.0 * b + 1.0) * J.ln()).exp();
        let dw = w * (2.0 * b * J - (2.0 * b + 1.0) / J);
        let g = J * J - 1.0;
        let (dg, e, de) = (2.0 * J, w, dw);
        (hm2 * g * e, hm2 * (dg * e + g * de))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::fd;
    use crate::material::kinematics::uniaxial;
    use nalgebra::{Matrix3, Rotation3, Vector3};

    fn paper() -> HolmesMow {
        HolmesMow::from_hm_nu(0.407e6, 0.3, 1.105)
    }

    fn sample_f() -> Matrix3<f64> {
        Matrix3::new(1.05, 0.1, -0.03, 0.02, 0.92, 0.07, -0.05, 0.04, 0.88)
    }

    #[test]
    fn parameterisations_agree_and_recover_hm() {
        let (hm, nu, b) = (0.407e6, 0.3, 1.105);
        let a = HolmesMow::from_hm_nu(hm, nu, b);
        let e = hm * (1.0 + nu) * (1.0 - 2.0 * nu) / (1.0 - nu);
        let f = HolmesMow::from_febio(e, nu, b);
        // Both routes are a few flops of the same algebra: round-off only.
        assert!((a.alpha0 - f.alpha0).abs() < 1e-9 * a.alpha0);
        assert!((a.alpha1 - f.alpha1).abs() < 1e-12);
        assert!((a.alpha2 - f.alpha2).abs() < 1e-12);
        assert!((a.hm() - hm).abs() < 1e-9 * hm);
        assert!((a.alpha1 + 2.0 * a.alpha2 - b).abs() < 1e-12);
    }

    #[test]
    fn stress_free_reference() {
        let k = Kinematics::new(Matrix3::identity()).unwrap();
        let p = paper().evaluate(&k);
        assert!(p.S.norm() < 1e-9, "S(I) = {}", p.S);
        assert!(p.W.abs() < 1e-9);
    }

    #[test]
    fn stress_is_derivative_of_energy() {
        // S = 2 ∂W/∂C, checked along symmetric directions of C.
        let m = paper();
        let F = sample_f();
        let C = F.transpose() * F;
        let energy = |C: &Matrix3<f64>| {
            let Fc = C.cholesky().unwrap().l().transpose(); // any F with FᵀF = C
            m.evaluate(&Kinematics::new(Fc).unwrap()).W
        };
        let S = m.evaluate(&Kinematics::new(F).unwrap()).S;
        for dir in fd::symmetric_directions() {
            let num = fd::central(|e| energy(&(C + dir * e)), 1e-6);
            let ana = 0.5 * S.dot(&dir);
            // Central differences of O(ε²·W''') with ε = 1e-6 on W ~ 1e5 Pa.
            assert!(
                (num - ana).abs() < 1e-6 * S.norm().max(1.0),
                "{num} vs {ana}"
            );
        }
    }

    #[test]
    fn tangent_is_derivative_of_stress() {
        // ℂ = 2 ∂S/∂C, checked by central differences for symmetric dC.
        let m = paper();
        let F = sample_f();
        let C = F.transpose() * F;
        let stress = |C: &Matrix3<f64>| {
            let Fc = C.cholesky().unwrap().l().transpose();
            m.evaluate(&Kinematics::new(Fc).unwrap()).S
        };
        let point = m.evaluate(&Kinematics::new(F).unwrap());
        for dir in fd::symmetric_directions() {
            let num = fd::central_mat(|e| stress(&(C + dir * e)), 1e-6) * 2.0;
            let ana = point.tangent_contract(&dir);
            let err = (num - ana).norm() / ana.norm().max(1.0);
            // Relative truncation error O(ε²) ≈ 1e-12 plus round-off
            // ~1e-16/ε ≈ 1e-10 of the stress scale.
            assert!(err < 1e-7, "relative error {err}");
        }
    }

    #[test]
    fn uniaxial_matches_eq45() {
        let m = paper();
        for &J in &[0.6, 0.8, 0.95, 1.0, 1.1, 1.4] {
            let k = Kinematics::new(uniaxial(J)).unwrap();
            let P = k.F * m.evaluate(&k).S;
            let (psc, dpsc) = m.uniaxial_stress(J);
            // Two evaluations of the same closed form: round-off of ~1e-16 Hm.
            assert!(
                (P[(2, 2)] - psc).abs() < 1e-8 * m.hm(),
                "J={J}: {} vs {psc}",
                P[(2, 2)]
            );
            // Off-axis components of P are lateral confinement stresses:
            // present, but not part of [45].
            let num = fd::central(|e| m.uniaxial_stress(J + e).0, 1e-7);
            assert!((num - dpsc).abs() < 1e-6 * m.hm(), "dPsc/dJ at {J}");
        }
    }

    #[test]
    fn small_strain_limit_is_linear_elasticity() {
        let m = paper();
        let (hm, nu) = (0.407e6, 0.3);
        let lambda = hm * nu / (1.0 - nu);
        let mu = hm * (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu));
        let eps = 1e-6;
        let grad = Matrix3::new(0.3, 0.1, -0.2, 0.4, -0.5, 0.2, 0.1, 0.3, 0.7) * eps;
        let strain = (grad + grad.transpose()) * 0.5;
        let k = Kinematics::new(Matrix3::identity() + grad).unwrap();
        let S = m.evaluate(&k).S;
        let lin = Matrix3::identity() * (lambda * strain.trace()) + strain * (2.0 * mu);
        // The nonlinear remainder is O(eps²·Hm) ≈ 1e-7 Pa against ~0.3 Pa.
        assert!((S - lin).norm() < 1e-4 * lin.norm(), "{S} vs {lin}");
    }

    #[test]
    fn acoustic_tensor_at_rest_is_lames() {
        // Small strain: Q(n) = μ I + (λ + μ) n⊗n, whose smallest eigenvalue
        // is μ for every n.
        for nu in [0.0, 0.3, 0.45] {
            let m = HolmesMow::from_hm_nu(0.407e6, nu, 1.105);
            let mu = 0.407e6 * (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu));
            let (q, _) = m.acoustic_minimum(&Matrix3::identity()).unwrap();
            // Closed forms of the same algebra: round-off of ~1e-16 Hm.
            assert!((q - mu).abs() < 1e-9 * 0.407e6, "ν = {nu}: {q} vs μ = {mu}");
            assert!((m.poisson() - nu).abs() < 1e-12);
        }
    }

    #[test]
    fn acoustic_tensor_is_the_derivative_of_p() {
        // Q(n) from central differences of P = F S along m⊗n, against the
        // closed form, at a sheared and compressed F, for the n it found.
        let m = HolmesMow::from_hm_nu(0.407e6, 0.47, 1.105);
        let F = sample_f();
        let (q, n) = m.acoustic_minimum(&F).unwrap();
        let p = |F: &Matrix3<f64>| F * m.evaluate(&Kinematics::new(*F).unwrap()).S;
        let mut num = Matrix3::zeros();
        for c in 0..3 {
            let dir = Vector3::ith(c, 1.0) * n.transpose();
            let d = fd::central_mat(|e| p(&(F + dir * e)), 1e-6);
            num.set_column(c, &(d * n));
        }
        let lowest = ((num + num.transpose()) * 0.5)
            .symmetric_eigenvalues()
            .min();
        // Truncation O(ε²) and round-off ~1e-16 Hm/ε: 1e-9 of Hm.
        assert!((lowest - q).abs() < 1e-6 * 0.407e6, "{lowest} vs {q}");
    }

    #[test]
    fn ellipticity_is_lost_in_compression_above_one_third() {
        // ν ≤ 0.3 keeps it down to compaction-like strains; above 1/3 it is
        // lost, at the J a dense scan of directions gives (numpy, 961
        // directions, steps of 0.01 in J: 0.70 at ν = 0.4, 0.88 at 0.45,
        // 0.97 at 0.49), the same for every b.
        for b in [0.5, 1.105, 2.0] {
            let at =
                |nu: f64| HolmesMow::from_hm_nu(0.407e6, nu, b).uniaxial_ellipticity_limit(0.2);
            assert_eq!(at(0.0), None);
            assert_eq!(at(0.3), None);
            for (nu, j) in [(0.4, 0.70), (0.45, 0.88), (0.49, 0.97)] {
                let jc = at(nu).unwrap();
                // The scan's step in J.
                assert!((jc - j).abs() < 0.011, "ν = {nu}, b = {b}: J = {jc}");
            }
        }
    }

    #[test]
    fn objectivity_of_s() {
        let m = paper();
        let F = sample_f();
        let R = Rotation3::from_axis_angle(
            &nalgebra::Unit::new_normalize(Vector3::new(0.3, -0.5, 0.8)),
            0.7,
        );
        let S1 = m.evaluate(&Kinematics::new(F).unwrap()).S;
        let S2 = m.evaluate(&Kinematics::new(R.matrix() * F).unwrap()).S;
        // S depends on C only, and C is invariant up to round-off.
        assert!((S1 - S2).norm() < 1e-9 * S1.norm());
    }
}
