//! The `biphasic` binary end to end: files written, exit codes, one-line
//! errors without backtraces, sweep output, every shipped case valid.

mod common;
use common::scratch_dir;
use std::process::Command;

fn biphasic(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_biphasic"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap()
}

/// The exit code is `code`; stderr is shown when it is not.
fn assert_exit(o: &std::process::Output, code: i32) {
    assert_eq!(
        o.status.code(),
        Some(code),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn run_writes_the_three_files() {
    let out = scratch_dir("run");
    let o = biphasic(&[
        "run",
        "cases/paper/confined_1d.toml",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "output.times=[10.0, 50.0, 100.0]",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let history = std::fs::read_to_string(out.join("history.csv")).unwrap();
    assert!(history.starts_with(
        "t,load,top_displacement,top_outflow,psc_bottom,j_bottom,p_bottom,mean_f,mean_beta\n"
    ));
    let last = history.lines().last().unwrap();
    assert!(
        last.starts_with("1e2,"),
        "history must end exactly at t_end: {last}"
    );
    for t in ["1e1,", "5e1,"] {
        assert!(
            history.lines().any(|l| l.starts_with(t)),
            "no row at output time {t}"
        );
    }
    let profiles = std::fs::read_to_string(out.join("profiles.csv")).unwrap();
    assert!(profiles.starts_with("t,Z,J,psc,p,zeta,Q,f,beta\n"));
    assert_eq!(
        profiles.lines().count(),
        1 + 3 * 161,
        "three profiles of 161 nodes"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "mean_f",
        "mean_beta",
        "t_end",
        "steps",
        "rejected_steps",
        "newton_iterations",
        "wall_seconds",
        "case",
    ] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(summary["status"], "completed");
    assert_eq!(
        summary["case"]["output"]["times"][1], 50.0,
        "the resolved case includes the override"
    );
    // No temporary files are left behind.
    assert!(std::fs::read_dir(&out).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .starts_with('.')));
}

#[test]
fn a_refined_run_writes_one_grid() {
    // Coles–Hartman at 1e-15 asked at 1e-4 s: the default grid refines its
    // top and starts again; the files hold the last grid's run alone.
    let out = scratch_dir("refined");
    let o = biphasic(&[
        "run",
        "cases/paper/confined_1d.toml",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "forchheimer.beta=\"coles-hartman\"",
        "--set",
        "conductivity.k0R=1e-15",
        "--set",
        "output.times=[1e-4, 10.0]",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(
        summary["grid"]["top_refinements"].as_u64().unwrap() >= 1,
        "{summary}"
    );
    let nodes = summary["nodes"].as_u64().unwrap() as usize;
    assert!(nodes > 161);
    let history = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let t: Vec<f64> = history
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(
        t.windows(2).all(|w| w[1] > w[0]),
        "times not increasing: {t:?}"
    );
    assert_eq!(t.len(), summary["steps"].as_u64().unwrap() as usize + 1);
    let profiles = std::fs::read_to_string(out.join("profiles.csv")).unwrap();
    assert_eq!(
        profiles.lines().count(),
        1 + 2 * nodes,
        "two profiles of {nodes} nodes"
    );
    let log = std::fs::read_to_string(out.join("run.log")).unwrap();
    assert!(log.contains("grid: the top cell refined"), "{log}");
}

#[test]
fn bad_input_is_one_line_and_exit_code_3() {
    let out = scratch_dir("bad");
    let o = biphasic(&[
        "run",
        "cases/paper/confined_1d.toml",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "solid.Hm=-1.0",
    ]);
    assert_eq!(o.status.code(), Some(3));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("cases/paper/confined_1d.toml: solid.Hm: -1 is out of range"),
        "{err}"
    );
    assert!(!err.contains("panicked") && !err.contains("backtrace"));
    assert!(
        !out.join("history.csv").exists(),
        "nothing is written for an invalid case"
    );

    let o = biphasic(&["run", "no/such/case.toml", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(4));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no/such/case.toml"));

    let o = biphasic(&[
        "run",
        "cases/paper/confined_1d.toml",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "novalue",
    ]);
    // A malformed option is a usage error, as the README's exit codes say.
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("expected KEY=VALUE"));
}

#[test]
fn compaction_is_reported_not_returned_as_a_result() {
    // 2000 kg on the sample: far beyond what the matrix can bear before J = φsR.
    let out = scratch_dir("compaction");
    let o = biphasic(&[
        "run",
        "cases/paper/confined_1d.toml",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "load.gamma=2000.0",
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("compaction") && err.contains("phi_sR = 0.2"),
        "{err}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "failed");
    assert!(summary["t_reached"].as_f64().unwrap() < 10.0);
}

#[test]
fn sweep_writes_table_and_runs() {
    let out = scratch_dir("sweep");
    let o = biphasic(&[
        "sweep",
        "cases/paper/confined_1d.toml",
        "--beta",
        "tek,jones,darcy",
        "--k0r",
        "1e-15,1e-13",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "beta_law,k0r,mean_beta,mean_f,top_outflow_peak,j_bottom_end,psc_bottom_end,status,t_reached"
    );
    assert_eq!(lines.len(), 7);
    assert!(
        lines[1..].iter().all(|l| l.ends_with(",completed,1e2")),
        "every run completed at t_end = 100 s:\n{csv}"
    );
    let darcy = lines.iter().find(|l| l.starts_with("darcy,1e-13")).unwrap();
    assert!(
        darcy.starts_with("darcy,1e-13,,1e0,"),
        "Darcy has no β and f = 1: {darcy}"
    );
    assert!(out.join("runs/tek_k0r1e-13/history.csv").exists());
    let o = biphasic(&[
        "sweep",
        "cases/paper/confined_1d.toml",
        "--beta",
        "tekk",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(3));
}

#[test]
fn every_shipped_case_validates() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases");
    let mut n = 0;
    for sub in std::fs::read_dir(&dir).unwrap() {
        for f in std::fs::read_dir(sub.unwrap().path()).unwrap() {
            let p = f.unwrap().path();
            if p.extension().is_some_and(|e| e == "toml") {
                let o = biphasic(&["check", p.to_str().unwrap()]);
                assert!(
                    o.status.success(),
                    "{}: {}",
                    p.display(),
                    String::from_utf8_lossy(&o.stderr)
                );
                n += 1;
            }
        }
    }
    assert!(n >= 5, "found only {n} cases");
}

#[test]
fn laws_lists_all_ten() {
    let o = biphasic(&["laws"]);
    let text = String::from_utf8_lossy(&o.stdout);
    for name in [
        "thauvin-mohanty",
        "jones",
        "ergun",
        "geertsma",
        "janicek-katz",
        "pascal",
        "tek",
        "coles-hartman",
        "li",
        "aminian",
    ] {
        assert!(text.contains(name), "{name}");
    }
}

#[test]
fn usage_errors_exit_2_and_a_non_utf8_case_is_invalid() {
    // `--set KEY` without a value is a usage error (it exited 3).
    let o = biphasic(&["check", "cases/paper/confined_1d.toml", "--set", "solid.Hm"]);
    assert_exit(&o, 2);
    // An empty law list (it ran zero runs and exited 0).
    let out = scratch_dir("empty-sweep");
    let o = biphasic(&[
        "sweep",
        "cases/paper/confined_1d.toml",
        "--beta",
        "",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_exit(&o, 2);
    assert!(String::from_utf8_lossy(&o.stderr).contains("no law given"));
    // A case file that is not UTF-8 is an invalid case (3), not an I/O error (4).
    let bad = out.join("latin1.toml");
    std::fs::write(&bad, b"[model]\nkind = \"confined-1d\" # \xe9\n").unwrap();
    let o = biphasic(&["check", bad.to_str().unwrap()]);
    assert_exit(&o, 3);
    assert!(String::from_utf8_lossy(&o.stderr).contains("not UTF-8"));
}

#[test]
fn an_out_that_is_a_file_is_named_and_t_end_is_reached() {
    let dir = scratch_dir("out-file");
    let file = dir.join("not-a-folder");
    std::fs::write(&file, "x").unwrap();
    let o = biphasic(&[
        "run",
        "cases/paper/confined_1d.toml",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(4));
    assert!(String::from_utf8_lossy(&o.stderr).contains("exists and is not a folder"));
    // An output time within round-off of t_end ended the run 1.4e-14 s early.
    let out = dir.join("run");
    let o = biphasic(&[
        "run",
        "cases/paper/confined_1d.toml",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "output.times=[99.99999999999999]",
        "-q",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"t_reached\": 100.0"), "{summary}");
    // Once: the summary's own field and the figures' both wrote it, and a
    // strict JSON reader refuses a repeated key (the user trial of
    // 2026-12-20).
    assert_eq!(summary.matches("\"t_reached\"").count(), 1, "{summary}");
}

/// `bench-3d --flow` runs that model alone, `-v` reports every step as it
/// is taken, and the table compares with the 1D column at every bench time
/// (the coarse cylinder: a few seconds).
#[test]
fn bench_3d_runs_one_flow_with_its_steps() {
    let o = biphasic(&[
        "bench-3d",
        "--mesh",
        "meshes/cylinder_coarse.msh",
        "--flow",
        "darcy",
        "-v",
    ]);
    assert_exit(&o, 0);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("\ndarcy: "), "{out}");
    assert!(!out.contains("forchheimer"), "{out}");
    assert!(out.contains("darcy step    1: t = "), "{out}");
    for t in ["      1 ", "     10 ", "    100 ", "  worst "] {
        assert!(out.contains(t), "no row {t:?} in\n{out}");
    }
    let o = biphasic(&["bench-3d", "--flow", "stokes"]);
    assert_exit(&o, 2);
}

#[test]
fn sweep_rows_say_how_each_run_ended_and_a_profile_is_named_so() {
    // The user trial of 2026-12-20: a failed run's row read like a result,
    // and a depth-profile case was labelled k0r = 1e-15 (its smallest
    // value), as if homogeneous.
    let out = scratch_dir("sweep-status");
    let o = biphasic(&[
        "sweep",
        "cases/paper/confined_1d.toml",
        "--beta",
        "tek",
        "--k0r",
        "1e-13",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "load.gamma=200.0",
    ]);
    assert_eq!(o.status.code(), Some(1));
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(row[7], "failed", "{csv}");
    // It compacts during the ramp (1.19 s in the trial).
    assert!(row[8].parse::<f64>().unwrap() < 10.0, "{csv}");

    let out = scratch_dir("sweep-profile");
    let o = biphasic(&[
        "sweep",
        "cases/paper/confined_1d_depth.toml",
        "--beta",
        "tek",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("runs/tek_k0r-profile/history.csv").exists());
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert!(csv.lines().nth(1).unwrap().starts_with("tek,,"), "{csv}");
}
