//! Long-time steady state (MODEL §7): J → the uniform root of Psc(J) = T̄
//! (≈ 0.801 for the paper's load) and p → 0 everywhere.

mod common;
use biphasic::confined1d::steady_j;
use common::*;

#[test]
fn column_relaxes_to_uniform_root() {
    // c = Hm k0 ≈ 4e-8 m²/s at k0R = 1e-13 (less when compressed, since k0
    // falls with J): L²/c ≈ 100 s, so 20 000 s is ≫ every time constant.
    let s = paper_setup(&[("time.t_end", "20000"), ("output.times", "[20000.0]")]);
    let j_inf = steady_j(&s).unwrap();
    assert!(
        (j_inf - 0.801).abs() < 1e-3,
        "steady J = {j_inf}, MODEL §7 says ≈ 0.801"
    );
    let r = run_ok(&s);
    let p = &r.profiles[0];
    let jmax = p.J.iter().fold(0.0f64, |a, &b| a.max((b - j_inf).abs()));
    let pmax = p.p.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    println!("max |J − J∞| = {jmax:.2e}, max |p| = {pmax:.2e} Pa");
    // Residual decay e^{−t/τ} is far below round-off; what remains is the
    // integrator's tolerance on J (1e-3 relative to J − 1 ≈ 0.2).
    assert!(jmax < 1e-4);
    assert!(pmax < 1e-4 * 1e5, "p must vanish against the 1e5 Pa load");
}
