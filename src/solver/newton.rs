//! Newton's method with a kept tangent and a backtracking line search, for
//! any discrete system that can assemble its residual (and its tangent
//! into a linear solver).
//!
//! DESIGN: the algorithm knows no physics. The system says how to measure
//! its residual (normalised max-norms of its two fields), how to factor and
//! solve with its tangent, what a correction weighs against the time
//! integrator's error weights, and which failures at a trial point a
//! shorter step may avoid (a compacted quadrature point). `physics::problem`
//! implements it for one implicit step of the 3D problem.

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
}

/// What Newton needs of a system.
pub trait NewtonSystem {
    type Error;
    /// The residual at `x` (every unknown); with `tangent`, the tangent
    /// too, ready for [`NewtonSystem::factor`].
    fn assemble(&mut self, x: &[f64], tangent: bool) -> Result<Vec<f64>, Self::Error>;
    /// Normalised max-norms of the residual's two fields (u, p).
    fn norms(&self, r: &[f64]) -> (f64, f64);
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
}

/// Solve from the guess in `x`. `kept`: a factorization from before may be
/// used first (modified Newton). `log` receives the normalised residuals
/// per iteration as they come, for a failed step's message.
///
/// Convergence: both normalised residuals below `tol` and the last
/// correction below `correction_limit` error weights; a residual at
/// round-off (1e-14) also ends it, so the test can always be met.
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
    for it in 0..=c.max_iterations {
        let (nu, np) = sys.norms(&r);
        log.push((nu, np));
        if (nu < c.tol && np < c.tol && correction <= c.correction_limit)
            || (nu < 1e-14 && np < 1e-14)
        {
            return Ok(Converged {
                iterations: it,
                residual: r,
            });
        }
        if it == c.max_iterations {
            break;
        }
        if need_tangent {
            if let Err(e) = sys.factor() {
                sys.fall_back(&e)?;
                r = sys.assemble(x, true)?;
                continue;
            }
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
        let merit = nu.max(np);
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
        }
        r = rn;
        if c.modified {
            // A slow contraction means the kept tangent is stale.
            need_tangent = new_merit > 0.5 * merit;
            if need_tangent {
                r = sys.assemble(x, true)?;
            }
        }
    }
    sys.discard_factorization();
    Err(sys.no_convergence(log.clone()))
}
