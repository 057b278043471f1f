//! The time integrator's error falls as the tolerance is tightened (space
//! fixed). rtol and atol are tightened together: with atol fixed at its
//! default 1e-8 it becomes the binding tolerance near rtol = 1e-6, and the
//! error stops falling (which is the tolerance doing its job).

mod common;
use common::*;

#[test]
fn error_falls_with_rtol() {
    let value = |rtol: &str| {
        let atol = format!("{:e}", rtol.parse::<f64>().unwrap() * 1e-3);
        let r = run_ok(&paper_setup(&[
            ("time.rtol", rtol),
            ("time.atol", &atol),
            ("discretisation.nodes", "81"),
        ]));
        at(&r.history, 10.0).top_displacement
    };
    let reference = value("1e-10");
    let errors: Vec<f64> = ["1e-4", "1e-6", "1e-8"]
        .iter()
        .map(|r| (value(r) - reference).abs())
        .collect();
    println!("errors of u_top(10 s) at rtol 1e-4, 1e-6, 1e-8: {errors:?}");
    // Third-order steps under a local error control: each 100× tighter
    // tolerance must cut the error by well over 10× (measured 8.6e-10,
    // 1.1e-11, 1.2e-13: 80× per step). Looser than 1e-4 the error stays
    // near 2e-9 (3e-5 of u): since the strain tolerance follows the load's
    // response, the ramp's start, which dominated it (4.2e-8 at 1e-2), is
    // resolved at any rtol.
    assert!(
        errors[1] < errors[0] / 10.0 && errors[2] < errors[1] / 10.0,
        "{errors:?}"
    );
    // And the loosest tolerance is still a usable answer (< 1 % of u).
    let loosest = (value("1e-2") - reference).abs();
    assert!(loosest < 1e-2 * reference.abs(), "{loosest:e}");
}
