//! `biphasic check` speaks the user's language (issue 9, item 8): names,
//! units and groups by name, no Rust debug values, and a warning for the
//! magnitudes that usually mean a unit mistake.
mod common;

fn check(args: &[&str]) -> (Option<i32>, String) {
    common::check_cli(args)
}

/// What `{:?}` of the resolved types used to print.
fn no_debug_values(out: &str) {
    for debug in [
        "RampHold {",
        "Power {",
        "Constant(",
        "Some(",
        "Displacement {",
        "group: ",
    ] {
        assert!(!out.contains(debug), "{debug} in:\n{out}");
    }
}

#[test]
fn the_3d_case_by_name_and_unit() {
    let (code, out) = check(&["cases/paper/cylinder_confined.toml"]);
    assert_eq!(code, Some(0), "{out}");
    no_debug_values(&out);
    for line in [
        "valid, 3D Darcy–Forchheimer case",
        "\"bottom\": u_x = 0, u_y = 0, u_z = 0",
        "\"lateral\": u_x = 0, u_y = 0",
        "\"top\": drained, p = 0",
        "\"top\": surface, 14 faces, 19.62 mm²",
        "Hm = 407 kPa, ν = 0, b = 1.105",
        "β law \"tek\" (Tek et al.)",
        "ramped to -99.92 kPa (γ = 0.2 kg: 1.962 N over π Rc² = 19.63 mm²) over 10 s",
        "warnings       none",
        "element data   kept between assemblies (0.02 GB; solver.keep_element_data)",
    ] {
        assert!(out.contains(line), "{line:?} not in:\n{out}");
    }
    let (code, out) = check(&[
        "cases/paper/cylinder_confined.toml",
        "--set",
        "solver.keep_element_data=false",
    ]);
    assert_eq!(code, Some(0), "{out}");
    assert!(
        out.contains("worked out at each assembly (0.02 GB if kept"),
        "{out}"
    );
}

#[test]
fn the_1d_case_by_name_and_unit() {
    let (code, out) = check(&["cases/paper/confined_1d.toml"]);
    assert_eq!(code, Some(0), "{out}");
    no_debug_values(&out);
    for line in [
        "valid, 1D confined compression, Darcy–Forchheimer",
        "height L = 2 mm",
        "161 nodes, grading 1000 (top cell 20.51 nm, largest 20.51 µm)",
        "J = 0.801209",
    ] {
        assert!(out.contains(line), "{line:?} not in:\n{out}");
    }
}

#[test]
fn unit_mistakes_are_warned_with_the_fix() {
    // k0R in mm⁴/(N·s), Hm in MPa, L in mm: each valid, each a slip.
    let (code, out) = check(&[
        "cases/paper/confined_1d.toml",
        "--set",
        "conductivity.k0R=1e-3",
        "--set",
        "solid.Hm=0.407",
        "--set",
        "geometry.L=2",
    ]);
    assert_eq!(code, Some(0), "{out}");
    assert!(
        out.contains("geometry.L is 2 m: larger than 20 cm, more than any cartilage sample or joint. Lengths are in m"),
        "{out}"
    );
    assert!(
        out.contains("conductivity.k0R: 1e-3 m⁴/(N·s) is outside 1e-20…1e-8"),
        "{out}"
    );
    assert!(
        out.contains("solid.Hm: 407 mPa is outside 1 kPa…1 GPa"),
        "{out}"
    );
    // Hm = 0.407 Pa cannot carry the load either: the fourth warning.
    assert!(
        out.contains("load: the drained column cannot carry the traction at t_end"),
        "{out}"
    );
    assert_eq!(out.matches("warning ").count(), 4, "{out}");
}

#[test]
fn a_load_the_drained_column_cannot_carry_is_warned() {
    // The user trial of 2026-12-20: γ = 200 kg (-99.9 MPa) said "warnings
    // none", and the run stopped on a compaction at 1.19 s. The drained
    // column carries at most Psc(φsR) = -11.85 MPa ([45], b = 1.105).
    let (code, out) = check(&["cases/paper/confined_1d.toml", "--set", "load.gamma=200.0"]);
    assert_eq!(code, Some(0), "{out}");
    assert!(
        out.contains("cannot carry the traction at t_end (-99.92 MPa)")
            && out.contains("The most a drained column carries is -11.85 MPa"),
        "{out}"
    );
    // The shipped load (0.2 kg) is carried: no such warning.
    let (_, out) = check(&["cases/paper/confined_1d.toml"]);
    assert!(!out.contains("cannot carry"), "{out}");
    // φsR is printed with all its digits (0.99999 was shown as 1).
    let (_, out) = check(&[
        "cases/paper/confined_1d.toml",
        "--set",
        "mixture.phi_sR=0.99999",
    ]);
    assert!(out.contains("φsR = 0.99999"), "{out}");
}

#[test]
fn a_steep_law_is_warned_and_its_failure_is_no_compaction() {
    // b = 500: the drained modulus grows 739,186× from J = 1 to 0.9 ([45]).
    // The user trial's run stopped at t = 0 on "compaction … J = -157.76",
    // a Newton iterate, with "reduce the load" as the advice.
    let (code, out) = check(&["cases/paper/confined_1d.toml", "--set", "solid.b=500"]);
    assert_eq!(code, Some(0), "{out}");
    assert!(
        out.contains("solid.b: 500 makes the drained modulus grow 739186× between J = 1 and 0.9"),
        "{out}"
    );
    let dir = std::env::temp_dir().join(format!("biphasic-test-{}-steep", std::process::id()));
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_biphasic"))
        .args([
            "run",
            "cases/paper/confined_1d.toml",
            "-q",
            "--set",
            "solid.b=500",
            "--out",
        ])
        .arg(&dir)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("Newton's iterates inverted the column") && !err.contains("compaction at"),
        "{err}"
    );
}

#[test]
fn a_load_no_boundary_applies_is_warned() {
    // The user trial of 2026-12-20 deleted the follower-pressure boundary:
    // check described the ramp as the load, and the run's forces were 0.
    // A value on that boundary has the same effect: [load] is left unused.
    let (code, out) = check(&[
        "cases/paper/cylinder_confined.toml",
        "--set",
        "boundary[3].value=0.0",
    ]);
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains("load: no boundary applies it"), "{out}");
    let (_, out) = check(&["cases/paper/cylinder_confined.toml"]);
    assert!(!out.contains("no boundary applies it"), "{out}");
    // A curve no boundary names scales nothing.
    let (_, out) = check(&[
        "cases/protocols/unconfined_creep.toml",
        "--set",
        "curves.spare={ kind = \"ramp-hold\", t_ramp = 1.0 }",
    ]);
    assert!(
        out.contains("curves.spare: no [[boundary]] names it"),
        "{out}"
    );
    assert!(!out.contains("curves.ramp:"), "{out}");
}

#[test]
fn a_3d_depth_profile_outside_the_mesh_is_warned() {
    // The user trial of 2026-12-20: depths typed in mm (z = [0, 2] on a
    // 2 mm sample) ran with k0 ≈ 1e-15 everywhere and no word; 1D refuses
    // the same profile.
    let profile = |z: &str| {
        format!("conductivity.k0R={{ profile = \"exponential\", axis = \"z\", z = {z}, values = [1e-15, 1e-13] }}")
    };
    let (code, out) = check(&[
        "cases/paper/cylinder_confined.toml",
        "--set",
        &profile("[0.0, 2.0]"),
    ]);
    assert_eq!(code, Some(0), "{out}");
    assert!(
        out.contains("the profile's z from 0 to 2 m is not within the mesh's z from 0 to 0.002 m"),
        "{out}"
    );
    let (_, out) = check(&[
        "cases/paper/cylinder_confined.toml",
        "--set",
        &profile("[0.0, 2e-3]"),
    ]);
    assert!(!out.contains("is not within the mesh"), "{out}");
    // The default mesh resolves the 100× profile (below 1.22× per
    // element); the coarse one (5.4×) had J(0) = 1.012 under compression.
    assert!(!out.contains("within one element"), "{out}");
    let (_, out) = check(&[
        "cases/paper/cylinder_confined.toml",
        "--set",
        &profile("[0.0, 2e-3]"),
        "--set",
        "mesh.file=\"../../meshes/cylinder_coarse.msh\"",
    ]);
    assert!(
        out.contains("the profile changes k0R up to 5.381× within one element"),
        "{out}"
    );
}

#[test]
fn a_displacement_that_compacts_the_sample_is_warned() {
    // The user trial of 2026-12-20: 1.9 m (meant as mm) on the 2 mm
    // confined-relaxation sample said "warnings none" and the run stopped
    // on a compaction "under the load T = 0".
    let case = "cases/protocols/confined_relaxation.toml";
    let (code, out) = check(&[case, "--set", "boundary[3].value=-1.9"]);
    assert_eq!(code, Some(0), "{out}");
    assert!(
        out.contains("a displacement of 1.9 m along z is 95000% of the mesh's 2 mm there")
            && out.contains("needs J ≤ 0 < φsR = 0.2"),
        "{out}"
    );
    // The shipped 10% (0.2 mm) compresses it to J = 0.9: no warning.
    let (_, out) = check(&[case]);
    assert!(!out.contains("compacts even drained"), "{out}");
}

#[test]
fn a_frictionless_platen_that_pulls_is_warned() {
    // The user trial of 2026-12-20: the relaxation platen's displacement
    // with its sign flipped pulled the disc up, a contact glued to it.
    let case = "cases/protocols/unconfined_relaxation.toml";
    let (code, out) = check(&[case, "--set", "boundary[0].displacement=2e-6"]);
    assert_eq!(code, Some(0), "{out}");
    assert!(
        out.contains("boundary on \"top\": the frictionless platen pulls the sample (displacement 2 µm along z")
            && out.contains("Compression is −z here"),
        "{out}"
    );
    // Pushing platens (the shipped relaxation and creep cases) and a
    // bonded one that pulls (glued: nothing to warn of) pass quietly.
    let bonded_pull = [
        case,
        "--set",
        "boundary[0].displacement=2e-6",
        "--set",
        "boundary[0].contact=\"bonded\"",
    ];
    for args in [
        &[case][..],
        &["cases/protocols/unconfined_creep.toml"][..],
        &bonded_pull[..],
    ] {
        let (_, out) = check(args);
        assert!(!out.contains("pulls the sample"), "{args:?}: {out}");
    }
}

#[test]
fn a_mesh_without_top_and_bottom_groups_leaves_the_1d_columns_empty_and_says_so() {
    // The user trial of 2026-12-20: groups named "cap" and "base" gave a
    // top_displacement of 0 on every row, and check said nothing.
    let dir = common::scratch_dir("no-top-bottom");
    let mesh = std::fs::read_to_string("meshes/cylinder_coarse.msh")
        .unwrap()
        .replacen("2 2 \"top\"", "2 2 \"cap\"", 1)
        .replacen("2 3 \"bottom\"", "2 3 \"base\"", 1);
    std::fs::write(dir.join("renamed.msh"), mesh).unwrap();
    let case = std::fs::read_to_string("cases/paper/cylinder_confined.toml")
        .unwrap()
        .replace("../../meshes/cylinder_graded.msh", "renamed.msh")
        .replace("group = \"top\"", "group = \"cap\"")
        .replace("group = \"bottom\"", "group = \"base\"");
    let path = dir.join("case.toml");
    std::fs::write(&path, case).unwrap();
    let (code, out) = check(&[path.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{out}");
    assert!(
        out.contains("no surface group named \"top\" or \"bottom\"")
            && out.contains("top_displacement, top_outflow, psc_bottom"),
        "{out}"
    );
    let run = dir.join("run");
    let (code, err, _) =
        common::run_case_file(&path, &run, &["time.t_end=1.0", "output.times=[1.0]"]);
    assert_eq!(code, Some(0), "{err}");
    let (head, rows) = common::read_history(&run);
    let (u, q) = (
        common::column(&head, "top_displacement"),
        common::column(&head, "top_outflow"),
    );
    assert!(
        rows.iter().all(|r| r[u].is_nan() && r[q].is_nan()),
        "not empty"
    );
    // The group's own columns carry it.
    let cap = common::column(&head, "cap.u_z");
    assert!(rows.last().unwrap()[cap] < 0.0);
}

#[test]
fn check_says_from_when_the_mesh_resolves_the_top_outflow() {
    // The shipped cylinder's top elements are 23.65 µm thick: the layer
    // drains through them after τ = h²/(k0R Hm) = 0.0137 s, and u_top was
    // 22% above the converged column at 0.02 s, 0.6% at 0.2 s (user trial
    // of 2026-12-20, with t_end = 1000 s: a first step of 0.2 s, 18%).
    let (code, out) = check(&["cases/paper/cylinder_confined.toml"]);
    assert_eq!(code, Some(0), "{out}");
    assert!(
        out.contains("resolved       u_top and the outflow through \"top\" from t ≈ 0.1374 s")
            && out.contains("h = 23.65 µm"),
        "{out}"
    );
    // A bound past t_end says so, and where the slow element is (the
    // indentation's far rim, 1 mm elements: 2,619 s against 1,200).
    let (_, out) = check(&["cases/protocols/indentation.toml"]);
    assert!(
        out.contains("after t_end = 1200 s: through the whole run"),
        "{out}"
    );
    // Without a drained top there is nothing to say.
    let (_, out) = check(&["cases/protocols/unconfined_creep.toml"]);
    assert!(!out.contains("resolved "), "{out}");
}

#[test]
fn a_dead_traction_above_half_hm_is_warned() {
    // The user trial of 2026-12-20: 9.81e5 Pa as a dead traction on a
    // 0.407 MPa solid stopped on a compaction at 2.2 s with nothing said
    // before; the same as a follower pressure ran to the drained answer.
    let head = common::case_head_3d("meshes/cylinder_coarse.msh", "darcy");
    let case = |value: f64| {
        format!(
            "{head}
[conductivity]
law = \"constant\"
k0R = 1e-13
[time]
t_end = 10.0
{}
[[boundary]]
group = \"top\"
kind = \"traction\"
direction = [0.0, 0.0, 1.0]
value = {value:e}
",
            common::confined_boundaries("lateral")
        )
    };
    let big = common::write_case("dead-load-big", &case(-9.81e5));
    let (code, out) = check(&[big.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{out}");
    assert!(
        out.contains("boundary on \"top\": a dead traction of 981 kPa is above Hm/2 = 203.5 kPa")
            && out.contains("follower-pressure"),
        "{out}"
    );
    let small = common::write_case("dead-load-small", &case(-1e5));
    let (_, out) = check(&[small.to_str().unwrap()]);
    assert!(!out.contains("dead traction"), "{out}");
}

#[test]
fn a_1d_platen_that_pulls_or_withdraws_and_an_unused_tau_are_warned() {
    // The user trial of 2026-12-20: an unloading table gave a tensile
    // reaction of +68.6 kPa, a pulling platen +39.7 kPa, and a τ that no
    // named law uses passed; all with "warnings none".
    let case = "cases/protocols/confined_relaxation_1d.toml";
    let (_, out) = check(&[case, "--set", "load.displacement=2e-4"]);
    assert!(
        out.contains("load: the platen pulls the column (u_top up to +200 µm)"),
        "{out}"
    );
    // An unloading table: the shipped case with its ramp replaced.
    let text = std::fs::read_to_string(case)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with("displacement =") && !l.starts_with("t_ramp ="))
        .map(|l| {
            if l.starts_with("kind = \"displacement\"") {
                format!("{l}\npoints = [[0.0, 0.0], [10.0, -2e-4], [20.0, -1e-4], [30.0, 0.0]]")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let unloading = common::write_case("unloading-1d", &text);
    let (code, out) = check(&[unloading.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{out}");
    assert!(
        out.contains("load: the platen withdraws from t ≈ 10"),
        "{out}"
    );
    let (_, out) = check(&[case]);
    assert!(
        !out.contains("pulls") && !out.contains("withdraws"),
        "{out}"
    );
    let (_, out) = check(&[
        "cases/paper/confined_1d.toml",
        "--set",
        "forchheimer.tau=2.0",
    ]);
    assert!(
        out.contains("forchheimer.tau: τ = 2 is not used by a named β law"),
        "{out}"
    );
    let (_, out) = check(&["cases/paper/confined_1d.toml"]);
    assert!(!out.contains("forchheimer.tau"), "{out}");
}
