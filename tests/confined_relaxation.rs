//! The confined stress-relaxation protocol (issue 9): the 3D cylinder of
//! cases/protocols/confined_relaxation.toml, its top a porous platen
//! displaced 10% in 10 s and then held, against its 1D twin, whose top
//! displacement is prescribed the same way. The 3D reaction traction (the
//! top group's z reaction over its reference area) must be the 1D one
//! within 1% at every output time, peak included. To 50 s (the shipped
//! case runs to 100 s) to keep the test under a minute: by then the
//! reaction has relaxed from −1.03 MPa to −52 kPa, 1.18 times the drained
//! value.

mod common;
use biphasic::case;
use common::*;
use std::path::Path;

const CASE_3D: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/cases/protocols/confined_relaxation.toml"
);
const CASE_1D: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/cases/protocols/confined_relaxation_1d.toml"
);
const TIMES: [f64; 10] = [1.0, 2.0, 5.0, 10.0, 11.0, 12.0, 15.0, 20.0, 30.0, 50.0];

#[test]
fn cylinder_reaction_matches_the_column() {
    let times = format!("{TIMES:?}");
    let set = [("time.t_end", "50.0"), ("output.times", times.as_str())];
    let loaded = case::load(Path::new(CASE_3D), &overrides(&set)).unwrap();
    let setup = loaded.case.setup_3d(Path::new(CASE_3D)).unwrap();
    let top = setup.mesh.group("top", 2).expect("a top group");
    let area = biphasic::fe::group_area(&setup.mesh, top);
    let cylinder = run_3d(setup);
    let column = run_ok(
        &case::load(Path::new(CASE_1D), &overrides(&set))
            .unwrap()
            .case
            .setup(Path::new(CASE_1D))
            .unwrap(),
    );
    // The top group's force: the reaction of its held u_z.
    let g = cylinder
        .group_labels
        .iter()
        .position(|l| l == "top.force_z")
        .expect("a top.force_z column");
    let reaction_3d = |t: f64| {
        let row = cylinder
            .history
            .iter()
            .find(|r| (r.row.t - t).abs() < 1e-9 * t)
            .unwrap_or_else(|| panic!("no 3D row at {t} s"));
        // The platen is where the case puts it, in both.
        let u = -2e-4 * (t / 10.0).min(1.0);
        assert!(
            (row.row.top_displacement - u).abs() < 1e-12,
            "3D u_top({t})"
        );
        assert!(
            (at(&column.history, t).top_displacement - u).abs() < 1e-12,
            "1D u_top({t})"
        );
        row.groups[g] / area
    };
    let peak = column
        .history
        .iter()
        .map(|r| r.load.abs())
        .fold(0.0, f64::max);
    let mut worst = (0.0f64, 0.0);
    for &t in &TIMES {
        let (a, b) = (reaction_3d(t), at(&column.history, t).load);
        // Relative to the value itself, floored at 1% of the peak. The
        // reaction falls to 4% of its peak: a bar relative to the peak
        // would allow 25% of the drained value late in the hold, where a
        // wrong stiffness or a wrong area shows.
        let e = (a - b).abs() / b.abs().max(0.01 * peak);
        println!("t = {t:>4} s: 3D {a:.1} Pa, 1D {b:.1} Pa, {e:.2e}");
        if e > worst.0 {
            worst = (e, t);
        }
    }
    println!(
        "worst {:.2e} at {} s; 3D {} steps, {} Newton iterations, {:.1} s",
        worst.0,
        worst.1,
        cylinder.stats.steps,
        cylinder.stats.newton_iterations,
        cylinder.wall_seconds
    );
    // Measured: 4.3e-3 at 1 s (the consolidation front, 0.25 mm deep, is
    // on the mesh's first ten layers), 2.4e-3 at the peak, ≤ 1.6e-3 after
    // it; against a converged column (2401 nodes, rtol 1e-8) 5.0e-3 and
    // 2.1e-3.
    assert!(worst.0 < 1e-2, "3D vs 1D: {:.2e} at {} s", worst.0, worst.1);
    // The protocol's shape, in both: the peak at the end of the ramp, the
    // relaxation toward the drained Psc(J = 0.9) = −44 kPa.
    let reaction_1d = |t: f64| at(&column.history, t).load;
    for r in [&reaction_3d as &dyn Fn(f64) -> f64, &reaction_1d] {
        assert!(r(10.0) < r(5.0) && r(10.0) < r(11.0));
        assert!(r(11.0) < r(20.0) && r(20.0) < r(50.0) && r(50.0) < -44e3);
    }
}

#[test]
fn long_holds_start_and_finish() {
    // The user trial of 2026-12-20: the shipped relaxation column held to
    // 2,000 s (1,500 s with a 10 s ramp, 3,600 s with 20 or 50 s) stopped
    // at t = 0: the start needs steps of ~1 ns (the 21 nm top cell), and
    // the smallest step allowed was 1e-12 of t_end. Before the strain
    // tolerance followed the load, 10⁴ s failed the same way.
    for (t_end, ramp) in [(2000.0, 10.0), (3600.0, 50.0), (1e4, 10.0), (1e5, 100.0)] {
        let out = scratch_dir("long-hold");
        let (code, err, _) = run_case_file(
            Path::new("cases/protocols/confined_relaxation_1d.toml"),
            &out,
            &[
                &format!("time.t_end={t_end:?}"),
                &format!("load.t_ramp={ramp:?}"),
            ],
        );
        assert_eq!(code, Some(0), "t_end = {t_end}, t_ramp = {ramp}: {err}");
    }
    // The traction column too.
    let out = scratch_dir("long-creep");
    let (code, err, _) = run_case_file(
        Path::new("cases/paper/confined_1d.toml"),
        &out,
        &["time.t_end=1e5"],
    );
    assert_eq!(code, Some(0), "{err}");
}

#[test]
fn a_compaction_found_in_a_row_is_named_not_an_interrupt() {
    // The user trial of 2026-12-20: Aminian at 1e-15 under the platen,
    // with early output times, compacts the top at 7.89 s, found when
    // the step's row is made; it was reported "interrupted by signal 0"
    // (exit 128) instead of the compaction (exit 1).
    let set = [
        ("forchheimer.beta", "\"aminian\""),
        ("conductivity.k0R", "1e-15"),
        (
            "output.times",
            "[1e-5,1e-4,1e-3,0.01,0.1,1,10,10.001,10.01,10.1,11,100]",
        ),
    ];
    let setup = case::load(Path::new(CASE_1D), &overrides(&set))
        .unwrap()
        .case
        .setup(Path::new(CASE_1D))
        .unwrap();
    let run = biphasic::confined1d::run(&setup);
    match &run.failure {
        Some(e @ biphasic::error::Error::Compaction { t, .. }) => {
            assert!((7.8..8.0).contains(t), "{e}")
        }
        other => panic!("expected the compaction, got {other:?}"),
    }
}
