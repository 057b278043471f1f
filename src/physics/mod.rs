//! The 3D biphasic problem (MODEL §6): the only module that knows the
//! u–p coupling. `element` is the pure kernel; `problem` assembles it over a
//! mesh with boundary conditions; `postprocess` turns a state into fields.

pub mod element;
pub mod observe;
pub mod postprocess;
pub mod problem;
pub mod rigid;
pub mod stepping;

pub use element::{History, LOCAL_DOFS};
pub use problem::{Problem3d, Setup3d};
