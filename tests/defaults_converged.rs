//! Right at defaults (issue 7, item 1): every column of history.csv of the
//! shipped 1D case, Darcy and Tek, is within 0.5% (J within 2e-4) of a
//! converged run at every requested output time, including just after the
//! end of the load ramp; and ⟨f⟩, ⟨β⟩ stay within 1e-3 for the mildest and
//! the strongest laws of the paper's study.
//!
//! The converged run has 2401 nodes (15× finer top cell) and rtol = 1e-8;
//! its own error is below 1e-5 in these columns (it agrees with a
//! 4801-node run to that level), so the tolerances below measure the
//! defaults, not the reference. Relative errors use the floors of
//! `confined1d::compare` (outflow 1e-3 of its peak, pressures 1% of the load).

mod common;
use biphasic::confined1d::history_errors;
use common::*;

const TIMES: [f64; 12] = [
    1.0, 5.0, 10.0, 10.5, 11.0, 12.0, 15.0, 20.0, 30.0, 50.0, 70.0, 100.0,
];
const TIMES_SET: &str = "[1.0,5.0,10.0,10.5,11.0,12.0,15.0,20.0,30.0,50.0,70.0,100.0]";

pub const CONVERGED: [(&str, &str); 3] = [
    ("discretisation.nodes", "2401"),
    ("discretisation.grading", "1000"),
    ("time.rtol", "1e-8"),
];

#[test]
fn every_history_column_is_right_at_defaults() {
    for flow in ["darcy", "forchheimer"] {
        for k0r in ["1e-13", "1e-14"] {
            let base = [
                ("model.flow", flow),
                ("conductivity.k0R", k0r),
                ("output.times", TIMES_SET),
            ];
            let d = run_ok(&paper_setup(&base));
            let fine: Vec<_> = base.iter().chain(CONVERGED.iter()).copied().collect();
            let r = run_ok(&paper_setup(&fine));
            let e = history_errors(&d.history, &r.history, &TIMES);
            let (column, worst) = e.worst_relative();
            println!("{flow} k0R = {k0r}: {e:?}");
            // Measured: worst 3.6e-3 (psc_bottom at 70 s, Darcy, 1e-14), the
            // outflow ≤ 6.2e-4, u_top ≤ 1.3e-4; a
            // wrong outflow (the old difference quotient over the last step)
            // was 26% off at 100 s.
            assert!(worst < 5e-3, "{flow} {k0r}: {column} off by {worst:.2e}");
            assert!(
                e.j_bottom.0 < 2e-4,
                "{flow} {k0r}: J off by {:.2e}",
                e.j_bottom.0
            );
        }
    }
}

#[test]
fn answers_do_not_depend_on_the_output_times() {
    // The example: top_outflow(100) was 7.97e-7 with [10, 100],
    // 6.66e-7 with twelve times and 2.3e-7 with [10.63, 11.22, 50, 100].
    for flow in ["darcy", "forchheimer"] {
        let at100 = |times: &str| {
            let r = run_ok(&paper_setup(&[
                ("model.flow", flow),
                ("output.times", times),
            ]));
            at(&r.history, 100.0).clone()
        };
        let a = at100("[100.0]");
        for times in ["[10.63,11.22,50.0,100.0]", TIMES_SET, "[10.0,100.0]"] {
            let b = at100(times);
            for (name, x, y) in [
                ("top_outflow", a.top_outflow, b.top_outflow),
                ("p_bottom", a.p_bottom, b.p_bottom),
                ("top_displacement", a.top_displacement, b.top_displacement),
            ] {
                let rel = (x - y).abs() / y.abs();
                // 0.1% (the bar); measured ≤ 1.1e-4.
                assert!(rel < 1e-3, "{flow} {times}: {name}(100) {x:e} vs {y:e}");
            }
        }
    }
}

#[test]
fn time_means_keep_three_digits() {
    for (beta, k) in [
        ("tek", "1e-13"),
        ("coles-hartman", "1e-13"),
        ("jones", "1e-15"),
        ("coles-hartman", "1e-15"),
    ] {
        let base = [("forchheimer.beta", beta), ("conductivity.k0R", k)];
        let d = run_ok(&paper_setup(&base));
        let fine: Vec<_> = base.iter().chain(CONVERGED.iter()).copied().collect();
        let r = run_ok(&paper_setup(&fine));
        let df = (d.mean_f - r.mean_f).abs() / r.mean_f;
        let db = (d.mean_beta.unwrap() - r.mean_beta.unwrap()).abs() / r.mean_beta.unwrap();
        println!("{beta} {k}: <f> {df:.1e}, <β> {db:.1e}");
        // 3 significant digits; measured ≤ 2.6e-4.
        assert!(df < 1e-3 && db < 1e-3, "{beta} {k}");
        // Coles–Hartman at 1e-15 has a front a few µm thick at 10 s: with
        // the old grading (100) u_top(10) was 9.5% off.
        let e = history_errors(&d.history, &r.history, &[10.0, 100.0]);
        assert!(e.top_displacement.0 < 5e-3, "{beta} {k}: {e:?}");
    }
}

#[test]
fn every_profile_column_is_right_at_defaults() {
    // The steepest law of the study at both of its conductivities, and
    // Darcy: profiles.csv at the ramp's end, just after it, and the hold.
    use biphasic::confined1d::profile_errors;
    for (flow, beta, k) in [
        ("forchheimer", "coles-hartman", "1e-15"),
        ("forchheimer", "coles-hartman", "1e-13"),
        ("darcy", "tek", "1e-13"),
    ] {
        let base = [
            ("model.flow", flow),
            ("forchheimer.beta", beta),
            ("conductivity.k0R", k),
            ("output.times", "[0.2,5.0,10.0,10.5,17.5,100.0]"),
        ];
        let d = run_ok(&paper_setup(&base));
        let fine: Vec<_> = base.iter().chain(CONVERGED.iter()).copied().collect();
        let r = run_ok(&paper_setup(&fine));
        let (column, err, t) = profile_errors(&d.profiles, &d.z, &r.profiles, &r.z);
        println!("{flow} {beta} {k}: worst profile column {column} at {t} s: {err:.1e}");
        // 0.5% of the column's largest value (J absolute): the bar.
        // Measured ≤ 1.3e-3; the three-point nodal gradient used before left
        // f of Coles–Hartman at 1e-15 5.4e-3 off at 10 s.
        assert!(
            err < 5e-3,
            "{flow} {beta} {k}: {column} at {t} s off by {err:.1e}"
        );
    }
}

/// u_top (and with `outflow`, the outflow) of `d` against `r` at `times`,
/// relative to the reference's values themselves, each below `bar`.
fn assert_values_close(
    d: &biphasic::confined1d::Run,
    r: &biphasic::confined1d::Run,
    times: &[f64],
    outflow: bool,
    bar: f64,
    label: &str,
) {
    for &t in times {
        let (a, b) = (at(&d.history, t), at(&r.history, t));
        let mut pairs = vec![("u_top", a.top_displacement, b.top_displacement)];
        if outflow {
            pairs.push(("outflow", a.top_outflow, b.top_outflow));
        }
        for (name, va, vb) in pairs {
            let e = (va - vb).abs() / vb.abs();
            println!("{label} t = {t:e}: {name} {e:.1e}");
            assert!(
                e < bar,
                "{label}: {name} at t = {t:e} s off by {e:.2e} ({va:e} against {vb:e})"
            );
        }
    }
}

#[test]
fn early_output_times_are_right_at_defaults() {
    // A log time axis from 1e-4 s, relative to the values themselves (no
    // floors: u_top is 3.7e-12 m at 1e-4 s). The reference is the
    // converged column stepped by quarter decades from 1e-10 s, so that
    // no step of it starts the ramp with one long step. Before the strain
    // tolerance followed the load's response (ColumnOde::strain_atol), the
    // first step (1e-4 s) was accepted as it was: u_top 1.2% and the
    // outflow 3.3% off, at any rtol. Measured after: ≤ 4.4e-4 up to 1e-3 s;
    // from 1e-2 s on the grid's own error (161 against 2401 nodes)
    // dominates, ≤ 7.1e-4. The bar, 2e-3, is 6× below the old first row's.
    let times = "[1e-4,3e-4,1e-3,1e-2,0.1,1.0]";
    let dense: Vec<String> = (0..=40)
        .map(|i| format!("{:e}", 10f64.powf(-10.0 + 0.25 * i as f64)))
        .chain(["3e-4".into(), "1e-2".into(), "0.1".into(), "1.0".into()])
        .collect();
    let dense = format!("[{}]", dense.join(","));
    for (flow, beta) in [("forchheimer", "tek"), ("darcy", "tek")] {
        let base = [("model.flow", flow), ("forchheimer.beta", beta)];
        let mut d_set = base.to_vec();
        d_set.push(("output.times", times));
        let d = run_ok(&paper_setup(&d_set));
        let mut r_set: Vec<_> = base.iter().chain(CONVERGED.iter()).copied().collect();
        r_set.push(("output.times", dense.as_str()));
        let r = run_ok(&paper_setup(&r_set));
        assert_values_close(
            &d,
            &r,
            &[1e-4, 3e-4, 1e-3, 1e-2, 0.1, 1.0],
            true,
            2e-3,
            flow,
        );
    }
}

#[test]
fn a_thin_forchheimer_layer_refines_the_top_at_defaults() {
    // Coles–Hartman at k0R = 1e-15: f ≈ 0.01 at the drained top keeps the
    // layer there 11.5 nm thick at 1e-4 s, half the default top cell, and
    // u_top was 19.5% off (outflow 11.5%), 5% at 1e-3 s, 1.2% at 1e-2 s.
    // The default grid now refines its top for the output times (twice
    // here, to 0.39 nm); measured ≤ 3.5e-4 from 1e-4 s. The reference has
    // a top cell of 42 pm (4801 nodes, grading 1e4) and rtol 1e-8. The
    // bar, 2e-3, is the early-times test's, 100× below the old first row.
    let times = "[1e-4,1e-3,1e-2,0.1,1.0,10.0]";
    let base = [
        ("forchheimer.beta", "coles-hartman"),
        ("conductivity.k0R", "1e-15"),
        ("output.times", times),
    ];
    let d = run_ok(&paper_setup(&base));
    assert!(
        d.grid.refinements >= 1 && d.grid.unresolved_outputs.is_empty(),
        "{:?}",
        d.grid
    );
    let mut fine = base.to_vec();
    fine.extend([
        ("discretisation.nodes", "4801"),
        ("discretisation.grading", "1e4"),
        ("time.rtol", "1e-8"),
    ]);
    let r = run_ok(&paper_setup(&fine));
    let times = [1e-4, 1e-3, 1e-2, 0.1, 1.0, 10.0];
    assert_values_close(&d, &r, &times, true, 2e-3, "coles-hartman");
    // A grid the case sets is the case's: not refined, and its output
    // times on too few cells are named (14 cells at 10 s).
    let mut own = base.to_vec();
    own.push(("discretisation.nodes", "201"));
    let o = run_ok(&paper_setup(&own));
    assert_eq!(o.grid.refinements, 0);
    let named: Vec<f64> = o.grid.unresolved_outputs.iter().map(|u| u.0).collect();
    assert_eq!(named, [1e-4, 1e-3, 1e-2, 0.1, 1.0, 10.0], "{:?}", o.grid);
}

#[test]
fn a_step_loads_first_microseconds_do_not_stay_in_u_top() {
    // u_top is the outflow's integral: after a step load the first
    // microseconds, on too few cells on any grid, carried into the first
    // output (Aminian at 1e-12: 2.6e-3 off at 1e-5 s with the layer itself
    // on 16 cells there; the user trial of 2026-12-20). The default grid
    // now also refines for that carried error (coarse_error); measured
    // 8.4e-5 at 1e-5 s and ≤ 3.7e-4 after, against 20,001 nodes with a
    // 0.13 nm top cell. The bar, 1e-3, is MEMORY_MAX, 2.6× below the old.
    let shipped = std::fs::read_to_string(PAPER_CASE).unwrap();
    let load = "kind = \"ramp-hold\"\ngamma = 0.2             # kg\nt_ramp = 10.0           # s";
    assert!(shipped.contains(load), "the paper case's [load] changed");
    let text = shipped.replace(load, "kind = \"step\"\ntraction = -1e5");
    let base = [
        ("forchheimer.beta", "aminian"),
        ("conductivity.k0R", "1e-12"),
        ("output.times", "[1e-5, 1e-4, 1e-3]"),
        ("time.t_end", "1e-3"),
    ];
    let d = run_ok(&setup_from(&text, &base));
    assert!(d.grid.refinements >= 1, "{:?}", d.grid);
    let mut fine = base.to_vec();
    fine.extend([
        ("discretisation.nodes", "20001"),
        ("discretisation.grading", "1e5"),
        ("time.rtol", "1e-8"),
    ]);
    let r = run_ok(&setup_from(&text, &fine));
    assert_values_close(&d, &r, &[1e-5, 1e-4, 1e-3], false, 1e-3, "step");
}
