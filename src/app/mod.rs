//! What the commands do, above the solvers and below the CLI's parsing:
//! run (1D in `run`, 3D in `run3d`), sweep, bench and check.

pub mod bench;
pub mod check;
pub mod run;
pub mod run3d;
pub mod setup;
pub mod sweep;
pub mod units;
