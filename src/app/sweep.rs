//! `biphasic sweep`: one case over β laws and k0R values, 1D runs in
//! parallel and 3D runs one after another, into one `sweep.csv`.

use super::run::finish;
use crate::case::{self, LoadedCase};
use crate::confined1d::{self, Setup};
use crate::error::{Error, Result};
use crate::io::{self, Figures};
use crate::material::NamedBeta;
use crate::report::{Reporter, Verbosity};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A sweep's runs: `(law name, k0R)` with the overrides that make them.
pub fn sweep_runs(beta: &str, k0r: Option<&str>) -> Result<Vec<(String, Option<f64>)>> {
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

pub fn run_overrides(
    base: &[(String, String)],
    law: &str,
    k0r: Option<f64>,
) -> Vec<(String, String)> {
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

pub fn sweep(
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
    let first = parse(&runs[0].0, None)?;
    let three_d = first.model.kind == case::ModelKind::ThreeD;
    // --k0r replaces the case's k0R whatever it is: a depth profile or a
    // per-element file was swept as constants without a word (the user
    // trial of 2026-12-20).
    if k0r.is_some() && first.conductivity.k0r.is_table() {
        report.line(format!(
            "note: --k0r replaces {}'s conductivity.k0R (a profile or a per-element file) by \
             one constant per run",
            path.display()
        ));
    }
    let outcomes = if three_d {
        sweep_3d(path, &runs, &parse, out, report)?
    } else {
        sweep_1d(path, &runs, &parse, out, report)?
    };
    write_sweep(out, outcomes, report)
}

/// One run of a sweep: its law, k0R, figures, and how it ended.
pub struct SweepOutcome {
    law: String,
    /// `None`: the case's own depth profile of k0R
    k0r: Option<f64>,
    figures: Figures,
    /// `Err` when the run failed or its files could not be written
    result: Result<()>,
    /// what a 1D run's grid did ([`crate::app::run::grid_lines`]): a
    /// refinement of its top, or output times it could not resolve
    grid: Vec<String>,
}

/// A run's folder: `<law>_k0r<value>`, or `<law>_k0r-profile` for a case
/// whose k0R is a depth profile (before, it was named by the profile's
/// smallest value, as if the run had been homogeneous at it).
pub fn run_folder(out: &Path, law: &str, k: Option<f64>) -> PathBuf {
    out.join("runs").join(format!("{law}_k0r{}", k0r_label(k)))
}

fn k0r_label(k: Option<f64>) -> String {
    k.map_or("-profile".into(), |k| format!("{k:e}"))
}

/// The sweep's k0R of a run: the `--k0r` value, or the case's own when it
/// is one value (`None` for a depth profile).
fn k0r_of(k: Option<f64>, m: &crate::material::Mixture) -> Option<f64> {
    let (lo, hi) = m.conductivity.k0R.range();
    k.or((lo == hi).then_some(lo))
}

/// 1D runs in parallel, one per thread: each is milliseconds.
pub fn sweep_1d(
    path: &Path,
    runs: &[(String, Option<f64>)],
    parse: &dyn Fn(&str, Option<f64>) -> Result<case::Case>,
    out: &Path,
    report: &mut Reporter,
) -> Result<Vec<SweepOutcome>> {
    // Parse and validate every run before any of them starts.
    let prepared: Vec<(String, Option<f64>, case::Case, Setup)> = runs
        .iter()
        .map(|(law, k)| {
            let c = parse(law, *k)?;
            let s = c.setup(path)?;
            Ok((law.clone(), k0r_of(*k, &s.mixture), c, s))
        })
        .collect::<Result<_>>()?;
    let _claim = crate::app::run::claim(out, crate::io::Outputs::Sweep, report)?;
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
                // The early rows' note is every run's: the table says enough.
                grid: crate::app::run::grid_lines(&run.grid)
                    .into_iter()
                    .filter(|l| !l.trim_start().starts_with("note:"))
                    .collect(),
            }
        })
        .collect();
    report.finish_bar();
    Ok(outcomes)
}

/// 3D runs one after another, each with every thread (issue 9, item 7).
/// Every run is validated against its mesh before the first starts; a
/// signal ends the run it is on (written as interrupted) and the sweep.
/// Two runs of a sweep with the same materials would give the same
/// results under two labels: every `[[region]]` sets its own value of
/// what the sweep varies (the user trial of 2026-12-20: `--k0r
/// 1e-13,1e-15` gave two identical rows labelled by the two values).
fn same_material_refused(
    prepared: &[(
        String,
        Option<f64>,
        LoadedCase,
        Option<crate::physics::Setup3d>,
    )],
    runs: &[(String, Option<f64>)],
) -> Result<()> {
    // each run's materials once, not a clone per pair
    let materials: Vec<Option<Vec<&crate::material::Mixture>>> = prepared
        .iter()
        .map(|p| p.3.as_ref().map(|s| s.mixtures()))
        .collect();
    for (i, a) in prepared.iter().enumerate() {
        for j in i + 1..prepared.len() {
            if materials[i].is_none() || materials[i] != materials[j] {
                continue;
            }
            let name = |(law, k): &(String, Option<f64>)| {
                k.map_or(law.clone(), |k| format!("{law} at k0R = {k:e}"))
            };
            let why: Vec<String> = ["model.flow", "forchheimer.beta", "conductivity.k0R"]
                .iter()
                .filter_map(|k| a.2.case.unused_by_regions(k))
                .collect();
            return Err(Error::Usage {
                argument: "--beta/--k0r".into(),
                message: format!(
                    "the runs {} and {} have the same materials, so the sweep would report one \
                     result under two labels{}",
                    name(&runs[i]),
                    name(&runs[j]),
                    if why.is_empty() {
                        String::new()
                    } else {
                        format!(": {}", why.join("; "))
                    }
                ),
            });
        }
    }
    Ok(())
}

pub fn sweep_3d(
    path: &Path,
    runs: &[(String, Option<f64>)],
    parse: &dyn Fn(&str, Option<f64>) -> Result<case::Case>,
    out: &Path,
    report: &mut Reporter,
) -> Result<Vec<SweepOutcome>> {
    // Each run's setup is built here, once (its mesh read once).
    let mut prepared: Vec<(
        String,
        Option<f64>,
        LoadedCase,
        Option<crate::physics::Setup3d>,
    )> = runs
        .iter()
        .map(|(law, k)| {
            let c = parse(law, *k)?;
            let s = c.setup_3d(path)?;
            let k0 = k0r_of(*k, &s.mixture);
            let loaded = LoadedCase {
                path: path.to_path_buf(),
                case: c,
                overrides: Vec::new(),
            };
            Ok((law.clone(), k0, loaded, Some(s)))
        })
        .collect::<Result<_>>()?;
    same_material_refused(&prepared, runs)?;
    let _claim = crate::app::run::claim(out, crate::io::Outputs::Sweep, report)?;
    let mut outcomes = Vec::new();
    let count = prepared.len();
    for (i, (law, k, loaded, setup)) in prepared.iter_mut().enumerate() {
        let label = k.map_or("its depth profile".into(), |k| format!("{k:e}"));
        report.line(format!("run {}/{}: {law}, k0R = {label}", i + 1, count));
        // Each run keeps its own log; the sweep's shows one line per run.
        let mut quiet = Reporter::new(Verbosity::Quiet);
        let dir = run_folder(out, law, *k);
        let setup = setup.take().expect("each run is run once");
        let (figures, result) = match crate::app::run3d::run(loaded, setup, &dir, &mut quiet) {
            Ok(run) => (Figures::of_3d(&run), run.failure.map_or(Ok(()), Err)),
            Err(e) => (Figures::none(), Err(e)),
        };
        let stop = matches!(result, Err(Error::Interrupted { .. }));
        outcomes.push(SweepOutcome {
            law: law.clone(),
            k0r: *k,
            figures,
            result,
            grid: Vec::new(),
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
pub fn write_sweep(out: &Path, outcomes: Vec<SweepOutcome>, report: &mut Reporter) -> Result<()> {
    // `status` and `t_reached` say which rows are results: a failed or
    // interrupted run's figures are those of the time it reached (the
    // user trial of 2026-12-20 read a run stopped at 18 s as finished).
    let mut csv = String::from(
        "beta_law,k0r,mean_beta,mean_f,top_outflow_peak,j_bottom_end,psc_bottom_end,status,t_reached\n",
    );
    report.line(format!(
        "{:<16} {:>9} {:>12} {:>8} {:>12} {:>8} {:>12} {:>11}",
        "beta_law", "k0r", "mean_beta", "mean_f", "outflow_peak", "J(0,T)", "Psc(0,T)", "status"
    ));
    let mut first_error = None;
    let count = outcomes.len();
    let mut grids = Vec::new();
    for o in outcomes {
        let f = &o.figures;
        let law = &o.law;
        let k = o.k0r.map_or(String::new(), |k| format!("{k:e}"));
        // A value a run did not reach is an empty field (pandas reads NaN),
        // not "NaN" or a 0 that looks like a result.
        let num = |v: f64| {
            if v.is_finite() {
                format!("{v:e}")
            } else {
                String::new()
            }
        };
        let mb = f.mean_beta.map_or(String::new(), num);
        let status = crate::io::history::status_of(o.result.as_ref().err());
        let _ = writeln!(
            csv,
            "{law},{k},{mb},{},{},{},{},{status},{:e}",
            num(f.mean_f),
            num(f.top_outflow_peak),
            num(f.j_bottom_end),
            num(f.psc_bottom_end),
            f.t_reached
        );
        // A value the run did not reach is "-" here as it is empty in the
        // csv (an interrupted run printed "NaN").
        let shown = |v: f64, e: bool| match (v.is_finite(), e) {
            (false, _) => "-".to_string(),
            (true, true) => format!("{v:.4e}"),
            (true, false) => format!("{v:.4}"),
        };
        report.line(format!(
            "{:<16} {:>9} {:>12} {:>8} {:>12} {:>8} {:>12} {:>11}",
            law,
            o.k0r.map_or("profile".into(), |k| format!("{k:.2e}")),
            f.mean_beta.map_or("-".into(), |b| shown(b, true)),
            shown(f.mean_f, false),
            shown(f.top_outflow_peak, true),
            shown(f.j_bottom_end, false),
            shown(f.psc_bottom_end, true),
            status
        ));
        for line in &o.grid {
            let k = o.k0r.map_or("profile".into(), |k| format!("{k:e}"));
            grids.push(format!("{law}, k0R = {k}: {}", line.trim_start()));
        }
        if first_error.is_none() {
            first_error = o.result.err();
        }
    }
    for line in grids {
        report.line(line);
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
