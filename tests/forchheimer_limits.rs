//! Forchheimer with β → 0 is Darcy; a larger β gives a smaller outflow peak.

mod common;
use biphasic::io::Figures;
use common::*;

#[test]
fn vanishing_beta_is_darcy() {
    let darcy = run_ok(&paper_setup(&[("model.flow", "darcy")]));
    let tiny = run_ok(&paper_setup(&[("forchheimer.beta", "1e-3")]));
    let (a, b) = (Figures::of(&darcy), Figures::of(&tiny));
    // β = 1e-3 1/m gives s = A|q| ~ 1e-16: f = 1 to round-off, so the only
    // differences are the integrators' own, identical decisions.
    assert!((a.top_outflow_peak - b.top_outflow_peak).abs() < 1e-9 * a.top_outflow_peak);
    assert!((a.j_bottom_end - b.j_bottom_end).abs() < 1e-12);
    assert!((b.mean_f - 1.0).abs() < 1e-12);
}

#[test]
fn larger_beta_slows_the_outflow() {
    let peaks: Vec<f64> = ["1e13", "1e14", "1e15", "1e16"]
        .iter()
        .map(|b| Figures::of(&run_ok(&paper_setup(&[("forchheimer.beta", b)]))).top_outflow_peak)
        .collect();
    let darcy = Figures::of(&run_ok(&paper_setup(&[("model.flow", "darcy")]))).top_outflow_peak;
    println!("Darcy peak {darcy:.4e}; constant β 1e13..1e16: {peaks:?}");
    assert!(peaks[0] < darcy);
    assert!(
        peaks.windows(2).all(|w| w[1] < w[0]),
        "peaks must fall as β grows: {peaks:?}"
    );
}
