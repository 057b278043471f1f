//! Constitutive library: pure point laws, each returning its value together
//! with its derivatives (MODEL §2–§5). Nothing here knows about meshes,
//! elements or time stepping: a law sees one material point — the
//! deformation gradient `F` (or `J` in the 1D reduction), the material
//! pressure gradient `H = Grad p` and the reference position.
//!
//! Units are SI throughout: Pa for stresses and pressures, m⁴/(N·s) for the
//! hydraulic conductivity, m/s for filtration velocities, 1/m for β.

pub mod beta;
pub mod conductivity;
pub mod forchheimer;
pub mod holmes_mow;
pub mod kinematics;
pub mod mixture;

#[cfg(test)]
pub(crate) mod fd;

pub use beta::{BetaLaw, NamedBeta};
pub use conductivity::{Conductivity, K0Profile};
pub use forchheimer::{friction_factor, FlowLaw};
pub use holmes_mow::HolmesMow;
pub use mixture::Mixture;
