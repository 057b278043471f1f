//! The interface between Newton's method and a sparse linear solver.
//!
//! DESIGN: Newton needs two things of a linear solver: prepare for a matrix
//! (a factorization, or a preconditioner) and solve with what it prepared,
//! as long as the caller keeps it (modified Newton reuses it across
//! iterations and steps). Which tangent the solver is handed is part of the
//! contract: LDLᵀ gets the symmetric, quasi-definite approximation, LU the
//! consistent tangent. faer's LU and LDLᵀ are the embedded solvers; an
//! iterative backend (issue 10) implements the same trait.

use super::sparse::{LinearKind, LinearStats, ScaledLu, SparseMatrix};
use crate::error::Result;

pub trait LinearSolver: Send + Sync {
    /// Prepare to solve with `a` (its pattern is fixed for the run).
    fn factor(&mut self, a: &SparseMatrix) -> Result<()>;
    /// Solve `a x = b` with the prepared operator; `a` is the matrix it was
    /// prepared for (for refinement). An inaccurate solve is an error.
    fn solve(&mut self, a: &SparseMatrix, b: &[f64]) -> Result<Vec<f64>>;
    /// The tangent this solver must be given.
    fn kind(&self) -> LinearKind;
    /// Whether the solves are iterative and stop at the relative residual
    /// of [`LinearSolver::set_forcing`] (Newton's forcing term); direct
    /// solvers are exact and ignore it.
    fn inexact(&self) -> bool {
        false
    }
    /// The relative residual (in the solver's norm) the next solves may leave.
    fn set_forcing(&mut self, _eta: f64) {}
    /// Whether the last failure was the memory for a factor: LU, which
    /// needs more, is then no way out.
    fn out_of_memory(&self) -> bool {
        false
    }
    /// Work out what the factorizations of `a`'s pattern will need, before
    /// the first (LDLᵀ: the ordering, and that its factor fits in memory).
    fn plan(&mut self, _a: &SparseMatrix) -> Result<()> {
        Ok(())
    }
    /// LDLᵀ: factor in single precision (refined in double) from `n` free
    /// unknowns instead of the size where it pays; the other solvers
    /// ignore it. For tests on small meshes.
    fn set_single_precision_from(&mut self, _n: usize) {}
    /// Counters and timings so far.
    fn stats(&self) -> &LinearStats;
    fn stats_mut(&mut self) -> &mut LinearStats;
}

/// What an iterative solver needs to know of the free unknowns beyond the
/// matrix: which are displacements (and of which node and component) and
/// where the nodes are (for the rigid-body modes of AMG).
#[derive(Clone, Debug, Default)]
pub struct Layout {
    /// the global unknown of each free unknown: `< n_u` a displacement
    /// (node `g / 3`, component `g % 3`), otherwise a pressure
    pub free_first: Vec<usize>,
    /// the number of displacement unknowns, 3 per node
    pub n_u: usize,
    /// the reference coordinates of each node (m)
    pub coordinates: Vec<[f64; 3]>,
    /// the global pressure unknowns of each element's corners (for a P1
    /// pressure mass matrix: the Schur complement's preconditioner)
    pub p_cells: Vec<[usize; 4]>,
    /// each element's reference volume (m³)
    pub p_cell_volumes: Vec<f64>,
    /// the node of each pressure unknown (global `n_u + i` is at node
    /// `pressure_nodes[i]`)
    pub pressure_nodes: Vec<usize>,
    /// the rank that owns each node's rows in an MPI run
    /// (`mesh::partition::node_owners`); empty: rank 0 owns all
    pub node_owner: Vec<u32>,
}

impl Layout {
    /// The reference point of each free unknown (for a geometric ordering).
    pub fn points(&self) -> Vec<[f64; 3]> {
        self.free_first
            .iter()
            .map(|&g| {
                let node = if g < self.n_u {
                    g / 3
                } else {
                    self.pressure_nodes[g - self.n_u]
                };
                self.coordinates[node]
            })
            .collect()
    }
}

/// The solver of `kind`: faer's LU or LDLᵀ (`signs`, see [`faer`]), or
/// PETSc's Krylov solver with the PETSc `options` (`solver.petsc_options`),
/// which needs the cargo feature `petsc`.
pub fn build(
    kind: LinearKind,
    signs: Vec<i8>,
    layout: Layout,
    options: &str,
) -> Result<Box<dyn LinearSolver>> {
    match kind {
        LinearKind::Lu | LinearKind::Ldlt => Ok(faer(kind, signs, layout.points())),
        #[cfg(feature = "petsc")]
        LinearKind::Petsc => Ok(Box::new(super::petsc::PetscKrylov::new(layout, options)?)),
        #[cfg(not(feature = "petsc"))]
        LinearKind::Petsc => {
            // The case validation refuses "petsc" in such a build; this is
            // for callers that build a Setup3d by hand.
            let _ = (layout, options);
            Err(crate::error::Error::LinearSolve(
                "solver.linear = \"petsc\" needs a build with `cargo build --release --features petsc`".into(),
            ))
        }
    }
}

/// Whether this build has the PETSc backend (the cargo feature `petsc`).
pub const HAVE_PETSC: bool = cfg!(feature = "petsc");

/// faer's sparse LU, or its LDLᵀ with `signs` the expected pivot signs of
/// the quasi-definite matrix (+1 for u, −1 for p, one per free unknown)
/// and `points` the unknowns' positions (for nested dissection; may be
/// empty, then AMD alone orders it).
pub fn faer(kind: LinearKind, signs: Vec<i8>, points: Vec<[f64; 3]>) -> Box<dyn LinearSolver> {
    let mut s = ScaledLu::default();
    s.kind = Some(kind);
    if kind == LinearKind::Ldlt {
        s.signs = signs;
        s.points = points;
    }
    Box::new(s)
}

impl LinearSolver for ScaledLu {
    fn factor(&mut self, a: &SparseMatrix) -> Result<()> {
        ScaledLu::factor(self, a)
    }
    fn solve(&mut self, a: &SparseMatrix, b: &[f64]) -> Result<Vec<f64>> {
        ScaledLu::solve(self, a, b)
    }
    fn kind(&self) -> LinearKind {
        self.kind.unwrap_or(LinearKind::Lu)
    }
    fn plan(&mut self, a: &SparseMatrix) -> Result<()> {
        ScaledLu::plan(self, a)
    }
    fn out_of_memory(&self) -> bool {
        self.out_of_memory
    }
    fn set_single_precision_from(&mut self, n: usize) {
        self.single_from = n;
    }
    fn stats(&self) -> &LinearStats {
        &self.stats
    }
    fn stats_mut(&mut self) -> &mut LinearStats {
        &mut self.stats
    }
}
