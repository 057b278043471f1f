//! Patch tests on a distorted mesh (Forchheimer on, k1 ≠ 0, so every term
//! of the kernel takes part), each reproduced to round-off:
//! 1. a homogeneous deformation with uniform pressure, prescribed on the
//!    boundary (P is uniform, so equilibrium holds in every element);
//! 2. a uniform pressure gradient under a prescribed homogeneous
//!    deformation (Q is uniform, so it is divergence-free).
//! (Uniform F together with a pressure gradient is not an equilibrium:
//! Div P = −J F⁻ᵀ Grad p.)

mod common;
use biphasic::physics::element::History;
use biphasic::physics::problem::Boundary;
use biphasic::physics::{Problem3d, Setup3d};
use nalgebra::{Matrix3, Vector3};

/// The coarse cylinder with its interior corners moved and straight edges.
fn distorted_setup() -> Setup3d {
    let mut setup = common::cylinder_setup(&[("conductivity.k1R", "3e-14")]);
    let mut mesh = setup.mesh.clone();
    let on_boundary: std::collections::HashSet<usize> =
        mesh.faces.iter().flat_map(|f| f.nodes).collect();
    // Each interior corner moves by up to 15% of its shortest edge (the
    // layers under the top are thin), in a direction that varies from node to node.
    let mut shortest = vec![f64::INFINITY; mesh.nodes.len()];
    for t in &mesh.tets {
        for &(a, b) in biphasic::mesh::TET_EDGES.iter() {
            let l = (mesh.nodes[t[a]] - mesh.nodes[t[b]]).norm();
            shortest[t[a]] = shortest[t[a]].min(l);
            shortest[t[b]] = shortest[t[b]].min(l);
        }
    }
    let corners: std::collections::BTreeSet<usize> =
        mesh.tets.iter().flat_map(|t| t[..4].to_vec()).collect();
    for &c in &corners {
        if !on_boundary.contains(&c) {
            let s = c as f64;
            let d = Vector3::new((s * 1.7).sin(), (s * 2.3).cos(), (s * 0.9).sin());
            mesh.nodes[c] += d / d.norm().max(1.0) * 0.15 * shortest[c];
        }
    }
    // Edge nodes back on the chords: a field linear in X is then linear in
    // every element's reference coordinates (P1 pressure represents it).
    for t in mesh.tets.clone() {
        for (e, &(a, b)) in biphasic::mesh::TET_EDGES.iter().enumerate() {
            mesh.nodes[t[4 + e]] = (mesh.nodes[t[a]] + mesh.nodes[t[b]]) * 0.5;
        }
    }
    let groups: Vec<usize> = (0..mesh.groups.len())
        .filter(|&g| mesh.groups[g].dim == 2)
        .collect();
    setup.boundaries = groups
        .iter()
        .flat_map(|&g| {
            [
                Boundary::Displacement {
                    group: g,
                    components: [true; 3],
                    value: [0.0; 3],
                    curve: None,
                },
                Boundary::Pressure {
                    group: g,
                    value: 0.0,
                    curve: None,
                },
            ]
        })
        .collect();
    setup.mesh = mesh;
    setup
}

fn exact_fields(pb: &Problem3d, grad_u: &Matrix3<f64>, p0: f64, g: &Vector3<f64>) -> Vec<f64> {
    let mut exact = vec![0.0; pb.n];
    for (a, x) in pb.setup.mesh.nodes.iter().enumerate() {
        let u = grad_u * x;
        for i in 0..3 {
            exact[3 * a + i] = u[i];
        }
    }
    for (v, &node) in pb.vertex_nodes.iter().enumerate() {
        exact[pb.n_u + v] = p0 + g.dot(&pb.setup.mesh.nodes[node]);
    }
    exact
}

/// Solve from a guess away from `exact`; the largest errors (u, p) relative to the field scales.
fn solve_and_compare(pb: &mut Problem3d, exact: &[f64]) -> (f64, f64, usize) {
    // J_n = J: the rate term vanishes at the exact fields.
    let mut x: Vec<f64> = exact
        .iter()
        .enumerate()
        .map(|(i, v)| {
            if pb.fixed()[i].is_some() {
                *v
            } else if i < pb.n_u {
                0.98 * v
            } else {
                v + 5e3 * (i as f64).sin()
            }
        })
        .collect();
    pb.newton(&mut x, exact, exact, &History::backward_euler(1.0), 1.0)
        .unwrap();
    let scale = |r: std::ops::Range<usize>| exact[r].iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let (su, sp) = (scale(0..pb.n_u), scale(pb.n_u..pb.n));
    let (mut eu, mut ep, mut free) = (0.0f64, 0.0f64, 0);
    for i in 0..pb.n {
        if pb.fixed()[i].is_none() {
            free += 1;
            if i < pb.n_u {
                eu = eu.max((x[i] - exact[i]).abs() / su);
            } else {
                ep = ep.max((x[i] - exact[i]).abs() / sp);
            }
        }
    }
    (eu, ep, free)
}

// Newton stops at a normalised residual of 1e-10. For u that is ~1e-10 of
// the field. For p the residual is a volume, ∂R_p/∂p ~ Δt k h is tiny in
// slow flow, and 1e-10 of the volume scale leaves δp ~ 1e-3 Pa on 1e5 Pa:
// hence 1e-7 for p. A wrong flux or tangent term gives errors of 1e-2.
const TOL_U: f64 = 1e-8;
const TOL_P: f64 = 1e-7;

#[test]
fn homogeneous_deformation_with_uniform_pressure() {
    let setup = distorted_setup();
    let grad_u = Matrix3::new(-0.02, 0.01, 0.0, 0.005, -0.03, 0.01, 0.002, -0.004, -0.12);
    let mut pb = Problem3d::new(setup).unwrap();
    // The prescribed unknowns take the exact values (solve_and_compare).
    let exact = exact_fields(&pb, &grad_u, 2.0e4, &Vector3::zeros());
    let (eu, ep, free) = solve_and_compare(&mut pb, &exact);
    println!("{free} free unknowns: errors u {eu:.1e}, p {ep:.1e}");
    assert!(free > 100);
    assert!(eu < TOL_U && ep < TOL_P, "u {eu:.2e}, p {ep:.2e}");
}

#[test]
fn uniform_pressure_gradient_under_homogeneous_deformation() {
    let setup = distorted_setup();
    let grad_u = Matrix3::new(-0.01, 0.0, 0.0, 0.0, -0.01, 0.0, 0.003, 0.0, -0.1);
    // ~4e7 Pa/m along z: f ≈ 0.9 for Tek, so the Forchheimer terms matter.
    let g = Vector3::new(1e6, -2e6, 4e7);
    let probe = Problem3d::new(setup.clone()).unwrap();
    let exact = exact_fields(&probe, &grad_u, 2.0e4, &g);
    let boundary_p: Vec<bool> = (0..probe.n).map(|i| probe.fixed()[i].is_some()).collect();
    drop(probe);
    // Every u prescribed; p prescribed on the boundary only.
    let mut pb = Problem3d::new_with_constraints(setup, |i, pb| {
        if i < pb.n_u || boundary_p[i] {
            Some(exact[i])
        } else {
            None
        }
    })
    .unwrap();
    let (_, ep, free) = solve_and_compare(&mut pb, &exact);
    println!("{free} free pressures: error {ep:.1e}");
    assert!(free > 20);
    assert!(ep < TOL_P, "p {ep:.2e}");
}
