//! Newton's method with a kept tangent and a backtracking line search, for
//! any discrete system that can assemble its residual (and its tangent
//! into a linear solver).
//!
//! DESIGN: the algorithm knows no physics. The system says how to measure
//! its residual (normalised max-norms of its two fields), how to factor and
//! solve with its tangent, what a correction weighs against the time
//! integrator's error weights, and which failures at a trial point a
//! shorter step may avoid (a compacted quadrature point). `physics::problem`
//! implements it for one implicit step of the 3D problem. With an
//! iterative linear solver the iteration is inexact: each solve's relative
//! tolerance is set by [`Forcing`].

/// Newton's controls.
#[derive(Clone, Copy, Debug)]
pub struct NewtonControls {
    /// the normalised residuals must fall below this
    pub tol: f64,
    /// iterations allowed
    pub max_iterations: usize,
    /// keep the factorization while the residual contracts at least 2× per
    /// iteration (modified Newton), instead of refactoring every iteration
    pub modified: bool,
    /// the last correction must be below this many error weights (when the
    /// system has weights)
    pub correction_limit: f64,
    /// how accurately an iterative linear solver solves (ignored by
    /// direct solvers)
    pub forcing: Forcing,
    /// the contraction rate a kept factorization showed in an earlier
    /// solve ([`Converged::rate`]), if it is used again
    pub rate: Option<f64>,
}

/// How much a contraction rate measured in an earlier solve is inflated
/// before it stands for this one's (the kept tangent ages as Δt moves).
const RATE_SAFETY: f64 = 2.0;

/// The error left after a correction of size `correction` (in error
/// weights) by an iteration contracting at `rate`: `ρ/(1 − ρ)·‖δ‖`, the
/// geometric series of the corrections still to come. `None` when the rate
/// is too slow to say (then the next correction must be computed).
fn remaining_error(correction: f64, rate: f64) -> Option<f64> {
    let rho = RATE_SAFETY * rate;
    (rho < 0.5).then(|| correction * rho / (1.0 - rho))
}

/// The forcing term of inexact Newton: the relative linear residual each
/// iteration's solve may leave.
///
/// DESIGN: Eisenstat & Walker's choice 2 (SIAM J. Sci. Comput. 17, 1996),
/// η_k = γ (‖F_k‖/‖F_{k−1}‖)^α with γ = 0.9, α = 2, kept from falling
/// faster than γ η_{k−1}^α while that is above 0.1, within [min, max];
/// and, after Kelley (Iterative Methods for Linear and Nonlinear
/// Equations, 1995, §6.3), never below `floor · tol / ‖F_k‖`: a solve more
/// accurate than the Newton tolerance needs is oversolving. A fixed,
/// tight tolerance made every Krylov solve reach 1e-8 while the step's
/// nonlinear residual needed a few orders in all (issue 10).
#[derive(Clone, Copy, Debug)]
pub struct Forcing {
    /// the first iteration's term (no ratio yet)
    pub initial: f64,
    pub min: f64,
    pub max: f64,
    /// the fraction of `tol / ‖F_k‖` the term may not go below (Newton's
    /// max-norm and the Krylov solver's 2-norm differ: a full 1 would
    /// undersolve)
    pub floor: f64,
}

impl Default for Forcing {
    fn default() -> Self {
        // Measured on the default mesh (11.8k unknowns, Tek, the first
        // 10 s; README, "Iterative solver (PETSc)"): η_max = 0.1 let
        // Newton stall just above its tolerance (the Krylov solver's 2-norm
        // fell 10×, Newton's max-norm did not, and every iteration
        // refactored), 1e-2 did not; a first term of 1e-2 took 15% more
        // Newton iterations than 1e-3.
        Forcing {
            initial: 1e-3,
            min: 1e-8,
            max: 1e-2,
            floor: 0.01,
        }
    }
}

impl Forcing {
    const GAMMA: f64 = 0.9;
    const ALPHA: f64 = 2.0;

    /// The term for an iteration at merit `merit` after one with
    /// `(eta, merit)` (`None` for the first), with Newton tolerance `tol`;
    /// `correction` is the last correction in error weights (infinite
    /// before the first) and `limit` the one convergence needs.
    pub fn term(
        &self,
        merit: f64,
        last: Option<(f64, f64)>,
        tol: f64,
        correction: f64,
        limit: f64,
    ) -> f64 {
        // The next correction is about η times this one (or less: the
        // tangent's own error adds to η): it is to pass the correction test,
        // which can fail long after the residual passed (the p of a residual
        // at tolerance can be far off, see `physics::problem::Problem3d::newton`).
        let for_correction = if correction.is_finite() && correction > 0.0 {
            0.5 * limit / correction
        } else {
            f64::INFINITY
        };
        if merit <= tol {
            // Only the correction test is left: the residual needs nothing.
            let eta = if for_correction.is_finite() {
                for_correction
            } else {
                self.initial
            };
            return eta.clamp(self.min, self.max);
        }
        let mut eta = match last {
            None => self.initial,
            Some((eta_prev, merit_prev)) => {
                let eta = Self::GAMMA * (merit / merit_prev).powf(Self::ALPHA);
                let safeguard = Self::GAMMA * eta_prev.powf(Self::ALPHA);
                if safeguard > 0.1 {
                    eta.max(safeguard)
                } else {
                    eta
                }
            }
        };
        eta = eta.max(self.floor * tol / merit).min(for_correction);
        eta.clamp(self.min, self.max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_forcing_term_follows_the_residual_and_the_correction_test() {
        let f = Forcing::default();
        let (tol, limit) = (1e-10, 0.1);
        // The first iteration: the initial term.
        assert_eq!(f.term(1e-5, None, tol, f64::INFINITY, limit), f.initial);
        // A fast contraction (1e-5 → 1e-8) asks for an accurate solve
        // (0.9·(1e-3)² = 9e-7), but not beyond what the tolerance needs:
        // floor · tol / merit = 0.01 · 1e-10 / 1e-8 = 1e-4.
        let eta = f.term(1e-8, Some((1e-3, 1e-5)), tol, 1.0, limit);
        assert!((eta - 1e-4).abs() < 1e-12 * eta.max(1.0), "{eta}");
        // A slow contraction: the term stays at its largest.
        assert_eq!(f.term(5e-6, Some((1e-3, 1e-5)), tol, 1.0, limit), f.max);
        // The residual passed, the correction (20 weights) did not: the
        // next correction is to be half the limit, η = 0.5 · 0.1 / 20.
        let eta = f.term(1e-12, Some((1e-4, 1e-9)), tol, 20.0, limit);
        assert!((eta - 2.5e-3).abs() < 1e-15, "{eta}");
        // … and a huge correction is capped at the smallest term.
        assert_eq!(f.term(1e-12, Some((1e-4, 1e-9)), tol, 1e12, limit), f.min);
        // A residual far above tolerance with a large correction: the
        // correction's need wins over EW's loose term.
        assert_eq!(f.term(1e-3, Some((1e-2, 1.1e-3)), tol, 50.0, limit), 1e-3);
    }

    /// f(x) = x − 1 solved with a kept slope of 1.01: modified Newton
    /// contracts the error by ρ = 1 − 1/1.01 ≈ 0.0099 per iteration.
    struct Line;

    impl NewtonSystem for Line {
        type Error = ();
        fn assemble(&mut self, x: &[f64], _: bool) -> Result<Vec<f64>, ()> {
            Ok(vec![x[0] - 1.0])
        }
        fn norms(&self, r: &[f64]) -> (f64, f64) {
            (r[0].abs(), 0.0)
        }
        fn factor(&mut self) -> Result<(), String> {
            Ok(())
        }
        fn solve(&mut self, r: &[f64]) -> Result<Vec<f64>, String> {
            Ok(vec![-r[0] / 1.01])
        }
        fn fall_back(&mut self, _: &str) -> Result<(), ()> {
            Err(())
        }
        fn step(&self, x: &mut [f64], base: &[f64], dx: &[f64], alpha: f64) {
            x[0] = base[0] + alpha * dx[0];
        }
        fn weighted(&self, dx: &[f64]) -> Option<f64> {
            Some(dx[0].abs() / 1e-3)
        }
        fn has_weights(&self) -> bool {
            true
        }
        fn discard_factorization(&mut self) {}
        fn shorter_may_help(&self, _: &()) -> bool {
            false
        }
        fn no_convergence(&self, _: Vec<(f64, f64)>) {}
    }

    #[test]
    fn a_measured_contraction_rate_lets_one_correction_pass() {
        let controls = NewtonControls {
            tol: 1e-4,
            max_iterations: 10,
            modified: true,
            correction_limit: 0.1,
            forcing: Forcing::default(),
            rate: None,
        };
        let mut log = Vec::new();
        // Without a rate: the first correction (1.98 weights) fails the
        // test and a second one (0.0196) shows the rate.
        let mut x = vec![1.002];
        let c = solve(&mut Line, &mut x, &controls, true, &mut log).unwrap();
        assert_eq!(c.iterations, 2);
        let rate = c.rate.expect("two full corrections");
        assert!((rate - (1.0 - 1.0 / 1.01)).abs() < 1e-6, "{rate}");
        // With it, the first correction leaves 2ρ/(1 − 2ρ)·1.98 ≈ 0.040
        // weights by the estimate; the error actually left is 0.0198.
        let with_rate = NewtonControls {
            rate: Some(rate),
            ..controls
        };
        let mut x = vec![1.002];
        let c = solve(&mut Line, &mut x, &with_rate, true, &mut log).unwrap();
        assert_eq!(c.iterations, 1);
        assert!((x[0] - 1.0).abs() / 1e-3 < 0.1 * 0.5, "{}", x[0]);
        // The rate is not used unless the factorization was kept, nor when
        // it is too slow to bound the rest (2ρ ≥ 0.5).
        let mut x = vec![1.002];
        let c = solve(&mut Line, &mut x, &with_rate, false, &mut log).unwrap();
        assert_eq!(c.iterations, 2);
        let slow = NewtonControls {
            rate: Some(0.3),
            ..controls
        };
        let mut x = vec![1.002];
        let c = solve(&mut Line, &mut x, &slow, true, &mut log).unwrap();
        assert_eq!(c.iterations, 2);
    }

    /// f(x) = x − 1 with an exact tangent and an inexact solve that leaves
    /// 600 η of the correction undone: at η = 1e-3 an iteration contracts
    /// the residual by only 0.6, however fresh the tangent.
    struct Loose {
        eta: f64,
        factorizations: usize,
    }

    impl NewtonSystem for Loose {
        type Error = ();
        fn assemble(&mut self, x: &[f64], _: bool) -> Result<Vec<f64>, ()> {
            Ok(vec![x[0] - 1.0])
        }
        fn norms(&self, r: &[f64]) -> (f64, f64) {
            (r[0].abs(), 0.0)
        }
        fn inexact(&self) -> bool {
            true
        }
        fn set_forcing(&mut self, eta: f64) {
            self.eta = eta;
        }
        fn factor(&mut self) -> Result<(), String> {
            self.factorizations += 1;
            Ok(())
        }
        fn solve(&mut self, r: &[f64]) -> Result<Vec<f64>, String> {
            Ok(vec![-r[0] * (1.0 - 600.0 * self.eta)])
        }
        fn fall_back(&mut self, _: &str) -> Result<(), ()> {
            Err(())
        }
        fn step(&self, x: &mut [f64], base: &[f64], dx: &[f64], alpha: f64) {
            x[0] = base[0] + alpha * dx[0];
        }
        fn weighted(&self, _: &[f64]) -> Option<f64> {
            None
        }
        fn has_weights(&self) -> bool {
            false
        }
        fn discard_factorization(&mut self) {}
        fn shorter_may_help(&self, _: &()) -> bool {
            false
        }
        fn no_convergence(&self, _: Vec<(f64, f64)>) {}
    }

    #[test]
    fn a_loose_solve_with_a_fresh_tangent_tightens_the_forcing_term() {
        let controls = NewtonControls {
            tol: 1e-10,
            max_iterations: 20,
            modified: true,
            correction_limit: 0.1,
            forcing: Forcing::default(),
            rate: None,
        };
        let mut sys = Loose {
            eta: 0.0,
            factorizations: 0,
        };
        let mut x = vec![2.0];
        let c = solve(&mut sys, &mut x, &controls, false, &mut Vec::new())
            .expect("converges once the forcing term is tightened");
        // The first iteration (η = 1e-3) contracts by 0.6 with a fresh
        // tangent: η drops to 1e-4 (contraction 0.06) and the tangent is
        // kept. Refactoring instead, as for a stale tangent, would leave η
        // where it was (EW's term is at its cap) and never converge.
        assert_eq!(sys.factorizations, 1);
        assert!(c.iterations <= 10, "{} iterations", c.iterations);
        assert!((x[0] - 1.0).abs() < 1e-10);
    }
}

/// What Newton needs of a system.
pub trait NewtonSystem {
    type Error;
    /// The residual at `x` (every unknown); with `tangent`, the tangent
    /// too, ready for [`NewtonSystem::factor`].
    fn assemble(&mut self, x: &[f64], tangent: bool) -> Result<Vec<f64>, Self::Error>;
    /// Normalised max-norms of the residual's two fields (u, p).
    fn norms(&self, r: &[f64]) -> (f64, f64);
    /// Whether the linear solves are inexact (iterative): then Newton sets
    /// their forcing term before each.
    fn inexact(&self) -> bool {
        false
    }
    /// The relative residual the next linear solve may leave.
    fn set_forcing(&mut self, _eta: f64) {}
    /// Factor (or precondition) the last assembled tangent.
    fn factor(&mut self) -> Result<(), String>;
    /// The correction for residual `r` with the kept factorization.
    fn solve(&mut self, r: &[f64]) -> Result<Vec<f64>, String>;
    /// The linear solver failed (`why`): switch to a more robust one, whose
    /// tangent the next `assemble(_, true)` builds, or give up.
    fn fall_back(&mut self, why: &str) -> Result<(), Self::Error>;
    /// `x = base + alpha dx` on the unknowns the correction covers.
    fn step(&self, x: &mut [f64], base: &[f64], dx: &[f64], alpha: f64);
    /// The largest component of `dx`, in units of the integrator's error
    /// weights, if the system has weights.
    fn weighted(&self, dx: &[f64]) -> Option<f64>;
    /// Whether the system has error weights (then the correction is tested).
    fn has_weights(&self) -> bool;
    /// The iterations ran out: a kept factorization is not to be trusted.
    fn discard_factorization(&mut self);
    /// Whether a failure at a line-search trial point may be avoided by a
    /// shorter step.
    fn shorter_may_help(&self, e: &Self::Error) -> bool;
    /// The error for an iteration that did not converge, with the
    /// normalised residuals per iteration.
    fn no_convergence(&self, log: Vec<(f64, f64)>) -> Self::Error;
}

/// What a converged solve leaves.
#[derive(Debug)]
pub struct Converged {
    pub iterations: usize,
    /// the residual at the solution (reactions and boundary flows)
    pub residual: Vec<f64>,
    /// the largest ratio of two successive full corrections with the
    /// factorization held at the end, if two were taken: the kept
    /// tangent's contraction rate, for the next solve's `rate`
    pub rate: Option<f64>,
}

/// Solve from the guess in `x`. `kept`: a factorization from before may be
/// used first (modified Newton). `log` receives the normalised residuals
/// per iteration as they come, for a failed step's message.
///
/// Convergence: both normalised residuals below `tol` and the last
/// correction below `correction_limit` error weights; a residual at
/// round-off (1e-14) also ends it, so the test can always be met.
///
/// With a kept factorization whose contraction rate ρ an earlier solve
/// measured (`c.rate`), the first correction is tested by the error it
/// leaves, 2ρ/(1 − 2ρ)·‖δ‖, instead of by the size of a second one, as
/// CVODE and IDA carry their rate across steps (Hindmarsh et al., ACM TOMS
/// 31, 2005). On the 29k cylinder (issue 10) ρ is 0.0002–0.009: the
/// predictor is ~2.5 weights off, one correction leaves ~0.03, and each
/// step needed a second solve and residual only to show it.
pub fn solve<S: NewtonSystem>(
    sys: &mut S,
    x: &mut [f64],
    c: &NewtonControls,
    kept: bool,
    log: &mut Vec<(f64, f64)>,
) -> Result<Converged, S::Error> {
    let mut need_tangent = !(c.modified && kept);
    let mut r = sys.assemble(x, need_tangent)?;
    // weighted size of the last correction (none yet)
    let mut correction = if sys.has_weights() {
        f64::INFINITY
    } else {
        0.0
    };
    log.clear();
    // (η, merit) of the last inexact solve
    let mut last_forcing: Option<(f64, f64)> = None;
    // the rate of the factorization in use: carried from before until
    // this solve measures one, forgotten when it refactors
    let mut known_rate = if c.modified && kept { c.rate } else { None };
    let mut measured_rate: Option<f64> = None;
    // the last full correction with the factorization in use
    let mut last_full: Option<f64> = None;
    // The largest forcing term left: lowered 10× whenever an inexact
    // iteration with a fresh tangent did not contract (see below).
    let mut eta_cap = f64::INFINITY;
    for it in 0..=c.max_iterations {
        let (nu, np) = sys.norms(&r);
        log.push((nu, np));
        let left = match (measured_rate, known_rate) {
            (None, Some(rho)) => remaining_error(correction, rho).unwrap_or(correction),
            _ => correction,
        };
        if (nu < c.tol && np < c.tol && left <= c.correction_limit) || (nu < 1e-14 && np < 1e-14) {
            return Ok(Converged {
                iterations: it,
                residual: r,
                rate: measured_rate,
            });
        }
        if it == c.max_iterations {
            break;
        }
        let fresh = need_tangent;
        if need_tangent {
            if let Err(e) = sys.factor() {
                sys.fall_back(&e)?;
                r = sys.assemble(x, true)?;
                continue;
            }
            (known_rate, measured_rate, last_full) = (None, None, None);
        }
        let merit = nu.max(np);
        if sys.inexact() {
            let eta = c
                .forcing
                .term(merit, last_forcing, c.tol, correction, c.correction_limit)
                .min(eta_cap)
                .max(c.forcing.min);
            sys.set_forcing(eta);
            last_forcing = Some((eta, merit));
        }
        let dx = match sys.solve(&r) {
            Ok(dx) => dx,
            Err(e) => {
                sys.fall_back(&e)?;
                r = sys.assemble(x, true)?;
                need_tangent = true;
                continue;
            }
        };
        // Backtracking line search on the normalised residual.
        let mut alpha = 1.0;
        let base = x.to_vec();
        let mut accepted = None;
        for _ in 0..5 {
            sys.step(x, &base, &dx, alpha);
            // Full Newton assembles the next tangent with each trial (the
            // accepted one is the one it factors next).
            match sys.assemble(x, !c.modified) {
                Ok(rn) => {
                    let (a, b) = sys.norms(&rn);
                    if a.max(b) < merit || alpha < 0.1 {
                        accepted = Some((rn, a.max(b)));
                        break;
                    }
                }
                Err(e) if alpha > 0.1 && sys.shorter_may_help(&e) => {}
                Err(e) => return Err(e),
            }
            alpha *= 0.5;
        }
        let Some((rn, new_merit)) = accepted else {
            return Err(sys.no_convergence(log.clone()));
        };
        if let Some(w) = sys.weighted(&dx) {
            correction = alpha * w;
            if alpha == 1.0 {
                if let Some(previous) = last_full.filter(|&p| p > 0.0) {
                    let ratio = correction / previous;
                    measured_rate = Some(measured_rate.map_or(ratio, |m: f64| m.max(ratio)));
                }
                last_full = Some(correction);
            } else {
                last_full = None;
            }
        }
        r = rn;
        if c.modified {
            // A slow contraction means the kept tangent is stale; not so
            // of a residual already at tolerance, which is round-off
            // (iterations then go on for the correction test alone).
            let slow = new_merit > 0.5 * merit && merit > c.tol;
            // With a tangent just factored, an inexact solve is what was
            // too loose: the Krylov solver's 2-norm fell by 1/η while
            // Newton's max-norm did not halve (its largest entries sit
            // where the preconditioner is weakest: at the rank interface
            // of an MPI run, 13 refactorizations in one step on the 29k
            // mesh). Tighten the forcing term, keep the tangent.
            let loose = slow && fresh && sys.inexact();
            if loose {
                eta_cap = last_forcing.map_or(c.forcing.max, |(eta, _)| eta) / 10.0;
            }
            need_tangent = slow && !loose;
            if need_tangent {
                r = sys.assemble(x, true)?;
            }
        }
    }
    sys.discard_factorization();
    Err(sys.no_convergence(log.clone()))
}
