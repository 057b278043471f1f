//! Central finite differences shared by every derivative test of the
//! constitutive library (one helper for all laws).
#![allow(dead_code)]

use nalgebra::{Matrix3, Vector3};

/// `(g(+h) − g(−h)) / 2h`
pub fn central(g: impl Fn(f64) -> f64, h: f64) -> f64 {
    (g(h) - g(-h)) / (2.0 * h)
}

pub fn central_vec(g: impl Fn(f64) -> Vector3<f64>, h: f64) -> Vector3<f64> {
    (g(h) - g(-h)) / (2.0 * h)
}

pub fn central_mat(g: impl Fn(f64) -> Matrix3<f64>, h: f64) -> Matrix3<f64> {
    (g(h) - g(-h)) / (2.0 * h)
}

/// The six symmetric unit directions E_IJ + E_JI (I ≤ J), scaled to unit
/// Frobenius norm, plus one generic symmetric direction.
pub fn symmetric_directions() -> Vec<Matrix3<f64>> {
    let mut out = Vec::new();
    for i in 0..3 {
        for j in i..3 {
            let mut m = Matrix3::zeros();
            m[(i, j)] = 1.0;
            m[(j, i)] = 1.0;
            out.push(m.normalize());
        }
    }
    let g = Matrix3::new(0.3, -0.2, 0.5, -0.2, 0.9, 0.1, 0.5, 0.1, -0.4);
    out.push(g.normalize());
    out
}

/// The nine unit directions of a general 3×3 matrix.
pub fn all_directions() -> Vec<Matrix3<f64>> {
    let mut out = Vec::new();
    for i in 0..3 {
        for j in 0..3 {
            let mut m = Matrix3::zeros();
            m[(i, j)] = 1.0;
            out.push(m);
        }
    }
    out
}
