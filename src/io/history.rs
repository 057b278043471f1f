//! `history.csv` and `summary.json`, one writer for the 1D column and the
//! 3D solver.
//!
//! DESIGN: every run has the paper's columns (`HISTORY_HEADER`); a run adds
//! its own after them (a 3D run: the step, its Newton iterations and the
//! observables of its groups and probes). The file grows one whole line per
//! accepted step, so a killed run leaves a file whose every line is
//! complete, and the run's end replaces it atomically with the full table.
//! A value that is not finite (a column the geometry cannot define) is an
//! empty cell, which CSV readers take as missing.

use super::files::{push_num, write_atomic, Figures};
use crate::confined1d::HistoryRow;
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

pub const HISTORY_HEADER: &str =
    "t,load,top_displacement,top_outflow,psc_bottom,j_bottom,p_bottom,mean_f,mean_beta";

/// One cell of a run's own columns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cell {
    Number(f64),
    Count(usize),
}

/// The columns of one run's history.csv: the paper's, then `extra`.
#[derive(Clone, Debug, Default)]
pub struct HistoryColumns {
    pub extra: Vec<String>,
}

impl HistoryColumns {
    /// The paper's columns only (the 1D column).
    pub fn paper() -> Self {
        Self::default()
    }

    pub fn with(extra: Vec<String>) -> Self {
        Self { extra }
    }

    pub fn header(&self) -> String {
        let mut s = String::from(HISTORY_HEADER);
        for name in &self.extra {
            s.push(',');
            // A group named "side,wall" split its columns in two and
            // shifted every later one (the user trial of 2026-12-20):
            // quoted as CSV quotes, which pandas and Python's csv read.
            if name.contains([',', '"', '\n', '\r']) {
                s.push('"');
                s.push_str(&name.replace('"', "\"\""));
                s.push('"');
            } else {
                s.push_str(name);
            }
        }
        s.push('\n');
        s
    }

    /// One line: `row`'s paper columns, then `extra` (as many as named).
    pub fn push_line(&self, s: &mut String, row: &HistoryRow, extra: &[Cell]) {
        debug_assert_eq!(extra.len(), self.extra.len(), "one cell per column");
        let number = |s: &mut String, v: f64| push_num(s, v.is_finite().then_some(v));
        for v in [
            row.t,
            row.load,
            row.top_displacement,
            row.top_outflow,
            row.psc_bottom,
            row.j_bottom,
            row.p_bottom,
            row.mean_f,
        ] {
            number(s, v);
            s.push(',');
        }
        number(s, row.mean_beta.unwrap_or(f64::NAN));
        for c in extra {
            s.push(',');
            match *c {
                Cell::Number(v) => number(s, v),
                Cell::Count(n) => s.push_str(&n.to_string()),
            }
        }
        s.push('\n');
    }

    /// The whole table.
    pub fn csv<'a, I>(&self, rows: I) -> String
    where
        I: IntoIterator<Item = (&'a HistoryRow, Vec<Cell>)>,
    {
        let mut s = self.header();
        for (row, extra) in rows {
            self.push_line(&mut s, row, &extra);
        }
        s
    }
}

/// history.csv as a run goes (see the module's DESIGN note). The first
/// write error is kept and reported by the run.
pub struct HistoryStream {
    file: Option<std::fs::File>,
    path: PathBuf,
    columns: HistoryColumns,
    pub error: Option<Error>,
}

impl HistoryStream {
    pub fn create(dir: &Path, columns: HistoryColumns) -> Self {
        let mut stream = HistoryStream {
            file: None,
            path: dir.join("history.csv"),
            columns,
            error: None,
        };
        stream.start();
        stream
    }

    /// An empty file with the header (an earlier one truncated).
    fn start(&mut self) {
        match std::fs::File::create(&self.path) {
            Ok(f) => {
                self.file = Some(f);
                let header = self.columns.header();
                self.write(&header);
            }
            Err(e) => self.error = Some(Error::io(&self.path, e)),
        }
    }

    fn write(&mut self, line: &str) {
        use std::io::Write;
        if let Some(f) = &mut self.file {
            if let Err(e) = f.write_all(line.as_bytes()) {
                self.error = Some(Error::io(&self.path, e));
                self.file = None;
            }
        }
    }

    pub fn push(&mut self, row: &HistoryRow, extra: &[Cell]) {
        let mut line = String::new();
        self.columns.push_line(&mut line, row, extra);
        self.write(&line);
    }
}

/// A 1D run's rows, which it voids when it starts again on a finer grid.
impl crate::confined1d::Rows for HistoryStream {
    fn row(&mut self, row: &HistoryRow) {
        self.push(row, &[]);
    }
    fn restart(&mut self) {
        if self.error.is_none() {
            self.start();
        }
    }
}

/// `completed`, `interrupted` or `failed`.
pub fn status_of(failure: Option<&Error>) -> &'static str {
    match failure {
        None => "completed",
        Some(Error::Interrupted { .. }) => "interrupted",
        Some(_) => "failed",
    }
}

/// summary.json: what every run reports, then the mode's own counters
/// (`details`: the 1D column's grid and Jacobians, the 3D solver's
/// factorizations, timings, memory and mesh), then the case as run.
#[derive(serde::Serialize)]
pub struct Summary<'a, C: serde::Serialize> {
    /// "completed", "interrupted" or "failed"
    pub status: &'a str,
    pub error: Option<String>,
    pub t_end: f64,
    /// with `t_reached`, the last time reached (= t_end when completed)
    #[serde(flatten)]
    pub figures: Figures,
    pub steps: usize,
    pub rejected_steps: usize,
    pub newton_iterations: usize,
    pub wall_seconds: f64,
    #[serde(flatten)]
    pub details: serde_json::Map<String, serde_json::Value>,
    /// the case after overrides and defaults
    pub case: &'a C,
}

pub fn write_summary<C: serde::Serialize>(dir: &Path, summary: &Summary<'_, C>) -> Result<()> {
    let json = serde_json::to_string_pretty(summary).expect("summary serializes");
    write_atomic(&dir.join("summary.json"), json.as_bytes())
}

/// summary.json of a run that has just started: `status = "running"`, so a
/// folder whose run was killed says so.
pub fn write_running_summary<C: serde::Serialize>(dir: &Path, t_end: f64, case: &C) -> Result<()> {
    write_brief_summary(dir, "running", None, t_end, case)
}

/// summary.json of a run whose setup failed before its first step.
pub fn write_failed_summary<C: serde::Serialize>(
    dir: &Path,
    t_end: f64,
    error: &Error,
    case: &C,
) -> Result<()> {
    write_brief_summary(dir, "failed", Some(error.to_string()), t_end, case)
}

/// A summary with no step taken: its status, error, t_end and the case.
fn write_brief_summary<C: serde::Serialize>(
    dir: &Path,
    status: &str,
    error: Option<String>,
    t_end: f64,
    case: &C,
) -> Result<()> {
    let mut json = serde_json::json!({ "status": status });
    if let Some(e) = error {
        json["error"] = e.into();
    }
    json["t_end"] = t_end.into();
    json["t_reached"] = 0.0.into();
    json["case"] = serde_json::to_value(case).expect("the case serializes");
    write_atomic(
        &dir.join("summary.json"),
        serde_json::to_string_pretty(&json)
            .expect("summary serializes")
            .as_bytes(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(t: f64) -> HistoryRow {
        HistoryRow {
            t,
            load: -1e5,
            top_displacement: -1.5e-7,
            top_outflow: f64::NAN,
            psc_bottom: 0.0,
            j_bottom: 1.0,
            p_bottom: 2.5,
            mean_f: 1.0,
            mean_beta: None,
        }
    }

    #[test]
    fn one_table_for_both_modes() {
        let paper = HistoryColumns::paper();
        assert_eq!(
            paper.csv([(&row(1.0), vec![])]),
            format!("{HISTORY_HEADER}\n1e0,-1e5,-1.5e-7,,0e0,1e0,2.5e0,1e0,\n")
        );
        let three_d = HistoryColumns::with(vec!["dt".into(), "newton_iterations".into()]);
        let s = three_d.csv([(&row(2.0), vec![Cell::Number(0.5), Cell::Count(3)])]);
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines[0], format!("{HISTORY_HEADER},dt,newton_iterations"));
        assert_eq!(lines[1], "2e0,-1e5,-1.5e-7,,0e0,1e0,2.5e0,1e0,,5e-1,3");
        let odd = HistoryColumns::with(vec!["side,wall.u_z".into(), "a\"b.u_z".into()]);
        assert!(odd
            .header()
            .ends_with(",\"side,wall.u_z\",\"a\"\"b.u_z\"\n"));
    }

    #[test]
    fn a_restarted_stream_holds_only_the_new_rows() {
        use crate::confined1d::Rows;
        let dir = std::env::temp_dir().join(format!("biphasic-stream-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut stream = HistoryStream::create(&dir, HistoryColumns::paper());
        stream.row(&row(1.0));
        stream.row(&row(2.0));
        stream.restart();
        stream.row(&row(1.5));
        drop(stream);
        let text = std::fs::read_to_string(dir.join("history.csv")).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(
            text,
            format!("{HISTORY_HEADER}\n1.5e0,-1e5,-1.5e-7,,0e0,1e0,2.5e0,1e0,\n")
        );
    }
}
