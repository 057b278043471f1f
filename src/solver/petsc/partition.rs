//! The elements of an MPI run split between the ranks by a graph
//! partitioner: PETSc's MatPartitioning with PT-Scotch on the elements'
//! dual graph (issue 10, item 5).
//!
//! DESIGN: every rank holds the whole mesh (the replicated state), so the
//! graph is known everywhere; each rank hands PETSc a contiguous block of
//! its vertices (rows of an AIJ adjacency matrix, which PT-Scotch converts
//! to MATMPIADJ), and the parts PETSc returns for each rank's block are
//! summed over the ranks, so that every rank ends up with the same
//! partition of all elements without trusting the partitioner to be
//! deterministic across processes. `-mat_partitioning_type` in PETSc's
//! global options (the `PETSC_OPTIONS` environment variable) picks
//! another partitioner PETSc was built with.

use super::wrap::{self, petsc, Matrix, Partitioning};
use crate::error::{Error, Result};

/// The part (0..ranks) of each vertex of the graph `(xadj, adjncy)` (CSR,
/// no self loops), by PT-Scotch over the ranks of the run. Collective.
pub fn graph(xadj: &[usize], adjncy: &[usize]) -> Result<Vec<u32>> {
    let world = crate::parallel::world();
    let n = xadj.len().saturating_sub(1);
    if n > i32::MAX as usize || adjncy.len() > i32::MAX as usize {
        return Err(Error::LinearSolve(format!(
            "a dual graph of {n} elements is too large for PETSc's 32-bit indices"
        )));
    }
    let lo = n * world.rank / world.size;
    let hi = n * (world.rank + 1) / world.size;
    let mine = {
        let g = wrap::lock()?;
        let ptr: Vec<i32> = xadj.iter().map(|&k| k as i32).collect();
        let col: Vec<i32> = adjncy.iter().map(|&k| k as i32).collect();
        let ones = vec![1.0; adjncy.len()];
        let adj = Matrix::aij(&g, n, (lo, hi), &ptr, &col, &ones)?;
        let mut part = Partitioning(std::ptr::null_mut());
        petsc!(MatPartitioningCreate(wrap::comm(&g), &mut part.0))?;
        petsc!(MatPartitioningSetAdjacency(part.0, adj.0))?;
        let ty = wrap::cstring("ptscotch")?;
        petsc!(MatPartitioningSetType(part.0, ty.as_ptr()))?;
        petsc!(MatPartitioningSetFromOptions(part.0))?;
        let mut is = wrap::IndexSet(std::ptr::null_mut());
        petsc!(MatPartitioningApply(part.0, &mut is.0))?;
        let local = is.local_indices(&g)?;
        drop((is, part, adj));
        local
    };
    if mine.len() != hi - lo {
        return Err(Error::LinearSolve(format!(
            "the partitioner returned {} parts for {} elements",
            mine.len(),
            hi - lo
        )));
    }
    // Each rank's block, zeros elsewhere, summed: every rank gets all.
    let mut all = vec![0.0; n];
    for (slot, &q) in all[lo..hi].iter_mut().zip(&mine) {
        *slot = q as f64;
    }
    crate::parallel::sum(&mut all)?;
    let parts: Vec<u32> = all.iter().map(|&q| q as u32).collect();
    if let Some(bad) = all
        .iter()
        .position(|&q| !(q >= 0.0 && (q as usize) < world.size && q.fract() == 0.0))
    {
        return Err(Error::LinearSolve(format!(
            "the partitioner gave element {bad} the part {} of {}",
            all[bad], world.size
        )));
    }
    Ok(parts)
}
