//! A run owns its output folder (issue 8, item 3, in part): a second run
//! into a busy folder stops with exit 4; a lock left by a killed run is
//! taken over; an earlier run's files are removed at start, other files are
//! left alone; the lock is gone when the run ends.

mod common;
use common::{run_cli, scratch_dir};

const LOCK: &str = ".biphasic.lock";

fn run_into(out: &std::path::Path) -> (Option<i32>, String) {
    let (code, err, _) = run_cli(&[
        "run",
        "cases/paper/confined_1d.toml",
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]);
    (code, err)
}

#[test]
fn a_busy_folder_is_refused() {
    let out = scratch_dir("busy");
    // This test process is alive: its PID in the lock makes the folder busy.
    std::fs::write(out.join(LOCK), std::process::id().to_string()).unwrap();
    let (code, err) = run_into(&out);
    assert_eq!(code, Some(4), "{err}");
    assert!(
        err.contains("busy") && err.contains(&std::process::id().to_string()),
        "{err}"
    );
    assert!(
        !out.join("history.csv").exists(),
        "a refused run wrote files"
    );
    assert!(out.join(LOCK).exists(), "the other run's lock must stay");
}

#[test]
fn a_stale_lock_is_taken_over_and_released() {
    let out = scratch_dir("stale-lock");
    // The PID of a process that has exited.
    let mut child = std::process::Command::new("true").spawn().unwrap();
    let pid = child.id();
    child.wait().unwrap();
    std::fs::write(out.join(LOCK), pid.to_string()).unwrap();
    let (code, err) = run_into(&out);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.join("history.csv").exists());
    assert!(!out.join(LOCK).exists(), "the lock outlived the run");
}

#[test]
fn an_earlier_runs_files_are_removed_and_others_kept() {
    let out = scratch_dir("stale-files");
    // What a 3D run with more output times, killed or not, left behind.
    for f in ["result_0005.vtu", "result.pvd", ".history.csv.tmp99"] {
        std::fs::write(out.join(f), "old").unwrap();
    }
    std::fs::write(
        out.join("summary.json"),
        "{\"status\": \"completed\", \"old\": true}",
    )
    .unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    // A user's own VTK file is not one of ours (only result_NNNN.vtu are).
    std::fs::write(out.join("result_final.vtu"), "mine").unwrap();
    let (code, _, _) = run_cli(&[
        "run",
        "cases/paper/confined_1d.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0));
    assert_eq!(
        std::fs::read_to_string(out.join("result_final.vtu")).unwrap(),
        "mine"
    );
    let log = std::fs::read_to_string(out.join("run.log")).unwrap();
    assert!(
        log.contains("replaced an earlier run's 3 files in"),
        "the removal is said: {log}"
    );
    // (the second run replaces the first's history, summary and log)
    let (code, err) = run_into(&out);
    assert_eq!(code, Some(0), "{err}");
    for f in ["result_0005.vtu", "result.pvd", ".history.csv.tmp99"] {
        assert!(
            !out.join(f).exists(),
            "{f} of the earlier run is still there"
        );
    }
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(!summary.contains("\"old\""), "the old summary survived");
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
}

fn sweep_into(out: &std::path::Path) -> (Option<i32>, String) {
    let (code, err, _) = run_cli(&[
        "sweep",
        "cases/paper/confined_1d.toml",
        "--beta",
        "tek",
        "--out",
        out.to_str().unwrap(),
    ]);
    (code, err)
}

#[test]
fn a_run_and_a_sweep_do_not_delete_each_others_results() {
    // The user trial of 2026-12-20: `run --out` a sweep's folder removed
    // its sweep.csv and every run under runs/ without a word.
    let out = scratch_dir("sweep-then-run");
    let (code, err) = sweep_into(&out);
    assert_eq!(code, Some(0), "{err}");
    let (code, err) = run_into(&out);
    assert_eq!(code, Some(4), "{err}");
    assert!(err.contains("holds a sweep's results"), "{err}");
    assert!(out.join("sweep.csv").exists() && out.join("runs").is_dir());
    assert!(!out.join(LOCK).exists(), "a refused run left a lock");
    // And the other way round.
    let run = scratch_dir("run-then-sweep");
    assert_eq!(run_into(&run).0, Some(0));
    let (code, err) = sweep_into(&run);
    assert_eq!(code, Some(4), "{err}");
    assert!(err.contains("holds a run's results"), "{err}");
    assert!(run.join("history.csv").exists() && !run.join("sweep.csv").exists());
}
