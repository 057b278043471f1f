//! The PETSc Krylov solver (`solver.linear = "petsc"`, cargo feature
//! `petsc`) gives the answer of faer's LU: both take the consistent
//! tangent, and each linear solve is accepted only at a true relative
//! residual below 1e-6, so Newton stops at the same 1e-10 residual.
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
    println!("LU {lu:?} {lu_stats:?}\nPETSc {petsc:?} {stats:?}");
    // The Krylov solver did the work: no fallback to LU, and iterations counted.
    assert!(fallback.is_none(), "fell back to LU: {fallback:?}");
    assert!(stats.krylov_iterations > 0);
    // Measured: the same 41 steps and 145 Newton iterations (3,863 FGMRES
    // iterations), values within 3e-13 relative. 1e-5 leaves room for a step sequence that
    // differs by a rejection; a wrong solve (a lost block, a bad scaling)
    // is off by far more, or fails the residual check and falls back.
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    assert!(rel(petsc.0, lu.0) < 1e-5, "u_top {} vs {}", petsc.0, lu.0);
    assert!(rel(petsc.1, lu.1) < 1e-5, "outflow {} vs {}", petsc.1, lu.1);
    assert!(
        rel(petsc.2, lu.2) < 1e-5,
        "p_bottom {} vs {}",
        petsc.2,
        lu.2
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
    let path = std::path::Path::new(CYLINDER_CASE);
    let case = biphasic::case::parse_case(
        &std::fs::read_to_string(path).unwrap(),
        path,
        &overrides(&[("solver.linear", "\"petsc\"")]),
    )
    .unwrap();
    let msg = case.setup_3d(path).err().expect("refused").to_string();
    assert!(msg.contains("solver.linear"), "{msg}");
    assert!(msg.contains("--features petsc"), "{msg}");
}

/// `solver.petsc_options` with a direct solver would be silently ignored:
/// it is an error instead, in every build.
#[test]
fn petsc_options_without_petsc_is_a_case_error() {
    let path = std::path::Path::new(CYLINDER_CASE);
    let case = biphasic::case::parse_case(
        &std::fs::read_to_string(path).unwrap(),
        path,
        &overrides(&[
            ("solver.linear", "\"lu\""),
            ("solver.petsc_options", "\"-ksp_rtol 1e-6\""),
        ]),
    )
    .unwrap();
    let msg = case.setup_3d(path).err().expect("refused").to_string();
    assert!(msg.contains("solver.petsc_options"), "{msg}");
}
