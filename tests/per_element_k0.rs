//! A per-element k0R (MODEL §4: "a constant, a depth profile along a
//! given axis, or a per-element value"): `conductivity.k0R = { file =
//! "…" }`, one value per gmsh tetrahedron tag.

mod common;
use common::scratch_dir;

const MESH: &str = "meshes/bilayer_column.msh";

/// The bilayer column (cartilage on bone) with the two layers' k0R given
/// by `cartilage` and `bone` (their own conductivity tables) or, when
/// `file` is given, by the per-element file for both.
fn case(name: &str, file: Option<&str>) -> common::CaseFile {
    let k0 = match file {
        Some(f) => format!("{{ file = {f:?} }}"),
        None => "1e-13".to_string(),
    };
    let own = |k: &str| match file {
        Some(_) => String::new(),
        None => format!(
            "conductivity = {{ law = \"holmes-mow\", k0R = {k}, m0 = 0.0848, m1 = 4.638 }}\n"
        ),
    };
    let text = common::case_head_3d(MESH, "darcy")
        + &format!(
            r#"
[conductivity]
law = "holmes-mow"
k0R = {k0}
m0 = 0.0848
m1 = 4.638

[load]
kind = "ramp-hold"
traction = -1e5
t_ramp = 1.0

[time]
t_end = 20.0
rtol = 1e-4

[output]
times = [1.0, 20.0]
{boundaries}
[[boundary]]
group = "top"
kind = "follower-pressure"

[[region]]
group = "cartilage"
{cartilage}
[[region]]
group = "bone"
solid = {{ law = "holmes-mow", Hm = 0.4e9, b = 1.105, nu = 0.0 }}
{bone}"#,
            boundaries = common::confined_boundaries("sides"),
            cartilage = own("1e-12"),
            bone = own("1e-15"),
        );
    common::write_case(name, &text)
}

/// The file's rows for the bilayer mesh: 1e-12 in the cartilage, 1e-15 in
/// the bone, by the tetrahedra's gmsh tags.
fn layer_values() -> String {
    let mesh = biphasic::mesh::read(std::path::Path::new(MESH)).unwrap();
    let cartilage = mesh.group("cartilage", 3).unwrap();
    let mut text = String::from("# k0R of each tetrahedron\nelement,k0R\n");
    for (e, &tag) in mesh.tet_ids.iter().enumerate() {
        let k = if mesh.tet_group[e] == cartilage {
            1e-12
        } else {
            1e-15
        };
        text += &format!("{tag}, {k:e}\n");
    }
    text
}

#[test]
fn per_element_values_give_the_run_of_the_same_values_by_region() {
    // Both runs evaluate the same k0R at the same points, so their
    // histories agree to round-off (the file's values are read exactly:
    // 1e-12 prints and parses back to the same double). Measured:
    // identical; 1e-12 relative allows another order of additions.
    let by_region = case("k0-by-region", None);
    let by_element = case("k0-by-element", Some("k0r.csv"));
    std::fs::write(by_element.with_file_name("k0r.csv"), layer_values()).unwrap();
    let mut histories = Vec::new();
    for (path, name) in [(&by_region, "region"), (&by_element, "element")] {
        let out = scratch_dir(&format!("k0-run-{name}"));
        let (code, err, _) = common::run_case_file(path, &out, &[]);
        assert_eq!(code, Some(0), "{name}: {err}");
        histories.push(common::read_history(&out));
    }
    let (head, a) = &histories[0];
    let (_, b) = &histories[1];
    assert_eq!(a.len(), b.len(), "the same steps");
    for name in ["top_displacement", "top_outflow", "p_bottom"] {
        let c = common::column(head, name);
        for (ra, rb) in a.iter().zip(b) {
            let scale = a.iter().map(|r| r[c].abs()).fold(0.0, f64::max);
            assert!(
                (ra[c] - rb[c]).abs() <= 1e-12 * scale,
                "{name} at t = {}: {} against {}",
                ra[0],
                ra[c],
                rb[c]
            );
        }
    }
    // The bone's k0R is 1000× smaller: a single value would drain the
    // column differently (the check that the file's values are used).
    let out = scratch_dir("k0-run-uniform");
    let uniform = case("k0-uniform", Some("k0r.csv"));
    std::fs::write(
        uniform.with_file_name("k0r.csv"),
        layer_values().replace("1e-15", "1e-12"),
    )
    .unwrap();
    let (code, err, _) = common::run_case_file(&uniform, &out, &[]);
    assert_eq!(code, Some(0), "{err}");
    let (_, u) = common::read_history(&out);
    let c = common::column(head, "p_bottom");
    let i = a.iter().position(|r| r[0] == 1.0).expect("a row at 1 s");
    let j = u.iter().position(|r| r[0] == 1.0).expect("a row at 1 s");
    assert!(
        (u[j][c] - a[i][c]).abs() > 0.01 * a[i][c].abs(),
        "p(0, 1 s): {} with the bone's k0R, {} without",
        a[i][c],
        u[j][c]
    );
}

#[test]
fn a_bad_per_element_file_is_named_with_its_line() {
    let rows = layer_values();
    let mut lines: Vec<&str> = rows.lines().collect();
    let first_tag = lines[2].split(',').next().unwrap().to_string();
    let cases: Vec<(String, &str)> = vec![
        (
            rows.replacen(", 1e-12\n", ", -1e-12\n", 1),
            "must be a number > 0",
        ),
        (rows.replacen(", 1e-12\n", ", 1e-12, 3\n", 1), "3 fields in"),
        (
            format!("{rows}999999, 1e-13\n"),
            "element 999999 is not a tetrahedron of the mesh",
        ),
        (format!("{rows}{first_tag}, 1e-13\n"), "has a value already"),
        (
            {
                lines.remove(2);
                lines.join("\n")
            },
            "has no value (element ",
        ),
        (
            rows.replacen(&format!("{first_tag},"), "x7,", 1),
            "is not a whole number",
        ),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let c = case(&format!("k0-bad-{i}"), Some("k0r.csv"));
        std::fs::write(c.with_file_name("k0r.csv"), text).unwrap();
        let (code, err, _) = common::run_cli(&["check", c.to_str().unwrap()]);
        assert_eq!(code, Some(3), "{needle}: {err}");
        assert!(
            err.contains(needle)
                && err.contains("conductivity.k0R.file")
                && err.contains("k0r.csv"),
            "{needle}: {err}"
        );
        if !needle.contains("no value") {
            assert!(err.contains(", line "), "{needle}: {err}");
        }
    }
    // No file, and a per-element k0R in 1D.
    let c = case("k0-missing", Some("nowhere.csv"));
    let (code, err, _) = common::run_cli(&["check", c.to_str().unwrap()]);
    assert_eq!(code, Some(3));
    assert!(err.contains("nowhere.csv: no such file"), "{err}");
    let (code, err, _) = common::run_cli(&[
        "check",
        "cases/paper/confined_1d.toml",
        "--set",
        "conductivity.k0R={file=\"k.csv\"}",
    ]);
    assert_eq!(code, Some(3));
    assert!(err.contains("a per-element k0R needs a 3D mesh"), "{err}");
    // `check` shows it.
    let c = case("k0-check", Some("k0r.csv"));
    std::fs::write(c.with_file_name("k0r.csv"), layer_values()).unwrap();
    let (_, out) = common::check_cli(&[c.to_str().unwrap()]);
    // (each region's own elements: the file covers both)
    assert!(
        out.contains("k0R per element from")
            && out.contains("(574 elements), from 1e-12 to 1e-12")
            && out.contains("(242 elements), from 1e-15 to 1e-15"),
        "{out}"
    );
}
