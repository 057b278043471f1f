//! Surface loads that follow the deformation.
//!
//! A follower pressure p_f acts on the current surface: the force on an
//! area element is −p_f n da = −p_f (x,s × x,t) ds dt for the face
//! parametrised by (s, t) on the reference triangle. The residual term is
//! `R_a = +p_f ∫ N_a (x,s × x,t) ds dt` (it enters R_u = ∫P:Grad w − ∫t̄·w),
//! and its derivative follows from δ(x,s × x,t) = δx,s × x,t + x,s × δx,t.
//! Local layout: node a (0..5, gmsh triangle order), component i at 3a + i.
#![allow(non_snake_case)]

use super::traction::{face_nodes, face_point};
use super::{node_u, Clock, Magnitude, TangentSink};
use crate::error::{Error, Result};
use crate::fe::basis::tri_p2;
use crate::fe::quadrature::tri_degree4;
use crate::mesh::Mesh;
use nalgebra::{SMatrix, SVector, Vector3};
use std::collections::HashMap;

pub type FaceVector = SVector<f64, 18>;
pub type FaceMatrix = SMatrix<f64, 18, 18>;

/// Residual and tangent of a follower pressure `p` on a 6-node face with
/// current node positions `x`; `sign` = ±1 makes x,s × x,t point outward.
pub fn follower_pressure(x: &[Vector3<f64>; 6], p: f64, sign: f64) -> (FaceVector, FaceMatrix) {
    let (pts, w) = tri_degree4();
    let mut r = FaceVector::zeros();
    let mut k = FaceMatrix::zeros();
    for (s, wq) in pts.iter().zip(&w) {
        let (n, d) = tri_p2(s);
        let (mut xs, mut xt) = (Vector3::zeros(), Vector3::zeros());
        for a in 0..6 {
            xs += x[a] * d[a].x;
            xt += x[a] * d[a].y;
        }
        let area = xs.cross(&xt) * (sign * p * wq);
        for a in 0..6 {
            for i in 0..3 {
                r[3 * a + i] += n[a] * area[i];
            }
        }
        for c in 0..6 {
            for kk in 0..3 {
                let e = Vector3::ith(kk, 1.0);
                let dA = (e.cross(&xt) * d[c].x + xs.cross(&e) * d[c].y) * (sign * p * wq);
                for a in 0..6 {
                    for i in 0..3 {
                        k[(3 * a + i, 3 * c + kk)] += n[a] * dA[i];
                    }
                }
            }
        }
    }
    (r, k)
}

/// One face under a follower pressure.
#[derive(Clone, Copy, Debug)]
pub struct FollowerFace {
    nodes: [usize; 6],
    /// ±1: makes x,s × x,t point out of the body
    sign: f64,
    magnitude: Magnitude,
    pub group: usize,
}

/// The tetrahedron that owns each face (by its sorted corners), to orient
/// follower pressures outward.
pub fn face_owners(mesh: &Mesh) -> HashMap<[usize; 3], usize> {
    let mut owner = HashMap::new();
    for (e, t) in mesh.tets.iter().enumerate() {
        for face in [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]] {
            let mut key = [t[face[0]], t[face[1]], t[face[2]]];
            key.sort_unstable();
            owner.insert(key, e);
        }
    }
    owner
}

/// The faces of `group`, each oriented outward from the tet it bounds.
pub fn faces(
    mesh: &Mesh,
    group: usize,
    magnitude: Magnitude,
    owners: &HashMap<[usize; 3], usize>,
) -> Result<Vec<FollowerFace>> {
    let mut out = Vec::new();
    for f in mesh.faces.iter().filter(|f| f.group == group) {
        let mut key = [f.nodes[0], f.nodes[1], f.nodes[2]];
        key.sort_unstable();
        let e = *owners.get(&key).ok_or_else(|| Error::Mesh {
            path: "mesh".into(),
            message: format!(
                "a face of group {:?} is not a face of any tetrahedron",
                mesh.groups[group].name
            ),
        })?;
        let x = face_nodes(mesh, &f.nodes);
        let (_, da) = face_point(&x, &nalgebra::Vector2::new(1.0 / 3.0, 1.0 / 3.0));
        let centre = (x[0] + x[1] + x[2]) / 3.0;
        let inside = mesh.tets[e][..4]
            .iter()
            .fold(Vector3::zeros(), |s, &c| s + mesh.nodes[c])
            / 4.0;
        let sign = if da.dot(&(centre - inside)) >= 0.0 {
            1.0
        } else {
            -1.0
        };
        out.push(FollowerFace {
            nodes: f.nodes,
            sign,
            magnitude,
            group,
        });
    }
    Ok(out)
}

impl FollowerFace {
    fn current(&self, mesh: &Mesh, x: &[f64]) -> [Vector3<f64>; 6] {
        std::array::from_fn(|a| mesh.nodes[self.nodes[a]] + node_u(x, self.nodes[a]))
    }

    fn pressure(&self, clock: &Clock) -> f64 {
        clock.magnitude(self.magnitude, -1.0)
    }

    pub fn residual(&self, mesh: &Mesh, x: &[f64], clock: &Clock, r: &mut [f64]) {
        let (rf, _) = follower_pressure(&self.current(mesh, x), self.pressure(clock), self.sign);
        for a in 0..6 {
            for i in 0..3 {
                r[3 * self.nodes[a] + i] += rf[3 * a + i];
            }
        }
    }

    /// `symmetric`: its symmetric part only (LDLᵀ needs a symmetric matrix).
    pub fn tangent(
        &self,
        mesh: &Mesh,
        x: &[f64],
        clock: &Clock,
        symmetric: bool,
        sink: &mut dyn TangentSink,
    ) {
        let (_, kf) = follower_pressure(&self.current(mesh, x), self.pressure(clock), self.sign);
        let kf = if symmetric {
            (kf + kf.transpose()) * 0.5
        } else {
            kf
        };
        for a in 0..6 {
            for i in 0..3 {
                for c in 0..6 {
                    for k in 0..3 {
                        sink.add(
                            3 * self.nodes[a] + i,
                            3 * self.nodes[c] + k,
                            kf[(3 * a + i, 3 * c + k)],
                        );
                    }
                }
            }
        }
    }

    /// The force on the body (N): the residual carries +rf, the force is −rf.
    pub fn force(&self, mesh: &Mesh, x: &[f64], clock: &Clock) -> Vector3<f64> {
        let (rf, _) = follower_pressure(&self.current(mesh, x), self.pressure(clock), self.sign);
        let mut f = Vector3::zeros();
        for k in 0..18 {
            f[k % 3] -= rf[k];
        }
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn face() -> [Vector3<f64>; 6] {
        let c = [
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(1.0, 0.1, 1.05),
            Vector3::new(0.1, 0.9, 0.95),
        ];
        let mid =
            |a: usize, b: usize, bump: f64| (c[a] + c[b]) * 0.5 + Vector3::new(0.0, 0.0, bump);
        [
            c[0],
            c[1],
            c[2],
            mid(0, 1, 0.03),
            mid(1, 2, -0.02),
            mid(2, 0, 0.01),
        ]
    }

    #[test]
    fn tangent_matches_finite_differences() {
        let x = face();
        let (_, k) = follower_pressure(&x, 1e5, 1.0);
        for col in 0..18 {
            let h = 1e-7;
            let (mut xp, mut xm) = (x, x);
            xp[col / 3][col % 3] += h;
            xm[col / 3][col % 3] -= h;
            let num = (follower_pressure(&xp, 1e5, 1.0).0 - follower_pressure(&xm, 1e5, 1.0).0)
                / (2.0 * h);
            for r in 0..18 {
                // The residual is quadratic in x: central differences are exact up to round-off.
                assert!(
                    (num[r] - k[(r, col)]).abs() < 1e-6 * k.norm(),
                    "K[{r}][{col}]"
                );
            }
        }
    }

    #[test]
    fn total_force_is_pressure_times_projected_area() {
        // On a flat face z = 1 the force is p · area · n.
        let c = [
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(2.0, 0.0, 1.0),
            Vector3::new(0.0, 1.0, 1.0),
        ];
        let x = [
            c[0],
            c[1],
            c[2],
            (c[0] + c[1]) * 0.5,
            (c[1] + c[2]) * 0.5,
            (c[2] + c[0]) * 0.5,
        ];
        let (r, _) = follower_pressure(&x, 3.0, 1.0);
        let total: Vector3<f64> = (0..6).fold(Vector3::zeros(), |s, a| {
            s + Vector3::new(r[3 * a], r[3 * a + 1], r[3 * a + 2])
        });
        // area 1, normal +z: R = +p n A (the external force −p n A moved to the residual side)
        assert!((total - Vector3::new(0.0, 0.0, 3.0)).norm() < 1e-14);
    }
}
