//! The few PETSc 3.18 C functions and types the Krylov backend calls,
//! declared by hand.
//!
//! DESIGN: a small `extern "C"` block instead of bindgen: ~40 declarations
//! checked against Debian's headers (`/usr/lib/petscdir/petsc3.18/
//! x86_64-linux-gnu-real/include`), no libclang at build time. The types
//! follow that build: `PetscInt` is 32-bit (no `PETSC_USE_64BIT_INDICES`;
//! `build.rs` refuses a 64-bit-index or complex build), `PetscScalar` and
//! `PetscReal` are `f64`, `PetscBool` and the enums are C `int`s, and
//! `MPI_Comm` is OpenMPI's pointer (`struct ompi_communicator_t *`; MPICH's
//! is an `int`, so a PETSc over MPICH needs another alias here). Every
//! object handle is an opaque pointer. Call these only through `wrap.rs`,
//! which checks every `PetscErrorCode`.

#![allow(non_camel_case_types, non_snake_case, dead_code)]

use std::os::raw::{c_char, c_int, c_void};

pub type PetscErrorCode = c_int;
pub type PetscInt = i32;
pub type PetscScalar = f64;
pub type PetscReal = f64;
/// `typedef enum { PETSC_FALSE, PETSC_TRUE } PetscBool;`
pub type PetscBool = c_int;
pub const PETSC_FALSE: PetscBool = 0;
pub const PETSC_TRUE: PetscBool = 1;

/// OpenMPI: `typedef struct ompi_communicator_t *MPI_Comm;`
pub type MPI_Comm = *mut c_void;

pub type Mat = *mut c_void;
pub type Vec = *mut c_void;
pub type KSP = *mut c_void;
pub type PC = *mut c_void;
pub type IS = *mut c_void;
pub type MatNullSpace = *mut c_void;
pub type MatPartitioning = *mut c_void;
pub type PetscObject = *mut c_void;
/// `NULL` selects the global options database.
pub type PetscOptions = *mut c_void;

/// `InsertMode`: `NOT_SET_VALUES, INSERT_VALUES, …`
pub const INSERT_VALUES: c_int = 1;
/// `MatAssemblyType`: `MAT_FLUSH_ASSEMBLY = 1, MAT_FINAL_ASSEMBLY = 0`
pub const MAT_FINAL_ASSEMBLY: c_int = 0;
/// `PetscCopyMode`: `PETSC_COPY_VALUES, PETSC_OWN_POINTER, PETSC_USE_POINTER`
pub const PETSC_COPY_VALUES: c_int = 0;
/// `PCCompositeType`: `ADDITIVE, MULTIPLICATIVE, SYMMETRIC_MULTIPLICATIVE, SPECIAL, SCHUR, GKB`
pub const PC_COMPOSITE_SCHUR: c_int = 4;
/// `PCFieldSplitSchurPreType`: `SELF, SELFP, A11, USER, FULL`
pub const PC_FIELDSPLIT_SCHUR_PRE_SELFP: c_int = 1;
/// `PCFieldSplitSchurPreType::PC_FIELDSPLIT_SCHUR_PRE_USER`
pub const PC_FIELDSPLIT_SCHUR_PRE_USER: c_int = 3;
/// `KSPConvergedReason`: positive converged, negative diverged, 0 iterating.
pub type KSPConvergedReason = c_int;

/// `PetscErrorType` (an enum: `PETSC_ERROR_INITIAL = 0, …`)
pub type PetscErrorType = c_int;
pub type PetscErrorHandler = unsafe extern "C" fn(
    MPI_Comm,
    c_int,
    *const c_char,
    *const c_char,
    PetscErrorCode,
    PetscErrorType,
    *const c_char,
    *mut c_void,
) -> PetscErrorCode;

extern "C" {
    /// Set by `PetscInitialize` (MPI_COMM_WORLD unless changed before it).
    pub static PETSC_COMM_WORLD: MPI_Comm;

    pub fn PetscInitialize(
        argc: *mut c_int,
        args: *mut *mut *mut c_char,
        file: *const c_char,
        help: *const c_char,
    ) -> PetscErrorCode;
    pub fn PetscInitialized(flag: *mut PetscBool) -> PetscErrorCode;
    pub fn PetscFinalize() -> PetscErrorCode;
    pub fn PetscErrorMessage(
        errnum: c_int,
        text: *mut *const c_char,
        specific: *mut *mut c_char,
    ) -> PetscErrorCode;
    pub fn PetscPushErrorHandler(handler: PetscErrorHandler, ctx: *mut c_void) -> PetscErrorCode;
    pub fn PetscReturnErrorHandler(
        comm: MPI_Comm,
        line: c_int,
        func: *const c_char,
        file: *const c_char,
        n: PetscErrorCode,
        p: PetscErrorType,
        mess: *const c_char,
        ctx: *mut c_void,
    ) -> PetscErrorCode;

    pub fn PetscOptionsInsertString(options: PetscOptions, s: *const c_char) -> PetscErrorCode;
    pub fn PetscOptionsPrefixPush(options: PetscOptions, prefix: *const c_char) -> PetscErrorCode;
    pub fn PetscOptionsPrefixPop(options: PetscOptions) -> PetscErrorCode;
    pub fn PetscOptionsGetReal(
        options: PetscOptions,
        pre: *const c_char,
        name: *const c_char,
        value: *mut PetscReal,
        set: *mut PetscBool,
    ) -> PetscErrorCode;

    pub fn PetscObjectCompose(
        obj: PetscObject,
        name: *const c_char,
        ptr: PetscObject,
    ) -> PetscErrorCode;

    pub fn MatCreate(comm: MPI_Comm, a: *mut Mat) -> PetscErrorCode;
    pub fn MatSetSizes(
        a: Mat,
        m: PetscInt,
        n: PetscInt,
        mm: PetscInt,
        nn: PetscInt,
    ) -> PetscErrorCode;
    pub fn MatSetType(a: Mat, t: *const c_char) -> PetscErrorCode;
    pub fn MatSeqAIJSetPreallocationCSR(
        a: Mat,
        i: *const PetscInt,
        j: *const PetscInt,
        v: *const PetscScalar,
    ) -> PetscErrorCode;
    /// The MPI counterpart (`i` over the local rows, `j` global columns);
    /// like the Seq one it is a no-op on a matrix of the other type.
    pub fn MatMPIAIJSetPreallocationCSR(
        a: Mat,
        i: *const PetscInt,
        j: *const PetscInt,
        v: *const PetscScalar,
    ) -> PetscErrorCode;
    pub fn MatSetValues(
        a: Mat,
        m: PetscInt,
        idxm: *const PetscInt,
        n: PetscInt,
        idxn: *const PetscInt,
        v: *const PetscScalar,
        mode: c_int,
    ) -> PetscErrorCode;
    pub fn MatAssemblyBegin(a: Mat, t: c_int) -> PetscErrorCode;
    pub fn MatAssemblyEnd(a: Mat, t: c_int) -> PetscErrorCode;
    pub fn MatDestroy(a: *mut Mat) -> PetscErrorCode;

    pub fn VecCreate(comm: MPI_Comm, v: *mut Vec) -> PetscErrorCode;
    pub fn VecSetSizes(v: Vec, n: PetscInt, nn: PetscInt) -> PetscErrorCode;
    pub fn VecSetType(v: Vec, t: *const c_char) -> PetscErrorCode;
    pub fn VecCreateSeq(comm: MPI_Comm, n: PetscInt, v: *mut Vec) -> PetscErrorCode;
    pub fn VecSetBlockSize(v: Vec, bs: PetscInt) -> PetscErrorCode;
    pub fn VecGetArray(v: Vec, a: *mut *mut PetscScalar) -> PetscErrorCode;
    pub fn VecRestoreArray(v: Vec, a: *mut *mut PetscScalar) -> PetscErrorCode;
    pub fn VecDestroy(v: *mut Vec) -> PetscErrorCode;

    pub fn ISCreateStride(
        comm: MPI_Comm,
        n: PetscInt,
        first: PetscInt,
        step: PetscInt,
        is: *mut IS,
    ) -> PetscErrorCode;
    pub fn ISCreateGeneral(
        comm: MPI_Comm,
        n: PetscInt,
        idx: *const PetscInt,
        mode: c_int,
        is: *mut IS,
    ) -> PetscErrorCode;
    pub fn ISSetBlockSize(is: IS, bs: PetscInt) -> PetscErrorCode;
    pub fn ISGetLocalSize(is: IS, n: *mut PetscInt) -> PetscErrorCode;
    pub fn ISGetIndices(is: IS, idx: *mut *const PetscInt) -> PetscErrorCode;
    pub fn ISRestoreIndices(is: IS, idx: *mut *const PetscInt) -> PetscErrorCode;

    pub fn MatPartitioningCreate(comm: MPI_Comm, part: *mut MatPartitioning) -> PetscErrorCode;
    /// `adj` may be any matrix type; PT-Scotch converts it to MATMPIADJ.
    pub fn MatPartitioningSetAdjacency(part: MatPartitioning, adj: Mat) -> PetscErrorCode;
    pub fn MatPartitioningSetType(part: MatPartitioning, t: *const c_char) -> PetscErrorCode;
    pub fn MatPartitioningSetFromOptions(part: MatPartitioning) -> PetscErrorCode;
    /// `is`: the new part of each local vertex
    pub fn MatPartitioningApply(part: MatPartitioning, is: *mut IS) -> PetscErrorCode;
    pub fn MatPartitioningDestroy(part: *mut MatPartitioning) -> PetscErrorCode;
    pub fn ISDestroy(is: *mut IS) -> PetscErrorCode;

    pub fn MatNullSpaceCreateRigidBody(coords: Vec, sp: *mut MatNullSpace) -> PetscErrorCode;
    pub fn MatNullSpaceDestroy(sp: *mut MatNullSpace) -> PetscErrorCode;

    pub fn KSPCreate(comm: MPI_Comm, ksp: *mut KSP) -> PetscErrorCode;
    pub fn KSPSetOptionsPrefix(ksp: KSP, prefix: *const c_char) -> PetscErrorCode;
    pub fn KSPSetOperators(ksp: KSP, a: Mat, p: Mat) -> PetscErrorCode;
    pub fn KSPGetPC(ksp: KSP, pc: *mut PC) -> PetscErrorCode;
    pub fn KSPSetFromOptions(ksp: KSP) -> PetscErrorCode;
    pub fn KSPSetUp(ksp: KSP) -> PetscErrorCode;
    pub fn KSPSolve(ksp: KSP, b: Vec, x: Vec) -> PetscErrorCode;
    pub fn KSPGetConvergedReason(ksp: KSP, r: *mut KSPConvergedReason) -> PetscErrorCode;
    pub fn KSPGetIterationNumber(ksp: KSP, its: *mut PetscInt) -> PetscErrorCode;
    pub fn KSPDestroy(ksp: *mut KSP) -> PetscErrorCode;
    pub fn KSPGetTolerances(
        ksp: KSP,
        rtol: *mut PetscReal,
        abstol: *mut PetscReal,
        dtol: *mut PetscReal,
        maxits: *mut PetscInt,
    ) -> PetscErrorCode;
    pub fn KSPSetTolerances(
        ksp: KSP,
        rtol: PetscReal,
        abstol: PetscReal,
        dtol: PetscReal,
        maxits: PetscInt,
    ) -> PetscErrorCode;

    pub fn PCSetType(pc: PC, t: *const c_char) -> PetscErrorCode;
    pub fn PCFieldSplitSetIS(pc: PC, name: *const c_char, is: IS) -> PetscErrorCode;
    /// `t`: a `PCCompositeType` (`PC_COMPOSITE_SCHUR` = 4)
    pub fn PCFieldSplitSetType(pc: PC, t: c_int) -> PetscErrorCode;
    /// `type`: a `PCFieldSplitSchurPreType` (`SELF, SELFP, A11, USER, FULL`)
    pub fn PCFieldSplitSetSchurPre(pc: PC, t: c_int, pre: Mat) -> PetscErrorCode;
}
