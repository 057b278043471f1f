//! Hydraulic conductivity `k = k0(J) I + k1(J) b` [30]–[32] (MODEL §4).
#![allow(non_snake_case)]

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Which spatial axis a depth profile runs along.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// Referential conductivity `k0R` (m⁴/(N·s)) as a function of the reference
/// position: constant, a profile along one axis, or one value per element
/// (MODEL §4). Outside the given coordinate range every profile holds its
/// end value (no extrapolation).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum K0Profile {
    Constant(f64),
    /// Linear between `(z[0], values[0])` and `(z[1], values[1])`.
    Linear {
        axis: Axis,
        z: [f64; 2],
        values: [f64; 2],
    },
    /// Exponential (log-linear) between two values.
    Exponential {
        axis: Axis,
        z: [f64; 2],
        values: [f64; 2],
    },
    /// Piecewise linear through `(z_i, values_i)`, `z` strictly increasing.
    Table {
        axis: Axis,
        z: Vec<f64>,
        values: Vec<f64>,
    },
    /// One value per tetrahedron of a 3D mesh (MODEL §4), read from `file`
    /// (rows `element tag, k0R`) once the mesh is: `values[e]` for the
    /// mesh's element `e`, NaN for the elements of other regions. `key`
    /// is the case key that names the file, for messages.
    PerElement {
        file: std::path::PathBuf,
        key: String,
        #[serde(skip)]
        values: std::sync::Arc<Vec<f64>>,
    },
}

impl K0Profile {
    /// `k0R` in element `e` of the mesh, at the reference position `X` (m).
    #[inline]
    pub fn at_element(&self, e: usize, X: &Vector3<f64>) -> f64 {
        match self {
            K0Profile::PerElement { values, .. } => values[e],
            _ => self.at(X),
        }
    }

    /// `k0R` at the reference position `X` (m), for a profile of the
    /// position (the 1D column's; setup refuses a per-element k0R there).
    pub fn at(&self, X: &Vector3<f64>) -> f64 {
        match self {
            K0Profile::PerElement { .. } => {
                unreachable!("a per-element k0R is evaluated by element (at_element)")
            }
            K0Profile::Constant(k) => *k,
            K0Profile::Linear { axis, z, values } => {
                let t = unit_coordinate(X[axis.index()], z[0], z[1]);
                values[0] + t * (values[1] - values[0])
            }
            K0Profile::Exponential { axis, z, values } => {
                let t = unit_coordinate(X[axis.index()], z[0], z[1]);
                values[0] * (values[1] / values[0]).powf(t)
            }
            K0Profile::Table { axis, z, values } => {
                let x = X[axis.index()];
                let n = z.len();
                if x <= z[0] {
                    return values[0];
                }
                if x >= z[n - 1] {
                    return values[n - 1];
                }
                let i = z.partition_point(|&zi| zi <= x) - 1;
                let t = (x - z[i]) / (z[i + 1] - z[i]);
                values[i] + t * (values[i + 1] - values[i])
            }
        }
    }

    /// The smallest and largest value the profile takes.
    pub fn range(&self) -> (f64, f64) {
        let v: Vec<f64> = match self {
            K0Profile::Constant(k) => vec![*k],
            K0Profile::Linear { values, .. } | K0Profile::Exponential { values, .. } => {
                values.to_vec()
            }
            K0Profile::Table { values, .. } => values.clone(),
            K0Profile::PerElement { values, .. } => {
                values.iter().copied().filter(|v| !v.is_nan()).collect()
            }
        };
        v.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            })
    }
}

fn unit_coordinate(x: f64, a: f64, b: f64) -> f64 {
    ((x - a) / (b - a)).clamp(0.0, 1.0)
}

/// The deformation dependence of k0 and k1. `k0R` comes from a [`K0Profile`]
/// evaluated by the caller at the point's reference position.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Conductivity {
    pub k0R: K0Profile,
    /// Holmes–Mow exponents of k0: `m0`, `m1` (dimensionless; both 0 gives a constant k0)
    pub m0: f64,
    pub m1: f64,
    /// Referential k1 (m⁴/(N·s)); 0 recovers the isotropic law [30].
    pub k1R: f64,
    pub m0_1: f64,
    pub m1_1: f64,
    /// Referential solid fraction φsR, needed by the porosity factor.
    pub phi_sR: f64,
}

/// `k0`, `k1` and their J-derivatives at one point.
#[derive(Clone, Copy, Debug)]
pub struct ScalarConductivity {
    pub k0: f64,
    pub dk0: f64,
    pub k1: f64,
    pub dk1: f64,
    /// `ln(k0/k0R)`, the deformation factor's logarithm
    pub ln_g0: f64,
}

/// The Holmes–Mow factor `((J − φsR)/(1 − φsR))^m0 · exp(m1/2 (J² − 1))` [31]
/// and its derivative in J.
pub fn holmes_mow_factor(J: f64, phi_sR: f64, m0: f64, m1: f64) -> (f64, f64) {
    let (g, dg, _) = holmes_mow_factor_ln(J, phi_sR, m0, m1);
    (g, dg)
}

/// [`holmes_mow_factor`] and its logarithm.
#[inline]
fn holmes_mow_factor_ln(J: f64, phi_sR: f64, m0: f64, m1: f64) -> (f64, f64, f64) {
    let r = (J - phi_sR) / (1.0 - phi_sR);
    // One exp of the summed logarithms (this is the 1D hot path).
    let ln_g = m0 * r.ln() + 0.5 * m1 * (J * J - 1.0);
    let g = ln_g.exp();
    let dg = g * (m0 / (J - phi_sR) + m1 * J);
    (g, dg, ln_g)
}

impl Conductivity {
    /// `k0(J)`, `k1(J)` for a given `k0R` (MODEL §4, [31]).
    #[inline]
    pub fn scalars(&self, J: f64, k0R: f64) -> ScalarConductivity {
        let (g0, dg0, ln_g0) = holmes_mow_factor_ln(J, self.phi_sR, self.m0, self.m1);
        let (k1, dk1) = if self.k1R == 0.0 {
            (0.0, 0.0)
        } else {
            let (g1, dg1) = holmes_mow_factor(J, self.phi_sR, self.m0_1, self.m1_1);
            (self.k1R * g1, self.k1R * dg1)
        };
        ScalarConductivity {
            k0: k0R * g0,
            dk0: k0R * dg0,
            k1,
            dk1,
            ln_g0,
        }
    }
}

/// Equivalent scalar conductivity [38] `k_eq = sqrt(tr(k·k)/3)` from the
/// closed form `k_eq² = k0² + (2/3) k0 k1 I1 + (1/3) k1² (I1² − 2 I2)`,
/// with the partials `(∂/∂k0, ∂/∂k1, ∂/∂I1, ∂/∂I2)`.
#[inline]
pub fn equivalent(k0: f64, k1: f64, I1: f64, I2: f64) -> (f64, [f64; 4]) {
    if k1 == 0.0 {
        // The isotropic law [30]: k_eq = k0 exactly (the hot path of the
        // 1D column, and of every case without k1R).
        return (k0, [1.0, I1 / 3.0, 0.0, 0.0]);
    }
    let q = k0 * k0 + (2.0 / 3.0) * k0 * k1 * I1 + (1.0 / 3.0) * k1 * k1 * (I1 * I1 - 2.0 * I2);
    let keq = q.sqrt();
    let h = 0.5 / keq;
    let d = [
        h * (2.0 * k0 + (2.0 / 3.0) * k1 * I1),
        h * ((2.0 / 3.0) * k0 * I1 + (2.0 / 3.0) * k1 * (I1 * I1 - 2.0 * I2)),
        h * ((2.0 / 3.0) * k0 * k1 + (2.0 / 3.0) * k1 * k1 * I1),
        h * (-(2.0 / 3.0) * k1 * k1),
    ];
    (keq, d)
}

/// Material conductivity `K = J (k0 C⁻¹ + k1 I)` (MODEL §4).
pub fn material_tensor(J: f64, k0: f64, k1: f64, C_inv: &Matrix3<f64>) -> Matrix3<f64> {
    (C_inv * k0 + Matrix3::identity() * k1) * J
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::fd;

    fn law(k1R: f64) -> Conductivity {
        Conductivity {
            k0R: K0Profile::Constant(1e-13),
            m0: 0.0848,
            m1: 4.638,
            k1R,
            m0_1: 0.5,
            m1_1: 2.0,
            phi_sR: 0.2,
        }
    }

    #[test]
    fn reference_value_and_derivatives() {
        for &k1R in &[0.0, 3e-14] {
            let c = law(k1R);
            let s = c.scalars(1.0, 1e-13);
            // At J = 1 both factors are exactly 1.
            assert!((s.k0 - 1e-13).abs() < 1e-28);
            assert!((s.k1 - k1R).abs() < 1e-28);
            for &J in &[0.5, 0.8, 1.0, 1.3] {
                let s = c.scalars(J, 1e-13);
                let n0 = fd::central(|e| c.scalars(J + e, 1e-13).k0, 1e-7);
                let n1 = fd::central(|e| c.scalars(J + e, 1e-13).k1, 1e-7);
                // O(ε²) truncation relative to a smooth O(1) factor.
                assert!((n0 - s.dk0).abs() < 1e-8 * s.dk0.abs().max(1e-13));
                assert!((n1 - s.dk1).abs() < 1e-8 * s.dk1.abs().max(1e-13));
            }
        }
    }

    #[test]
    fn keq_closed_form_matches_trace_definition() {
        let F = Matrix3::new(1.1, 0.2, 0.0, -0.1, 0.9, 0.3, 0.05, 0.0, 0.8);
        let k = crate::material::kinematics::Kinematics::new(F).unwrap();
        let (k0, k1) = (2e-14, 7e-15);
        let b = F * F.transpose();
        let ks = Matrix3::identity() * k0 + b * k1;
        let direct = ((ks * ks).trace() / 3.0).sqrt();
        let (keq, d) = equivalent(k0, k1, k.I1, k.I2);
        assert!((keq - direct).abs() < 1e-12 * direct, "{keq} vs {direct}");
        let (keq0, _) = equivalent(k0, 0.0, k.I1, k.I2);
        assert!((keq0 - k0).abs() < 1e-14 * k0);
        // Partials by central differences, relative step 1e-6.
        let args = [k0, k1, k.I1, k.I2];
        for i in 0..4 {
            let h = 1e-6 * args[i];
            let num = fd::central(
                |e| {
                    let mut a = args;
                    a[i] += e;
                    equivalent(a[0], a[1], a[2], a[3]).0
                },
                h,
            );
            assert!(
                (num - d[i]).abs() < 1e-6 * d[i].abs().max(keq / args[i] * 1e-6),
                "partial {i}"
            );
        }
    }

    #[test]
    fn profiles() {
        let x = |z: f64| Vector3::new(0.0, 0.0, z);
        let lin = K0Profile::Linear {
            axis: Axis::Z,
            z: [0.0, 2.0],
            values: [1.0, 3.0],
        };
        assert_eq!(lin.at(&x(1.0)), 2.0);
        assert_eq!(lin.at(&x(-1.0)), 1.0);
        assert_eq!(lin.at(&x(5.0)), 3.0);
        let exp = K0Profile::Exponential {
            axis: Axis::Z,
            z: [0.0, 2.0],
            values: [1e-15, 1e-13],
        };
        assert!((exp.at(&x(1.0)) - 1e-14).abs() < 1e-26);
        let tab = K0Profile::Table {
            axis: Axis::Z,
            z: vec![0.0, 1.0, 3.0],
            values: vec![1.0, 2.0, 6.0],
        };
        assert_eq!(tab.at(&x(2.0)), 4.0);
        assert_eq!(tab.at(&x(1.0)), 2.0);
        assert_eq!(tab.at(&x(9.0)), 6.0);
        assert_eq!(tab.range(), (1.0, 6.0));
    }
}
