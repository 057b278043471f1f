//! Mass balance of the default scheme: d(top_displacement)/dt = −top_outflow.
//! The scheme is discretely conservative, so the only error is the time
//! quadrature of the outflow over the solver's own steps.

mod common;
use common::*;

#[test]
fn displacement_rate_equals_outflow() {
    for beta in ["tek", "jones"] {
        let r = run_ok(&paper_setup(&[
            ("forchheimer.beta", beta),
            ("time.rtol", "1e-6"),
        ]));
        let h = &r.history;
        // ∫ Q dt by the trapezoid rule over the accepted steps.
        let mut outflow = 0.0;
        for w in h.windows(2) {
            outflow += 0.5 * (w[0].top_outflow + w[1].top_outflow) * (w[1].t - w[0].t);
        }
        let du = h.last().unwrap().top_displacement - h[0].top_displacement;
        let rel = (du + outflow).abs() / du.abs();
        println!("{beta}: Δu = {du:.6e} m, ∫Q dt = {outflow:.6e} m, relative mismatch {rel:.2e}");
        // Trapezoid error O(Δt²·Q'') over ~100 steps: measured ~1e-4.
        assert!(rel < 2e-3, "{beta}: mismatch {rel}");
    }
}
