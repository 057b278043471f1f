//! What a command tells its user: lines on stdout (unless `--quiet`), step
//! lines with `--verbose`, a progress bar on a terminal, and the same lines
//! in a log file in the output folder.

use indicatif::{ProgressBar, ProgressStyle};
use std::path::Path;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Verbosity {
    Quiet,
    #[default]
    Normal,
    Verbose,
}

pub struct Reporter {
    pub verbosity: Verbosity,
    log: Vec<String>,
    bar: Option<ProgressBar>,
    /// run.log as the run goes (see [`Reporter::log_live`])
    live: Option<std::fs::File>,
}

impl Reporter {
    pub fn new(verbosity: Verbosity) -> Self {
        Self {
            verbosity,
            log: Vec::new(),
            bar: None,
            live: None,
        }
    }

    /// From now on, every line goes to `dir/run.log` as it is made, after
    /// the lines so far.
    ///
    /// DESIGN: the log was written when the run ended, so a run killed
    /// (SIGKILL, a full machine) left none, and an hour-long 3D run could
    /// not be followed (the user trial of 2026-12-20). [`Self::write_log`]
    /// still writes the whole log atomically at the end; a write error
    /// here only stops the live copy (the end's write reports it).
    pub fn log_live(&mut self, dir: &Path) {
        if !crate::parallel::world().is_root() {
            return;
        }
        self.live = std::fs::File::create(dir.join("run.log")).ok();
        let lines = std::mem::take(&mut self.log);
        for l in &lines {
            self.append_live(l);
        }
        self.log = lines;
    }

    fn append_live(&mut self, s: &str) {
        use std::io::Write;
        if let Some(f) = &mut self.live {
            if f.write_all(s.as_bytes())
                .and_then(|()| f.write_all(b"\n"))
                .is_err()
            {
                self.live = None;
            }
        }
    }

    /// Print above the bar when it is drawn; plainly otherwise (a hidden
    /// bar, e.g. when stdout is not a terminal, swallows its println).
    fn print(&self, s: &str) {
        match &self.bar {
            Some(b) if !b.is_hidden() => b.println(s),
            _ => println!("{s}"),
        }
    }

    /// A line for the user and the log.
    pub fn line(&mut self, s: impl Into<String>) {
        let s = s.into();
        if self.verbosity != Verbosity::Quiet {
            self.print(&s);
        }
        self.append_live(&s);
        self.log.push(s);
    }

    /// A detail: printed with `--verbose`, always logged.
    pub fn detail(&mut self, s: impl Into<String>) {
        let s = s.into();
        if self.verbosity == Verbosity::Verbose {
            self.print(&s);
        }
        self.append_live(&s);
        self.log.push(s);
    }

    /// Start a progress bar over `len` units (hidden when quiet or not on a terminal).
    pub fn start_bar(&mut self, len: u64, template: &str) {
        if self.verbosity == Verbosity::Quiet {
            return;
        }
        let bar = ProgressBar::new(len);
        let style = ProgressStyle::with_template(template)
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
        bar.set_style(style);
        self.bar = Some(bar);
    }

    pub fn bar(&self) -> Option<&ProgressBar> {
        self.bar.as_ref()
    }

    pub fn finish_bar(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }

    /// Write the log to `dir/run.log` (atomically).
    pub fn write_log(&self, dir: &Path) -> crate::error::Result<()> {
        // In an MPI run rank 0's log is the run's (the others print nothing).
        if !crate::parallel::world().is_root() {
            return Ok(());
        }
        let mut text = self.log.join("\n");
        text.push('\n');
        let written = crate::io::write_atomic(&dir.join("run.log"), text.as_bytes());
        if written.is_ok() {
            // The whole log is in place; later lines belong to no file.
        }
        written
    }
}
