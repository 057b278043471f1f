//! Bad input: every validation error names the file and the key, and says
//! what is allowed. One assertion per message.

use biphasic::case::parse_case;
use std::path::Path;

const PAPER: &str = include_str!("../cases/paper/confined_1d.toml");

/// The error text for the paper case with `overrides`, or a panic if valid.
fn error_of(overrides: &[(&str, &str)]) -> String {
    let o: Vec<(String, String)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let path = Path::new("cases/x.toml");
    match parse_case(PAPER, path, &o).and_then(|c| c.setup(path).map(|_| ())) {
        Ok(()) => panic!("{overrides:?} was accepted"),
        Err(e) => e.to_string(),
    }
}

fn expect(overrides: &[(&str, &str)], key: &str, words: &str) {
    let msg = error_of(overrides);
    assert!(msg.starts_with("cases/x.toml: "), "no file in {msg:?}");
    assert!(msg.contains(key), "key {key:?} missing in {msg:?}");
    assert!(msg.contains(words), "{words:?} missing in {msg:?}");
    assert!(!msg.contains('\n'), "not one line: {msg:?}");
}

#[test]
fn unknown_keys_and_types() {
    expect(&[("solid.Hmm", "1")], "solid", "unknown field `Hmm`");
    expect(&[("solid.Hm", "\"big\"")], "solid.Hm", "invalid type");
    expect(&[("model.kind", "\"2d\"")], "model.kind", "unknown variant");
    expect(
        &[("model.flow", "\"stokes\"")],
        "model.flow",
        "unknown variant",
    );
    expect(&[("output.times", "5")], "output.times", "invalid type");
}

#[test]
fn syntax_error_names_the_file() {
    let path = Path::new("cases/x.toml");
    let e = parse_case("[model\nkind = 1", path, &[])
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("cases/x.toml: (syntax)"), "{e}");
}

#[test]
fn solid_ranges() {
    expect(&[("solid.Hm", "-5.0")], "solid.Hm", "must be > 0");
    expect(&[("solid.b", "0.0")], "solid.b", "must be > 0");
    expect(&[("solid.nu", "0.5")], "solid.nu", "in (−1, 0.5)");
    expect(&[("solid.E", "1e6")], "solid", "not both");
}

#[test]
fn mixture_and_fluid_ranges() {
    expect(&[("mixture.phi_sR", "1.0")], "mixture.phi_sR", "in (0, 1)");
    expect(&[("fluid.mu", "0.0")], "fluid.mu", "must be > 0");
    expect(&[("fluid.rho", "-1.0")], "fluid.rho", "must be > 0");
}

#[test]
fn conductivity_ranges() {
    expect(
        &[("conductivity.k0R", "-1e-13")],
        "conductivity.k0R",
        "must be > 0",
    );
    expect(
        &[("conductivity.k0R", "\"high\"")],
        "conductivity.k0R",
        "must be a number",
    );
    expect(&[("conductivity.m0", "-1.0")], "conductivity.m0", ">= 0");
    expect(
        &[("conductivity.law", "\"constant\"")],
        "conductivity.m0",
        "constant law takes no m0/m1",
    );
    expect(
        &[(
            "conductivity.k0R",
            "{ profile = \"linear\", z = [0.0, 2e-3], values = [1e-15] }",
        )],
        "conductivity.k0R",
        "same length",
    );
    expect(
        &[(
            "conductivity.k0R",
            "{ profile = \"cubic\", z = [0.0, 2e-3], values = [1e-15, 1e-13] }",
        )],
        "conductivity.k0R.profile",
        "expected \"linear\"",
    );
    expect(
        &[(
            "conductivity.k0R",
            "{ profile = \"table\", z = [0.0, 3e-3], values = [1e-15, 1e-13] }",
        )],
        "conductivity.k0R.z",
        "must lie in [0, L",
    );
    expect(
        &[(
            "conductivity.k0R",
            "{ profile = \"table\", axis = \"x\", z = [0.0, 2e-3], values = [1e-15, 1e-13] }",
        )],
        "conductivity.k0R.axis",
        "runs along",
    );
    expect(
        &[(
            "conductivity.k0R",
            "{ profile = \"table\", z = [1e-3, 0.0], values = [1e-15, 1e-13] }",
        )],
        "conductivity.k0R.z",
        "strictly increasing",
    );
}

#[test]
fn beta_laws() {
    expect(
        &[("forchheimer.beta", "tekk")],
        "forchheimer.beta",
        "unknown law \"tekk\"; expected one of thauvin-mohanty",
    );
    expect(
        &[("forchheimer.beta", "{ c1 = -1.0 }")],
        "forchheimer.beta.c0",
        "missing",
    );
    expect(
        &[("forchheimer.beta", "{ c0 = 1.0, c1 = -1.0, c9 = 2.0 }")],
        "forchheimer.beta.c9",
        "unknown key",
    );
    expect(&[("forchheimer.beta", "-1.0")], "forchheimer.beta", ">= 0");
    expect(
        &[("forchheimer.tau", "0.0")],
        "forchheimer.tau",
        "must be > 0",
    );
}

#[test]
fn loads() {
    expect(&[("load.t_ramp", "0.0")], "load.t_ramp", "must be > 0");
    expect(&[("load.traction", "-1e5")], "load", "exactly one of gamma");
    expect(
        &[("load.kind", "step")],
        "load.gamma",
        "not used by a step load",
    );
    expect(
        &[("load.kind", "table")],
        "load.gamma",
        "not used by a table load",
    );
    expect(&[("geometry.Rc", "0.0")], "geometry.Rc", "must be > 0");
    expect(&[("geometry.L", "0.0")], "geometry.L", "must be > 0");
}

#[test]
fn time_output_discretisation() {
    expect(&[("time.t_end", "-1.0")], "time.t_end", "must be > 0");
    expect(&[("time.rtol", "0.5")], "time.rtol", "in (0, 0.1]");
    expect(
        &[("output.times", "[10.0, 200.0]")],
        "output.times[1]",
        "in [0, t_end = 100] s",
    );
    expect(
        &[("discretisation.nodes", "2")],
        "discretisation.nodes",
        "[3, 1000000]",
    );
    expect(
        &[
            ("discretisation.scheme", "paper"),
            ("discretisation.grading", "10.0"),
        ],
        "discretisation.grading",
        "uniform nodes",
    );
    expect(
        &[("discretisation.grading", "0.5")],
        "discretisation.grading",
        "in [1, 1e8]",
    );
}

#[test]
fn dotted_override_into_a_value_is_refused() {
    expect(
        &[("solid.Hm.x", "1.0")],
        "solid.Hm",
        "is a value, not a table",
    );
}

#[test]
fn an_override_read_as_a_string_says_why() {
    // 1e400 overflows TOML's float and was reported as a wrong type alone.
    expect(&[("solid.Hm", "1e400")], "solid.Hm", "beyond f64's range");
    // A mistyped word stays the plain type error.
    let msg = error_of(&[("solid.Hm", "abc")]);
    assert!(
        msg.contains("expected f64") && !msg.contains("range"),
        "{msg}"
    );
    expect(
        &[("output.times", "[ten]")],
        "output.times",
        "the words in it need quotes",
    );
}

#[test]
fn array_entries_are_set_by_index() {
    // `[[boundary]]` keys could not be set at all (the user trial of
    // 2026-12-20): `boundary[2].value` was an unknown field, and
    // `boundary.2.value` "a value, not a table".
    const UNCONFINED: &str = include_str!("../cases/protocols/unconfined_relaxation.toml");
    let path = Path::new("cases/u.toml");
    let set = |k: &str, v: &str| parse_case(UNCONFINED, path, &[(k.to_string(), v.to_string())]);
    for key in ["boundary[2].value", "boundary.2.value"] {
        let case = set(key, "1000.0").unwrap();
        let text = toml::to_string(&case).unwrap();
        assert!(text.contains("value = 1000.0"), "{key}: {text}");
    }
    for (key, words) in [
        (
            "boundary[9].value",
            "the case has 5 [[boundary]] entries, numbered from 0 (boundary[0]…boundary[4])",
        ),
        (
            "boundary[1]",
            "is an entry of an array: set one of its keys",
        ),
        (
            "boundary.value",
            "is an array of tables: name an entry by its index, e.g. boundary[0].value",
        ),
        (
            "boundary[x].value",
            "the index in [...] is not a whole number",
        ),
        ("solid[0].Hm", "solid: is not an array"),
        (
            "region[0].group",
            "region: the case has no [[region]] entries: --set changes the keys of an entry, \
             it cannot add one",
        ),
    ] {
        let msg = set(key, "1.0").unwrap_err().to_string();
        assert!(
            msg.starts_with("cases/u.toml: ") && msg.contains(words),
            "{key}: {msg}"
        );
    }
}

#[test]
fn table_loads_and_curves() {
    let with_load = |load: &str| {
        let text = PAPER.replace(
            "kind = \"ramp-hold\"\ngamma = 0.2             # kg\nt_ramp = 10.0           # s",
            load,
        );
        assert!(
            text != PAPER,
            "the shipped case's [load] changed; update this test"
        );
        let path = Path::new("cases/x.toml");
        match parse_case(&text, path, &[]).and_then(|c| c.setup(path).map(|_| ())) {
            Ok(()) => String::new(),
            Err(e) => e.to_string(),
        }
    };
    assert_eq!(
        with_load("kind = \"table\"\npoints = [[0.0, 0.0], [10.0, -1e5]]"),
        ""
    );
    let e = with_load("kind = \"table\"\npoints = [[1.0, 0.0], [10.0, -1e5]]");
    assert!(
        e.contains("load.points: must start at t = 0 (starts at 1)"),
        "{e}"
    );
    let e = with_load("kind = \"table\"\npoints = [[0.0, 0.0], [10.0, -1e5], [5.0, 0.0]]");
    assert!(
        e.contains("load.points[2]: times must be strictly increasing"),
        "{e}"
    );
    let e = with_load("kind = \"table\"\npoints = [[0.0, 0.0]]");
    assert!(
        e.contains("load.points: needs at least two [t, traction] points"),
        "{e}"
    );
    let e = with_load("kind = \"table\"");
    assert!(e.contains("load.points: missing"), "{e}");
    // A change faster than any time step: its outflow was reported as
    // 1e292 m/s before this was refused.
    let e = with_load("kind = \"table\"\npoints = [[0.0, 0.0], [1e-300, -1e5]]");
    assert!(
        e.contains("load.points[1]") && e.contains("no time step resolves"),
        "{e}"
    );
}

#[test]
fn displacement_loads() {
    let with_load = |load: &str, set: &[(&str, &str)]| {
        let text = PAPER.replace(
            "kind = \"ramp-hold\"\ngamma = 0.2             # kg\nt_ramp = 10.0           # s",
            load,
        );
        assert!(
            text != PAPER,
            "the shipped case's [load] changed; update this test"
        );
        let path = Path::new("cases/x.toml");
        let set: Vec<(String, String)> = set
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        match parse_case(&text, path, &set).and_then(|c| c.setup(path).map(|_| ())) {
            Ok(()) => String::new(),
            Err(e) => e.to_string(),
        }
    };
    let ramp = "kind = \"displacement\"\ndisplacement = -2e-4\nt_ramp = 10.0";
    assert_eq!(with_load(ramp, &[]), "");
    let table = "kind = \"displacement\"\npoints = [[0.0, 0.0], [10.0, -2e-4]]";
    assert_eq!(with_load(table, &[]), "");
    // (the [load] table, overrides, the expected message)
    type Case<'a> = (&'a str, &'a [(&'a str, &'a str)], &'a str);
    let cases: [Case; 10] = [
        (
            "kind = \"displacement\"\nt_ramp = 10.0",
            &[],
            "cases/x.toml: load.displacement: missing: the top's displacement at the end of the ramp (m",
        ),
        (ramp, &[("load.gamma", "0.2")], "load.gamma: not used by a displacement load (the traction is the result)"),
        (ramp, &[("load.traction", "-1e5")], "load.traction: not used by a displacement load"),
        (
            ramp,
            &[("load.displacement", "-1.6e-3")],
            "load.displacement: -0.0016 is out of range: must be > −(1 − phi_sR)·L = -0.0016 m",
        ),
        (ramp, &[("load.displacement", "nan")], "load.displacement: NaN is not a finite number"),
        ("kind = \"displacement\"\ndisplacement = -2e-4", &[], "load.t_ramp: missing: give it in s"),
        (
            "kind = \"displacement\"\npoints = [[0.0, -1e-5], [10.0, -2e-4]]",
            &[],
            "load.points[0]: must be [0, 0] (starts at u_top = -1e-5 m)",
        ),
        (table, &[("load.t_ramp", "10.0")], "load.t_ramp: not used by a displacement table"),
        (
            table,
            &[("load.displacement", "-2e-4")],
            "load: a displacement load takes either displacement (m) with t_ramp, or points, not both",
        ),
        (
            ramp,
            &[("discretisation.scheme", "paper"), ("discretisation.grading", "1")],
            "discretisation.scheme: \"paper\" ([57]–[59]) is written for a loaded top",
        ),
    ];
    for (load, set, expected) in cases {
        let e = with_load(load, set);
        assert!(e.contains(expected), "{load:?} {set:?}: {e}");
    }
    // The displacement of a traction load is refused, not ignored.
    let e = with_load(
        "kind = \"ramp-hold\"\ngamma = 0.2\nt_ramp = 10.0\ndisplacement = -2e-4",
        &[],
    );
    assert!(
        e.contains("load.displacement: not used by a traction load"),
        "{e}"
    );
}

#[test]
fn unresolvable_ramps() {
    expect(
        &[("load.t_ramp", "1e-300")],
        "load.t_ramp",
        "no time step resolves",
    );
    // 1e-7·t_end is the shortest; 1e-3 s of a 100 s run is fine.
    assert!(parse_case(
        PAPER,
        Path::new("x.toml"),
        &[("load.t_ramp".into(), "1e-3".into())]
    )
    .and_then(|c| c.setup(Path::new("x.toml")))
    .is_ok());
}

#[test]
fn a_fluid_table_may_set_one_of_its_keys() {
    // The README gives both defaults; `[fluid] mu = 1e-3` alone failed with
    // "missing field `rho`" (the user trial of 2026-12-20).
    let text = PAPER.replace("rho = 1000.0            # kg/m³\n", "");
    assert!(!text.contains("rho ="), "the paper case's [fluid] changed");
    let o = vec![("fluid.mu".to_string(), "1e-3".to_string())];
    let path = Path::new("cases/x.toml");
    let s = parse_case(&text, path, &o).unwrap().setup(path).unwrap();
    match s.mixture.flow {
        biphasic::material::FlowLaw::Forchheimer { rho_f, .. } => assert_eq!(rho_f, 1000.0),
        _ => panic!("the paper case is Forchheimer"),
    }
}
