//! Result files: CSV and JSON (`files`), VTK (`vtk`). Every file is written
//! to a temporary name in the target folder and renamed into place, so a
//! reader never sees half a file.

pub mod claim;
mod files;
pub mod vtk;

pub use claim::{claim_output, OutputClaim};
pub use files::*;
