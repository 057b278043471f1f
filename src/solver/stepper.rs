//! The adaptive step loop of variable-step BDF2 (backward Euler for the
//! first step) for any implicit system `M(x) ẋ + f(x) = 0`: local error
//! control, stops on breakpoints and output times, retries, and the
//! reasons a run ends early. The 3D problem (`physics::stepping`) is one
//! such system; the loop knows nothing of it.
//!
//! DESIGN: the state is one vector. Rolling back a rejected step is
//! keeping the last accepted states (at most three, newest last). The
//! local error of BDF2 is estimated with a Milne device against the
//! quadratic extrapolation through the last three states (LTE ≈ 2/9 ·
//! (x − x_pred) at constant steps); the second step uses the linear
//! extrapolation, and the first step, with nothing to extrapolate from,
//! step doubling (see [`half_steps`]).
//!
//! DESIGN (termination): every run ends. A step is retried smaller after a
//! failed implicit solve (×0.25) or a failed error test; the loop halts
//! when the next step would be below [`min_step`], after
//! [`MAX_REJECTIONS`] rejections in a row, or after [`MAX_STEPS`] steps,
//! and returns a [`Halt`] holding the state it stopped in, so that the
//! caller can name the physical cause.

use super::bdf2::{self, History};
use super::schedule::{is_output, step_toward, stop_times};

/// What the loop needs of a system.
#[allow(clippy::len_without_is_empty)] // a system always has unknowns
pub trait TransientSystem {
    /// why an implicit solve failed
    type Failure;
    /// the error weights of a state (what one unit of local error is)
    type Weights: Copy;
    /// The number of unknowns.
    fn len(&self) -> usize;
    /// Set the prescribed unknowns of `x` to their values at `t`.
    fn prescribe(&self, x: &mut [f64], t: f64);
    /// The error weights at the state `x`.
    fn weights(&self, x: &[f64]) -> Self::Weights;
    /// Solve the implicit step to `t` from the guess in `x`, with the
    /// past `x_n`, `x_nm1` and the step's coefficients; the solver's
    /// corrections are measured against `weights`. Returns the
    /// iterations and the residual at the solution.
    fn solve(
        &mut self,
        x: &mut [f64],
        x_n: &[f64],
        x_nm1: &[f64],
        coeffs: &History,
        t: f64,
        weights: Self::Weights,
    ) -> Result<(usize, Vec<f64>), Self::Failure>;
    /// The size of the local error estimate `e` in units of the error
    /// weights at `x` (≤ 1 passes), over the unknowns that are solved for.
    fn error_norm(&self, e: &[f64], x: &[f64]) -> f64;
    /// Whether a failure is one a smaller step cannot mend (the machine's
    /// memory exhausted): the loop then halts at once.
    fn fatal(&self, _failure: &Self::Failure) -> bool {
        false
    }
}

/// The loop's controls.
#[derive(Clone, Debug)]
pub struct StepControls {
    pub t_end: f64,
    pub dt_initial: f64,
    pub dt_max: f64,
    /// instants the solution is not smooth across (kinks of the loads):
    /// steps end on them
    pub breakpoints: Vec<f64>,
    /// the requested output times: steps end on them too
    pub output_times: Vec<f64>,
}

/// Steps taken so far.
#[derive(Clone, Copy, Debug, Default)]
pub struct Counts {
    pub steps: usize,
    pub rejected_steps: usize,
    /// implicit-solver iterations, rejected steps' included
    pub newton_iterations: usize,
}

/// An accepted step, as the observer sees it.
pub struct Accepted<'a> {
    pub t: f64,
    /// the state at `t`
    pub x: &'a [f64],
    /// the residual at `x` (reactions and boundary flows)
    pub residual: &'a [f64],
    /// the step's `Δt_eff` (the residual's flows are volumes per `Δt_eff`)
    pub dt_eff: f64,
    /// the step's length
    pub h: f64,
    /// the implicit solver's iterations for this step
    pub iterations: usize,
    /// `t` is one of the requested output times
    pub output: bool,
}

/// What watches the loop: it records, writes and may stop it.
pub trait StepObserver<S> {
    type Error;
    /// Before each attempt: a reason to stop now (an interrupt).
    fn poll(&mut self, t: f64) -> Result<(), Self::Error>;
    /// After each accepted step.
    fn accepted(&mut self, sys: &S, step: &Accepted, counts: &Counts) -> Result<(), Self::Error>;
    /// After each rejected step.
    fn rejected(&mut self, counts: &Counts);
}

/// Why the loop stopped before the end.
pub enum Halt<F, E> {
    /// The local error test kept failing.
    ErrorTest {
        t: f64,
        /// the rejected state
        x: Vec<f64>,
        estimate: f64,
        rejections: usize,
        /// the step the loop would have tried next
        h: f64,
        steps: usize,
    },
    /// The implicit solve kept failing.
    Solve {
        t: f64,
        /// the solver's last iterate
        x: Vec<f64>,
        failure: F,
        rejections: usize,
        h: f64,
        steps: usize,
    },
    /// [`MAX_STEPS`] steps were taken.
    StepLimit {
        t: f64,
        x: Vec<f64>,
        h: f64,
        steps: usize,
    },
    /// The observer stopped the loop.
    Observer(E),
}

/// The smallest step (s) a run may take: far below any step the error
/// control chose in the shipped cases (≥ 3e-4 s at rtol = 1e-5, t_end = 100 s).
pub fn min_step(t_end: f64) -> f64 {
    1e-8 * t_end
}

/// The smallest step from a time `t` > 0: [`min_step`], or 1e-4 of `t` if
/// that is smaller (but not below 1e-14 of t_end).
///
/// DESIGN: an output time far earlier than the first step makes the run
/// visit times where the error test wants steps of about a tenth of t:
/// `output.times = [1e-11]` on a 200 s case was stepped onto, and at
/// t = 8e-6 s the step it needed, 8e-7 s, was refused as below 1e-8 t_end
/// = 2e-6 s, and the run stopped (the user trial of 2026-12-20). A run
/// still ends: MAX_REJECTIONS and MAX_STEPS bound it.
pub fn min_step_at(t: f64, t_end: f64) -> f64 {
    if t > 0.0 {
        min_step(t_end).min(1e-4 * t).max(1e-14 * t_end)
    } else {
        min_step(t_end)
    }
}

/// Rejected steps in a row after which a run gives up: 20 reductions by
/// at least 0.9 and at most 0.2 each, from the last accepted step.
pub const MAX_REJECTIONS: usize = 20;

/// Accepted steps after which a run gives up (the shipped cases take < 1000).
pub const MAX_STEPS: usize = 100_000;

/// Two backward-Euler half steps over [t, t + h] from `x_n`: the first
/// step's second answer. Returns the midpoint state, the end state, its
/// residual and the iterations.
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
fn half_steps<S: TransientSystem>(
    sys: &mut S,
    x_n: &[f64],
    t: f64,
    h: f64,
) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>, usize), S::Failure> {
    let half = History::backward_euler(0.5 * h);
    let mut xm = x_n.to_vec();
    sys.prescribe(&mut xm, t + 0.5 * h);
    let w = sys.weights(&xm);
    let (its1, _) = sys.solve(&mut xm, x_n, x_n, &half, t + 0.5 * h, w)?;
    let mut x2 = xm.clone();
    sys.prescribe(&mut x2, t + h);
    let w = sys.weights(&x2);
    let (its2, r) = sys.solve(&mut x2, &xm, &xm, &half, t + h, w)?;
    Ok((xm, x2, r, its1 + its2))
}

/// How a run of [`integrate`] ends: its counts and, if it stopped early, why.
pub type Outcome<S, O> = (
    Counts,
    Option<Halt<<S as TransientSystem>::Failure, <O as StepObserver<S>>::Error>>,
);

/// Integrate from the state `x0` at t = 0 to `controls.t_end`, telling
/// `observer` of every accepted and rejected step. Returns the counts and,
/// if the loop stopped early, why.
pub fn integrate<S, O>(
    sys: &mut S,
    observer: &mut O,
    controls: &StepControls,
    x0: Vec<f64>,
) -> Outcome<S, O>
where
    S: TransientSystem,
    O: StepObserver<S>,
{
    let c = controls;
    let t_end = c.t_end;
    let stops = stop_times(&c.breakpoints, &c.output_times, t_end);
    let n = sys.len();
    let mut states: Vec<(f64, Vec<f64>)> = vec![(0.0, x0)]; // newest last, at most 3
    let mut counts = Counts::default();
    let mut h = c.dt_initial.min(c.dt_max);
    let mut t = 0.0;
    let mut rejected_in_a_row = 0usize;
    // (h, estimate) of the last step, if the error test rejected it
    let mut last_rejection: Option<(f64, f64)> = None;
    // (h, estimate) of the last rejected first step
    let mut first_try: Option<(f64, f64)> = None;
    for &stop in &stops {
        while t < stop {
            if let Err(e) = observer.poll(t) {
                return (counts, Some(Halt::Observer(e)));
            }
            let (hs, hit) = step_toward(t, stop, h);
            let t_new = if hit { stop } else { t + hs };
            let x_n = states[states.len() - 1].1.clone();
            let x_nm1 = states[states.len().saturating_sub(2)].1.clone();
            let h_prev = if states.len() >= 2 {
                states[states.len() - 1].0 - states[states.len() - 2].0
            } else {
                0.0
            };
            let coeffs = if states.len() >= 2 {
                History::bdf2(hs, h_prev)
            } else {
                History::backward_euler(hs)
            };
            // Predictor: extrapolation (linear, or quadratic with three states).
            let pred = bdf2::predictor(&states, t_new, hs);
            let mut xt = pred.clone();
            sys.prescribe(&mut xt, t_new);
            // The solver's corrections are measured against the error
            // weights of the state it starts from (the predictor).
            let w = sys.weights(&xt);
            let result = sys
                .solve(&mut xt, &x_n, &x_nm1, &coeffs, t_new, w)
                .or_else(|e| {
                    // A poor extrapolation can itself fail; retry from x_n once.
                    if states.len() >= 2 {
                        xt = x_n.clone();
                        sys.prescribe(&mut xt, t_new);
                        sys.solve(&mut xt, &x_n, &x_nm1, &coeffs, t_new, w)
                    } else {
                        Err(e)
                    }
                });
            let (mut its, mut r) = match result {
                Ok(ok) => ok,
                Err(failure) => {
                    counts.rejected_steps += 1;
                    rejected_in_a_row += 1;
                    observer.rejected(&counts);
                    h = hs * 0.25;
                    last_rejection = None;
                    if h < min_step_at(t, t_end)
                        || rejected_in_a_row >= MAX_REJECTIONS
                        || sys.fatal(&failure)
                    {
                        let halt = Halt::Solve {
                            t: t_new,
                            x: xt,
                            failure,
                            rejections: rejected_in_a_row,
                            h: hs,
                            steps: counts.steps,
                        };
                        return (counts, Some(halt));
                    }
                    continue;
                }
            };
            let mut dt_eff = coeffs.dt_eff;
            let mut midpoint = None;
            let err = if states.len() == 1 {
                // The first step has no earlier states to extrapolate
                // from: its error comes from step doubling.
                match half_steps(sys, &x_n, t, hs) {
                    Ok((xm, x2, r2, its2)) => {
                        let e: Vec<f64> = (0..n).map(|i| x2[i] - xt[i]).collect();
                        let mut err = sys.error_norm(&e, &x2);
                        // A load that jumps at t = 0 starts the
                        // consolidation like √t: the error relative
                        // to the state no longer falls with h, and
                        // no first step would pass. When halving h
                        // or more left the estimate above half of
                        // itself (a smooth start cuts it 4×), the
                        // start is singular and the step is taken.
                        if err > 1.0 {
                            if first_try.is_some_and(|(h0, e0)| hs <= 0.5 * h0 && err > 0.5 * e0) {
                                err = 1.0;
                            } else {
                                first_try = Some((hs, err));
                            }
                        }
                        (xt, r, its, dt_eff) = (x2, r2, its + its2, 0.5 * hs);
                        midpoint = Some((t + 0.5 * hs, xm));
                        err
                    }
                    Err(_) => f64::INFINITY,
                }
            } else {
                let e: Vec<f64> = (0..n).map(|i| xt[i] - pred[i]).collect();
                bdf2::error_constant(states.len(), hs, h_prev) * sys.error_norm(&e, &xt)
            };
            counts.newton_iterations += its;
            if err > 1.0 {
                counts.rejected_steps += 1;
                rejected_in_a_row += 1;
                observer.rejected(&counts);
                h = hs * bdf2::shrink_after(err, hs, last_rejection);
                last_rejection = Some((hs, err));
                if h < min_step_at(t, t_end) || rejected_in_a_row >= MAX_REJECTIONS {
                    let halt = Halt::ErrorTest {
                        t: t_new,
                        x: xt,
                        estimate: err,
                        rejections: rejected_in_a_row,
                        h,
                        steps: counts.steps,
                    };
                    return (counts, Some(halt));
                }
                continue;
            }
            // Accepted.
            counts.steps += 1;
            rejected_in_a_row = 0;
            last_rejection = None;
            let step = Accepted {
                t: t_new,
                x: &xt,
                residual: &r,
                dt_eff,
                h: hs,
                iterations: its,
                output: hit && is_output(&c.output_times, t_new, t_end),
            };
            if let Err(e) = observer.accepted(sys, &step, &counts) {
                return (counts, Some(Halt::Observer(e)));
            }
            if counts.steps >= MAX_STEPS {
                let halt = Halt::StepLimit {
                    t: t_new,
                    x: xt,
                    h: hs,
                    steps: counts.steps,
                };
                return (counts, Some(halt));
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
    }
    (counts, None)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ẋ = −λ (x − g(t)) with g a ramp to 1 at t = 1, held: a scalar
    /// system with a kink, solved exactly per step (it is linear).
    struct Relaxation {
        lambda: f64,
        rtol: f64,
        solves: usize,
    }

    fn ramp(t: f64) -> f64 {
        t.min(1.0)
    }

    impl TransientSystem for Relaxation {
        type Failure = ();
        type Weights = f64;
        fn len(&self) -> usize {
            1
        }
        fn prescribe(&self, _: &mut [f64], _: f64) {}
        fn weights(&self, x: &[f64]) -> f64 {
            self.rtol * (x[0].abs() + 1e-3)
        }
        fn solve(
            &mut self,
            x: &mut [f64],
            x_n: &[f64],
            x_nm1: &[f64],
            c: &History,
            t: f64,
            _: f64,
        ) -> Result<(usize, Vec<f64>), ()> {
            self.solves += 1;
            // (x − c_n x_n − c_nm1 x_nm1)/dt_eff = −λ (x − g)
            let rhs = (c.c_n * x_n[0] + c.c_nm1 * x_nm1[0]) / c.dt_eff + self.lambda * ramp(t);
            x[0] = rhs / (1.0 / c.dt_eff + self.lambda);
            Ok((1, vec![0.0]))
        }
        fn error_norm(&self, e: &[f64], x: &[f64]) -> f64 {
            e[0].abs() / self.weights(x)
        }
    }

    struct Record(Vec<(f64, f64)>);

    impl StepObserver<Relaxation> for Record {
        type Error = ();
        fn poll(&mut self, _: f64) -> Result<(), ()> {
            Ok(())
        }
        fn accepted(&mut self, _: &Relaxation, s: &Accepted, _: &Counts) -> Result<(), ()> {
            self.0.push((s.t, s.x[0]));
            Ok(())
        }
        fn rejected(&mut self, _: &Counts) {}
    }

    /// The exact solution of ẋ = −λ(x − ramp(t)), x(0) = 0.
    fn exact(l: f64, t: f64) -> f64 {
        let during = |t: f64| t - (1.0 - (-l * t).exp()) / l;
        if t <= 1.0 {
            during(t)
        } else {
            1.0 + (during(1.0) - 1.0) * (-l * (t - 1.0)).exp()
        }
    }

    /// The loop's controls for the ramp's kink at t = 1.
    fn ramp_controls(t_end: f64, output_times: Vec<f64>) -> StepControls {
        StepControls {
            t_end,
            dt_initial: 1e-3,
            dt_max: 1.0,
            breakpoints: vec![1.0],
            output_times,
        }
    }

    /// Counts the rejected steps that start at or after `kink`.
    struct RejectionsAfter {
        kink: f64,
        t: f64,
        count: usize,
    }

    impl StepObserver<Relaxation> for RejectionsAfter {
        type Error = ();
        fn poll(&mut self, t: f64) -> Result<(), ()> {
            self.t = t;
            Ok(())
        }
        fn accepted(&mut self, _: &Relaxation, _: &Accepted, _: &Counts) -> Result<(), ()> {
            Ok(())
        }
        fn rejected(&mut self, _: &Counts) {
            if self.t >= self.kink {
                self.count += 1;
            }
        }
    }

    #[test]
    fn a_kink_costs_no_run_of_rejections() {
        let controls = ramp_controls(3.0, vec![3.0]);
        let mut sys = Relaxation {
            lambda: 2.0,
            rtol: 1e-5,
            solves: 0,
        };
        let mut obs = RejectionsAfter {
            kink: 1.0,
            t: 0.0,
            count: 0,
        };
        let (_, halt) = integrate(&mut sys, &mut obs, &controls, vec![0.0]);
        assert!(halt.is_none());
        // Measured: 3 rejections after the kink; 4 when the retries assume
        // a cubic error. (Restarting BDF2 at the kink gave 2–3 here, but
        // made LDLᵀ fail on the confined-relaxation protocol: not kept.)
        assert!(obs.count <= 3, "{} rejections after the kink", obs.count);
    }

    #[test]
    fn the_loop_lands_on_stops_and_its_error_follows_the_tolerance() {
        let controls = ramp_controls(5.0, vec![0.5, 2.0, 5.0]);
        let mut worst = Vec::new();
        for rtol in [1e-3, 1e-5] {
            let mut sys = Relaxation {
                lambda: 2.0,
                rtol,
                solves: 0,
            };
            let mut rec = Record(Vec::new());
            let (counts, halt) = integrate(&mut sys, &mut rec, &controls, vec![0.0]);
            assert!(halt.is_none());
            assert_eq!(counts.steps, rec.0.len());
            for stop in [0.5, 1.0, 2.0, 5.0] {
                assert!(
                    rec.0.iter().any(|&(t, _)| t == stop),
                    "no step ends on {stop}"
                );
            }
            worst.push(
                rec.0
                    .iter()
                    .map(|&(t, x)| (x - exact(2.0, t)).abs())
                    .fold(0.0, f64::max),
            );
        }
        // The global error at rtol 1e-3 is a few rtol (the error per step
        // is ~ rtol on a decaying system; measured 2.0e-3). 100× tighter
        // rtol cuts it 100^(2/3) = 21.5× for a second-order method whose
        // steps scale as rtol^(1/3); the first-order first step and the
        // kink at t = 1 take a little of that (measured 18×). A first-order
        // loop would give 100^(1/2) = 10×, one that ignored rtol ~1×.
        assert!(worst[0] < 5e-3, "rtol 1e-3: worst error {}", worst[0]);
        assert!(worst[1] < worst[0] / 14.0, "errors {worst:?}");
    }

    #[test]
    fn a_solve_that_always_fails_halts_with_the_state_it_failed_in() {
        /// fails every solve; fatally if `.0`
        struct Failing(bool);
        impl TransientSystem for Failing {
            type Failure = &'static str;
            type Weights = ();
            fn len(&self) -> usize {
                1
            }
            fn prescribe(&self, x: &mut [f64], t: f64) {
                x[0] = t;
            }
            fn weights(&self, _: &[f64]) {}
            fn solve(
                &mut self,
                _: &mut [f64],
                _: &[f64],
                _: &[f64],
                _: &History,
                _: f64,
                _: (),
            ) -> Result<(usize, Vec<f64>), &'static str> {
                Err("no")
            }
            fn error_norm(&self, _: &[f64], _: &[f64]) -> f64 {
                0.0
            }
            fn fatal(&self, _: &&'static str) -> bool {
                self.0
            }
        }
        struct Count(usize);
        impl StepObserver<Failing> for Count {
            type Error = ();
            fn poll(&mut self, _: f64) -> Result<(), ()> {
                Ok(())
            }
            fn accepted(&mut self, _: &Failing, _: &Accepted, _: &Counts) -> Result<(), ()> {
                Ok(())
            }
            fn rejected(&mut self, _: &Counts) {
                self.0 += 1;
            }
        }
        let controls = StepControls {
            t_end: 1.0,
            dt_initial: 0.1,
            dt_max: 1.0,
            breakpoints: vec![],
            output_times: vec![],
        };
        for fatal in [false, true] {
            let mut seen = Count(0);
            let (counts, halt) = integrate(&mut Failing(fatal), &mut seen, &controls, vec![0.0]);
            let Some(Halt::Solve {
                t,
                x,
                rejections,
                failure,
                ..
            }) = halt
            else {
                panic!("expected a solve halt");
            };
            assert_eq!(failure, "no");
            assert_eq!(rejections, counts.rejected_steps);
            assert_eq!(seen.0, rejections);
            // The state holds the prescribed value at the failed step's time.
            assert_eq!(x[0], t);
            assert!(rejections <= MAX_REJECTIONS);
            // A failure no smaller step mends halts at the first.
            assert_eq!(rejections == 1, fatal, "{rejections} rejections");
        }
    }
}
