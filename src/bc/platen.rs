//! A rigid platen on a surface group, moving as one body along a
//! coordinate axis. Bonded, it holds the other two components at 0;
//! frictionless, it leaves them free. Under a prescribed displacement its
//! nodes' axial components are held (a constraint); under a prescribed
//! force they share one free unknown (the problem sums their residual
//! rows into it) and the force acts on that unknown.

use super::{Clock, Constraints, Magnitude, PlatenControl};
use crate::mesh::Mesh;
use nalgebra::Vector3;

/// The force of a force-driven platen on its shared unknown.
#[derive(Clone, Copy, Debug)]
pub struct PlatenForce {
    /// one of the unknowns the platen's nodes share (global u index)
    pub unknown: usize,
    pub magnitude: Magnitude,
    pub group: usize,
}

/// Constrain the platen's nodes; a force-driven platen returns its force.
pub fn constrain(
    mesh: &Mesh,
    group: usize,
    axis: usize,
    bonded: bool,
    control: PlatenControl,
    magnitude: Magnitude,
    c: &mut Constraints,
) -> Option<PlatenForce> {
    let nodes = mesh.group_nodes(group);
    for &node in &nodes {
        for i in (0..3).filter(|&i| bonded && i != axis) {
            c.fixed[3 * node + i] = Some(0.0);
        }
    }
    match (control, magnitude) {
        (PlatenControl::Displacement, Magnitude::Value { value, curve }) => {
            for &node in &nodes {
                c.fixed[3 * node + axis] = Some(value);
                c.fixed_curve[3 * node + axis] = curve;
            }
            None
        }
        (PlatenControl::Displacement, Magnitude::Load) => {
            unreachable!("a platen's displacement is a value, never the [load] curve")
        }
        (PlatenControl::Force, magnitude) => {
            let dofs: Vec<usize> = nodes.iter().map(|&a| 3 * a + axis).collect();
            let first = *dofs.first()?;
            c.links.push(dofs);
            Some(PlatenForce {
                unknown: first,
                magnitude,
                group,
            })
        }
    }
}

impl PlatenForce {
    /// The force acts on the shared unknown's row.
    pub fn residual(&self, clock: &Clock, r: &mut [f64]) {
        r[self.unknown] -= clock.magnitude(self.magnitude, 1.0);
    }

    pub fn force(&self, clock: &Clock) -> Vector3<f64> {
        let mut f = Vector3::zeros();
        f[self.unknown % 3] = clock.magnitude(self.magnitude, 1.0);
        f
    }
}
