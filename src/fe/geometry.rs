//! Per-element reference geometry at the quadrature points, computed once.

use super::basis::{p1, p2};
use super::quadrature::tet_degree5;
use crate::mesh::Mesh;
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

/// A quadrature rule on the reference tetrahedron: points and weights.
pub type Rule = (Vec<Vector3<f64>>, Vec<f64>);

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
    let (det, inv_t, g) = map_at(x, &d)?;
    Some((det, inv_t, n, g))
}

/// `(det ∂X/∂ξ, (∂X/∂ξ)⁻ᵀ, Grad N)` for nodes `x` from the P2 functions'
/// reference gradients `d` at a point; `None` where the map is inverted.
fn map_at(
    x: &[Vector3<f64>],
    d: &[Vector3<f64>; 10],
) -> Option<(f64, Matrix3<f64>, [Vector3<f64>; 10])> {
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
    Some((det, inv_t, g))
}

/// A rule's points with the P2 and P1 functions and their reference
/// gradients evaluated there, once for all elements.
pub struct RuleTable {
    points: Vec<ReferencePoint>,
}

struct ReferencePoint {
    weight: f64,
    n: [f64; 10],
    d: [Vector3<f64>; 10],
    n_p: [f64; 4],
    dp: [Vector3<f64>; 4],
}

impl RuleTable {
    pub fn new(rule: &Rule) -> Self {
        let (pts, w) = rule;
        let points = pts
            .iter()
            .zip(w)
            .map(|(xi, &weight)| {
                let (n, d) = p2(xi);
                let (n_p, dp) = p1(xi);
                ReferencePoint {
                    weight,
                    n,
                    d,
                    n_p,
                    dp,
                }
            })
            .collect();
        Self { points }
    }

    /// Points per element.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

impl ElementGeometry {
    /// With the degree-5 rule; `None` if the isoparametric map is inverted
    /// at a quadrature point.
    pub fn new(x: &[Vector3<f64>]) -> Option<Self> {
        Self::with_rule(x, &tet_degree5())
    }

    /// With a given rule `(points, weights)`.
    pub fn with_rule(x: &[Vector3<f64>], rule: &Rule) -> Option<Self> {
        Self::with_table(x, &RuleTable::new(rule))
    }

    fn with_table(x: &[Vector3<f64>], table: &RuleTable) -> Option<Self> {
        let mut g = Self::empty();
        g.refill(x, table).then_some(g)
    }

    /// Work the points out again for nodes `x`, in the storage already
    /// held (no allocation once it has grown to the rule's size); false
    /// where the map is inverted at a point.
    pub fn refill(&mut self, x: &[Vector3<f64>], table: &RuleTable) -> bool {
        self.points.clear();
        self.points.reserve(table.len());
        for r in &table.points {
            let Some((det, inv_t, grad_u)) = map_at(x, &r.d) else {
                return false;
            };
            let mut grad_p = [Vector3::zeros(); 4];
            for b in 0..4 {
                grad_p[b] = inv_t * r.dp[b];
            }
            let pos = (0..10).fold(Vector3::zeros(), |s, a| s + x[a] * r.n[a]);
            self.points.push(QuadPoint {
                dv: r.weight * det,
                x: pos,
                grad_u,
                n_p: r.n_p,
                grad_p,
            });
        }
        true
    }

    pub fn volume(&self) -> f64 {
        self.points.iter().map(|q| q.dv).sum()
    }
}

/// The reference geometry of every element of a mesh at the quadrature
/// points: kept for the elements a process assembles, or worked out again
/// at each use.
///
/// DESIGN: a kept element costs 400 bytes a point (5.6 KB with the degree-5
/// rule's 14), 1.27 GB on the 10⁶-unknown cylinder, whose factor leaves no
/// room for it under 16 GiB; working the points out again costs a few
/// hundred flops a point against the thousands of the kernel's. Either way
/// the same function computes them from the same nodes, so the results do
/// not depend on the choice, bit for bit. Each element's volume is kept.
pub struct MeshGeometry {
    rule: RuleTable,
    /// the kept elements' geometry, and where each element's is in it
    /// (`NOT_KEPT`: worked out at each use)
    kept: Vec<ElementGeometry>,
    slot: Vec<u32>,
    volumes: Vec<f64>,
}

const NOT_KEPT: u32 = u32::MAX;

impl MeshGeometry {
    /// The geometry of `mesh`'s elements with `rule`, none kept yet (see
    /// [`MeshGeometry::keep`]), and their volumes. `Err(e)` with the lowest
    /// element whose map is inverted at a point.
    pub fn new(mesh: &Mesh, rule: Rule) -> Result<Self, usize> {
        let rule = RuleTable::new(&rule);
        let volumes: Vec<f64> = (0..mesh.tets.len())
            .into_par_iter()
            .map_init(ElementGeometry::empty, |g, e| {
                if g.refill(&element_nodes(mesh, e), &rule) {
                    g.volume()
                } else {
                    f64::NAN
                }
            })
            .collect();
        if let Some(e) = volumes.iter().position(|v| v.is_nan()) {
            return Err(e);
        }
        Ok(Self {
            rule,
            kept: Vec::new(),
            slot: vec![NOT_KEPT; mesh.tets.len()],
            volumes,
        })
    }

    /// Keep the geometry of `elements` (those a process assembles: all in
    /// one process, its own in an MPI run), in place of any kept before.
    /// (`new` worked them out once already, for the volumes and the check
    /// of every element: a second pass at setup, against the hundreds of
    /// assemblies of a run.)
    pub fn keep(&mut self, mesh: &Mesh, elements: &[usize]) {
        self.slot.fill(NOT_KEPT);
        self.kept = elements
            .par_iter()
            .map(|&e| {
                let mut g = ElementGeometry::empty();
                let valid = g.refill(&element_nodes(mesh, e), &self.rule);
                debug_assert!(valid, "every element was checked when built");
                g
            })
            .collect();
        for (k, &e) in elements.iter().enumerate() {
            self.slot[e] = k as u32;
        }
    }

    /// Quadrature points per element.
    pub fn points_per_element(&self) -> usize {
        self.rule.len()
    }

    /// The reference volume of each element (m³).
    pub fn volumes(&self) -> &[f64] {
        &self.volumes
    }

    /// Element `e` of `mesh` (the mesh this was built from): the kept one,
    /// or worked out into `scratch` (see [`ElementGeometry::empty`]).
    pub fn element<'a>(
        &'a self,
        mesh: &Mesh,
        e: usize,
        scratch: &'a mut ElementGeometry,
    ) -> &'a ElementGeometry {
        if let Some(g) = self.kept.get(self.slot[e] as usize) {
            return g;
        }
        let valid = scratch.refill(&element_nodes(mesh, e), &self.rule);
        debug_assert!(valid, "every element was checked when built");
        scratch
    }
}

/// The 10 node positions of element `e`.
fn element_nodes(mesh: &Mesh, e: usize) -> [Vector3<f64>; 10] {
    let t = &mesh.tets[e];
    std::array::from_fn(|a| mesh.nodes[t[a]])
}

impl ElementGeometry {
    /// No points: storage for [`MeshGeometry::element`] to fill.
    pub fn empty() -> Self {
        Self { points: Vec::new() }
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
