//! At default settings ⟨f⟩ and ⟨β⟩ are converged to 3 significant digits
//! (relative 1e-3) for the mildest and the strongest of the paper's laws.

mod common;
use common::*;

#[test]
fn defaults_give_three_digits() {
    for (beta, k) in [
        ("tek", "1e-13"),
        ("coles-hartman", "1e-13"),
        ("jones", "1e-15"),
    ] {
        let d = run_ok(&paper_setup(&[
            ("forchheimer.beta", beta),
            ("conductivity.k0R", k),
        ]));
        let r = run_ok(&paper_setup(&[
            ("forchheimer.beta", beta),
            ("conductivity.k0R", k),
            ("discretisation.nodes", "2401"),
            ("discretisation.grading", "30"),
            ("time.rtol", "1e-8"),
        ]));
        let df = (d.mean_f - r.mean_f).abs() / r.mean_f;
        let db = (d.mean_beta.unwrap() - r.mean_beta.unwrap()).abs() / r.mean_beta.unwrap();
        println!(
            "{beta} {k}: <f> {:.5} vs {:.5} ({df:.1e}), <β> {:.5e} vs {:.5e} ({db:.1e})",
            d.mean_f,
            r.mean_f,
            d.mean_beta.unwrap(),
            r.mean_beta.unwrap()
        );
        assert!(df < 1e-3 && db < 1e-3, "{beta} {k}");
    }
}

#[test]
fn default_outflow_peak_is_close_and_tight_rtol_is_closer() {
    // The outflow is −d(u_top)/dt from the step's stage values; reading it
    // off the state (a flux over the 0.6 µm top cell) was 11% off here.
    let peak = |o: &[(&str, &str)]| {
        run_ok(&paper_setup(o))
            .history
            .iter()
            .map(|r| r.top_outflow)
            .fold(0.0, f64::max)
    };
    let reference = peak(&[
        ("discretisation.nodes", "2401"),
        ("discretisation.grading", "30"),
        ("time.rtol", "1e-8"),
    ]);
    let default = (peak(&[]) - reference).abs() / reference;
    let tight = (peak(&[("time.rtol", "1e-4")]) - reference).abs() / reference;
    println!(
        "Tek, k0R = 1e-13: peak outflow error {default:.1e} at defaults, {tight:.1e} at rtol 1e-4"
    );
    // Measured 1.7e-2 and 2.3e-3.
    assert!(default < 3e-2 && tight < 5e-3);
}
