//! The quasi-Newton variant (a symmetric tangent factored by LDLᵀ) and the
//! consistent tangent with LU converge to the same solution: the tangent
//! only changes the path, never the answer.

mod common;
use common::*;

#[test]
fn ldlt_and_lu_give_the_same_solution() {
    let row = |linear: &str, newton: &str| {
        let r = run_3d(cylinder_setup(&[
            ("solver.linear", linear),
            ("solver.newton", newton),
            ("time.t_end", "10"),
            ("output.times", "[10.0]"),
            ("conductivity.k1R", "2e-14"),
        ]));
        let row = at3(&r.history, 10.0).clone();
        (
            row.top_displacement,
            row.top_outflow,
            row.p_bottom,
            r.stats.steps,
        )
    };
    let lu = row("lu", "full");
    let ldlt = row("ldlt", "modified");
    println!("LU: {lu:?}\nLDLᵀ: {ldlt:?}");
    // Newton stops at a normalised residual of 1e-10 either way: measured
    // 2e-7 relative with the same 38 steps. 1e-4 allows the step sequence
    // to differ by a rejection; a wrong factorization is off by far more.
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    assert!(rel(ldlt.0, lu.0) < 1e-4 && rel(ldlt.1, lu.1) < 1e-4 && rel(ldlt.2, lu.2) < 1e-4);
}
