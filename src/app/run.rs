//! `biphasic run` of a case: a 1D run here (a 3D one in `run3d`), with its files
//! and log.

use crate::case::{self, LoadedCase};
use crate::confined1d::{self, Setup};
use crate::error::Result;
use crate::io::{self, Figures};
use crate::report::Reporter;
use std::path::Path;

pub fn setup_of(loaded: &LoadedCase) -> Result<Setup> {
    loaded.case.setup(&loaded.path)
}

/// Write a run's files; a failed run keeps its rows and reports its error.
pub fn finish(setup: &Setup, run: &confined1d::Run, out: &Path, case: &case::Case) -> Result<()> {
    io::write_run(
        out,
        run,
        &run.z,
        setup.t_end,
        confined1d::steady_j(setup),
        case,
    )
}

/// Claim the output folder `out` for a run or a sweep, say which earlier
/// files that replaced, and start the live run.log there.
pub fn claim(
    out: &Path,
    kind: crate::io::Outputs,
    report: &mut Reporter,
) -> Result<crate::io::OutputClaim> {
    let claim = crate::io::claim_output(out, kind)?;
    if let Some(line) = claim.replaced_line(out) {
        report.line(line);
    }
    report.log_live(out);
    Ok(claim)
}

pub fn run_case(
    path: &Path,
    out: &Path,
    set: &[(String, String)],
    report: &mut Reporter,
) -> Result<()> {
    let loaded = case::load(path, set)?;
    // The case is checked (and a 3D mesh read) before the folder is claimed.
    let world = crate::parallel::world();
    if loaded.case.model.kind == case::ModelKind::ThreeD {
        let setup = loaded.case.setup_3d(&loaded.path)?;
        if world.size > 1 && setup.controls.linear != crate::solver::sparse::LinearKind::Petsc {
            return Err(crate::error::Error::Case {
                path: loaded.path.clone(),
                key: "solver.linear".into(),
                message: format!(
                    "an MPI run ({} processes) needs \"petsc\": the direct solvers run in one process",
                    world.size
                ),
            });
        }
        // Rank 0 owns the folder; the others write their pieces into it
        // once it has it.
        let (claim, claimed) = if world.is_root() {
            match crate::io::claim_output(out, crate::io::Outputs::Run) {
                Ok(c) => (Some(c), Ok(())),
                Err(e) => (None, Err(e)),
            }
        } else {
            (None, Ok(()))
        };
        crate::parallel::agree(claimed, "claiming the output folder")?;
        if let Some(line) = claim.as_ref().and_then(|c| c.replaced_line(out)) {
            report.line(line);
        }
        report.log_live(out);
        let _claim = claim;
        let run = crate::app::run3d::run(&loaded, setup, out, report)?;
        return run.failure.map_or(Ok(()), Err);
    }
    if world.size > 1 {
        return Err(crate::error::Error::Usage {
            argument: "mpirun".into(),
            message: format!(
                "{}: a 1D case runs in one process; start it without mpirun",
                path.display()
            ),
        });
    }
    let setup = setup_of(&loaded)?;
    let _claim = claim(out, crate::io::Outputs::Run, report)?;
    let unused = loaded.unused_overrides();
    for w in unused
        .iter()
        .chain(&crate::app::check::case_warnings_1d(&setup))
    {
        report.line(format!("warning: {w}"));
    }
    let _signals = crate::signals::Guard::install();
    io::write_running_summary(out, setup.t_end, &loaded.case)?;
    let mut stream = io::HistoryStream::create(out, io::HistoryColumns::paper());
    let run = confined1d::run_observed(&setup, &mut stream);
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
    for line in grid_lines(&run.grid) {
        report.line(line);
    }
    for r in &run.history {
        report.detail(format!(
            "  t = {:.6e} s: u_top = {:.6e} m, outflow = {:.6e} m/s, J(0) = {:.6}, <f> = {:.5}",
            r.t, r.top_displacement, r.top_outflow, r.j_bottom, r.mean_f
        ));
    }
    // J(0) at the time reached: t_end only if the run got there.
    let at = if run.failure.is_some() {
        format!("t = {:.4e} s", f.t_reached)
    } else {
        "t_end".to_string()
    };
    report.line(format!(
        "  <f> = {:.4}, <beta> = {}, peak outflow {:.4e} m/s, J(0, {at}) = {:.4}",
        f.mean_f,
        f.mean_beta.map_or("-".into(), |b| format!("{b:.4e} 1/m")),
        f.top_outflow_peak,
        f.j_bottom_end
    ));
    if let Some(e) = &run.failure {
        report.line(match e {
            crate::error::Error::Interrupted { .. } => format!("  INTERRUPTED: {e}"),
            _ => format!("  FAILED: {e}"),
        });
    }
    report.line(format!(
        "  wrote {}/{{history.csv, profiles.csv, summary.json, run.log}}",
        out.display()
    ));
    report.write_log(out)?;
    run.failure.map_or(Ok(()), Err)
}

/// What the run says of its grid: a refinement of the top, output times
/// it could not resolve, and the early rows that are the grid's.
pub fn grid_lines(g: &confined1d::GridReport) -> Vec<String> {
    use crate::app::units::si;
    let min = confined1d::FRONT_CELLS_MIN;
    // an output time as the case gives it; a step's time to 7 digits
    let given = crate::app::setup::short;
    let step_time = |t: f64| given(format!("{t:.6e}").parse().unwrap_or(t));
    let remedy = if g.refinements > 0 {
        "the run refined the top as far as it does"
    } else {
        "remove discretisation.nodes and .grading to let the run refine the top, or refine it \
         yourself"
    };
    // output times with what is said of each: "1e-4 s (0.7 cells), …"
    let listed = |times: &[(f64, f64)], what: &dyn Fn(f64) -> String| {
        let shown: Vec<String> = times
            .iter()
            .map(|&(t, v)| format!("{} s ({})", given(t), what(v)))
            .collect();
        shown.join(", ")
    };
    let mut lines = Vec::new();
    if let Some((t, cells)) = g.refined_for {
        let why = if cells < min {
            format!(
                "the drained top's layer lay on {cells:.1} cells of the grid before, fewer than \
                 {min}"
            )
        } else {
            format!(
                "u_top carried the error of earlier rows whose layer lay on fewer than {min} \
                 cells (u_top is the outflow's integral)"
            )
        };
        lines.push(format!(
            "  grid: the top cell refined to {} ({} nodes, {} refinement{}): at the output time \
             {} s {why}",
            si(g.top_cell, "m"),
            g.nodes,
            g.refinements,
            if g.refinements == 1 { "" } else { "s" },
            given(t),
        ));
    }
    if !g.unresolved_outputs.is_empty() {
        lines.push(format!(
            "warning: at {} the drained top's layer lies on fewer than {min} cells of the grid \
             (top cell {}): those rows are the grid's (~1e-3 off at 16 cells, 5e-3 at 6, \
             tens of % on one); {remedy}",
            listed(&g.unresolved_outputs, &|c| format!("{c:.1} cells")),
            si(g.top_cell, "m"),
        ));
    }
    if !g.carried_outputs.is_empty() {
        lines.push(format!(
            "warning: u_top at {} may carry more than {:e} of itself from earlier rows whose \
             layer lay on fewer than {min} cells (u_top is the outflow's integral; the first \
             microseconds after a step load); {remedy}",
            listed(&g.carried_outputs, &|e| format!("up to {e:.1e}")),
            confined1d::MEMORY_MAX,
        ));
    }
    if let (Some(a), Some(b)) = (g.coarse_from, g.coarse_until) {
        lines.push(format!(
            "  note: history rows from t = {} to {} s have the drained top's layer on fewer \
             than {min} cells (grid-limited; rows at the output times are checked)",
            step_time(a),
            step_time(b)
        ));
    }
    lines
}
