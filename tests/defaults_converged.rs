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
