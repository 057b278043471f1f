//! A sweep never races (issue 8, item 3): a repeated law or k0R runs once.
//! `--beta tek,jones,tek` had two threads writing one folder, and failed
//! in about 1 run in 3 to 30 with a missing history.csv.

mod common;
use common::{run_cli, scratch_dir};

#[test]
fn a_repeated_sweep_entry_runs_once() {
    // `--beta tek,jones,tek` had two threads writing one folder; it failed
    // in about 1 run in 3 to 30 with a missing history.csv.
    for attempt in 0..5 {
        let out = scratch_dir(&format!("repeat-{attempt}"));
        let (code, err, _) = run_cli(&[
            "sweep",
            "cases/paper/confined_1d.toml",
            "--beta",
            "tek,jones,tek",
            "--k0r",
            "1e-13,1e-13,1.0e-13",
            "--out",
            out.to_str().unwrap(),
            "-q",
        ]);
        assert_eq!(code, Some(0), "{err}");
        let table = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
        assert_eq!(table.lines().count(), 3, "header and two runs:\n{table}");
    }
}
