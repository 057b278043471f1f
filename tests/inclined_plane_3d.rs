//! Zero normal displacement on inclined planes (a penalty): confined
//! compression of a square column whose bottom and sides are frictionless
//! planes gives the same answer when the whole problem is rotated so that
//! no plane is normal to x, y or z.

mod common;
use biphasic::mesh::Group;
use biphasic::physics::postprocess::point_values;
use biphasic::physics::problem::{Boundary, Magnitude};
use biphasic::physics::{stepping, Problem3d};
use nalgebra::{Rotation3, Unit, Vector3};

/// The column with its four sides as separate groups, rotated by `r`.
fn column(r: &Rotation3<f64>) -> (biphasic::mesh::Mesh, [usize; 6]) {
    let mut mesh = biphasic::mesh::read(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/square_column.msh"),
    )
    .unwrap();
    let sides = mesh.group("sides", 2).unwrap();
    let mut side_groups = [0; 4];
    for (k, name) in ["xmin", "xmax", "ymin", "ymax"].iter().enumerate() {
        mesh.groups.push(Group {
            name: name.to_string(),
            dim: 2,
            tag: 100 + k as i64,
        });
        side_groups[k] = mesh.groups.len() - 1;
    }
    for f in mesh.faces.iter_mut().filter(|f| f.group == sides) {
        let c = (mesh.nodes[f.nodes[0]] + mesh.nodes[f.nodes[1]] + mesh.nodes[f.nodes[2]]) / 3.0;
        let k = if c.x < 1e-9 {
            0
        } else if c.x > 1e-3 - 1e-9 {
            1
        } else if c.y < 1e-9 {
            2
        } else {
            3
        };
        f.group = side_groups[k];
    }
    for x in mesh.nodes.iter_mut() {
        *x = r * *x;
    }
    let top = mesh.group("top", 2).unwrap();
    let bottom = mesh.group("bottom", 2).unwrap();
    (
        mesh,
        [
            top,
            bottom,
            side_groups[0],
            side_groups[1],
            side_groups[2],
            side_groups[3],
        ],
    )
}

/// (u along the column axis at the top centre, p at the bottom centre) at 5 s.
fn solve(r: &Rotation3<f64>, penalty: bool) -> (f64, f64) {
    let (mesh, [top, bottom, xmin, xmax, ymin, ymax]) = column(r);
    let mut setup = common::cylinder_setup(&[("time.t_end", "5"), ("output.times", "[5.0]")]);
    let plane = |group: usize, axis: usize| {
        if penalty {
            Boundary::NormalPenalty {
                group,
                normal: r * Vector3::ith(axis, 1.0),
            }
        } else {
            let mut components = [false; 3];
            components[axis] = true;
            Boundary::Displacement {
                group,
                components,
                value: [0.0; 3],
                curve: None,
            }
        }
    };
    setup.boundaries = vec![
        plane(bottom, 2),
        plane(xmin, 0),
        plane(xmax, 0),
        plane(ymin, 1),
        plane(ymax, 1),
        Boundary::Pressure {
            group: top,
            value: 0.0,
            curve: None,
        },
        Boundary::Traction {
            group: top,
            direction: r * Vector3::z(),
            magnitude: Magnitude::Load,
        },
    ];
    setup.mesh = mesh;
    let mut pb = Problem3d::new(setup).unwrap();
    let mut state = Vec::new();
    let run = stepping::run(
        &mut pb,
        &mut |_, _, x, _| {
            state = x.to_vec();
            Ok(())
        },
        &mut |_, _| {},
    );
    assert!(run.failure.is_none(), "{:?}", run.failure);
    let at = |p: Vector3<f64>| point_values(&pb, &state, &(r * p)).unwrap();
    let top_centre = at(Vector3::new(0.5e-3, 0.5e-3, 2e-3 - 1e-9));
    let bottom_centre = at(Vector3::new(0.5e-3, 0.5e-3, 1e-9));
    ((r.inverse() * top_centre.u).z, bottom_centre.p)
}

#[test]
fn rotated_frictionless_column_matches_the_axis_aligned_one() {
    let identity = Rotation3::identity();
    let r = Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(1.0, 2.0, 0.5)), 0.6);
    let (u0, p0) = solve(&identity, false);
    let (u1, p1) = solve(&r, true);
    println!("axis-aligned: u {u0:.9e} m, p {p0:.4} Pa; rotated with penalties: u {u1:.9e} m, p {p1:.4} Pa");
    // The penalty leaves n·u ~ 1e-6 of the displacement scale: measured
    // 2.4e-6 in u and 4e-3 Pa in p. 1e-4 allows a different step sequence
    // in the rotated run; a missing or mis-oriented constraint lets the
    // column slide or locks it (errors of order 1).
    assert!(((u1 - u0) / u0).abs() < 1e-4, "u: {u0} vs {u1}");
    assert!(((p1 - p0) / 1e5).abs() < 1e-4, "p: {p0} vs {p1}");
    assert!(u0 < 0.0);
}
