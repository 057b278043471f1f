//! Large strain in 1D (issue 7, item 4): at their defaults the shipped 1D
//! case completes at γ = 1, 2 and 4 kg (0.5–2 MPa; J down to 0.53, 0.43,
//! 0.35), Darcy and Tek, and matches a converged run within 1% on u_top
//! and p_bottom (relative to max(|p|, 1% of the load)), 2% on the outflow
//! (relative to max(|Q|, 1e-3 of its peak)) and 2e-3 on J, at every
//! output time. Before the pore-pressure error test, Darcy at γ = 2 ended
//! with p_bottom(100) = −13 kPa against a converged +87 Pa and the fluid
//! flowing in.

mod common;
use biphasic::confined1d::history_errors;
use common::*;

const TIMES: [f64; 11] = [
    1.0, 5.0, 10.0, 10.5, 11.0, 12.0, 15.0, 20.0, 30.0, 50.0, 100.0,
];
const TIMES_SET: &str = "[1.0,5.0,10.0,10.5,11.0,12.0,15.0,20.0,30.0,50.0,100.0]";

#[test]
fn large_loads_match_a_converged_run() {
    for gamma in ["1.0", "2.0", "4.0"] {
        for flow in ["darcy", "forchheimer"] {
            let base = [
                ("model.flow", flow),
                ("load.gamma", gamma),
                ("output.times", TIMES_SET),
            ];
            let d = run_ok(&paper_setup(&base));
            let fine: Vec<_> = base
                .iter()
                .copied()
                .chain([
                    ("discretisation.nodes", "2401"),
                    ("discretisation.grading", "1000"),
                    ("time.rtol", "1e-8"),
                ])
                .collect();
            let r = run_ok(&paper_setup(&fine));
            let e = history_errors(&d.history, &r.history, &TIMES);
            println!("γ = {gamma} {flow}: {e:?}");
            // Measured worst: outflow 1.0e-2 (Darcy, γ = 4, at the end of
            // the ramp), u_top 1.3e-4, p_bottom 1.2e-3, J 1.5e-4.
            assert!(e.top_displacement.0 < 1e-2, "γ = {gamma} {flow}: u {e:?}");
            assert!(e.p_bottom.0 < 1e-2, "γ = {gamma} {flow}: p {e:?}");
            assert!(e.top_outflow.0 < 2e-2, "γ = {gamma} {flow}: Q {e:?}");
            assert!(e.j_bottom.0 < 2e-3, "γ = {gamma} {flow}: J {e:?}");
            // The fluid never flows in (beyond round-off of the decayed flux).
            let peak = d.history.iter().map(|h| h.top_outflow).fold(0.0, f64::max);
            assert!(
                d.history.iter().all(|h| h.top_outflow >= -1e-6 * peak),
                "γ = {gamma} {flow}: inflow"
            );
        }
    }
}
