//! Result files: CSV and JSON (`files`), VTK (`vtk`). Every file is written
//! to a temporary name in the target folder and renamed into place, so a
//! reader never sees half a file.

mod files;
pub mod vtk;

pub use files::*;
