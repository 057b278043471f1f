//! Observed spatial order: ≈ 2 for the default conservative scheme, ≈ 1 for
//! the paper's scheme [57]–[59], both converging to the same answer.
//! Measured on the paper's Tek case (k0R = 1e-13, finite strain, f ≈ 0.77)
//! with uniform nodes and a tight time tolerance, against a 1281-node run.

mod common;
use common::*;

fn j_bottom(scheme: &str, nodes: usize) -> f64 {
    let n = nodes.to_string();
    let s = paper_setup(&[
        ("discretisation.scheme", scheme),
        ("discretisation.nodes", &n),
        ("discretisation.grading", "1"),
        ("time.rtol", "1e-7"),
    ]);
    run_ok(&s).history.last().unwrap().j_bottom
}

#[test]
fn conservative_is_second_order_paper_first_and_both_agree() {
    let reference = j_bottom("conservative", 1281);
    let levels = [21, 41, 81, 161];
    let err = |scheme: &str| -> Vec<f64> {
        levels
            .iter()
            .map(|&n| (j_bottom(scheme, n) - reference).abs())
            .collect()
    };
    let (ec, ep) = (err("conservative"), err("paper"));
    let (oc, op) = (orders(&ec), orders(&ep));
    println!("conservative errors {ec:?} orders {oc:?}");
    println!("paper        errors {ep:?} orders {op:?}");
    // Asymptotic orders measured here: 1.98–2.0 and 0.99–1.0. The bands
    // allow for pre-asymptotic drift but separate order 1 from order 2.
    for o in &oc[1..] {
        assert!((1.8..2.3).contains(o), "conservative order {o}");
    }
    for o in &op[1..] {
        assert!((0.85..1.2).contains(o), "paper order {o}");
    }
    // Same limit: the paper scheme's error keeps halving toward the
    // conservative reference (it is 2e-4 of J at 161 nodes).
    assert!(
        ep[3] < 3e-4,
        "paper scheme at 161 nodes is {:.2e} from the reference",
        ep[3]
    );
}
