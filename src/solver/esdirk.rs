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
    /// Evaluate `∂f/∂y` at `(t, y)` and factor `I − c ∂f/∂y`.
    fn prepare(&mut self, t: f64, y: &[f64], c: f64) -> Result<(), StepFailure>;
    /// Overwrite `b` with `(I − c ∂f/∂y)⁻¹ b`, using the last `prepare`.
    fn solve(&self, b: &mut [f64]);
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
    /// Stage values `Y_i` at times `t_start + c_i h`; the last is the new state.
    pub stages: &'a [Vec<f64>],
    pub c: &'a [f64],
    /// Quadrature weights of the method: `∫ g(y) dt ≈ h Σ b_i g(Y_i)`, third order.
    pub b: &'a [f64],
    /// True when the step ended on one of the requested stop times.
    pub at_stop: bool,
}

const S: usize = 4;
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

fn weighted_rms(v: &[f64], y0: &[f64], y1: &[f64], o: &Options) -> f64 {
    let n = v.len() as f64;
    let s: f64 = v
        .iter()
        .zip(y0.iter().zip(y1))
        .map(|(e, (a, b))| {
            let w = o.atol + o.rtol * a.abs().max(b.abs());
            (e / w).powi(2)
        })
        .sum();
    (s / n).sqrt()
}

/// Integrate from `(t0, y0)` through the sorted `stops` (the last is the end
/// time). `observe` is called after every accepted step. On success returns
/// the final state; on failure the time, step size and reason of the last
/// failure, so the caller can report them.
pub fn integrate<P: StiffProblem>(
    problem: &mut P,
    t0: f64,
    y0: &[f64],
    stops: &[f64],
    options: &Options,
    stats: &mut Stats,
    mut observe: impl FnMut(&StepView),
) -> Result<Vec<f64>, (f64, f64, StepFailure)> {
    let (c, a, b, bhat) = tableau();
    let n = problem.dim();
    let mut t = t0;
    let mut y = y0.to_vec();
    let mut k: Vec<Vec<f64>> = vec![vec![0.0; n]; S];
    let mut stages: Vec<Vec<f64>> = vec![vec![0.0; n]; S];
    let mut z = vec![0.0; n];
    let mut r = vec![0.0; n];
    let mut fy = vec![0.0; n];
    let mut h = options.h_initial.min(options.h_max);
    let mut fsal_valid = false;
    let mut last_rejected = false;

    for &stop in stops {
        while t < stop {
            if !fsal_valid {
                stats.rhs_evaluations += 1;
                problem.rhs(t, &y, &mut k[0]).map_err(|e| (t, h, e))?;
                fsal_valid = true;
            }
            let (h_step, hit) = super::schedule::step_toward(t, stop, h);

            match attempt(
                problem,
                t,
                h_step,
                &y,
                &c,
                &a,
                options,
                stats,
                &mut k,
                &mut stages,
                &mut z,
                &mut r,
                &mut fy,
            ) {
                Ok(()) => {
                    // Embedded error estimate: h Σ (b_i − b̂_i) k_i.
                    for i in 0..n {
                        let mut e = 0.0;
                        for j in 0..S {
                            e += (b[j] - bhat[j]) * k[j][i];
                        }
                        r[i] = h_step * e;
                    }
                    let err = weighted_rms(&r, &y, &stages[S - 1], options);
                    // Elementary controller for an embedded order of 2.
                    let factor = if err > 0.0 {
                        0.9 * err.powf(-1.0 / 3.0)
                    } else {
                        5.0
                    };
                    if err <= 1.0 {
                        stats.steps += 1;
                        let t_new = if hit { stop } else { t + h_step };
                        observe(&StepView {
                            t_start: t,
                            h: h_step,
                            stages: &stages,
                            c: &c,
                            b: &b,
                            at_stop: hit,
                        });
                        t = t_new;
                        y.copy_from_slice(&stages[S - 1]);
                        // Stiffly accurate: the last stage derivative is f(t_new, y_new).
                        let (first, rest) = k.split_at_mut(1);
                        first[0].copy_from_slice(&rest[S - 2]);
                        let grow = if last_rejected {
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
                        last_rejected = false;
                    } else {
                        stats.rejected_steps += 1;
                        h = h_step * factor.clamp(0.1, 0.9);
                        last_rejected = true;
                    }
                }
                Err(failure) => {
                    stats.rejected_steps += 1;
                    h = h_step * 0.25;
                    last_rejected = true;
                    if h < options.h_min {
                        return Err((t, h, failure));
                    }
                }
            }
            if h < options.h_min {
                return Err((
                    t,
                    h,
                    StepFailure::Numerical("local error test keeps failing".into()),
                ));
            }
        }
    }
    Ok(y)
}

/// One step of size `h` from `(t, y)`: the stage values and derivatives.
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
    k: &mut [Vec<f64>],
    stages: &mut [Vec<f64>],
    z: &mut [f64],
    r: &mut [f64],
    fy: &mut [f64],
) -> Result<(), StepFailure> {
    let n = y.len();
    let hg = h * GAMMA;
    stats.jacobians += 1;
    problem.prepare(t, y, hg)?;
    stages[0].copy_from_slice(y);
    for i in 1..S {
        let ti = t + c[i] * h;
        // Z_i = y + h Σ_{j<i} a_ij k_j; guess Y_i = Z_i + hγ k_{i−1}.
        for m in 0..n {
            let mut s = 0.0;
            for j in 0..i {
                s += a[i][j] * k[j][m];
            }
            z[m] = y[m] + h * s;
            stages[i][m] = z[m] + hg * k[i - 1][m];
        }
        let mut previous = f64::INFINITY;
        let mut converged = false;
        for it in 0..o.max_newton {
            stats.newton_iterations += 1;
            stats.rhs_evaluations += 1;
            problem.rhs(ti, &stages[i], fy)?;
            for m in 0..n {
                r[m] = -(stages[i][m] - z[m] - hg * fy[m]);
            }
            problem.solve(r);
            for m in 0..n {
                stages[i][m] += r[m];
            }
            if r.iter().any(|x| !x.is_finite()) {
                return Err(StepFailure::Numerical(format!(
                    "non-finite Newton update in stage {i}"
                )));
            }
            let norm = weighted_rms(r, y, &stages[i], o);
            let rate = norm / previous;
            if it > 0 && rate >= 0.9 {
                return Err(StepFailure::Numerical(format!(
                    "Newton diverging in stage {i} (rate {rate:.2})"
                )));
            }
            // Stop when the remaining error, ≈ rate/(1−rate)·|Δ|, is far
            // below the local error tolerance.
            let remaining = if it == 0 {
                norm
            } else {
                rate / (1.0 - rate) * norm
            };
            if remaining < 0.1 || norm < 1e-10 {
                converged = true;
                break;
            }
            previous = norm;
        }
        if !converged {
            return Err(StepFailure::Numerical(format!(
                "Newton did not converge in {} iterations in stage {i}",
                o.max_newton
            )));
        }
        for m in 0..n {
            k[i][m] = (stages[i][m] - z[m]) / hg;
        }
    }
    Ok(())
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
            };
            let mut st = Stats::default();
            let y = integrate(&mut p, 0.0, &[2.0], &[1.0, 3.0], &o, &mut st, |_| {}).unwrap();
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
