//! Small-load 3D run vs the linear consolidation series (MODEL §8): the
//! coarse cylinder under a 100 Pa step with constant k0 and Darcy flow.

mod common;
use biphasic::analytical::LinearConsolidation;
use common::*;
use std::path::Path;

#[test]
fn cylinder_under_small_step_matches_series() {
    // The shipped 3D case with a step load instead of the ramp-hold one.
    let path = Path::new(CYLINDER_CASE);
    let text = std::fs::read_to_string(path).unwrap();
    let text = text.replace(
        "kind = \"ramp-hold\"\ngamma = 0.2\nt_ramp = 10.0",
        "kind = \"step\"\ntraction = -100.0",
    );
    assert!(
        text.contains("kind = \"step\""),
        "the case's [load] table changed; update this test"
    );
    let o = [
        ("model.flow", "darcy"),
        ("conductivity.law", "constant"),
        ("conductivity.m0", "0"),
        ("conductivity.m1", "0"),
        ("conductivity.k0R", "1e-14"),
        ("time.t_end", "60"),
        ("output.times", "[5.0, 20.0, 60.0]"),
        ("solver.dt_initial", "1e-3"),
    ];
    let setup = case_from(&text, path, &o).setup_3d(path).unwrap();
    let run = run_3d(setup);
    let s = LinearConsolidation {
        hm: 0.407e6,
        k0r: 1e-14,
        length: 2e-3,
    };
    let u_final = s.step_top_displacement(-100.0, 1e9);
    for &t in &[5.0, 20.0, 60.0] {
        let row = at3(&run.history, t);
        let (u, p) = (
            s.step_top_displacement(-100.0, t),
            s.step_bottom_pressure(-100.0, t),
        );
        let (eu, ep) = (
            (row.top_displacement - u) / u_final,
            (row.p_bottom - p) / 100.0,
        );
        println!("t = {t:>4}: u_top {:.5e} (series {u:.5e}, {:+.2}% of final), p(0) {:.3} (series {p:.3}, {:+.2}% of load)", row.top_displacement, 100.0 * eu, row.p_bottom, 100.0 * ep);
        // Measured on the coarse mesh: u within 0.2% of its final value; p(0)
        // within 2.2% of the load at 60 s (the bottom layers are the
        // coarsest). 3% bounds both and still fails on a wrong modulus or
        // conductivity (either shifts u by > 5% at 20 s).
        assert!(eu.abs() < 0.03 && ep.abs() < 0.03, "t = {t}");
    }
}
