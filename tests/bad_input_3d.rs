//! 3D bad input: a missing group, a mesh that cannot be used, compaction
//! during the solve. Each is one clear line and the right exit code.

mod common;
use common::scratch_dir;

fn run(args: &[&str]) -> (Option<i32>, String) {
    let (code, err, _) = common::run_cli(args);
    (code, err)
}

#[test]
fn missing_group_names_the_groups_there_are() {
    let out = scratch_dir("missing-group");
    let (code, err) = run(&[
        "run",
        "cases/paper/cylinder_confined.toml",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "mesh.file=\"../../meshes/square_column.msh\"",
    ]);
    assert_eq!(code, Some(3));
    assert!(
        err.contains("boundary[1].group: \"lateral\" is not a surface group of"),
        "{err}"
    );
    assert!(
        ["top", "bottom", "sides"]
            .iter()
            .all(|g| err.split("it has: ").nth(1).is_some_and(|l| l.contains(g))),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1);
}

#[test]
fn unreadable_mesh_is_reported_with_its_path() {
    let out = scratch_dir("bad-mesh");
    let (code, err) = run(&[
        "run",
        "cases/paper/cylinder_confined.toml",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "mesh.file=\"../../README.md\"",
    ]);
    assert_eq!(code, Some(3));
    assert!(err.contains("README.md: not a gmsh file"), "{err}");
}

#[test]
fn compaction_stops_the_run_with_a_diagnosis() {
    let out = scratch_dir("compaction-3d");
    let (code, err) = run(&[
        "run",
        "cases/paper/cylinder_confined.toml",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "load.gamma=2000.0",
        "--set",
        "mesh.file=\"../../meshes/cylinder_coarse.msh\"",
        "--set",
        "time.t_end=10.0",
        "--set",
        "output.times=[]",
    ]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("compaction") || err.contains("no convergence"),
        "{err}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "failed");
}
