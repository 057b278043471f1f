//! The 3D case is checked against its mesh before any solve (issue 9,
//! item 3): rigid-body motion left free by the displacement boundaries,
//! and a `load.gamma` whose π Rc² is not the loaded face's area.

mod common;
use common::scratch_dir;

/// The shipped cylinder case with its `[[boundary]]` tables replaced.
fn case_with(name: &str, boundaries: &str) -> common::CaseFile {
    let text = std::fs::read_to_string("cases/paper/cylinder_confined.toml").unwrap();
    let head = &text[..text.find("[[boundary]]").unwrap()];
    let mesh = std::fs::canonicalize("meshes/cylinder_graded.msh").unwrap();
    let head = head.replace(
        "file = \"../../meshes/cylinder_graded.msh\"",
        &format!("file = {:?}", mesh.to_str().unwrap()),
    );
    common::write_case(name, &format!("{head}{boundaries}"))
}

fn check(path: &std::path::Path, set: &[&str]) -> (Option<i32>, String) {
    let mut args = vec!["check", path.to_str().unwrap()];
    for s in set {
        args.extend(["--set", s]);
    }
    let (code, err, _) = common::run_cli(&args);
    (code, err)
}

const LOADED_TOP: &str = r#"
[[boundary]]
group = "top"
kind = "pressure"

[[boundary]]
group = "top"
kind = "follower-pressure"
"#;

#[test]
fn a_free_rigid_motion_is_named_before_the_solve() {
    // The lateral wall holds x and y (and so the rotation about z), but
    // nothing holds the sample along z: it failed in the linear solver
    // ("relative residual 5.81e5") with no word of the cause.
    let path = case_with("rigid-z", &format!(
        "[[boundary]]\ngroup = \"lateral\"\nkind = \"displacement\"\ncomponents = [\"x\", \"y\"]\n{LOADED_TOP}"
    ));
    let (code, err) = check(&path, &[]);
    assert_eq!(code, Some(3), "{err}");
    assert!(err.contains("boundary: the displacement boundaries leave rigid-body motion free (translation along z)"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");

    // With no displacement boundary at all, all six motions are named.
    let path = case_with("rigid-all", LOADED_TOP);
    let (_, err) = check(&path, &[]);
    for m in [
        "translation along x",
        "translation along y",
        "translation along z",
    ] {
        assert!(err.contains(m), "{m}: {err}");
    }
    assert_eq!(err.matches("rotation about the").count(), 3, "{err}");
}

#[test]
fn the_paper_load_must_fit_the_mesh() {
    // γ over π Rc² with Rc = 3 mm on the 2.5 mm cylinder: 31% less
    // traction than the user meant. Within 1% is accepted: the shipped
    // mesh's top is 0.08% under π (2.5 mm)².
    let (code, err) = check(
        std::path::Path::new("cases/paper/cylinder_confined.toml"),
        &["geometry.Rc=3e-3"],
    );
    assert_eq!(code, Some(3), "{err}");
    assert!(
        err.contains("load.gamma: 0.2 kg is spread over π Rc² = 28.2743 mm²"),
        "{err}"
    );
    assert!(err.contains("\"top\" has an area of 19.6"), "{err}");
    let (code, err) = check(
        std::path::Path::new("cases/paper/cylinder_confined.toml"),
        &["geometry.Rc=2.51e-3"],
    );
    assert_eq!(code, Some(0), "{err}");
}

#[test]
fn a_total_force_is_that_force_whatever_the_area() {
    // 1.5 N pressed down on the top, ramped over 10 s: the bottom's
    // reaction balances it at every step (no inertia; the frictionless
    // wall carries no z force), to the Newton tolerance (1e-4 here is
    // far above it and far below the 0.08% by which the top's area
    // differs from π Rc²).
    let path = case_with(
        "force-case",
        &(common::confined_boundaries("lateral")
            + r#"
[[boundary]]
group = "top"
kind = "force"
value = -1.5
direction = [0.0, 0.0, 1.0]
curve = "ramp"

[curves.ramp]
kind = "ramp-hold"
t_ramp = 10.0
"#),
    );
    let out = scratch_dir("force-3d");
    let (code, err, _) = common::run_case_file(&path, &out, &["time.t_end=12", "output.times=[]"]);
    assert_eq!(code, Some(0), "{err}");
    let (head, rows) = common::read_history(&out);
    let (t, rz) = (
        common::column(&head, "t"),
        common::column(&head, "bottom.force_z"),
    );
    let mut checked = 0;
    for v in &rows {
        let applied = 1.5 * (v[t] / 10.0).min(1.0);
        if applied > 0.1 {
            assert!(
                (v[rz] - applied).abs() < 1e-4 * applied,
                "t = {}: {} N",
                v[t],
                v[rz]
            );
            checked += 1;
        }
    }
    assert!(checked > 5);
}
