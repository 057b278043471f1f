//! The same run in two MPI processes (`mpirun -n 2 biphasic run …`, cargo
//! feature `petsc`) as in one: each rank assembles its half of the
//! elements and owns half of PETSc's rows (`crate::parallel`), so the
//! preconditioner differs (BoomerAMG on two blocks of rows), while every
//! linear solve still stops at Newton's forcing term and Newton at its
//! residual and correction test. The output is a `.pvtu` per output time
//! whose pieces together hold every element once.

#![cfg(feature = "petsc")]

mod common;
use common::*;
use std::path::Path;
use std::process::Command;

/// `mpirun -n 2 biphasic run …` (OpenMPI; allowed as root, as CI runs):
/// exit code and stderr. Under `timeout`: ranks that stopped agreeing
/// would wait for each other forever, and that must fail the test, not
/// hang the suite (the longest run here takes ~10 s).
fn mpirun(args: &[&str]) -> (Option<i32>, String) {
    let o = Command::new("timeout")
        .args(["300", "mpirun", "-n", "2", "--oversubscribe"])
        .arg(env!("CARGO_BIN_EXE_biphasic"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .output()
        .expect("mpirun (Debian: openmpi-bin, which libpetsc-real-dev brings)");
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

const CASE: &str = "cases/paper/cylinder_confined.toml";
const COARSE: &str = "mesh.file=\"../../meshes/cylinder_coarse.msh\"";

fn args<'a>(out: &'a str, set: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["run", CASE, "--out", out, "-q"];
    for s in set {
        a.extend(["--set", s]);
    }
    a
}

/// The value of the XML attribute `name` in the first tag that has it.
fn attribute(text: &str, name: &str) -> usize {
    let key = format!("{name}=\"");
    let at = text.find(&key).unwrap_or_else(|| panic!("no {name}")) + key.len();
    text[at..].split('"').next().unwrap().parse().unwrap()
}

#[test]
fn two_processes_give_the_answer_of_one() {
    let set = [
        COARSE,
        "solver.linear=\"petsc\"",
        "time.t_end=4",
        "output.times=[0, 2, 4]",
    ];
    let one = scratch_dir("mpi_one");
    let two = scratch_dir("mpi_two");
    let (code, err, _) = run_cli(&args(one.to_str().unwrap(), &set));
    assert_eq!(code, Some(0), "one process: {err}");
    let (code, err) = mpirun(&args(two.to_str().unwrap(), &set));
    assert_eq!(code, Some(0), "two processes: {err}");

    same_histories(&one, &two, &[2.0, 4.0]);

    // Rank 0 writes the run's files; the summary says two processes.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(two.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "completed");
    assert_eq!(summary["processes"], 2);
    // The elements are split by PT-Scotch on their dual graph: on this
    // cylinder it finds a horizontal cut of 62 shared nodes where the
    // coordinate bisection's vertical one shares 140. The bisection is
    // kept where it shares fewer, so a cut above it is a bug.
    let part = &summary["partition"];
    let shared = part["interface_nodes"].as_u64().unwrap();
    let bisection = part["bisection_interface_nodes"].as_u64().unwrap();
    assert!(
        part["method"].as_str().unwrap().starts_with("PT-Scotch") && shared < bisection,
        "{part}"
    );
    // Each tangent exchanges the values of the interface rows only (the
    // shared nodes' rows, which belong to one of the two ranks): 9,777 to
    // 10,228 of the 129,226 values here (the cut varies a little). A whole-matrix exchange, or none (the
    // answers above would then be off), fails this.
    let exchanged = &part["tangent_values_sent_received"];
    let total = exchanged[0].as_u64().unwrap() + exchanged[1].as_u64().unwrap();
    let nonzeros = summary["nonzeros"].as_u64().unwrap();
    assert!(
        total > 0 && total * 5 < nonzeros,
        "{exchanged} of {nonzeros}"
    );
    // Each rank holds the pattern of the elements that add to its rows,
    // not the whole matrix: rank 0, which owns the shared nodes' rows,
    // 95,308 of the 129,226 values here (74%; the interface is a large
    // part of this small mesh). 90% leaves room for PT-Scotch's cut to
    // vary between runs; the whole matrix fails it.
    let held = part["values_held"].as_u64().unwrap();
    assert!(
        held * 10 < nonzeros * 9,
        "rank 0 holds {held} of {nonzeros}"
    );

    // Every output time is a .pvtu in the collection, naming two pieces
    // that exist and hold all the elements once between them.
    let pvd = std::fs::read_to_string(two.join("result.pvd")).unwrap();
    let whole = std::fs::read_to_string(one.join("result_0002.vtu")).unwrap();
    let cells = attribute(&whole, "NumberOfCells");
    for k in 0..3 {
        let name = format!("result_{k:04}.pvtu");
        assert!(pvd.contains(&name), "{name} not in result.pvd:\n{pvd}");
        let pvtu = std::fs::read_to_string(two.join(&name)).unwrap();
        let mut total = 0;
        for r in 0..2 {
            let piece = format!("result_{k:04}_p{r}.vtu");
            assert!(pvtu.contains(&format!("Source=\"{piece}\"")), "{pvtu}");
            let text = std::fs::read_to_string(two.join(&piece)).unwrap();
            let n = attribute(&text, "NumberOfCells");
            // Halves, to PT-Scotch's default imbalance of 1% (and one
            // element of rounding).
            assert!(
                n * 100 >= cells * 49 && n * 100 <= cells * 51,
                "{piece}: {n} of {cells}"
            );
            total += n;
            // Each rank works out only its own elements' fields (the
            // others' are NaN in its arrays): a piece holding any other
            // element's would show NaN in a field's range.
            for range in text.split("RangeMin=\"").skip(1) {
                let value = range.split('"').next().unwrap();
                assert!(
                    value.parse::<f64>().is_ok_and(f64::is_finite),
                    "{piece}: RangeMin {value}"
                );
            }
        }
        assert_eq!(total, cells);
        for field in ["displacement", "pressure", "cauchy_stress"] {
            assert!(pvtu.contains(&format!("Name=\"{field}\"")), "{field}");
        }
    }
    assert!(!Path::new(&two).join("result_0000.vtu").exists());
}

/// The histories of two runs agree at `times` on u_top, the outflow and p(0).
fn same_histories(one: &Path, two: &Path, times: &[f64]) {
    // The step sequences may differ: compare at the output times.
    let (head, rows1) = read_history(one);
    let (_, rows2) = read_history(two);
    let row_at = |rows: &[Vec<f64>], t: f64| -> Vec<f64> {
        rows.iter()
            .find(|r| (r[0] - t).abs() < 1e-9)
            .unwrap_or_else(|| panic!("no row at t = {t}"))
            .clone()
    };
    for &t in times {
        let (a, b) = (row_at(&rows1, t), row_at(&rows2, t));
        for name in ["top_displacement", "top_outflow", "p_bottom"] {
            let c = column(&head, name);
            let rel = (a[c] - b[c]).abs() / a[c].abs();
            // Newton stops each run at a correction below 0.1 error
            // weights (rtol 1e-4): each run's algebraic error is ≤ 1e-5 of
            // the value, so two runs with different preconditioners may
            // differ by 2e-5. Measured on the default mesh over the 100 s
            // run: at most 2.1e-6 (u_top at 10 s). 5e-5 adds room for a
            // step sequence that differs by a rejection; a lost or doubled
            // element, a row summed twice or a wrong Schur block are off
            // by 1e-2 or more.
            assert!(
                rel < 5e-5,
                "{name} at t = {t}: {} vs {} ({rel:.1e})",
                a[c],
                b[c]
            );
        }
    }
}

/// A Krylov solve that fails under mpirun falls back to LU on every rank
/// at once, which needs the whole matrix on each: the tangent is then
/// added up over the ranks instead of exchanged on the interface. The
/// answer is the one-process run's. The two ranks work their elements'
/// geometry and matrix positions out at each assembly (as meshes too big
/// to keep them do), against the whole pattern after the fallback.
#[test]
fn a_failed_krylov_solve_under_mpirun_falls_back_to_lu() {
    let one = scratch_dir("mpi_fallback_one");
    let two = scratch_dir("mpi_fallback_two");
    let common = [COARSE, "time.t_end=2", "output.times=[0, 1, 2]"];
    let (code, err, _) = run_cli(&args(one.to_str().unwrap(), &common));
    assert_eq!(code, Some(0), "one process: {err}");
    let mut set = common.to_vec();
    set.extend([
        "solver.linear=\"petsc\"",
        "solver.petsc_options=\"-ksp_max_it 1\"",
        "solver.keep_element_data=false",
    ]);
    let (code, err) = mpirun(&args(two.to_str().unwrap(), &set));
    assert_eq!(code, Some(0), "two processes: {err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(two.join("summary.json")).unwrap()).unwrap();
    let why = summary["linear_fallback"].as_str().unwrap_or_default();
    assert!(why.contains("DIVERGED_ITS"), "{summary}");
    same_histories(&one, &two, &[1.0, 2.0]);
}

#[test]
fn a_direct_solver_under_mpirun_is_refused() {
    let out = scratch_dir("mpi_ldlt");
    let (code, err) = mpirun(&args(out.to_str().unwrap(), &[COARSE]));
    assert_eq!(code, Some(3), "{err}");
    assert!(
        err.contains("solver.linear") && err.contains("petsc"),
        "{err}"
    );
}

#[test]
fn a_one_dimensional_case_under_mpirun_is_refused() {
    let out = scratch_dir("mpi_1d");
    let o = out.to_str().unwrap();
    let (code, err) = mpirun(&["run", "cases/paper/confined_1d.toml", "--out", o, "-q"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("one process"), "{err}");
}

/// An element that compacts on one rank fails the step on both: the run
/// stops with the physical cause named, as in one process, and no rank is
/// left waiting.
#[test]
fn a_compaction_stops_every_rank() {
    let out = scratch_dir("mpi_compaction");
    let o = out.to_str().unwrap();
    let set = [
        COARSE,
        "solver.linear=\"petsc\"",
        "load.gamma=40",
        "load.t_ramp=1",
        "time.t_end=20",
        "output.times=[0]",
    ];
    let (code, err) = mpirun(&args(o, &set));
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("error: compaction at t = "), "{err}");
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"status\": \"failed\""), "{summary}");
}

/// A failure on rank 0 alone (its output folder is a file) ends every rank
/// with rank 0's exit code, 4, whichever rank mpirun hears from first,
/// and the error is printed once (rank 0's).
#[test]
fn a_folder_error_is_one_message_and_one_exit_code() {
    let dir = scratch_dir("mpi_folder_is_a_file");
    let file = dir.join("a_file");
    std::fs::write(&file, "not a folder").unwrap();
    let o = file.to_str().unwrap();
    // Measured before the exit code was agreed: 1 or 4 at random over ten runs.
    for _ in 0..3 {
        let (code, err) = mpirun(&args(o, &[COARSE, "solver.linear=\"petsc\""]));
        assert_eq!(code, Some(4), "{err}");
        assert_eq!(err.matches("not a folder").count(), 1, "{err}");
    }
}
