//! The PETSc Krylov solver (`solver.linear = "petsc"`, cargo feature
//! `petsc`) gives the answer of faer's LU: both take the consistent
//! tangent, each linear solve is accepted only at a true relative
//! residual below its tolerance (Newton's forcing term, or 1e-6 with
//! `-eisenstat_walker 0`), and Newton stops at the same 1e-10 residual and
//! correction test.
//! Without the feature, "petsc" is a case error that says how to rebuild.

mod common;
use common::*;

#[cfg(feature = "petsc")]
#[test]
fn petsc_and_lu_give_the_same_solution() {
    let run = |linear: &str, options: Option<&str>| {
        let mut o = vec![
            ("solver.linear", linear.to_string()),
            ("time.t_end", "10".into()),
            ("output.times", "[10.0]".into()),
        ];
        if let Some(opts) = options {
            o.push(("solver.petsc_options", format!("\"{opts}\"")));
        }
        let o: Vec<(&str, &str)> = o.iter().map(|(k, v)| (*k, v.as_str())).collect();
        let mut pb = biphasic::physics::Problem3d::new(cylinder_setup(&o)).unwrap();
        let r = biphasic::physics::stepping::run(&mut pb, &mut |_, _, _, _| Ok(()), &mut |_, _| {});
        assert!(r.failure.is_none(), "{linear}: {:?}", r.failure);
        let row = at3(&r.history, 10.0).clone();
        (
            (row.top_displacement, row.top_outflow, row.p_bottom),
            r.stats,
            pb.linear_fallback,
        )
    };
    let (lu, lu_stats, _) = run("lu", None);
    let (petsc, stats, fallback) = run("petsc", None);
    let (fixed, fixed_stats, fixed_fallback) = run("petsc", Some("-eisenstat_walker 0"));
    println!(
        "LU {lu:?} {lu_stats:?}\nPETSc {petsc:?} {stats:?}\nfixed rtol {fixed:?} {fixed_stats:?}"
    );
    // The Krylov solver did the work: no fallback to LU, and iterations counted.
    assert!(fallback.is_none(), "fell back to LU: {fallback:?}");
    assert!(
        fixed_fallback.is_none(),
        "fell back to LU: {fixed_fallback:?}"
    );
    assert!(stats.krylov_iterations > 0);
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    for (name, v) in [("Eisenstat–Walker", petsc), ("fixed rtol 1e-8", fixed)] {
        // Measured at 10 s: the same 41 steps as LU; with the fixed rtol
        // 1e-8 the values within 1e-13 relative, with the forcing term
        // within 2e-8 (Newton stops on its 1e-10 residual and a correction
        // below 0.1 error weights, rtol = 1e-5, whichever solver gave the
        // corrections). 1e-5 leaves room for a step
        // sequence that differs by a rejection; a wrong solve (a lost
        // block, a bad scaling) is off by far more, or fails the residual
        // check and falls back.
        assert!(rel(v.0, lu.0) < 1e-5, "{name}: u_top {} vs {}", v.0, lu.0);
        assert!(rel(v.1, lu.1) < 1e-5, "{name}: outflow {} vs {}", v.1, lu.1);
        assert!(
            rel(v.2, lu.2) < 1e-5,
            "{name}: p_bottom {} vs {}",
            v.2,
            lu.2
        );
    }
    // The forcing term is what makes the iterative path pay: measured
    // 1,140 FGMRES iterations against 2,742 at the fixed 1e-8 (0.42×, for
    // 151 Newton iterations against 145). 0.6× at most leaves room for a
    // step sequence that differs by a rejection.
    assert!(
        5 * stats.krylov_iterations < 3 * fixed_stats.krylov_iterations,
        "FGMRES iterations: {} with the forcing term, {} without",
        stats.krylov_iterations,
        fixed_stats.krylov_iterations
    );
}

/// A Krylov solve that fails (here: one FGMRES iteration allowed) is an
/// error of the solver, and Newton goes on with faer's LU, saying why.
#[cfg(feature = "petsc")]
#[test]
fn a_failed_krylov_solve_falls_back_to_lu() {
    let setup = cylinder_setup(&[
        ("solver.linear", "petsc"),
        ("solver.petsc_options", "\"-ksp_max_it 1\""),
        ("time.t_end", "1"),
        ("output.times", "[1.0]"),
    ]);
    let mut pb = biphasic::physics::Problem3d::new(setup).unwrap();
    let r = biphasic::physics::stepping::run(&mut pb, &mut |_, _, _, _| Ok(()), &mut |_, _| {});
    assert!(r.failure.is_none(), "{:?}", r.failure);
    let why = pb.linear_fallback.expect("the fallback was taken");
    println!("fallback: {why}");
    assert!(why.contains("DIVERGED_ITS"), "{why}");
}

#[cfg(not(feature = "petsc"))]
#[test]
fn petsc_without_the_feature_is_a_case_error() {
    let msg = refusal(&[("solver.linear", "\"petsc\"")]);
    assert!(msg.contains("solver.linear"), "{msg}");
    assert!(msg.contains("--features petsc"), "{msg}");
}

/// `solver.petsc_options` with a direct solver would be silently ignored:
/// it is an error instead, in every build.
#[test]
fn petsc_options_without_petsc_is_a_case_error() {
    let msg = refusal(&[
        ("solver.linear", "\"lu\""),
        ("solver.petsc_options", "\"-ksp_rtol 1e-6\""),
    ]);
    assert!(msg.contains("solver.petsc_options"), "{msg}");
}

/// The error the shipped cylinder case gives with these overrides.
fn refusal(set: &[(&str, &str)]) -> String {
    let path = std::path::Path::new(CYLINDER_CASE);
    let case = biphasic::case::parse_case(
        &std::fs::read_to_string(path).unwrap(),
        path,
        &overrides(set),
    )
    .unwrap();
    case.setup_3d(path).err().expect("refused").to_string()
}
