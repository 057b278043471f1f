//! `biphasic run` of a 3D case: the solve, its files, its report.

use crate::case::LoadedCase;
use crate::error::Result;
use crate::io::{self, vtk};
use crate::physics::postprocess::CellFields;
use crate::physics::stepping::{self, Row3d, Run3d};
use crate::physics::Problem3d;
use crate::report::Reporter;
use std::path::Path;

/// Peak resident memory of this process (MiB), from /proc (Linux).
pub fn peak_memory_mib() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Start the peak resident memory over from what the process holds now
/// (Linux's `clear_refs` 5), so that a second run in one process reports
/// its own peak, not the first's; a no-op where it is not supported.
pub fn reset_peak_memory() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// Peak resident memory of all the run's processes together (MiB): a
/// collective call in an MPI run (every rank calls it), this process's
/// peak otherwise.
pub fn peak_memory_all_ranks() -> Result<Option<f64>> {
    // Every rank takes part in the sum, with NaN where /proc says nothing.
    let mut total = [peak_memory_mib().unwrap_or(f64::NAN)];
    crate::parallel::sum(&mut total)?;
    Ok(total[0].is_finite().then_some(total[0]))
}

/// history.csv's columns of a 3D run: the paper's, the step and its Newton
/// iterations, then every group's and probe's observables.
fn history_columns(group_labels: &[String]) -> io::HistoryColumns {
    let mut extra = vec!["dt".to_string(), "newton_iterations".to_string()];
    extra.extend(group_labels.iter().cloned());
    io::HistoryColumns::with(extra)
}

fn cells(r: &Row3d) -> Vec<io::Cell> {
    let mut c = vec![io::Cell::Number(r.dt), io::Cell::Count(r.newton)];
    c.extend(r.groups.iter().map(|&v| io::Cell::Number(v)));
    c
}

/// Where `write_fields` writes: a whole-mesh `.vtu`, one rank's piece of
/// an MPI run, or the `.pvtu` that joins the pieces.
enum Target<'a> {
    Whole(&'a Path),
    Piece(&'a Path, &'a [usize]),
    Join(&'a Path, &'a [String]),
}

fn write_fields(target: Target, pb: &Problem3d, x: &[f64], f: &CellFields) -> Result<()> {
    let mesh = &pb.setup.mesh;
    let displacement = &x[..pb.n_u];
    // P1 pressure at every node: corners carry it, edge nodes interpolate.
    let mut pressure = vec![0.0; mesh.nodes.len()];
    for t in &mesh.tets {
        for a in 0..4 {
            pressure[t[a]] = x[pb.n_u + pb.vertex_of[t[a]].expect("corner")];
        }
    }
    for t in &mesh.tets {
        for (e, &(a, b)) in crate::mesh::TET_EDGES.iter().enumerate() {
            pressure[t[4 + e]] = 0.5 * (pressure[t[a]] + pressure[t[b]]);
        }
    }
    let point = [
        vtk::Field {
            name: "displacement",
            components: 3,
            values: displacement,
        },
        vtk::Field {
            name: "pressure",
            components: 1,
            values: &pressure,
        },
    ];
    let cell = [
        vtk::Field {
            name: "J",
            components: 1,
            values: &f.J,
        },
        vtk::Field {
            name: "porosity",
            components: 1,
            values: &f.porosity,
        },
        vtk::Field {
            name: "f",
            components: 1,
            values: &f.f,
        },
        vtk::Field {
            name: "beta",
            components: 1,
            values: &f.beta,
        },
        vtk::Field {
            name: "k0",
            components: 1,
            values: &f.k0,
        },
        vtk::Field {
            name: "q",
            components: 3,
            values: &f.q,
        },
        vtk::Field {
            name: "cauchy_stress",
            components: 9,
            values: &f.cauchy,
        },
        vtk::Field {
            name: "psc_zZ",
            components: 1,
            values: &f.psc_zz,
        },
    ];
    match target {
        Target::Whole(path) => vtk::write_vtu(path, mesh, None, &point, &cell),
        Target::Piece(path, elements) => vtk::write_vtu(path, mesh, Some(elements), &point, &cell),
        Target::Join(path, pieces) => vtk::write_pvtu(path, pieces, &point, &cell),
    }
}

/// Solve a 3D case and write `result.pvd` + `.vtu` files, `history.csv`,
/// `summary.json` and `run.log` into `out`.
pub fn run(
    loaded: &LoadedCase,
    setup: crate::physics::Setup3d,
    out: &Path,
    report: &mut Reporter,
) -> Result<Run3d> {
    let unused = loaded.unused_overrides();
    for w in unused
        .iter()
        .chain(&crate::app::check::case_warnings_3d(&setup))
    {
        report.line(format!("warning: {w}"));
    }
    // DESIGN: the folder is never without a valid summary and history: a
    // "running" summary first, before the setup (which takes seconds on a
    // big mesh: a Ctrl-C then left the lock file alone, the user trial of
    // 2026-12-20), then the history rewritten (atomically) at every
    // accepted step, so SIGKILL loses at most the step under way.
    // SIGINT/SIGTERM end the run between steps, as "interrupted" (one
    // during the setup at the first).
    std::fs::create_dir_all(out).map_err(|e| crate::error::Error::io(out, e))?;
    let _signals = crate::signals::Guard::install();
    // In an MPI run rank 0 writes every file but the other ranks' VTK pieces.
    let world = crate::parallel::world();
    let t_end = setup.controls.t_end;
    let started = if world.is_root() {
        io::write_running_summary(out, t_end, &loaded.case)
    } else {
        Ok(())
    };
    // The others must not start stepping (and wait for rank 0 in the
    // first assembly) if rank 0 could not write it.
    crate::parallel::agree(started, "writing summary.json")?;
    let mut pb = match Problem3d::new(setup) {
        Ok(pb) => pb,
        Err(e) => {
            if world.is_root() {
                let _ = io::write_failed_summary(out, t_end, &e, &loaded.case);
            }
            return Err(e);
        }
    };
    report.line(format!(
        "{}: {} nodes, {} tetrahedra, {} unknowns ({} free), {} nonzeros",
        loaded.path.display(),
        pb.setup.mesh.nodes.len(),
        pb.setup.mesh.tets.len(),
        pb.n,
        pb.n_free,
        pb.nonzeros
    ));
    if let Some(layer) = pb.setup.drained_layer() {
        report.line(format!(
            "the mesh resolves {}",
            layer.describe(pb.setup.controls.t_end)
        ));
    }
    let (kept, bytes) =
        crate::physics::problem::element_data(&pb.setup.controls, pb.setup.mesh.tets.len());
    if !kept {
        report.line(format!(
            "the elements' quadrature geometry and matrix positions are worked out at each \
             assembly (kept, they would take {:.2} GB; solver.keep_element_data = true keeps them)",
            bytes as f64 / 1e9
        ));
    }
    if let Some(part) = &pb.partition {
        report.line(format!(
            "{} processes, elements split by {}: {} nodes shared between ranks \
             (coordinate bisection: {})",
            pb.world.size, part.method, part.interface_nodes, part.bisection_interface_nodes
        ));
    }
    if let Some(interface) = &pb.interface {
        let (sent, received) = interface.sizes();
        report.line(format!(
            "rank 0 holds {} of the matrix's {} values (its rows and its elements'); \
             each tangent it sends {sent} and receives {received} (the interface rows')",
            pb.matrix.nnz(),
            pb.nonzeros
        ));
    }
    let group_labels = crate::physics::observe::GroupObservables::new(&pb).labels();
    let mut stream = world
        .is_root()
        .then(|| io::HistoryStream::create(out, history_columns(&group_labels)));
    let mut entries: Vec<(f64, String)> = Vec::new();
    let out_dir = out.to_path_buf();
    let mut index = 0usize;
    let t_end = pb.setup.controls.t_end;
    report.start_bar(
        1000,
        "{elapsed_precise} [{bar:30}] {msg} (remaining ~{eta})",
    );
    // Both hooks report; they are never called at the same time.
    let report_cell = std::cell::RefCell::new(&mut *report);
    let mut hook = |pb: &Problem3d, t: f64, x: &[f64], f: &CellFields| -> Result<()> {
        let name = if world.size == 1 {
            let name = format!("result_{index:04}.vtu");
            write_fields(Target::Whole(&out_dir.join(&name)), pb, x, f)?;
            name
        } else {
            // Every piece is on disk before the .pvtu names it; a failure
            // on any rank stops all of them (`parallel::agree`).
            let piece = |r: usize| format!("result_{index:04}_p{r}.vtu");
            let mine = out_dir.join(piece(world.rank));
            let wrote = write_fields(Target::Piece(&mine, &pb.own_elements), pb, x, f);
            crate::parallel::agree(wrote, "writing a VTK piece")?;
            let name = format!("result_{index:04}.pvtu");
            let joined = if world.is_root() {
                let pieces: Vec<String> = (0..world.size).map(piece).collect();
                let mut listed = entries.clone();
                listed.push((t, name.clone()));
                write_fields(Target::Join(&out_dir.join(&name), &pieces), pb, x, f)
                    .and_then(|()| vtk::write_pvd(&out_dir.join("result.pvd"), &listed))
            } else {
                Ok(())
            };
            // rank 0's .pvtu and .pvd too: a rank that stopped alone would
            // leave the others waiting in the next step's assembly
            crate::parallel::agree(joined, "writing the .pvtu")?;
            name
        };
        index += 1;
        entries.push((t, name));
        // Rewrite the collection each time, so it is valid if the run
        // stops (an MPI run's rank 0 did above).
        if world.size == 1 {
            vtk::write_pvd(&out_dir.join("result.pvd"), &entries)?;
        }
        report_cell.borrow_mut().line(format!(
            "  t = {t:>10.4e} s  wrote {}",
            out_dir.join(&entries[entries.len() - 1].1).display()
        ));
        Ok(())
    };
    let mut on_step = |row: Option<&Row3d>, stats: &stepping::Stats3d| {
        if let (Some(row), Some(stream)) = (row, stream.as_mut()) {
            stream.push(&row.row, &cells(row));
        }
        let mut r = report_cell.borrow_mut();
        match row {
            Some(row) => {
                if let Some(bar) = r.bar() {
                    bar.set_position((1000.0 * row.row.t / t_end) as u64);
                    bar.set_message(format!(
                        "t = {:.3e} s, dt = {:.2e} s, {} Newton, {} steps ({} rejected)",
                        row.row.t, row.dt, row.newton, stats.steps, stats.rejected_steps
                    ));
                }
                // Without a "top" group the columns are empty: no "NaN m".
                let top = if row.row.top_displacement.is_finite() {
                    format!(
                        ", u_top = {:.6e} m, outflow = {:.6e} m/s",
                        row.row.top_displacement, row.row.top_outflow
                    )
                } else {
                    String::new()
                };
                r.detail(format!(
                    "step {:>5}: t = {:.6e} s, dt = {:.3e} s, {} Newton iterations{top}",
                    stats.steps, row.row.t, row.dt, row.newton
                ));
            }
            None => r.detail(format!(
                "step rejected ({} so far): retrying smaller",
                stats.rejected_steps
            )),
        }
    };
    let mut run = stepping::run(&mut pb, &mut hook, &mut on_step);
    drop(hook);
    drop(on_step);
    report.finish_bar();
    // The first I/O error is the one reported (a later one masked it).
    if let Some(e) = stream.as_mut().and_then(|s| s.error.take()) {
        run.failure.get_or_insert(e);
    }
    let peak_memory = peak_memory_all_ranks()?;
    if !world.is_root() {
        return Ok(run);
    }
    let table =
        history_columns(&run.group_labels).csv(run.history.iter().map(|r| (&r.row, cells(r))));
    io::write_atomic(&out.join("history.csv"), table.as_bytes())?;
    // A reaction over its group's area is the traction the support
    // exerts (reference P2 area, m², as the history's group means use).
    let mesh = &pb.setup.mesh;
    let group_areas: serde_json::Map<String, serde_json::Value> = (0..mesh.groups.len())
        .filter(|&g| mesh.groups[g].dim == 2)
        .map(|g| {
            let area = crate::fe::group_area(mesh, g);
            (mesh.groups[g].name.clone(), area.into())
        })
        .collect();
    let details = serde_json::json!({
        "factorizations": run.stats.factorizations,
        "krylov_iterations": run.stats.krylov_iterations,
        "assembly_seconds": run.stats.assembly_seconds,
        "factor_seconds": run.stats.factor_seconds,
        "solve_seconds": run.stats.solve_seconds,
        "factor_ordering": pb.linear.stats().ordering,
        "factor_nonzeros": pb.linear.stats().factor_nonzeros,
        "factor_precision": pb.linear.stats().precision,
        "peak_memory_mib": peak_memory,
        "element_data_kept": crate::physics::problem::element_data(
            &pb.setup.controls,
            pb.setup.mesh.tets.len(),
        )
        .0,
        "linear_fallback": pb.linear_fallback,
        "processes": world.size,
        "partition": pb.partition.as_ref().map(|p| serde_json::json!({
            "method": p.method,
            "interface_nodes": p.interface_nodes,
            "bisection_interface_nodes": p.bisection_interface_nodes,
            // (after a fallback to LU every rank holds and sums the whole
            // matrix: no interface exchange any more)
            "tangent_values_sent_received": pb.interface.as_ref()
                .filter(|_| pb.linear_fallback.is_none())
                .map(|i| i.sizes()),
            "values_held": pb.matrix.nnz(),
        })),
        "unknowns": pb.n,
        "free_unknowns": pb.n_free,
        "nonzeros": pb.nonzeros,
        "nodes": pb.setup.mesh.nodes.len(),
        "elements": pb.setup.mesh.tets.len(),
        "group_areas": group_areas,
    });
    let summary = io::Summary {
        status: io::status_of(run.failure.as_ref()),
        error: run.failure.as_ref().map(|e| e.to_string()),
        t_end,
        figures: io::Figures::of_3d(&run),
        steps: run.stats.steps,
        rejected_steps: run.stats.rejected_steps,
        newton_iterations: run.stats.newton_iterations,
        wall_seconds: run.wall_seconds,
        details: match details {
            serde_json::Value::Object(m) => m,
            _ => unreachable!("a JSON object"),
        },
        case: &loaded.case,
    };
    io::write_summary(out, &summary)?;
    let s = &run.stats;
    report.line(format!(
        "  {} steps ({} rejected), {} Newton iterations, {} factorizations{}; assembly {:.1} s, factorization {:.1} s, solve {:.1} s; wall {:.1} s, peak memory {:.0} MiB{}",
        s.steps,
        s.rejected_steps,
        s.newton_iterations,
        s.factorizations,
        if s.krylov_iterations > 0 {
            format!(", {} Krylov iterations", s.krylov_iterations)
        } else {
            String::new()
        },
        s.assembly_seconds,
        s.factor_seconds,
        s.solve_seconds,
        run.wall_seconds,
        peak_memory.unwrap_or(f64::NAN),
        if world.size > 1 { " (all ranks)" } else { "" }
    ));
    report.line(format!(
        "  <f> = {:.4}, <beta> = {}",
        run.mean_f,
        run.mean_beta.map_or("-".into(), |b| format!("{b:.4e} 1/m"))
    ));
    if let Some(why) = &pb.linear_fallback {
        report.line(format!(
            "  the linear solver failed ({why}); the run went on with LU of the consistent tangent"
        ));
    }
    if let Some(e) = &run.failure {
        report.line(match e {
            crate::error::Error::Interrupted { .. } => format!("  INTERRUPTED: {e}"),
            _ => format!("  FAILED: {e}"),
        });
    }
    // Only what is on disk: a run that stopped (or ended) before its
    // first output time has no result.pvd, and the line said it had.
    let fields = match (entries.len(), world.size) {
        (0, _) => String::new(),
        (1, 1) => format!("result.pvd, {}, ", entries[0].1),
        (n, 1) => format!("result.pvd, {n} files result_*.vtu, "),
        (n, size) => format!(
            "result.pvd, {n} files result_*.pvtu with their pieces result_*_p0..{}.vtu, ",
            size - 1
        ),
    };
    report.line(format!(
        "  wrote {}/{{{fields}history.csv, summary.json, run.log}}{}",
        out.display(),
        if entries.is_empty() {
            " (no output time was reached: no VTK files)"
        } else {
            ""
        }
    ));
    report.write_log(out)?;
    Ok(run)
}
