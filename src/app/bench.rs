//! `biphasic bench` (the 1D study: time and accuracy against a converged
//! reference) and `biphasic bench-3d` (the 3D cylinder against the 1D
//! column).

use super::sweep::run_overrides;
use crate::case::{self};
use crate::confined1d::{self, Setup};
use crate::error::{Error, Result};
use crate::material::NamedBeta;
use crate::report::Reporter;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// The bench's reference discretisation: far finer in space and time than
/// any default, so its own error is well below the targets.
pub const REFERENCE: [(&str, &str); 3] = [
    ("discretisation.nodes", "2401"),
    ("discretisation.grading", "100"),
    ("time.rtol", "1e-8"),
];

/// What "right at defaults" means for a history column (issue 7): 0.5%
/// relative (with the floors of `confined1d::compare`), and 2e-4 in J.
pub const BENCH_TOLERANCE: f64 = 5e-3;
pub const BENCH_J_TOLERANCE: f64 = 2e-4;

pub fn bench(path: &Path, repeat: usize, set: &[(String, String)]) -> Result<()> {
    let text = case::read_text(path)?;
    let build = |law: &str, k: f64, extra: &[(String, String)]| -> Result<Setup> {
        let o = run_overrides(extra, law, Some(k));
        case::parse_case(&text, path, &o)?.setup(path)
    };
    let mut study = Vec::new();
    for k in [1e-15, 1e-13] {
        for l in NamedBeta::ALL {
            study.push((l.name(), k, build(l.name(), k, set)?));
        }
    }
    let fine: Vec<(String, String)> = set
        .iter()
        .cloned()
        .chain(
            REFERENCE
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string())),
        )
        .collect();
    let reference: Vec<confined1d::Run> = study
        .par_iter()
        .map(|(l, k, _)| build(l, *k, &fine).map(|s| confined1d::run(&s)))
        .collect::<Result<_>>()?;

    println!(
        "biphasic bench: {} ({} runs), {} threads, best of {repeat}",
        path.display(),
        study.len(),
        rayon::current_num_threads()
    );
    let mut best_serial = f64::INFINITY;
    let mut best_parallel = f64::INFINITY;
    let mut runs = Vec::new();
    for _ in 0..repeat {
        let t = std::time::Instant::now();
        runs = study.iter().map(|(_, _, s)| confined1d::run(s)).collect();
        best_serial = best_serial.min(t.elapsed().as_secs_f64());
        let t = std::time::Instant::now();
        let par: Vec<_> = study
            .par_iter()
            .map(|(_, _, s)| confined1d::run(s))
            .collect();
        best_parallel = best_parallel.min(t.elapsed().as_secs_f64());
        drop(par);
    }
    let times = |s: &Setup| {
        let mut t: Vec<f64> = s
            .output_times
            .iter()
            .copied()
            .filter(|&t| t > 0.0)
            .collect();
        t.push(s.t_end);
        t.sort_by(f64::total_cmp);
        t.dedup();
        t
    };
    println!(
        "errors: the largest over the output times {:?} s against the reference ({}), relative (J absolute)",
        times(&study[0].2),
        REFERENCE.iter().map(|(k, v)| format!("{k} = {v}")).collect::<Vec<_>>().join(", ")
    );
    println!(
        "{:<16} {:>6} {:>8} {:>6} {:>4} {:>6} {:>8} {:>11} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "beta_law", "k0r", "wall_ms", "steps", "rej", "newton", "mean_f", "mean_beta",
        "u_top", "outflow", "psc_bot", "J_bot", "p_bot", "mean_f", "mean_b"
    );
    let mut worst = confined1d::HistoryErrors::default();
    let mut worst_means: f64 = 0.0;
    let mut worst_where = (0.0f64, String::new());
    let mut worst_profile = (0.0f64, String::new());
    for (((l, k, s), r), rf) in study.iter().zip(&runs).zip(&reference) {
        if let Some(e) = r.failure.as_ref().or(rf.failure.as_ref()) {
            return Err(Error::BenchRun {
                run: format!("{l}, k0R = {k:e}"),
                reason: e.to_string(),
            });
        }
        let e = confined1d::history_errors(&r.history, &rf.history, &times(s));
        let (column, err, t) = confined1d::profile_errors(&r.profiles, &r.z, &rf.profiles, &rf.z);
        if err > worst_profile.0 {
            worst_profile = (err, format!("{column} of {l}, k0R = {k:e}, at t = {t} s"));
        }
        let mut line = format!(
            "{:<16} {:>6.0e} {:>8.3} {:>6} {:>4} {:>6} {:>8.5} {:>11.5e}",
            l,
            k,
            r.wall_seconds * 1e3,
            r.stats.steps,
            r.stats.rejected_steps,
            r.stats.newton_iterations,
            r.mean_f,
            r.mean_beta.unwrap_or(f64::NAN),
        );
        for (_, err, _) in e.columns() {
            let _ = write!(line, " {err:>8.1e}");
        }
        worst.max_with(&e);
        let (column, rel, t) = e.worst_relative_at();
        if rel > worst_where.0 {
            worst_where = (rel, format!("{column} of {l}, k0R = {k:e}, at t = {t} s"));
        }
        println!("{line}");
        // The time means over [0, t_end] too (MODEL §7.2).
        let dev_f = (r.mean_f - rf.mean_f).abs() / rf.mean_f;
        let dev_b = match (r.mean_beta, rf.mean_beta) {
            (Some(a), Some(b)) => (a - b).abs() / b,
            _ => 0.0,
        };
        worst_means = worst_means.max(dev_f).max(dev_b);
    }
    println!(
        "total: {:.1} ms serial, {:.1} ms parallel",
        best_serial * 1e3,
        best_parallel * 1e3
    );
    let rel = worst.worst_relative().1;
    println!("largest relative error of the time means <f>, <beta>: {worst_means:.1e}");
    println!(
        "largest error of a history column over the study: {rel:.1e} ({}), J {:.1e}: {}",
        worst_where.1,
        worst.j_bottom.0,
        if rel <= BENCH_TOLERANCE && worst.j_bottom.0 <= BENCH_J_TOLERANCE {
            "within 0.5% (J within 2e-4)"
        } else {
            "NOT within 0.5% (J 2e-4) of the reference"
        }
    );
    // Profiles: J absolute, the rest relative to the column's largest value.
    println!(
        "largest error of a profile column over the study: {:.1e} ({}): {}",
        worst_profile.0,
        worst_profile.1,
        if worst_profile.0 <= BENCH_TOLERANCE {
            "within 0.5%"
        } else {
            "NOT within 0.5% of the reference"
        }
    );
    Ok(())
}

/// The output times at which `bench-3d` compares 3D with 1D (s): the ramp,
/// its kink and the hold.
pub const BENCH_3D_TIMES: [f64; 6] = [1.0, 5.0, 10.0, 20.0, 50.0, 100.0];

/// `flow`: one flow model, or both (Tek's Forchheimer, then Darcy). With
/// `-v` every step is reported as it is taken: a big mesh runs for an hour.
pub fn bench_3d(
    mesh: Option<&Path>,
    flow: Option<&str>,
    set: &[(String, String)],
    report: &mut Reporter,
) -> Result<()> {
    // Under mpirun every rank runs the 3D solve with the others (and the
    // cheap 1D reference alone); rank 0 prints.
    // bench-3d sets the flow itself: a `--set model.flow` would be
    // overridden without a word.
    if set.iter().any(|(k, _)| k == "model.flow") {
        return Err(Error::Argument {
            argument: "--set model.flow".into(),
            message: "bench-3d runs both flow models, or the one `--flow` names".into(),
        });
    }
    let world = crate::parallel::world();
    macro_rules! say {
        ($($t:tt)*) => {
            if world.is_root() {
                println!($($t)*)
            }
        };
    }
    let case3 = Path::new("cases/paper/cylinder_confined.toml");
    let case1 = Path::new("cases/paper/confined_1d.toml");
    let times = format!("[{}]", BENCH_3D_TIMES.map(|t| format!("{t:.1}")).join(", "));
    say!(
        "biphasic bench-3d: {} on {}, {}{} thread(s)",
        case3.display(),
        mesh.map_or("the case's mesh".into(), |m| m.display().to_string()),
        if world.size > 1 {
            format!("{} MPI processes × ", world.size)
        } else {
            String::new()
        },
        rayon::current_num_threads()
    );
    say!(
        "errors against the 1D column (641 nodes, rtol 1e-8): u_top relative to the 1D value, the outflow\n\
         to max(|Q|, 1% of its peak), p(0) and psc(0) to max(|.|, 1% of the load); J(0) and <f> absolute"
    );
    let flows = match flow {
        Some(f) => vec![f],
        None => vec!["forchheimer", "darcy"],
    };
    for flow in flows {
        let mut o = set.to_vec();
        o.push(("model.flow".into(), flow.into()));
        if let Some(mesh) = mesh {
            let abs = std::fs::canonicalize(mesh).map_err(|e| Error::io(mesh, e))?;
            o.push(("mesh.file".into(), format!("\"{}\"", abs.display())));
        }
        o.push(("output.times".into(), times.clone()));
        let loaded = case::load(case3, &o)?;
        let setup = loaded.case.setup_3d(case3)?;
        if world.size > 1 && setup.controls.linear != crate::solver::sparse::LinearKind::Petsc {
            return Err(Error::Argument {
                argument: "--set solver.linear".into(),
                message: format!(
                    "an MPI run ({} processes) needs \"petsc\": the direct solvers run in one process",
                    world.size
                ),
            });
        }
        crate::app::run3d::reset_peak_memory();
        let mut pb = crate::physics::Problem3d::new(setup)?;
        let clock = std::time::Instant::now();
        let mut on_step = |row: Option<&crate::physics::stepping::Row3d>,
                           s: &crate::physics::stepping::Stats3d| {
            report.detail(match row {
                Some(row) => format!(
                    "{flow} step {:>4}: t = {:.4e} s, dt = {:.2e} s, {} Newton ({} in all), {:.0} s",
                    s.steps,
                    row.row.t,
                    row.dt,
                    row.newton,
                    s.newton_iterations,
                    clock.elapsed().as_secs_f64()
                ),
                None => format!("{flow} step rejected ({} so far)", s.rejected_steps),
            })
        };
        let run = crate::physics::stepping::run(&mut pb, &mut |_, _, _, _| Ok(()), &mut on_step);
        if let Some(e) = run.failure {
            return Err(e);
        }
        // Reference: the 1D column with the same material and load keys,
        // converged far beyond the 3D mesh (issue 7's reference).
        let mut o1: Vec<(String, String)> = set
            .iter()
            .filter(|(k, _)| {
                !k.starts_with("solver.") && !k.starts_with("mesh.") && k != "time.rtol"
            })
            .cloned()
            .collect();
        o1.extend([
            ("model.flow".into(), flow.into()),
            ("discretisation.nodes".into(), "641".into()),
            ("time.rtol".into(), "1e-8".into()),
            ("output.times".into(), times.clone()),
        ]);
        let r1 = confined1d::run(&case::load(case1, &o1)?.case.setup(case1)?);
        if let Some(e) = r1.failure {
            return Err(e);
        }
        let s = &run.stats;
        let peak = crate::app::run3d::peak_memory_all_ranks()?;
        say!(
            "\n{flow}: {} unknowns, {} steps ({} rejected), {} Newton, {} factorizations{}, {} Krylov iterations; assembly {:.1} s, factor {:.1} s, solve {:.1} s, wall {:.1} s, peak {:.0} MiB{}{}",
            pb.n, s.steps, s.rejected_steps, s.newton_iterations, s.factorizations, factor_size(pb.linear.stats()), s.krylov_iterations, s.assembly_seconds, s.factor_seconds, s.solve_seconds, run.wall_seconds,
            peak.unwrap_or(f64::NAN),
            if world.size > 1 { " (all ranks)" } else { "" },
            pb.linear_fallback.as_ref().map_or(String::new(), |w| format!("\n  linear solver fell back to LU: {w}"))
        );
        say!(
            "{:>7} {:>9} {:>9} {:>9} {:>9} {:>10} {:>10}",
            "t (s)",
            "u_top",
            "outflow",
            "p(0)",
            "psc(0)",
            "J(0)",
            "<f>"
        );
        let peak = r1
            .history
            .iter()
            .map(|r| r.top_outflow.abs())
            .fold(0.0, f64::max);
        let mut worst = [0.0f64; 6];
        for &t in &BENCH_3D_TIMES {
            let find3 = run.history.iter().find(|r| (r.row.t - t).abs() < 1e-9 * t);
            let find1 = r1.history.iter().find(|r| (r.t - t).abs() < 1e-9 * t);
            let (Some(a), Some(b)) = (find3.map(|r| &r.row), find1) else {
                continue;
            };
            let rel = |x: f64, y: f64, s: f64| (x - y) / s;
            let e = [
                rel(
                    a.top_displacement,
                    b.top_displacement,
                    b.top_displacement.abs(),
                ),
                rel(
                    a.top_outflow,
                    b.top_outflow,
                    b.top_outflow.abs().max(0.01 * peak),
                ),
                rel(
                    a.p_bottom,
                    b.p_bottom,
                    b.p_bottom.abs().max(0.01 * b.load.abs()),
                ),
                rel(
                    a.psc_bottom,
                    b.psc_bottom,
                    b.psc_bottom.abs().max(0.01 * b.load.abs()),
                ),
                a.j_bottom - b.j_bottom,
                a.mean_f - b.mean_f,
            ];
            for (w, v) in worst.iter_mut().zip(&e) {
                *w = w.max(v.abs());
            }
            let pc = |v: f64| format!("{:+.3}%", 100.0 * v);
            say!(
                "{t:>7} {:>9} {:>9} {:>9} {:>9} {:>+10.2e} {:>+10.2e}",
                pc(e[0]),
                pc(e[1]),
                pc(e[2]),
                pc(e[3]),
                e[4],
                e[5]
            );
        }
        let pc = |v: f64| format!("{:.3}%", 100.0 * v);
        say!(
            "{:>7} {:>9} {:>9} {:>9} {:>9} {:>10.2e} {:>10.2e}",
            "worst",
            pc(worst[0]),
            pc(worst[1]),
            pc(worst[2]),
            pc(worst[3]),
            worst[4],
            worst[5]
        );
    }
    Ok(())
}

/// The LDLᵀ factor's size and ordering, for the benchmark line ("" otherwise).
fn factor_size(s: &crate::solver::sparse::LinearStats) -> String {
    if s.factor_nonzeros == 0 {
        return String::new();
    }
    let precision = match s.precision {
        Some(crate::solver::sparse::Precision::Single) => ", single precision, refined in double",
        _ => "",
    };
    format!(
        " ({:.1}M stored in L, {}{precision})",
        s.factor_nonzeros as f64 / 1e6,
        s.ordering
    )
}
