//! A free sample held by a physical point and a physical curve (issue 9,
//! item 3): unconfined compression between frictionless, impermeable
//! platens, the sides free and drained. The platens hold only u_z, which
//! leaves x, y translations and the rotation about z free: the case says
//! so before any solve. Holding u_x = u_y = 0 at the corner "origin" and
//! u_y = 0 along the edge "bottom_x_edge" removes exactly those, without
//! stiffening the sample.

mod common;
use common::scratch_dir;

fn case(name: &str, hold: &str) -> common::CaseFile {
    let text = common::case_head_3d("meshes/held_column.msh", "darcy")
        + &format!(
            r#"
[conductivity]
law = "constant"
k0R = 1e-12

[geometry]

[load]
kind = "step"
traction = 0.0

[time]
t_end = 20.0
rtol = 1e-4

[curves.ramp]
kind = "ramp-hold"
t_ramp = 1.0

[[boundary]]
group = "bottom"
kind = "displacement"
components = ["z"]

[[boundary]]
group = "top"
kind = "displacement"
components = ["z"]
value = -1e-5
curve = "ramp"

[[boundary]]
group = "sides"
kind = "pressure"
{hold}"#
        );
    common::write_case(name, &text)
}

const HOLD: &str = r#"
[[boundary]]
group = "origin"
kind = "displacement"
components = ["x", "y"]

[[boundary]]
group = "bottom_x_edge"
kind = "displacement"
components = ["y"]
"#;

#[test]
fn platens_alone_leave_the_lateral_motions_free() {
    let path = case("unheld", "");
    let (code, err, _) = common::run_cli(&["check", path.to_str().unwrap()]);
    assert_eq!(code, Some(3), "{err}");
    for m in [
        "translation along x",
        "translation along y",
        "rotation about the z-axis",
    ] {
        assert!(err.contains(m), "{m}: {err}");
    }
}

#[test]
fn a_point_and_an_edge_hold_it_and_it_relaxes() {
    let path = case("held", HOLD);
    let out = scratch_dir("held-run");
    let (code, err, _) = common::run_case_file(&path, &out, &[]);
    assert_eq!(code, Some(0), "{err}");
    let (head, rows) = common::read_history(&out);
    let col = |n: &str| common::column(&head, n);
    let at = |t: f64| {
        rows.iter()
            .min_by(|a, b| (a[0] - t).abs().total_cmp(&(b[0] - t).abs()))
            .unwrap()
    };
    let (ramp_end, end) = (at(1.0), &rows[rows.len() - 1]);
    // Squeezed faster than it drains, the sample bulges (an undrained
    // mixture keeps its volume); drained, with ν = 0, it does not: the
    // bulge relaxes away (Armstrong, Lai & Mow's unconfined relaxation).
    let bulge = ramp_end[col("sides.u_n")];
    assert!(bulge > 1e-7, "sides.u_n at the ramp's end: {bulge:e} m");
    assert!(
        end[col("sides.u_n")].abs() < 0.05 * bulge,
        "at 20 s: {:e}",
        end[col("sides.u_n")]
    );
    // The holds carry no load: a point and an edge of a body free to slide.
    for c in ["origin.force_x", "origin.force_y", "bottom_x_edge.force_y"] {
        assert!(
            end[col(c)].abs() < 1e-6 * end[col("top.force_z")].abs(),
            "{c}"
        );
    }
}
