//! The biphasic mixture at one point: solid + conductivity + flow law.
//!
//! The filtration velocity is a *law* here, `Q(F, H)` with `∂Q/∂H` and
//! `∂Q/∂F`, not code baked into an element: the 3D kernel and the 1D column
//! both call it (the 1D column through the scalar [`Mixture::flux_uniaxial`],
//! which a unit test ties to the 3D law).
#![allow(non_snake_case)]

use super::conductivity::{equivalent, material_tensor, Conductivity};
use super::forchheimer::{friction_factor, FlowLaw};
use super::holmes_mow::HolmesMow;
use super::kinematics::Kinematics;
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Mixture {
    pub solid: HolmesMow,
    pub conductivity: Conductivity,
    pub flow: FlowLaw,
    /// Referential solid fraction φsR (dimensionless, 0 < φsR < 1)
    pub phi_sR: f64,
}

/// Which derivatives of `Q(F, H)` a caller needs. The residual needs
/// none, the symmetric tangent only ∂Q/∂H, the consistent one both: the
/// nine directional derivatives ∂Q/∂F were 35% of a 3D run when every
/// residual evaluation computed them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FluxDerivatives {
    None,
    ByH,
    ByHAndF,
}

/// The filtration velocity and everything reported about it at one point.
/// The derivatives not asked for are zero.
#[derive(Clone, Debug)]
pub struct FluxPoint {
    /// Material filtration velocity `Q = −f K H` [28] (m/s)
    pub Q: Vector3<f64>,
    /// `∂Q_I/∂H_J`
    pub dQ_dH: Matrix3<f64>,
    /// `dQ_dF[I][(i, J)] = ∂Q_I/∂F_iJ`
    pub dQ_dF: [Matrix3<f64>; 3],
    /// Friction factor (1 for Darcy)
    pub f: f64,
    /// β (1/m); `None` for Darcy
    pub beta: Option<f64>,
    /// Equivalent scalar conductivity k_eq (m⁴/(N·s))
    pub k_eq: f64,
}

/// A referential conductivity `k0R` (m⁴/(N·s)) with `ln(μ_f k0R)` worked
/// out once, for the 1D column's flux points (see [`Mixture::k0_point`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct K0Point {
    pub k0R: f64,
    ln_kappa_R: f64,
}

/// The 1D (uniaxial) filtration velocity and its derivatives.
#[derive(Clone, Copy, Debug)]
pub struct UniaxialFlux {
    /// `Q_Z` (m/s)
    pub Q: f64,
    pub dQ_dJ: f64,
    pub dQ_dH: f64,
    pub f: f64,
    pub beta: Option<f64>,
}

impl Mixture {
    /// A flux point's `k0R` ready for [`Mixture::flux_uniaxial`].
    pub fn k0_point(&self, k0R: f64) -> K0Point {
        let ln_kappa_R = match self.flow {
            FlowLaw::Forchheimer { beta, .. } => beta.ln_kappa(k0R),
            FlowLaw::Darcy => 0.0,
        };
        K0Point { k0R, ln_kappa_R }
    }

    /// Porosity `φf = (J − φsR)/J` (MODEL §1).
    #[inline]
    pub fn porosity(&self, J: f64) -> f64 {
        (J - self.phi_sR) / J
    }

    /// β at a point in uniaxial strain (it depends on J, not on H).
    pub fn beta_uniaxial(&self, J: f64, k0R: f64) -> Option<f64> {
        match self.flow {
            FlowLaw::Darcy => None,
            FlowLaw::Forchheimer { beta, .. } => {
                let c = self.conductivity.scalars(J, k0R);
                let (keq, _) = equivalent(c.k0, c.k1, 2.0 + J * J, 1.0 + 2.0 * J * J);
                Some(beta.evaluate(keq, self.porosity(J)).0)
            }
        }
    }

    /// The general law `Q(F, H)` with both derivatives (MODEL §4–§5).
    pub fn flux(&self, k: &Kinematics, H: &Vector3<f64>, k0R: f64) -> FluxPoint {
        self.flux_with(k, H, k0R, FluxDerivatives::ByHAndF)
    }

    /// `Q(F, H)` with the derivatives `which` asks for.
    #[inline(always)]
    pub fn flux_with(
        &self,
        k: &Kinematics,
        H: &Vector3<f64>,
        k0R: f64,
        which: FluxDerivatives,
    ) -> FluxPoint {
        let J = k.J;
        let c = self.conductivity.scalars(J, k0R);
        let K = material_tensor(J, c.k0, c.k1, &k.C_inv);
        let QD = -(K * H); // Darcy velocity [17]
        let CQD = k.C * QD;
        let w = QD.dot(&CQD).sqrt(); // J |q_D| [26]
        let qd = w / J;
        let (keq, dkeq) = equivalent(c.k0, c.k1, k.I1, k.I2);
        let phi_f = self.porosity(J);

        // Friction factor and the pieces of its derivative.
        // β and its partial derivatives (bk, bphi) in `beta_parts`.
        let (f, df_ds, A, beta, beta_parts, rho_f) = match self.flow {
            FlowLaw::Darcy => (1.0, 0.0, 0.0, None, None, 0.0),
            FlowLaw::Forchheimer { beta: law, rho_f } => {
                let (b, bk, bphi) = law.evaluate(keq, phi_f);
                let A = rho_f * b * keq; // [39]
                let (f, df) = friction_factor(A * qd);
                (f, df, A, Some(b), Some((bk, bphi)), rho_f)
            }
        };
        let mut point = FluxPoint {
            Q: QD * f,
            dQ_dH: Matrix3::zeros(),
            dQ_dF: [Matrix3::zeros(); 3],
            f,
            beta,
            k_eq: keq,
        };
        if which == FluxDerivatives::None {
            return point;
        }

        // ∂Q/∂H = −f K + f'(s) A QD ⊗ ∂qd/∂H, ∂qd/∂H = −K C QD /(J w).
        let mut dQ_dH = -K * f;
        if beta.is_some() && w > 0.0 {
            let dqd_dH = -(K * CQD) / (J * w);
            dQ_dH += QD * dqd_dH.transpose() * (df_ds * A);
        }
        point.dQ_dH = dQ_dH;
        if which == FluxDerivatives::ByH {
            return point;
        }

        // ∂Q/∂F by directional derivatives along the nine unit directions.
        for i in 0..3 {
            for j in 0..3 {
                let mut dF = Matrix3::zeros();
                dF[(i, j)] = 1.0;
                let dJ = J * (k.F_inv * dF).trace();
                let dC = dF.transpose() * k.F + k.F.transpose() * dF;
                let dCinv = -(k.C_inv * dC * k.C_inv);
                let (dk0, dk1) = (c.dk0 * dJ, c.dk1 * dJ);
                let dK = (k.C_inv * c.k0 + Matrix3::identity() * c.k1) * dJ
                    + (k.C_inv * dk0 + dCinv * c.k0 + Matrix3::identity() * dk1) * J;
                let dQD = -(dK * H);
                let mut dQ = dQD * f;
                if let (Some(b), Some((bk, bphi))) = (beta, beta_parts) {
                    let dI1 = dC.trace();
                    let dI2 = k.I1 * dI1 - (k.C * dC).trace();
                    let dkeq_ = dkeq[0] * dk0 + dkeq[1] * dk1 + dkeq[2] * dI1 + dkeq[3] * dI2;
                    let dphi = self.phi_sR / (J * J) * dJ;
                    let dbeta = bk * dkeq_ + bphi * dphi;
                    let dA = rho_f * (dbeta * keq + b * dkeq_);
                    let dqd = if w > 0.0 {
                        let dw = (2.0 * CQD.dot(&dQD) + QD.dot(&(dC * QD))) / (2.0 * w);
                        dw / J - w * dJ / (J * J)
                    } else {
                        0.0
                    };
                    let ds = dA * qd + A * dqd;
                    dQ += QD * (df_ds * ds);
                }
                for I in 0..3 {
                    point.dQ_dF[I][(i, j)] = dQ[I];
                }
            }
        }
        point
    }

    /// The same law in uniaxial strain `F = diag(1,1,J)`, `H = (0,0,H)`:
    /// `Q = −f K_ZZ H` with `K_ZZ = k0/J + k1 J` and `|q_D| = K_ZZ |H|`
    /// ([46], [47]). This is the 1D solver's hot path, hence scalar.
    pub fn flux_uniaxial(&self, J: f64, H: f64, k0R: K0Point) -> UniaxialFlux {
        self.flux_uniaxial_with::<true>(J, H, k0R)
    }

    /// [`Mixture::flux_uniaxial`] without its derivatives (`dQ_dJ`, `dQ_dH`
    /// are 0): the same operations for `Q`, `f`, `β`, so the same values to
    /// the bit. The column's inner Newton stages need no Jacobian, and the
    /// derivatives' divisions were a tenth of the 1D study.
    pub fn flux_uniaxial_value(&self, J: f64, H: f64, k0R: K0Point) -> UniaxialFlux {
        self.flux_uniaxial_with::<false>(J, H, k0R)
    }

    #[inline(always)]
    fn flux_uniaxial_with<const DERIVATIVES: bool>(
        &self,
        J: f64,
        H: f64,
        k0R: K0Point,
    ) -> UniaxialFlux {
        let c = self.conductivity.scalars(J, k0R.k0R);
        let Kzz = c.k0 / J + c.k1 * J;
        let dKzz = c.dk0 / J - c.k0 / (J * J) + c.dk1 * J + c.k1;
        match self.flow {
            FlowLaw::Darcy => UniaxialFlux {
                Q: -Kzz * H,
                dQ_dJ: if DERIVATIVES { -dKzz * H } else { 0.0 },
                dQ_dH: if DERIVATIVES { -Kzz } else { 0.0 },
                f: 1.0,
                beta: None,
            },
            FlowLaw::Forchheimer { beta: law, rho_f } => {
                // I1 = 2 + J², I2 = 1 + 2J² in uniaxial strain.
                let (keq, d) = equivalent(c.k0, c.k1, 2.0 + J * J, 1.0 + 2.0 * J * J);
                let dkeq = d[0] * c.dk0 + d[1] * c.dk1 + d[2] * 2.0 * J + d[3] * 4.0 * J;
                let phi_f = self.porosity(J);
                // With k1 = 0, k_eq = k0 = k0R g0 and ln κ needs no logarithm.
                let ln_kappa = if c.k1 == 0.0 {
                    k0R.ln_kappa_R + c.ln_g0
                } else {
                    law.ln_kappa(keq)
                };
                let (b, bk, bphi) = law.evaluate_ln(keq, ln_kappa, phi_f);
                let A = rho_f * b * keq; // [39]
                let aH = H.abs();
                let s = A * Kzz * aH;
                let (f, df) = friction_factor(s);
                let (dQ_dJ, dQ_dH) = if DERIVATIVES {
                    let dbeta = bk * dkeq + bphi * self.phi_sR / (J * J);
                    let dA = rho_f * (dbeta * keq + b * dkeq);
                    let ds_dJ = dA * Kzz * aH + A * dKzz * aH;
                    (
                        -(df * ds_dJ * Kzz + f * dKzz) * H,
                        -f * Kzz - df * A * Kzz * Kzz * aH,
                    )
                } else {
                    (0.0, 0.0)
                };
                UniaxialFlux {
                    Q: -f * Kzz * H,
                    dQ_dJ,
                    dQ_dH,
                    f,
                    beta: Some(b),
                }
            }
        }
    }
}

/// Build a mixture for tests and examples: the paper's Table 2 material with
/// a given flow law and k1R.
#[cfg(test)]
pub(crate) fn paper_mixture(flow: FlowLaw, k1R: f64) -> Mixture {
    use super::conductivity::K0Profile;
    Mixture {
        solid: HolmesMow::from_hm_nu(0.407e6, 0.2, 1.105),
        conductivity: Conductivity {
            k0R: K0Profile::Constant(1e-13),
            m0: 0.0848,
            m1: 4.638,
            k1R,
            m0_1: 0.3,
            m1_1: 1.5,
            phi_sR: 0.2,
        },
        flow,
        phi_sR: 0.2,
    }
}

#[cfg(test)]
pub(crate) fn tek() -> FlowLaw {
    law(super::beta::NamedBeta::Tek)
}

#[cfg(test)]
pub(crate) fn law(named: super::beta::NamedBeta) -> FlowLaw {
    FlowLaw::Forchheimer {
        beta: super::beta::BetaLaw::named(named, 1.0, 2e-3),
        rho_f: 1000.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::fd;
    use crate::material::kinematics::uniaxial;

    #[test]
    fn value_only_flux_is_the_full_flux_to_the_bit() {
        for flow in [
            FlowLaw::Darcy,
            tek(),
            law(crate::material::NamedBeta::ColesHartman),
        ] {
            for k1R in [0.0, 3e-15] {
                let m = paper_mixture(flow, k1R);
                let k = m.k0_point(1e-13);
                for (J, H) in [(0.9, -3e7), (1.02, 5e5), (0.55, -1e9), (1.0, 0.0)] {
                    let (a, b) = (m.flux_uniaxial(J, H, k), m.flux_uniaxial_value(J, H, k));
                    assert_eq!(a.Q.to_bits(), b.Q.to_bits());
                    assert_eq!(a.f.to_bits(), b.f.to_bits());
                    assert_eq!(a.beta.map(f64::to_bits), b.beta.map(f64::to_bits));
                }
            }
        }
    }

    fn custom() -> FlowLaw {
        FlowLaw::Forchheimer {
            beta: crate::material::BetaLaw::Power {
                c0: 2.9956e-4,
                c1: -1.2,
                c2: -1.5,
                c3: 1.0,
                tau: 1.3,
                mu_f: 2e-3,
            },
            rho_f: 1000.0,
        }
    }

    fn variants() -> Vec<(&'static str, Mixture)> {
        vec![
            ("darcy k1=0", paper_mixture(FlowLaw::Darcy, 0.0)),
            ("darcy k1>0", paper_mixture(FlowLaw::Darcy, 4e-14)),
            ("tek k1=0", paper_mixture(tek(), 0.0)),
            ("tek k1>0", paper_mixture(tek(), 4e-14)),
            // Tek has c2 = 0, and the laws with c2 ≠ 0 give f ≈ 1 at this
            // k0; a custom law of Tek's size with a porosity exponent and a
            // tortuosity exercises every term.
            ("custom k1>0", paper_mixture(custom(), 4e-14)),
        ]
    }

    fn sample() -> (Matrix3<f64>, Vector3<f64>) {
        let F = Matrix3::new(0.97, 0.08, -0.02, 0.03, 0.9, 0.05, -0.04, 0.06, 0.85);
        // ~1e8 Pa/m: the paper's pressure gradients, where s = A|q_D| ~ 1.
        let H = Vector3::new(2e7, -5e7, 1.2e8);
        (F, H)
    }

    /// The partial evaluations are the full one with fewer fields: the
    /// residual and the symmetric tangent must see the same Q (bit for bit,
    /// or LDLᵀ and LU steps would differ).
    #[test]
    fn partial_flux_is_the_full_one() {
        let (F, H) = sample();
        let k = Kinematics::new(F).unwrap();
        for (name, m) in variants() {
            let full = m.flux(&k, &H, 1e-13);
            let none = m.flux_with(&k, &H, 1e-13, FluxDerivatives::None);
            let by_h = m.flux_with(&k, &H, 1e-13, FluxDerivatives::ByH);
            assert_eq!(
                (none.Q, none.f, none.beta),
                (full.Q, full.f, full.beta),
                "{name}"
            );
            assert_eq!((by_h.Q, by_h.dQ_dH), (full.Q, full.dQ_dH), "{name}");
            assert!(full.dQ_dF.iter().any(|d| d.norm() > 0.0), "{name}");
        }
    }

    #[test]
    fn flux_derivative_in_h() {
        let (F, H) = sample();
        let k = Kinematics::new(F).unwrap();
        for (name, m) in variants() {
            let p = m.flux(&k, &H, 1e-13);
            for a in 0..3 {
                let mut e = Vector3::zeros();
                e[a] = 1.0;
                let h = 1e-6 * H.norm();
                let num = fd::central_vec(|t| m.flux(&k, &(H + e * t), 1e-13).Q, h);
                let ana = p.dQ_dH.column(a);
                // O(ε²) truncation with a relative step of 1e-6.
                assert!(
                    (num - ana).norm() < 1e-6 * p.dQ_dH.norm(),
                    "{name}: column {a}"
                );
            }
        }
    }

    #[test]
    fn flux_derivative_in_f() {
        let (F, H) = sample();
        for (name, m) in variants() {
            let p = m.flux(&Kinematics::new(F).unwrap(), &H, 1e-13);
            let scale = p.Q.norm();
            for dir in fd::all_directions() {
                let num = fd::central_vec(
                    |t| m.flux(&Kinematics::new(F + dir * t).unwrap(), &H, 1e-13).Q,
                    1e-6,
                );
                let (i, j) = (0..9)
                    .map(|n| (n / 3, n % 3))
                    .find(|&(i, j)| dir[(i, j)] == 1.0)
                    .unwrap();
                let ana = Vector3::new(p.dQ_dF[0][(i, j)], p.dQ_dF[1][(i, j)], p.dQ_dF[2][(i, j)]);
                // Q varies on the scale of O(1) changes in F; ε = 1e-6.
                assert!(
                    (num - ana).norm() < 1e-6 * scale,
                    "{name}: dQ/dF_{i}{j}: {num} vs {ana}"
                );
            }
        }
    }

    #[test]
    fn flux_tangent_symmetric_for_isotropic() {
        let (F, H) = sample();
        let k = Kinematics::new(F).unwrap();
        let p = paper_mixture(tek(), 0.0).flux(&k, &H, 1e-13);
        assert!(
            p.f < 0.99 && p.f > 0.01,
            "sample should exercise Forchheimer: f = {}",
            p.f
        );
        let asym = (p.dQ_dH - p.dQ_dH.transpose()).norm() / p.dQ_dH.norm();
        assert!(asym < 1e-12, "asymmetry {asym}");
    }

    #[test]
    fn zero_gradient_is_guarded() {
        let (F, _) = sample();
        let k = Kinematics::new(F).unwrap();
        let p = paper_mixture(tek(), 4e-14).flux(&k, &Vector3::zeros(), 1e-13);
        assert_eq!(p.f, 1.0);
        assert!(p.Q.norm() == 0.0 && p.dQ_dH.iter().all(|x| x.is_finite()));
        assert!(p.dQ_dF.iter().all(|m| m.iter().all(|x| *x == 0.0)));
    }

    #[test]
    fn uniaxial_matches_3d_law() {
        for (name, m) in variants() {
            for &(J, H) in &[(0.85, 1.2e8), (0.95, -3e7), (1.0, 0.0), (0.7, 5e8)] {
                let k = Kinematics::new(uniaxial(J)).unwrap();
                let p = m.flux(&k, &Vector3::new(0.0, 0.0, H), 1e-13);
                let u = m.flux_uniaxial(J, H, m.k0_point(1e-13));
                let tol = 1e-12;
                assert!(
                    (p.Q[2] - u.Q).abs() <= tol * u.Q.abs().max(1e-30),
                    "{name} Q"
                );
                assert!(
                    (p.dQ_dH[(2, 2)] - u.dQ_dH).abs() <= tol * u.dQ_dH.abs(),
                    "{name} dQ/dH"
                );
                // ∂Q_Z/∂F_zZ is dQ/dJ because J = F_zZ here.
                let d3 = p.dQ_dF[2][(2, 2)];
                assert!(
                    (d3 - u.dQ_dJ).abs() <= 1e-10 * u.dQ_dJ.abs().max(1e-30),
                    "{name} dQ/dJ {d3} vs {}",
                    u.dQ_dJ
                );
                assert!((p.f - u.f).abs() < 1e-14);
                let n = fd::central(|e| m.flux_uniaxial(J + e, H, m.k0_point(1e-13)).Q, 1e-7);
                assert!(
                    (n - u.dQ_dJ).abs() <= 1e-6 * u.dQ_dJ.abs().max(1e-20),
                    "{name} FD dQ/dJ"
                );
                if H != 0.0 {
                    let n = fd::central(
                        |e| m.flux_uniaxial(J, H + e, m.k0_point(1e-13)).Q,
                        1e-6 * H.abs(),
                    );
                    assert!(
                        (n - u.dQ_dH).abs() <= 1e-6 * u.dQ_dH.abs(),
                        "{name} FD dQ/dH"
                    );
                }
            }
        }
    }
}
