//! The Taylor–Hood P2/P1 unknowns of a tetrahedron and where they live in
//! the global state: u of node a, component i at `3a + i` (all nodes,
//! P2), then p of vertex v at `n_u + v` (corners only, P1). Every layer
//! reads the state through these, so the element's sizes are written once.

use nalgebra::Vector3;

/// Displacement (P2) nodes of a tetrahedron.
pub const U_NODES: usize = 10;
/// Pressure (P1) nodes: its corners.
pub const P_NODES: usize = 4;
/// Displacement unknowns of a tetrahedron (3 per node), which come first
/// in its local layout.
pub const U_DOFS: usize = 3 * U_NODES;
/// All unknowns of a tetrahedron: `[u of its 10 nodes | p of its 4 corners]`.
pub const LOCAL_DOFS: usize = U_DOFS + P_NODES;

/// The displacement of node `a`.
pub fn node_u(x: &[f64], a: usize) -> Vector3<f64> {
    Vector3::new(x[3 * a], x[3 * a + 1], x[3 * a + 2])
}

/// The displacements of a tetrahedron's nodes.
pub fn element_u(x: &[f64], nodes: &[usize; U_NODES]) -> [Vector3<f64>; U_NODES] {
    std::array::from_fn(|a| node_u(x, nodes[a]))
}

/// The pressures at a tetrahedron's corners; `vertex_of` numbers the
/// corners of the mesh, `n_u` is where pressures start.
pub fn element_p(
    x: &[f64],
    n_u: usize,
    vertex_of: &[Option<usize>],
    nodes: &[usize; U_NODES],
) -> [f64; P_NODES] {
    std::array::from_fn(|b| x[n_u + vertex_of[nodes[b]].expect("a corner has a vertex index")])
}
