//! 3D ↔ 1D along the axis (MODEL §8): J and p on the cylinder's axis
//! against the 1D profiles at 10 s and 100 s, on the coarse and the medium
//! mesh, with the error falling.

mod common;
use biphasic::physics::postprocess::point_values;
use biphasic::physics::Problem3d;
use common::*;
use nalgebra::Vector3;

/// Largest errors on the axis: (p relative to the load, J relative) per output time.
fn axis_errors(mesh: &str) -> Vec<(f64, f64)> {
    let mesh_key = format!("\"../../meshes/{mesh}\"");
    let times = [10.0, 100.0];
    let mut pb = Problem3d::new(cylinder_setup(&[
        ("mesh.file", &mesh_key),
        ("output.times", "[10.0, 100.0]"),
    ]))
    .unwrap();
    let mut states: Vec<Vec<f64>> = Vec::new();
    let run = biphasic::physics::stepping::run(
        &mut pb,
        &mut |_, _, x, _| {
            states.push(x.to_vec());
            Ok(())
        },
        &mut |_, _| {},
    );
    assert!(run.failure.is_none());
    let col = run_ok(&paper_setup(&[
        ("output.times", "[10.0, 100.0]"),
        ("time.rtol", "1e-6"),
        ("discretisation.nodes", "641"),
    ]));
    let load = col.history.last().unwrap().load.abs();
    times
        .iter()
        .zip(&states)
        .map(|(&t, x)| {
            let prof = col
                .profiles
                .iter()
                .find(|p| (p.t - t).abs() < 1e-9)
                .unwrap();
            let z1 = &col.z;
            let interp = |v: &[f64], z: f64| {
                let i = z1.partition_point(|&zz| zz <= z).clamp(1, z1.len() - 1);
                let w = (z - z1[i - 1]) / (z1[i] - z1[i - 1]);
                v[i - 1] + w * (v[i] - v[i - 1])
            };
            let (mut ep, mut ej) = (0.0f64, 0.0f64);
            for k in 0..=20 {
                let z = 2e-3 * k as f64 / 20.0;
                let v = point_values(&pb, x, &Vector3::new(0.0, 0.0, z))
                    .unwrap_or_else(|| panic!("no element at z = {z}"));
                ep = ep.max((v.p - interp(&prof.p, z)).abs() / load);
                ej = ej.max((v.J - interp(&prof.J, z)).abs() / interp(&prof.J, z));
            }
            println!(
                "{mesh} t = {t:>5}: axis p error {:.3}% of the load, J error {:.3}%",
                100.0 * ep,
                100.0 * ej
            );
            (ep, ej)
        })
        .collect()
}

#[test]
fn axis_profiles_match_and_converge() {
    let coarse = axis_errors("cylinder_coarse.msh");
    let medium = axis_errors("cylinder_medium.msh");
    for (c, m) in coarse.iter().zip(&medium) {
        // Measured at 21 points on the axis: coarse p ≤ 1.6% of the load,
        // J ≤ 0.33%; medium p ≤ 0.5%, J ≤ 0.12%. The coarse bounds keep a
        // 2× margin; Darcy vs Forchheimer differ by 3% in J(0) at 100 s.
        assert!(c.0 < 0.03 && c.1 < 0.007, "coarse {c:?}");
        assert!(
            m.0 < c.0 && m.1 < c.1,
            "medium {m:?} is not below coarse {c:?}"
        );
    }
}
