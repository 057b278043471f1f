//! Time stepping for the 3D problem: variable-step BDF2 (backward Euler
//! for the first step), local error control, breakpoints, retries.
//!
//! DESIGN: the state is the global vector `[u | p]`. J_n at the quadrature
//! points follows from u_n, so rolling back a rejected step is keeping
//! (x_n, x_{n−1}). The local error of BDF2 is estimated with a Milne device
//! against the quadratic extrapolation through the last three states
//! (LTE ≈ 2/9 · (x − x_pred) at constant steps); the first steps use the
//! backward-Euler estimate against the linear extrapolation.
//!
//! DESIGN (termination): every run ends. A step is retried smaller after a
//! failed Newton solve (×0.25) or a failed error test; the run stops with
//! exit 1 when the next step would be below [`min_step`], after
//! [`MAX_REJECTIONS`] rejections in a row, or after [`MAX_STEPS`] steps.
//! The error then names the physical state, not the linear algebra: the
//! smallest J of the last iterate, its element and position, t and the
//! load; a compaction (J ≤ φsR) is reported as such.
//!
//! DESIGN (large strain, issue 7): the cylinder failed at γ = 1 kg with a
//! spurious compaction (J = 0.2 in element 613, under the drained top). The
//! cause was the load, not the element or the linear solver: the top carried
//! a dead nominal traction (vertical, per reference area). On a free face a
//! dead load has no restoring moment when the face tilts, and once the load
//! exceeds the tangent shear stiffness of the drained top layer (≈ Hm/2·e^Q,
//! 2–4·10⁵ Pa; γ = 1 kg is 5·10⁵ Pa) a non-1D mode grows: measured on the
//! coarse mesh (Darcy, γ = 1), the spread of J across each layer grew from
//! 5e-3 at 1 s to 5e-2 at 8 s, while the layer means stayed within 5e-3 of
//! 1D; the medium mesh, which resolves shorter (faster) modes, failed
//! earlier (5.7 s against 8.7 s). The material itself stays elliptic (the
//! acoustic tensor of Holmes–Mow at F = diag(1, 1, λ) is positive down to
//! λ = 0.35). With the load as a follower pressure on the current face
//! (`kind = "follower-pressure"`), the same 1D solution (the face keeps its
//! reference area) without the tilt mode, the spread stays at 1e-3 and
//! γ = 1, 2, 4 kg run to the end. The shipped case uses it.

use super::element::History;
use super::postprocess::{cell_fields, CellFields, Probes};
use super::problem::{Problem3d, SolveFailure};
use crate::confined1d::HistoryRow;
use crate::error::Error;
use crate::solver::bdf2;
use crate::solver::schedule::{is_output, step_toward, stop_times, time_means};

/// One row of the 3D history: the 1D columns plus the per-group ones.
#[derive(Clone, Debug)]
pub struct Row3d {
    pub row: HistoryRow,
    /// the per-group columns, named by `Run3d::group_labels`
    pub groups: Vec<f64>,
    pub dt: f64,
    pub newton: usize,
}

#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct Stats3d {
    pub steps: usize,
    pub rejected_steps: usize,
    pub newton_iterations: usize,
    pub factorizations: usize,
    /// Krylov iterations over the run (the PETSc solver; 0 for direct solvers)
    pub krylov_iterations: usize,
    pub assembly_seconds: f64,
    pub factor_seconds: f64,
    pub solve_seconds: f64,
}

pub struct Run3d {
    pub history: Vec<Row3d>,
    pub mean_f: f64,
    pub mean_beta: Option<f64>,
    pub stats: Stats3d,
    pub failure: Option<Error>,
    pub wall_seconds: f64,
    /// names of `Row3d::groups` (`<group>.force_z`, `<group>.u_z`, …)
    pub group_labels: Vec<String>,
}

/// Called with the t = 0 row, after every accepted step with the new row,
/// and after every rejection with `None`.
pub type StepHook<'a> = dyn FnMut(Option<&Row3d>, &Stats3d) + 'a;

/// Called at every output time with (problem, t, state, fields).
pub type OutputHook<'a> =
    dyn FnMut(&Problem3d, f64, &[f64], &CellFields) -> crate::error::Result<()> + 'a;

/// Two backward-Euler half steps over [t, t + h] from `x_n`: the first
/// step's second answer. Returns the midpoint state, the end state, its
/// residual and the Newton iterations.
///
/// DESIGN: the first step is backward Euler from rest, with no earlier
/// state to extrapolate from, so the BDF2 estimate (the distance from the
/// predictor) does not exist; the whole change from x_n is no estimate
/// either (it is O(h), not the O(h²) local error). Doing the step again as
/// two halves gives x_h − x_{h/2} ≈ the half steps' local error (first
/// order: one step of h errs 2× two halves), at two more solves once per
/// run; the halves are kept, the midpoint as the state BDF2 starts from.
/// Before, `solver.dt_initial` was trusted, and its default 1e-3·t_end
/// left u_top(1 s) 0.87% off (γ = 0.2 kg, Tek); the shipped case set 0.01 s.
#[allow(clippy::type_complexity)]
fn half_steps(
    pb: &mut Problem3d,
    x_n: &[f64],
    t: f64,
    h: f64,
    rtol: f64,
    atol: f64,
) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>, usize), SolveFailure> {
    let half = History::backward_euler(0.5 * h);
    let mut xm = x_n.to_vec();
    pb.apply_prescribed(&mut xm, t + 0.5 * h);
    pb.newton_weights = Some(error_weights(pb, &xm, rtol, atol));
    let (its1, _) = pb.newton(&mut xm, x_n, x_n, &half, t + 0.5 * h)?;
    let mut x2 = xm.clone();
    pb.apply_prescribed(&mut x2, t + h);
    pb.newton_weights = Some(error_weights(pb, &x2, rtol, atol));
    let (its2, r) = pb.newton(&mut x2, &xm, &xm, &half, t + h)?;
    Ok((xm, x2, r, its1 + its2))
}

fn weighted_error(pb: &Problem3d, e: &[f64], x: &[f64], rtol: f64, atol: f64) -> f64 {
    let (wu, wp) = error_weights(pb, x, rtol, atol);
    let (mut eu, mut ep) = (0.0f64, 0.0f64);
    for i in 0..pb.n {
        if pb.fixed()[i].is_some() {
            continue;
        }
        if i < pb.n_u {
            eu = eu.max(e[i].abs() / wu);
        } else {
            ep = ep.max(e[i].abs() / wp);
        }
    }
    eu.max(ep)
}

/// The smallest step (s) a 3D run may take: far below any step the error
/// control chose in the shipped cases (≥ 3e-4 s at rtol = 1e-5, t_end = 100 s).
pub fn min_step(t_end: f64) -> f64 {
    1e-8 * t_end
}

/// Rejected steps in a row after which a run gives up: 20 reductions by
/// at least 0.9 and at most 0.2 each, from the last accepted step.
pub const MAX_REJECTIONS: usize = 20;

/// Accepted steps after which a run gives up (the shipped cases take < 1000).
pub const MAX_STEPS: usize = 100_000;

/// The error weights of u (m) and p (Pa) at the state `x`: `atol` is a
/// strain, so a length for u and a stress (× Hm) for p.
fn error_weights(pb: &Problem3d, x: &[f64], rtol: f64, atol: f64) -> (f64, f64) {
    let (mut umax, mut pmax) = (0.0f64, 0.0f64);
    for i in 0..pb.n {
        if i < pb.n_u {
            umax = umax.max(x[i].abs());
        } else {
            pmax = pmax.max(x[i].abs());
        }
    }
    (
        atol * pb.length_scale + rtol * umax,
        atol * pb.setup.mixture.solid.hm() + rtol * pmax,
    )
}

/// The run cannot go on: say what state it is in.
fn diagnose(pb: &Problem3d, x: &[f64], t: f64, why: String, step: usize, h: f64) -> Error {
    let s = pb.smallest_j(x);
    let load = pb.setup.load.traction(t);
    let location = format!(
        "element {} at {}, quadrature point {}, under the load T = {load:.4e} Pa",
        s.element,
        super::problem::format_mm(&s.at),
        s.qp
    );
    let phi = pb.setup.mixture.phi_sR;
    if s.j <= phi {
        return Error::Compaction {
            t,
            location,
            j: s.j,
            phi_sr: phi,
        };
    }
    Error::NoConvergence {
        t,
        step,
        dt: h,
        dt_min: min_step(pb.setup.controls.t_end),
        reason: format!("{why}; smallest J = {:.5} in {location}", s.j),
    }
}

pub fn run(pb: &mut Problem3d, hook: &mut OutputHook, on_step: &mut StepHook) -> Run3d {
    let clock = std::time::Instant::now();
    let c = pb.setup.controls.clone();
    let probes = Probes::new(pb);
    let observed = super::observe::GroupObservables::new(pb);
    let t_end = c.t_end;
    // The kinks of the boundaries' curves too: a displacement ramp's end
    // was stepped across (its rate jumps there) unless it was an output time.
    let mut kinks = pb.setup.load.breakpoints();
    kinks.extend(pb.setup.curves.iter().flat_map(|c| c.breakpoints()));
    let stops = stop_times(&kinks, &c.output_times, t_end);
    let is_output = |t: f64| is_output(&c.output_times, t, t_end);

    let n = pb.n;
    let mut x = vec![0.0; n];
    pb.apply_prescribed(&mut x, 0.0);
    let mut states: Vec<(f64, Vec<f64>)> = vec![(0.0, x.clone())]; // newest last, at most 3
    let mut stats = Stats3d::default();
    let mut history = Vec::new();
    let mut failure = None;
    let f0 = cell_fields(pb, &x);
    let (psc, j, p) = probes.bottom(pb, &x);
    history.push(Row3d {
        row: HistoryRow {
            t: 0.0,
            load: pb.setup.load.traction(0.0),
            top_displacement: probes.top_displacement(&x),
            top_outflow: 0.0,
            psc_bottom: psc,
            j_bottom: j,
            p_bottom: p,
            mean_f: f0.mean_f,
            mean_beta: f0.mean_beta,
        },
        groups: observed.values(pb, &x, &vec![0.0; n], 0.0, 0.0),
        dt: 0.0,
        newton: 0,
    });
    on_step(history.last(), &stats);
    if is_output(0.0) {
        if let Err(e) = hook(pb, 0.0, &x, &f0) {
            failure = Some(e);
        }
    }
    let (mut int_f, mut int_b) = (0.0, 0.0);
    let (mut last_f, mut last_b) = (f0.mean_f, f0.mean_beta.unwrap_or(0.0));
    let mut h = c.dt_initial.min(c.dt_max);
    let h_min = min_step(t_end);
    let mut t = 0.0;
    let mut rejected_in_a_row = 0usize;
    // (h, estimate) of the last rejected first step
    let mut first_try: Option<(f64, f64)> = None;
    for &stop in &stops {
        while t < stop && failure.is_none() {
            if let Some(signal) = crate::signals::requested() {
                failure = Some(Error::Interrupted { signal, t });
                break;
            }
            let (hs, hit) = step_toward(t, stop, h);
            let t_new = if hit { stop } else { t + hs };
            let (x_n, x_nm1) = (
                &states[states.len() - 1].1,
                &states[states.len().saturating_sub(2)].1,
            );
            let h_prev = if states.len() >= 2 {
                states[states.len() - 1].0 - states[states.len() - 2].0
            } else {
                0.0
            };
            let history_coeffs = if states.len() >= 2 {
                History::bdf2(hs, h_prev)
            } else {
                History::backward_euler(hs)
            };
            // Predictor: extrapolation (linear, or quadratic with three states).
            let pred = bdf2::predictor(&states, t_new, hs);
            let mut xt = pred.clone();
            pb.apply_prescribed(&mut xt, t_new);
            let (x_n, x_nm1) = (x_n.clone(), x_nm1.clone());
            // Newton's corrections are measured against the error weights
            // of the state it starts from (the predictor).
            pb.newton_weights = Some(error_weights(pb, &xt, c.rtol, c.atol));
            let result = pb
                .newton(&mut xt, &x_n, &x_nm1, &history_coeffs, t_new)
                .or_else(|e| {
                    // A poor extrapolation can itself fail; retry from x_n once.
                    if states.len() >= 2 {
                        xt = x_n.clone();
                        pb.apply_prescribed(&mut xt, t_new);
                        pb.newton(&mut xt, &x_n, &x_nm1, &history_coeffs, t_new)
                    } else {
                        Err(e)
                    }
                });
            match result {
                Ok((its, r)) => {
                    let (mut its, mut r, mut row_coeffs) = (its, r, history_coeffs);
                    let mut midpoint = None;
                    let err = if states.len() == 1 {
                        // The first step has no earlier states to extrapolate
                        // from: its error comes from step doubling.
                        match half_steps(pb, &x_n, t, hs, c.rtol, c.atol) {
                            Ok((xm, x2, r2, its2)) => {
                                let e: Vec<f64> = (0..n).map(|i| x2[i] - xt[i]).collect();
                                let mut err = weighted_error(pb, &e, &x2, c.rtol, c.atol);
                                // A load that jumps at t = 0 starts the
                                // consolidation like √t: the error relative
                                // to the state no longer falls with h, and
                                // no first step would pass. When halving h
                                // or more left the estimate above half of
                                // itself (a smooth start cuts it 4×), the
                                // start is singular and the step is taken.
                                if err > 1.0 {
                                    if first_try
                                        .is_some_and(|(h0, e0)| hs <= 0.5 * h0 && err > 0.5 * e0)
                                    {
                                        err = 1.0;
                                    } else {
                                        first_try = Some((hs, err));
                                    }
                                }
                                (xt, r, its, row_coeffs) =
                                    (x2, r2, its + its2, History::backward_euler(0.5 * hs));
                                midpoint = Some((t + 0.5 * hs, xm));
                                err
                            }
                            Err(_) => f64::INFINITY,
                        }
                    } else {
                        let e: Vec<f64> = (0..n).map(|i| xt[i] - pred[i]).collect();
                        bdf2::error_constant(states.len(), hs, h_prev)
                            * weighted_error(pb, &e, &xt, c.rtol, c.atol)
                    };
                    stats.newton_iterations += its;
                    if err > 1.0 {
                        stats.rejected_steps += 1;
                        rejected_in_a_row += 1;
                        on_step(None, &stats);
                        h = hs * bdf2::shrink(err);
                        if h < h_min || rejected_in_a_row >= MAX_REJECTIONS {
                            let why = format!(
                                "the local error test keeps failing (estimate {err:.2}, {rejected_in_a_row} rejections in a row)"
                            );
                            failure = Some(diagnose(pb, &xt, t_new, why, stats.steps, h));
                        }
                        continue;
                    }
                    // Accepted.
                    stats.steps += 1;
                    rejected_in_a_row = 0;
                    if stats.steps >= MAX_STEPS {
                        let why = format!("{MAX_STEPS} steps taken");
                        failure = Some(diagnose(pb, &xt, t_new, why, stats.steps, hs));
                    }
                    let fields = cell_fields(pb, &xt);
                    let (psc, j, p) = probes.bottom(pb, &xt);
                    let mb = fields.mean_beta.unwrap_or(0.0);
                    int_f += 0.5 * hs * (last_f + fields.mean_f);
                    int_b += 0.5 * hs * (last_b + mb);
                    last_f = fields.mean_f;
                    last_b = mb;
                    history.push(Row3d {
                        row: HistoryRow {
                            t: t_new,
                            load: pb.setup.load.traction(t_new),
                            top_displacement: probes.top_displacement(&xt),
                            top_outflow: probes.top_outflow(&r, row_coeffs.dt_eff),
                            psc_bottom: psc,
                            j_bottom: j,
                            p_bottom: p,
                            mean_f: fields.mean_f,
                            mean_beta: fields.mean_beta,
                        },
                        groups: observed.values(pb, &xt, &r, t_new, row_coeffs.dt_eff),
                        dt: hs,
                        newton: its,
                    });
                    on_step(history.last(), &stats);
                    if hit && is_output(t_new) {
                        if let Err(e) = hook(pb, t_new, &xt, &fields) {
                            failure = Some(e);
                        }
                    }
                    t = t_new;
                    // After the doubled first step the last interval is h/2:
                    // BDF2 grows from that (its step ratio must stay < 2.4).
                    let last = if midpoint.is_some() { 0.5 * hs } else { hs };
                    if midpoint.is_some() {
                        // The rest state is not extrapolated from: with a load
                        // that jumps at t = 0 the start is singular, and the
                        // next step's quadratic predictor through it failed
                        // (estimate 2.25 at 5e-7 s, a 100 Pa step).
                        states.clear();
                    }
                    states.extend(midpoint);
                    states.push((t_new, xt));
                    while states.len() > 3 {
                        states.remove(0);
                    }
                    let grow = bdf2::growth(err);
                    let base = if hit { h.max(last) } else { last };
                    h = (base * grow).min(c.dt_max);
                }
                Err(fail) => {
                    stats.rejected_steps += 1;
                    rejected_in_a_row += 1;
                    on_step(None, &stats);
                    h = hs * 0.25;
                    if h < h_min || rejected_in_a_row >= MAX_REJECTIONS {
                        failure = Some(match fail {
                            SolveFailure::Compaction { element, qp, j, at } => Error::Compaction {
                                t: t_new,
                                location: format!(
                                    "element {element} at {}, quadrature point {qp}, under the load T = {:.4e} Pa",
                                    super::problem::format_mm(&at),
                                    pb.setup.load.traction(t_new)
                                ),
                                j,
                                phi_sr: pb.setup.mixture.phi_sR,
                            },
                            other => diagnose(
                                pb,
                                &xt,
                                t_new,
                                format!("{other} ({rejected_in_a_row} failures in a row)"),
                                stats.steps,
                                hs,
                            ),
                        });
                    }
                }
            }
        }
        if failure.is_some() {
            break;
        }
    }
    let t_reached = history.last().map_or(0.0, |r| r.row.t);
    let linear = pb.linear.stats();
    stats.factorizations = linear.factorizations;
    stats.krylov_iterations = linear.krylov_iterations;
    stats.factor_seconds = linear.factor_seconds;
    stats.solve_seconds = linear.solve_seconds;
    stats.assembly_seconds = pb.assembly_seconds;
    let darcy = matches!(pb.setup.mixture.flow, crate::material::FlowLaw::Darcy);
    let (mean_f, mean_beta) = time_means(darcy, t_reached, int_f, int_b);
    Run3d {
        history,
        mean_f,
        mean_beta,
        stats,
        failure,
        wall_seconds: clock.elapsed().as_secs_f64(),
        group_labels: observed.labels(),
    }
}
