//! Zero normal displacement on an inclined plane, by a penalty:
//! R += k (n·u) n, K += k n⊗n. The term is positive semi-definite, so LU
//! and the quasi-definite LDLᵀ are both unaffected. (Axis-aligned planes
//! hold the component instead; see `dirichlet`.)

use super::{node_u, TangentSink};
use crate::mesh::Mesh;
use nalgebra::Vector3;

/// The nodes held on inclined planes, and the penalty stiffness.
#[derive(Clone, Debug, Default)]
pub struct Planes {
    /// (node, unit normal, group)
    nodes: Vec<(usize, Vector3<f64>, usize)>,
    /// k (N/m), set by the problem from its scales
    pub stiffness: f64,
}

impl Planes {
    pub fn add(&mut self, mesh: &Mesh, group: usize, normal: Vector3<f64>) {
        for node in mesh.group_nodes(group) {
            self.nodes.push((node, normal, group));
        }
    }

    pub fn residual(&self, x: &[f64], r: &mut [f64]) {
        for &(node, n, _) in &self.nodes {
            let un = n.dot(&node_u(x, node));
            for i in 0..3 {
                r[3 * node + i] += self.stiffness * un * n[i];
            }
        }
    }

    pub fn tangent(&self, sink: &mut dyn TangentSink) {
        for &(node, n, _) in &self.nodes {
            for i in 0..3 {
                for k in 0..3 {
                    sink.add(3 * node + i, 3 * node + k, self.stiffness * n[i] * n[k]);
                }
            }
        }
    }

    /// The constraint force the planes of `group` apply to the body (N).
    pub fn force(&self, group: usize, x: &[f64]) -> Vector3<f64> {
        let mut f = Vector3::zeros();
        for &(node, n, _) in self.nodes.iter().filter(|l| l.2 == group) {
            f -= n * (self.stiffness * n.dot(&node_u(x, node)));
        }
        f
    }
}
