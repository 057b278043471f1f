//! `check` validates everything `run` would (issue 8, item 2): keys that
//! only the other model reads are errors, a missing key says "missing",
//! and every boundary value, arrays included, is checked. Each of these was
//! accepted before, and the run then ignored part of the case or failed
//! later with the wrong cause.

mod common;
use biphasic::case::parse_case;
use biphasic::physics::problem::Boundary;
use common::{overrides, CYLINDER_CASE, PAPER_CASE};
use std::path::Path;

/// The validation error of a shipped case's text after `edit`, with
/// `--set` overrides; "" when it is valid.
fn error_of(case: &str, edit: impl Fn(String) -> String, o: &[(&str, &str)]) -> String {
    let text = edit(std::fs::read_to_string(case).unwrap());
    let path = Path::new(case);
    match parse_case(&text, path, &overrides(o)).and_then(|c| c.validate(path)) {
        Ok(()) => String::new(),
        Err(e) => e.to_string(),
    }
}

fn expect(msg: &str, key: &str, words: &str) {
    assert!(
        msg.contains(&format!("{key}: ")),
        "key {key:?} missing in {msg:?}"
    );
    assert!(msg.contains(words), "{words:?} missing in {msg:?}");
}

#[test]
fn keys_of_the_other_model_are_errors() {
    let same = |s: String| s;
    // 3D keys in a 1D case.
    let mesh = |s: String| s + "\n[mesh]\nfile = \"nowhere.msh\"\n";
    expect(
        &error_of(PAPER_CASE, mesh, &[]),
        "mesh.file",
        "is a 3D solver's key",
    );
    expect(
        &error_of(PAPER_CASE, same, &[("solver.max_newton", "0")]),
        "solver.max_newton",
        "is a 3D solver's key",
    );
    let boundary = |s: String| s + "\n[[boundary]]\ngroup = \"top\"\nkind = \"pressure\"\n";
    expect(
        &error_of(PAPER_CASE, boundary, &[]),
        "boundary",
        "is a 3D solver's key",
    );
    // 1D keys in a 3D case.
    expect(
        &error_of(CYLINDER_CASE, same, &[("geometry.L", "nan")]),
        "geometry.L",
        "is a 1D column's key",
    );
    expect(
        &error_of(CYLINDER_CASE, same, &[("discretisation.nodes", "81")]),
        "discretisation.nodes",
        "is a 1D column's key",
    );
    // A 3D case relabelled as 1D does not run with its mesh ignored.
    expect(
        &error_of(
            CYLINDER_CASE,
            same,
            &[("model.kind", "confined-1d"), ("geometry.L", "2e-3")],
        ),
        "mesh.file",
        "is a 3D solver's key",
    );
    // Both shipped cases are valid as they are.
    assert_eq!(error_of(PAPER_CASE, same, &[]), "");
    assert_eq!(error_of(CYLINDER_CASE, same, &[]), "");
}

#[test]
fn missing_keys_say_missing() {
    let no_ramp = |s: String| s.replace("t_ramp = 10.0", "");
    // It said "load.t_ramp: NaN is out of range".
    expect(
        &error_of(PAPER_CASE, no_ramp, &[]),
        "load.t_ramp",
        "missing",
    );
}

#[test]
fn boundary_arrays_are_checked() {
    let with_value = |v: &'static str| {
        move |s: String| {
            s.replace(
                "group = \"lateral\"\nkind = \"displacement\"\ncomponents = [\"x\", \"y\"]\n",
                &format!("group = \"lateral\"\nkind = \"displacement\"\ncomponents = [\"x\", \"y\"]\nvalue = {v}\n"),
            )
        }
    };
    // It ran and ended in "compaction … J = NaN".
    let e = error_of(CYLINDER_CASE, with_value("[nan, 0.0]"), &[]);
    assert!(
        e.contains("boundary[1].value") && e.contains("finite"),
        "{e}"
    );
    assert_eq!(error_of(CYLINDER_CASE, with_value("[0.0, 0.0]"), &[]), "");
}

#[test]
fn a_huge_traction_direction_is_still_a_direction() {
    // The norm of [1e300, 0, 1] overflowed and the unit vector came out
    // zero: no load was applied while the history said −4,996 Pa.
    let text = std::fs::read_to_string(CYLINDER_CASE).unwrap().replace(
        "kind = \"follower-pressure\"",
        "kind = \"traction\"\ndirection = [1e300, 0.0, 1.0]",
    );
    let path = Path::new(CYLINDER_CASE);
    let setup = parse_case(&text, path, &[])
        .unwrap()
        .setup_3d(path)
        .unwrap();
    let d = setup
        .boundaries
        .iter()
        .find_map(|b| match b {
            Boundary::Traction { direction, .. } => Some(*direction),
            _ => None,
        })
        .expect("a traction");
    assert!(
        (d.norm() - 1.0).abs() < 1e-12 && (d.x - 1.0).abs() < 1e-12,
        "{d:?}"
    );
}

#[test]
fn messages_a_person_can_act_on() {
    // Numbers in short form (1e300 was printed with its 301 digits).
    let e = error_of(PAPER_CASE, |s| s, &[("solid.Hm", "-1e300")]);
    assert!(e.contains("solid.Hm: -1e300 is out of range"), "{e}");
    // A huge value is cut (a 10 MB string made a 10 MB error line).
    let long = "x".repeat(100_000);
    let e = error_of(
        PAPER_CASE,
        |s| s.replace("beta = \"tek\"", &format!("beta = \"{long}\"")),
        &[],
    );
    assert!(
        e.len() < 600 && e.contains("100002 characters"),
        "{} chars: {}",
        e.len(),
        &e[..200.min(e.len())]
    );
    // A missing mesh names the case, the key and the absolute path tried.
    let e = error_of(
        CYLINDER_CASE,
        |s| s,
        &[("mesh.file", "\"../../meshes/nope.msh\"")],
    );
    assert!(
        e.contains("cylinder_confined.toml: mesh.file: \"../../meshes/nope.msh\": no such file"),
        "{e}"
    );
    assert!(e.contains("/cases/paper/../../meshes/nope.msh"), "{e}");
}

#[test]
fn displacement_control_is_the_columns_in_3d_a_boundary() {
    // [load] kind = "displacement" prescribes the 1D column's top; a 3D
    // case prescribes a displacement on a group, and the error says how.
    let load = |s: String| {
        s.replace(
            "kind = \"ramp-hold\"\ngamma = 0.2\nt_ramp = 10.0",
            "kind = \"displacement\"\ndisplacement = -2e-4\nt_ramp = 10.0",
        )
    };
    let e = error_of(CYLINDER_CASE, load, &[]);
    expect(
        &e,
        "load.kind",
        "is the 1D column's platen; in 3D prescribe it",
    );
    assert!(e.contains("[[boundary]] kind = \"displacement\""), "{e}");
    // A curve is a dimensionless factor, never a displacement.
    let curve = |s: String| s + "\n[curves.ramp]\nkind = \"displacement\"\n";
    expect(
        &error_of(CYLINDER_CASE, curve, &[]),
        "curves.ramp.kind",
        "a curve is a dimensionless factor",
    );
}

/// `[load]` is optional in 3D (the boundaries may load the sample by
/// themselves) and required in 1D, which says so.
#[test]
fn load_table_is_optional_in_3d_only() {
    let drop_load = |s: String| {
        let start = s.find("\n[load]").expect("a [load] table");
        let end = s[start + 1..]
            .find("\n[")
            .map_or(s.len(), |e| start + 1 + e);
        format!("{}{}", &s[..start], &s[end..])
    };
    expect(
        &error_of(PAPER_CASE, drop_load, &[]),
        "load",
        "missing: the 1D column needs a [load] table",
    );
    // The shipped cylinder's follower pressure follows [load]: without the
    // table it would silently be zero, so it is refused, naming the boundary.
    expect(
        &error_of(CYLINDER_CASE, drop_load, &[]),
        "boundary[3].value",
        "follows [load], and the case has no [load] table",
    );
    // The protocols have no [load] and are valid.
    for case in [
        "cases/protocols/unconfined_relaxation.toml",
        "cases/protocols/confined_relaxation.toml",
    ] {
        assert_eq!(error_of(case, |s| s, &[]), "", "{case}");
    }
}
