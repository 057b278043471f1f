//! Typed errors. Every variant names what a user needs to find the problem:
//! the file and key of a bad input, the node or time of a failed solve.
//! The CLI turns them into one readable line and an exit code
//! (see [`Error::exit_code`]).

use std::path::PathBuf;

/// Everything that can go wrong in `biphasic`.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// A case file (or a `--set` override) is malformed or out of range.
    #[error("{path}: {key}: {message}")]
    Case {
        path: PathBuf,
        key: String,
        message: String,
    },

    /// A mesh file is malformed or unsupported.
    #[error("{path}: {message}")]
    Mesh { path: PathBuf, message: String },

    /// A gmsh MSH 4 file is malformed: the section it is in (`$Nodes`, …),
    /// the line of a text file or byte of a binary one where that is known,
    /// and what was expected there. Separate fields, so that a caller (or a
    /// test) can tell where without parsing the message.
    #[error("{path}: {section}{}: {message}", .at.map(|p| format!(", {p}")).unwrap_or_default())]
    MeshSection {
        path: PathBuf,
        section: String,
        at: Option<MeshPlace>,
        message: String,
    },

    /// A sparse factorization or solve failed or lost accuracy.
    #[error("linear solver: {0}")]
    LinearSolve(String),

    /// A PETSc call returned an error (the `petsc` feature's Krylov solver).
    #[error("PETSc: {call} failed with error {code}: {message}")]
    Petsc {
        call: String,
        code: i32,
        message: String,
    },

    /// A command-line argument that clap cannot check by itself.
    #[error("{argument}: {message}")]
    Argument { argument: String, message: String },

    /// The command line is malformed where clap cannot tell (exit 2, like
    /// clap's own usage errors).
    #[error("{argument}: {message}")]
    Usage { argument: String, message: String },

    /// The solid matrix was compacted: J ≤ φsR (MODEL §1) or J ≤ 0.
    #[error("compaction at t = {t:.6e} s, {location}: J = {j:.6} ≤ phi_sR = {phi_sr} (the solid matrix cannot be compressed further; reduce the load or displacement, or check the parameters)")]
    Compaction {
        t: f64,
        location: String,
        j: f64,
        phi_sr: f64,
    },

    /// Time stepping gave up: the step size fell below its minimum.
    #[error("no convergence at t = {t:.6e} s after {step} steps: step size {dt:.3e} s fell below the minimum {dt_min:.3e} s; last failure: {reason}")]
    NoConvergence {
        t: f64,
        step: usize,
        dt: f64,
        dt_min: f64,
        reason: String,
    },
    /// SIGINT or SIGTERM stopped the run between two steps.
    #[error(
        "interrupted by signal {signal} at t = {t:.6e} s; the files hold every step up to then"
    )]
    Interrupted { signal: i32, t: f64 },
    #[error("bench run {run} failed: {reason}")]
    BenchRun { run: String, reason: String },
    /// Another rank of an MPI run failed (it printed its own error), or
    /// MPI itself did; `code` is the exit code of the rank that failed.
    #[error("MPI run: {message}")]
    Parallel { message: String, code: i32 },
}

impl Error {
    /// Exit codes documented in the README: 1 solver failure, 3 input error,
    /// 4 I/O error (2 is clap's usage error).
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Compaction { .. } | Error::NoConvergence { .. } | Error::BenchRun { .. } => 1,
            Error::Case { .. }
            | Error::Argument { .. }
            | Error::Mesh { .. }
            | Error::MeshSection { .. } => 3,
            Error::Usage { .. } => 2,
            Error::Interrupted { signal, .. } => 128 + signal,
            Error::LinearSolve(_) | Error::Petsc { .. } => 1,
            Error::Io { .. } => 4,
            Error::Parallel { code, .. } => *code,
        }
    }

    /// Shorthand for an I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

/// Where in a mesh file: a line counts for text, a byte offset for binary
/// data, where lines mean nothing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshPlace {
    Line(usize),
    Byte(usize),
}

impl std::fmt::Display for MeshPlace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MeshPlace::Line(n) => write!(f, "line {n}"),
            MeshPlace::Byte(n) => write!(f, "byte {n}"),
        }
    }
}

pub type Result<T> = std::result::Result<T, Error>;
