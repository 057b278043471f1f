//! History columns for every surface group (issue 9, item 5): the total
//! force on it, the mean displacement, its normal part, and for drained
//! groups the fluid volume leaving per second. Physical points and curves
//! that hold displacements get their force columns too.
//!
//! DESIGN: a group's force is what its own conditions apply: the residual
//! of the components they hold (the consistent reaction) plus the loads
//! they prescribe (`Problem3d::applied_force`). Summing the nodal forces
//! of all its nodes instead would hand a rim node's share of the top load
//! to the lateral face it also belongs to. A node held by two groups
//! counts in both.
//!
//! DESIGN: the means are reference-area integrals over the P2 faces, done
//! once into per-node weights, so a row costs a dot product per group. The
//! outflow of a drained group is −Σ w_a R_a / Δt_eff over the prescribed
//! pressure vertices a of its faces, the discrete mass balance the top's
//! outflow uses. A vertex's residual is the fluid leaving all the drained
//! faces around it, so `w_a` is the share of those faces' corner areas
//! (A_f/3 each) that lie in the group ([`drained_shares`]): the groups'
//! outflows add up to the whole, and a vertex where two drained faces meet
//! is split between them. (It went whole to the first group, and two
//! mirror-image faces of a plug differed by 14–20%.)

use super::problem::{Boundary, PlatenControl, Problem3d};
use crate::fe::basis::tri_p2;
use crate::fe::quadrature::tri_degree4;
use nalgebra::{Matrix3x2, Vector3};

struct GroupWeights {
    name: String,
    group: usize,
    /// a surface group (a point or curve has force columns only)
    surface: bool,
    /// the u unknowns the group's own conditions hold
    held: Vec<usize>,
    /// (node, ∫ N_a dA / A, ∫ N_a n dA / A) with n the reference outward normal
    weights: Vec<(usize, f64, Vector3<f64>)>,
    /// prescribed p unknowns counted for this group's outflow, with the
    /// share of their residual that leaves through its faces; `None`
    /// when the group has no pressure condition
    drained: Option<Vec<(usize, f64)>>,
}

pub struct GroupObservables {
    groups: Vec<GroupWeights>,
    probes: Vec<Probe>,
}

/// A point the history records (`[[output.probe]]`): its element and its
/// reference coordinates there.
#[derive(Clone, Debug)]
pub struct Probe {
    pub name: String,
    pub tet: usize,
    /// tet coordinates (ξ1, ξ2, ξ3) of the point
    pub xi: Vector3<f64>,
}

/// The tet holding reference point `x` and its coordinates there, from
/// the corners (exact for straight-sided tets; on a curved wall the P2
/// geometry bulges by O(h²/R) past the corners' plane, and a point that
/// closer to the wall than 1e-3 of an element is moved onto the nearest
/// straight tet; farther out it is refused, so give points on a curved
/// wall slightly inside). A point on a shared face or edge goes to the
/// first tet that holds it.
pub fn locate(mesh: &crate::mesh::Mesh, x: &Vector3<f64>) -> Option<(usize, Vector3<f64>)> {
    let mut best: Option<(f64, usize, Vector3<f64>)> = None;
    for (e, t) in mesh.tets.iter().enumerate() {
        let c: [Vector3<f64>; 4] = std::array::from_fn(|a| mesh.nodes[t[a]]);
        let m = nalgebra::Matrix3::from_columns(&[c[1] - c[0], c[2] - c[0], c[3] - c[0]]);
        let Some(inv) = m.try_inverse() else { continue };
        let xi = inv * (x - c[0]);
        // the most negative barycentric coordinate: ≥ 0 inside
        let worst = xi.min().min(1.0 - xi.sum());
        if best.as_ref().map_or(true, |b| worst > b.0) {
            best = Some((worst, e, xi));
        }
    }
    let (worst, e, xi) = best?;
    // Inside up to round-off, relative to the tet's own coordinates.
    (worst > -1e-3).then_some((e, xi.map(|v| v.clamp(0.0, 1.0))))
}

impl GroupObservables {
    pub fn new(pb: &Problem3d) -> Self {
        let mesh = &pb.setup.mesh;
        let (tq, tw) = tri_degree4();
        let owner = mesh.face_owners();
        let mut groups = Vec::new();
        for (g, group) in mesh.groups.iter().enumerate() {
            let mut held = std::collections::BTreeSet::new();
            for b in &pb.setup.boundaries {
                let comps = match *b {
                    Boundary::Displacement {
                        group, components, ..
                    } if group == g => components,
                    Boundary::Platen {
                        group,
                        axis,
                        bonded,
                        control,
                        ..
                    } if group == g => std::array::from_fn(|i| {
                        (bonded && i != axis)
                            || (i == axis && control == PlatenControl::Displacement)
                    }),
                    _ => continue,
                };
                for node in mesh.group_nodes(g) {
                    held.extend((0..3).filter(|&i| comps[i]).map(|i| 3 * node + i));
                }
            }
            let surface = group.dim == 2;
            let listed = pb.setup.controls.output_groups.as_ref();
            if listed.is_some_and(|l| !l.contains(&g)) || (!surface && held.is_empty()) {
                continue;
            }
            let mut acc: std::collections::BTreeMap<usize, (f64, Vector3<f64>)> =
                Default::default();
            let mut area = 0.0;
            for f in mesh.faces.iter().filter(|f| f.group == g) {
                let x: [Vector3<f64>; 6] = std::array::from_fn(|a| mesh.nodes[f.nodes[a]]);
                // gmsh orients boundary faces either way: outward is away
                // from the tet that owns the face.
                let sign = owner.get(&f.key()).map_or(1.0, |&e| {
                    let t = &mesh.tets[e];
                    let inside = (0..4).map(|a| mesh.nodes[t[a]]).sum::<Vector3<f64>>() / 4.0;
                    let centre = (x[0] + x[1] + x[2]) / 3.0;
                    let normal = (x[1] - x[0]).cross(&(x[2] - x[0]));
                    if normal.dot(&(centre - inside)) < 0.0 {
                        -1.0
                    } else {
                        1.0
                    }
                });
                for (s, w) in tq.iter().zip(&tw) {
                    let (n, d) = tri_p2(s);
                    let mut jac = Matrix3x2::zeros();
                    for a in 0..6 {
                        jac += x[a] * d[a].transpose();
                    }
                    let da_vec = jac.column(0).cross(&jac.column(1)) * (*w * sign);
                    let da = da_vec.norm();
                    area += da;
                    for a in 0..6 {
                        let e = acc.entry(f.nodes[a]).or_insert((0.0, Vector3::zeros()));
                        e.0 += n[a] * da;
                        e.1 += da_vec * n[a];
                    }
                }
            }
            let a = area.max(f64::MIN_POSITIVE);
            let weights = acc
                .into_iter()
                .map(|(node, (w, nv))| (node, w / a, nv / a))
                .collect();
            let has_pressure = pb
                .setup
                .boundaries
                .iter()
                .any(|b| matches!(b, Boundary::Pressure { group, .. } if *group == g));
            let drained = has_pressure.then(|| drained_shares(pb, g));
            groups.push(GroupWeights {
                name: group.name.clone(),
                group: g,
                surface,
                held: held.into_iter().collect(),
                weights,
                drained,
            });
        }
        Self {
            groups,
            probes: pb.setup.controls.probes.clone(),
        }
    }

    /// The column names, in the order of [`GroupObservables::values`].
    pub fn labels(&self) -> Vec<String> {
        let mut l = Vec::new();
        for g in &self.groups {
            let columns: &[&str] = if g.surface {
                &["force_x", "force_y", "force_z", "u_x", "u_y", "u_z", "u_n"]
            } else {
                &["force_x", "force_y", "force_z"]
            };
            for c in columns {
                l.push(format!("{}.{c}", g.name));
            }
            if g.drained.is_some() {
                l.push(format!("{}.outflow", g.name));
            }
        }
        for p in &self.probes {
            for c in ["u_x", "u_y", "u_z", "p", "J"] {
                l.push(format!("{}.{c}", p.name));
            }
        }
        l
    }

    /// The force on every group (N), its mean displacement (m) and normal
    /// displacement (m, outward positive), and the outflow (m³/s) of
    /// drained ones, at state `x`, time `t`, with residual `r` (`dt_eff` =
    /// 0: no outflow yet, reported as 0).
    pub fn values(&self, pb: &Problem3d, x: &[f64], r: &[f64], t: f64, dt_eff: f64) -> Vec<f64> {
        let mut v = Vec::new();
        for g in &self.groups {
            let mut force = pb.applied_force(g.group, x, t);
            for &i in &g.held {
                force[i % 3] += r[i];
            }
            v.extend([force.x, force.y, force.z]);
            if !g.surface {
                continue;
            }
            let (mut u, mut un) = (Vector3::zeros(), 0.0);
            for (node, w, nv) in &g.weights {
                let ui = crate::fe::dofs::node_u(x, *node);
                u += ui * *w;
                un += nv.dot(&ui);
            }
            v.extend([u.x, u.y, u.z, un]);
            if let Some(rows) = &g.drained {
                v.push(if dt_eff > 0.0 {
                    -rows.iter().map(|&(i, w)| w * r[i]).sum::<f64>() / dt_eff
                } else {
                    0.0
                });
            }
        }
        for probe in &self.probes {
            v.extend(probe_values(pb, probe, x));
        }
        v
    }
}

/// The prescribed p rows whose fluid leaves (in part) through the faces
/// of `group`, each with that part: the corner areas (A_f/3) of the
/// group's drained faces around the vertex over those of every drained
/// face around it. A face is drained when a group with a pressure
/// condition holds it; a face in several groups counts once.
pub fn drained_shares(pb: &Problem3d, group: usize) -> Vec<(usize, f64)> {
    let mesh = &pb.setup.mesh;
    let draining: std::collections::HashSet<usize> = pb
        .setup
        .boundaries
        .iter()
        .filter_map(|b| match *b {
            Boundary::Pressure { group, .. } => Some(group),
            _ => None,
        })
        .collect();
    let drained: std::collections::BTreeMap<[usize; 3], [usize; 3]> = mesh
        .faces
        .iter()
        .filter(|f| draining.contains(&f.group))
        .map(|f| (f.key(), [f.nodes[0], f.nodes[1], f.nodes[2]]))
        .collect();
    let of_group: std::collections::HashSet<[usize; 3]> = mesh
        .faces
        .iter()
        .filter(|f| f.group == group)
        .map(crate::mesh::Face::key)
        .collect();
    let mut total: std::collections::BTreeMap<usize, f64> = Default::default();
    let mut mine: std::collections::BTreeMap<usize, f64> = Default::default();
    for (k, c) in &drained {
        let x = |i: usize| mesh.nodes[c[i]];
        let third = (x(1) - x(0)).cross(&(x(2) - x(0))).norm() / 6.0;
        for &node in c {
            let Some(v) = pb.vertex_of[node] else {
                continue;
            };
            let row = pb.n_u + v;
            if pb.fixed()[row].is_none() {
                continue;
            }
            *total.entry(row).or_insert(0.0) += third;
            if of_group.contains(k) {
                *mine.entry(row).or_insert(0.0) += third;
            }
        }
    }
    mine.into_iter()
        .map(|(row, a)| (row, a / total[&row]))
        .collect()
}

/// u (P2), p (P1) and J = det F at a probe.
fn probe_values(pb: &Problem3d, probe: &Probe, x: &[f64]) -> [f64; 5] {
    let mesh = &pb.setup.mesh;
    let t = &mesh.tets[probe.tet];
    let (n, _) = crate::fe::basis::p2(&probe.xi);
    let (l, _) = crate::fe::basis::p1(&probe.xi);
    let u: [Vector3<f64>; 10] = crate::fe::dofs::element_u(x, t);
    let at = (0..10).fold(Vector3::zeros(), |s, a| s + u[a] * n[a]);
    let p: f64 = (0..4)
        .map(|b| l[b] * x[pb.n_u + pb.vertex_of[t[b]].expect("corner")])
        .sum();
    let xs: Vec<Vector3<f64>> = t.iter().map(|&i| mesh.nodes[i]).collect();
    let j = crate::fe::geometry::gradients_at(&xs, &probe.xi).map_or(f64::NAN, |(_, _, _, g)| {
        super::element::deformation_gradient(&u, &g).determinant()
    });
    [at.x, at.y, at.z, p, j]
}
