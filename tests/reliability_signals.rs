//! A run (3D, and 1D below) stopped by a signal keeps every accepted step (issue 8,
//! item 3, in part). SIGTERM (and SIGINT) end it between steps with exit
//! 143 (130), `status = "interrupted"` and `t_reached` in summary.json, and
//! the history up to there; after SIGKILL the summary says "running" and
//! the history, rewritten atomically at each step, is whole. Before, only
//! result.pvd and result_0000.vtu were left.

mod common;
use common::scratch_dir;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The 3D cylinder, or (`one_d`) the 1D column on 30,001 nodes: both take
/// seconds, long enough to be stopped mid-run.
fn start_run(out: &std::path::Path, one_d: bool) -> Child {
    let (case, set) = if one_d {
        ("cases/paper/confined_1d.toml", "discretisation.nodes=30001")
    } else {
        ("cases/paper/cylinder_confined.toml", "time.rtol=1e-5")
    };
    Command::new(env!("CARGO_BIN_EXE_biphasic"))
        .args([
            "run",
            case,
            "--out",
            out.to_str().unwrap(),
            "-q",
            "--set",
            set,
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Wait until the history has `rows` data rows (the run is stepping).
fn wait_for_rows(out: &std::path::Path, rows: usize) {
    let clock = Instant::now();
    while clock.elapsed() < Duration::from_secs(120) {
        if let Ok(h) = std::fs::read_to_string(out.join("history.csv")) {
            if h.lines().count() > rows {
                return;
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("the run never reached {rows} steps");
}

/// Every line has the header's number of fields and parses as numbers.
fn whole_history(out: &std::path::Path) -> Vec<Vec<f64>> {
    let h = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let mut lines = h.lines();
    let width = lines.next().unwrap().split(',').count();
    lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            assert_eq!(v.len(), width, "a broken line: {l}");
            v.iter()
                .map(|x| x.parse::<f64>().unwrap_or(f64::NAN))
                .collect()
        })
        .collect()
}

/// summary.json of a run folder, parsed (so a half-written one fails).
fn summary_of(out: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// Start a run, let it take a few steps, and send it `signal`.
fn signalled_run(name: &str, one_d: bool, signal: libc::c_int) -> (common::Scratch, Option<i32>) {
    let out = scratch_dir(name);
    let mut child = start_run(&out, one_d);
    wait_for_rows(&out, 4);
    kill(&child, signal);
    let code = child.wait().unwrap().code();
    (out, code)
}

fn kill(child: &Child, signal: libc::c_int) {
    // SAFETY: signalling our own child process.
    assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, signal) }, 0);
}

fn start(out: &std::path::Path) -> Child {
    start_run(out, false)
}

#[test]
fn sigterm_ends_a_1d_run_as_interrupted_too() {
    let (out, code) = signalled_run("sigterm-1d", true, libc::SIGTERM);
    assert_eq!(code, Some(143));
    let summary = summary_of(&out);
    assert_eq!(summary["status"], "interrupted");
    assert!(whole_history(&out).len() >= 4);
    // SIGKILL: the summary says running and the streamed history is whole.
    let (out, _) = signalled_run("sigkill-1d", true, libc::SIGKILL);
    let summary = summary_of(&out);
    assert_eq!(summary["status"], "running");
    assert!(whole_history(&out).len() >= 4);
}

#[test]
fn sigterm_ends_the_run_as_interrupted() {
    let out = scratch_dir("sigterm");
    let mut child = start(&out);
    wait_for_rows(&out, 4);
    kill(&child, libc::SIGTERM);
    let status = child.wait().unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert_eq!(status.code(), Some(143), "{err}");
    assert!(err.contains("interrupted by signal 15"), "{err}");
    let summary = summary_of(&out);
    assert_eq!(summary["status"], "interrupted");
    let t_reached = summary["t_reached"].as_f64().unwrap();
    let rows = whole_history(&out);
    assert!(rows.len() >= 4 && t_reached > 0.0 && t_reached < 100.0);
    // (serde_json reads floats to within an ulp, not exactly.)
    let last = rows.last().unwrap()[0];
    assert!(
        (last - t_reached).abs() <= 1e-12 * t_reached,
        "the history stops at {last}, the summary at {t_reached}"
    );
    // (No result.pvd yet: the first output time is 10 s.)
    assert!(out.join("run.log").exists());
    assert!(!out.join(".biphasic.lock").exists());
}

#[test]
fn after_sigkill_every_file_is_whole() {
    let (out, _) = signalled_run("sigkill", false, libc::SIGKILL);
    let summary = summary_of(&out);
    assert_eq!(summary["status"], "running");
    let rows = whole_history(&out);
    assert!(rows.len() >= 4, "{} rows", rows.len());
    // The next run into the folder takes over the dead run's lock.
    let (code, err, _) = common::run_cli(&[
        "run",
        "cases/paper/confined_1d.toml",
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(code, Some(0), "{err}");
}

#[test]
fn sigterm_ends_a_sweep_with_every_run_marked() {
    // Two runs on 200,001 nodes take ~30 s; the signal comes after 1 s.
    let out = scratch_dir("sigterm-sweep");
    let mut child = Command::new(env!("CARGO_BIN_EXE_biphasic"))
        .args([
            "sweep",
            "cases/paper/confined_1d.toml",
            "--beta",
            "tek,jones",
            "--k0r",
            "1e-13",
            "--out",
            out.to_str().unwrap(),
            "-q",
            "--set",
            "discretisation.nodes=200001",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_secs(1));
    kill(&child, libc::SIGTERM);
    assert_eq!(child.wait().unwrap().code(), Some(143));
    for law in ["tek", "jones"] {
        let s =
            std::fs::read_to_string(out.join(format!("runs/{law}_k0r1e-13/summary.json"))).unwrap();
        assert!(s.contains("\"status\": \"interrupted\""), "{law}: {s}");
    }
    // The table says so too: its rows are figures at the time reached.
    let table = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(table.lines().count(), 3, "{table}");
    for row in table.lines().skip(1) {
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(cells[7], "interrupted", "{table}");
        assert!(cells[8].parse::<f64>().unwrap() < 100.0, "{table}");
    }
}
