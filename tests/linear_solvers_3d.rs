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

/// LDLᵀ in single precision, refined in double against the same matrix
/// (what runs from 50k free unknowns), gives the double factor's solution.
/// Forced here on the coarse cylinder.
#[test]
fn single_precision_ldlt_gives_the_double_ones_solution() {
    let setup = || {
        cylinder_setup(&[
            ("solver.linear", "ldlt"),
            ("time.t_end", "10"),
            ("output.times", "[10.0]"),
        ])
    };
    let mut pb = biphasic::physics::Problem3d::new(setup()).unwrap();
    pb.linear.set_single_precision_from(0);
    let run = biphasic::physics::stepping::run(&mut pb, &mut |_, _, _, _| Ok(()), &mut |_, _| {});
    assert!(run.failure.is_none(), "{:?}", run.failure);
    assert_eq!(
        pb.linear.stats().precision,
        Some(biphasic::solver::sparse::Precision::Single),
        "the refinement should not have needed the double factor"
    );
    assert!(pb.linear_fallback.is_none(), "{:?}", pb.linear_fallback);
    let double = run_3d(setup());
    let (a, b) = (at3(&run.history, 10.0), at3(&double.history, 10.0));
    println!("single: {a:?}\ndouble: {b:?}");
    // Both take the same steps, and each single-precision solve is refined
    // to a relative residual below 1e-6, which Newton's kept tangent (it
    // leaves 1e-3–1e-2 of each correction) does not notice: measured
    // 3.9e-13 (u_top), 2.7e-13 (outflow), 3.5e-14 (p), the round-off of
    // Newton's stopping point (1e-10). 1e-8 leaves room for other
    // machines and meshes (the 93k cylinder: 1e-8 against a refinement
    // to 1e-10); a factor or refinement gone wrong is off by far more or
    // falls back to double (asserted above).
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    assert_eq!(run.stats.steps, double.stats.steps);
    assert!(rel(a.top_displacement, b.top_displacement) < 1e-8);
    assert!(rel(a.top_outflow, b.top_outflow) < 1e-8);
    assert!(rel(a.p_bottom, b.p_bottom) < 1e-8);
}
