//! P1 → P2 upgrade, element checks and quality figures.

use super::{Face, Mesh, TET_EDGES, TRI_EDGES};
use std::collections::HashMap;

/// Add edge midpoints: 4-node tets become 10-node tets and 3-node
/// triangles 6-node ones, sharing the same edge nodes.
pub fn upgrade_to_p2(mesh: &mut Mesh, tets: &[[usize; 4]], tris: &[([usize; 3], usize)]) {
    let mut edge: HashMap<(usize, usize), usize> = HashMap::new();
    let mut midpoint = |mesh: &mut Mesh, a: usize, b: usize| -> usize {
        let key = (a.min(b), a.max(b));
        *edge.entry(key).or_insert_with(|| {
            mesh.nodes.push((mesh.nodes[a] + mesh.nodes[b]) * 0.5);
            mesh.nodes.len() - 1
        })
    };
    for t in tets {
        let mut full = [0; 10];
        full[..4].copy_from_slice(t);
        for (e, &(a, b)) in TET_EDGES.iter().enumerate() {
            full[4 + e] = midpoint(mesh, t[a], t[b]);
        }
        mesh.tets.push(full);
    }
    for (t, g) in tris {
        let mut full = [0; 6];
        full[..3].copy_from_slice(t);
        for (e, &(a, b)) in TRI_EDGES.iter().enumerate() {
            full[3 + e] = midpoint(mesh, t[a], t[b]);
        }
        mesh.faces.push(Face {
            nodes: full,
            group: *g,
        });
    }
    mesh.upgraded = true;
}

/// Signed volume of the corner tetrahedron.
pub fn corner_volume(mesh: &Mesh, t: &[usize; 10]) -> f64 {
    let x = |i: usize| mesh.nodes[t[i]];
    (x(1) - x(0)).cross(&(x(2) - x(0))).dot(&(x(3) - x(0))) / 6.0
}

/// Inverted or degenerate tets are errors that name the element.
pub fn check_elements(mesh: &Mesh) -> Result<(), String> {
    let (lo, hi) = mesh.bounding_box();
    let scale = (hi - lo).norm().powi(3);
    for (e, t) in mesh.tets.iter().enumerate() {
        let v = corner_volume(mesh, t);
        if v < 0.0 {
            return Err(format!(
                "element {} is inverted (volume {v:.3e} m³); reorder its nodes",
                mesh.tet_ids[e]
            ));
        }
        if v <= 1e-14 * scale {
            return Err(format!(
                "element {} is degenerate (volume {v:.3e} m³)",
                mesh.tet_ids[e]
            ));
        }
    }
    Ok(())
}

/// Element quality figures for `mesh-info`.
#[derive(Clone, Debug)]
pub struct Quality {
    pub min_volume: f64,
    pub max_volume: f64,
    pub total_volume: f64,
    /// worst (largest) ratio of longest edge to shortest edge
    pub worst_edge_ratio: f64,
    /// worst (smallest) normalised shape measure 6√2·V / l_rms³ (1 for a regular tet)
    pub worst_shape: f64,
}

impl Quality {
    pub fn of(mesh: &Mesh) -> Quality {
        let mut q = Quality {
            min_volume: f64::INFINITY,
            max_volume: 0.0,
            total_volume: 0.0,
            worst_edge_ratio: 1.0,
            worst_shape: 1.0,
        };
        for t in &mesh.tets {
            let v = corner_volume(mesh, t);
            q.min_volume = q.min_volume.min(v);
            q.max_volume = q.max_volume.max(v);
            let lengths: Vec<f64> = TET_EDGES
                .iter()
                .map(|&(a, b)| (mesh.nodes[t[a]] - mesh.nodes[t[b]]).norm())
                .collect();
            let (lmin, lmax) = lengths
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(a, b), &l| (a.min(l), b.max(l)));
            q.worst_edge_ratio = q.worst_edge_ratio.max(lmax / lmin);
            let lrms = (lengths.iter().map(|l| l * l).sum::<f64>() / 6.0).sqrt();
            q.worst_shape = q.worst_shape.min(6.0 * 2f64.sqrt() * v / lrms.powi(3));
        }
        // The true volume of curved elements needs quadrature: fe does it.
        q.total_volume = crate::fe::mesh_volume(mesh);
        q
    }
}
