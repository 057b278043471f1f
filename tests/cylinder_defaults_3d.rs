//! Issue 7, item 3 (3D): the shipped cylinder case at its defaults (graded
//! mesh, rtol 1e-4) is within 1% of the converged 1D column on u_top, p(0)
//! and the outflow at 10, 50 and 100 s, Darcy and Tek, and its answers do
//! not depend on which output times are asked for.

mod common;
use common::*;

const SPARSE: &str = "[10.0, 50.0, 100.0]";
/// the dense list: every one a stop of the stepper
const DENSE: &str = "[1.0, 5.0, 10.0, 10.5, 11.0, 12.0, 15.0, 20.0, 30.0, 50.0, 70.0, 100.0]";

fn run_defaults(flow: &str, times: &str) -> biphasic::physics::stepping::Run3d {
    run_3d(cylinder_defaults_setup(&[
        ("model.flow", flow),
        ("output.times", times),
    ]))
}

/// u_top, outflow, p(0) of a row.
fn columns(r: &biphasic::confined1d::HistoryRow) -> [f64; 3] {
    [r.top_displacement, r.top_outflow, r.p_bottom]
}

#[test]
fn defaults_match_the_column_darcy_and_tek() {
    for flow in ["darcy", "forchheimer"] {
        let d3 = run_defaults(flow, SPARSE);
        let d1 = run_ok(&paper_setup(&[
            ("model.flow", flow),
            ("output.times", SPARSE),
            ("time.rtol", "1e-8"),
            ("discretisation.nodes", "641"),
        ]));
        for t in [10.0, 50.0, 100.0] {
            let (a, b) = (columns(at3(&d3.history, t)), columns(at(&d1.history, t)));
            let e: Vec<f64> = (0..3).map(|k| (a[k] - b[k]) / b[k].abs()).collect();
            println!(
                "{flow} t = {t}: u_top {:+.3}%, outflow {:+.3}%, p(0) {:+.3}% ({:.1} s)",
                100.0 * e[0],
                100.0 * e[1],
                100.0 * e[2],
                d3.wall_seconds
            );
            // Measured ≤ 0.45% (Darcy p(0) and outflow at 100 s, the hold's
            // accumulated time error; 0.37% of it is the mesh's). The bar is
            // issue 7's 1%; the coarse mesh or rtol 1e-3 miss it (1.4–3%).
            for (k, v) in e.iter().enumerate() {
                assert!(
                    v.abs() < 0.01,
                    "{flow} t = {t}: column {k} off by {:.3}%",
                    100.0 * v
                );
            }
        }
    }
}

#[test]
fn answers_do_not_depend_on_the_output_times() {
    // Darcy: its hold has the larger time error, so the step sequence
    // matters most there.
    let sparse = run_defaults("darcy", SPARSE);
    let dense = run_defaults("darcy", DENSE);
    for t in [10.0, 50.0, 100.0] {
        let (a, b) = (
            columns(at3(&sparse.history, t)),
            columns(at3(&dense.history, t)),
        );
        for k in 0..3 {
            let d = (a[k] - b[k]) / b[k].abs();
            println!("t = {t}, column {k}: sparse vs dense {:+.4}%", 100.0 * d);
            // Issue 7's bar, 0.1%. Measured: see the README's 3D table.
            assert!(d.abs() < 1e-3, "t = {t}, column {k}: {:.4}%", 100.0 * d);
        }
    }
}
