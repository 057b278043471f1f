//! Rigid platens (issue 9, item 4): a surface group that moves as one body
//! along an axis, driven by its displacement or its total force, bonded or
//! frictionless, porous or impermeable; and the checks that keep it
//! well-posed.

mod common;
use common::{case_head_3d, column, read_history, run_case_file, run_cli, scratch_dir, write_case};

/// Confined compression of the coarse cylinder, Darcy, the top loaded by
/// `top` (TOML of its boundary) over a 10 s ramp to 20 s.
fn confined(name: &str, top: &str) -> common::CaseFile {
    let text = case_head_3d("meshes/cylinder_coarse.msh", "darcy")
        + r#"
[conductivity]
law = "constant"
k0R = 1e-13

[geometry]

[load]
kind = "step"
traction = 0.0

[time]
t_end = 20.0
rtol = 1e-4

[solver]
dt_initial = 0.01

[output]
times = []

[curves.ramp]
kind = "ramp-hold"
t_ramp = 10.0

[[boundary]]
group = "bottom"
kind = "displacement"
components = ["x", "y", "z"]

[[boundary]]
group = "lateral"
kind = "displacement"
components = ["x", "y"]
"# + top;
    write_case(name, &text)
}

const FORCE: f64 = -1.962; // N: the paper's γ = 0.2 kg

/// The same force as a uniform traction on a drained top, and as a porous,
/// bonded platen: in confined compression the exact solution is uniform
/// across the section, so both must give the same top displacement and
/// outflow, and the platen's force column must be the force applied.
#[test]
fn force_driven_platen_matches_a_uniform_force() {
    let traction = confined(
        "platen-traction",
        &format!(
            r#"
[[boundary]]
group = "top"
kind = "pressure"

[[boundary]]
group = "top"
kind = "force"
value = {FORCE}
curve = "ramp"
"#
        ),
    );
    let platen = confined(
        "platen-force",
        &format!(
            r#"
[[boundary]]
group = "top"
kind = "platen"
axis = "z"
contact = "bonded"
drained = true
force = {FORCE}
curve = "ramp"
"#
        ),
    );
    let mut runs = Vec::new();
    for (name, case) in [("traction", &traction), ("platen", &platen)] {
        let out = scratch_dir(&format!("platen-run-{name}"));
        let (code, err, _) = run_case_file(case, &out, &[]);
        assert_eq!(code, Some(0), "{name}: {err}");
        runs.push(read_history(&out));
    }
    let ((ha, ra), (hb, rb)) = (&runs[0], &runs[1]);
    let last = |h: &[String], r: &[Vec<f64>], c: &str| r.last().unwrap()[column(h, c)];
    for c in ["top.u_z", "top.outflow", "top.force_z", "bottom.force_z"] {
        let (a, b) = (last(ha, ra, c), last(hb, rb, c));
        println!("{c}: traction {a:.6e}, platen {b:.6e}");
        // The two differ only in how the top's nodes may move across the
        // face (together, or each on its own under a uniform traction): on
        // the coarse mesh the traction run's top stays flat to ~1e-4.
        assert!((a - b).abs() <= 2e-3 * a.abs(), "{c}: {a:e} against {b:e}");
    }
    // The force column is the applied force; the bottom carries it.
    assert!((last(hb, rb, "top.force_z") - FORCE).abs() < 1e-9);
    assert!((last(hb, rb, "bottom.force_z") + FORCE).abs() < 1e-3 * FORCE.abs());
}

/// A displacement-driven platen is a held face: its force column is the
/// reaction, which the bottom balances.
#[test]
fn displacement_driven_platen_reports_its_reaction() {
    let case = confined(
        "platen-displacement",
        r#"
[[boundary]]
group = "top"
kind = "platen"
axis = "z"
drained = true
displacement = -2e-5
curve = "ramp"
"#,
    );
    let out = scratch_dir("platen-displacement-run");
    let (code, err, _) = run_case_file(&case, &out, &[]);
    assert_eq!(code, Some(0), "{err}");
    let (h, rows) = read_history(&out);
    let (t, uz, top, bottom) = (
        column(&h, "t"),
        column(&h, "top.u_z"),
        column(&h, "top.force_z"),
        column(&h, "bottom.force_z"),
    );
    for r in rows.iter().filter(|r| r[t] > 0.0) {
        let expected = -2e-5 * (r[t] / 10.0).min(1.0);
        assert!(
            (r[uz] - expected).abs() < 1e-12,
            "u_z {} at {}",
            r[uz],
            r[t]
        );
        assert!(r[top] < 0.0, "the platen pushes down");
        // The reaction balance holds to the Newton tolerance (1e-10 of Hm L²).
        assert!(
            (r[top] + r[bottom]).abs() < 1e-6 * r[top].abs().max(1e-3),
            "{r:?}"
        );
    }
}

/// Wrong platen input gets an error naming the key.
#[test]
fn platen_input_errors_name_the_key() {
    let cases = [
        (
            "no axis",
            "kind = \"platen\"\nforce = -1.0",
            "boundary[2].axis: missing",
        ),
        (
            "both",
            "kind = \"platen\"\naxis = \"z\"\nforce = -1.0\ndisplacement = -1e-5",
            "boundary[2].force: a platen is driven by its displacement or by its force",
        ),
        (
            "neither",
            "kind = \"platen\"\naxis = \"z\"",
            "boundary[2].displacement: missing",
        ),
        (
            "bad axis",
            "kind = \"platen\"\naxis = \"w\"\nforce = -1.0",
            "boundary[2].axis: \"w\"",
        ),
        (
            "platen key elsewhere",
            "kind = \"pressure\"\ndrained = true",
            "boundary[2].drained: only a platen has it",
        ),
    ];
    for (name, body, expected) in cases {
        let path = confined(
            &format!("platen-error-{}", name.replace(' ', "-")),
            &format!("\n[[boundary]]\ngroup = \"top\"\n{body}\n"),
        );
        let (code, err, _) = run_cli(&["check", path.to_str().unwrap()]);
        assert_eq!(code, Some(3), "{name}: {err}");
        assert!(err.contains(expected), "{name}: {err}");
    }
    // A force-driven platen whose nodes another condition holds along its
    // axis is both driven and pinned: refused, naming both boundaries.
    let pinned = confined(
        "platen-pinned",
        &format!(
            "\n[[boundary]]\ngroup = \"top\"\nkind = \"platen\"\naxis = \"x\"\nforce = {FORCE}\n"
        ),
    );
    let (code, err, _) = run_cli(&["check", pinned.to_str().unwrap()]);
    assert_eq!(code, Some(3), "{err}");
    assert!(
        err.contains("boundary[2]") && err.contains("boundary[1]") && err.contains("along x"),
        "{err}"
    );
}
