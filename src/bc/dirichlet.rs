//! Held components of u and prescribed pressures (a drained surface is
//! p = 0): constraints, so the problem removes these unknowns from the
//! linear system and their residual rows become reactions and outflows.

use super::{Constraints, Numbering};
use crate::mesh::Mesh;

/// Hold the `components` of u on `group` at `value` (m), times `curve`.
pub fn hold_displacement(
    mesh: &Mesh,
    group: usize,
    components: [bool; 3],
    value: [f64; 3],
    curve: Option<usize>,
    c: &mut Constraints,
) {
    for node in mesh.group_nodes(group) {
        for i in (0..3).filter(|&i| components[i]) {
            c.fixed[3 * node + i] = Some(value[i]);
            c.fixed_curve[3 * node + i] = curve;
        }
    }
}

/// Prescribe p on the corners of `group` (Pa), times `curve`.
pub fn hold_pressure(
    mesh: &Mesh,
    group: usize,
    value: f64,
    curve: Option<usize>,
    numbering: Numbering,
    c: &mut Constraints,
) {
    for node in mesh.group_nodes(group) {
        if let Some(v) = numbering.vertex_of[node] {
            c.fixed[numbering.n_u + v] = Some(value);
            c.fixed_curve[numbering.n_u + v] = curve;
        }
    }
}
