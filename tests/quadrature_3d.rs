//! The quadrature degree is enough: the coarse cylinder under the paper's
//! load gives the same answer with the 14-point degree-5 rule as with a
//! 125-point degree-7 rule, far below its discretisation error (~1%).

mod common;
use common::*;

#[test]
fn degree_five_is_converged() {
    let row = |degree: &str| {
        let r = run_3d(cylinder_setup(&[
            ("solver.quadrature_degree", degree),
            ("time.t_end", "10"),
            ("output.times", "[5.0, 10.0]"),
        ]));
        [5.0, 10.0].map(|t| {
            let h = at3(&r.history, t);
            (h.top_displacement, h.top_outflow, h.p_bottom, h.j_bottom)
        })
    };
    let (d5, d7) = (row("5"), row("7"));
    for (a, b) in d5.iter().zip(&d7) {
        let rel = [
            (a.0 - b.0) / b.0,
            (a.1 - b.1) / b.1,
            (a.2 - b.2) / 1e5,
            (a.3 - b.3) / b.3,
        ];
        println!(
            "degree 5 vs 7: u_top {:.1e}, outflow {:.1e}, p(0) {:.1e} of the load, J(0) {:.1e}",
            rel[0], rel[1], rel[2], rel[3]
        );
        // Measured ~1e-9: the degree-5 rule is converged far below the
        // 3D-vs-1D discretisation error on this mesh (~1e-2). 1e-6 leaves
        // room for the two runs to take different steps.
        assert!(rel.iter().all(|v| v.abs() < 1e-6), "{rel:?}");
    }
}
