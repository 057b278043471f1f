//! Finite-element building blocks that know no materials: the reference
//! tetrahedron, P2/P1 bases, quadrature rules with their exact degree, and
//! per-element geometry cached at the quadrature points.
//!
//! Reference tetrahedron: corners (0,0,0), (1,0,0), (0,1,0), (0,0,1), with
//! barycentric coordinates L0 = 1 − ξ − η − ζ, L1 = ξ, L2 = η, L3 = ζ.
//! Node order is gmsh's (see `mesh`).

pub mod basis;
pub mod dofs;
pub mod geometry;
pub mod quadrature;

pub use geometry::{ElementGeometry, QuadPoint};

use crate::mesh::Mesh;

/// Reference volume of the mesh by quadrature (exact for curved P2 tets
/// up to the rule's degree).
pub fn mesh_volume(mesh: &Mesh) -> f64 {
    mesh.tets
        .iter()
        .map(|t| {
            let x: Vec<_> = t.iter().map(|&i| mesh.nodes[i]).collect();
            ElementGeometry::new(&x)
                .map(|g| g.volume())
                .unwrap_or(f64::NAN)
        })
        .sum()
}

/// Reference area (m²) of a surface group by quadrature over its 6-node
/// faces (the curved P2 geometry the loads are integrated on: the corner
/// triangles of the shipped cylinder's top cover 10% less).
pub fn group_area(mesh: &Mesh, group: usize) -> f64 {
    let (points, weights) = quadrature::tri_degree4();
    mesh.faces
        .iter()
        .filter(|f| f.group == group)
        .map(|f| {
            let x = f.nodes.map(|i| mesh.nodes[i]);
            points
                .iter()
                .zip(&weights)
                .map(|(s, w)| {
                    let (_, d) = basis::tri_p2(s);
                    let (mut a, mut b) = (nalgebra::Vector3::zeros(), nalgebra::Vector3::zeros());
                    for (xi, di) in x.iter().zip(&d) {
                        a += xi * di.x;
                        b += xi * di.y;
                    }
                    w * a.cross(&b).norm()
                })
                .sum::<f64>()
        })
        .sum()
}
