//! A thin safe layer over `ffi`: one process-wide initialization, every
//! `PetscErrorCode` turned into [`Error::Petsc`], and RAII handles whose
//! `Drop` calls the matching `…Destroy`.
//!
//! DESIGN: PETSc is not thread-safe (one options database, one error
//! stack, reference counts without atomics), while `cargo test` and rayon
//! run code on many threads. Every PETSc call therefore happens while
//! [`lock`] is held; the handles are `!Send` raw pointers and only
//! `PetscKrylov` (which takes the lock in each method and in `Drop`) is
//! declared `Send + Sync`. PETSc is initialized once per process, with its
//! own MPI initialization (MPI_Init as a singleton when not under mpirun),
//! and never finalized: objects may live until exit, and a finalized PETSc
//! cannot be initialized again. `-no_signal_handler` keeps PETSc's handlers
//! off SIGINT/SIGTERM/SIGSEGV: the solver's own SIGINT handling
//! (`signals.rs`) must keep working. PETSc's default error handler prints a
//! traceback to stderr; ours records the first message of the error
//! instead, so it can be returned as a value with the failed call's name.

use super::ffi;
use crate::error::{Error, Result};
use std::cell::RefCell;
use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_int, c_void};
use std::sync::{Mutex, MutexGuard, OnceLock};

static LOCK: Mutex<()> = Mutex::new(());
static INIT: OnceLock<std::result::Result<(), String>> = OnceLock::new();

thread_local! {
    /// The message PETSc gave for the error being unwound (its first frame).
    static MESSAGE: RefCell<String> = const { RefCell::new(String::new()) };
}

/// Holds the process-wide PETSc lock; PETSc is initialized while it is held.
pub struct Guard(#[allow(dead_code)] MutexGuard<'static, ()>);

/// Take the PETSc lock (initializing PETSc on the first call).
pub fn lock() -> Result<Guard> {
    // A panic elsewhere while holding the lock leaves PETSc as it was: go on.
    let g = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    INIT.get_or_init(initialize)
        .clone()
        .map_err(|message| Error::Petsc {
            call: "PetscInitialize".into(),
            code: -1,
            message,
        })?;
    Ok(Guard(g))
}

unsafe extern "C" fn record_error(
    _comm: ffi::MPI_Comm,
    line: c_int,
    func: *const c_char,
    file: *const c_char,
    n: ffi::PetscErrorCode,
    p: ffi::PetscErrorType,
    mess: *const c_char,
    _ctx: *mut c_void,
) -> ffi::PetscErrorCode {
    let text = |s: *const c_char| {
        if s.is_null() {
            String::new()
        } else {
            // SAFETY: PETSc passes NUL-terminated strings that live during the call.
            unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned()
        }
    };
    // p == PETSC_ERROR_INITIAL (0) is where the error was raised; the
    // callers' frames that follow add nothing a user needs.
    if p == 0 {
        let m = format!(
            "{} (in {} at {}:{line})",
            text(mess).trim(),
            text(func),
            text(file)
        );
        MESSAGE.with(|s| *s.borrow_mut() = m);
    }
    n
}

fn initialize() -> std::result::Result<(), String> {
    // argv lives for the whole process: PETSc keeps the pointers (PetscGetArgs).
    // MPI_Init walks argv up to its terminating NULL (C's argv[argc] == NULL).
    let mut args: Vec<*mut c_char> = ["biphasic", "-no_signal_handler"]
        .iter()
        .map(|s| CString::new(*s).expect("no NUL").into_raw())
        .collect();
    let argc: &'static mut c_int = Box::leak(Box::new(args.len() as c_int));
    args.push(std::ptr::null_mut());
    let argv: &'static mut [*mut c_char] = Box::leak(args.into_boxed_slice());
    let argv_ptr: &'static mut *mut *mut c_char = Box::leak(Box::new(argv.as_mut_ptr()));
    // SAFETY: called once (OnceLock) with the lock held; argc/argv are valid
    // for the life of the process.
    let code = unsafe { ffi::PetscInitialize(argc, argv_ptr, std::ptr::null(), std::ptr::null()) };
    if code != 0 {
        return Err(format!("PetscInitialize returned error {code}"));
    }
    // SAFETY: PETSc is initialized; the handler has the declared signature.
    let code = unsafe { ffi::PetscPushErrorHandler(record_error, std::ptr::null_mut()) };
    if code != 0 {
        return Err(format!("PetscPushErrorHandler returned error {code}"));
    }
    Ok(())
}

/// Whether PETSc (and with it MPI) was initialized by this process.
pub fn initialized() -> bool {
    matches!(INIT.get(), Some(Ok(())))
}

/// Turn a PETSc return code into a typed error naming the call.
pub fn check(code: ffi::PetscErrorCode, call: &str) -> Result<()> {
    if code == 0 {
        return Ok(());
    }
    let mut message = MESSAGE.with(|s| std::mem::take(&mut *s.borrow_mut()));
    if message.is_empty() {
        let mut text: *const c_char = std::ptr::null();
        // SAFETY: PetscErrorMessage writes a pointer to a static string.
        unsafe { ffi::PetscErrorMessage(code, &mut text, std::ptr::null_mut()) };
        if !text.is_null() {
            // SAFETY: a static NUL-terminated string.
            message = unsafe { CStr::from_ptr(text) }
                .to_string_lossy()
                .into_owned();
        }
    }
    Err(Error::Petsc {
        call: call.into(),
        code,
        message,
    })
}

/// Call a PETSc function and check its code: `petsc!(MatDestroy(&mut m))`.
macro_rules! petsc {
    ($f:ident ( $($arg:expr),* $(,)? )) => {
        $crate::solver::petsc::wrap::check(
            // SAFETY: the caller holds the PETSc lock and passes valid handles.
            unsafe { $crate::solver::petsc::ffi::$f($($arg),*) },
            stringify!($f),
        )
    };
}
pub(crate) use petsc;

pub fn comm(_: &Guard) -> ffi::MPI_Comm {
    // SAFETY: set by PetscInitialize, which `lock` has run.
    unsafe { ffi::PETSC_COMM_WORLD }
}

pub fn cstring(s: &str) -> Result<CString> {
    CString::new(s).map_err(|_| Error::Petsc {
        call: "CString".into(),
        code: -1,
        message: format!("a NUL byte in {s:?}"),
    })
}

/// Insert options (`-name value …`) under `prefix`, before the object with
/// that prefix reads them in its `…SetFromOptions`.
pub fn insert_options(_: &Guard, prefix: &str, options: &str) -> Result<()> {
    let p = cstring(prefix)?;
    let o = cstring(options)?;
    petsc!(PetscOptionsPrefixPush(std::ptr::null_mut(), p.as_ptr()))?;
    let r = petsc!(PetscOptionsInsertString(std::ptr::null_mut(), o.as_ptr()));
    petsc!(PetscOptionsPrefixPop(std::ptr::null_mut()))?;
    r
}

/// The real option `-<prefix><name>`, if set.
pub fn option_real(_: &Guard, prefix: &str, name: &str) -> Result<Option<f64>> {
    let (p, n) = (cstring(prefix)?, cstring(name)?);
    let (mut v, mut set) = (0.0, ffi::PETSC_FALSE);
    petsc!(PetscOptionsGetReal(
        std::ptr::null_mut(),
        p.as_ptr(),
        n.as_ptr(),
        &mut v,
        &mut set
    ))?;
    Ok((set == ffi::PETSC_TRUE).then_some(v))
}

macro_rules! handle {
    ($name:ident, $ty:ident, $destroy:ident) => {
        /// An owned PETSc object, destroyed on drop (with the lock held by
        /// the owner).
        pub struct $name(pub ffi::$ty);
        impl Drop for $name {
            fn drop(&mut self) {
                if !self.0.is_null() {
                    // Destroy errors cannot be returned from drop; PETSc only
                    // fails here on a corrupted object.
                    // SAFETY: the handle was created by PETSc and is destroyed once.
                    let _ = unsafe { ffi::$destroy(&mut self.0) };
                }
            }
        }
    };
}
handle!(Matrix, Mat, MatDestroy);
handle!(Vector, Vec, VecDestroy);
handle!(IndexSet, IS, ISDestroy);
handle!(NullSpace, MatNullSpace, MatNullSpaceDestroy);
handle!(Krylov, KSP, KSPDestroy);
handle!(Partitioning, MatPartitioning, MatPartitioningDestroy);

impl Matrix {
    /// An AIJ matrix of global size `n × n` from the CSR arrays of this
    /// rank's rows `rows.0 .. rows.1` (copied; global columns, sorted in
    /// each row): sequential with one process, MPI with several.
    pub fn aij(
        g: &Guard,
        n: usize,
        rows: (usize, usize),
        ptr: &[i32],
        col: &[i32],
        val: &[f64],
    ) -> Result<Self> {
        let mut m = Matrix(std::ptr::null_mut());
        let local = (rows.1 - rows.0) as ffi::PetscInt;
        let ty = cstring("aij")?;
        petsc!(MatCreate(comm(g), &mut m.0))?;
        petsc!(MatSetSizes(
            m.0,
            local,
            local,
            n as ffi::PetscInt,
            n as ffi::PetscInt
        ))?;
        petsc!(MatSetType(m.0, ty.as_ptr()))?;
        let (a, b) = (ptr[rows.0] as usize, ptr[rows.1] as usize);
        let local_ptr: Vec<i32> = ptr[rows.0..=rows.1].iter().map(|&p| p - a as i32).collect();
        // Each is a no-op on the other type (PETSc's "try method").
        petsc!(MatSeqAIJSetPreallocationCSR(
            m.0,
            local_ptr.as_ptr(),
            col[a..b].as_ptr(),
            val[a..b].as_ptr()
        ))?;
        petsc!(MatMPIAIJSetPreallocationCSR(
            m.0,
            local_ptr.as_ptr(),
            col[a..b].as_ptr(),
            val[a..b].as_ptr()
        ))?;
        Ok(m)
    }

    /// Overwrite the values of this rank's rows (`rows`) of the pattern it
    /// was created with, row by row.
    pub fn set_values(
        &mut self,
        _: &Guard,
        rows: (usize, usize),
        ptr: &[i32],
        col: &[i32],
        val: &[f64],
    ) -> Result<()> {
        for r in rows.0..rows.1 {
            let (a, b) = (ptr[r] as usize, ptr[r + 1] as usize);
            let row = r as ffi::PetscInt;
            petsc!(MatSetValues(
                self.0,
                1,
                &row,
                (b - a) as ffi::PetscInt,
                col[a..b].as_ptr(),
                val[a..b].as_ptr(),
                ffi::INSERT_VALUES
            ))?;
        }
        petsc!(MatAssemblyBegin(self.0, ffi::MAT_FINAL_ASSEMBLY))?;
        petsc!(MatAssemblyEnd(self.0, ffi::MAT_FINAL_ASSEMBLY))
    }
}

impl Vector {
    /// A vector of global size `global` with `local` entries on this rank
    /// (sequential with one process, MPI with several).
    pub fn new(g: &Guard, local: usize, global: usize) -> Result<Self> {
        let mut v = Vector(std::ptr::null_mut());
        let ty = cstring("standard")?;
        petsc!(VecCreate(comm(g), &mut v.0))?;
        petsc!(VecSetSizes(
            v.0,
            local as ffi::PetscInt,
            global as ffi::PetscInt
        ))?;
        petsc!(VecSetType(v.0, ty.as_ptr()))?;
        Ok(v)
    }

    /// Run `f` on this rank's `n` values (VecGetArray … VecRestoreArray).
    pub fn with_values<R>(
        &mut self,
        _: &Guard,
        f: impl FnOnce(&mut [f64]) -> R,
        n: usize,
    ) -> Result<R> {
        let mut p: *mut f64 = std::ptr::null_mut();
        petsc!(VecGetArray(self.0, &mut p))?;
        // SAFETY: the vector holds n contiguous local values.
        let r = f(unsafe { std::slice::from_raw_parts_mut(p, n) });
        petsc!(VecRestoreArray(self.0, &mut p))?;
        Ok(r)
    }
}

impl IndexSet {
    /// `first, first + 1, …, first + n − 1` with block size `bs`.
    pub fn range(g: &Guard, first: usize, n: usize, bs: usize) -> Result<Self> {
        let mut is = IndexSet(std::ptr::null_mut());
        petsc!(ISCreateStride(
            comm(g),
            n as ffi::PetscInt,
            first as ffi::PetscInt,
            1,
            &mut is.0
        ))?;
        if bs > 1 {
            petsc!(ISSetBlockSize(is.0, bs as ffi::PetscInt))?;
        }
        Ok(is)
    }
}

impl IndexSet {
    /// This rank's indices, copied.
    pub fn local_indices(&self, _: &Guard) -> Result<Vec<i64>> {
        let mut n: ffi::PetscInt = 0;
        petsc!(ISGetLocalSize(self.0, &mut n))?;
        let mut ptr: *const ffi::PetscInt = std::ptr::null();
        petsc!(ISGetIndices(self.0, &mut ptr))?;
        let out = if n > 0 && !ptr.is_null() {
            // SAFETY: PETSc hands out `n` indices, valid until restored.
            unsafe { std::slice::from_raw_parts(ptr, n as usize) }
                .iter()
                .map(|&i| i as i64)
                .collect()
        } else {
            Vec::new()
        };
        petsc!(ISRestoreIndices(self.0, &mut ptr))?;
        Ok(out)
    }
}

impl NullSpace {
    /// The six rigid-body modes of this rank's points `coords` (x, y, z
    /// per point) of `global` coordinates in all, orthonormalized by PETSc.
    pub fn rigid_body(g: &Guard, coords: &[f64], global: usize) -> Result<Self> {
        let mut v = Vector::new(g, coords.len(), global)?;
        petsc!(VecSetBlockSize(v.0, 3))?;
        v.with_values(g, |x| x.copy_from_slice(coords), coords.len())?;
        let mut sp = NullSpace(std::ptr::null_mut());
        petsc!(MatNullSpaceCreateRigidBody(v.0, &mut sp.0))?;
        Ok(sp)
    }
}
