//! Stiff Forchheimer flow and fine grids finish without a storm of
//! rejected steps (issue 7, item 6). Step counts, not wall time: the
//! timings are `biphasic bench`'s job.
//!
//! At k0R = 1e-8 the column consolidates in milliseconds while the load
//! ramps over 10 s, so each implicit stage is a nonlinear steady solve with
//! Forchheimer's √|H|-like flux. Undamped simplified Newton oscillated on
//! it and the run never ended (k0R = 1e-8) or took 7,349 steps with 4,548
//! rejected (3e-10).

mod common;
use common::*;

#[test]
fn high_conductivity_forchheimer_finishes_in_few_steps() {
    for k in ["1e-8", "4e-9", "2e-9", "3e-10"] {
        let r = run_ok(&paper_setup(&[("conductivity.k0R", k)]));
        let s = &r.stats;
        println!(
            "k0R = {k}: {} steps, {} rejected, {} Newton",
            s.steps, s.rejected_steps, s.newton_iterations
        );
        // Measured: ≤ 117 steps and ≤ 27 rejections (1e-8). With one
        // fresh Newton matrix per stalled stage, 586 steps (305 rejected).
        assert!(s.steps < 600 && s.rejected_steps < 300, "k0R = {k}: {s:?}");
        // Every value is finite, and the outflow bounded by what the ramp
        // can squeeze out (L·|dε/dt| of the drained column is 5e-5 m/s).
        let peak = r
            .history
            .iter()
            .map(|h| h.top_outflow.abs())
            .fold(0.0, f64::max);
        assert!(
            peak.is_finite() && peak < 1e-3,
            "k0R = {k}: peak outflow {peak:e} m/s"
        );
        assert!(r
            .history
            .iter()
            .all(|h| h.p_bottom.is_finite() && h.mean_f.is_finite()));
    }
}

#[test]
fn quasi_static_outflow_follows_the_loading_rate() {
    // At k0R = 3e-10 the column drains about as fast as it is loaded:
    // during the ramp the outflow is L·dε/dt of the drained column, which
    // falls smoothly from 4.7e-5 to 3.1e-5 m/s as J, k0 and the drained
    // modulus change (a run forced to 0.05 s steps gives the same range),
    // and is never an inflow. Before the damped Newton this case took
    // 7,349 steps.
    for flow in ["darcy", "forchheimer"] {
        let r = run_ok(&paper_setup(&[
            ("model.flow", flow),
            ("conductivity.k0R", "3e-10"),
        ]));
        let ramp: Vec<f64> = r
            .history
            .iter()
            .filter(|h| h.t > 1.0 && h.t < 9.5)
            .map(|h| h.top_outflow)
            .collect();
        let (lo, hi) = ramp
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &q| (a.min(q), b.max(q)));
        println!("{flow}: outflow during the ramp in [{lo:e}, {hi:e}]");
        // Measured [3.09e-5, 4.77e-5] (Darcy) and [3.10e-5, 4.76e-5]
        // (Tek) against [3.08e-5, 4.76e-5] with 0.05 s steps: 5% bounds
        // around that. Without the outflow's own error test the top cell
        // of 38 nm gave a +35% spike (Tek, 2.8 s).
        assert!(lo > 2.9e-5 && hi < 5.0e-5, "{flow}: [{lo:e}, {hi:e}]");
        // The outflow decreases during the ramp; a sawtooth is integration
        // error. Measured: none (each step's outflow falls).
        let rises = ramp.windows(2).filter(|w| w[1] > w[0] * 1.05).count();
        assert!(rises == 0, "{flow}: {rises} rises in {ramp:?}");
        // After the ramp it decays to ~0; noise there stays below the
        // 1e-3-of-peak floor the comparisons use.
        assert!(r.history.iter().all(|h| h.top_outflow > -1e-3 * hi));
    }
}

#[test]
fn quasi_static_outflow_is_right_at_every_output_time() {
    // Where the column drains as fast as it is loaded (consolidation time
    // 1e-2 s at k0R = 1e-9, 1e-4 s at 1e-7, against a 10 s ramp), the
    // top-face flux is a huge k times a pressure drop of mPa. Taken from
    // that flux, the outflow of two refined runs differed 23-fold at 1e-7,
    // and the default was 3-7% off at 1e-9..1e-8. The volume balance
    // −Σ V_j J̇_j (J̇ from the integrator) is well conditioned there.
    use biphasic::confined1d::history_errors;
    let times: Vec<f64> = (1..=200).map(|i| 0.5 * i as f64).collect();
    let set = format!(
        "[{}]",
        times
            .iter()
            .map(|t| t.to_string())
            .collect::<Vec<_>>()
            .join(",")
    );
    for flow in ["darcy", "forchheimer"] {
        for k in ["1e-9", "1e-7"] {
            let base = [
                ("model.flow", flow),
                ("conductivity.k0R", k),
                ("output.times", set.as_str()),
            ];
            let d = run_ok(&paper_setup(&base));
            let fine: Vec<_> = base
                .iter()
                .copied()
                .chain([("discretisation.nodes", "801"), ("time.rtol", "1e-10")])
                .collect();
            let r = run_ok(&paper_setup(&fine));
            let e = history_errors(&d.history, &r.history, &times);
            let (column, worst) = e.worst_relative();
            println!(
                "{flow} k0R = {k}: worst {column} {worst:.1e}, outflow {:.1e}",
                e.top_outflow.0
            );
            // The 0.5% at every output time (outflow floored at 1e-3
            // of its peak). Measured ≤ 1.1e-5 for the outflow.
            assert!(worst < 5e-3, "{flow} {k}: {column} off by {worst:.1e}");
            assert!(
                e.top_outflow.0 < 5e-3,
                "{flow} {k}: outflow {:.1e}",
                e.top_outflow.0
            );
        }
    }
}

#[test]
fn ten_thousand_nodes_without_a_storm_of_rejections() {
    let r = run_ok(&paper_setup(&[("discretisation.nodes", "10001")]));
    let s = &r.stats;
    println!(
        "10001 nodes: {} steps, {} rejected",
        s.steps, s.rejected_steps
    );
    // Measured 81 steps, 6 rejected (it was 2,836 rejected, bunched at t_ramp).
    assert!(s.rejected_steps < 40, "{s:?}");
    // The answer agrees with the default grid to its discretisation error
    // (with the fixed grading of 1000 the 1.4 nm top cell left the outflow
    // at the end of the ramp 34% off).
    let d = run_ok(&paper_setup(&[]));
    let e = biphasic::confined1d::history_errors(&d.history, &r.history, &[10.0, 100.0]);
    assert!(e.worst_relative().1 < 5e-3, "{e:?}");
}
