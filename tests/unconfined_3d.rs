//! Unconfined compression between rigid, frictionless, impermeable platens
//! (issue 9, protocols): the shipped `cases/protocols/unconfined_*.toml` at
//! their defaults against the linear biphasic solution of Armstrong, Lai &
//! Mow (1984), derived in `tests/common/armstrong.rs`.
//!
//! Tolerance: issue 9's 1% on the platen force (or strain) and on the
//! lateral displacement, for t ≥ 1 s. The model here is finite-strain
//! Holmes–Mow, the reference linear: at 0.1% strain they differ by O(ε),
//! ~0.1%, which leaves the rest of the 1% to the discretisation.

mod common;
use common::armstrong::Unconfined;
use common::{column, read_history, run_case_file, scratch_dir};
use std::path::Path;

const A: f64 = 2.5e-3;
const L: f64 = 2e-3;
const RAMP: f64 = 10.0;

fn disc() -> Unconfined {
    Unconfined::from_hm_nu(0.407e6, 0.2, 1e-14, A)
}

/// Run a shipped protocol case with `--set` overrides; its history as
/// (header, rows).
fn run(case: &str, name: &str, set: &[&str]) -> (Vec<String>, Vec<Vec<f64>>) {
    let out = scratch_dir(name);
    let (code, err, secs) = run_case_file(Path::new(case), &out, set);
    assert_eq!(code, Some(0), "{err}");
    println!("{case}: {secs:.1} s");
    read_history(&out)
}

/// The worst relative error of `value(row)` against `exact(t)` over the
/// rows at t ≥ 1 s (every accepted step, not only the output times).
fn worst(
    rows: &[Vec<f64>],
    t: usize,
    value: impl Fn(&[f64]) -> f64,
    exact: impl Fn(f64) -> f64,
    what: &str,
) -> f64 {
    let mut worst: f64 = 0.0;
    for r in rows.iter().filter(|r| r[t] >= 1.0) {
        let (v, e) = (value(r), exact(r[t]));
        let err = (v - e) / e.abs();
        if err.abs() > worst.abs() {
            worst = err;
            println!(
                "{what}: t = {:>7.2} s: {v:.6e} against {e:.6e} ({:+.3}%)",
                r[t],
                100.0 * err
            );
        }
    }
    worst
}

/// The platen force and the bulge of a relaxation run (the shipped 2 µm
/// ramp) within 1% of `d`'s solution from 1 s.
fn relaxation_within_one_percent(head: &[String], rows: &[Vec<f64>], d: &Unconfined) {
    let (t, fz, un) = (
        column(head, "t"),
        column(head, "top.force_z"),
        column(head, "lateral.u_n"),
    );
    let eps0 = 2e-6 / L;
    let force = worst(
        rows,
        t,
        |r| -r[fz],
        |t| d.relaxation(eps0, RAMP, t).0,
        "force",
    );
    let bulge = worst(
        rows,
        t,
        |r| r[un],
        |t| d.relaxation(eps0, RAMP, t).1,
        "u_r(a)",
    );
    assert!(force.abs() < 0.01, "force {:.3}%", 100.0 * force);
    assert!(bulge.abs() < 0.01, "u_r(a) {:.3}%", 100.0 * bulge);
}

#[test]
fn relaxation_matches_armstrong() {
    let (head, rows) = run(
        "cases/protocols/unconfined_relaxation.toml",
        "unconfined-relax",
        &[],
    );
    relaxation_within_one_percent(&head, &rows, &disc());
    let (t, fz) = (column(&head, "t"), column(&head, "top.force_z"));
    // The relaxation itself, not a constant: the force at the end of the
    // ramp is 23% above the drained one at 2000 s (Armstrong: 8.85e-3 N
    // against 7.20e-3 N).
    let at = |time: f64| rows.iter().find(|r| (r[t] - time).abs() < 1e-9).unwrap()[fz];
    assert!(at(10.0) / at(2000.0) > 1.2, "{} {}", at(10.0), at(2000.0));
}

#[test]
fn creep_matches_armstrong() {
    let (head, rows) = run(
        "cases/protocols/unconfined_creep.toml",
        "unconfined-creep",
        &[],
    );
    let (t, uz, un) = (
        column(&head, "t"),
        column(&head, "top.u_z"),
        column(&head, "lateral.u_n"),
    );
    let d = disc();
    // The case's force: the one whose drained strain is 0.1%.
    let f0 = d.youngs_drained() * std::f64::consts::PI * A * A * 1e-3;
    let strain = worst(
        &rows,
        t,
        |r| -r[uz] / L,
        |t| d.creep(f0, RAMP, t).0,
        "strain",
    );
    let bulge = worst(&rows, t, |r| r[un], |t| d.creep(f0, RAMP, t).1, "u_r(a)");
    assert!(strain.abs() < 0.01, "strain {:.3}%", 100.0 * strain);
    assert!(bulge.abs() < 0.01, "u_r(a) {:.3}%", 100.0 * bulge);
    // The top platen is impermeable: no fluid crosses it, exactly (its rim
    // vertices are drained by the lateral face, whose outflow they carry;
    // `top_outflow` once reported that as the top's, 1.67e-9 m/s at 1 s),
    // while the lateral face drains it all.
    let (q_top, q_lat) = (
        column(&head, "top_outflow"),
        column(&head, "lateral.outflow"),
    );
    assert!(rows.iter().all(|r| r[q_top] == 0.0), "top_outflow not 0");
    assert!(
        rows.iter().skip(1).any(|r| r[q_lat] > 0.0),
        "no lateral outflow"
    );
}

/// The material keys reach the protocol: another Poisson ratio and a 10×
/// larger conductivity (t_g = 154 s, so the run to 100 s sees most of the
/// relaxation) against the solution with those parameters.
#[test]
fn relaxation_follows_set_material_keys() {
    let (head, rows) = run(
        "cases/protocols/unconfined_relaxation.toml",
        "unconfined-relax-set",
        &[
            "solid.nu=0.3",
            "conductivity.k0R=1e-13",
            "time.t_end=100",
            "output.times=[1.0, 10.0, 50.0, 100.0]",
        ],
    );
    relaxation_within_one_percent(
        &head,
        &rows,
        &Unconfined::from_hm_nu(0.407e6, 0.3, 1e-13, A),
    );
    let t = column(&head, "t");
    assert_eq!(rows.last().unwrap()[t], 100.0);
}
