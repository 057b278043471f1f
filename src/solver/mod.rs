//! Time integration, Newton and linear algebra that know no physics.

pub mod bdf2;
pub mod esdirk;
pub mod linear;
pub mod newton;
pub mod ordering;
#[cfg(feature = "petsc")]
pub mod petsc;
pub mod schedule;
pub mod sparse;
pub mod stepper;
pub mod tridiagonal;

pub use esdirk::{integrate, Options, Stats, StepFailure, StepView, StiffProblem};
