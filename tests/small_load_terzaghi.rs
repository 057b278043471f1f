//! Small-load limit (MODEL §8): under a load far below Hm the column is
//! Terzaghi/Mow linear consolidation; top displacement and bottom pressure
//! must match the series, for a step and for a ramp (Duhamel).

mod common;
use biphasic::analytical::LinearConsolidation;
use common::*;

// 100 Pa on Hm = 0.407 MPa: strain 2.5e-4, so the finite-strain terms
// (relative size ~ b·ε ≈ 3e-4, plus the J in K = k0/J) stay ≲ 1e-3.
// With 321 graded nodes and rtol = 1e-6 the discretisation error is
// smaller still, so 5e-3 of the final value is a safe, still sharp bound
// (a wrong Hm or k0 by 1 % fails it).
const TOL: f64 = 5e-3;
const T0: f64 = -100.0;

fn series() -> LinearConsolidation {
    LinearConsolidation {
        hm: 0.407e6,
        k0r: 1e-14,
        length: 2e-3,
    }
}

#[test]
fn step_load_matches_series() {
    let text = format!("{LINEAR_BASE}[load]\nkind = \"step\"\ntraction = {T0}\n");
    let run = run_ok(&setup_from(&text, &[]));
    let s = series();
    let u_final = s.step_top_displacement(T0, 1e9);
    for &t in &[1.0, 5.0, 20.0, 60.0] {
        let row = at(&run.history, t);
        let u = s.step_top_displacement(T0, t);
        let p = s.step_bottom_pressure(T0, t);
        println!(
            "t = {t:>4}: u = {:.6e} (series {u:.6e}), p(0) = {:.3} (series {p:.3})",
            row.top_displacement, row.p_bottom
        );
        assert!(
            (row.top_displacement - u).abs() < TOL * u_final.abs(),
            "u at t = {t}"
        );
        assert!((row.p_bottom - p).abs() < TOL * T0.abs(), "p(0) at t = {t}");
    }
}

#[test]
fn ramp_load_matches_duhamel_superposition() {
    let t_ramp = 10.0;
    let text =
        format!("{LINEAR_BASE}[load]\nkind = \"ramp-hold\"\ntraction = {T0}\nt_ramp = {t_ramp}\n");
    let run = run_ok(&setup_from(&text, &[]));
    let s = series();
    let rate = T0 / t_ramp;
    let u_final = s.step_top_displacement(T0, 1e9);
    for &t in &[5.0, 10.0, 20.0, 60.0] {
        let row = at(&run.history, t);
        let u = s.ramp(rate, t_ramp, t, |tau| s.step_top_displacement(1.0, tau));
        // p = Hm ε(0) − T̄(t): superpose the strain, then subtract the load now.
        let p = s.hm * s.ramp(rate, t_ramp, t, |tau| s.step_strain(1.0, 0.0, tau))
            - rate * t.min(t_ramp);
        println!(
            "t = {t:>4}: u = {:.6e} (series {u:.6e}), p(0) = {:.3} (series {p:.3})",
            row.top_displacement, row.p_bottom
        );
        assert!(
            (row.top_displacement - u).abs() < TOL * u_final.abs(),
            "u at t = {t}"
        );
        assert!((row.p_bottom - p).abs() < TOL * T0.abs(), "p(0) at t = {t}");
    }
}
