//! The 1D confined-compression column (MODEL §7.1).
//!
//! With `F = diag(1,1,J(Z,t))` the problem condenses to
//! `∂J/∂t = −∂Q/∂Z`, `Q = −f K_ZZ ∂Psc(J)/∂Z` [53], impermeable bottom
//! [54a] and a drained, loaded top where `Psc(J(L,t)) = T̄(t)` [54b]. The top
//! node is therefore not an unknown: its J solves a scalar equation at each
//! time ("Newton on the top node", as the paper does), and the unknowns are
//! `J_0 … J_{N−1}`.
//!
//! Under displacement control (`[load] kind = "displacement"`, a platen
//! that prescribes the top's displacement u_top(t)) the traction is the
//! result instead: the top node is an unknown whose half-cell receives the
//! outflow the platen prescribes, `Q_Z(L) = −u̇_top`, and the reaction is
//! `T = Psc(J(L))` (see `ColumnModel::unknowns`).
//!
//! Both spatial schemes are written as fluxes on "faces" between two
//! neighbouring nodes, evaluated by one function that also gives the exact
//! tridiagonal Jacobian:
//! - `conservative` (default): vertex-centred finite volumes, the flux at
//!   the midpoint of each cell with `J` averaged there; second order on
//!   uniform and smoothly graded grids, and discretely mass-conservative,
//!   so `d(top_displacement)/dt = −top_outflow` holds to integration accuracy.
//! - `paper`: the scheme [57]–[59], `D_j = f_j k0_j/J_j` at node j with f_j
//!   from the backward difference, a ghost node mirroring J at the bottom,
//!   uniform nodes; first order.
//!
//! The outflow `top_outflow` is the discrete flux balance of the top
//! half-cell (conservative) or [46] at the top node (paper), from the state
//! at that instant; the integrator's error test on both strain and pore
//! pressure (see `ColumnOde::error_weights`) keeps that state, and so the
//! flux, converged at every output time.

mod column;
pub mod compare;
mod grid;
mod run;

pub use column::{ColumnModel, Snapshot};
pub use compare::{history_errors, profile_errors, HistoryErrors};
pub use grid::{default_grading, front_cells, graded_nodes};
pub use run::{
    run, run_observed, steady_j, GridReport, HistoryRow, Profile, Rows, Run, Scheme, Setup,
    FRONT_CELLS_MIN, MEMORY_MAX,
};
