//! Tetrahedral meshes: nodes, 10-node tetrahedra, 6-node boundary
//! triangles, physical groups by name. No physics here.
//!
//! Local numbering is gmsh's throughout: tet corners 0–3, then edge nodes
//! 4:(0,1) 5:(1,2) 6:(2,0) 7:(3,0) 8:(3,2) 9:(3,1); triangle corners 0–2,
//! then 3:(0,1) 4:(1,2) 5:(2,0). (VTK swaps tet nodes 8 and 9; see `io::vtk`.)

mod gmsh;
mod msh_check;
pub mod partition;
mod topology;

pub use gmsh::{parse, read};
pub use topology::{corner_volume, upgrade_to_p2, Quality};

use nalgebra::Vector3;

/// Edges of the 10-node tetrahedron: edge node `4 + e` sits on `TET_EDGES[e]`.
pub const TET_EDGES: [(usize, usize); 6] = [(0, 1), (1, 2), (2, 0), (3, 0), (3, 2), (3, 1)];
/// Edges of the 6-node triangle: edge node `3 + e` sits on `TRI_EDGES[e]`.
pub const TRI_EDGES: [(usize, usize); 3] = [(0, 1), (1, 2), (2, 0)];

/// A gmsh physical group.
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    pub name: String,
    /// 2 for surfaces, 3 for volumes
    pub dim: usize,
    pub tag: i64,
}

/// A boundary triangle and the surface group it belongs to.
#[derive(Clone, Debug)]
pub struct Face {
    pub nodes: [usize; 6],
    pub group: usize,
}

#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// node coordinates (m)
    pub nodes: Vec<Vector3<f64>>,
    /// 10-node tetrahedra (gmsh order)
    pub tets: Vec<[usize; 10]>,
    /// gmsh element tag of each tet, for messages
    pub tet_ids: Vec<u64>,
    /// volume group of each tet (index into `groups`)
    pub tet_group: Vec<usize>,
    pub faces: Vec<Face>,
    pub groups: Vec<Group>,
    /// true when the file had 4-node tets and edge nodes were added
    pub upgraded: bool,
    /// (group, node) of the physical points and curves, sorted
    pub low: Vec<(usize, usize)>,
}

/// A triangle's corners sorted: the same key whichever way it is listed.
pub fn face_key(mut corners: [usize; 3]) -> [usize; 3] {
    corners.sort_unstable();
    corners
}

impl Face {
    /// [`face_key`] of this face's corners.
    pub fn key(&self) -> [usize; 3] {
        face_key([self.nodes[0], self.nodes[1], self.nodes[2]])
    }
}

impl Mesh {
    /// Index of the group called `name` with dimension `dim`.
    pub fn group(&self, name: &str, dim: usize) -> Option<usize> {
        self.groups
            .iter()
            .position(|g| g.name == name && g.dim == dim)
    }

    /// The names of the groups of dimension `dim`, for messages.
    pub fn group_names(&self, dim: usize) -> Vec<String> {
        self.groups
            .iter()
            .filter(|g| g.dim == dim)
            .map(|g| g.name.clone())
            .collect()
    }

    /// Nodes of a group, sorted, without repeats: on the faces of a surface
    /// group, on a physical curve or at a physical point.
    pub fn group_nodes(&self, group: usize) -> Vec<usize> {
        if self.groups[group].dim < 2 {
            return self
                .low
                .iter()
                .filter(|(g, _)| *g == group)
                .map(|&(_, n)| n)
                .collect();
        }
        let mut v: Vec<usize> = self
            .faces
            .iter()
            .filter(|f| f.group == group)
            .flat_map(|f| f.nodes)
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// The tet behind each triangle, by its sorted corner nodes (a face
    /// shared by two tets maps to the later one; boundary faces have one).
    pub fn face_owners(&self) -> std::collections::HashMap<[usize; 3], usize> {
        let mut owner = std::collections::HashMap::with_capacity(4 * self.tets.len());
        for (e, t) in self.tets.iter().enumerate() {
            for f in [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]] {
                owner.insert(face_key([t[f[0]], t[f[1]], t[f[2]]]), e);
            }
        }
        owner
    }

    /// Axis-aligned bounding box `(min, max)`.
    pub fn bounding_box(&self) -> (Vector3<f64>, Vector3<f64>) {
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for x in &self.nodes {
            lo = lo.inf(x);
            hi = hi.sup(x);
        }
        (lo, hi)
    }
}
