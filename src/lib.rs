//! # biphasic
//!
//! Finite-strain biphasic (solid + fluid) tissue mechanics with the
//! Darcy–Forchheimer correction, after A. Grillo, M. Carfagna, S. Federico,
//! "The Darcy-Forchheimer law for modelling fluid flow in biological
//! tissues" (2014). The equations, with their numbers, are in `MODEL.md`;
//! each line that implements one carries its number.
//!
//! Layers: `material` (pure point laws) ← `confined1d` (the 1D column);
//! `case` (plain data from TOML) → `confined1d`; `solver` (time integration,
//! knows no physics); `io` (files), called by `cli` only.

pub mod analytical;
pub mod app;
pub mod bc;
pub mod case;
pub mod cli;
pub mod confined1d;
pub mod error;
pub mod fe;
pub mod io;
pub mod load;
pub mod material;
pub mod mesh;
pub mod parallel;
pub mod physics;
pub mod report;
pub mod signals;
pub mod solver;

pub use error::{Error, Result};
