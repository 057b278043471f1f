//! Result files. Every file is written to a temporary name in the target
//! folder and renamed into place, so a reader never sees half a file.

use crate::confined1d::{HistoryRow, Profile, Run};
use crate::error::{Error, Result};
use std::path::Path;

/// Create the output folder `out`, or accept it if it is one. A file of
/// that name is an error that says so (it was "File exists (os error 17)").
pub fn output_folder(out: &Path) -> Result<()> {
    if out.exists() && !out.is_dir() {
        return Err(Error::io(
            out,
            std::io::Error::new(
                std::io::ErrorKind::AlreadyExists,
                "exists and is not a folder: give --out a folder path",
            ),
        ));
    }
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))
}

/// Write `contents` to `path` atomically (temp file in the same folder, then
/// rename). On failure the temp file is removed: a full disk left a
/// truncated `.history.csv.tmpPID` behind.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    // Unique per process and per call: threads of one sweep share the PID.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!(".{name}.tmp{}-{call}", std::process::id()));
    if let Err(e) = std::fs::write(&tmp, contents) {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

/// Append `x` in the shortest round-trip digits, in scientific form like
/// `{:e}` (`1.5e-7`, `0e0`), nothing for `None`. The digits come from ryu:
/// `{:e}` cost the 1D run a tenth of its time.
pub fn push_num(s: &mut String, x: Option<f64>) {
    let Some(v) = x else { return };
    if !v.is_finite() {
        s.push_str(if v.is_nan() {
            "NaN"
        } else if v > 0.0 {
            "inf"
        } else {
            "-inf"
        });
        return;
    }
    // −0 (the load at t = 0 of a compressive curve, −1 × 0) reads as a
    // sign where there is none.
    let v = if v == 0.0 { 0.0 } else { v };
    let mut buffer = ryu::Buffer::new();
    let text = buffer.format_finite(v);
    let (sign, body) = match text.strip_prefix('-') {
        Some(b) => ("-", b),
        None => ("", text),
    };
    s.push_str(sign);
    if body.contains('e') {
        s.push_str(body);
        return;
    }
    // Decimal form "int.frac": the significant digits and the exponent,
    // without allocating (this runs for every number written).
    let (int, frac) = body.split_once('.').unwrap_or((body, ""));
    let mut sig = [0u8; 40];
    let (mut count, mut first) = (0usize, None);
    for (pos, &d) in int.as_bytes().iter().chain(frac.as_bytes()).enumerate() {
        if first.is_none() {
            if d == b'0' {
                continue;
            }
            first = Some(pos);
        }
        if count < sig.len() {
            sig[count] = d;
            count += 1;
        }
    }
    let Some(first) = first else {
        s.push_str("0e0");
        return;
    };
    while count > 1 && sig[count - 1] == b'0' {
        count -= 1;
    }
    s.push(sig[0] as char);
    if count > 1 {
        s.push('.');
        sig[1..count].iter().for_each(|&d| s.push(d as char));
    }
    s.push('e');
    let exponent = int.len() as i64 - 1 - first as i64;
    if exponent < 0 {
        s.push('-');
    }
    let e = exponent.unsigned_abs();
    if e >= 100 {
        s.push((b'0' + (e / 100) as u8) as char);
    }
    if e >= 10 {
        s.push((b'0' + (e / 10 % 10) as u8) as char);
    }
    s.push((b'0' + (e % 10) as u8) as char);
}

#[cfg(test)]
mod number_tests {
    use super::push_num;

    #[test]
    fn numbers_read_back_and_look_like_std() {
        for v in [
            0.0,
            -0.0,
            1.0,
            -2.5,
            1e-5,
            9.999999999999999e-5,
            2066559086936604.0,
            123.456,
            1e300,
            -1e-300,
            5e-324,
            0.1 + 0.2,
        ] {
            let mut s = String::new();
            push_num(&mut s, Some(v));
            assert_eq!(s.parse::<f64>().unwrap(), v, "{s}");
            if v != 0.0 {
                assert_eq!(s, format!("{v:e}"), "{v}");
            }
        }
        let mut s = String::new();
        push_num(&mut s, None);
        push_num(&mut s, Some(f64::NAN));
        assert_eq!(s, "NaN");
    }
}

/// One CSV line of numbers.
fn push_row(s: &mut String, cols: &[f64], last: Option<f64>) {
    for &v in cols {
        push_num(s, Some(v));
        s.push(',');
    }
    push_num(s, last);
    s.push('\n');
}

pub const PROFILES_HEADER: &str = "t,Z,J,psc,p,zeta,Q,f,beta";

pub fn profiles_csv(profiles: &[Profile], z: &[f64]) -> String {
    let mut s = String::from(PROFILES_HEADER);
    s.push('\n');
    for p in profiles {
        for j in 0..z.len() {
            let beta = p.beta.get(j).copied();
            let cols = [
                p.t, z[j], p.J[j], p.psc[j], p.p[j], p.zeta[j], p.Q[j], p.f[j],
            ];
            push_row(&mut s, &cols, beta);
        }
    }
    s
}

/// The quantities that sweeps and summaries report about one run.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Figures {
    pub mean_f: f64,
    pub mean_beta: Option<f64>,
    pub top_outflow_peak: f64,
    pub top_displacement_end: f64,
    pub j_bottom_end: f64,
    pub psc_bottom_end: f64,
    pub p_bottom_end: f64,
    /// the time of the last row (t_end unless the run stopped early)
    pub t_reached: f64,
}

impl Figures {
    pub fn of(run: &Run) -> Self {
        Self::of_history(run.mean_f, run.mean_beta, &run.history)
    }

    /// The figures of a 3D run (its rows carry the same columns).
    pub fn of_3d(run: &crate::physics::stepping::Run3d) -> Self {
        let rows: Vec<HistoryRow> = run.history.iter().map(|r| r.row.clone()).collect();
        Self::of_history(run.mean_f, run.mean_beta, &rows)
    }

    /// A run that produced nothing (its setup or its folder failed).
    pub fn none() -> Self {
        Self::of_history(f64::NAN, None, &[])
    }

    fn of_history(mean_f: f64, mean_beta: Option<f64>, history: &[HistoryRow]) -> Self {
        let last = history.last();
        let end = |f: fn(&HistoryRow) -> f64| last.map_or(f64::NAN, f);
        Figures {
            mean_f,
            mean_beta,
            // the value of largest magnitude, with its sign: under
            // inflow (tension) the largest signed value was the t = 0
            // row's 0 in 3D and the smallest inflow in 1D
            top_outflow_peak: history
                .iter()
                .map(|r| r.top_outflow)
                .filter(|v| v.is_finite())
                .fold(f64::NAN, |m: f64, v| {
                    if m.is_nan() || v.abs() > m.abs() {
                        v
                    } else {
                        m
                    }
                }),
            top_displacement_end: end(|r| r.top_displacement),
            j_bottom_end: end(|r| r.j_bottom),
            psc_bottom_end: end(|r| r.psc_bottom),
            p_bottom_end: end(|r| r.p_bottom),
            t_reached: last.map_or(0.0, |r| r.t),
        }
    }
}

/// Write a 1D run's history.csv, profiles.csv and summary.json into `dir`.
pub fn write_run<C: serde::Serialize>(
    dir: &Path,
    run: &Run,
    z: &[f64],
    t_end: f64,
    j_steady: Option<f64>,
    case: &C,
) -> Result<()> {
    use super::history::{status_of, write_summary, HistoryColumns, Summary};
    let history = HistoryColumns::paper().csv(run.history.iter().map(|r| (r, Vec::new())));
    write_atomic(&dir.join("history.csv"), history.as_bytes())?;
    write_atomic(
        &dir.join("profiles.csv"),
        profiles_csv(&run.profiles, z).as_bytes(),
    )?;
    let mut details = serde_json::Map::new();
    // uniform steady state J∞: the root of Psc(J) = T̄(t_end)
    details.insert("j_steady".into(), j_steady.into());
    details.insert("jacobians".into(), run.stats.jacobians.into());
    details.insert("nodes".into(), z.len().into());
    let g = &run.grid;
    details.insert(
        "grid".into(),
        serde_json::json!({
            "grading": g.grading,
            "top_cell_m": g.top_cell,
            "top_refinements": g.refinements,
            "refined_for": g.refined_for.map(|(t, cells)| serde_json::json!({"t": t, "front_cells": cells})),
            "unresolved_outputs": g.unresolved_outputs.iter()
                .map(|&(t, cells)| serde_json::json!({"t": t, "front_cells": cells}))
                .collect::<Vec<_>>(),
            "carried_outputs": g.carried_outputs.iter()
                .map(|&(t, e)| serde_json::json!({"t": t, "carried_error": e}))
                .collect::<Vec<_>>(),
            "rows_grid_limited": g.coarse_from.zip(g.coarse_until).map(|(a, b)| [a, b]),
        }),
    );
    let summary = Summary {
        status: status_of(run.failure.as_ref()),
        error: run.failure.as_ref().map(|e| e.to_string()),
        t_end,
        figures: Figures::of(run),
        steps: run.stats.steps,
        rejected_steps: run.stats.rejected_steps,
        newton_iterations: run.stats.newton_iterations,
        wall_seconds: run.wall_seconds,
        details,
        case,
    };
    write_summary(dir, &summary)
}

#[cfg(test)]
mod figure_tests {
    use super::Figures;
    use crate::confined1d::HistoryRow;

    fn with_outflow(t: f64, q: f64) -> HistoryRow {
        HistoryRow {
            t,
            load: 0.0,
            top_displacement: 0.0,
            top_outflow: q,
            psc_bottom: 0.0,
            j_bottom: 1.0,
            p_bottom: 0.0,
            mean_f: 1.0,
            mean_beta: None,
        }
    }

    #[test]
    fn the_outflow_peak_is_the_largest_in_magnitude_with_its_sign() {
        // Inflow (a column pulled): the t = 0 row's 0 was the "peak".
        let inflow = [(0.0, 0.0), (1.0, -2e-9), (2.0, -5e-9), (3.0, -1e-9)];
        let rows: Vec<_> = inflow.iter().map(|&(t, q)| with_outflow(t, q)).collect();
        let f = Figures::of_history(1.0, None, &rows);
        assert_eq!(f.top_outflow_peak, -5e-9);
        assert_eq!(f.t_reached, 3.0);
        let outflow = [(0.0, f64::NAN), (1.0, 3e-9), (2.0, -1e-9)];
        let rows: Vec<_> = outflow.iter().map(|&(t, q)| with_outflow(t, q)).collect();
        assert_eq!(Figures::of_history(1.0, None, &rows).top_outflow_peak, 3e-9);
        assert!(Figures::none().top_outflow_peak.is_nan() && Figures::none().t_reached == 0.0);
    }
}
