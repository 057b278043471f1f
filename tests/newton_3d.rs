//! Newton converges quadratically on a Forchheimer case: the system-level
//! check that the consistent tangent is the derivative of the residual.

mod common;
use biphasic::physics::element::History;
use biphasic::physics::Problem3d;

#[test]
fn quadratic_convergence_on_forchheimer() {
    // Full Newton on the consistent tangent (LU): the defaults, modified
    // Newton on a symmetric approximation (LDLᵀ), converge linearly on purpose.
    let mut pb = Problem3d::new(common::cylinder_setup(&[
        ("solver.newton", "full"),
        ("solver.linear", "lu"),
    ]))
    .unwrap();
    // One backward-Euler step of 5 s from rest, half-way up the ramp:
    // a strongly nonlinear step (f ≈ 0.8 at the top).
    let x0 = vec![0.0; pb.n];
    let mut x = x0.clone();
    pb.apply_prescribed(&mut x, 5.0);
    pb.newton(&mut x, &x0, &x0, &History::backward_euler(5.0), 5.0)
        .unwrap();
    let r: Vec<f64> = pb.newton_log.iter().map(|(u, p)| u.max(*p)).collect();
    println!("normalised residuals: {r:?}");
    let rates: Vec<f64> = r
        .windows(3)
        .map(|w| (w[2] / w[1]).ln() / (w[1] / w[0]).ln())
        .collect();
    println!("observed orders log(r_k+1/r_k)/log(r_k/r_k-1): {rates:?}");
    // Quadratic: the last full step's order ≈ 2 (a modified Newton or a
    // wrong tangent block gives ≈ 1). Accept ≥ 1.6 for the pre-asymptotic
    // start and the round-off floor.
    let best = rates.iter().cloned().fold(0.0, f64::max);
    assert!(best > 1.6, "no quadratic rate: {rates:?}");
    assert!(*r.last().unwrap() < 1e-10);
}
