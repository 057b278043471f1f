//! Kinematic quantities of one material point (MODEL §1).
#![allow(non_snake_case)]

use nalgebra::Matrix3;

/// `F`, `J = det F`, `C = FᵀF`, `C⁻¹`, `F⁻¹` and the invariants of `C`.
#[derive(Clone, Debug)]
pub struct Kinematics {
    pub F: Matrix3<f64>,
    pub F_inv: Matrix3<f64>,
    pub J: f64,
    pub C: Matrix3<f64>,
    pub C_inv: Matrix3<f64>,
    /// `I1 = tr C`
    pub I1: f64,
    /// `I2 = ½(I1² − tr C²)`
    pub I2: f64,
}

impl Kinematics {
    /// Returns `None` when `det F ≤ 0` (an inverted point).
    #[inline(always)]
    pub fn new(F: Matrix3<f64>) -> Option<Self> {
        let J = F.determinant();
        if !(J > 0.0) {
            return None;
        }
        let F_inv = F.try_inverse()?;
        let C = F.transpose() * F;
        let C_inv = F_inv * F_inv.transpose();
        let I1 = C.trace();
        let I2 = 0.5 * (I1 * I1 - (C * C).trace());
        Some(Self {
            F,
            F_inv,
            J,
            C,
            C_inv,
            I1,
            I2,
        })
    }
}

/// Uniaxial strain along Z: `F = diag(1, 1, J)` [44].
pub fn uniaxial(J: f64) -> Matrix3<f64> {
    Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, J))
}
