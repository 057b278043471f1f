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
fn a_displacement_driven_compaction_names_the_displacement_not_the_load() {
    // The user trial of 2026-12-20: the confined-relaxation sample
    // squeezed by 1.9 mm of its 2 mm (J = 0.05 < φsR = 0.2) stopped on a
    // compaction "under the load T = 0.0000e0 Pa", a load the case does
    // not have. The message names what drives it: the top's u_z.
    let out = scratch_dir("displacement-compaction-3d");
    let (code, err, _) = common::run_case_file(
        std::path::Path::new("cases/protocols/confined_relaxation.toml"),
        &out,
        &[
            "mesh.file=\"../../meshes/cylinder_coarse.msh\"",
            "boundary[3].value=-1.9e-3",
        ],
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("compaction at t = ") && err.contains("under u_z = -"),
        "{err}"
    );
    assert!(err.contains("m on \"top\""), "{err}");
    assert!(!err.contains("the load T"), "{err}");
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

#[test]
fn a_solid_that_loses_ellipticity_is_named_as_the_cause() {
    // The user trial of 2026-12-20: the confined cylinder with ν = 0.47
    // stopped at 7.3 s on "Newton did not converge", its residual at 1e-10
    // and its corrections not shrinking. Holmes–Mow with ν above 1/3 loses
    // strong ellipticity in compression (here below J = 0.934 in uniaxial
    // strain; the run fails at J = 0.846): `check` and `run` warn before,
    // and the failure names it.
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_biphasic"))
        .args([
            "check",
            "cases/paper/cylinder_confined.toml",
            "--set",
            "solid.nu=0.47",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(
        out.contains("loses strong ellipticity in uniaxial compression below J = 0.934"),
        "{out}"
    );
    let dir = scratch_dir("ellipticity-3d");
    let (code, err, _) = common::run_coarse_cylinder(
        &dir,
        &["solid.nu=0.47", "time.t_end=10.0", "output.times=[10.0]"],
    );
    assert_eq!(code, Some(1), "{err}");
    for needle in [
        "there the solid has lost strong ellipticity",
        "This is the material law, not the solver",
    ] {
        assert!(err.contains(needle), "no {needle:?} in: {err}");
    }
    // ν = 0.3 keeps it: no warning, and the same run completes.
    let (code, err, _) = common::run_coarse_cylinder(
        &dir,
        &["solid.nu=0.3", "time.t_end=10.0", "output.times=[10.0]"],
    );
    assert_eq!(code, Some(0), "{err}");
    assert!(!err.contains("ellipticity"), "{err}");
}

#[test]
fn an_output_time_far_before_the_first_step_is_reached() {
    // The user trial of 2026-12-20: output.times = [1e-11] on a 200 s case
    // stopped at t = 8e-6 s, where the error test wanted a step of 8e-7 s
    // and the smallest allowed was 1e-8 t_end = 2e-6 s. The smallest step
    // now follows t early on (stepper::min_step_at).
    let out = scratch_dir("early-output-3d");
    let (code, err, _) =
        common::run_coarse_cylinder(&out, &["time.t_end=1.0", "output.times=[1e-11, 1.0]"]);
    assert_eq!(code, Some(0), "{err}");
    let (head, rows) = common::read_history(&out);
    let t = common::column(&head, "t");
    assert!(rows.iter().any(|r| r[t] == 1e-11), "no row at 1e-11 s");
    assert_eq!(rows.last().unwrap()[t], 1.0);
}
