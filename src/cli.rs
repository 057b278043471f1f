//! The `biphasic` command line: parse, dispatch, report.

use crate::app::bench::{bench, bench_3d};
use crate::app::run::run_case;
use crate::app::sweep::sweep;
use crate::case;
use crate::error::{Error, Result};
use crate::report::{Reporter, Verbosity};
use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(
    name = "biphasic",
    version,
    about = "Finite-strain biphasic tissue solver with Darcy–Forchheimer flow",
    long_about = "Finite-strain biphasic (solid + fluid) tissue solver with Darcy–Forchheimer flow.\n\
                  Reproduces the confined-compression study of Grillo, Carfagna & Federico,\n\
                  \"The Darcy-Forchheimer law for modelling fluid flow in biological tissues\" (2014).",
    after_help = "Examples:\n  biphasic run cases/paper/confined_1d.toml --out results/tek\n  \
                  biphasic run cases/paper/cylinder_confined.toml --out results/cylinder\n  \
                  biphasic sweep cases/paper/confined_1d.toml --beta all,darcy --k0r 1e-15,1e-13 --out results/study\n  \
                  biphasic check cases/paper/confined_1d.toml --set forchheimer.beta=jones\n\n\
                  Exit codes: 0 success, 1 solver failure, 2 usage error, 3 bad input, 4 file error."
)]
pub struct Cli {
    /// print only errors (the log file in the output folder still gets everything)
    #[arg(short, long, global = true)]
    pub quiet: bool,
    /// print every time step
    #[arg(short, long, global = true, conflicts_with = "quiet")]
    pub verbose: bool,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run one case: 1D writes history.csv, profiles.csv, summary.json; 3D adds result.pvd + .vtu
    #[command(
        after_help = "Example:\n  biphasic run cases/paper/confined_1d.toml --out results/tek --set conductivity.k0R=1e-15"
    )]
    Run {
        /// case file (TOML)
        case: PathBuf,
        /// output folder (created if needed)
        #[arg(long)]
        out: PathBuf,
        /// override a case key: --set KEY=VALUE (VALUE is TOML; a bare word is a string)
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Run a case for several β laws and k0R values in parallel
    #[command(
        after_help = "Example:\n  biphasic sweep cases/paper/confined_1d.toml --beta all,darcy --k0r 1e-15,1e-14,1e-13 --out results/study\n\n\
                            Writes OUT/sweep.csv and each run's files under OUT/runs/<law>_k0r<value>/."
    )]
    Sweep {
        case: PathBuf,
        /// comma-separated β laws; `all` is the ten laws of Table 1, `darcy` is Darcy flow
        #[arg(long, default_value = "all")]
        beta: String,
        /// comma-separated k0R values (m⁴/(N·s)); default: the case's own
        #[arg(long)]
        k0r: Option<String>,
        #[arg(long)]
        out: PathBuf,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Validate a case and print the resolved parameters with units
    #[command(
        after_help = "Example:\n  biphasic check cases/paper/confined_1d.toml --set solid.nu=0.1"
    )]
    Check {
        case: PathBuf,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// List the β laws with their formulas and coefficients
    #[command(after_help = "Example:\n  biphasic laws")]
    Laws,
    /// Time the 3D cylinder (Tek and Darcy, 100 s) and give the error of every history column against the converged 1D solver
    #[command(
        name = "bench-3d",
        after_help = "Example:\n  cargo run --release -- bench-3d --mesh meshes/cylinder_medium.msh --set load.gamma=2"
    )]
    Bench3d {
        /// mesh to run the paper's cylinder case on (default: the case's own)
        #[arg(long)]
        mesh: Option<PathBuf>,
        /// run one flow model only (default: forchheimer, then darcy)
        #[arg(long, value_parser = ["forchheimer", "darcy"])]
        flow: Option<String>,
        /// override a case key, e.g. --set time.rtol=1e-4
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Describe a gmsh mesh: counts, groups, bounding box, volume, quality
    #[command(
        name = "mesh-info",
        after_help = "Example:\n  biphasic mesh-info meshes/cylinder_coarse.msh"
    )]
    MeshInfo { mesh: PathBuf },
    /// Time the paper's 20-run study (10 β laws × k0R ∈ {1e-15, 1e-13}) and check its accuracy
    #[command(after_help = "Example:\n  cargo run --release -- bench")]
    Bench {
        /// case to base the study on
        #[arg(default_value = "cases/paper/confined_1d.toml")]
        case: PathBuf,
        /// repetitions of the timed study (the best is reported)
        #[arg(long, default_value_t = 5)]
        repeat: usize,
        /// override a case key for every run, e.g. --set discretisation.nodes=201
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
}

fn overrides(set: &[String]) -> Result<Vec<(String, String)>> {
    set.iter().map(|s| case::split_override(s)).collect()
}

/// Run the parsed command; the caller maps errors to exit codes.
pub fn run(cli: Cli) -> Result<()> {
    // Under mpirun only rank 0 talks; the others run quietly beside it.
    let world = crate::parallel::init()?;
    if world.size > 1 && !matches!(cli.command, Command::Run { .. } | Command::Bench3d { .. }) {
        return Err(Error::Usage {
            argument: "mpirun".into(),
            message: "only `biphasic run` of a 3D case and `biphasic bench-3d` run in \
                      several processes; start the others without mpirun"
                .into(),
        });
    }
    let verbosity = if cli.quiet || !world.is_root() {
        Verbosity::Quiet
    } else if cli.verbose {
        Verbosity::Verbose
    } else {
        Verbosity::Normal
    };
    let mut report = Reporter::new(verbosity);
    match cli.command {
        Command::Run { case, out, set } => run_case(&case, &out, &overrides(&set)?, &mut report),
        Command::Sweep {
            case,
            beta,
            k0r,
            out,
            set,
        } => sweep(
            &case,
            &beta,
            k0r.as_deref(),
            &out,
            &overrides(&set)?,
            &mut report,
        ),
        Command::Check { case, set } => crate::app::check::command(&case, &overrides(&set)?),
        Command::MeshInfo { mesh } => crate::app::info::mesh_info(&mesh),
        Command::Bench3d { mesh, flow, set } => bench_3d(
            mesh.as_deref(),
            flow.as_deref(),
            &overrides(&set)?,
            &mut report,
        ),
        Command::Laws => {
            print!("{}", crate::app::info::laws_table());
            Ok(())
        }
        Command::Bench { case, repeat, set } => bench(&case, repeat.max(1), &overrides(&set)?),
    }
}
