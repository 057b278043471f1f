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

/// When LDLᵀ fails, the run goes on with LU of the consistent tangent and
/// says so (`Problem3d::linear_fallback`, the summary's
/// `linear_fallback`). Here the failure is provoked: every expected pivot
/// sign set to + makes the factorization regularise the pressure pivots
/// into nonsense, the iterative refinement in `solve` sees the inaccurate
/// solve, and the fallback must take over without a rejected answer.
#[test]
fn a_failed_ldlt_falls_back_to_lu() {
    let setup = |linear: &str| {
        cylinder_setup(&[
            ("solver.linear", linear),
            ("time.t_end", "10"),
            ("output.times", "[10.0]"),
        ])
    };
    let mut pb = biphasic::physics::Problem3d::new(setup("ldlt")).unwrap();
    pb.linear = biphasic::solver::linear::faer(
        biphasic::solver::sparse::LinearKind::Ldlt,
        vec![1; pb.n_free],
        Vec::new(),
    );
    let run = biphasic::physics::stepping::run(&mut pb, &mut |_, _, _, _| Ok(()), &mut |_, _| {});
    assert!(run.failure.is_none(), "{:?}", run.failure);
    let why = pb
        .linear_fallback
        .as_deref()
        .expect("the fallback was taken");
    println!("fallback: {why}");
    let lu = run_3d(setup("lu"));
    let (a, b) = (at3(&run.history, 10.0), at3(&lu.history, 10.0));
    // The same tolerance as above: both end on LU's Newton at 1e-10.
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    assert!(rel(a.top_displacement, b.top_displacement) < 1e-4);
    assert!(rel(a.p_bottom, b.p_bottom) < 1e-4);
}
