//! The PETSc Krylov backend (issue 10): FGMRES preconditioned by a Schur
//! complement field split, algebraic multigrid on the displacement block.
//! Built only with the cargo feature `petsc`.
//!
//! DESIGN
//! - The trait's contract is the one of the direct solvers: `factor` builds
//!   the preconditioner for the consistent tangent (as LU is given it),
//!   `solve` runs FGMRES with the kept preconditioner, and an inaccurate
//!   answer is an error: the KSP must report convergence *and* the true
//!   residual, recomputed here in the same scaled norm as faer's check, must
//!   be below [`ACCEPT`]. Newton then falls back to faer's LU.
//! - Index space. PETSc sees the u unknowns of *every* node in node-major
//!   order (row `3·node + component`, block size 3), then the free
//!   pressures. Unknowns that the problem eliminated (Dirichlet values) and
//!   the followers of a platen link (their free unknown is the first
//!   linked component's) become decoupled identity rows with a zero right
//!   hand side. That keeps the u block a block-size-3 matrix whose
//!   near-null space is the six rigid-body modes of the node coordinates
//!   (`MatNullSpaceCreateRigidBody`), which GAMG's aggregation and
//!   prolongation need; on the free unknowns alone the block structure is
//!   lost wherever one component of a node is fixed. A platen's shared
//!   unknown stays in its first node's row: there the rigid modes are
//!   slightly wrong (the shared unknown moves a whole face), which AMG
//!   tolerates as a *near* null space.
//! - MPI (`mpirun -n N`, `crate::parallel`). The rows are split by the
//!   rank that owns each node (`Layout::node_owner`): rank by rank, its
//!   nodes' u rows then its free pressures, `[u₀ p₀ u₁ p₁ …]`, so each
//!   rank's rows are contiguous as PETSc's MPIAIJ needs, and its field
//!   split index sets, near-null-space coordinates and Schur mass rows are
//!   its share of the same. With one rank this is the order above. Each
//!   rank's matrix holds the whole sums of its own rows only (the
//!   interface values are exchanged, `crate::parallel::Interface`): it
//!   hands PETSc those rows, computes its part of the scales, traces and
//!   residual norms from them (the parts are added up over the ranks), and
//!   gets the whole solution back (an allreduce of each rank's rows).
//! - Scaling. In SI units the u and p blocks differ by ~1e20, so the system
//!   is scaled symmetrically, `S A S` with `S = diag(s_u I, s_p I)` and
//!   `s = 1/sqrt(mean |a_ii|)` over each field. One factor per field, not
//!   faer's per-unknown `1/sqrt|a_ii|`: a per-unknown scaling would change
//!   the rigid-body modes of the u block (they would have to be rescaled
//!   and re-orthonormalized) and buys nothing for AMG, which is invariant
//!   to a scalar.
//! - Options. Defaults ([`DEFAULT_OPTIONS`]) then the case's
//!   `solver.petsc_options` are inserted into PETSc's options database under
//!   a prefix of this solver's own (`biphasicN_`), so two solvers in one
//!   process (the test harness) do not see each other's options, and the
//!   case's options override the defaults. The splits themselves are set
//!   in code (`PCFieldSplitSetIS`, names `u` and `p`), so the option names
//!   are PETSc's usual ones (`-fieldsplit_u_pc_type hypre`, …).
//! - Schur complement. PETSc's `selfp` (`A_pp − A_pu diag(A_uu)⁻¹ A_up`)
//!   is a poor approximation for P2/P1: with exact block solves it needed
//!   38 FGMRES iterations per solve on the coarse cylinder and ~220 with
//!   AMG on the graded one. The default replaces the `diag(A_uu)⁻¹` term
//!   by the P1 pressure mass matrix (`Map::schur_mass`), as for Stokes
//!   (16.7 and 38 iterations). The mass matrix is assembled here from the
//!   elements' pressure corners and volumes (`Layout::p_cells`).
//! - Diagnostics: PETSc's own options work (`-ksp_converged_reason`,
//!   `-ksp_view`, `-ksp_monitor_true_residual`); `BIPHASIC_PETSC_TRACE=1`
//!   in the environment also prints each KSPSolve's time and the Schur
//!   scaling. `-log_view` prints nothing: PETSc is never finalized.
//! - PETSc's own times are not split: the AMG setup happens partly in
//!   `KSPSetUp` (counted as factorization) and partly in the first
//!   `KSPSolve` after it (counted as solve).

mod ffi;
pub mod mpi;
pub mod partition;
mod wrap;

use super::linear::{Layout, LinearSolver};
use super::sparse::{LinearKind, LinearStats, SparseMatrix};
use crate::error::{Error, Result};
use std::sync::atomic::{AtomicUsize, Ordering};
use wrap::{petsc, Guard, IndexSet, Krylov, Matrix, NullSpace, Vector};

/// The solver's defaults, chosen by the measurements in the README
/// (section "Iterative solver (PETSc)"). The case's `solver.petsc_options`
/// come after them and win.
///
/// Measured on the default mesh (graded, 11.8k unknowns, 50 layers with
/// elements ~30× flatter than wide), the first 72 solves: with exact (LU)
/// blocks, selfp needs far more FGMRES iterations than the mass-matrix
/// Schur preconditioner (14 with it); BoomerAMG at its defaults on the u
/// block needed 166 iterations per solve, with HMIS coarsening, ext+i
/// interpolation and a strong threshold of 0.8 (the flat elements couple
/// strongly in one direction only) 38, at 0.40 s per solve with P_max 4;
/// GAMG did not converge in 500. Upper factorization beat full and lower
/// per second. The restart of 100 bounds FGMRES's memory (2 × 100 vectors).
/// One forward Gauss–Seidel sweep down and one backward up, instead of
/// hypre's symmetric sweep both ways (the V-cycle stays symmetric), cut the
/// solve time 20–25% for 4–7% more iterations (the default mesh's first
/// 10 s and the 29k mesh's first 0.05 s, with Newton's forcing term).
pub const DEFAULT_OPTIONS: &str = "-ksp_type fgmres -ksp_rtol 1e-8 -ksp_max_it 500 \
     -ksp_gmres_restart 100 \
     -pc_fieldsplit_type schur -pc_fieldsplit_schur_fact_type upper \
     -fieldsplit_u_ksp_type preonly -fieldsplit_u_pc_type hypre \
     -fieldsplit_u_pc_hypre_boomeramg_coarsen_type HMIS \
     -fieldsplit_u_pc_hypre_boomeramg_interp_type ext+i \
     -fieldsplit_u_pc_hypre_boomeramg_strong_threshold 0.8 \
     -fieldsplit_u_pc_hypre_boomeramg_P_max 4 \
     -fieldsplit_u_pc_hypre_boomeramg_relax_type_down SOR/Jacobi \
     -fieldsplit_u_pc_hypre_boomeramg_relax_type_up backward-SOR/Jacobi \
     -fieldsplit_p_ksp_type preonly -fieldsplit_p_pc_type hypre";

/// Largest true relative residual (scaled norm) a solve may return: faer's
/// acceptance threshold, so Newton sees the same quality of step.
pub const ACCEPT: f64 = 1e-6;

static INSTANCES: AtomicUsize = AtomicUsize::new(0);

/// `values` ← their sums over the run's `size` ranks, with the PETSc lock
/// held (`crate::parallel::sum` would take it again).
fn sum_over_ranks(g: &Guard, size: usize, values: &mut [f64]) -> Result<()> {
    if size > 1 {
        mpi::allreduce_locked(g, values, crate::parallel::Op::Sum)?;
    }
    Ok(())
}

/// The map from the free unknowns to PETSc's rows, and the CSR pattern.
///
/// In an MPI run each rank owns a contiguous block of rows: its nodes'
/// displacements (node-major, as in one process) then its free pressures,
/// rank after rank (`[u₀ p₀ u₁ p₁ …]`). With one rank this is the order of
/// the module docs: every node's u rows `3·node + component`, then the free
/// pressures. Each rank's pattern holds its own rows whole (and parts of
/// others', from its elements; `crate::parallel::Interface`): it gives
/// PETSc its own rows and computes from them alone.
struct Map {
    /// PETSc's size: 3·nodes + free pressures
    n: usize,
    /// PETSc row of each free unknown
    row_of: Vec<usize>,
    /// whether free unknown f is a pressure
    is_p: Vec<bool>,
    /// whether each PETSc row is a pressure
    row_is_p: Vec<bool>,
    /// the PETSc row of each pressure of the Schur block, by its index there
    p_rows: Vec<usize>,
    ptr: Vec<i32>,
    col: Vec<i32>,
    /// position in `SparseMatrix::values` of each CSR entry, or
    /// `usize::MAX` for the unit diagonal of a decoupled row
    src: Vec<usize>,
    val: Vec<f64>,
    /// the pressure block's CSR pattern (rows and columns by their index in
    /// the Schur block), the position of each entry in `val`, and the P1
    /// mass matrix on it (m³)
    p_ptr: Vec<i32>,
    p_col: Vec<i32>,
    p_src: Vec<usize>,
    mass: Vec<f64>,
    /// position in `val` of each u row's diagonal (`usize::MAX` for p rows)
    u_diag: Vec<usize>,
    /// this rank's rows `rows.0 .. rows.1`, of which the first `local_u`
    /// are displacements; its Schur block rows `p_range.0 .. p_range.1`
    rows: (usize, usize),
    local_u: usize,
    p_range: (usize, usize),
    /// this rank's nodes, in the order of its rows
    local_nodes: Vec<usize>,
    /// the number of ranks
    size: usize,
}

impl Map {
    /// `S_mass = A_pp + c α M` in the scaled space: the Schur complement
    /// `A_pp − A_pu A_uu⁻¹ A_up` with `A_uu⁻¹`'s part replaced by the pressure
    /// mass matrix, scaled (α) so that its trace equals that of selfp's
    /// `−A_pu diag(A_uu)⁻¹ A_up`. For P2/P1 that term is a mass matrix over
    /// the solid's modulus (as the Stokes Schur complement is the pressure
    /// mass over the viscosity), while selfp's diagonal approximation of
    /// `A_uu⁻¹` makes it Laplacian-like. `c` is `-schur_mass`.
    fn schur_mass(&self, g: &Guard, s_p: f64, c: f64) -> Result<Vec<f64>> {
        let find = |r: usize, col: usize| -> Option<usize> {
            let (s, e) = (self.ptr[r] as usize, self.ptr[r + 1] as usize);
            self.col[s..e]
                .binary_search(&(col as i32))
                .ok()
                .map(|i| s + i)
        };
        // This rank's part of the trace, from its own rows: in an MPI run
        // the pairs of a p row and a u row on different ranks (the
        // interface's) are left out, whose values sit on two ranks. α only
        // scales a preconditioner, so they change the Krylov iterations a
        // little, not the answer.
        let mut trace_selfp = 0.0;
        let own = |i: usize| (self.rows.0..self.rows.1).contains(&i);
        for &j in &self.p_rows[self.p_range.0..self.p_range.1] {
            for k in self.ptr[j] as usize..self.ptr[j + 1] as usize {
                let i = self.col[k] as usize;
                if self.row_is_p[i] || !own(i) {
                    continue;
                }
                let d = self.u_diag[i];
                if let Some(up) = find(i, j) {
                    if d != usize::MAX && self.val[d] != 0.0 {
                        trace_selfp -= self.val[k] * self.val[up] / self.val[d];
                    }
                }
            }
        }
        // The mass matrix's trace over this rank's own pressure rows too
        // (its pattern holds those whole, not the others').
        let mut trace_mass = 0.0;
        for r in self.p_range.0..self.p_range.1 {
            for k in self.p_ptr[r] as usize..self.p_ptr[r + 1] as usize {
                if self.p_col[k] as usize == r {
                    trace_mass += self.mass[k] * s_p * s_p;
                }
            }
        }
        let mut traces = [trace_selfp, trace_mass];
        sum_over_ranks(g, self.size, &mut traces)?;
        let [trace_selfp, trace_mass] = traces;
        let alpha = if trace_mass > 0.0 {
            trace_selfp / trace_mass
        } else {
            0.0
        };
        if std::env::var_os("BIPHASIC_PETSC_TRACE").is_some() {
            eprintln!(
                "schur_mass: c = {c}, trace selfp {trace_selfp:.3e}, trace mass {trace_mass:.3e}"
            );
        }
        Ok(self
            .p_src
            .iter()
            .zip(&self.mass)
            .map(|(&k, &m)| self.val[k] + c * alpha * m * s_p * s_p)
            .collect())
    }

    fn new(layout: &Layout, a: &SparseMatrix, world: crate::parallel::World) -> Result<Self> {
        let n_u = layout.n_u;
        let nn = n_u / 3;
        let size = world.size;
        let owner = |node: usize| layout.node_owner.get(node).map_or(0, |&q| q as usize);
        // Each rank's nodes and free pressures, in their original order.
        let mut nodes_of = vec![0usize; size];
        let mut node_index = vec![0usize; nn];
        for (node, index) in node_index.iter_mut().enumerate() {
            let q = owner(node);
            if q >= size {
                return Err(Error::LinearSolve(format!(
                    "node {node} belongs to rank {q} of {size}"
                )));
            }
            *index = nodes_of[q];
            nodes_of[q] += 1;
        }
        let mut p_count = vec![0usize; size];
        let mut p_index = vec![usize::MAX; a.n];
        let p_owner = |g: usize| owner(layout.pressure_nodes[g - n_u]);
        for (f, &g) in layout.free_first.iter().enumerate() {
            if g >= n_u {
                let q = p_owner(g);
                p_index[f] = p_count[q];
                p_count[q] += 1;
            }
        }
        let (mut base, mut p_base) = (vec![0usize; size + 1], vec![0usize; size + 1]);
        for q in 0..size {
            base[q + 1] = base[q] + 3 * nodes_of[q] + p_count[q];
            p_base[q + 1] = p_base[q] + p_count[q];
        }
        let n = base[size];
        let u_row = |node: usize, c: usize| base[owner(node)] + 3 * node_index[node] + c;
        let mut row_of = vec![usize::MAX; a.n];
        let mut is_p = vec![false; a.n];
        let mut row_is_p = vec![false; n];
        let mut p_rows = vec![0usize; p_base[size]];
        let mut p_sub = vec![usize::MAX; n];
        let mut used = vec![false; n];
        for (f, &g) in layout.free_first.iter().enumerate() {
            let r = if g < n_u {
                u_row(g / 3, g % 3)
            } else {
                let q = p_owner(g);
                let r = base[q] + 3 * nodes_of[q] + p_index[f];
                is_p[f] = true;
                row_is_p[r] = true;
                p_sub[r] = p_base[q] + p_index[f];
                p_rows[p_sub[r]] = r;
                r
            };
            row_of[f] = r;
            used[r] = true;
        }
        if n > i32::MAX as usize || a.nnz() + n_u > i32::MAX as usize {
            return Err(Error::LinearSolve(format!(
                "{n} unknowns, {} nonzeros: too many for PETSc's 32-bit indices",
                a.nnz()
            )));
        }
        // Counting sort of the CSC entries by PETSc row; within a row the
        // columns are then sorted (PETSc's AIJ keeps them sorted). A u row
        // of no free unknown is a decoupled unit row.
        let mut count = vec![0usize; n + 1];
        for j in 0..a.n {
            for k in a.col_ptr()[j]..a.col_ptr()[j + 1] {
                count[row_of[a.row_idx()[k]] + 1] += 1;
            }
        }
        for r in 0..n {
            if !used[r] {
                count[r + 1] += 1;
            }
        }
        for r in 0..n {
            count[r + 1] += count[r];
        }
        let nnz = count[n];
        let mut next = count.clone();
        let mut col = vec![0i32; nnz];
        let mut src = vec![usize::MAX; nnz];
        for j in 0..a.n {
            for k in a.col_ptr()[j]..a.col_ptr()[j + 1] {
                let r = row_of[a.row_idx()[k]];
                col[next[r]] = row_of[j] as i32;
                src[next[r]] = k;
                next[r] += 1;
            }
        }
        for r in 0..n {
            if !used[r] {
                col[next[r]] = r as i32;
                next[r] += 1;
            }
        }
        for r in 0..n {
            let (s, e) = (count[r], count[r + 1]);
            let mut row: Vec<(i32, usize)> = col[s..e]
                .iter()
                .copied()
                .zip(src[s..e].iter().copied())
                .collect();
            row.sort_unstable_by_key(|&(c, _)| c);
            for (i, (c, k)) in row.into_iter().enumerate() {
                col[s + i] = c;
                src[s + i] = k;
            }
        }
        let ptr: Vec<i32> = count.iter().map(|&c| c as i32).collect();
        let find = |r: usize, c: usize| -> Option<usize> {
            let (s, e) = (ptr[r] as usize, ptr[r + 1] as usize);
            col[s..e].binary_search(&(c as i32)).ok().map(|i| s + i)
        };
        let u_diag: Vec<usize> = (0..n)
            .map(|r| {
                if row_is_p[r] {
                    usize::MAX
                } else {
                    find(r, r).unwrap_or(usize::MAX)
                }
            })
            .collect();
        let (mut p_ptr, mut p_col, mut p_src) = (vec![0i32], Vec::new(), Vec::new());
        for &r in &p_rows {
            let mut row: Vec<(i32, usize)> = (ptr[r] as usize..ptr[r + 1] as usize)
                .filter(|&k| row_is_p[col[k] as usize])
                .map(|k| (p_sub[col[k] as usize] as i32, k))
                .collect();
            row.sort_unstable_by_key(|&(c, _)| c);
            for (c, k) in row {
                p_col.push(c);
                p_src.push(k);
            }
            p_ptr.push(p_col.len() as i32);
        }
        // P1 mass matrix, ∫ ψ_a ψ_b dV = V (1 + δ_ab) / 20 on a straight
        // tetrahedron, on the free pressures (a fixed p has no row).
        let mut p_of = std::collections::HashMap::new();
        for (f, &g) in layout.free_first.iter().enumerate() {
            if g >= n_u {
                p_of.insert(g, p_sub[row_of[f]]);
            }
        }
        let mut mass = vec![0.0; p_col.len()];
        for (cell, &v) in layout.p_cells.iter().zip(&layout.p_cell_volumes) {
            for a in 0..4 {
                let Some(&ka) = p_of.get(&cell[a]) else {
                    continue;
                };
                for b in 0..4 {
                    let Some(&kb) = p_of.get(&cell[b]) else {
                        continue;
                    };
                    let (s, e) = (p_ptr[ka] as usize, p_ptr[ka + 1] as usize);
                    if let Ok(i) = p_col[s..e].binary_search(&(kb as i32)) {
                        mass[s + i] += v * if a == b { 2.0 } else { 1.0 } / 20.0;
                    }
                }
            }
        }
        let me = world.rank;
        let local_nodes = (0..nn).filter(|&node| owner(node) == me).collect();
        Ok(Self {
            n,
            row_of,
            is_p,
            row_is_p,
            p_rows,
            ptr,
            col,
            src,
            val: vec![0.0; nnz],
            p_ptr,
            p_col,
            p_src,
            mass,
            u_diag,
            rows: (base[me], base[me + 1]),
            local_u: 3 * nodes_of[me],
            p_range: (p_base[me], p_base[me + 1]),
            local_nodes,
            size,
        })
    }

    /// The Schur block's size.
    fn n_p(&self) -> usize {
        self.p_rows.len()
    }
}

/// The PETSc objects of one solver (dropped with the lock held).
struct Objects {
    // Field order is drop order: the KSP first, as it references the rest.
    ksp: Krylov,
    a: Matrix,
    b: Vector,
    x: Vector,
    _is_u: IndexSet,
    _is_p: IndexSet,
    _near_null: NullSpace,
    /// the Schur complement's preconditioning matrix (`-schur_mass` > 0)
    schur: Option<Matrix>,
}

/// FGMRES + Schur field split through PETSc; see the module docs.
pub struct PetscKrylov {
    layout: Layout,
    options: String,
    prefix: String,
    map: Option<Map>,
    objects: Option<Objects>,
    /// the field scales of the last `factor`: `s_u`, `s_p`
    scale: (f64, f64),
    /// `-schur_mass`: the weight of the pressure mass matrix in the Schur
    /// complement's preconditioner (0: PETSc's selfp alone)
    schur_mass: f64,
    /// `-eisenstat_walker` (default 1): whether Newton's forcing term sets
    /// the relative tolerance of each solve (0: `-ksp_rtol` throughout)
    forcing: bool,
    /// the forcing term of the next solve
    eta: Option<f64>,
    stats: LinearStats,
    /// the processes the rows are split between
    world: crate::parallel::World,
}

// SAFETY: the PETSc handles are only used with the process-wide PETSc lock
// held (every method and `Drop` take it first), so moving the solver to
// another thread or sharing `&self` cannot race inside PETSc.
unsafe impl Send for PetscKrylov {}
unsafe impl Sync for PetscKrylov {}

impl PetscKrylov {
    /// A solver for the free unknowns described by `layout`, with the
    /// PETSc options `options` (from `solver.petsc_options`) over the defaults.
    pub fn new(layout: Layout, options: &str) -> Result<Self> {
        // Initialize PETSc now, so a broken installation fails the setup
        // rather than the first Newton iteration.
        drop(wrap::lock()?);
        let id = INSTANCES.fetch_add(1, Ordering::Relaxed);
        Ok(Self {
            layout,
            options: options.to_string(),
            prefix: format!("biphasic{id}_"),
            map: None,
            objects: None,
            scale: (1.0, 1.0),
            schur_mass: 1.0,
            forcing: false,
            eta: None,
            stats: LinearStats::default(),
            world: crate::parallel::world(),
        })
    }

    fn create(&mut self, g: &Guard, map: &Map) -> Result<Objects> {
        let (lo, hi) = map.rows;
        let a = Matrix::aij(g, map.n, map.rows, &map.ptr, &map.col, &map.val)?;
        let b = Vector::new(g, hi - lo, map.n)?;
        let x = Vector::new(g, hi - lo, map.n)?;
        let is_u = IndexSet::range(g, lo, map.local_u, 3)?;
        let is_p = IndexSet::range(g, lo + map.local_u, hi - lo - map.local_u, 1)?;
        let coords: Vec<f64> = map
            .local_nodes
            .iter()
            .flat_map(|&node| self.layout.coordinates[node])
            .collect();
        let near_null = NullSpace::rigid_body(g, &coords, 3 * self.layout.coordinates.len())?;
        // PCFIELDSPLIT gives the u block the near-null space composed on its IS.
        let key = wrap::cstring("nearnullspace")?;
        petsc!(PetscObjectCompose(is_u.0, key.as_ptr(), near_null.0))?;
        wrap::insert_options(g, &self.prefix, DEFAULT_OPTIONS)?;
        wrap::insert_options(g, &self.prefix, &self.options)?;
        let mut ksp = Krylov(std::ptr::null_mut());
        petsc!(KSPCreate(wrap::comm(g), &mut ksp.0))?;
        let prefix = wrap::cstring(&self.prefix)?;
        petsc!(KSPSetOptionsPrefix(ksp.0, prefix.as_ptr()))?;
        petsc!(KSPSetOperators(ksp.0, a.0, a.0))?;
        let mut pc = std::ptr::null_mut();
        petsc!(KSPGetPC(ksp.0, &mut pc))?;
        let fieldsplit = wrap::cstring("fieldsplit")?;
        petsc!(PCSetType(pc, fieldsplit.as_ptr()))?;
        let (u, p) = (wrap::cstring("u")?, wrap::cstring("p")?);
        petsc!(PCFieldSplitSetIS(pc, u.as_ptr(), is_u.0))?;
        petsc!(PCFieldSplitSetIS(pc, p.as_ptr(), is_p.0))?;
        // The Schur type first: PCFieldSplitSetSchurPre is a method of
        // that type only (a silent no-op before it).
        petsc!(PCFieldSplitSetType(pc, ffi::PC_COMPOSITE_SCHUR))?;
        self.schur_mass = wrap::option_real(g, &self.prefix, "-schur_mass")?.unwrap_or(1.0);
        self.forcing =
            wrap::option_real(g, &self.prefix, "-eisenstat_walker")?.unwrap_or(1.0) != 0.0;
        let schur = if self.schur_mass > 0.0 {
            let v = map.schur_mass(g, self.scale.1, self.schur_mass)?;
            let m = Matrix::aij(g, map.n_p(), map.p_range, &map.p_ptr, &map.p_col, &v)?;
            petsc!(PCFieldSplitSetSchurPre(
                pc,
                ffi::PC_FIELDSPLIT_SCHUR_PRE_USER,
                m.0
            ))?;
            Some(m)
        } else {
            // selfp: A_pp − A_pu diag(A_uu)⁻¹ A_up
            petsc!(PCFieldSplitSetSchurPre(
                pc,
                ffi::PC_FIELDSPLIT_SCHUR_PRE_SELFP,
                std::ptr::null_mut()
            ))?;
            None
        };
        petsc!(KSPSetFromOptions(ksp.0))?;
        Ok(Objects {
            ksp,
            a,
            b,
            x,
            _is_u: is_u,
            _is_p: is_p,
            _near_null: near_null,
            schur,
        })
    }
}

/// PETSc's name of a `KSPConvergedReason`.
fn reason_name(r: i32) -> &'static str {
    match r {
        2 => "CONVERGED_RTOL",
        3 => "CONVERGED_ATOL",
        4 => "CONVERGED_ITS",
        -2 => "DIVERGED_NULL",
        -3 => "DIVERGED_ITS",
        -4 => "DIVERGED_DTOL",
        -5 => "DIVERGED_BREAKDOWN",
        -6 => "DIVERGED_BREAKDOWN_BICG",
        -7 => "DIVERGED_NONSYMMETRIC",
        -8 => "DIVERGED_INDEFINITE_PC",
        -9 => "DIVERGED_NANORINF",
        -10 => "DIVERGED_INDEFINITE_MAT",
        -11 => "DIVERGED_PC_FAILED",
        _ => "other",
    }
}

impl LinearSolver for PetscKrylov {
    fn factor(&mut self, a: &SparseMatrix) -> Result<()> {
        let clock = std::time::Instant::now();
        let g = wrap::lock()?;
        if self.map.is_none() {
            // Agreed: a rank whose pattern failed a check alone would leave
            // the others waiting in the next collective call.
            let built = Map::new(&self.layout, a, self.world);
            let mut failed = [built.is_err() as u8 as f64];
            sum_over_ranks(&g, self.world.size, &mut failed)?;
            if failed[0] > 0.0 {
                return Err(built.err().unwrap_or_else(|| {
                    Error::LinearSolve("PETSc's rows could not be built on another rank".into())
                }));
            }
            self.map = built.ok();
        }
        let map = self.map.as_mut().expect("set above");
        // One scale per field: 1/sqrt(mean |a_ii|), over every rank's own
        // rows (the only ones whose sums it holds).
        let (lo, hi) = map.rows;
        let mut sums = [0.0f64; 4];
        for j in 0..a.n {
            if !(lo..hi).contains(&map.row_of[j]) {
                continue;
            }
            let f = map.is_p[j] as usize;
            if let Some(k) = a.position(j, j) {
                sums[f] += a.values[k].abs();
            }
            sums[2 + f] += 1.0;
        }
        sum_over_ranks(&g, self.world.size, &mut sums)?;
        let s = |f: usize| {
            let m = sums[f] / sums[2 + f].max(1.0);
            if m > 0.0 && m.is_finite() {
                1.0 / m.sqrt()
            } else {
                1.0
            }
        };
        self.scale = (s(0), s(1));
        let sf = |p: bool| if p { self.scale.1 } else { self.scale.0 };
        // Column of each CSC entry, for the column scale.
        let mut col_of = vec![0usize; a.nnz()];
        for j in 0..a.n {
            col_of[a.col_ptr()[j]..a.col_ptr()[j + 1]].fill(j);
        }
        let own = map.ptr[lo] as usize..map.ptr[hi] as usize;
        for (v, &k) in map.val[own.clone()].iter_mut().zip(&map.src[own.clone()]) {
            *v = if k == usize::MAX {
                1.0
            } else {
                a.values[k] * sf(map.is_p[a.row_idx()[k]]) * sf(map.is_p[col_of[k]])
            };
        }
        // Agreed: a rank that returned alone would leave the others
        // waiting in PETSc's next collective call.
        let mut bad = [map.val[own].iter().any(|v| !v.is_finite()) as u8 as f64];
        sum_over_ranks(&g, self.world.size, &mut bad)?;
        if bad[0] > 0.0 {
            return Err(Error::LinearSolve(
                "the tangent matrix has non-finite entries".into(),
            ));
        }
        let map = self.map.take().expect("set above");
        if self.objects.is_none() {
            let o = self.create(&g, &map);
            self.map = Some(map);
            self.objects = Some(o?);
        } else {
            let o = self.objects.as_mut().expect("checked");
            o.a.set_values(&g, map.rows, &map.ptr, &map.col, &map.val)?;
            if let Some(m) = o.schur.as_mut() {
                let v = map.schur_mass(&g, self.scale.1, self.schur_mass)?;
                m.set_values(&g, map.p_range, &map.p_ptr, &map.p_col, &v)?;
            }
            self.map = Some(map);
            // New values: the next setup rebuilds the preconditioner.
            petsc!(KSPSetOperators(o.ksp.0, o.a.0, o.a.0))?;
        }
        let o = self.objects.as_ref().expect("set above");
        petsc!(KSPSetUp(o.ksp.0))?;
        drop(g);
        self.stats.factorizations += 1;
        self.stats.factor_seconds += clock.elapsed().as_secs_f64();
        Ok(())
    }

    fn solve(&mut self, _a: &SparseMatrix, b: &[f64]) -> Result<Vec<f64>> {
        let clock = std::time::Instant::now();
        let g = wrap::lock()?;
        let (map, o) = match (self.map.as_ref(), self.objects.as_mut()) {
            (Some(m), Some(o)) => (m, o),
            _ => return Err(Error::LinearSolve("solve before factor".into())),
        };
        let (su, sp) = self.scale;
        let sf = |p: bool| if p { sp } else { su };
        let n = map.n;
        // The right-hand side in PETSc's rows and scaling (decoupled rows 0).
        let mut b_scaled = vec![0.0; n];
        for (f, &r) in map.row_of.iter().enumerate() {
            b_scaled[r] = b[f] * sf(map.is_p[f]);
        }
        let (lo, hi) = map.rows;
        o.b.with_values(&g, |v| v.copy_from_slice(&b_scaled[lo..hi]), hi - lo)?;
        o.x.with_values(&g, |v| v.fill(0.0), hi - lo)?;
        // Newton's forcing term, when it sets one, is this solve's rtol.
        let eta = if self.forcing { self.eta } else { None };
        if let Some(eta) = eta {
            let (mut rtol, mut abstol, mut dtol, mut maxits) = (0.0, 0.0, 0.0, 0);
            petsc!(KSPGetTolerances(
                o.ksp.0,
                &mut rtol,
                &mut abstol,
                &mut dtol,
                &mut maxits
            ))?;
            petsc!(KSPSetTolerances(o.ksp.0, eta, abstol, dtol, maxits))?;
        }
        let t0 = std::time::Instant::now();
        // Agreed: a rank whose KSPSolve returned an error code alone would
        // leave the others waiting in the gathering of x below. (An error
        // while the others wait inside KSPSolve's own collectives cannot be
        // mended here: that run hangs, or PETSc aborts it.)
        let solved = petsc!(KSPSolve(o.ksp.0, o.b.0, o.x.0));
        let mut failed = [solved.is_err() as u8 as f64];
        sum_over_ranks(&g, self.world.size, &mut failed)?;
        if failed[0] > 0.0 {
            return Err(solved.err().unwrap_or_else(|| {
                Error::LinearSolve("PETSc's KSPSolve failed on another rank".into())
            }));
        }
        let mut reason = 0;
        petsc!(KSPGetConvergedReason(o.ksp.0, &mut reason))?;
        let mut its = 0;
        petsc!(KSPGetIterationNumber(o.ksp.0, &mut its))?;
        if std::env::var_os("BIPHASIC_PETSC_TRACE").is_some() {
            eprintln!(
                "KSPSolve {:.3} s, {its} iterations, rtol {:.1e}",
                t0.elapsed().as_secs_f64(),
                eta.unwrap_or(f64::NAN)
            );
        }
        // Every rank gets the whole solution (the replicated state): its
        // own rows, zeros elsewhere, summed over the ranks.
        let mut x_scaled = vec![0.0; n];
        o.x.with_values(&g, |v| x_scaled[lo..hi].copy_from_slice(v), hi - lo)?;
        drop(g);
        crate::parallel::sum(&mut x_scaled)?;
        let x: Vec<f64> = map
            .row_of
            .iter()
            .enumerate()
            .map(|(f, &r)| x_scaled[r] * sf(map.is_p[f]))
            .collect();
        self.stats.solves += 1;
        self.stats.krylov_iterations += its.max(0) as usize;
        // The true residual of the operator PETSc solved with (the tangent
        // of the last `factor`), in its scaled 2-norm, the KSP's own. Not
        // `a`: Newton may have assembled a newer tangent and kept the
        // factorization (a step that converged right after it decided to
        // refactor), and against that the kept operator's exact solution
        // left 4.7e-2 (the 29k mesh, Darcy), which looked like a failed solve.
        // Each rank its own rows, added up.
        let mut r2 = 0.0;
        for (row, &bi) in b_scaled.iter().enumerate().take(hi).skip(lo) {
            let (s, e) = (map.ptr[row] as usize, map.ptr[row + 1] as usize);
            let ax: f64 = (s..e)
                .map(|k| map.val[k] * x_scaled[map.col[k] as usize])
                .sum();
            r2 += (bi - ax).powi(2);
        }
        let r2 = crate::parallel::sum_one(r2)?;
        let bn = b_scaled.iter().map(|v| v * v).sum::<f64>().sqrt();
        let rel = if bn > 0.0 { r2.sqrt() / bn } else { 0.0 };
        self.stats.solve_seconds += clock.elapsed().as_secs_f64();
        // An inexact solve may leave its forcing term (and round-off in
        // the true residual against FGMRES's estimate: 2×).
        let accept = eta.map_or(ACCEPT, |eta| ACCEPT.max(2.0 * eta));
        if reason <= 0 || !(rel < accept) {
            return Err(Error::LinearSolve(if reason <= 0 {
                format!(
                    "PETSc KSP: {} after {its} iterations (true relative residual {rel:.2e})",
                    reason_name(reason)
                )
            } else {
                format!(
                    "PETSc KSP stopped with {} after {its} iterations, but the true relative \
                     residual {rel:.2e} is above the {accept:.1e} accepted",
                    reason_name(reason)
                )
            }));
        }
        Ok(x)
    }

    fn kind(&self) -> LinearKind {
        LinearKind::Petsc
    }
    fn inexact(&self) -> bool {
        self.forcing
    }
    fn set_forcing(&mut self, eta: f64) {
        self.eta = Some(eta);
    }
    fn stats(&self) -> &LinearStats {
        &self.stats
    }
    fn stats_mut(&mut self) -> &mut LinearStats {
        &mut self.stats
    }
}

impl Drop for PetscKrylov {
    fn drop(&mut self) {
        if let Some(o) = self.objects.take() {
            let g = wrap::lock();
            drop(o);
            drop(g);
        }
    }
}
