//! In confined compression the solution is uniaxial, where only Hm and b
//! enter the Holmes–Mow law (MODEL §2), so Poisson's ratio must not matter.

mod common;
use common::*;

#[test]
fn result_does_not_depend_on_nu() {
    let u = |nu: &str| {
        let r = run_3d(cylinder_setup(&[
            ("solid.nu", nu),
            ("time.t_end", "10"),
            ("output.times", "[10.0]"),
        ]));
        let row = at3(&r.history, 10.0).clone();
        (row.top_displacement, row.top_outflow)
    };
    let (a, b) = (u("0.0"), u("0.3"));
    let du = (a.0 - b.0).abs() / a.0.abs();
    let dq = (a.1 - b.1).abs() / a.1.abs();
    println!(
        "nu 0 vs 0.3: u_top {:.6e} vs {:.6e} ({du:.1e}), outflow ({dq:.1e})",
        a.0, b.0
    );
    // The continuum solution is exactly independent of nu; the discrete
    // one only through tiny lateral displacements inside the mesh (the
    // uniaxial u_z(z) is not exactly in the P2 space on tets): measured
    // ~1e-5. The Darcy/Forchheimer difference is 25%.
    assert!(du < 1e-3 && dq < 1e-3);
}
