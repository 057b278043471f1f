//! A run owns its output folder while it writes there.
//!
//! DESIGN: a lock file `.biphasic.lock` holding the writer's PID and its
//! start time is created with `create_new`, so two runs cannot both take
//! it; a second run into a busy folder stops with exit 4. A lock left by a
//! process that no longer exists (killed) is taken over, and so is one whose
//! PID now belongs to a process started at another time: PIDs are reused
//! (soon, in a container), and a crashed run's folder stayed "busy" for
//! whatever process got its PID (the user trial of 2026-12-20). A lock with
//! a PID alone (written by hand, or by an older biphasic) is busy while that
//! PID lives. Then the files an earlier run wrote there
//! (and only those: the names biphasic writes) are removed, so a rerun with
//! fewer output times or another law cannot leave stale results beside the
//! new ones. The lock goes when the claim is dropped.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

pub const LOCK: &str = ".biphasic.lock";

/// The claim on an output folder; dropping it releases the folder.
#[derive(Debug)]
pub struct OutputClaim {
    lock: PathBuf,
    /// how many files of an earlier run were removed (to be said)
    pub replaced: usize,
}

impl Drop for OutputClaim {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.lock);
    }
}

fn busy(out: &Path, pid: i64) -> Error {
    Error::io(
        out,
        std::io::Error::new(
            std::io::ErrorKind::WouldBlock,
            format!(
                "another biphasic run (pid {pid}) is writing to this folder; \
                 wait for it, or give another --out"
            ),
        ),
    )
}

/// Whether a process with this PID exists (signal 0 checks, sends nothing).
fn alive(pid: i64) -> bool {
    if pid <= 0 || pid > i32::MAX as i64 {
        return false;
    }
    // SAFETY: kill with signal 0 only checks for the process.
    let r = unsafe { libc::kill(pid as libc::pid_t, 0) };
    r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}

/// A process's start time (clock ticks after boot, `/proc/<pid>/stat`'s
/// 22nd field), if the system has /proc.
fn start_time(pid: i64) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The 2nd field, the command, is in parentheses and may hold spaces.
    let after = &stat[stat.rfind(')')? + 1..];
    after.split_whitespace().nth(19)?.parse().ok()
}

/// Whether the lock's content `text` ("pid" or "pid start") names a live
/// process: the same PID with the same start time, when both are known.
fn held(text: &str) -> (bool, i64) {
    let mut fields = text.split_whitespace();
    let pid: i64 = fields.next().and_then(|p| p.parse().ok()).unwrap_or(0);
    let start: Option<u64> = fields.next().and_then(|s| s.parse().ok());
    let live = alive(pid)
        && match (start, start_time(pid)) {
            (Some(written), Some(now)) => written == now,
            _ => true,
        };
    (live, pid)
}

/// Whether `name` is a file a biphasic run writes into its folder:
/// `result_NNNN.vtu`, `result_NNNN.pvtu` and `result_NNNN_pR.vtu` by
/// their digits, so a user's own `result_final.vtu` is left alone.
fn ours(name: &str) -> bool {
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let vtk = name
        .strip_prefix("result_")
        .and_then(|r| r.strip_suffix(".vtu").or_else(|| r.strip_suffix(".pvtu")))
        .is_some_and(|stem| match stem.split_once("_p") {
            Some((index, rank)) => digits(index) && digits(rank),
            None => digits(stem),
        });
    matches!(
        name,
        "history.csv" | "profiles.csv" | "summary.json" | "run.log" | "result.pvd" | "sweep.csv"
    ) || vtk
        || (name.starts_with('.') && name.contains(".tmp"))
}

/// What is to be written into an output folder: one run's files, or a
/// sweep's `sweep.csv` and `runs/`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outputs {
    Run,
    Sweep,
}

/// The other kind's results in `out`, which claiming it would delete: a
/// run into a sweep's folder removed its sweep.csv and every run under
/// runs/ without a word (the user trial of 2026-12-20).
fn other_kind(out: &Path, kind: Outputs) -> Option<&'static str> {
    let has = |name: &str| out.join(name).exists();
    match kind {
        Outputs::Run if has("sweep.csv") || out.join("runs").is_dir() => {
            Some("a sweep's results (sweep.csv, runs/), which a run here would delete")
        }
        Outputs::Sweep if has("summary.json") || has("history.csv") => {
            Some("a run's results (summary.json, history.csv), which a sweep here would delete")
        }
        _ => None,
    }
}

/// Create (or accept) `out`, take its lock, and clear an earlier run's
/// files (of the same kind: the other kind's are refused).
pub fn claim_output(out: &Path, kind: Outputs) -> Result<OutputClaim> {
    super::output_folder(out)?;
    if let Some(what) = other_kind(out, kind) {
        return Err(Error::io(
            out,
            std::io::Error::new(
                std::io::ErrorKind::AlreadyExists,
                format!("holds {what}; give another --out, or remove them first"),
            ),
        ));
    }
    let lock = out.join(LOCK);
    let me = std::process::id();
    for _ in 0..2 {
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&lock)
        {
            Ok(mut f) => {
                use std::io::Write;
                let text = match start_time(me as i64) {
                    Some(start) => format!("{me} {start}"),
                    None => me.to_string(),
                };
                f.write_all(text.as_bytes())
                    .map_err(|e| Error::io(&lock, e))?;
                let mut claim = OutputClaim { lock, replaced: 0 };
                claim.replaced = clear_earlier_run(out)?;
                return Ok(claim);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let (live, pid) = held(&std::fs::read_to_string(&lock).unwrap_or_default());
                if live {
                    return Err(busy(out, pid));
                }
                // Stale: its writer is gone. Remove it and try once more
                // (create_new still decides between two runs racing here).
                let _ = std::fs::remove_file(&lock);
            }
            Err(e) => return Err(Error::io(&lock, e)),
        }
    }
    Err(busy(out, 0))
}

/// Remove an earlier run's files from `out`; how many.
fn clear_earlier_run(out: &Path) -> Result<usize> {
    let entries = std::fs::read_dir(out).map_err(|e| Error::io(out, e))?;
    let mut removed = 0;
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let path = entry.path();
        if path.is_file() && ours(&name) {
            std::fs::remove_file(&path).map_err(|e| Error::io(&path, e))?;
            removed += !name.starts_with('.') as usize;
        } else if name == "runs" && path.is_dir() {
            // A sweep's per-run folders hold only files of ours.
            for run in std::fs::read_dir(&path)
                .map_err(|e| Error::io(&path, e))?
                .flatten()
            {
                if run.path().is_dir() {
                    removed += clear_earlier_run(&run.path())?;
                    // Emptied, it is gone too (a rerun with other laws left
                    // empty folders of the old ones); one with the user's
                    // own files in it stays.
                    let _ = std::fs::remove_dir(run.path());
                }
            }
        }
    }
    Ok(removed)
}

impl OutputClaim {
    /// The line that says an earlier run's files were replaced, if any were.
    pub fn replaced_line(&self, out: &Path) -> Option<String> {
        (self.replaced > 0).then(|| {
            format!(
                "replaced an earlier run's {} files in {}",
                self.replaced,
                out.display()
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_of_ours() {
        assert!(ours("result_0003.vtu") && ours("summary.json") && ours(".history.csv.tmp123-4"));
        assert!(ours("result_0012.pvtu") && ours("result_0012_p1.vtu"));
        assert!(!ours("notes.txt") && !ours("result.vtu.bak") && !ours(LOCK));
        assert!(!ours("result_final.vtu") && !ours("result_.vtu") && !ours("result_3_px.vtu"));
    }

    #[test]
    fn own_pid_is_alive_and_nonsense_is_not() {
        assert!(alive(std::process::id() as i64));
        assert!(!alive(0) && !alive(-5) && !alive(1 << 40));
    }

    #[test]
    fn a_reused_pid_does_not_hold_the_lock() {
        let me = std::process::id() as i64;
        let start = start_time(me).expect("Linux has /proc");
        assert_eq!(held(&format!("{me} {start}")), (true, me));
        // The same PID started at another time: another process.
        assert_eq!(held(&format!("{me} {}", start + 1)), (false, me));
        // A PID alone is held while it lives (hand-written, older locks).
        assert_eq!(held(&me.to_string()), (true, me));
        assert!(!held("").0 && !held("nonsense").0);
    }
}
