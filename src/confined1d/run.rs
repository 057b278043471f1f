//! One 1D run: time integration, history rows, profiles and time–space means.

use super::column::{ColumnModel, ColumnOde, Snapshot, StageValues};
use super::grid::graded_nodes;
use crate::error::Error;
use crate::load::LoadCurve;
use crate::material::Mixture;
use crate::solver::schedule::{is_output, stop_times, time_means};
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
    pub load: LoadCurve,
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

impl HistoryRow {
    fn from(s: &Snapshot) -> Self {
        HistoryRow {
            t: s.t,
            load: s.load,
            top_displacement: s.top_displacement,
            top_outflow: s.top_outflow,
            psc_bottom: s.psc[0],
            j_bottom: s.J[0],
            p_bottom: s.p[0],
            mean_f: s.mean_f,
            mean_beta: s.mean_beta,
        }
    }
}

fn to_error(t: f64, step: usize, h: f64, h_min: f64, failure: StepFailure) -> Error {
    match failure {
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
    }
}

/// Run the column. Never panics on a failed solve: the rows computed so far
/// are returned with the failure.
pub fn run(setup: &Setup) -> Run {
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
        h_min: 1e-12 * t_end,
        max_newton: 10,
    };
    let mut stats = Stats::default();
    let mut history = Vec::new();
    let mut profiles = Vec::new();
    let y0 = vec![0.0; model.unknowns()]; // ε = J − 1 = 0: J(Z, 0) = 1 [53]
    let mut integral_f = 0.0;
    let mut integral_beta = 0.0;
    let mut t_reached = 0.0;
    let mut observe_error: Option<StepFailure> = None;

    let result = match model.snapshot(0.0, &y0) {
        Err(e) => Err((0.0, 0.0, e)),
        Ok(s0) => {
            let mut last_means = (s0.mean_f, s0.mean_beta.unwrap_or(0.0));
            let mut last_u = s0.top_displacement;
            history.push(HistoryRow::from(&s0));
            if is_output(0.0) {
                profiles.push(s0);
            }
            let mut ode = ColumnOde::new(&model);
            integrate(&mut ode, 0.0, &y0, &stops, &options, &mut stats, |step| {
                if observe_error.is_some() {
                    return;
                }
                // ∫ mean dt over the step with the method's own weights
                // (third order); stage 0 is the previous end state.
                let mut add_f = step.b[0] * last_means.0;
                let mut add_b = step.b[0] * last_means.1;
                let last = step.stages.len() - 1;
                let mut u_stage = vec![last_u; step.stages.len()];
                for i in 1..=last {
                    let ti = step.t_start + step.c[i] * step.h;
                    let y = &step.stages[i];
                    let res = if i == last {
                        model.snapshot(ti, y).map(|s| {
                            (
                                StageValues {
                                    mean_f: s.mean_f,
                                    mean_beta: s.mean_beta,
                                    top_displacement: s.top_displacement,
                                },
                                Some(s),
                            )
                        })
                    } else {
                        model.stage_values(ti, y).map(|v| (v, None))
                    };
                    match res {
                        Ok((v, snap)) => {
                            add_f += step.b[i] * v.mean_f;
                            add_b += step.b[i] * v.mean_beta.unwrap_or(0.0);
                            u_stage[i] = v.top_displacement;
                            if let Some(mut s) = snap {
                                // Land exactly on the stop time in the output.
                                s.t = step.t_start + step.h;
                                // DESIGN: the outflow is −d(u_top)/dt from the
                                // cubic through the four stage values. The
                                // state's own top-cell flux needs J under the
                                // top to ~1e-7 on a 0.6 µm cell (at rtol 1e-3
                                // it was 11% off); u_top is a smooth weighted
                                // sum the integrator gets right, and the mass
                                // balance makes the two equal.
                                s.top_outflow = -end_derivative(step.c, &u_stage) / step.h;
                                last_means = (v.mean_f, v.mean_beta.unwrap_or(0.0));
                                last_u = v.top_displacement;
                                history.push(HistoryRow::from(&s));
                                if step.at_stop && is_output(s.t) {
                                    profiles.push(s);
                                }
                            }
                        }
                        Err(e) => {
                            observe_error = Some(e);
                            return;
                        }
                    }
                }
                integral_f += step.h * add_f;
                integral_beta += step.h * add_b;
                t_reached = step.t_start + step.h;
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
/// `Psc(J) = T̄(t_end)` (MODEL §7: ≈ 0.801 for the paper's case).
pub fn steady_j(setup: &Setup) -> Option<f64> {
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

/// d/dτ at τ = 1 of the polynomial through `(c_i, v_i)` (Lagrange form).
fn end_derivative(c: &[f64], v: &[f64]) -> f64 {
    let n = c.len();
    let mut d = 0.0;
    for i in 0..n {
        let denom: f64 = (0..n).filter(|&k| k != i).map(|k| c[i] - c[k]).product();
        let mut num = 0.0;
        for m in (0..n).filter(|&m| m != i) {
            num += (0..n)
                .filter(|&k| k != i && k != m)
                .map(|k| 1.0 - c[k])
                .product::<f64>();
        }
        d += v[i] * num / denom;
    }
    d
}

#[cfg(test)]
mod tests {
    use super::end_derivative;

    #[test]
    fn end_derivative_is_exact_for_cubics() {
        let c = [0.0, 0.8717, 0.6, 1.0];
        let f = |x: f64| 2.0 - x + 3.0 * x * x - 0.5 * x * x * x;
        let v: Vec<f64> = c.iter().map(|&x| f(x)).collect();
        // f'(1) = −1 + 6 − 1.5
        assert!((end_derivative(&c, &v) - 3.5).abs() < 1e-12);
    }
}
