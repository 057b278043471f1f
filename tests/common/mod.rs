//! Helpers shared by the verification tests.
#![allow(dead_code)]

pub mod armstrong;
pub mod hayes;

use biphasic::case;
use biphasic::confined1d::{self, HistoryRow, Run, Setup};
use std::path::{Path, PathBuf};

pub const PAPER_CASE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/paper/confined_1d.toml");

/// `--set`-style overrides as the library takes them.
pub fn overrides(o: &[(&str, &str)]) -> Vec<(String, String)> {
    o.iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

/// Case text parsed with overrides (messages name `path`).
pub fn case_from(text: &str, path: &Path, o: &[(&str, &str)]) -> case::Case {
    case::parse_case(text, path, &overrides(o)).unwrap()
}

/// A shipped case file parsed with overrides.
fn shipped(path: &str, o: &[(&str, &str)]) -> case::Case {
    case_from(&std::fs::read_to_string(path).unwrap(), Path::new(path), o)
}

/// The shipped paper case with `--set`-style overrides, validated.
pub fn paper_setup(o: &[(&str, &str)]) -> Setup {
    shipped(PAPER_CASE, o).setup(Path::new(PAPER_CASE)).unwrap()
}

/// Run and insist that the run completed.
pub fn run_ok(setup: &Setup) -> Run {
    let r = confined1d::run(setup);
    if let Some(e) = &r.failure {
        panic!("run failed: {e} ({:?})", r.grid);
    }
    r
}

/// The history row at time `t` (an output time or breakpoint, stepped onto exactly).
pub fn at(history: &[HistoryRow], t: f64) -> &HistoryRow {
    history
        .iter()
        .find(|r| (r.t - t).abs() < 1e-9 * t.max(1.0))
        .unwrap_or_else(|| panic!("no row at t = {t}"))
}

/// A fresh, empty folder under the system temp dir, removed when it goes
/// out of scope in a test that passes. A failing test keeps it and names
/// it on stderr: its files are what one looks at then. Before, every run
/// of the suite left some 150 folders (up to 6.6 MB each) behind.
pub struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("kept {} (the test failed)", self.0.display());
        } else {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<std::ffi::OsStr> for Scratch {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.as_os_str()
    }
}

pub fn scratch_dir(name: &str) -> Scratch {
    let d = std::env::temp_dir().join(format!("biphasic-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    Scratch(d)
}

/// A case file in its own scratch folder (removed with it, see [`Scratch`]).
pub struct CaseFile {
    _dir: Scratch,
    path: PathBuf,
}

impl std::ops::Deref for CaseFile {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.path
    }
}

impl AsRef<Path> for CaseFile {
    fn as_ref(&self) -> &Path {
        &self.path
    }
}

impl AsRef<std::ffi::OsStr> for CaseFile {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.path.as_os_str()
    }
}

/// Observed order from errors at successive halvings of the cell size.
pub fn orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// A case from inline TOML text (named `inline.toml` in messages).
pub fn setup_from(text: &str, o: &[(&str, &str)]) -> Setup {
    let path = Path::new("inline.toml");
    case_from(text, path, o).setup(path).unwrap()
}

/// Linear-limit column: Darcy, constant k0R = 1e-14, Hm = 0.407 MPa, L = 2 mm.
/// `LOAD` is appended by the caller.
pub const LINEAR_BASE: &str = r#"
[model]
kind = "confined-1d"
flow = "darcy"
[solid]
law = "holmes-mow"
Hm = 0.407e6
b = 1.105
[mixture]
phi_sR = 0.2
[conductivity]
law = "constant"
k0R = 1e-14
[geometry]
L = 2e-3
[time]
t_end = 60.0
rtol = 1e-6
[output]
times = [1.0, 5.0, 20.0, 60.0]
[discretisation]
nodes = 321
"#;

pub const CYLINDER_CASE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/cases/paper/cylinder_confined.toml"
);

/// The shipped 3D cylinder case on the coarse mesh at rtol = 1e-3 (the
/// tests' fast workhorse: ~3x quicker than the shipped defaults), with
/// overrides, validated (mesh read). Overrides of `mesh.file` and
/// `time.rtol` win.
pub fn cylinder_setup(o: &[(&str, &str)]) -> biphasic::physics::Setup3d {
    let mut all = vec![
        ("mesh.file", "\"../../meshes/cylinder_coarse.msh\""),
        ("time.rtol", "1e-3"),
    ];
    all.extend_from_slice(o);
    cylinder_defaults_setup(&all)
}

/// The shipped 3D cylinder case at its own defaults, with overrides.
pub fn cylinder_defaults_setup(o: &[(&str, &str)]) -> biphasic::physics::Setup3d {
    shipped(CYLINDER_CASE, o)
        .setup_3d(Path::new(CYLINDER_CASE))
        .unwrap()
}

/// Run a 3D setup without writing files.
pub fn run_3d(setup: biphasic::physics::Setup3d) -> biphasic::physics::stepping::Run3d {
    let mut pb = biphasic::physics::Problem3d::new(setup).unwrap();
    let run = biphasic::physics::stepping::run(&mut pb, &mut |_, _, _, _| Ok(()), &mut |_, _| {});
    if let Some(e) = &run.failure {
        panic!("3D run failed: {e}");
    }
    run
}

/// The row of a 3D history at time `t` (stepped onto exactly).
pub fn at3(history: &[biphasic::physics::stepping::Row3d], t: f64) -> &HistoryRow {
    &history
        .iter()
        .find(|r| (r.row.t - t).abs() < 1e-9 * t.max(1.0))
        .unwrap_or_else(|| panic!("no 3D row at t = {t}"))
        .row
}

/// `times` as a TOML array for `output.times`.
pub fn times_toml(times: &[f64]) -> String {
    let items: Vec<String> = times.iter().map(|t| format!("{t:.1}")).collect();
    format!("[{}]", items.join(", "))
}

/// Run the `biphasic` binary from the crate root: exit code, stderr, and
/// the wall time (s) it took.
pub fn run_cli(args: &[&str]) -> (Option<i32>, String, f64) {
    let clock = std::time::Instant::now();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_biphasic"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        clock.elapsed().as_secs_f64(),
    )
}

/// `biphasic check ARGS`: its exit code and what it printed (stdout).
pub fn check_cli(args: &[&str]) -> (Option<i32>, String) {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_biphasic"))
        .arg("check")
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
    )
}

/// A seeded xorshift64* generator for the fuzz tests: deterministic, so a
/// failure names a reproducible input.
pub struct Rng(pub u64);
impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in 0..n (0 when n is 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// The `[[boundary]]` tables of confined compression: `bottom` clamped,
/// the side wall `wall` held in x and y, `top` drained; the load on the
/// top is the caller's.
pub fn confined_boundaries(wall: &str) -> String {
    format!(
        r#"
[[boundary]]
group = "bottom"
kind = "displacement"
components = ["x", "y", "z"]

[[boundary]]
group = "{wall}"
kind = "displacement"
components = ["x", "y"]

[[boundary]]
group = "top"
kind = "pressure"
"#
    )
}

/// `biphasic run` of the case file `case` into `out`, quietly, with
/// `--set KEY=VALUE` overrides.
pub fn run_case_file(case: &Path, out: &Path, set: &[&str]) -> (Option<i32>, String, f64) {
    let mut args = vec![
        "run",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ];
    for s in set {
        args.extend(["--set", s]);
    }
    run_cli(&args)
}

/// [`run_case_file`] of the shipped cylinder case on the coarse mesh.
pub fn run_coarse_cylinder(out: &Path, set: &[&str]) -> (Option<i32>, String, f64) {
    let mut all = vec!["mesh.file=\"../../meshes/cylinder_coarse.msh\""];
    all.extend_from_slice(set);
    run_case_file(Path::new("cases/paper/cylinder_confined.toml"), out, &all)
}

/// Write `text` as `case.toml` in a fresh scratch folder `name`.
pub fn write_case(name: &str, text: &str) -> CaseFile {
    let dir = scratch_dir(name);
    let path = dir.join("case.toml");
    std::fs::write(&path, text).unwrap();
    CaseFile { _dir: dir, path }
}

/// The head of a 3D case on the committed mesh `mesh` (a path under
/// meshes/): the model with `flow`, the paper's Holmes–Mow solid (ν = 0)
/// and φsR; the caller adds conductivity, load, time and boundaries.
pub fn case_head_3d(mesh: &str, flow: &str) -> String {
    let mesh = std::fs::canonicalize(mesh).unwrap();
    format!(
        r#"
[model]
kind = "3d"
flow = "{flow}"

[mesh]
file = {mesh:?}

[solid]
law = "holmes-mow"
Hm = 0.407e6
b = 1.105
nu = 0.0

[mixture]
phi_sR = 0.2
"#
    )
}

/// A run folder's history.csv: the column names and the rows (an empty
/// field, such as Darcy's mean_beta, reads as NaN).
pub fn read_history(out: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|x| x.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    (head, rows)
}

/// The index of column `name` in a history header.
pub fn column(head: &[String], name: &str) -> usize {
    head.iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {head:?}"))
}
