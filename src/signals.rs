//! SIGINT and SIGTERM during a long run: the run finishes the step it is
//! on, writes its files with `status = "interrupted"`, and exits 130 or 143
//! (128 + the signal), instead of dying with half its results unwritten.
//!
//! DESIGN: the handler only stores the signal number in an atomic, the one
//! thing a handler may safely do; the time loop polls [`requested`] between
//! steps. The handlers are installed only while a 3D run is going
//! ([`Guard`]), so Ctrl-C still ends a sweep or a 1D run at once.

use std::sync::atomic::{AtomicI32, Ordering};

static SIGNAL: AtomicI32 = AtomicI32::new(0);

extern "C" fn store(signal: libc::c_int) {
    SIGNAL.store(signal, Ordering::SeqCst);
}

/// The signal that asked the run to stop, if any.
pub fn requested() -> Option<i32> {
    match SIGNAL.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}

/// While alive, SIGINT and SIGTERM are recorded instead of ending the
/// process; dropping it restores the default behaviour.
pub struct Guard;

impl Guard {
    pub fn install() -> Self {
        SIGNAL.store(0, Ordering::SeqCst);
        // SAFETY: `store` is async-signal-safe (one atomic store).
        unsafe {
            libc::signal(libc::SIGINT, store as *const () as libc::sighandler_t);
            libc::signal(libc::SIGTERM, store as *const () as libc::sighandler_t);
        }
        Guard
    }
}

impl Drop for Guard {
    fn drop(&mut self) {
        // SAFETY: restoring the default dispositions.
        unsafe {
            libc::signal(libc::SIGINT, libc::SIG_DFL);
            libc::signal(libc::SIGTERM, libc::SIG_DFL);
        }
        // The run that saw it has recorded it; the next starts clean.
        SIGNAL.store(0, Ordering::SeqCst);
    }
}
