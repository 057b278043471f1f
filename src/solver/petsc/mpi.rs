//! The few MPI calls an MPI run needs (`crate::parallel`): reductions of
//! the replicated state and the exchange of the tangent's interface rows,
//! on the MPI that PETSc initialized.
//!
//! DESIGN: declared by hand like `ffi.rs`, for OpenMPI's ABI (Debian's PETSc
//! is built on it): its handles are pointers to predefined global objects
//! (`MPI_DOUBLE` is `&ompi_mpi_double`, `MPI_SUM` is `&ompi_mpi_op_sum`) and
//! `MPI_IN_PLACE` is `(void *) 1`. MPICH's handles are integers; a PETSc
//! over MPICH needs other declarations here. The calls go through the PETSc
//! lock: MPI was initialized without thread support, so only one thread
//! may be inside it at a time.

use super::{ffi, wrap};
use crate::error::{Error, Result};
use crate::parallel::Op;
use std::os::raw::{c_int, c_void};

type MpiDatatype = *const c_void;
type MpiOp = *const c_void;

extern "C" {
    static ompi_mpi_double: [u8; 0];
    static ompi_mpi_op_sum: [u8; 0];
    static ompi_mpi_op_max: [u8; 0];
    static ompi_mpi_op_min: [u8; 0];
    fn MPI_Allreduce(
        sendbuf: *const c_void,
        recvbuf: *mut c_void,
        count: c_int,
        datatype: MpiDatatype,
        op: MpiOp,
        comm: ffi::MPI_Comm,
    ) -> c_int;
    fn MPI_Alltoallv(
        sendbuf: *const c_void,
        sendcounts: *const c_int,
        sdispls: *const c_int,
        sendtype: MpiDatatype,
        recvbuf: *mut c_void,
        recvcounts: *const c_int,
        rdispls: *const c_int,
        recvtype: MpiDatatype,
        comm: ffi::MPI_Comm,
    ) -> c_int;
    fn MPI_Comm_rank(comm: ffi::MPI_Comm, rank: *mut c_int) -> c_int;
    fn MPI_Comm_size(comm: ffi::MPI_Comm, size: *mut c_int) -> c_int;
}

const MPI_IN_PLACE: *const c_void = 1 as *const c_void;

fn check(code: c_int, call: &str) -> Result<()> {
    if code == 0 {
        Ok(())
    } else {
        Err(Error::Parallel {
            message: format!("{call} returned MPI error {code}"),
            code: 1,
        })
    }
}

/// This process's rank and the number of ranks (initializing PETSc and MPI).
pub fn rank_and_size() -> Result<(usize, usize)> {
    let g = wrap::lock()?;
    let comm = wrap::comm(&g);
    let (mut rank, mut size) = (0, 0);
    // SAFETY: MPI is initialized (PetscInitialize under the lock).
    check(unsafe { MPI_Comm_rank(comm, &mut rank) }, "MPI_Comm_rank")?;
    // SAFETY: as above.
    check(unsafe { MPI_Comm_size(comm, &mut size) }, "MPI_Comm_size")?;
    Ok((rank as usize, size as usize))
}

/// End an MPI run: PETSc finalizes MPI, which every rank must do before it
/// exits (or mpirun reports an abnormal termination). Called once, at the
/// end of `main`, when no PETSc object is left; a serial run never calls
/// it (PETSc stays initialized until the process exits, see `wrap`).
pub fn finalize() -> Result<()> {
    if !wrap::initialized() {
        return Ok(());
    }
    let _g = wrap::lock()?;
    // SAFETY: PETSc is initialized and no object of ours is alive.
    let code = unsafe { ffi::PetscFinalize() };
    check(code, "PetscFinalize")
}

/// `values` ← their reduction by `op` over PETSC_COMM_WORLD, in place.
pub(crate) fn allreduce(values: &mut [f64], op: Op) -> Result<()> {
    allreduce_locked(&wrap::lock()?, values, op)
}

/// [`allreduce`] for a caller that holds the PETSc lock already (the lock
/// is not reentrant).
pub(crate) fn allreduce_locked(g: &wrap::Guard, values: &mut [f64], op: Op) -> Result<()> {
    let comm = wrap::comm(g);
    // SAFETY: the addresses of OpenMPI's predefined objects are its handles.
    let (datatype, op) = unsafe {
        (
            ompi_mpi_double.as_ptr() as MpiDatatype,
            match op {
                Op::Sum => ompi_mpi_op_sum.as_ptr(),
                Op::Max => ompi_mpi_op_max.as_ptr(),
                Op::Min => ompi_mpi_op_min.as_ptr(),
            } as MpiOp,
        )
    };
    // MPI counts are C ints: reduce a long vector in pieces.
    for piece in values.chunks_mut(1 << 28) {
        // SAFETY: `piece` is valid for `len` doubles; every rank calls this
        // with the same lengths in the same order (the replicated state).
        check(
            unsafe {
                MPI_Allreduce(
                    MPI_IN_PLACE,
                    piece.as_mut_ptr() as *mut c_void,
                    piece.len() as c_int,
                    datatype,
                    op,
                    comm,
                )
            },
            "MPI_Allreduce",
        )?;
    }
    Ok(())
}

/// Send `send[q]` to every rank q and return what each rank sent this one,
/// `recv_counts[r]` values from rank r, concatenated in rank order
/// (`MPI_Alltoallv` over PETSC_COMM_WORLD). Collective: every rank calls it
/// with counts that match its partners' (`crate::parallel::Interface`).
pub(crate) fn all_to_all(send: &[Vec<f64>], recv_counts: &[usize]) -> Result<Vec<f64>> {
    let int = |n: usize| {
        c_int::try_from(n).map_err(|_| Error::Parallel {
            message: format!("{n} values in one MPI message: more than a C int counts"),
            code: 1,
        })
    };
    let displacements = |counts: &[usize]| -> Result<(Vec<c_int>, Vec<c_int>)> {
        let mut at = 0usize;
        let mut c = Vec::with_capacity(counts.len());
        let mut d = Vec::with_capacity(counts.len());
        for &n in counts {
            c.push(int(n)?);
            d.push(int(at)?);
            at += n;
        }
        int(at)?;
        Ok((c, d))
    };
    let send_counts: Vec<usize> = send.iter().map(Vec::len).collect();
    let (sc, sd) = displacements(&send_counts)?;
    let (rc, rd) = displacements(recv_counts)?;
    let sendbuf: Vec<f64> = send.concat();
    let mut recvbuf = vec![0.0; recv_counts.iter().sum()];
    let g = wrap::lock()?;
    let comm = wrap::comm(&g);
    // SAFETY: the address of OpenMPI's predefined double is its handle.
    let datatype = unsafe { ompi_mpi_double.as_ptr() as MpiDatatype };
    // SAFETY: the buffers hold the counted values at the given offsets,
    // and each rank's counts match the ones its partners pass.
    check(
        unsafe {
            MPI_Alltoallv(
                sendbuf.as_ptr() as *const c_void,
                sc.as_ptr(),
                sd.as_ptr(),
                datatype,
                recvbuf.as_mut_ptr() as *mut c_void,
                rc.as_ptr(),
                rd.as_ptr(),
                datatype,
                comm,
            )
        },
        "MPI_Alltoallv",
    )?;
    Ok(recvbuf)
}
