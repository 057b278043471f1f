//! 3D ↔ 1D (MODEL §8): the 3D cylinder under the paper's confined
//! compression reproduces the 1D column (top displacement, top outflow,
//! J and p at the bottom centre), and the error falls from the coarse to
//! the medium mesh.

mod common;
use common::*;

/// Errors of the 3D run against a tightly resolved 1D run: u_top and J(0)
/// relative to their values, the outflow relative to its peak and p(0)
/// relative to the applied load (p and the outflow decay to zero, and a
/// relative error of a vanishing quantity measures nothing).
fn errors(flow: &str, mesh: &str, t_end: f64, times: &[f64]) -> Vec<[f64; 4]> {
    let te = t_end.to_string();
    let ot = times_toml(times);
    let mesh_key = format!("\"../../meshes/{mesh}\"");
    let d3 = run_3d(cylinder_setup(&[
        ("model.flow", flow),
        ("mesh.file", &mesh_key),
        ("time.t_end", &te),
        ("output.times", &ot),
    ]));
    let d1 = run_ok(&paper_setup(&[
        ("model.flow", flow),
        ("time.t_end", &te),
        ("output.times", &ot),
        ("time.rtol", "1e-6"),
        ("discretisation.nodes", "641"),
    ]));
    times
        .iter()
        .map(|&t| {
            let (a, b) = (at3(&d3.history, t), at(&d1.history, t));
            let rel = |x: f64, y: f64, scale: f64| (x - y) / scale;
            let peak = d1.history.iter().map(|r| r.top_outflow).fold(0.0, f64::max);
            let e = [
                rel(a.top_displacement, b.top_displacement, b.top_displacement),
                rel(a.top_outflow, b.top_outflow, peak),
                rel(a.j_bottom, b.j_bottom, b.j_bottom),
                rel(a.p_bottom, b.p_bottom, b.load.abs()),
            ];
            println!("{flow} {mesh} t = {t:>5}: u_top {:+.3}%, outflow {:+.3}%, J(0) {:+.3}%, p(0) {:+.3}%", 100.0 * e[0], 100.0 * e[1], 100.0 * e[2], 100.0 * e[3]);
            e
        })
        .collect()
}

#[test]
fn coarse_cylinder_matches_the_column() {
    for flow in ["darcy", "forchheimer"] {
        let e = errors(flow, "cylinder_coarse.msh", 100.0, &[10.0, 100.0]);
        // Measured on the coarse mesh (6 graded layers): ≤ 1.2% at 10 s
        // (the boundary layer under the drained top) and ≤ 0.8% at 100 s.
        // 2% keeps a margin for platform round-off and still fails on any
        // wrong physics (Darcy vs Forchheimer differ by 25% in u_top).
        for row in &e {
            for v in row {
                assert!(v.abs() < 0.02, "{flow}: error {:.2}%", 100.0 * v);
            }
        }
    }
}

#[test]
fn error_falls_from_coarse_to_medium() {
    let coarse = errors("forchheimer", "cylinder_coarse.msh", 20.0, &[10.0, 20.0]);
    let medium = errors("forchheimer", "cylinder_medium.msh", 20.0, &[10.0, 20.0]);
    // The largest error over the output times, per quantity, must fall.
    for k in 0..4 {
        let worst = |e: &[[f64; 4]]| e.iter().map(|r| r[k].abs()).fold(0.0, f64::max);
        let (c, m) = (worst(&coarse), worst(&medium));
        assert!(
            m < c,
            "quantity {k}: medium {:.3}% is not below coarse {:.3}%",
            100.0 * m,
            100.0 * c
        );
        // The bar: within 0.5% of the 1D solver on the medium mesh.
        assert!(m < 0.005, "quantity {k}: medium error {:.3}%", 100.0 * m);
    }
}
