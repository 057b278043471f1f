//! The processes of a run: one, or several started by `mpirun` (issue 10,
//! item 5).
//!
//! DESIGN
//! - What is split between the processes: the elements (each rank
//!   assembles the residual and tangent of its part; PT-Scotch cuts the
//!   elements' dual graph, [`partition`]),
//!   PETSc's matrix, vectors, preconditioner and Krylov iterations (each
//!   rank owns a contiguous block of rows), and the VTK output (each rank
//!   writes the piece of its elements, rank 0 the `.pvtu` that joins them).
//! - The tangent: each rank holds the pattern of the elements that add to
//!   its own rows (its own and the others' along its interface,
//!   `Problem3d`), sends the others the values of their rows that its
//!   elements added to (the interface rows, [`Interface`]) and adds what
//!   it receives into its own rows, so each holds the whole sums of the
//!   rows it gives PETSc (about 10,000 values per tangent on the coarse
//!   cylinder, of 129,226). The direct LU that a failed Krylov solve falls
//!   back to needs the whole matrix: each rank then builds the whole
//!   pattern and from then on the tangent is added up over the ranks (an
//!   allreduce of every value).
//! - What is replicated: the mesh and the elements' geometry, the state
//!   vectors, the time stepping and Newton's decisions. The residual is
//!   added up on every rank (an allreduce of one vector) and every rank
//!   gets the whole solution back, so every rank takes the same steps
//!   without further messages. It spreads the work (assembly and the
//!   Krylov solve) and the matrix, not the rest of one rank's memory: a
//!   distributed state is the next step (README). At 10⁶ unknowns the
//!   copies cost some 0.1 GB a rank and the allreduce and gathering move
//!   7.9 MB each per Newton iteration, beside assemblies of seconds, so
//!   on one machine they are not what limits a run; across machines of
//!   10⁶ unknowns each they would be.
//! - The plan for it (not built): each rank numbers the nodes of its own
//!   elements, its own first and then its ghosts (the nodes it shares
//!   with lower ranks, whose rows those own); the residual is exchanged
//!   as the tangent is, by the same lists of interface rows run for
//!   vector entries, into the owners' rows, and the solution comes back
//!   the other way, owner to ghost, in place of the allreduce and the
//!   gathering; the stepper's and Newton's norms, all max-norms over own
//!   rows, become one `max` each; the history's surface sums become
//!   sums over own faces and rows, and a probe is evaluated by the rank
//!   holding its element and broadcast; a platen's shared unknown is
//!   owned by one rank and a ghost on the others. The mesh is still read
//!   whole by every rank to cut it, and then dropped to the local part.
//!   LU, which needs the whole system, would gather it to every rank on
//!   fallback only.
//! - Every decision that could differ between ranks is agreed on
//!   collectively: an element failure anywhere fails the assembly on all
//!   ranks (with that element's data), an interrupt on any rank stops all
//!   of them at the same step, and a file one rank could not write fails
//!   the output on all of them. A rank that went on alone would wait
//!   forever in the next collective call.
//! - MPI itself comes with PETSc (`--features petsc`): `PetscInitialize`
//!   initializes it. A build without it refuses to start under `mpirun`
//!   rather than run N copies of the same serial job into one folder.

use crate::error::{Error, Result};
use std::sync::OnceLock;

/// This process's place among the run's processes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct World {
    pub rank: usize,
    pub size: usize,
}

impl World {
    pub const SERIAL: World = World { rank: 0, size: 1 };

    pub fn is_root(&self) -> bool {
        self.rank == 0
    }
}

static WORLD: OnceLock<World> = OnceLock::new();

/// The environment a launcher sets for the run's size and this process's
/// rank (OpenMPI's `mpirun`, MPICH's Hydra, PMIx launchers such as srun).
const SIZE_VARS: [&str; 3] = ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"];
const RANK_VARS: [&str; 3] = ["OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK"];

fn from_env(vars: &[&str]) -> Option<usize> {
    vars.iter()
        .find_map(|v| std::env::var(v).ok()?.trim().parse().ok())
}

/// How many processes the launcher started (1 without one).
pub fn launched_size() -> usize {
    from_env(&SIZE_VARS).unwrap_or(1)
}

/// Whether a launcher started this process.
pub fn launched() -> bool {
    from_env(&SIZE_VARS).is_some()
}

/// This process's rank as the launcher gave it, before MPI is initialized
/// (0 without a launcher): for what must happen before [`init`], such as
/// printing `--help` once.
pub fn launched_rank() -> usize {
    from_env(&RANK_VARS).unwrap_or(0)
}

/// Join the run's processes (initializing MPI through PETSc when a
/// launcher started more than one); call once, before any work.
pub fn init() -> Result<World> {
    if let Some(w) = WORLD.get() {
        return Ok(*w);
    }
    let launched = launched_size();
    let world = if launched > 1 {
        connect(launched)?
    } else {
        World::SERIAL
    };
    Ok(*WORLD.get_or_init(|| world))
}

#[cfg(feature = "petsc")]
fn connect(_launched: usize) -> Result<World> {
    let (rank, size) = crate::solver::petsc::mpi::rank_and_size()?;
    Ok(World { rank, size })
}

#[cfg(not(feature = "petsc"))]
fn connect(launched: usize) -> Result<World> {
    Err(Error::Usage {
        argument: "mpirun".into(),
        message: format!(
            "started with {launched} processes, but this build has no MPI: \
             build with `cargo build --release --features petsc` (PETSc brings MPI), \
             or run one process"
        ),
    })
}

/// Leave an MPI run (finalize MPI); a no-op in a serial run. Call it last.
/// Under a launcher even one process must finalize the MPI that PETSc
/// started (`mpirun -n 1` reports an abnormal exit otherwise); without
/// one, PETSc stays initialized until the process exits (`petsc::wrap`).
pub fn finish() {
    #[cfg(feature = "petsc")]
    if world().size > 1 || launched() {
        if let Err(e) = crate::solver::petsc::mpi::finalize() {
            eprintln!("warning: {e}");
        }
    }
}

/// The processes of this run (one unless [`init`] joined an MPI run).
pub fn world() -> World {
    WORLD.get().copied().unwrap_or(World::SERIAL)
}

/// How the elements were split between the ranks, for the run's log.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Partition {
    /// the part of each element
    pub parts: Vec<u32>,
    /// "PT-Scotch (PETSc MatPartitioning)" or "coordinate bisection"
    pub method: String,
    /// nodes held by elements of more than one part
    pub interface_nodes: usize,
    /// the same for the coordinate bisection, for comparison
    pub bisection_interface_nodes: usize,
}

/// Split the elements between the ranks of an MPI run: PT-Scotch on the
/// elements' dual graph through PETSc, or the coordinate bisection
/// (`mesh::partition::elements`) where that shares fewer nodes between the
/// ranks or the graph partitioner fails (`method` says which and why).
/// Every rank holds the same mesh and both partitions, so all make the
/// same choice. Collective.
pub fn partition(mesh: &crate::mesh::Mesh) -> Result<Partition> {
    use crate::mesh::partition;
    let w = world();
    #[cfg(feature = "petsc")]
    let graph = {
        let (xadj, adjncy) = partition::dual_graph(mesh);
        let parts = crate::solver::petsc::partition::graph(&xadj, &adjncy);
        let failed = max(if parts.is_err() { 1.0 } else { 0.0 })? > 0.0;
        match parts {
            Ok(parts) if !failed => Ok(parts),
            Ok(_) => Err("it failed on another rank".to_string()),
            Err(e) => Err(e.to_string()),
        }
    };
    #[cfg(not(feature = "petsc"))]
    let graph: std::result::Result<Vec<u32>, String> = Err("no PETSc in this build".into());
    let bisection = partition::elements(mesh, w.size);
    let cut = partition::interface_nodes(mesh, &bisection);
    // Every rank must get its share: an empty or overfull part (a tiny
    // mesh over many ranks) would idle some ranks and overload others.
    let balanced = |parts: &[u32]| {
        let mut count = vec![0usize; w.size];
        for &p in parts {
            count[p as usize] += 1;
        }
        let fair = parts.len() as f64 / w.size as f64;
        let (lo, hi) = (count.iter().min(), count.iter().max());
        match (lo, hi) {
            (Some(&lo), Some(&hi)) if lo > 0 && hi as f64 <= 1.05 * fair + 1.0 => Ok(()),
            _ => Err(format!(
                "its parts hold {}..{} elements, {fair:.0} each would be fair",
                lo.copied().unwrap_or(0),
                hi.copied().unwrap_or(0)
            )),
        }
    };
    let graph = graph.and_then(|parts| balanced(&parts).map(|()| parts));
    let chosen = match graph {
        Ok(parts) => {
            let graph_cut = partition::interface_nodes(mesh, &parts);
            if graph_cut <= cut {
                (
                    parts,
                    "PT-Scotch (PETSc MatPartitioning)".to_string(),
                    graph_cut,
                )
            } else {
                let why = format!("it shares fewer nodes than PT-Scotch's {graph_cut}");
                (bisection, format!("coordinate bisection ({why})"), cut)
            }
        }
        Err(why) => (
            bisection,
            format!("coordinate bisection (the graph partitioner: {why})"),
            cut,
        ),
    };
    let (parts, method, interface_nodes) = chosen;
    Ok(Partition {
        parts,
        method,
        interface_nodes,
        bisection_interface_nodes: cut,
    })
}

/// Replace `values` by their sum over the ranks (the same on every rank).
pub fn sum(values: &mut [f64]) -> Result<()> {
    if world().size == 1 || values.is_empty() {
        return Ok(());
    }
    reduce(values, Op::Sum)
}

/// The sum of `value` over the ranks.
pub fn sum_one(value: f64) -> Result<f64> {
    let mut v = [value];
    sum(&mut v)?;
    Ok(v[0])
}

/// The largest of `value` over the ranks.
pub fn max(value: f64) -> Result<f64> {
    let mut v = [value];
    if world().size > 1 {
        reduce(&mut v, Op::Max)?;
    }
    Ok(v[0])
}

/// The smallest of `value` over the ranks.
pub fn min(value: f64) -> Result<f64> {
    let mut v = [value];
    if world().size > 1 {
        reduce(&mut v, Op::Min)?;
    }
    Ok(v[0])
}

/// Agree on an outcome every rank computed: if any rank failed, every rank
/// returns the failure of the lowest such rank: that rank its own error,
/// the others one that names it, with its exit code (ranks cannot send
/// typed errors); `what` names the step for the message.
///
/// Only rank 0 prints the error a run ends with (`main.rs`): the other
/// ranks' errors are the same ones (a case error, an agreed compaction),
/// except the failures agreed here, which a rank other than 0 prints
/// itself, here.
pub fn agree(outcome: Result<()>, what: &str) -> Result<()> {
    let w = world();
    if w.size == 1 {
        return outcome;
    }
    let failed = if outcome.is_err() { w.rank } else { w.size };
    let first = min(failed as f64)? as usize;
    if first == w.size {
        return Ok(());
    }
    let mut code = [0.0];
    if first == w.rank {
        if let Err(e) = &outcome {
            code[0] = e.exit_code() as f64;
            if !w.is_root() {
                eprintln!("error (rank {}): {e}", w.rank);
            }
        }
    }
    sum(&mut code)?;
    if first == w.rank {
        return outcome;
    }
    Err(Error::Parallel {
        message: format!("{what} failed on rank {first} (its error is printed there)"),
        code: code[0] as i32,
    })
}

/// The tangent's values that an MPI run's ranks exchange. A rank's
/// elements add to the rows of their nodes, and some of those rows belong
/// to another rank (the interface: the nodes its elements share with
/// another part); that rank needs the sums. Each rank sends every other
/// the values of that rank's rows its own elements touched, and adds what
/// it receives into its own rows: then each rank holds the whole sums of
/// its own rows, and only those (the rest of its array is its own
/// elements' part alone). The lists are worked out once from the mesh,
/// the partition and the pattern, which every rank holds, so sender and
/// receiver agree on them without messages.
#[derive(Clone, Debug, Default)]
pub struct Interface {
    /// per rank: the value positions sent to it (ascending; none to itself)
    send: Vec<Vec<u32>>,
    /// per rank: the value positions its values are added to (ascending)
    recv: Vec<Vec<u32>>,
}

impl Interface {
    /// `parts`: each element's rank; `cliques`: each element's free
    /// unknowns; `matrix`: this rank's pattern (it holds every element
    /// that adds to one of its rows); `row_owner`: the rank of each row.
    ///
    /// Each rank holds its own pattern, so the two sides of a message name
    /// its values by their entry (row, column), not by a position: both
    /// list the entries in the order of their own column-major, row-sorted
    /// arrays, which is the (column, row) order on both, so the i-th value
    /// sent is the i-th received.
    pub fn new(
        world: World,
        parts: &[u32],
        cliques: &[Vec<usize>],
        matrix: &crate::solver::sparse::SparseMatrix,
        row_owner: &[u32],
    ) -> Result<Self> {
        let me = world.rank as u32;
        let mut send = vec![Vec::new(); world.size];
        let mut recv = vec![Vec::new(); world.size];
        let position = |r: usize, c: usize| {
            matrix
                .position(r, c)
                .expect("a held element's entry is in the pattern") as u32
        };
        for (&p, clique) in parts.iter().zip(cliques) {
            for &r in clique {
                let q = row_owner[r];
                let list = if p == me && q != me {
                    &mut send[q as usize]
                } else if q == me && p != me {
                    &mut recv[p as usize]
                } else {
                    continue;
                };
                list.extend(clique.iter().map(|&c| position(r, c)));
            }
        }
        for list in send.iter_mut().chain(recv.iter_mut()) {
            list.sort_unstable();
            list.dedup();
        }
        let interface = Self { send, recv };
        // MPI counts are C ints; agreed, so that no rank goes on alone
        // into an exchange the others left.
        let (sent, received) = interface.sizes();
        let fits = if sent.max(received) <= i32::MAX as usize {
            Ok(())
        } else {
            Err(Error::Parallel {
                message: format!(
                    "rank {}'s interface exchanges {} values per tangent: more than \
                     one MPI message counts; use more ranks",
                    world.rank,
                    sent.max(received)
                ),
                code: 1,
            })
        };
        agree(fits, "the interface exchange's setup")?;
        Ok(interface)
    }

    /// How many values this rank sends and receives per exchange.
    pub fn sizes(&self) -> (usize, usize) {
        let count = |l: &[Vec<u32>]| l.iter().map(Vec::len).sum();
        (count(&self.send), count(&self.recv))
    }

    /// Add the other ranks' parts of this rank's rows into `values`, rank
    /// by rank in rank order (the same sums on every run). Collective.
    pub fn exchange(&self, values: &mut [f64]) -> Result<()> {
        let send: Vec<Vec<f64>> = self
            .send
            .iter()
            .map(|l| l.iter().map(|&k| values[k as usize]).collect())
            .collect();
        let counts: Vec<usize> = self.recv.iter().map(Vec::len).collect();
        let got = all_to_all(&send, &counts)?;
        for (&k, v) in self.recv.iter().flatten().zip(got) {
            values[k as usize] += v;
        }
        Ok(())
    }
}

#[cfg(feature = "petsc")]
fn all_to_all(send: &[Vec<f64>], recv_counts: &[usize]) -> Result<Vec<f64>> {
    crate::solver::petsc::mpi::all_to_all(send, recv_counts)
}

#[cfg(not(feature = "petsc"))]
fn all_to_all(send: &[Vec<f64>], recv_counts: &[usize]) -> Result<Vec<f64>> {
    // One rank sends nothing and receives nothing.
    assert!(send.iter().all(Vec::is_empty) && recv_counts.iter().all(|&n| n == 0));
    Ok(Vec::new())
}

#[derive(Clone, Copy)]
pub(crate) enum Op {
    Sum,
    Max,
    Min,
}

#[cfg(feature = "petsc")]
fn reduce(values: &mut [f64], op: Op) -> Result<()> {
    crate::solver::petsc::mpi::allreduce(values, op)
}

#[cfg(not(feature = "petsc"))]
fn reduce(_values: &mut [f64], _op: Op) -> Result<()> {
    // `init` cannot make a world of several ranks without MPI.
    unreachable!("a world of several ranks needs the petsc feature")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_process_reduces_to_itself() {
        let mut v = [1.0, -2.0];
        sum(&mut v).unwrap();
        assert_eq!(v, [1.0, -2.0]);
        assert_eq!(max(3.0).unwrap(), 3.0);
        assert_eq!(min(3.0).unwrap(), 3.0);
        assert!(agree(Ok(()), "x").is_ok());
        let no = Error::Parallel {
            message: "no".into(),
            code: 4,
        };
        assert_eq!(agree(Err(no), "x").unwrap_err().exit_code(), 4);
    }

    /// Three ranks, one element each, on four unknowns; each rank holds
    /// the pattern of the elements that add to its rows, as `Problem3d`
    /// builds it. What each rank sends another is, entry by entry and in
    /// the same order, what that rank, working out its own lists alone,
    /// expects from it, and every entry received is in one of its rows.
    #[test]
    fn interface_lists_agree_between_sender_and_receiver() {
        use crate::solver::sparse::SparseMatrix;
        let parts = [0u32, 1, 2];
        let cliques = vec![vec![0, 1], vec![1, 2, 3], vec![2, 3]];
        let row_owner = [0u32, 0, 1, 2];
        let held = |rank: u32| -> Vec<Vec<usize>> {
            cliques
                .iter()
                .zip(parts)
                .filter(|(c, p)| *p == rank || c.iter().any(|&r| row_owner[r] == rank))
                .map(|(c, _)| c.clone())
                .collect()
        };
        let patterns: Vec<SparseMatrix> = (0..3)
            .map(|r| SparseMatrix::from_cliques(4, &held(r)))
            .collect();
        let lists: Vec<Interface> = (0..3)
            .map(|rank| {
                let w = World { rank, size: 3 };
                Interface::new(w, &parts, &cliques, &patterns[rank], &row_owner).unwrap()
            })
            .collect();
        let entries = |m: &SparseMatrix, list: &[u32]| -> Vec<(usize, usize)> {
            list.iter()
                .map(|&k| {
                    let k = k as usize;
                    let col = m.col_ptr().partition_point(|&p| p <= k) - 1;
                    (m.row_idx()[k], col)
                })
                .collect()
        };
        for (r, from) in lists.iter().enumerate() {
            assert!(from.send[r].is_empty() && from.recv[r].is_empty());
            for (q, to) in lists.iter().enumerate() {
                let sent = entries(&patterns[r], &from.send[q]);
                assert_eq!(
                    sent,
                    entries(&patterns[q], &to.recv[r]),
                    "rank {r} to rank {q}"
                );
                assert!(sent.iter().all(|&(row, _)| row_owner[row] as usize == q));
            }
        }
        // Rank 1's element adds to row 1 (rank 0's: columns 1, 2, 3) and
        // row 3 (rank 2's: columns 1, 2, 3); rank 2's element to row 2
        // (rank 1's: columns 2, 3); rank 0's to no one else's row.
        let sent = |r: usize, q: usize| entries(&patterns[r], &lists[r].send[q]);
        assert_eq!(sent(1, 0), vec![(1, 1), (1, 2), (1, 3)]);
        assert_eq!(sent(1, 2), vec![(3, 1), (3, 2), (3, 3)]);
        assert_eq!(sent(2, 1), vec![(2, 2), (2, 3)]);
        assert_eq!(lists[0].sizes(), (0, 3));
        // One process exchanges nothing.
        let one = Interface::new(
            World::SERIAL,
            &[0, 0, 0],
            &cliques,
            &SparseMatrix::from_cliques(4, &cliques),
            &[0; 4],
        )
        .unwrap();
        let mut v = vec![1.0; 10];
        one.exchange(&mut v).unwrap();
        assert_eq!((one.sizes(), v), ((0, 0), vec![1.0; 10]));
    }
}
