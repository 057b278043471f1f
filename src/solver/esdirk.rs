//! Adaptive, L-stable, stiffly accurate ESDIRK time integration.
//!
//! DESIGN: the 1D column is a small stiff system (≲ 10³ unknowns) with a
//! tridiagonal Jacobian and a nonlinear Dirichlet node that we eliminate
//! analytically. Rather than a generic ODE crate (diffsol's BDF would work,
//! but adds a large dependency and its own matrix abstraction around what is
//! here a 60-line Thomas solve), we integrate with Kennedy & Carpenter's
//! ESDIRK3(2)4L[2]SA (the implicit table of ARK3(2)4L[2]SA, 2003): third
//! order, L-stable, stiffly accurate, with an embedded second-order solution
//! for local error control. All implicit stages share the diagonal γ, so
//! one Newton matrix `I − hγ ∂f/∂y` per step serves every stage
//! (simplified Newton). Breakpoints (load kinks, output times, t_end) are
//! stepped onto exactly.

/// The problem as the integrator sees it: `y' = f(t, y)`.
pub trait StiffProblem {
    fn dim(&self) -> usize;
    /// `f(t, y)` into `dy`.
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), StepFailure>;
    /// `f(t, y)` where the caller will not ask for `∂f/∂y` at this point
    /// (the Newton iterates of the inner stages, which never become a
    /// step's start). A problem that evaluates its Jacobian alongside `f`
    /// can skip it here; the default is [`StiffProblem::rhs`].
    fn rhs_inner(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), StepFailure> {
        self.rhs(t, y, dy)
    }
    /// `f(t⁺, y)` into `dy`, just after the breakpoint `t`, for a problem
    /// whose right-hand side jumps there (a prescribed flux whose rate
    /// changes at a kink of its curve): returns `true` when it wrote `dy`.
    /// The default, for a right-hand side continuous in t, does nothing.
    fn rhs_after(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<bool, StepFailure> {
        let _ = (t, y, dy);
        Ok(false)
    }
    /// Evaluate `∂f/∂y` at `(t, y)` and factor `I − c ∂f/∂y`.
    fn prepare(&mut self, t: f64, y: &[f64], c: f64) -> Result<(), StepFailure>;

    /// Overwrite `b` with `(I − c ∂f/∂y)⁻¹ b`, using the last `prepare`.
    fn solve(&self, b: &mut [f64]);
    /// The step whose end state was last given to `error_weights` has been
    /// accepted: commit whatever the problem tracks along the run.
    fn accept(&mut self) {}
    /// Per-component error weights for a step from `y0` to `y1` at time
    /// `t`: an error `e` is acceptable where `|e_i| ≤ w_i`. The default is
    /// the usual mixed test `atol + rtol·max(|y0_i|, |y1_i|)`; a problem
    /// overrides it to control a quantity that matters more than `y` itself.
    fn error_weights(&mut self, t: f64, y0: &[f64], y1: &[f64], o: &Options, w: &mut [f64]) {
        let _ = t;
        for (w, (a, b)) in w.iter_mut().zip(y0.iter().zip(y1)) {
            *w = o.atol + o.rtol * a.abs().max(b.abs());
        }
    }
}

/// Why a step could not be completed; the step is retried smaller.
#[derive(Clone, Debug)]
pub enum StepFailure {
    /// J ≤ φsR (or J ≤ 0) at a point.
    Compaction {
        location: String,
        j: f64,
        phi_sr: f64,
    },
    /// Anything else: a singular Newton matrix, a non-finite value,
    /// a Newton iteration that did not converge.
    Numerical(String),
    /// The observer asked to stop (a signal); not retried.
    Stopped,
}

impl std::fmt::Display for StepFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StepFailure::Compaction {
                location,
                j,
                phi_sr,
            } => {
                write!(
                    f,
                    "compaction at {location}: J = {j:.6} ≤ phi_sR = {phi_sr}"
                )
            }
            StepFailure::Numerical(s) => f.write_str(s),
            StepFailure::Stopped => f.write_str("stopped on request"),
        }
    }
}

/// Tolerances and limits.
#[derive(Clone, Debug)]
pub struct Options {
    /// relative local error tolerance
    pub rtol: f64,
    /// absolute local error tolerance (units of y)
    pub atol: f64,
    /// first step size (s)
    pub h_initial: f64,
    /// largest step size (s)
    pub h_max: f64,
    /// smallest step size before giving up (s)
    pub h_min: f64,
    /// Newton iterations per stage before the step is retried smaller
    pub max_newton: usize,
    /// Times where the right-hand side has a kink (a load ramp's end): the
    /// stage guess does not extrapolate the past across them.
    pub breakpoints: Vec<f64>,
}

/// Counters reported in the summary.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct Stats {
    pub steps: usize,
    pub rejected_steps: usize,
    pub newton_iterations: usize,
    pub jacobians: usize,
    pub rhs_evaluations: usize,
}

/// An accepted step as seen by the caller's observer.
pub struct StepView<'a> {
    pub t_start: f64,
    pub h: f64,
    /// Stage values `Y_i`; the last is the new state.
    pub stages: &'a [Vec<f64>],
    /// The last stage's derivative `(Y_s − Z_s)/(hγ)`, the method's own
    /// `ẏ` at the new state (stiffly accurate: the next step's first
    /// stage derivative).
    pub derivative: &'a [f64],
    /// True when the step ended on one of the requested stop times.
    pub at_stop: bool,
}

const S: usize = 4;
const NEWTON_TOL: f64 = 0.1;
/// Fresh Newton matrices a stalled stage may take before the step is cut.
/// On quasi-static columns each stage is a nonlinear steady solve, and
/// with top cells of 38 nm one refresh was not enough: k0R = 1e-8 took
/// 586 steps (305 rejected); with four, 48 (11 rejected); 8 gains nothing.
/// The paper's study, whose stages rarely stall, takes 2% more Newton
/// iterations than with one.
const MAX_REFRESHES: usize = 4;
/// Newton's tolerance for the last stage, which is the step's result.
///
/// DESIGN: the profiles' Q and f at the drained surface are differences of
/// the state over its thin top cells (tens of nm). When the outflow too was
/// such a difference, a Newton correction of 0.1 of the error weight left
/// it 5–7% off at an output time (Aminian at k0R = 1e-13, t = 10 and 12 s,
/// outputs every second). The outflow now comes from the column's volume
/// balance, but 0.01 stays: at 0.03 the stage derivatives (Y − Z)/(hγ)
/// carry the Newton error into the embedded error estimate at any step
/// size, and a 2401-node run at rtol 1e-8 (Coles–Hartman, 1e-13) failed
/// with its error test stuck at 1.01 of the tolerance. The inner stages
/// need no more: the last stage's stiff solve damps their errors.
const NEWTON_TOL_LAST: f64 = 0.01;
const GAMMA: f64 = 1767732205903.0 / 4055673282236.0;

/// Kennedy & Carpenter (2003), ESDIRK3(2)4L[2]SA: `(c, A, b, b̂)`.
pub fn tableau() -> ([f64; S], [[f64; S]; S], [f64; S], [f64; S]) {
    let c = [0.0, 1767732205903.0 / 2027836641118.0, 3.0 / 5.0, 1.0];
    let b = [
        1471266399579.0 / 7840856788654.0,
        -4482444167858.0 / 7529755066697.0,
        11266239266428.0 / 11593286722821.0,
        GAMMA,
    ];
    let a = [
        [0.0; S],
        [GAMMA, GAMMA, 0.0, 0.0],
        [
            2746238789719.0 / 10658868560708.0,
            -640167445237.0 / 6845629431997.0,
            GAMMA,
            0.0,
        ],
        b,
    ];
    let bhat = [
        2756255671327.0 / 12835298489170.0,
        -10771552573575.0 / 22201958757719.0,
        9247589265047.0 / 10645013368117.0,
        2193209047091.0 / 5459859503100.0,
    ];
    (c, a, b, bhat)
}

/// `y += a x`.
fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y += a * x;
    }
}

fn weighted_rms(v: &[f64], w: &[f64]) -> f64 {
    let n = v.len() as f64;
    let s: f64 = v.iter().zip(w).map(|(e, w)| (e / w).powi(2)).sum();
    (s / n).sqrt()
}

/// The last accepted step's start: state, derivative and the step's length.
struct Past {
    y: Vec<f64>,
    f: Vec<f64>,
    h: f64,
}

/// Scratch space of one integration: stage values, stage derivatives and
/// the vectors of the Newton iteration.
struct Workspace {
    k: Vec<Vec<f64>>,
    stages: Vec<Vec<f64>>,
    z: Vec<f64>,
    r: Vec<f64>,
    fy: Vec<f64>,
    w: Vec<f64>,
    /// The last Newton correction taken in full.
    d: Vec<f64>,
    /// The last contraction rate of Newton's iteration, carried from stage
    /// to stage and step to step (Hairer & Wanner's θ).
    rate: f64,
    /// The state one step back and that step's length, for the stage
    /// predictor; `None` at the start.
    previous: Option<Past>,
    /// Whether `w` holds weights for the current state.
    weights_current: bool,
    /// Whether the step starts on one of [`Options::breakpoints`].
    after_kink: bool,
}

/// Consecutive rejected attempts of one step before the run gives up. With
/// the step cut 4× per failed solve and ≥ 1.1× per failed error test, this
/// is far more than reaching `h_min` from any sane step needs, so it only
/// stops an input that keeps failing at a step the controller cannot shrink.
pub const MAX_CONSECUTIVE_REJECTIONS: usize = 60;

/// Integrate from `(t0, y0)` through the sorted `stops` (the last is the end
/// time). A stop is stepped onto exactly, and the step after it is the
/// controller's, not a restart: on the column, restarting at `h_initial`
/// after the end of the load ramp changed no reported value by more than
/// 1e-5 (relative) at any output time, for 7 more steps. `observe` is
/// called after every accepted step. On success
/// returns the final state; on failure the time, step size and reason of
/// the last failure, so the caller can report them.
pub fn integrate<P: StiffProblem>(
    problem: &mut P,
    t0: f64,
    y0: &[f64],
    stops: &[f64],
    options: &Options,
    stats: &mut Stats,
    mut observe: impl FnMut(&StepView) -> bool,
) -> Result<Vec<f64>, (f64, f64, StepFailure)> {
    let (c, a, b, bhat) = tableau();
    let n = problem.dim();
    let mut t = t0;
    let mut y = y0.to_vec();
    let mut ws = Workspace {
        k: vec![vec![0.0; n]; S],
        stages: vec![vec![0.0; n]; S],
        z: vec![0.0; n],
        r: vec![0.0; n],
        fy: vec![0.0; n],
        w: vec![0.0; n],
        d: vec![0.0; n],
        rate: 0.5,
        previous: None,
        weights_current: false,
        after_kink: false,
    };
    let mut h = options.h_initial.min(options.h_max);
    let mut fsal_valid = false;
    let mut rejections = 0usize;

    for &stop in stops {
        while t < stop {
            if !fsal_valid {
                stats.rhs_evaluations += 1;
                problem.rhs(t, &y, &mut ws.k[0]).map_err(|e| (t, h, e))?;
                fsal_valid = true;
            }
            let (h_step, hit) = super::schedule::step_toward(t, stop, h);
            let outcome = attempt(problem, t, h_step, &y, &c, &a, options, stats, &mut ws);
            let failure = match outcome {
                Ok(()) => {
                    // Embedded error estimate: h Σ (b_i − b̂_i) k_i.
                    ws.r.iter_mut().for_each(|v| *v = 0.0);
                    for j in 0..S {
                        axpy(h_step * (b[j] - bhat[j]), &ws.k[j], &mut ws.r);
                    }
                    problem.error_weights(t + h_step, &y, &ws.stages[S - 1], options, &mut ws.w);
                    let err = weighted_rms(&ws.r, &ws.w);
                    // On acceptance these are the weights at the new state;
                    // on rejection the step restarts from the old one.
                    ws.weights_current = err <= 1.0;
                    // Elementary controller for an embedded order of 2.
                    let factor = if err > 0.0 {
                        0.9 * err.powf(-1.0 / 3.0)
                    } else {
                        5.0
                    };
                    if err <= 1.0 {
                        stats.steps += 1;
                        problem.accept();
                        let t_new = if hit { stop } else { t + h_step };
                        let go_on = observe(&StepView {
                            t_start: t,
                            h: h_step,
                            stages: &ws.stages,
                            derivative: &ws.k[S - 1],
                            at_stop: hit,
                        });
                        t = t_new;
                        if !go_on {
                            return Err((t, h_step, StepFailure::Stopped));
                        }
                        let mut past = ws.previous.take().unwrap_or_else(|| Past {
                            y: y.clone(),
                            f: y.clone(),
                            h: 0.0,
                        });
                        past.y.copy_from_slice(&y);
                        past.f.copy_from_slice(&ws.k[0]);
                        past.h = h_step;
                        // DESIGN: extrapolating the ramp's trend past its
                        // end made every stage of the next step diverge at
                        // first (down to 0.07 s steps, and 30% of a run's
                        // Newton iterations at the shipped case).
                        let kink = hit
                            && options
                                .breakpoints
                                .iter()
                                .any(|&b| (b - t_new).abs() <= 1e-12 * t_new.abs().max(1.0));
                        ws.previous = if kink { None } else { Some(past) };
                        ws.after_kink = kink;
                        y.copy_from_slice(&ws.stages[S - 1]);
                        // Stiffly accurate: the last stage derivative is f(t_new, y_new).
                        let (first, rest) = ws.k.split_at_mut(1);
                        first[0].copy_from_slice(&rest[S - 2]);
                        // That is the left limit; where f jumps at a kink the
                        // next step starts from the right one. The left one
                        // integrated the ramp's rate into part of the step
                        // after it: a drift of 5e-7 of the platen's displacement in
                        // the displacement-controlled column, where the
                        // right one keeps it to round-off.
                        if kink
                            && problem
                                .rhs_after(t_new, &y, &mut ws.k[0])
                                .map_err(|e| (t_new, h_step, e))?
                        {
                            stats.rhs_evaluations += 1;
                        }
                        let grow = if rejections > 0 {
                            factor.min(1.0)
                        } else {
                            factor.min(5.0)
                        };
                        // Keep the controller's step if we only shortened to land.
                        let base = if hit || h_step < h {
                            h.max(h_step)
                        } else {
                            h_step
                        };
                        h = (base * grow.max(0.2)).min(options.h_max);
                        rejections = 0;
                        continue;
                    }
                    h = h_step * factor.clamp(0.1, 0.9);
                    StepFailure::Numerical(format!(
                        "the local error test keeps failing (error {err:.2e} of the tolerance)"
                    ))
                }
                Err(failure) => {
                    h = h_step * 0.25;
                    failure
                }
            };
            stats.rejected_steps += 1;
            rejections += 1;
            // (and a step below 1e-14 of t would barely move it)
            if h < options.h_min.max(1e-14 * t.abs()) || rejections >= MAX_CONSECUTIVE_REJECTIONS {
                return Err((t, h, failure));
            }
        }
    }
    Ok(y)
}

/// One step of size `h` from `(t, y)`: the stage values and derivatives.
///
/// Simplified Newton with the matrix `I − hγ ∂f/∂y` taken at the step's
/// start. When a stage's iteration stalls, the matrix is re-evaluated (up
/// to [`MAX_REFRESHES`] times) at the current iterate before the step is given up: on quasi-static
/// columns (large k0R, hγ‖∂f/∂y‖ ≫ 1) each stage is a nonlinear steady
/// solve, and with Forchheimer's √|H| flux the start-of-step matrix is too
/// far off for any step the error test would accept.
#[allow(clippy::too_many_arguments)]
fn attempt<P: StiffProblem>(
    problem: &mut P,
    t: f64,
    h: f64,
    y: &[f64],
    c: &[f64; S],
    a: &[[f64; S]; S],
    o: &Options,
    stats: &mut Stats,
    ws: &mut Workspace,
) -> Result<(), StepFailure> {
    let n = y.len();
    let hg = h * GAMMA;
    // DESIGN: ∂f/∂y is evaluated afresh for every step. Keeping it while
    // Newton contracts fast (RADAU5's rule) was measured on the paper's
    // study: 15% more Newton iterations ate the saved Jacobians.
    stats.jacobians += 1;
    problem.prepare(t, y, hg)?;
    // Newton's test uses the weights of the last accepted step, which
    // ended at this `y` (computed afresh only at the start).
    if !ws.weights_current {
        problem.error_weights(t, y, y, o, &mut ws.w);
        ws.weights_current = true;
    }
    ws.stages[0].copy_from_slice(y);
    for i in 1..S {
        let ti = t + c[i] * h;
        // Z_i = y + h Σ_{j<i} a_ij k_j. The guess for Y_i is the cubic
        // Hermite through the last two states and their slopes, extrapolated
        // (an O(h⁴) guess, the order of the local error, so most stages
        // need one Newton update), or Z_i + hγ k_{i−1} when there is no
        // smooth past. This step's own stage values are no better a basis:
        // they are accurate only to the stage order (2), and a cubic through
        // them doubled the iterations of the last stage.
        let s_i = c[i] * h;
        ws.z.copy_from_slice(y);
        for j in 0..i {
            axpy(h * a[i][j], &ws.k[j], &mut ws.z);
        }
        let (stage, z) = (&mut ws.stages[i], &ws.z);
        // Extrapolating a cubic far past its interval amplifies its error
        // like θ³: after the step grew more than 1.5×, the plain guess.
        match ws.previous.as_ref().filter(|p| s_i <= 1.5 * p.h) {
            Some(past) => {
                // θ = 1 + s/h_past on the past step's unit interval.
                let th = 1.0 + s_i / past.h;
                let (t2, t3) = (th * th, th * th * th);
                let (h00, h10) = (2.0 * t3 - 3.0 * t2 + 1.0, t3 - 2.0 * t2 + th);
                let (h01, h11) = (-2.0 * t3 + 3.0 * t2, t3 - t2);
                let k0 = &ws.k[0];
                for m in 0..n {
                    stage[m] = h00 * past.y[m]
                        + h10 * past.h * past.f[m]
                        + h01 * y[m]
                        + h11 * past.h * k0[m];
                }
            }
            // Just past a kink the slopes are the old side's: the
            // start state is the better guess (the stiff part of the column
            // is already at its quasi-static state there).
            None if ws.after_kink => stage.copy_from_slice(y),
            None => {
                stage.copy_from_slice(z);
                axpy(hg, &ws.k[i - 1], stage);
            }
        }
        let mut refreshed = 0;
        loop {
            match newton_stage(problem, ti, hg, i, o, stats, ws) {
                Ok(()) => break,
                Err(e) if refreshed >= MAX_REFRESHES => return Err(e),
                Err(_) => {
                    refreshed += 1;
                    stats.jacobians += 1;
                    let (stages, fresh) = (&ws.stages[i], &ws.z);
                    // Restart from the predictor if the iterate went bad.
                    let at = if stages.iter().all(|v| v.is_finite()) {
                        stages.clone()
                    } else {
                        fresh.clone()
                    };
                    problem.prepare(ti, &at, hg)?;
                    ws.stages[i].copy_from_slice(&at);
                }
            }
        }
        for m in 0..n {
            ws.k[i][m] = (ws.stages[i][m] - ws.z[m]) / hg;
        }
    }
    Ok(())
}

/// Newton's iteration for stage `i`: `Y − Z − hγ f(t_i, Y) = 0`, from the
/// guess in `ws.stages[i]`.
///
/// Damped by Deuflhard's natural monotonicity test: a correction that does
/// not shrink the next one (measured with the same matrix) is halved, up to
/// four times, before the iteration is given up. Forchheimer's flux grows
/// like √|H| at high speed, and undamped Newton on such a law overshoots
/// and oscillates: at k0R = 1e-8 every step was cut until it fell below
/// the minimum.
fn newton_stage<P: StiffProblem>(
    problem: &mut P,
    ti: f64,
    hg: f64,
    i: usize,
    o: &Options,
    stats: &mut Stats,
    ws: &mut Workspace,
) -> Result<(), StepFailure> {
    let n = ws.z.len();
    // The norm of the last correction taken, and the fraction of it taken.
    let mut previous = f64::INFINITY;
    let mut lambda = 1.0;
    for it in 0..o.max_newton {
        stats.newton_iterations += 1;
        stats.rhs_evaluations += 1;
        if i == S - 1 {
            problem.rhs(ti, &ws.stages[i], &mut ws.fy)?;
        } else {
            problem.rhs_inner(ti, &ws.stages[i], &mut ws.fy)?;
        }
        for m in 0..n {
            ws.r[m] = -(ws.stages[i][m] - ws.z[m] - hg * ws.fy[m]);
        }
        problem.solve(&mut ws.r);
        if ws.r.iter().any(|x| !x.is_finite()) {
            return Err(StepFailure::Numerical(format!(
                "non-finite Newton update in stage {i}"
            )));
        }
        let norm = weighted_rms(&ws.r, &ws.w);
        if it > 0 && norm > (1.0 - 0.25 * lambda) * previous {
            if lambda <= 1.0 / 16.0 {
                return Err(StepFailure::Numerical(format!(
                    "Newton diverging in stage {i} (1/16 of the correction does not reduce it)"
                )));
            }
            // Back off along the last correction: Y_k + λ/2 Δ_k.
            let back = 0.5 * lambda;
            axpy(-back, &ws.d, &mut ws.stages[i]);
            lambda -= back;
            continue;
        }
        if it > 0 && lambda == 1.0 {
            ws.rate = (norm / previous).max(1e-3);
        }
        axpy(1.0, &ws.r, &mut ws.stages[i]);
        ws.d.copy_from_slice(&ws.r);
        // Stop when the remaining error, ≈ θ/(1−θ)·|Δ|, is far below the
        // local error tolerance. On the first iteration θ is the rate seen
        // last (Hairer & Wanner, Solving ODEs II, §IV.8): when the iteration
        // contracts fast, one update is enough, which halves the cost of a
        // step on the column.
        let rate = ws.rate.min(0.9);
        let remaining = rate / (1.0 - rate) * norm;
        let tol = if i == S - 1 {
            NEWTON_TOL_LAST
        } else {
            NEWTON_TOL
        };
        if remaining < tol || norm < 1e-10 {
            if it == 0 {
                // Let θ drift back up (θ^0.8, as Hairer's codes do), so an
                // old small rate is re-measured rather than trusted forever.
                ws.rate = ws.rate.powf(0.8);
            }
            return Ok(());
        }
        previous = norm;
        lambda = 1.0;
    }
    Err(StepFailure::Numerical(format!(
        "Newton did not converge in {} iterations in stage {i}",
        o.max_newton
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_conditions_and_l_stability() {
        let (c, a, b, bhat) = tableau();
        let sum = |v: &[f64]| v.iter().sum::<f64>();
        // Row sums equal c (to the rounding of the published rationals).
        for i in 0..S {
            assert!((sum(&a[i]) - c[i]).abs() < 1e-12, "row {i}");
        }
        let bc: f64 = (0..S).map(|i| b[i] * c[i]).sum();
        let bc2: f64 = (0..S).map(|i| b[i] * c[i] * c[i]).sum();
        let bac: f64 = (0..S)
            .map(|i| b[i] * (0..S).map(|j| a[i][j] * c[j]).sum::<f64>())
            .sum();
        // Third order: Σb = 1, Σbc = 1/2, Σbc² = 1/3, Σ b A c = 1/6.
        assert!((sum(&b) - 1.0).abs() < 1e-12);
        assert!((bc - 0.5).abs() < 1e-12);
        assert!((bc2 - 1.0 / 3.0).abs() < 1e-12);
        assert!((bac - 1.0 / 6.0).abs() < 1e-12);
        // Embedded: second order.
        let bhc: f64 = (0..S).map(|i| bhat[i] * c[i]).sum();
        assert!((sum(&bhat) - 1.0).abs() < 1e-12);
        assert!((bhc - 0.5).abs() < 1e-12);
        // Stiffly accurate (b = last row) and L-stable: R(∞) = 0 follows
        // from stiff accuracy with an explicit first stage and a
        // nonsingular implicit block; check R(z) for large |z| directly.
        assert_eq!(a[S - 1], b);
        let r = stability(&a, -1e8);
        assert!(r.abs() < 1e-6, "R(-1e8) = {r}");
    }

    /// R(z) of the method for y' = λy, z = hλ.
    fn stability(a: &[[f64; S]; S], zz: f64) -> f64 {
        let mut y = [0.0; S];
        for i in 0..S {
            let mut s = 1.0;
            for j in 0..i {
                s += zz * a[i][j] * y[j];
            }
            y[i] = s / (1.0 - zz * a[i][i]);
        }
        y[S - 1]
    }

    /// y' = −λ (y − cos t) − sin t: solution cos t + e^{−λt}(y0 − 1).
    struct Prothero {
        lambda: f64,
        c: f64,
    }
    impl StiffProblem for Prothero {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), StepFailure> {
            dy[0] = -self.lambda * (y[0] - t.cos()) - t.sin();
            Ok(())
        }
        fn prepare(&mut self, _t: f64, _y: &[f64], c: f64) -> Result<(), StepFailure> {
            self.c = c;
            Ok(())
        }

        fn solve(&self, b: &mut [f64]) {
            b[0] /= 1.0 + self.c * self.lambda;
        }
    }

    #[test]
    fn stiff_problem_error_falls_with_tolerance() {
        let mut errors = vec![];
        for &rtol in &[1e-4, 1e-6, 1e-8] {
            let mut p = Prothero {
                lambda: 1e6,
                c: 0.0,
            };
            let o = Options {
                rtol,
                atol: rtol,
                h_initial: 1e-6,
                h_max: 1.0,
                h_min: 1e-14,
                max_newton: 8,
                breakpoints: Vec::new(),
            };
            let mut st = Stats::default();
            let y = integrate(&mut p, 0.0, &[2.0], &[1.0, 3.0], &o, &mut st, |_| true).unwrap();
            errors.push((y[0] - 3.0f64.cos()).abs());
            assert!(
                st.steps < 2000,
                "stiffness must not limit the step: {} steps",
                st.steps
            );
        }
        // Global error tracks the tolerance (within a factor of 10) and falls.
        assert!(
            errors[0] < 1e-3 && errors[1] < 1e-5 && errors[2] < 1e-7,
            "{errors:?}"
        );
        assert!(errors[2] < errors[1] && errors[1] < errors[0]);
    }
}
