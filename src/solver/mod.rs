//! Time integration and linear algebra that know no physics.

pub mod esdirk;
pub mod linear;
#[cfg(feature = "petsc")]
pub mod petsc;
pub mod schedule;
pub mod sparse;
pub mod tridiagonal;

pub use esdirk::{integrate, Options, Stats, StepFailure, StepView, StiffProblem};
