//! A full disk (issue 8, item 3): the run stops with exit 4 and the first
//! error, naming the file it could not write, and leaves no temporary file
//! behind (it left a truncated `.history.csv.tmpPID`). The disk is a 24 KiB
//! tmpfs mounted for the test, which needs root (as CI runs); elsewhere the
//! test says so and checks nothing.

mod common;
use common::{run_cli, scratch_dir};
use std::process::Command;

struct Mount(std::path::PathBuf);
impl Drop for Mount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_is_reported_and_leaves_no_temporary_files() {
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        eprintln!("skipped: mounting a small tmpfs needs root");
        return;
    }
    let dir = scratch_dir("full-disk");
    let ok = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=24k", "tmpfs"])
        .arg(&dir)
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    assert!(ok, "could not mount a tmpfs on {}", dir.display());
    let _mount = Mount(dir.to_path_buf());
    // Forty output times make profiles.csv ~1 MB: it cannot fit.
    let times = format!(
        "output.times=[{}]",
        (1..=40)
            .map(|i| format!("{}.0", 2 * i))
            .collect::<Vec<_>>()
            .join(",")
    );
    let (code, err, _) = run_cli(&[
        "run",
        "cases/paper/confined_1d.toml",
        "--out",
        dir.to_str().unwrap(),
        "-q",
        "--set",
        &times,
    ]);
    assert_eq!(code, Some(4), "{err}");
    assert!(
        err.contains(dir.to_str().unwrap()) && err.contains("No space left"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    let left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp"))
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
    // The lock went with the run.
    assert!(!dir.join(".biphasic.lock").exists());
}
