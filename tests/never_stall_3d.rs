//! Issue 7, item 5 (3D): every run ends. An overload that compacts the
//! solid ends with exit 1, valid files, and a message that names the
//! physical cause (element, position, J, t, load), never a linear-solver
//! internal; a step cap below the smallest step is refused at validation.

mod common;
use common::run_cli as run;
use common::scratch_dir;

#[test]
fn overload_ends_with_a_compaction_named_by_element_position_and_load() {
    // γ = 1000 kg is 5·10⁸ Pa, 1200 Hm: the run that ended on
    // "numeric LDLᵀ: ZeroPivot { index: 1817 }". The coarse mesh keeps the
    // test short; the failure is the same on every mesh.
    let out = scratch_dir("overload-3d");
    let (code, err, seconds) = common::run_coarse_cylinder(&out, &["load.gamma=1000.0"]);
    assert_eq!(code, Some(1), "{err}");
    for needle in [
        "compaction at t = ",
        "element ",
        "(x, y, z) = (",
        "J = ",
        "under the load T = ",
    ] {
        assert!(err.contains(needle), "no {needle:?} in: {err}");
    }
    for internal in ["ZeroPivot", "LDL", "pivot", "inaccurate solve"] {
        assert!(!err.contains(internal), "a linear-solver internal: {err}");
    }
    // Measured: ~2 s. The bound is what "never stalls" means here: a stalled
    // run took > 600 s before issue 7.
    assert!(seconds < 60.0, "took {seconds:.0} s");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "failed");
    assert!(summary["error"].as_str().unwrap().contains("compaction"));
    let history = std::fs::read_to_string(out.join("history.csv")).unwrap();
    assert!(history.lines().count() >= 2, "history has the rows reached");
    assert!(history
        .lines()
        .all(|l| !l.contains("NaN") && !l.contains("inf")));
}

#[test]
fn a_step_cap_below_the_smallest_step_is_refused() {
    for (key, value) in [("solver.dt_max", "1e-9"), ("solver.dt_initial", "1e-300")] {
        let out = scratch_dir("dt-below-min-3d");
        let (code, err, seconds) = run(&[
            "run",
            "cases/paper/cylinder_confined.toml",
            "--out",
            out.to_str().unwrap(),
            "--set",
            &format!("{key}={value}"),
        ]);
        assert_eq!(code, Some(3), "{key}: {err}");
        assert!(
            err.contains(key) && err.contains("below the smallest step"),
            "{err}"
        );
        assert!(seconds < 10.0, "validation, not a run: {seconds:.1} s");
    }
}
