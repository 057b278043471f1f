//! Boundary operators of the 3D problem: what each resolved condition adds
//! to the nonlinear system.
//!
//! DESIGN: a condition is either a constraint on unknowns or an operator.
//! Constraints (`dirichlet`: held components, prescribed pressure, a
//! platen's prescribed displacement; `platen`: the shared unknown of a
//! force-driven platen) decide which unknowns are free, and
//! `physics::problem` numbers them. Operators (`traction`: a reference
//! traction and a prescribed normal flux; `follower`: a pressure on the
//! current surface; `penalty`: an inclined plane; `platen`: a platen's
//! force) each add their residual, and their tangent through a
//! [`TangentSink`] in global numbering, so this layer knows nothing of the
//! sparse matrix or of which unknowns are free. Each can also say what
//! force it applies to the body, for the `<group>.force_*` columns.
//! Everything here is in global numbering: u of node a, component i at
//! `3a + i`; p of vertex v at `n_u + v`.

pub mod dirichlet;
pub mod follower;
pub mod penalty;
pub mod platen;
pub mod traction;

use crate::error::{Error, Result};
use crate::load::LoadCurve;
use crate::mesh::Mesh;
use nalgebra::Vector3;

/// How a boundary value varies in time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Magnitude {
    /// the case's `[load]` curve: T̄(t) for a traction, −T̄(t) (compression
    /// positive) for a follower pressure
    Load,
    /// `value`, times the named curve at t when there is one
    Value { value: f64, curve: Option<usize> },
}

/// A boundary condition on a group (resolved from the case).
#[derive(Clone, Debug)]
pub enum Boundary {
    /// Components (x, y, z) of u held at `value` (m), times `curve(t)` if given.
    Displacement {
        group: usize,
        components: [bool; 3],
        value: [f64; 3],
        curve: Option<usize>,
    },
    /// p = value (Pa), times `curve(t)` if given: a drained face when 0.
    Pressure {
        group: usize,
        value: f64,
        curve: Option<usize>,
    },
    /// Nominal traction `magnitude(t) · direction` per reference area [50b].
    Traction {
        group: usize,
        direction: Vector3<f64>,
        magnitude: Magnitude,
    },
    /// A pressure on the current surface: force −p_f n da.
    FollowerPressure { group: usize, magnitude: Magnitude },
    /// Prescribed outward material flux Q·N (m/s).
    NormalFlux { group: usize, magnitude: Magnitude },
    /// Zero displacement along the unit `normal` of an inclined planar
    /// group, by a penalty (axis-aligned planes fix the component instead).
    NormalPenalty { group: usize, normal: Vector3<f64> },
    /// A rigid platen on a surface group: it moves as one body along the
    /// coordinate axis `axis` (0, 1, 2), so the group's nodes share one
    /// displacement along it. `bonded` holds the other two components at 0
    /// (no slip); otherwise they are free (frictionless). A drained platen
    /// is a `Pressure` condition on the same group besides this one.
    Platen {
        group: usize,
        axis: usize,
        bonded: bool,
        control: PlatenControl,
        /// the displacement (m) or force (N, along +axis), times `curve(t)`
        value: f64,
        curve: Option<usize>,
    },
}

impl Boundary {
    /// Whether the condition follows the case's `[load]` curve.
    pub fn follows_load(&self) -> bool {
        match self {
            Boundary::Traction { magnitude, .. }
            | Boundary::FollowerPressure { magnitude, .. }
            | Boundary::NormalFlux { magnitude, .. } => matches!(magnitude, Magnitude::Load),
            _ => false,
        }
    }
}

/// What drives a rigid platen along its axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlatenControl {
    /// its displacement: stress relaxation
    Displacement,
    /// the total force it applies: creep
    Force,
}

/// The time and the curves that boundary magnitudes follow.
#[derive(Clone, Copy)]
pub struct Clock<'a> {
    pub t: f64,
    pub load: &'a LoadCurve,
    pub curves: &'a [LoadCurve],
}

impl Clock<'_> {
    /// The value of `m` at this time; `load_sign` turns the `[load]`
    /// traction into the quantity (−1 for a follower pressure).
    pub fn magnitude(&self, m: Magnitude, load_sign: f64) -> f64 {
        match m {
            Magnitude::Load => load_sign * self.load.traction(self.t),
            Magnitude::Value { value, curve: None } => value,
            Magnitude::Value {
                value,
                curve: Some(c),
            } => value * self.curves[c].traction(self.t),
        }
    }

    /// A prescribed value `v` scaled by its curve, if any.
    pub fn scaled(&self, v: f64, curve: Option<usize>) -> f64 {
        match curve {
            Some(c) => v * self.curves[c].traction(self.t),
            None => v,
        }
    }
}

/// Where an operator's tangent goes: `add(row, col, value)` in global
/// numbering (the problem drops the rows and columns that are not free).
pub trait TangentSink {
    fn add(&mut self, row: usize, col: usize, value: f64);
}

/// The sizes of the global numbering.
#[derive(Clone, Copy, Debug)]
pub struct Numbering<'a> {
    /// 3 × nodes
    pub n_u: usize,
    /// all unknowns: n_u + vertices
    pub n: usize,
    /// vertex (P1) index of each node, if it is a corner
    pub vertex_of: &'a [Option<usize>],
}

/// The constraints on unknowns: a prescribed value (times a curve) per
/// unknown, and sets of unknowns that share one free unknown.
#[derive(Clone, Debug)]
pub struct Constraints {
    pub fixed: Vec<Option<f64>>,
    pub fixed_curve: Vec<Option<usize>>,
    pub links: Vec<Vec<usize>>,
}

impl Constraints {
    fn new(n: usize) -> Self {
        Self {
            fixed: vec![None; n],
            fixed_curve: vec![None; n],
            links: Vec::new(),
        }
    }

    /// Set prescribed unknowns to their values at the clock's time.
    pub fn apply(&self, x: &mut [f64], clock: &Clock) {
        for (i, f) in self.fixed.iter().enumerate() {
            if let Some(v) = f {
                x[i] = clock.scaled(*v, self.fixed_curve.get(i).copied().flatten());
            }
        }
    }
}

/// Every operator of a case.
#[derive(Clone, Debug, Default)]
pub struct Operators {
    pub traction: Vec<traction::Traction>,
    pub flux: Vec<traction::NormalFlux>,
    pub follower: Vec<follower::FollowerFace>,
    pub penalty: penalty::Planes,
    pub platen_force: Vec<platen::PlatenForce>,
}

impl Operators {
    /// Add every operator's residual at state `x` to `r`; `dt_eff` scales
    /// the prescribed fluxes (volumes per step, as the kernel's p rows).
    pub fn residual(&self, mesh: &Mesh, x: &[f64], clock: &Clock, dt_eff: f64, r: &mut [f64]) {
        for l in &self.traction {
            l.residual(clock, r);
        }
        for l in &self.flux {
            l.residual(clock, dt_eff, r);
        }
        for l in &self.platen_force {
            l.residual(clock, r);
        }
        for l in &self.follower {
            l.residual(mesh, x, clock, r);
        }
        self.penalty.residual(x, r);
    }

    /// Add every operator's tangent at `x`; `symmetric` keeps only the
    /// symmetric part (for LDLᵀ).
    pub fn tangent(
        &self,
        mesh: &Mesh,
        x: &[f64],
        clock: &Clock,
        symmetric: bool,
        sink: &mut dyn TangentSink,
    ) {
        for l in &self.follower {
            l.tangent(mesh, x, clock, symmetric, sink);
        }
        self.penalty.tangent(sink);
    }

    /// The total force (N) the operators of `group` apply to the body at
    /// `x`. Reactions of held components are not in it: they are the
    /// residual of those rows.
    pub fn applied_force(
        &self,
        mesh: &Mesh,
        group: usize,
        x: &[f64],
        clock: &Clock,
    ) -> Vector3<f64> {
        let mut f = Vector3::zeros();
        for l in self.traction.iter().filter(|l| l.group == group) {
            f += l.force(clock);
        }
        for l in self.follower.iter().filter(|l| l.group == group) {
            f += l.force(mesh, x, clock);
        }
        for l in self.platen_force.iter().filter(|l| l.group == group) {
            f += l.force(clock);
        }
        f + self.penalty.force(group, x)
    }
}

/// Resolve the conditions on `mesh` into constraints and operators.
pub fn resolve(
    mesh: &Mesh,
    boundaries: &[Boundary],
    numbering: Numbering,
) -> Result<(Constraints, Operators)> {
    let mut constraints = Constraints::new(numbering.n);
    let mut ops = Operators::default();
    let owners = follower::face_owners(mesh);
    for b in boundaries {
        match *b {
            Boundary::Displacement {
                group,
                components,
                value,
                curve,
            } => dirichlet::hold_displacement(
                mesh,
                group,
                components,
                value,
                curve,
                &mut constraints,
            ),
            Boundary::Pressure {
                group,
                value,
                curve,
            } => dirichlet::hold_pressure(mesh, group, value, curve, numbering, &mut constraints),
            Boundary::Traction {
                group,
                direction,
                magnitude,
            } => ops.traction.push(traction::Traction::new(
                mesh, group, direction, magnitude, numbering,
            )),
            Boundary::FollowerPressure { group, magnitude } => ops
                .follower
                .extend(follower::faces(mesh, group, magnitude, &owners)?),
            Boundary::NormalFlux { group, magnitude } => ops
                .flux
                .push(traction::NormalFlux::new(mesh, group, magnitude, numbering)),
            Boundary::NormalPenalty { group, normal } => ops.penalty.add(mesh, group, normal),
            Boundary::Platen {
                group,
                axis,
                bonded,
                control,
                value,
                curve,
            } => {
                if let Some(force) = platen::constrain(
                    mesh,
                    group,
                    axis,
                    bonded,
                    control,
                    Magnitude::Value { value, curve },
                    &mut constraints,
                ) {
                    ops.platen_force.push(force);
                }
            }
        }
    }
    // A shared unknown cannot also be held: the platen would be both
    // driven by its force and pinned (validation names the boundaries).
    if let Some(i) = constraints
        .links
        .iter()
        .flatten()
        .find(|&&i| constraints.fixed[i].is_some())
    {
        let x = mesh.nodes[i / 3];
        return Err(Error::Mesh {
            path: "mesh".into(),
            message: format!(
                "the node at {} of a force-driven platen is also held along its axis by another boundary",
                crate::physics::problem::format_mm(&[x.x, x.y, x.z])
            ),
        });
    }
    Ok((constraints, ops))
}

pub use crate::fe::dofs::node_u;
