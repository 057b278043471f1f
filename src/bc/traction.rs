//! Loads per reference area that do not depend on the state: a nominal
//! traction `T̄(t) d` [50b] on the u rows, and a prescribed outward flux
//! Q̄(t) on the p rows. Each is integrated once into a vector per unit
//! magnitude; its tangent is zero.

use super::{Clock, Magnitude, Numbering};
use crate::fe::basis::tri_p2;
use crate::fe::quadrature::tri_degree4;
use crate::mesh::Mesh;
use nalgebra::{Matrix3x2, Vector2, Vector3};

/// Map `(s, t)` on a 6-node face to its shape values and `dA` vector
/// (area-weighted normal, in the face's node order).
pub fn face_point(x: &[Vector3<f64>; 6], s: &Vector2<f64>) -> ([f64; 6], Vector3<f64>) {
    let (n, d) = tri_p2(s);
    let mut jac = Matrix3x2::zeros();
    for a in 0..6 {
        jac += x[a] * d[a].transpose();
    }
    let da = jac.column(0).cross(&jac.column(1));
    (n, da)
}

/// The reference positions of a face's six nodes.
pub fn face_nodes(mesh: &Mesh, nodes: &[usize; 6]) -> [Vector3<f64>; 6] {
    std::array::from_fn(|a| mesh.nodes[nodes[a]])
}

/// A nominal traction on a surface group.
#[derive(Clone, Debug)]
pub struct Traction {
    pub group: usize,
    /// ∫ N_a direction dA per unit traction, on the u rows (sparse: the
    /// group's nodes only)
    unit: Vec<(usize, f64)>,
    magnitude: Magnitude,
}

impl Traction {
    pub fn new(
        mesh: &Mesh,
        group: usize,
        direction: Vector3<f64>,
        magnitude: Magnitude,
        numbering: Numbering,
    ) -> Self {
        let mut unit = vec![0.0; numbering.n_u];
        let (tq, tw) = tri_degree4();
        for f in mesh.faces.iter().filter(|f| f.group == group) {
            let x = face_nodes(mesh, &f.nodes);
            for (s, w) in tq.iter().zip(&tw) {
                let (nv, da) = face_point(&x, s);
                for a in 0..6 {
                    for i in 0..3 {
                        unit[3 * f.nodes[a] + i] += w * nv[a] * da.norm() * direction[i];
                    }
                }
            }
        }
        Self {
            group,
            unit: sparse(unit),
            magnitude,
        }
    }

    /// R_u −= T(t) ∫ N d dA.
    pub fn residual(&self, clock: &Clock, r: &mut [f64]) {
        let s = clock.magnitude(self.magnitude, 1.0);
        for &(i, v) in &self.unit {
            r[i] -= s * v;
        }
    }

    /// The total force on the body (N).
    pub fn force(&self, clock: &Clock) -> Vector3<f64> {
        let s = clock.magnitude(self.magnitude, 1.0);
        let mut f = Vector3::zeros();
        for &(i, v) in &self.unit {
            f[i % 3] += s * v;
        }
        f
    }
}

/// A prescribed outward material flux Q·N (m/s) on a surface group.
#[derive(Clone, Debug)]
pub struct NormalFlux {
    /// ∫ ψ dA per unit outflux, on the p rows (sparse)
    unit: Vec<(usize, f64)>,
    magnitude: Magnitude,
}

impl NormalFlux {
    pub fn new(mesh: &Mesh, group: usize, magnitude: Magnitude, numbering: Numbering) -> Self {
        let mut unit = vec![0.0; numbering.n];
        let (tq, tw) = tri_degree4();
        for f in mesh.faces.iter().filter(|f| f.group == group) {
            let x = face_nodes(mesh, &f.nodes);
            for (s, w) in tq.iter().zip(&tw) {
                let (_, da) = face_point(&x, s);
                let l = [1.0 - s.x - s.y, s.x, s.y]; // P1 on the face corners
                for c in 0..3 {
                    if let Some(v) = numbering.vertex_of[f.nodes[c]] {
                        unit[numbering.n_u + v] += w * l[c] * da.norm();
                    }
                }
            }
        }
        Self {
            unit: sparse(unit),
            magnitude,
        }
    }

    /// R_p += Δt_eff ∫ ψ Q̄(t) dA (the p rows are volumes per step).
    pub fn residual(&self, clock: &Clock, dt_eff: f64, r: &mut [f64]) {
        let s = clock.magnitude(self.magnitude, 1.0) * dt_eff;
        for &(i, v) in &self.unit {
            r[i] += s * v;
        }
    }
}

/// The nonzero entries of a dense vector, in order (the same sums as the
/// dense vector gave, without a pass over every unknown per load).
fn sparse(dense: Vec<f64>) -> Vec<(usize, f64)> {
    dense
        .into_iter()
        .enumerate()
        .filter(|&(_, v)| v != 0.0)
        .collect()
}
