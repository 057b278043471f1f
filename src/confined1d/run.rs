//! One 1D run: time integration, history rows, profiles and time–space means.

use super::column::{ColumnModel, ColumnOde, Snapshot};
use super::grid::graded_nodes;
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

/// Run the column. Never panics on a failed solve: the rows computed so far
/// are returned with the failure.
pub fn run(setup: &Setup) -> Run {
    run_observed(setup, &mut |_| {})
}

/// [`run`], handing every history row to `on_row` as it is made (the CLI
/// streams them to history.csv), and stopping between steps when a signal
/// asked for it (see [`crate::signals`]).
pub fn run_observed(setup: &Setup, on_row: &mut dyn FnMut(&HistoryRow)) -> Run {
    let clock = std::time::Instant::now();
    let z = graded_nodes(setup.length, setup.nodes, setup.grading);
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
    let mut observe_error: Option<StepFailure> = None;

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
            on_row(&history[0]);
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
                        let means = (row.mean_f, row.mean_beta.unwrap_or(0.0));
                        integral_f += 0.5 * step.h * (last_means.0 + means.0);
                        integral_beta += 0.5 * step.h * (last_means.1 + means.1);
                        last_means = means;
                        history.push(row);
                        on_row(history.last().expect("just pushed"));
                        profiles.extend(profile);
                    }
                    Err(e) => {
                        observe_error = Some(e);
                        return false;
                    }
                }
                t_reached = t_new;
                crate::signals::requested().is_none()
            })
            .map(|_| ())
        }
    };

    let failure = match (result, observe_error) {
        (Err((t, h, e)), _) => Some(to_error(t, stats.steps, h, options.h_min, e)),
        (Ok(()), Some(e)) => Some(to_error(t_reached, stats.steps, 0.0, options.h_min, e)),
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
        wall_seconds: clock.elapsed().as_secs_f64(),
        failure,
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

/// Node coordinates of a setup's grid.
pub fn nodes_of(setup: &Setup) -> Vec<f64> {
    graded_nodes(setup.length, setup.nodes, setup.grading)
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
