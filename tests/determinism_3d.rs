//! Parallel assembly with a deterministic scatter: two runs, one on one
//! thread and one on two, give identical files (the elements' sums are
//! added in element order whatever the thread count). A third works each
//! element's quadrature geometry and matrix positions out at every
//! assembly instead of keeping them (what meshes do whose element data
//! would exceed 1 GB) and must give the same files too.

mod common;
use common::scratch_dir;
use std::process::Command;

#[test]
fn two_runs_write_identical_results() {
    let mut outputs = Vec::new();
    for k in 0..3 {
        let out = scratch_dir(&format!("det{k}"));
        let keep = format!("solver.keep_element_data={}", k < 2);
        let o = Command::new(env!("CARGO_BIN_EXE_biphasic"))
            .args([
                "run",
                "cases/paper/cylinder_confined.toml",
                "--out",
                out.to_str().unwrap(),
                "--set",
                "time.t_end=3.0",
                "--set",
                "output.times=[3.0]",
                "--set",
                &keep,
            ])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .env("RAYON_NUM_THREADS", if k == 0 { "1" } else { "2" })
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        outputs.push((
            std::fs::read(out.join("history.csv")).unwrap(),
            std::fs::read(out.join("result_0000.vtu")).unwrap(),
        ));
        assert!(out.join("result.pvd").exists());
        // the summary says which way the run went
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["element_data_kept"], k < 2, "{summary}");
    }
    assert!(
        outputs[0].0 == outputs[1].0,
        "history.csv differs between runs"
    );
    assert!(
        outputs[0].1 == outputs[1].1,
        "result_0000.vtu differs between runs"
    );
    assert!(
        outputs[2] == outputs[1],
        "recomputing the element data changed the results"
    );
}
