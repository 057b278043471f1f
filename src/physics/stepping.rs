//! The 3D problem as a transient system for the BDF2 step loop of
//! [`crate::solver::stepper`]: its error weights, its implicit step, what
//! is recorded after each accepted step (the history rows and the output
//! hook), and what a halted run reports.
//!
//! DESIGN (diagnosis): a run that cannot go on names the physical state,
//! not the linear algebra: the smallest J of the last iterate, its element
//! and position, t and the load; a compaction (J ≤ φsR) is reported as
//! such.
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
use super::observe::GroupObservables;
use super::postprocess::{cell_fields, CellFields, Probes};
use super::problem::{Problem3d, SolveFailure};
use crate::confined1d::HistoryRow;
use crate::error::Error;
use crate::solver::schedule::time_means;
use crate::solver::stepper::{self, Accepted, Counts, Halt, StepControls, StepObserver};

pub use crate::solver::stepper::{min_step, min_step_at};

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

/// The error weights of u (m) and p (Pa): `atol` is a strain, so a
/// length for u and a stress (× Hm) for p.
#[derive(Clone, Copy, Debug)]
pub struct ErrorWeights {
    pub u: f64,
    pub p: f64,
}

impl stepper::TransientSystem for Problem3d {
    type Failure = SolveFailure;
    type Weights = ErrorWeights;

    fn fatal(&self, failure: &SolveFailure) -> bool {
        matches!(failure, SolveFailure::Resources(_))
    }

    fn len(&self) -> usize {
        self.n
    }

    fn prescribe(&self, x: &mut [f64], t: f64) {
        self.apply_prescribed(x, t);
    }

    fn weights(&self, x: &[f64]) -> ErrorWeights {
        let c = &self.setup.controls;
        let largest = |v: &[f64]| v.iter().fold(0.0f64, |m, xi| m.max(xi.abs()));
        let (umax, pmax) = (largest(&x[..self.n_u]), largest(&x[self.n_u..self.n]));
        ErrorWeights {
            u: c.atol * self.length_scale + c.rtol * umax,
            p: c.atol * self.setup.mixture.solid.hm() + c.rtol * pmax,
        }
    }

    fn solve(
        &mut self,
        x: &mut [f64],
        x_n: &[f64],
        x_nm1: &[f64],
        coeffs: &History,
        t: f64,
        w: ErrorWeights,
    ) -> Result<(usize, Vec<f64>), SolveFailure> {
        // Newton's corrections are measured against the integrator's weights.
        self.newton_weights = Some((w.u, w.p));
        self.newton(x, x_n, x_nm1, coeffs, t)
    }

    fn error_norm(&self, e: &[f64], x: &[f64]) -> f64 {
        let w = self.weights(x);
        let (mut eu, mut ep) = (0.0f64, 0.0f64);
        let free = e.iter().zip(self.fixed()).enumerate();
        for (i, (ei, _)) in free.filter(|(_, (_, f))| f.is_none()) {
            if i < self.n_u {
                eu = eu.max(ei.abs() / w.u);
            } else {
                ep = ep.max(ei.abs() / w.p);
            }
        }
        eu.max(ep)
    }
}

/// What the run keeps of each accepted step: the history rows, the time
/// integrals of ⟨f⟩ and ⟨β⟩, and the callers' hooks.
struct Recorder<'h, 'o, 's> {
    probes: Probes,
    observed: GroupObservables,
    history: Vec<Row3d>,
    stats: Stats3d,
    integral_f: f64,
    integral_beta: f64,
    last_f: f64,
    last_beta: f64,
    hook: &'h mut OutputHook<'o>,
    on_step: &'h mut StepHook<'s>,
}

impl Recorder<'_, '_, '_> {
    fn count(&mut self, counts: &Counts) {
        self.stats.steps = counts.steps;
        self.stats.rejected_steps = counts.rejected_steps;
        self.stats.newton_iterations = counts.newton_iterations;
    }

    /// The history row of state `x` at `t`.
    fn row(&self, pb: &Problem3d, fields: &CellFields, s: &Accepted) -> Row3d {
        let (psc, j, p) = self.probes.bottom(pb, s.x);
        Row3d {
            row: HistoryRow {
                t: s.t,
                load: pb.setup.load.traction(s.t),
                top_displacement: self.probes.top_displacement(s.x),
                top_outflow: self.probes.top_outflow(s.residual, s.dt_eff),
                psc_bottom: psc,
                j_bottom: j,
                p_bottom: p,
                mean_f: fields.mean_f,
                mean_beta: fields.mean_beta,
            },
            groups: self.observed.values(pb, s.x, s.residual, s.t, s.dt_eff),
            dt: s.h,
            newton: s.iterations,
        }
    }
}

impl StepObserver<Problem3d> for Recorder<'_, '_, '_> {
    type Error = Error;

    fn poll(&mut self, t: f64) -> Result<(), Error> {
        // In an MPI run every rank stops at the same step if any was
        // signalled (the others would wait for it in the next assembly).
        let local = crate::signals::requested().unwrap_or(0);
        match crate::parallel::max(local as f64)? as i32 {
            0 => Ok(()),
            signal => Err(Error::Interrupted { signal, t }),
        }
    }

    fn accepted(&mut self, pb: &Problem3d, s: &Accepted, counts: &Counts) -> Result<(), Error> {
        self.count(counts);
        let fields = cell_fields(pb, s.x)?;
        let mb = fields.mean_beta.unwrap_or(0.0);
        self.integral_f += 0.5 * s.h * (self.last_f + fields.mean_f);
        self.integral_beta += 0.5 * s.h * (self.last_beta + mb);
        self.last_f = fields.mean_f;
        self.last_beta = mb;
        let row = self.row(pb, &fields, s);
        self.history.push(row);
        (self.on_step)(self.history.last(), &self.stats);
        if s.output {
            (self.hook)(pb, s.t, s.x, &fields)?;
        }
        Ok(())
    }

    fn rejected(&mut self, counts: &Counts) {
        self.count(counts);
        (self.on_step)(None, &self.stats);
    }
}

/// The run cannot go on: say what state it is in.
fn diagnose(pb: &Problem3d, x: &[f64], t: f64, why: String, step: usize, h: f64) -> Error {
    let s = pb.smallest_j(x);
    let location = location(pb, s.element, &s.at, s.qp, t);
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
        dt_min: min_step_at(t, pb.setup.controls.t_end),
        reason: format!(
            "{why}; smallest J = {:.5} in {location}{}",
            s.j,
            lost_ellipticity(pb.setup.mixture_of(s.index), &s.f)
        ),
    }
}

/// Why a state may have no unique solution: the solid lost strong
/// ellipticity at the most compressed point (`HolmesMow::acoustic_minimum`).
/// Newton then reaches round-off in its residual while its corrections
/// stop shrinking (ν = 0.47 on the coarse cylinder: 25 iterations at
/// 1e-10, at J = 0.85), which without this looked like a solver failure.
fn lost_ellipticity(m: &crate::material::Mixture, f: &nalgebra::Matrix3<f64>) -> String {
    match m.solid.acoustic_minimum(f) {
        Some((q, _)) if q <= 0.0 => {
            let limit = m
                .solid
                .uniaxial_ellipticity_limit(m.phi_sR)
                .map_or(String::new(), |j| {
                    format!(" (in uniaxial compression below J = {j:.3})")
                });
            format!(
                "; there the solid has lost strong ellipticity (the acoustic tensor's smallest \
                 eigenvalue is {:.3} Hm): with ν = {} the Holmes–Mow law admits shear bands in \
                 compression{limit}, and the problem has no unique solution. This is the \
                 material law, not the solver: ν ≤ 1/3 keeps it elliptic",
                q / m.solid.hm(),
                (m.solid.poisson() * 1e4).round() / 1e4
            )
        }
        _ => String::new(),
    }
}

fn location(pb: &Problem3d, element: u64, at: &[f64; 3], qp: usize, t: f64) -> String {
    format!(
        "element {element} at {}, quadrature point {qp}, {}",
        super::problem::format_mm(at),
        pb.setup.drive_at(t)
    )
}

/// The error a halted loop ends the run with.
fn halted(pb: &Problem3d, halt: Halt<SolveFailure, Error>) -> Error {
    match halt {
        Halt::ErrorTest {
            t,
            x,
            estimate,
            rejections,
            h,
            steps,
        } => {
            let why = format!(
                "the local error test keeps failing (estimate {estimate:.2}, {rejections} rejections in a row)"
            );
            diagnose(pb, &x, t, why, steps, h)
        }
        Halt::Solve {
            t,
            failure: SolveFailure::Resources(why),
            ..
        } => Error::LinearSolve(format!("at t = {t:.6e} s: {why}")),
        Halt::Solve {
            t,
            failure: SolveFailure::Compaction { element, qp, j, at },
            ..
        } => Error::Compaction {
            t,
            location: location(pb, element, &at, qp, t),
            j,
            phi_sr: pb.setup.mixture.phi_sR,
        },
        Halt::Solve {
            t,
            x,
            failure,
            rejections,
            h,
            steps,
        } => diagnose(
            pb,
            &x,
            t,
            format!("{failure} ({rejections} failures in a row)"),
            steps,
            h,
        ),
        Halt::StepLimit { t, x, h, steps } => {
            let why = format!("{} steps taken", stepper::MAX_STEPS);
            diagnose(pb, &x, t, why, steps, h)
        }
        Halt::Observer(e) => e,
    }
}

pub fn run(pb: &mut Problem3d, hook: &mut OutputHook, on_step: &mut StepHook) -> Run3d {
    let clock = std::time::Instant::now();
    let c = pb.setup.controls.clone();
    // The kinks of the boundaries' curves too: a displacement ramp's end
    // was stepped across (its rate jumps there) unless it was an output time.
    let mut breakpoints = pb.setup.load.breakpoints();
    breakpoints.extend(pb.setup.curves.iter().flat_map(|c| c.breakpoints()));
    let controls = StepControls {
        t_end: c.t_end,
        dt_initial: c.dt_initial,
        dt_max: c.dt_max,
        breakpoints,
        output_times: c.output_times.clone(),
    };
    let mut x = vec![0.0; pb.n];
    pb.apply_prescribed(&mut x, 0.0);
    // (an MPI run's volume means are added up over the ranks: a failed
    // message stops the run before its first step)
    let (f0, mut failure) = match cell_fields(pb, &x) {
        Ok(f) => (f, None),
        Err(e) => (CellFields::default(), Some(e)),
    };
    let mut rec = Recorder {
        probes: Probes::new(pb),
        observed: GroupObservables::new(pb),
        history: Vec::new(),
        stats: Stats3d::default(),
        integral_f: 0.0,
        integral_beta: 0.0,
        last_f: f0.mean_f,
        last_beta: f0.mean_beta.unwrap_or(0.0),
        hook,
        on_step,
    };
    let zero = vec![0.0; pb.n];
    let start = Accepted {
        t: 0.0,
        x: &x,
        residual: &zero,
        dt_eff: 0.0,
        h: 0.0,
        iterations: 0,
        output: crate::solver::schedule::is_output(&c.output_times, 0.0, c.t_end),
    };
    let row = rec.row(pb, &f0, &start);
    rec.history.push(row);
    (rec.on_step)(rec.history.last(), &rec.stats);
    if failure.is_none() && start.output {
        if let Err(e) = (rec.hook)(pb, 0.0, &x, &f0) {
            failure = Some(e);
        }
    }
    // The direct solver's ordering, and whether its factor fits in
    // memory, before the first step (a factor that cannot be held stops
    // the run here, with its size, not in the kernel's out-of-memory kill).
    if failure.is_none() {
        failure = pb.linear.plan(&pb.matrix).err();
    }
    if failure.is_none() {
        let (counts, halt) = stepper::integrate(pb, &mut rec, &controls, x);
        rec.count(&counts);
        failure = halt.map(|h| halted(pb, h));
    }
    let t_reached = rec.history.last().map_or(0.0, |r| r.row.t);
    let mut stats = rec.stats.clone();
    let linear = pb.linear.stats();
    stats.factorizations = linear.factorizations;
    stats.krylov_iterations = linear.krylov_iterations;
    stats.factor_seconds = linear.factor_seconds;
    stats.solve_seconds = linear.solve_seconds;
    stats.assembly_seconds = pb.assembly_seconds;
    // (a region may flow by Forchheimer where the first flows by Darcy)
    let darcy = pb
        .setup
        .mixtures()
        .iter()
        .all(|m| matches!(m.flow, crate::material::FlowLaw::Darcy));
    let (mean_f, mean_beta) = time_means(darcy, t_reached, rec.integral_f, rec.integral_beta);
    Run3d {
        history: rec.history,
        mean_f,
        mean_beta,
        stats,
        failure,
        wall_seconds: clock.elapsed().as_secs_f64(),
        group_labels: rec.observed.labels(),
    }
}
