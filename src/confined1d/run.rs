//! One 1D run: time integration, history rows, profiles and time–space means.

use super::column::{ColumnModel, ColumnOde, Snapshot};
use super::grid::{graded_nodes, MAX_GROWTH};
use crate::error::Error;
use crate::load::TopLoad;
use crate::material::Mixture;
use crate::solver::schedule::{is_output, stop_times, time_means};
use crate::solver::StiffProblem;
use crate::solver::{integrate, Options, Stats, StepFailure};
use serde::{Deserialize, Serialize};

/// The spatial scheme of the column (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scheme {
    Conservative,
    Paper,
}

/// Everything a 1D run needs, already validated.
#[derive(Clone, Debug)]
pub struct Setup {
    pub mixture: Mixture,
    /// the top's traction T̄(t) (Pa) or displacement u_top(t) (m)
    pub load: TopLoad,
    /// sample height L (m)
    pub length: f64,
    pub nodes: usize,
    /// bottom cell / top cell size ratio (1 = uniform)
    pub grading: f64,
    pub scheme: Scheme,
    /// end time (s)
    pub t_end: f64,
    pub rtol: f64,
    pub atol: f64,
    /// times (s) at which profiles are written; each is stepped onto
    pub output_times: Vec<f64>,
    /// the grid is the default one, which a run refines at the top where an
    /// output time asks for it (see [`run_observed`])
    pub refine_top: bool,
}

/// One row of history.csv.
#[derive(Clone, Debug, Serialize)]
pub struct HistoryRow {
    pub t: f64,
    /// nominal traction on the top (Pa): applied, or under displacement
    /// control the platen's reaction
    pub load: f64,
    pub top_displacement: f64,
    pub top_outflow: f64,
    pub psc_bottom: f64,
    pub j_bottom: f64,
    pub p_bottom: f64,
    pub mean_f: f64,
    pub mean_beta: Option<f64>,
}

/// The state along the column at one output time.
pub type Profile = Snapshot;

/// The result of a run, complete or cut short by a failure.
#[derive(Debug)]
pub struct Run {
    pub history: Vec<HistoryRow>,
    pub profiles: Vec<Profile>,
    /// ⟨f⟩ over [0, t] where t is the last accepted time (MODEL §7.2)
    pub mean_f: f64,
    pub mean_beta: Option<f64>,
    pub stats: Stats,
    pub wall_seconds: f64,
    /// `None` when the run reached t_end.
    pub failure: Option<Error>,
    /// the nodes the run was on
    pub z: Vec<f64>,
    pub grid: GridReport,
    /// the output time at which a run that may refine stopped, and the
    /// cells its top layer lay on
    refine: Option<(f64, f64)>,
}

fn to_error(t: f64, step: usize, h: f64, h_min: f64, failure: StepFailure) -> Error {
    match failure {
        // J ≤ 0 is no state a solid can be in, compacted or not: Newton's
        // iterates left the physical range at every step size tried (b =
        // 500 gave "compaction … J = -157.755093 … reduce the load").
        StepFailure::Compaction { location, j, .. } if j <= 0.0 => Error::NoConvergence {
            t,
            step,
            dt: h,
            dt_min: h_min,
            reason: format!(
                "Newton's iterates inverted the column (J = {j:.6} at {location}) at every \
                 step size tried: not a physical compaction but a step the solver could not \
                 follow; check the material parameters (check warns of a steep law)"
            ),
        },
        StepFailure::Compaction {
            location,
            j,
            phi_sr,
        } => Error::Compaction {
            t,
            location,
            j,
            phi_sr,
        },
        StepFailure::Numerical(reason) => Error::NoConvergence {
            t,
            step,
            dt: h,
            dt_min: h_min,
            reason,
        },
        StepFailure::Stopped => Error::Interrupted {
            signal: crate::signals::requested().unwrap_or(0),
            t,
        },
    }
}

/// Where a run's history rows go as they are made.
pub trait Rows {
    fn row(&mut self, row: &HistoryRow);
    /// The rows so far are void: the run starts again on a finer grid.
    fn restart(&mut self);
}

/// Rows kept nowhere but in the [`Run`].
struct Discard;

impl Rows for Discard {
    fn row(&mut self, _: &HistoryRow) {}
    fn restart(&mut self) {}
}

/// Run the column. Never panics on a failed solve: the rows computed so far
/// are returned with the failure.
pub fn run(setup: &Setup) -> Run {
    run_observed(setup, &mut Discard)
}

/// The fewest top cells the drained top's boundary layer may lie on at an
/// output time ([`front_cells`]). Measured on the default grid against
/// converged columns, the worse of u_top and the outflow: a ramp's start
/// 1.1e-3 at 8.8 cells (Coles–Hartman, 1e-15) and 1.2e-3 at 12.3 (Darcy,
/// 1e-15); a new layer after a load jump or an unloading 1.5e-3 at 11.8
/// and 1.7e-3 at 14 cells, 4e-3 to 6e-3 at 5–7 cells, and 0.3 to 0.8 on
/// one cell (the outflow just after the jump). 16 cells leave about 1e-3.
pub const FRONT_CELLS_MIN: f64 = 16.0;

/// The cells a refinement aims the layer at, above [`FRONT_CELLS_MIN`]:
/// the coarse grid's measure overstates a thin layer, and a refinement
/// that falls short costs another run.
const FRONT_CELLS_TARGET: f64 = 24.0;

/// A bound on the relative error of u_top's change over a step whose
/// layer lies on `cells` top cells: 0.2/cells², two to three times the
/// errors measured at output times (1.2 cells 0.19, 4.8 cells 3.3e-3, 8.8
/// cells 1.1e-3, 14 cells 4e-4).
///
/// DESIGN: u_top is the time integral of the outflow, so what the coarse
/// rows got wrong stays in it. After a step load the first microseconds
/// are on too few cells on any grid and carry most of u_top early on:
/// Aminian at k0R = 1e-12 was 2.7e-3 off at 1e-5 s with the layer on 16
/// cells there (the user trial of 2026-12-20). An output time whose
/// carried error exceeds [`MEMORY_MAX`] of its u_top asks for a finer top
/// as a coarse layer does.
fn coarse_error(cells: f64) -> f64 {
    (0.2 / (cells * cells)).min(1.0)
}

/// The carried error of u_top an output time takes (see [`coarse_error`]).
pub const MEMORY_MAX: f64 = 1e-3;

/// Refinements of the top a run makes at most.
const MAX_REFINEMENTS: usize = 4;

/// The finest top cell a refinement makes, as a fraction of L (2 pm of the
/// paper's 2 mm, far below the default 21 nm; the node coordinates near L
/// still differ by 10⁷ rounding units).
const FINEST_TOP_CELL: f64 = 1e-9;

/// How the run's grid came to be, and where it was too coarse.
#[derive(Clone, Debug, Default)]
pub struct GridReport {
    pub nodes: usize,
    pub grading: f64,
    /// the top cell (m)
    pub top_cell: f64,
    /// refinements of the top (0 when the first grid resolved every output)
    pub refinements: usize,
    /// the output time that asked for the last refinement, and the cells
    /// the layer lay on there before it
    pub refined_for: Option<(f64, f64)>,
    /// output times at which the layer lies on fewer than
    /// [`FRONT_CELLS_MIN`] cells, with their cells: a grid the case set, or
    /// one refined as far as a run refines
    pub unresolved_outputs: Vec<(f64, f64)>,
    /// output times resolved themselves whose u_top carries more than
    /// [`MEMORY_MAX`] of itself from earlier coarse rows (see
    /// [`coarse_error`]), with that bound
    pub carried_outputs: Vec<(f64, f64)>,
    /// the first and the last accepted time whose layer lay on fewer than
    /// [`FRONT_CELLS_MIN`] cells: history rows between them may be
    /// grid-limited (a load that starts at 50 s has none before it)
    pub coarse_from: Option<f64>,
    pub coarse_until: Option<f64>,
}

/// [`run`], handing every history row to `rows` as it is made (the CLI
/// streams them to history.csv), and stopping between steps when a signal
/// asked for it (see [`crate::signals`]).
///
/// DESIGN (the grid follows the output times): every output time's row is
/// only as right as the grid resolves the drained top's boundary layer
/// there ([`front_cells`]). With the default grid (`Setup::refine_top`)
/// a run whose layer lies on fewer than [`FRONT_CELLS_MIN`] cells at an
/// output time stops there, refines the top cell (more nodes at the same
/// 10% growth, the interior unchanged) and starts again, at most
/// [`MAX_REFINEMENTS`] times. The layer thickens with time, so what asks
/// for it are early output times (1e-4 s of Coles–Hartman at k0R = 1e-15:
/// u_top 19% off on the 21 nm top cell) or times just after a load jump,
/// and the stopped run is short. An output time also asks for it when
/// the error earlier coarse rows carry into its u_top may exceed
/// [`MEMORY_MAX`] ([`coarse_error`]: a step load's first microseconds). A
/// grid the case set is not changed: its unresolved output times are
/// reported.
pub fn run_observed(setup: &Setup, rows: &mut dyn Rows) -> Run {
    let clock = std::time::Instant::now();
    let (mut nodes, mut grading) = (setup.nodes, setup.grading);
    let mut refinements = 0;
    let mut refined_for = None;
    loop {
        let z = graded_nodes(setup.length, nodes, grading);
        let top_cell = z[nodes - 1] - z[nodes - 2];
        let may_refine = setup.refine_top
            && refinements < MAX_REFINEMENTS
            && top_cell > 2.0 * FINEST_TOP_CELL * setup.length;
        let mut run = run_on(setup, z, rows, may_refine);
        match run.refine {
            Some((t, cells)) => {
                // A layer of `cells` top cells wants a top cell
                // cells/TARGET as large; each refinement at least halves it.
                let finest = FINEST_TOP_CELL * setup.length / top_cell;
                let factor = (cells / FRONT_CELLS_TARGET)
                    .clamp(1.0 / 64.0, 0.5)
                    .max(finest);
                nodes += (1.0 / factor).ln().div_euclid(MAX_GROWTH.ln()) as usize + 1;
                grading /= factor;
                refinements += 1;
                refined_for = Some((t, cells));
                rows.restart();
            }
            None => {
                run.grid.nodes = nodes;
                run.grid.grading = grading;
                run.grid.top_cell = top_cell;
                run.grid.refinements = refinements;
                run.grid.refined_for = refined_for;
                run.wall_seconds = clock.elapsed().as_secs_f64();
                return run;
            }
        }
    }
}

/// One run on the nodes `z`. With `may_refine`, the first output time at
/// which the top's layer lies on too few cells stops it (`Run::refine`).
fn run_on(setup: &Setup, z: Vec<f64>, rows: &mut dyn Rows, may_refine: bool) -> Run {
    let model = ColumnModel::new(setup.mixture.clone(), setup.load.clone(), setup.scheme, z);
    let t_end = setup.t_end;

    let stops = stop_times(&setup.load.breakpoints(), &setup.output_times, t_end);
    let is_output = |t: f64| is_output(&setup.output_times, t, t_end);

    let options = Options {
        rtol: setup.rtol,
        atol: setup.atol,
        h_initial: 1e-6 * t_end,
        h_max: t_end,
        h_min: smallest_step(&model, setup),
        max_newton: 10,
        breakpoints: setup.load.breakpoints(),
    };
    let mut stats = Stats::default();
    let mut history = Vec::new();
    let mut profiles = Vec::new();
    let y0 = vec![0.0; model.unknowns()]; // ε = J − 1 = 0: J(Z, 0) = 1 [53]
    let mut integral_f = 0.0;
    let mut integral_beta = 0.0;
    let mut t_reached = 0.0;
    let mut observe_error: Option<(f64, StepFailure)> = None;
    let mut refine = None;
    let mut grid = GridReport::default();
    // u_top's error carried from rows whose layer was coarse (see
    // [`coarse_error`]), and the largest |u_top| so far
    let (mut memory, mut u_largest) = (0.0f64, 0.0f64);

    let mut ode = ColumnOde::new(&model);
    // The first row's means come from a right-hand side at the start.
    let mut rate0 = vec![0.0; y0.len()];
    let start = ode.rhs(0.0, &y0, &mut rate0).and_then(|()| {
        Ok((
            model.history_row(0.0, &y0, &rate0)?,
            model.snapshot(0.0, &y0, &rate0)?,
        ))
    });
    let result = match start {
        Err(e) => Err((0.0, 0.0, e)),
        Ok((row0, s0)) => {
            let mut last_means = (row0.mean_f, row0.mean_beta.unwrap_or(0.0));
            history.push(row0);
            rows.row(&history[0]);
            if is_output(0.0) {
                profiles.push(s0);
            }
            integrate(&mut ode, 0.0, &y0, &stops, &options, &mut stats, |step| {
                if observe_error.is_some() {
                    return false;
                }
                // DESIGN: ∫ mean dt over the step by the trapezoid rule on
                // the end states. The method's own third-order weights need
                // the means at the inner stages, one more column-wide flux
                // evaluation each (a quarter of a step's cost); with the
                // steps the error test takes, the trapezoid's O(h²) error
                // in ⟨f⟩ is below 1e-5, far under the spatial error.
                let t_new = step.t_start + step.h;
                let y_new = &step.stages[step.stages.len() - 1];
                let rate = step.derivative;
                let observed = model.history_row(t_new, y_new, rate).and_then(|row| {
                    let profile = if step.at_stop && is_output(t_new) {
                        Some(model.snapshot(t_new, y_new, rate)?)
                    } else {
                        None
                    };
                    Ok((row, profile))
                });
                match observed {
                    Ok((row, profile)) => {
                        let cells = model.front_cells(t_new, y_new).unwrap_or(f64::INFINITY);
                        let u = row.top_displacement;
                        let du = (u - history.last().map_or(0.0, |r| r.top_displacement)).abs();
                        u_largest = u_largest.max(u.abs());
                        if cells < FRONT_CELLS_MIN {
                            grid.coarse_from.get_or_insert(t_new);
                            grid.coarse_until = Some(t_new);
                            memory += du * coarse_error(cells);
                        }
                        if profile.is_some() {
                            let carried =
                                memory / u.abs().max(1e-2 * u_largest).max(f64::MIN_POSITIVE);
                            if cells < FRONT_CELLS_MIN || carried > MEMORY_MAX {
                                if may_refine {
                                    refine = Some((t_new, cells));
                                    return false;
                                }
                                if cells < FRONT_CELLS_MIN {
                                    grid.unresolved_outputs.push((t_new, cells));
                                } else {
                                    grid.carried_outputs.push((t_new, carried));
                                }
                            }
                        }
                        let means = (row.mean_f, row.mean_beta.unwrap_or(0.0));
                        integral_f += 0.5 * step.h * (last_means.0 + means.0);
                        integral_beta += 0.5 * step.h * (last_means.1 + means.1);
                        last_means = means;
                        history.push(row);
                        rows.row(history.last().expect("just pushed"));
                        profiles.extend(profile);
                    }
                    Err(e) => {
                        observe_error = Some((t_new, e));
                        return false;
                    }
                }
                t_reached = t_new;
                crate::signals::requested().is_none()
            })
            .map(|_| ())
        }
    };

    // The observer's own failure first: it stops the integrator, whose
    // answer is then "stopped", and a compaction found in a row was
    // reported as "interrupted by signal 0" (the user trial of 2026-12-20).
    let failure = match (result, observe_error) {
        _ if refine.is_some() => None,
        (_, Some((t, e))) => Some(to_error(t, stats.steps, 0.0, options.h_min, e)),
        (Err((t, h, e)), None) => Some(to_error(t, stats.steps, h, options.h_min, e)),
        (Ok(()), None) => None,
    };
    let darcy = matches!(setup.mixture.flow, crate::material::FlowLaw::Darcy);
    let (mean_f, mean_beta) = time_means(darcy, t_reached, integral_f, integral_beta);
    Run {
        history,
        profiles,
        mean_f,
        mean_beta,
        stats,
        wall_seconds: 0.0,
        failure,
        z: model.z.clone(),
        grid,
        refine,
    }
}

/// The uniform steady state under the final load: the root of
/// `Psc(J) = T̄(t_end)` (MODEL §7: ≈ 0.801 for the paper's case), or
/// under displacement control `1 + u_top(t_end)/L`.
pub fn steady_j(setup: &Setup) -> Option<f64> {
    if let TopLoad::Displacement(u) = &setup.load {
        return Some(1.0 + u.value(setup.t_end) / setup.length);
    }
    let model = ColumnModel::new(
        setup.mixture.clone(),
        setup.load.clone(),
        setup.scheme,
        vec![0.0, 0.5 * setup.length, setup.length],
    );
    model.top_j(setup.t_end).ok()
}

/// The smallest step before a run gives up: 1e-12 of t_end, or 1e-3 of the
/// top cell's consolidation time Δz²/(k0R Hm) if that is smaller.
///
/// DESIGN: the start of a ramp needs steps below the top cell's time (a
/// few ns on the default grid's 21 nm cell) before its error test passes,
/// whatever t_end is; with 1e-12 t_end alone a relaxation held to 10⁴ s
/// (2 ns) stopped at t = 0, and with the strain tolerance following the
/// load's response already one of 2,000 s (the user trial of 2026-12-20).
fn smallest_step(model: &ColumnModel, setup: &Setup) -> f64 {
    let z = &model.z;
    let n = z.len();
    let top = nalgebra::Vector3::new(0.0, 0.0, z[n - 1]);
    let dz = z[n - 1] - z[n - 2];
    let k = setup.mixture.conductivity.k0R.at(&top);
    let cell = dz * dz / (k * setup.mixture.solid.hm());
    (1e-12 * setup.t_end).min(1e-3 * cell)
}
