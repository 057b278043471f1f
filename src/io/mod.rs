//! Result files: history.csv and summary.json for every run (`history`),
//! profiles and the helpers (`files`), VTK (`vtk`). Every file is written
//! to a temporary name in the target folder and renamed into place, so a
//! reader never sees half a file.

pub mod claim;
mod files;
pub mod history;
pub mod vtk;

pub use claim::{claim_output, OutputClaim, Outputs};
pub use files::*;
pub use history::{
    status_of, write_failed_summary, write_running_summary, write_summary, Cell, HistoryColumns,
    HistoryStream, Summary, HISTORY_HEADER,
};
