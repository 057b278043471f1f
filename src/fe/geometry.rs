//! Per-element reference geometry at the quadrature points, computed once.

use super::basis::{p1, p2};
use super::quadrature::tet_degree5;
use nalgebra::{Matrix3, Vector3};

/// One quadrature point of one element in the reference configuration.
#[derive(Clone, Debug)]
pub struct QuadPoint {
    /// weight × det(∂X/∂ξ) (m³)
    pub dv: f64,
    /// reference position X (m)
    pub x: Vector3<f64>,
    /// material gradients Grad N_a of the 10 P2 functions (1/m)
    pub grad_u: [Vector3<f64>; 10],
    /// P1 values
    pub n_p: [f64; 4],
    /// material gradients of the 4 P1 functions (1/m)
    pub grad_p: [Vector3<f64>; 4],
}

#[derive(Clone, Debug)]
pub struct ElementGeometry {
    pub points: Vec<QuadPoint>,
}

/// `Grad N = (∂X/∂ξ)⁻ᵀ ∇ξ N` at reference point `xi` for nodes `x`;
/// `None` where the map is not invertible or inverted.
pub fn gradients_at(
    x: &[Vector3<f64>],
    xi: &Vector3<f64>,
) -> Option<(f64, Matrix3<f64>, [f64; 10], [Vector3<f64>; 10])> {
    let (n, d) = p2(xi);
    let mut jac = Matrix3::zeros();
    for a in 0..10 {
        jac += x[a] * d[a].transpose();
    }
    let det = jac.determinant();
    if !(det > 0.0) {
        return None;
    }
    let inv_t = jac.try_inverse()?.transpose();
    let mut g = [Vector3::zeros(); 10];
    for a in 0..10 {
        g[a] = inv_t * d[a];
    }
    Some((det, inv_t, n, g))
}

impl ElementGeometry {
    /// With the degree-5 rule; `None` if the isoparametric map is inverted
    /// at a quadrature point.
    pub fn new(x: &[Vector3<f64>]) -> Option<Self> {
        Self::with_rule(x, &tet_degree5())
    }

    /// With a given rule `(points, weights)`.
    pub fn with_rule(x: &[Vector3<f64>], rule: &(Vec<Vector3<f64>>, Vec<f64>)) -> Option<Self> {
        let (pts, w) = rule;
        let mut points = Vec::with_capacity(pts.len());
        for (xi, wq) in pts.iter().zip(w.iter()) {
            let (det, inv_t, n, grad_u) = gradients_at(x, xi)?;
            let (n_p, dp) = p1(xi);
            let mut grad_p = [Vector3::zeros(); 4];
            for b in 0..4 {
                grad_p[b] = inv_t * dp[b];
            }
            let pos = (0..10).fold(Vector3::zeros(), |s, a| s + x[a] * n[a]);
            points.push(QuadPoint {
                dv: wq * det,
                x: pos,
                grad_u,
                n_p,
                grad_p,
            });
        }
        Some(Self { points })
    }

    pub fn volume(&self) -> f64 {
        self.points.iter().map(|q| q.dv).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::basis::p2_nodes;

    #[test]
    fn affine_element_volume_and_gradients() {
        let corners = [
            Vector3::new(0.1, 0.0, 0.0),
            Vector3::new(1.3, 0.2, 0.0),
            Vector3::new(0.0, 0.9, 0.1),
            Vector3::new(0.2, 0.1, 1.1),
        ];
        let x: Vec<Vector3<f64>> = p2_nodes()
            .iter()
            .map(|xi| {
                corners[0]
                    + (corners[1] - corners[0]) * xi.x
                    + (corners[2] - corners[0]) * xi.y
                    + (corners[3] - corners[0]) * xi.z
            })
            .collect();
        let g = ElementGeometry::new(&x).unwrap();
        let v = (corners[1] - corners[0])
            .cross(&(corners[2] - corners[0]))
            .dot(&(corners[3] - corners[0]))
            / 6.0;
        assert!((g.volume() - v).abs() < 1e-14);
        // Σ_a x_a ⊗ Grad N_a = I: the basis reproduces linear fields.
        for q in &g.points {
            let mut m = Matrix3::zeros();
            for a in 0..10 {
                m += x[a] * q.grad_u[a].transpose();
            }
            assert!((m - Matrix3::identity()).norm() < 1e-12);
            let mut mp = Matrix3::zeros();
            for b in 0..4 {
                mp += corners[b] * q.grad_p[b].transpose();
            }
            assert!((mp - Matrix3::identity()).norm() < 1e-12);
        }
    }
}
