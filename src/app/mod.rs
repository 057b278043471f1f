//! What the commands do, above the solvers and below the CLI's parsing:
//! run (1D in `run`, 3D in `run3d`), sweep, bench, check, and the
//! informational `laws` and `mesh-info` (`info`).

pub mod bench;
pub mod check;
pub mod info;
pub mod run;
pub mod run3d;
pub mod setup;
pub mod sweep;
pub mod units;
