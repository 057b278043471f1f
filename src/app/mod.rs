//! What the commands do, above the solvers and below the CLI's parsing.
//! (The issue-9 redesign moves run, sweep and bench here too; today only
//! `check` lives here.)

pub mod check;
pub mod units;
