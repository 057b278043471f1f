//! The semi-discrete column: right-hand side, Jacobian and reported values.
#![allow(non_snake_case)]

use super::run::{HistoryRow, Scheme};
use crate::load::TopLoad;
use crate::material::mixture::K0Point;
use crate::material::Mixture;
use crate::solver::tridiagonal::{ShiftedLu, Tridiagonal};
use crate::solver::{Options, StepFailure, StiffProblem};
use nalgebra::Vector3;

/// A flux between nodes `l` and `r`: `Q(J*, H)` with `J* = wl J_l + wr J_r`,
/// `H = (P_r − P_l)/d`; it leaves node `l` with weight `cl` and enters node
/// `r` with weight `cr` (1/control volume).
#[derive(Clone, Debug)]
struct Face {
    l: usize,
    r: usize,
    wl: f64,
    wr: f64,
    inv_d: f64,
    k0R: K0Point,
    cl: f64,
    cr: f64,
    /// quadrature weight (m) of this flux point in `∫ dZ`, for the means
    weight: f64,
}

/// Everything about the column that does not change during a run.
#[derive(Clone, Debug)]
pub struct ColumnModel {
    pub mixture: Mixture,
    /// what the drained top prescribes: a traction, or the platen's
    /// displacement (see [`ColumnModel::unknowns`])
    pub top: TopLoad,
    pub scheme: Scheme,
    /// node coordinates Z_0 = 0 … Z_N = L (m)
    pub z: Vec<f64>,
    k0R_node: Vec<K0Point>,
    faces: Vec<Face>,
    /// conservative scheme: control volume of the top node
    top_volume: f64,
    /// conservative scheme: the control volume of every node (m)
    volumes: Vec<f64>,
    /// the last `(t, J_top(t))` (see [`ColumnModel::top_j`])
    top_cache: std::cell::Cell<Option<(f64, f64)>>,
    /// `(∫f dZ, ∫β dZ)/L` over the flux points of the last right-hand side
    /// (see [`ColumnModel::history_row`])
    sweep_means: std::cell::Cell<(f64, f64)>,
}

/// Quantities reported at one instant (MODEL §7.2), on the N+1 nodes.
#[derive(Clone, Debug, Default)]
pub struct Snapshot {
    pub t: f64,
    /// nominal traction on the top (Pa): the applied T̄, or under
    /// displacement control the platen's reaction Psc(J(L))
    pub load: f64,
    pub J: Vec<f64>,
    /// Psc_zZ (Pa)
    pub psc: Vec<f64>,
    /// pore pressure p = Psc − T̄ [56b] (Pa)
    pub p: Vec<f64>,
    /// current position ζ = ∫ J dZ [56a] (m)
    pub zeta: Vec<f64>,
    /// filtration velocity Q_Z [46] (m/s)
    pub Q: Vec<f64>,
    pub f: Vec<f64>,
    /// β (1/m); empty for Darcy
    pub beta: Vec<f64>,
    /// u_Z(L) = ζ(L) − L (m)
    pub top_displacement: f64,
    /// Q_Z(L), positive out of the sample (m/s): the column's volume
    /// balance at the state (see `ColumnModel::outflow`).
    pub top_outflow: f64,
}

impl ColumnModel {
    /// The column on the nodes `z`. Displacement control needs the
    /// conservative scheme (the case validation refuses the paper's).
    pub fn new(mixture: Mixture, top: TopLoad, scheme: Scheme, z: Vec<f64>) -> Self {
        debug_assert!(
            scheme == Scheme::Conservative || matches!(top, TopLoad::Traction(_)),
            "displacement control is written for the conservative scheme"
        );
        let n = z.len() - 1;
        let h: Vec<f64> = z.windows(2).map(|w| w[1] - w[0]).collect();
        let at =
            |zz: f64| mixture.k0_point(mixture.conductivity.k0R.at(&Vector3::new(0.0, 0.0, zz)));
        let k0R_node: Vec<K0Point> = z.iter().map(|&zz| at(zz)).collect();
        let mut weights = vec![0.0; n + 1];
        for e in 0..n {
            weights[e] += 0.5 * h[e];
            weights[e + 1] += 0.5 * h[e];
        }
        let mut faces = Vec::new();
        let top_volume;
        match scheme {
            Scheme::Conservative => {
                for e in 0..n {
                    faces.push(Face {
                        l: e,
                        r: e + 1,
                        wl: 0.5,
                        wr: 0.5,
                        inv_d: 1.0 / h[e],
                        k0R: at(0.5 * (z[e] + z[e + 1])),
                        cl: 1.0 / weights[e],
                        cr: 1.0 / weights[e + 1],
                        weight: h[e],
                    });
                }
                top_volume = weights[n];
            }
            Scheme::Paper => {
                let d = h[0]; // uniform, checked by the case validation
                              // Ghost face at the bottom: the mirror node J_{−1} = J_1 [59]
                              // gives Φ_0 = Q(J_0, (P_0 − P_1)/Δ), entering node 0 only.
                faces.push(Face {
                    l: 1,
                    r: 0,
                    wl: 0.0,
                    wr: 1.0,
                    inv_d: 1.0 / d,
                    k0R: k0R_node[0],
                    cl: 0.0,
                    cr: 1.0 / d,
                    weight: weights[0],
                });
                for j in 1..=n {
                    // Φ_j = Q(J_j, (P_j − P_{j−1})/Δ): coefficient at the upper node [57].
                    faces.push(Face {
                        l: j - 1,
                        r: j,
                        wl: 0.0,
                        wr: 1.0,
                        inv_d: 1.0 / d,
                        k0R: k0R_node[j],
                        cl: 1.0 / d,
                        cr: 1.0 / d,
                        weight: weights[j],
                    });
                }
                top_volume = 0.0;
            }
        }
        Self {
            mixture,
            top,
            scheme,
            z,
            k0R_node,
            faces,
            top_volume,
            volumes: if scheme == Scheme::Conservative {
                weights
            } else {
                Vec::new()
            },
            top_cache: std::cell::Cell::new(None),
            sweep_means: std::cell::Cell::new((1.0, 0.0)),
        }
    }

    /// Number of unknowns: every node but the top one under a traction,
    /// whose J is then fixed by [54b]; every node under displacement control.
    ///
    /// DESIGN: displacement control is the traction's dual, imposed exactly
    /// by a reformulation rather than a penalty or a multiplier. With both
    /// constituents incompressible and the column confined, the top
    /// displacement is the strain's integral, `u_top = ∫₀^L (J − 1) dZ`
    /// [56a], so `u̇_top = ∫ J̇ dZ = −Q_Z(L)` [53], [54a]: prescribing
    /// `u_top(t)` is prescribing the outflow `Q_Z(L) = −u̇_top(t)`. The top
    /// node becomes an unknown whose half-cell receives that flux, and the
    /// traction, the multiplier of the constraint, follows from the drained
    /// top (p(L) = 0 in [56b]): `T(t) = Psc(J(L, t))`. The constraint
    /// itself is a linear invariant of the semi-discrete system (the
    /// control volumes V_j weight the trapezoid rule, and Σ V_j J̇_j =
    /// u̇_top exactly), which Runge–Kutta methods keep exactly, and so does
    /// simplified Newton, since Vᵀ ∂f/∂y = 0 makes Vᵀ(I − hγ ∂f/∂y)⁻¹ = Vᵀ:
    /// `top_displacement` equals u_top(t) to rounding at every step. The
    /// flux jumps where u_top(t) has a kink, and the step leaving a kink
    /// starts from f(t⁺, y) (`rhs_after`): the integrator's left limit
    /// carried the ramp's rate into the hold, 5e-7 of the displacement.
    pub fn unknowns(&self) -> usize {
        match self.top {
            TopLoad::Traction(_) => self.z.len() - 1,
            TopLoad::Displacement(_) => self.z.len(),
        }
    }

    /// The index N of the top node.
    fn top_node(&self) -> usize {
        self.z.len() - 1
    }

    pub fn length(&self) -> f64 {
        self.z[self.z.len() - 1]
    }

    /// J at the drained top: the root of `Psc(J) = T̄(t)` [54b]. Every
    /// Newton iteration of a stage, and the snapshot after the step, ask
    /// for the same t, and each answer is a scalar Newton solve: the last
    /// one is kept.
    pub fn top_j(&self, t: f64) -> Result<f64, StepFailure> {
        if let Some((tt, j)) = self.top_cache.get() {
            if tt == t {
                return Ok(j);
            }
        }
        let j = self.solve_top_j(t)?;
        self.top_cache.set(Some((t, j)));
        Ok(j)
    }

    fn solve_top_j(&self, t: f64) -> Result<f64, StepFailure> {
        let target = self.top.curve().traction(t);
        let solid = &self.mixture.solid;
        let phi = self.phi_sR();
        let g = |J: f64| solid.uniaxial_stress(J).0 - target;
        // Bracket: Psc is increasing in J and → −∞ as J → 0.
        let mut lo = phi;
        if g(lo) >= 0.0 {
            return Err(StepFailure::Compaction {
                location: format!("the loaded top (T = {target:.4e} Pa needs J below phi_sR)"),
                j: phi,
                phi_sr: phi,
            });
        }
        let mut hi = 1.0;
        while g(hi) < 0.0 {
            hi *= 2.0;
            if hi > 1e6 {
                return Err(StepFailure::Numerical(format!(
                    "no J satisfies Psc(J) = {target:.4e} Pa"
                )));
            }
        }
        // Safeguarded Newton: a bisection step whenever Newton leaves the bracket.
        let mut J = if target == 0.0 { 1.0 } else { 0.5 * (lo + hi) };
        for _ in 0..100 {
            let (p, dp) = solid.uniaxial_stress(J);
            let r = p - target;
            if r == 0.0 {
                return Ok(J);
            }
            if r < 0.0 {
                lo = J;
            } else {
                hi = J;
            }
            let mut next = J - r / dp;
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            if (next - J).abs() <= 1e-15 * J {
                return Ok(next);
            }
            J = next;
        }
        Ok(J)
    }

    fn phi_sR(&self) -> f64 {
        self.mixture.phi_sR
    }

    /// J on all nodes from the unknowns `y = J − 1` at time `t`: under a
    /// traction the top value is [`ColumnModel::top_j`], under displacement
    /// control it is an unknown.
    fn column_j(&self, t: f64, y: &[f64], out: &mut Vec<f64>) -> Result<(), StepFailure> {
        let top = match self.top {
            TopLoad::Traction(_) => Some(self.top_j(t)?),
            TopLoad::Displacement(_) => None,
        };
        self.full(y, top, out)
    }

    /// The top's displacement rate `u̇_top` (m/s) on the interval that ends
    /// at `t` (`after`: that starts at `t`); 0 under a traction.
    fn top_rate(&self, t: f64, after: bool) -> f64 {
        match &self.top {
            TopLoad::Traction(_) => 0.0,
            TopLoad::Displacement(u) if after => u.rate_after(t),
            TopLoad::Displacement(u) => u.rate_before(t),
        }
    }

    /// Under displacement control, the prescribed flux into the top
    /// half-cell: `V_N J̇_N = Q_{N−½} − Q_Z(L)` with `Q_Z(L) = −u̇_top`,
    /// the rate of the interval ending at `t` (`after`: starting there).
    fn add_top_influx(&self, t: f64, after: bool, dy: &mut [f64]) {
        if let TopLoad::Displacement(_) = self.top {
            dy[self.top_node()] += self.top_rate(t, after) / self.top_volume;
        }
    }

    /// J on all nodes from the unknowns `y = J − 1` and, under a traction,
    /// the top value.
    ///
    /// DESIGN: the unknowns are the volumetric strain ε = J − 1, not J, so
    /// that the integrator's relative tolerance applies to the deformation.
    /// With J itself (≈ 1 everywhere) `rtol` acts as an absolute tolerance
    /// on J, which at k0R = 1e-15 (|J − 1| ≲ 1e-3) let 1% errors into ⟨f⟩.
    fn full(&self, y: &[f64], j_top: Option<f64>, out: &mut Vec<f64>) -> Result<(), StepFailure> {
        out.clear();
        out.extend(y.iter().map(|e| 1.0 + e));
        out.extend(j_top);
        let phi = self.phi_sR();
        for (j, &v) in out.iter().enumerate() {
            if !v.is_finite() {
                return Err(StepFailure::Numerical(format!(
                    "J is not finite at node {j}"
                )));
            }
            if v <= phi {
                return Err(StepFailure::Compaction {
                    location: format!("node {j} (Z = {:.4e} m)", self.z[j]),
                    j: v,
                    phi_sr: phi,
                });
            }
        }
        Ok(())
    }

    /// `dy = f(t, y)` and, when asked, its tridiagonal Jacobian: one pass
    /// over the faces serves both.
    fn assemble(
        &self,
        J: &[f64],
        P: &mut Vec<f64>,
        dP: &mut Vec<f64>,
        dy: &mut [f64],
        mut jac: Option<&mut Tridiagonal>,
    ) {
        let n = self.unknowns();
        self.nodal_stress(J, P, dP); // [45]
        dy.iter_mut().for_each(|x| *x = 0.0);
        if let Some(m) = jac.as_deref_mut() {
            m.fill_zero();
        }
        let (mut sum_f, mut sum_beta) = (0.0, 0.0);
        for face in &self.faces {
            let (l, r) = (face.l, face.r);
            let Js = face.wl * J[l] + face.wr * J[r];
            let H = (P[r] - P[l]) * face.inv_d;
            let q = if jac.is_some() {
                self.mixture.flux_uniaxial(Js, H, face.k0R)
            } else {
                self.mixture.flux_uniaxial_value(Js, H, face.k0R)
            };
            sum_f += face.weight * q.f;
            sum_beta += face.weight * q.beta.unwrap_or(0.0);
            // J̇_l −= cl Q, J̇_r += cr Q  ([58]: J̇ = −∂Q/∂Z in divergence form)
            if l < n {
                dy[l] -= face.cl * q.Q;
            }
            if r < n {
                dy[r] += face.cr * q.Q;
            }
            if let Some(m) = jac.as_deref_mut() {
                let dl = q.dQ_dJ * face.wl - q.dQ_dH * dP[l] * face.inv_d;
                let dr = q.dQ_dJ * face.wr + q.dQ_dH * dP[r] * face.inv_d;
                if r == l + 1 && r < n {
                    // An interior face of the conservative scheme, written
                    // straight into the band (every right-hand side does this).
                    m.diag[l] -= face.cl * dl;
                    m.upper[l] -= face.cl * dr;
                    m.lower[r] += face.cr * dl;
                    m.diag[r] += face.cr * dr;
                    continue;
                }
                for (row, sign, c) in [(l, -1.0, face.cl), (r, 1.0, face.cr)] {
                    if row < n && c != 0.0 {
                        if l < n {
                            m.add(row, l, sign * c * dl);
                        }
                        if r < n {
                            m.add(row, r, sign * c * dr);
                        }
                    }
                }
            }
        }
        let length = self.length();
        self.sweep_means.set((sum_f / length, sum_beta / length));
    }

    /// Nodal `∂Psc/∂Z` for the profiles: zero at the impermeable bottom
    /// [54a], elsewhere the fourth-order difference over the five nearest
    /// nodes (one-sided near the top).
    ///
    /// DESIGN: the state itself is accurate far beyond the profiles' needs
    /// (Psc within 1e-8 of a converged run inside the consolidation front),
    /// but the three-point difference used before put the gradient 3% off
    /// there, in 10 µm cells across a ~30 µm front: Q and f of
    /// Coles–Hartman at k0R = 1e-15 were 5.4e-3 off at 10 s. Only the
    /// profiles use this; the scheme's own fluxes are its face differences.
    fn nodal_gradient(&self, P: &[f64]) -> Vec<f64> {
        let z = &self.z;
        let n = z.len() - 1;
        let mut g = vec![0.0; n + 1];
        let width = 5.min(n + 1);
        for j in 1..=n {
            let first = j.saturating_sub(width / 2).min(n + 1 - width);
            let stencil = &z[first..first + width];
            let w = super::grid::derivative_weights(stencil, z[j]);
            g[j] = w
                .iter()
                .zip(&P[first..first + width])
                .map(|(a, b)| a * b)
                .sum();
        }
        g
    }

    /// `Psc` and `dPsc/dJ` [45] at the nodes whose strains ε = J − 1 are `eps`.
    fn nodal_stress_eps(&self, eps: &[f64], P: &mut Vec<f64>, dP: &mut Vec<f64>) {
        self.stresses(eps.iter().map(|e| 1.0 + e), eps.len(), P, dP)
    }

    /// `Psc` and `dPsc/dJ` at every node [45].
    fn nodal_stress(&self, J: &[f64], P: &mut Vec<f64>, dP: &mut Vec<f64>) {
        self.stresses(J.iter().copied(), J.len(), P, dP)
    }

    fn stresses(
        &self,
        J: impl Iterator<Item = f64>,
        len: usize,
        P: &mut Vec<f64>,
        dP: &mut Vec<f64>,
    ) {
        // Written in place: pushing cost 4% of a run in bounds and growth checks.
        P.resize(len, 0.0);
        dP.resize(len, 0.0);
        for ((v, p), d) in J.zip(P.iter_mut()).zip(dP.iter_mut()) {
            (*p, *d) = self.mixture.solid.uniaxial_stress(v);
        }
    }

    /// The flux out of the drained top (m/s, positive out) with the
    /// stresses at the top two nodes.
    fn outflow(&self, t: f64, j_top: f64, P: [f64; 2], dP_top: f64, rate: &[f64]) -> f64 {
        let load = match &self.top {
            // Prescribed: Q_Z(L) = −u̇_top (see `unknowns`).
            TopLoad::Displacement(_) => return -self.top_rate(t, false),
            TopLoad::Traction(load) => load,
        };
        match self.scheme {
            // The column's volume balance: with the bottom impermeable,
            // Q_Z(L) = −u̇_top = −Σ V_j J̇_j over the control volumes, J̇ of
            // the unknowns being the integrator's own derivative of the new
            // state and J̇_N following from dT̄/dt = Psc'(J_N) J̇_N.
            //
            // DESIGN: this equals the top half-cell's balance
            // Q_{N−½} − V_N J̇_N of the semi-discrete scheme, which was used
            // before, but it stays well conditioned when the column drains
            // as fast as it is loaded (k0R ≳ 1e-9). There Q_{N−½} is a huge
            // k times a pressure drop over the top cell that the state
            // carries to a few digits at best: at k0R = 1e-7 two refined runs
            // disagreed 23-fold in their outflow.
            Scheme::Conservative => {
                let interior: f64 = self.volumes.iter().zip(rate).map(|(v, r)| v * r).sum();
                -interior - self.top_volume * load.rate_before(t) / dP_top
            }
            // [46] with the backward difference at the top node.
            Scheme::Paper => {
                let face = self.faces.last().expect("at least one face");
                let H = (P[1] - P[0]) * face.inv_d;
                self.mixture.flux_uniaxial(j_top, H, face.k0R).Q
            }
        }
    }

    /// The history row at `(t, y)`, in O(N) arithmetic and three stress
    /// evaluations.
    ///
    /// DESIGN: the instantaneous means ⟨f⟩(t), ⟨β⟩(t) are the quadrature of
    /// f and β over the scheme's own flux points, as the last right-hand
    /// side left them. The integrator calls this right after a step, whose
    /// last evaluation was at the final stage's last Newton iterate, within
    /// the Newton tolerance of `y`. A fresh evaluation of every node's flux
    /// for each row was 14% of the paper's 20-run study.
    pub fn history_row(&self, t: f64, y: &[f64], rate: &[f64]) -> Result<HistoryRow, StepFailure> {
        let n = self.top_node();
        let j_top = match self.top {
            TopLoad::Traction(_) => self.top_j(t)?,
            TopLoad::Displacement(_) => 1.0 + y[n],
        };
        let j_at = |j: usize| if j < n { 1.0 + y[j] } else { j_top };
        let phi = self.phi_sR();
        let mut zeta = 0.0;
        for j in 0..=n {
            let v = j_at(j);
            if !v.is_finite() || v <= phi {
                // The full check names the node and the cause.
                let mut J = Vec::new();
                self.column_j(t, y, &mut J)?;
            }
            if j > 0 {
                zeta += 0.5 * (v + j_at(j - 1)) * (self.z[j] - self.z[j - 1]);
            }
        }
        let solid = &self.mixture.solid;
        let j_bottom = j_at(0);
        let psc_bottom = solid.uniaxial_stress(j_bottom).0;
        let below = j_at(n - 1);
        let (p_below, _) = solid.uniaxial_stress(below);
        let (p_top, dp_top) = solid.uniaxial_stress(j_top);
        let load = self.top_traction(t, p_top);
        let (mean_f, mean_beta) = self.sweep_means.get();
        Ok(HistoryRow {
            t,
            load,
            top_displacement: zeta - self.length(),
            top_outflow: self.outflow(t, j_top, [p_below, p_top], dp_top, rate),
            psc_bottom,
            j_bottom,
            p_bottom: psc_bottom - load,
            mean_f,
            mean_beta: match self.mixture.flow {
                crate::material::FlowLaw::Darcy => None,
                crate::material::FlowLaw::Forchheimer { .. } => Some(mean_beta),
            },
        })
    }

    /// The nominal traction on the top (Pa) when the top's Psc is
    /// `psc_top`: the applied T̄(t), or the platen's reaction, which the
    /// drained top (p = Psc − T = 0 there [56b]) makes Psc itself.
    fn top_traction(&self, t: f64, psc_top: f64) -> f64 {
        match &self.top {
            TopLoad::Traction(load) => load.traction(t),
            TopLoad::Displacement(_) => psc_top,
        }
    }

    /// How many top cells deep the drained top's boundary layer reaches
    /// at `(t, y)` ([`front_cells`](super::grid::front_cells)); infinite
    /// under displacement control.
    ///
    /// DESIGN: a traction fixes J at the drained top, and a change of it
    /// starts a layer there. A platen prescribes the outflow instead, and
    /// its top node is an unknown: when the platen stops, the top cell's
    /// gradient vanishes with the flow, and the measure reported one cell
    /// on any grid (3 pm after three refinements, where a 160-point table
    /// drive that ran before then failed), while the reaction was within
    /// 8e-4 of the converged column on the default grid.
    pub fn front_cells(&self, t: f64, y: &[f64]) -> Result<f64, StepFailure> {
        if let TopLoad::Displacement(_) = self.top {
            return Ok(f64::INFINITY);
        }
        let n = self.top_node();
        let j_top = self.top_j(t)?;
        Ok(super::grid::front_cells(&self.z, |j| {
            if j < n {
                1.0 + y[j]
            } else {
                j_top
            }
        }))
    }

    /// Every reported quantity at `(t, y)`.
    pub fn snapshot(&self, t: f64, y: &[f64], rate: &[f64]) -> Result<Snapshot, StepFailure> {
        let mut J = Vec::new();
        self.column_j(t, y, &mut J)?;
        let n = self.top_node();
        let (mut P, mut dP) = (Vec::new(), Vec::new());
        self.nodal_stress(&J, &mut P, &mut dP);
        let load = self.top_traction(t, P[n]);
        let grad = self.nodal_gradient(&P);
        let m = &self.mixture;
        let mut Q = Vec::with_capacity(n + 1);
        let mut f = Vec::with_capacity(n + 1);
        let mut beta = Vec::new();
        for j in 0..=n {
            let q = m.flux_uniaxial(J[j], grad[j], self.k0R_node[j]);
            Q.push(q.Q);
            f.push(q.f);
            if let Some(b) = q.beta {
                beta.push(b);
            }
        }
        let mut zeta = vec![0.0; n + 1];
        for j in 1..=n {
            zeta[j] = zeta[j - 1] + 0.5 * (J[j] + J[j - 1]) * (self.z[j] - self.z[j - 1]);
        }
        let top_outflow = self.outflow(t, J[n], [P[n - 1], P[n]], dP[n], rate);
        let length = self.length();
        Ok(Snapshot {
            t,
            load,
            top_displacement: zeta[n] - length,
            top_outflow,
            p: P.iter().map(|v| v - load).collect(),
            psc: P,
            J,
            zeta,
            Q,
            f,
            beta,
        })
    }
}

/// How far (in strain, at every node) the last right-hand side's state may
/// be from the state a Newton matrix is asked for, for its Jacobian to be
/// used. A converged stage is within ~1e-8 of the step's end; a rejected
/// step's stages are far more than this from its start.
const JACOBIAN_REUSE: f64 = 1e-5;

/// The column as a stiff ODE system, with its scratch space.
pub(crate) struct ColumnOde<'a> {
    pub model: &'a ColumnModel,
    J: Vec<f64>,
    P: Vec<f64>,
    dP: Vec<f64>,
    jac: Tridiagonal,
    /// `(t, y)` of the last right-hand side, at which `jac` was assembled
    jac_at: Option<(f64, Vec<f64>)>,
    lu: ShiftedLu,
    scratch: Vec<f64>,
    /// The largest |p| (Pa) of the column at an accepted state, and at the
    /// state last given to `error_weights`.
    peak_p: f64,
    trial_p_max: f64,
    peak_q: f64,
    trial_q_max: f64,
    /// the largest drained strain of the load so far (see `strain_atol`)
    peak_strain: f64,
}

impl<'a> ColumnOde<'a> {
    pub fn new(model: &'a ColumnModel) -> Self {
        let n = model.unknowns();
        Self {
            model,
            J: Vec::with_capacity(n + 1),
            P: Vec::with_capacity(n + 1),
            dP: Vec::with_capacity(n + 1),
            jac: Tridiagonal::zeros(n),
            jac_at: None,
            lu: ShiftedLu::default(),
            scratch: vec![0.0; n],
            peak_p: 0.0,
            trial_p_max: 0.0,
            peak_q: 0.0,
            trial_q_max: 0.0,
            peak_strain: 0.0,
        }
    }

    /// The strain tolerance `atol`, or 10 rtol of the largest drained
    /// strain the load has asked for so far if that is smaller.
    ///
    /// DESIGN: early in a ramp the whole response is far below `atol`: at
    /// t = 1e-4 s the paper's column (1 Pa of the load) strains its top
    /// micrometres by ~2.5e-6, so an atol of 1e-8 is 0.4% of it, and the
    /// first step (1e-4 s) was accepted at once with u_top 1.2% and the
    /// outflow 3.3% off a converged run, at any rtol. The drained strain
    /// of the load is the scale of the response, and its running peak
    /// (not the current value, so an unloading ends relative to what was
    /// reached) keeps atol meaningful; once it exceeds atol/rtol (here
    /// after ~0.04 s) nothing changes. The floor keeps a weight > 0 before
    /// any load.
    fn strain_atol(&mut self, t: f64, o: &Options) -> f64 {
        let drained = match &self.model.top {
            TopLoad::Traction(_) => self.model.top_j(t).map_or(0.0, |j| (1.0 - j).abs()),
            TopLoad::Displacement(u) => (u.traction(t) / self.model.length()).abs(),
        };
        self.peak_strain = self.peak_strain.max(drained);
        o.atol
            .min(RESPONSE_RTOL * o.rtol * self.peak_strain)
            .max(ATOL_FLOOR * o.atol)
    }
}

impl StiffProblem for ColumnOde<'_> {
    fn dim(&self) -> usize {
        self.model.unknowns()
    }

    /// DESIGN: the last stage's right-hand sides assemble the Jacobian too
    /// (its derivatives come out of the same flux evaluations; the inner
    /// stages' iterates skip it, see `rhs_inner`), and `prepare` factors that Jacobian when the last
    /// right-hand side was at the same time and within [`JACOBIAN_REUSE`] of
    /// `y`. After an accepted step that is the last stage's last Newton
    /// iterate, within a hundredth of the error tolerance of the new state:
    /// a fresh sweep of the column there was 14% of a run.
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), StepFailure> {
        self.rhs_at(t, false, y, dy)
    }

    /// The inner stages' iterates: no Jacobian (the one kept, and where it
    /// was taken, stay as they were).
    fn rhs_inner(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), StepFailure> {
        self.model.column_j(t, y, &mut self.J)?;
        self.model
            .assemble(&self.J, &mut self.P, &mut self.dP, dy, None);
        self.model.add_top_influx(t, false, dy);
        Ok(())
    }

    /// Under displacement control the top's influx jumps where the
    /// curve's rate does: the step leaving a kink starts from f(t⁺, y).
    fn rhs_after(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<bool, StepFailure> {
        match self.model.top {
            TopLoad::Traction(_) => Ok(false),
            TopLoad::Displacement(_) => self.rhs_at(t, true, y, dy).map(|()| true),
        }
    }

    fn prepare(&mut self, t: f64, y: &[f64], c: f64) -> Result<(), StepFailure> {
        let current = self.jac_at.as_ref().is_some_and(|(tt, at)| {
            *tt == t
                && at
                    .iter()
                    .zip(y)
                    .all(|(a, b)| (a - b).abs() <= JACOBIAN_REUSE)
        });
        if !current {
            self.model.column_j(t, y, &mut self.J)?;
            self.model.assemble(
                &self.J,
                &mut self.P,
                &mut self.dP,
                &mut self.scratch,
                Some(&mut self.jac),
            );
            self.jac_at = None;
        }
        self.lu
            .factor(&self.jac, c)
            .map_err(|row| StepFailure::Numerical(format!("singular Newton matrix at row {row}")))
    }

    fn solve(&self, b: &mut [f64]) {
        self.lu.solve(b)
    }

    /// DESIGN: the error is measured both on the strain ε = J − 1 and on
    /// the pore pressure p = Psc(J) − T̄ [56b], and each node takes the
    /// stricter of the two weights (like the 3D solver's separate u and p
    /// norms). The strain test alone allows an error of rtol·|ε| ≈ 2e-4 in
    /// J per step however close the column is to its drained state, while
    /// what users read late in a run (p, the outflow) is the *departure*
    /// from that state: at γ = 2 kg, p_bottom(100 s) came out −13 kPa
    /// against a converged +87 Pa. The pressure test asks for rtol relative
    /// to the largest pore pressure in the column now, floored at 1% of the
    /// largest seen so far in the run. The floor follows the run, not the
    /// load: at k0R = 1e-8 the column drains as fast as it is loaded and p
    /// never exceeds 1e-4 of the load, and a floor of 1% of the load let
    /// the outflow (carried by those small gradients) turn into noise of
    /// twice its size and both signs.
    fn accept(&mut self) {
        self.peak_p = self.peak_p.max(self.trial_p_max);
        self.peak_q = self.peak_q.max(self.trial_q_max);
    }

    fn error_weights(&mut self, t: f64, y0: &[f64], y1: &[f64], o: &Options, w: &mut [f64]) {
        let solid = &self.model.mixture.solid;
        // Psc and its slope as the last evaluation left them: the integrator
        // asks for weights right after `prepare` at y0 = y1, or after the
        // last stage's Newton iterations, whose last iterate is within the
        // Newton tolerance of y1. Weights need no more than that, and
        // evaluating the stresses afresh cost 3% of a run.
        if self.P.len() != self.model.z.len() {
            self.model.nodal_stress_eps(y1, &mut self.P, &mut self.dP);
        }
        // Under displacement control the top's J is an unknown, and its
        // weight below holds the reaction T = Psc(J_N) to the pressure's
        // tolerance (an error in T shifts every p = Psc − T).
        let load = self.model.top_traction(t, self.P[self.P.len() - 1]);
        let p_now = self.P[..y1.len()]
            .iter()
            .fold(0.0f64, |m, &p| m.max((p - load).abs()));
        self.trial_p_max = p_now;
        let atol = self.strain_atol(t, o);
        let p_weight = atol * solid.hm() + o.rtol * p_now.max(0.01 * self.peak_p);
        for (i, w) in w.iter_mut().enumerate() {
            let strain = atol + o.rtol * y0[i].abs().max(y1[i].abs());
            *w = strain.min(p_weight / self.dP[i].abs().max(f64::MIN_POSITIVE));
        }
        self.outflow_weight(o, atol, w);
    }
}

impl ColumnOde<'_> {
    /// `f(t, y)` with its Jacobian (see [`StiffProblem::rhs`]); `after`:
    /// the top's influx of the interval that starts at `t`.
    fn rhs_at(
        &mut self,
        t: f64,
        after: bool,
        y: &[f64],
        dy: &mut [f64],
    ) -> Result<(), StepFailure> {
        self.model.column_j(t, y, &mut self.J)?;
        self.model
            .assemble(&self.J, &mut self.P, &mut self.dP, dy, Some(&mut self.jac));
        self.model.add_top_influx(t, after, dy);
        match &mut self.jac_at {
            Some((tt, at)) => {
                *tt = t;
                at.clear();
                at.extend_from_slice(y);
            }
            None => self.jac_at = Some((t, y.to_vec())),
        }
        Ok(())
    }

    /// DESIGN: the top-face flux is a difference of the state over the top
    /// cell (tens of nm), and the strain and pressure tests above do not
    /// hold that difference: on a column that drains as fast as it is
    /// loaded it let a +35% spike into the outflow at k0R = 3e-10, when the
    /// outflow was taken from that flux. The outflow now comes from the
    /// volume balance (see `ColumnModel::outflow`), but the profiles' Q and f
    /// at the top still come from the state's gradient there: without this
    /// test Q(Z) of Tek at k0R = 1e-13 was 2.8% off at 4.5 s. So the last
    /// unknown node is also held to [`OUTFLOW_TOLERANCE`]·rtol of the
    /// top-face flux, floored at 1% of the largest seen in the run (not
    /// tested before any flux was seen). Chosen with `bench` at dense output
    /// times: 30, 100 and 300 leave every profile column within 1.4e-3;
    /// 100 costs the study 1.5% fewer instructions than 30, 300 another 0.5%.
    fn outflow_weight(&mut self, o: &Options, atol: f64, w: &mut [f64]) {
        let n = w.len();
        // Under displacement control (J has no entry beyond the unknowns)
        // the outflow is prescribed.
        if self.J.len() != n + 1 || n == 0 {
            return;
        }
        let face = self.model.faces.last().expect("at least one face");
        if face.l + 1 != n || face.r != n {
            return; // the paper scheme's top face is not a cell's
        }
        let H = (self.P[n] - self.P[n - 1]) * face.inv_d;
        let Js = face.wl * self.J[n - 1] + face.wr * self.J[n];
        let q = self.model.mixture.flux_uniaxial(Js, H, face.k0R);
        self.trial_q_max = q.Q.abs();
        if self.peak_q > 0.0 {
            let dq = (q.dQ_dJ * face.wl - q.dQ_dH * self.dP[n - 1] * face.inv_d).abs();
            let allowed = OUTFLOW_TOLERANCE * o.rtol * q.Q.abs().max(0.01 * self.peak_q)
                / dq.max(f64::MIN_POSITIVE);
            w[n - 1] = w[n - 1].min(allowed.max(1e-3 * atol));
        }
    }
}

/// The smallest strain tolerance, in units of `atol`, and its share of
/// the load's drained strain, in units of `rtol` (see
/// `ColumnOde::strain_atol`). 10 rtol: the paper's study takes 7% more
/// steps (1,739 against 1,622) and its early rows are within 4.4e-4 of a
/// converged run; rtol itself took 24% more for 1.7e-4, 3 rtol 14%.
const ATOL_FLOOR: f64 = 1e-4;
const RESPONSE_RTOL: f64 = 10.0;

/// The outflow's local error tolerance in units of rtol (see
/// [`ColumnOde::outflow_weight`]).
const OUTFLOW_TOLERANCE: f64 = 100.0;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::confined1d::graded_nodes;
    use crate::load::LoadCurve;
    use crate::material::mixture::{paper_mixture, tek};

    #[test]
    fn jacobian_matches_finite_differences() {
        let traction = TopLoad::Traction(LoadCurve::paper(0.2, 2.5e-3, 10.0));
        // Displacement control: the top node is an unknown (its row and
        // column are in the band), fed by the prescribed flux.
        let displacement = TopLoad::Displacement(LoadCurve::RampHold {
            peak: -2e-4,
            t_ramp: 10.0,
        });
        for (scheme, top) in [
            (Scheme::Conservative, traction.clone()),
            (Scheme::Paper, traction),
            (Scheme::Conservative, displacement),
        ] {
            let grading = if scheme == Scheme::Paper { 1.0 } else { 3.0 };
            let model = ColumnModel::new(
                paper_mixture(tek(), 2e-14),
                top,
                scheme,
                graded_nodes(2e-3, 9, grading),
            );
            let n = model.unknowns();
            let t = 7.0;
            // A plausible mid-consolidation state: compressed near the top.
            let y: Vec<f64> = (0..n)
                .map(|j| -0.15 * (j as f64 / n as f64).powi(2))
                .collect();
            let mut ode = ColumnOde::new(&model);
            ode.prepare(t, &y, 1.0).unwrap();
            let jac = ode.jac.clone();
            let mut col = vec![0.0; n];
            for c in 0..n {
                let h = 1e-7;
                let (mut yp, mut ym) = (y.clone(), y.clone());
                yp[c] += h;
                ym[c] -= h;
                let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
                ode.rhs(t, &yp, &mut fp).unwrap();
                ode.rhs(t, &ym, &mut fm).unwrap();
                let mut e = vec![0.0; n];
                e[c] = 1.0;
                jac.mul(&e, &mut col);
                let scale = col.iter().fold(0.0f64, |a, b| a.max(b.abs()));
                for r in 0..n {
                    let num = (fp[r] - fm[r]) / (2.0 * h);
                    // O(h²) truncation relative to the column's largest entry.
                    assert!(
                        (num - col[r]).abs() < 1e-6 * scale,
                        "{scheme:?} ({r},{c}): {num} vs {}",
                        col[r]
                    );
                }
            }
        }
    }
}
