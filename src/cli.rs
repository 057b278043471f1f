//! The `biphasic` command line: parse, dispatch, report.

use crate::case::{self, LoadedCase};
use crate::confined1d::{self, Setup};
use crate::error::{Error, Result};
use crate::io::{self, Figures};
use crate::material::NamedBeta;
use crate::report::{Reporter, Verbosity};
use clap::{Parser, Subcommand};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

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
    let verbosity = if cli.quiet {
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
        Command::Check { case, set } => check(&case, &overrides(&set)?),
        Command::MeshInfo { mesh } => mesh_info(&mesh),
        Command::Bench3d { mesh, set } => bench_3d(mesh.as_deref(), &overrides(&set)?),
        Command::Laws => {
            print!("{}", laws_table());
            Ok(())
        }
        Command::Bench { case, repeat, set } => bench(&case, repeat.max(1), &overrides(&set)?),
    }
}

fn setup_of(loaded: &LoadedCase) -> Result<Setup> {
    loaded.case.setup(&loaded.path)
}

/// Write a run's files; a failed run keeps its rows and reports its error.
fn finish(setup: &Setup, run: &confined1d::Run, out: &Path, case: &case::Case) -> Result<()> {
    let z = confined1d::nodes_of(setup);
    io::write_run(out, run, &z, setup.t_end, confined1d::steady_j(setup), case)
}

fn run_case(
    path: &Path,
    out: &Path,
    set: &[(String, String)],
    report: &mut Reporter,
) -> Result<()> {
    let loaded = case::load(path, set)?;
    let _claim = crate::io::claim_output(out)?;
    if loaded.case.model.kind == case::ModelKind::ThreeD {
        let run = crate::run3d::run(&loaded, out, report)?;
        return run.failure.map_or(Ok(()), Err);
    }
    let setup = setup_of(&loaded)?;
    for w in crate::app::check::case_warnings_1d(&setup) {
        report.line(format!("warning: {w}"));
    }
    let _signals = crate::signals::Guard::install();
    io::write_running_summary(out, setup.t_end, &loaded.case)?;
    let mut stream = io::HistoryStream::create(out);
    let run = confined1d::run_observed(&setup, &mut |row| stream.push(row));
    let written = finish(&setup, &run, out, &loaded.case);
    // The first I/O error is the one reported (a later one masked it).
    if let Some(e) = stream.error.take() {
        return Err(e);
    }
    written?;
    let f = Figures::of(&run);
    report.line(format!(
        "{}: {} steps ({} rejected), {} Newton iterations, {:.1} ms",
        path.display(),
        run.stats.steps,
        run.stats.rejected_steps,
        run.stats.newton_iterations,
        run.wall_seconds * 1e3
    ));
    for r in &run.history {
        report.detail(format!(
            "  t = {:.6e} s: u_top = {:.6e} m, outflow = {:.6e} m/s, J(0) = {:.6}, <f> = {:.5}",
            r.t, r.top_displacement, r.top_outflow, r.j_bottom, r.mean_f
        ));
    }
    report.line(format!(
        "  <f> = {:.4}, <beta> = {}, peak outflow {:.4e} m/s, J(0, t_end) = {:.4}",
        f.mean_f,
        f.mean_beta.map_or("-".into(), |b| format!("{b:.4e} 1/m")),
        f.top_outflow_peak,
        f.j_bottom_end
    ));
    if let Some(e) = &run.failure {
        report.line(format!("  FAILED: {e}"));
    }
    report.line(format!(
        "  wrote {}/{{history.csv, profiles.csv, summary.json, run.log}}",
        out.display()
    ));
    report.write_log(out)?;
    run.failure.map_or(Ok(()), Err)
}

/// A sweep's runs: `(law name, k0R)` with the overrides that make them.
fn sweep_runs(beta: &str, k0r: Option<&str>) -> Result<Vec<(String, Option<f64>)>> {
    let mut laws: Vec<String> = Vec::new();
    for item in beta.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        if item == "all" {
            laws.extend(NamedBeta::ALL.iter().map(|l| l.name().to_string()));
        } else if item == "darcy" || NamedBeta::from_name(item).is_some() {
            laws.push(item.to_string());
        } else {
            return Err(Error::Argument {
                argument: format!("--beta {item}"),
                message: "unknown law; see `biphasic laws` (or use all, darcy)".into(),
            });
        }
    }
    // Every (law, k0R) once: a repeated entry wrote the same folder from
    // two threads at once.
    let mut seen = std::collections::HashSet::new();
    laws.retain(|l| seen.insert(l.clone()));
    if laws.is_empty() {
        return Err(Error::Usage {
            argument: format!("--beta {beta:?}"),
            message: "no law given: name laws (see `biphasic laws`), all, or darcy".into(),
        });
    }
    let ks: Vec<Option<f64>> = match k0r {
        None => vec![None],
        Some(list) => list
            .split(',')
            .map(|s| match s.trim().parse::<f64>() {
                Ok(v) if v > 0.0 && v.is_finite() => Ok(Some(v)),
                _ => Err(Error::Argument {
                    argument: format!("--k0r {s}"),
                    message: "must be a positive number (m⁴/(N·s))".into(),
                }),
            })
            .collect::<Result<_>>()?,
    };
    let mut seen_k = std::collections::HashSet::new();
    let ks: Vec<Option<f64>> = ks
        .into_iter()
        .filter(|k| seen_k.insert(k.map(f64::to_bits)))
        .collect();
    Ok(ks
        .iter()
        .flat_map(|k| laws.iter().map(move |l| (l.clone(), *k)))
        .collect())
}

fn run_overrides(base: &[(String, String)], law: &str, k0r: Option<f64>) -> Vec<(String, String)> {
    let mut o = base.to_vec();
    if law == "darcy" {
        o.push(("model.flow".into(), "darcy".into()));
    } else {
        o.push(("model.flow".into(), "forchheimer".into()));
        o.push(("forchheimer.beta".into(), format!("\"{law}\"")));
    }
    if let Some(k) = k0r {
        o.push(("conductivity.k0R".into(), format!("{k:e}")));
    }
    o
}

fn sweep(
    path: &Path,
    beta: &str,
    k0r: Option<&str>,
    out: &Path,
    set: &[(String, String)],
    report: &mut Reporter,
) -> Result<()> {
    let text = case::read_text(path)?;
    let runs = sweep_runs(beta, k0r)?;
    let parse =
        |law: &str, k: Option<f64>| case::parse_case(&text, path, &run_overrides(set, law, k));
    let three_d = parse(&runs[0].0, runs[0].1)?.model.kind == case::ModelKind::ThreeD;
    let outcomes = if three_d {
        sweep_3d(path, &runs, &parse, out, report)?
    } else {
        sweep_1d(path, &runs, &parse, out, report)?
    };
    write_sweep(out, outcomes, report)
}

/// One run of a sweep: its law, k0R, figures, and how it ended.
struct SweepOutcome {
    law: String,
    k0r: f64,
    figures: Figures,
    /// `Err` when the run failed or its files could not be written
    result: Result<()>,
}

fn run_folder(out: &Path, law: &str, k: f64) -> PathBuf {
    out.join("runs").join(format!("{law}_k0r{k:e}"))
}

/// 1D runs in parallel, one per thread: each is milliseconds.
fn sweep_1d(
    path: &Path,
    runs: &[(String, Option<f64>)],
    parse: &dyn Fn(&str, Option<f64>) -> Result<case::Case>,
    out: &Path,
    report: &mut Reporter,
) -> Result<Vec<SweepOutcome>> {
    // Parse and validate every run before any of them starts.
    let prepared: Vec<(String, f64, case::Case, Setup)> = runs
        .iter()
        .map(|(law, k)| {
            let c = parse(law, *k)?;
            let s = c.setup(path)?;
            let k0 = s.mixture.conductivity.k0R.range().0;
            Ok((law.clone(), k.unwrap_or(k0), c, s))
        })
        .collect::<Result<_>>()?;
    let _claim = crate::io::claim_output(out)?;
    // SIGINT/SIGTERM stop every run between steps; each still writes its
    // files (status "interrupted"), and the sweep exits 130/143.
    let _signals = crate::signals::Guard::install();
    report.start_bar(
        prepared.len() as u64,
        "{elapsed_precise} [{bar:30}] {pos}/{len} runs",
    );
    let bar = report.bar().cloned();
    let outcomes = prepared
        .par_iter()
        .map(|(law, k, c, s)| {
            let run = confined1d::run(s);
            let written = finish(s, &run, &run_folder(out, law, *k), c);
            if let Some(b) = &bar {
                b.inc(1);
            }
            SweepOutcome {
                law: law.clone(),
                k0r: *k,
                figures: Figures::of(&run),
                result: written.and(run.failure.map_or(Ok(()), Err)),
            }
        })
        .collect();
    report.finish_bar();
    Ok(outcomes)
}

/// 3D runs one after another, each with every thread (issue 9, item 7).
/// Every run is validated against its mesh before the first starts; a
/// signal ends the run it is on (written as interrupted) and the sweep.
fn sweep_3d(
    path: &Path,
    runs: &[(String, Option<f64>)],
    parse: &dyn Fn(&str, Option<f64>) -> Result<case::Case>,
    out: &Path,
    report: &mut Reporter,
) -> Result<Vec<SweepOutcome>> {
    let prepared: Vec<(String, f64, LoadedCase)> = runs
        .iter()
        .map(|(law, k)| {
            let c = parse(law, *k)?;
            let s = c.setup_3d(path)?;
            let k0 = s.mixture.conductivity.k0R.range().0;
            let loaded = LoadedCase {
                path: path.to_path_buf(),
                case: c,
            };
            Ok((law.clone(), k.unwrap_or(k0), loaded))
        })
        .collect::<Result<_>>()?;
    let _claim = crate::io::claim_output(out)?;
    let mut outcomes = Vec::new();
    for (i, (law, k, loaded)) in prepared.iter().enumerate() {
        report.line(format!(
            "run {}/{}: {law}, k0R = {k:e}",
            i + 1,
            prepared.len()
        ));
        // Each run keeps its own log; the sweep's shows one line per run.
        let mut quiet = Reporter::new(Verbosity::Quiet);
        let dir = run_folder(out, law, *k);
        let (figures, result) = match crate::run3d::run(loaded, &dir, &mut quiet) {
            Ok(run) => (Figures::of_3d(&run), run.failure.map_or(Ok(()), Err)),
            Err(e) => (Figures::none(), Err(e)),
        };
        let stop = matches!(result, Err(Error::Interrupted { .. }));
        outcomes.push(SweepOutcome {
            law: law.clone(),
            k0r: *k,
            figures,
            result,
        });
        if stop {
            report.line(format!(
                "interrupted: {} of {} runs not started",
                prepared.len() - i - 1,
                prepared.len()
            ));
            break;
        }
    }
    Ok(outcomes)
}

/// sweep.csv, the table on screen and the sweep's log; the first failure
/// is the sweep's error.
fn write_sweep(out: &Path, outcomes: Vec<SweepOutcome>, report: &mut Reporter) -> Result<()> {
    let mut csv = String::from(
        "beta_law,k0r,mean_beta,mean_f,top_outflow_peak,j_bottom_end,psc_bottom_end\n",
    );
    report.line(format!(
        "{:<16} {:>9} {:>12} {:>8} {:>12} {:>8} {:>12} {:>7}",
        "beta_law", "k0r", "mean_beta", "mean_f", "outflow_peak", "J(0,T)", "Psc(0,T)", "status"
    ));
    let mut first_error = None;
    let count = outcomes.len();
    for o in outcomes {
        let f = &o.figures;
        let (law, k) = (&o.law, o.k0r);
        let mb = f.mean_beta.map_or(String::new(), |b| format!("{b:e}"));
        let _ = writeln!(
            csv,
            "{law},{k:e},{mb},{:e},{:e},{:e},{:e}",
            f.mean_f, f.top_outflow_peak, f.j_bottom_end, f.psc_bottom_end
        );
        let status = if o.result.is_err() { "FAILED" } else { "ok" };
        report.line(format!(
            "{:<16} {:>9.2e} {:>12} {:>8.4} {:>12.4e} {:>8.4} {:>12.4e} {:>7}",
            law,
            k,
            f.mean_beta.map_or("-".into(), |b| format!("{b:.4e}")),
            f.mean_f,
            f.top_outflow_peak,
            f.j_bottom_end,
            f.psc_bottom_end,
            status
        ));
        if first_error.is_none() {
            first_error = o.result.err();
        }
    }
    io::write_atomic(&out.join("sweep.csv"), csv.as_bytes())?;
    report.line(format!(
        "wrote {} and {} runs under {}",
        out.join("sweep.csv").display(),
        count,
        out.join("runs").display()
    ));
    report.write_log(out)?;
    first_error.map_or(Ok(()), Err)
}

fn check(path: &Path, set: &[(String, String)]) -> Result<()> {
    use crate::app::check;
    let loaded = case::load(path, set)?;
    let flow = check::flow_name(&loaded.case);
    let (model, lines, warnings) = if loaded.case.model.kind == case::ModelKind::ThreeD {
        let s = loaded.case.setup_3d(path)?;
        let lines = check::describe_3d(&loaded, &s);
        (
            format!("3D {flow} case"),
            lines,
            check::case_warnings_3d(&s),
        )
    } else {
        let s = setup_of(&loaded)?;
        let lines = check::describe_1d(&loaded, &s);
        (
            format!("1D confined compression, {flow}"),
            lines,
            check::case_warnings_1d(&s),
        )
    };
    check::print(
        &format!("{}: valid, {model}", path.display()),
        &lines,
        &warnings,
    );
    Ok(())
}

pub fn laws_table() -> String {
    let mut s = String::from("beta = c0 * kappa^c1 * phi_f^c2 * tau^c3   [1/m],  kappa = mu_f * k_eq [m^2]   (Table 1; c3 = 0)\n\n");
    let _ = writeln!(
        s,
        "{:<16} {:<18} {:>12} {:>8} {:>8}",
        "name", "law", "c0", "c1", "c2"
    );
    for l in NamedBeta::ALL {
        let (c0, c1, c2) = l.coefficients();
        let _ = writeln!(
            s,
            "{:<16} {:<18} {:>12.5e} {:>8.4} {:>8.4}",
            l.name(),
            l.authors(),
            c0,
            c1,
            c2
        );
    }
    s.push_str("\nAlso: forchheimer.beta = { c0, c1, c2, c3, tau } (custom) or a number (constant beta, 1/m);\nmodel.flow = \"darcy\" for f = 1.\n");
    s
}

/// The bench's reference discretisation: far finer in space and time than
/// any default, so its own error is well below the targets.
pub const REFERENCE: [(&str, &str); 3] = [
    ("discretisation.nodes", "2401"),
    ("discretisation.grading", "100"),
    ("time.rtol", "1e-8"),
];

/// What "right at defaults" means for a history column (issue 7): 0.5%
/// relative (with the floors of `confined1d::compare`), and 2e-4 in J.
pub const BENCH_TOLERANCE: f64 = 5e-3;
pub const BENCH_J_TOLERANCE: f64 = 2e-4;

fn bench(path: &Path, repeat: usize, set: &[(String, String)]) -> Result<()> {
    let text = case::read_text(path)?;
    let build = |law: &str, k: f64, extra: &[(String, String)]| -> Result<Setup> {
        let o = run_overrides(extra, law, Some(k));
        case::parse_case(&text, path, &o)?.setup(path)
    };
    let mut study = Vec::new();
    for k in [1e-15, 1e-13] {
        for l in NamedBeta::ALL {
            study.push((l.name(), k, build(l.name(), k, set)?));
        }
    }
    let fine: Vec<(String, String)> = set
        .iter()
        .cloned()
        .chain(
            REFERENCE
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string())),
        )
        .collect();
    let reference: Vec<confined1d::Run> = study
        .par_iter()
        .map(|(l, k, _)| build(l, *k, &fine).map(|s| confined1d::run(&s)))
        .collect::<Result<_>>()?;

    println!(
        "biphasic bench: {} ({} runs), {} threads, best of {repeat}",
        path.display(),
        study.len(),
        rayon::current_num_threads()
    );
    let mut best_serial = f64::INFINITY;
    let mut best_parallel = f64::INFINITY;
    let mut runs = Vec::new();
    for _ in 0..repeat {
        let t = std::time::Instant::now();
        runs = study.iter().map(|(_, _, s)| confined1d::run(s)).collect();
        best_serial = best_serial.min(t.elapsed().as_secs_f64());
        let t = std::time::Instant::now();
        let par: Vec<_> = study
            .par_iter()
            .map(|(_, _, s)| confined1d::run(s))
            .collect();
        best_parallel = best_parallel.min(t.elapsed().as_secs_f64());
        drop(par);
    }
    let times = |s: &Setup| {
        let mut t: Vec<f64> = s
            .output_times
            .iter()
            .copied()
            .filter(|&t| t > 0.0)
            .collect();
        t.push(s.t_end);
        t.sort_by(f64::total_cmp);
        t.dedup();
        t
    };
    println!(
        "errors: the largest over the output times {:?} s against the reference ({}), relative (J absolute)",
        times(&study[0].2),
        REFERENCE.iter().map(|(k, v)| format!("{k} = {v}")).collect::<Vec<_>>().join(", ")
    );
    println!(
        "{:<16} {:>6} {:>8} {:>6} {:>4} {:>6} {:>8} {:>11} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "beta_law", "k0r", "wall_ms", "steps", "rej", "newton", "mean_f", "mean_beta",
        "u_top", "outflow", "psc_bot", "J_bot", "p_bot", "mean_f", "mean_b"
    );
    let mut worst = confined1d::HistoryErrors::default();
    let mut worst_means: f64 = 0.0;
    let mut worst_where = (0.0f64, String::new());
    for (((l, k, s), r), rf) in study.iter().zip(&runs).zip(&reference) {
        if let Some(e) = r.failure.as_ref().or(rf.failure.as_ref()) {
            return Err(Error::BenchRun {
                run: format!("{l}, k0R = {k:e}"),
                reason: e.to_string(),
            });
        }
        let e = confined1d::history_errors(&r.history, &rf.history, &times(s));
        let mut line = format!(
            "{:<16} {:>6.0e} {:>8.3} {:>6} {:>4} {:>6} {:>8.5} {:>11.5e}",
            l,
            k,
            r.wall_seconds * 1e3,
            r.stats.steps,
            r.stats.rejected_steps,
            r.stats.newton_iterations,
            r.mean_f,
            r.mean_beta.unwrap_or(f64::NAN),
        );
        for (_, err, _) in e.columns() {
            let _ = write!(line, " {err:>8.1e}");
        }
        worst.max_with(&e);
        let (column, rel, t) = e.worst_relative_at();
        if rel > worst_where.0 {
            worst_where = (rel, format!("{column} of {l}, k0R = {k:e}, at t = {t} s"));
        }
        println!("{line}");
        // The time means over [0, t_end] too (MODEL §7.2).
        let dev_f = (r.mean_f - rf.mean_f).abs() / rf.mean_f;
        let dev_b = match (r.mean_beta, rf.mean_beta) {
            (Some(a), Some(b)) => (a - b).abs() / b,
            _ => 0.0,
        };
        worst_means = worst_means.max(dev_f).max(dev_b);
    }
    println!(
        "total: {:.1} ms serial, {:.1} ms parallel",
        best_serial * 1e3,
        best_parallel * 1e3
    );
    let rel = worst.worst_relative().1;
    println!("largest relative error of the time means <f>, <beta>: {worst_means:.1e}");
    println!(
        "largest error of a history column over the study: {rel:.1e} ({}), J {:.1e}: {}",
        worst_where.1,
        worst.j_bottom.0,
        if rel <= BENCH_TOLERANCE && worst.j_bottom.0 <= BENCH_J_TOLERANCE {
            "within 0.5% (J within 2e-4)"
        } else {
            "NOT within 0.5% (J 2e-4) of the reference"
        }
    );
    Ok(())
}

fn mesh_info(path: &Path) -> Result<()> {
    let m = crate::mesh::read(path)?;
    let q = crate::mesh::Quality::of(&m);
    let (lo, hi) = m.bounding_box();
    println!(
        "{}: {} nodes, {} tetrahedra (10-node{}), {} boundary triangles",
        path.display(),
        m.nodes.len(),
        m.tets.len(),
        if m.upgraded {
            ", upgraded from 4-node"
        } else {
            ""
        },
        m.faces.len()
    );
    for (i, g) in m.groups.iter().enumerate() {
        let (count, what) = match g.dim {
            3 => (
                m.tet_group.iter().filter(|&&x| x == i).count(),
                "tetrahedra",
            ),
            2 => (m.faces.iter().filter(|f| f.group == i).count(), "triangles"),
            _ => (m.group_nodes(i).len(), "nodes"),
        };
        println!(
            "  group {:<12} dim {} tag {:>3}: {count} {what}",
            g.name, g.dim, g.tag
        );
    }
    println!(
        "bounding box     [{:.4e}, {:.4e}] × [{:.4e}, {:.4e}] × [{:.4e}, {:.4e}] m",
        lo.x, hi.x, lo.y, hi.y, lo.z, hi.z
    );
    println!("volume           {:.6e} m³", q.total_volume);
    println!(
        "element volume   min {:.3e}, max {:.3e} m³",
        q.min_volume, q.max_volume
    );
    println!(
        "quality          worst edge ratio {:.2}, worst shape measure {:.3} (1 = regular)",
        q.worst_edge_ratio, q.worst_shape
    );
    Ok(())
}

/// The output times at which `bench-3d` compares 3D with 1D (s): the ramp,
/// its kink and the hold.
const BENCH_3D_TIMES: [f64; 6] = [1.0, 5.0, 10.0, 20.0, 50.0, 100.0];

fn bench_3d(mesh: Option<&Path>, set: &[(String, String)]) -> Result<()> {
    let case3 = Path::new("cases/paper/cylinder_confined.toml");
    let case1 = Path::new("cases/paper/confined_1d.toml");
    let times = format!("[{}]", BENCH_3D_TIMES.map(|t| format!("{t:.1}")).join(", "));
    println!(
        "biphasic bench-3d: {} on {}, {} threads",
        case3.display(),
        mesh.map_or("the case's mesh".into(), |m| m.display().to_string()),
        rayon::current_num_threads()
    );
    println!(
        "errors against the 1D column (641 nodes, rtol 1e-8): u_top relative to the 1D value, the outflow\n\
         to max(|Q|, 1% of its peak), p(0) and psc(0) to max(|.|, 1% of the load); J(0) and <f> absolute"
    );
    for flow in ["forchheimer", "darcy"] {
        let mut o = set.to_vec();
        o.push(("model.flow".into(), flow.into()));
        if let Some(mesh) = mesh {
            let abs = std::fs::canonicalize(mesh).map_err(|e| Error::io(mesh, e))?;
            o.push(("mesh.file".into(), format!("\"{}\"", abs.display())));
        }
        o.push(("output.times".into(), times.clone()));
        let loaded = case::load(case3, &o)?;
        let setup = loaded.case.setup_3d(case3)?;
        let mut pb = crate::physics::Problem3d::new(setup)?;
        let run = crate::physics::stepping::run(&mut pb, &mut |_, _, _, _| Ok(()), &mut |_, _| {});
        if let Some(e) = run.failure {
            return Err(e);
        }
        // Reference: the 1D column with the same material and load keys,
        // converged far beyond the 3D mesh (issue 7's reference).
        let mut o1: Vec<(String, String)> = set
            .iter()
            .filter(|(k, _)| {
                !k.starts_with("solver.") && !k.starts_with("mesh.") && k != "time.rtol"
            })
            .cloned()
            .collect();
        o1.extend([
            ("model.flow".into(), flow.into()),
            ("discretisation.nodes".into(), "641".into()),
            ("time.rtol".into(), "1e-8".into()),
            ("output.times".into(), times.clone()),
        ]);
        let r1 = confined1d::run(&case::load(case1, &o1)?.case.setup(case1)?);
        if let Some(e) = r1.failure {
            return Err(e);
        }
        let s = &run.stats;
        println!(
            "\n{flow}: {} unknowns, {} steps ({} rejected), {} Newton, {} factorizations; assembly {:.1} s, factor {:.1} s, solve {:.1} s, wall {:.1} s, peak {:.0} MiB",
            pb.n, s.steps, s.rejected_steps, s.newton_iterations, s.factorizations, s.assembly_seconds, s.factor_seconds, s.solve_seconds, run.wall_seconds,
            crate::run3d::peak_memory_mib().unwrap_or(f64::NAN)
        );
        println!(
            "{:>7} {:>9} {:>9} {:>9} {:>9} {:>10} {:>10}",
            "t (s)", "u_top", "outflow", "p(0)", "psc(0)", "J(0)", "<f>"
        );
        let peak = r1
            .history
            .iter()
            .map(|r| r.top_outflow.abs())
            .fold(0.0, f64::max);
        let mut worst = [0.0f64; 6];
        for &t in &BENCH_3D_TIMES {
            let find3 = run.history.iter().find(|r| (r.row.t - t).abs() < 1e-9 * t);
            let find1 = r1.history.iter().find(|r| (r.t - t).abs() < 1e-9 * t);
            let (Some(a), Some(b)) = (find3.map(|r| &r.row), find1) else {
                continue;
            };
            let rel = |x: f64, y: f64, s: f64| (x - y) / s;
            let e = [
                rel(
                    a.top_displacement,
                    b.top_displacement,
                    b.top_displacement.abs(),
                ),
                rel(
                    a.top_outflow,
                    b.top_outflow,
                    b.top_outflow.abs().max(0.01 * peak),
                ),
                rel(
                    a.p_bottom,
                    b.p_bottom,
                    b.p_bottom.abs().max(0.01 * b.load.abs()),
                ),
                rel(
                    a.psc_bottom,
                    b.psc_bottom,
                    b.psc_bottom.abs().max(0.01 * b.load.abs()),
                ),
                a.j_bottom - b.j_bottom,
                a.mean_f - b.mean_f,
            ];
            for (w, v) in worst.iter_mut().zip(&e) {
                *w = w.max(v.abs());
            }
            let pc = |v: f64| format!("{:+.3}%", 100.0 * v);
            println!(
                "{t:>7} {:>9} {:>9} {:>9} {:>9} {:>+10.2e} {:>+10.2e}",
                pc(e[0]),
                pc(e[1]),
                pc(e[2]),
                pc(e[3]),
                e[4],
                e[5]
            );
        }
        let pc = |v: f64| format!("{:.3}%", 100.0 * v);
        println!(
            "{:>7} {:>9} {:>9} {:>9} {:>9} {:>10.2e} {:>10.2e}",
            "worst",
            pc(worst[0]),
            pc(worst[1]),
            pc(worst[2]),
            pc(worst[3]),
            worst[4],
            worst[5]
        );
    }
    Ok(())
}
