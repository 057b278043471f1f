//! The semi-discrete column: right-hand side, Jacobian and reported values.
#![allow(non_snake_case)]

use super::run::Scheme;
use crate::load::LoadCurve;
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
    k0R: f64,
    cl: f64,
    cr: f64,
}

/// Everything about the column that does not change during a run.
#[derive(Clone, Debug)]
pub struct ColumnModel {
    pub mixture: Mixture,
    pub load: LoadCurve,
    pub scheme: Scheme,
    /// node coordinates Z_0 = 0 … Z_N = L (m)
    pub z: Vec<f64>,
    /// trapezoid weights for ∫ dZ
    weights: Vec<f64>,
    k0R_node: Vec<f64>,
    faces: Vec<Face>,
    /// conservative scheme: control volume of the top node
    top_volume: f64,
    /// the last `(t, J_top(t))` (see [`ColumnModel::top_j`])
    top_cache: std::cell::Cell<Option<(f64, f64)>>,
}

/// Quantities reported at one instant (MODEL §7.2), on the N+1 nodes.
#[derive(Clone, Debug, Default)]
pub struct Snapshot {
    pub t: f64,
    /// applied nominal traction T̄ (Pa)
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
    /// Q_Z(L), positive out of the sample (m/s), from the state alone (the
    /// top half-cell's balance). Ill-conditioned on fine top cells; the run
    /// reports −d(u_top)/dt instead (see `run`).
    pub top_outflow: f64,
    pub mean_f: f64,
    pub mean_beta: Option<f64>,
}

impl ColumnModel {
    pub fn new(mixture: Mixture, load: LoadCurve, scheme: Scheme, z: Vec<f64>) -> Self {
        let n = z.len() - 1;
        let h: Vec<f64> = z.windows(2).map(|w| w[1] - w[0]).collect();
        let at = |zz: f64| mixture.conductivity.k0R.at(&Vector3::new(0.0, 0.0, zz));
        let k0R_node: Vec<f64> = z.iter().map(|&zz| at(zz)).collect();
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
                    });
                }
                top_volume = 0.0;
            }
        }
        Self {
            mixture,
            load,
            scheme,
            z,
            weights,
            k0R_node,
            faces,
            top_volume,
            top_cache: std::cell::Cell::new(None),
        }
    }

    /// Number of unknowns (every node but the top one).
    pub fn unknowns(&self) -> usize {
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
        let target = self.load.traction(t);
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

    /// J on all nodes from the unknowns `y = J − 1` and the top value.
    ///
    /// DESIGN: the unknowns are the volumetric strain ε = J − 1, not J, so
    /// that the integrator's relative tolerance applies to the deformation.
    /// With J itself (≈ 1 everywhere) `rtol` acts as an absolute tolerance
    /// on J, which at k0R = 1e-15 (|J − 1| ≲ 1e-3) let 1% errors into ⟨f⟩.
    fn full(&self, y: &[f64], j_top: f64, out: &mut Vec<f64>) -> Result<(), StepFailure> {
        out.clear();
        out.extend(y.iter().map(|e| 1.0 + e));
        out.push(j_top);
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
        for face in &self.faces {
            let (l, r) = (face.l, face.r);
            let Js = face.wl * J[l] + face.wr * J[r];
            let H = (P[r] - P[l]) * face.inv_d;
            let q = self.mixture.flux_uniaxial(Js, H, face.k0R);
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
    }

    /// Nodal `∂Psc/∂Z`: zero at the impermeable bottom [54a], three-point
    /// second-order differences inside and one-sided at the top.
    fn nodal_gradient(&self, P: &[f64]) -> Vec<f64> {
        let z = &self.z;
        let n = z.len() - 1;
        let mut g = vec![0.0; n + 1];
        for j in 1..n {
            let (h1, h2) = (z[j] - z[j - 1], z[j + 1] - z[j]);
            g[j] = -h2 / (h1 * (h1 + h2)) * P[j - 1]
                + (h2 - h1) / (h1 * h2) * P[j]
                + h1 / (h2 * (h1 + h2)) * P[j + 1];
        }
        if n >= 2 {
            let (h1, h2) = (z[n] - z[n - 1], z[n - 1] - z[n - 2]);
            g[n] = (2.0 * h1 + h2) / (h1 * (h1 + h2)) * P[n] - (h1 + h2) / (h1 * h2) * P[n - 1]
                + h1 / (h2 * (h1 + h2)) * P[n - 2];
        } else {
            g[n] = (P[n] - P[n - 1]) / (z[n] - z[n - 1]);
        }
        g
    }

    /// `Psc` and `dPsc/dJ` [45] at the nodes whose strains ε = J − 1 are `eps`.
    fn nodal_stress_eps(&self, eps: &[f64], P: &mut Vec<f64>, dP: &mut Vec<f64>) {
        P.clear();
        dP.clear();
        for &e in eps {
            let (p, d) = self.mixture.solid.uniaxial_stress(1.0 + e);
            P.push(p);
            dP.push(d);
        }
    }

    /// `Psc` and `dPsc/dJ` at every node [45].
    fn nodal_stress(&self, J: &[f64], P: &mut Vec<f64>, dP: &mut Vec<f64>) {
        P.clear();
        dP.clear();
        for &v in J {
            let (p, d) = self.mixture.solid.uniaxial_stress(v);
            P.push(p);
            dP.push(d);
        }
    }

    /// Every reported quantity at `(t, y)`.
    pub fn snapshot(&self, t: f64, y: &[f64]) -> Result<Snapshot, StepFailure> {
        let mut J = Vec::new();
        self.full(y, self.top_j(t)?, &mut J)?;
        let n = self.unknowns();
        let load = self.load.traction(t);
        let (mut P, mut dP) = (Vec::new(), Vec::new());
        self.nodal_stress(&J, &mut P, &mut dP);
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
        let length = self.length();
        let integral =
            |v: &[f64]| v.iter().zip(&self.weights).map(|(a, w)| a * w).sum::<f64>() / length;
        let top_outflow = match self.scheme {
            // The top half-cell balance V_N J̇_N = Q_{N−½} − Q_L closes the
            // discrete mass balance; J̇_N follows from dT̄/dt = Psc'(J_N) J̇_N.
            Scheme::Conservative => {
                let face = self.faces.last().expect("at least one face");
                let H = (P[n] - P[n - 1]) * face.inv_d;
                let q = m.flux_uniaxial(0.5 * (J[n] + J[n - 1]), H, face.k0R).Q;
                q - self.top_volume * self.load.rate_before(t) / dP[n]
            }
            // [46] with the backward difference at the top node.
            Scheme::Paper => {
                let face = self.faces.last().expect("at least one face");
                m.flux_uniaxial(J[n], (P[n] - P[n - 1]) * face.inv_d, face.k0R)
                    .Q
            }
        };
        Ok(Snapshot {
            t,
            load,
            top_displacement: zeta[n] - length,
            top_outflow,
            mean_f: integral(&f),
            mean_beta: if beta.is_empty() {
                None
            } else {
                Some(integral(&beta))
            },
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

/// The column as a stiff ODE system, with its scratch space.
pub(crate) struct ColumnOde<'a> {
    pub model: &'a ColumnModel,
    J: Vec<f64>,
    P: Vec<f64>,
    dP: Vec<f64>,
    jac: Tridiagonal,
    lu: ShiftedLu,
    scratch: Vec<f64>,
    /// The largest |p| (Pa) of the column at an accepted state, and at the
    /// state last given to `error_weights`.
    peak_p: f64,
    trial_p_max: f64,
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
            lu: ShiftedLu::default(),
            scratch: vec![0.0; n],
            peak_p: 0.0,
            trial_p_max: 0.0,
        }
    }
}

impl StiffProblem for ColumnOde<'_> {
    fn dim(&self) -> usize {
        self.model.unknowns()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), StepFailure> {
        let top = self.model.top_j(t)?;
        self.model.full(y, top, &mut self.J)?;
        self.model
            .assemble(&self.J, &mut self.P, &mut self.dP, dy, None);
        Ok(())
    }

    fn prepare(&mut self, t: f64, y: &[f64], c: f64) -> Result<(), StepFailure> {
        let top = self.model.top_j(t)?;
        self.model.full(y, top, &mut self.J)?;
        self.model.assemble(
            &self.J,
            &mut self.P,
            &mut self.dP,
            &mut self.scratch,
            Some(&mut self.jac),
        );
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
    }

    fn error_weights(&mut self, t: f64, y0: &[f64], y1: &[f64], o: &Options, w: &mut [f64]) {
        let solid = &self.model.mixture.solid;
        let load = self.model.load.traction(t);
        // Psc and its slope as the last evaluation left them: the integrator
        // asks for weights right after `prepare` at y0 = y1, or after the
        // last stage's Newton iterations, whose last iterate is within the
        // Newton tolerance of y1. Weights need no more than that, and
        // evaluating the stresses afresh cost 3% of a run.
        if self.P.len() != y1.len() + 1 {
            self.model.nodal_stress_eps(y1, &mut self.P, &mut self.dP);
        }
        let p_now = self.P[..y1.len()]
            .iter()
            .fold(0.0f64, |m, &p| m.max((p - load).abs()));
        self.trial_p_max = p_now;
        let p_weight = o.atol * solid.hm() + o.rtol * p_now.max(0.01 * self.peak_p);
        for (i, w) in w.iter_mut().enumerate() {
            let strain = o.atol + o.rtol * y0[i].abs().max(y1[i].abs());
            *w = strain.min(p_weight / self.dP[i].abs().max(f64::MIN_POSITIVE));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::confined1d::graded_nodes;
    use crate::material::mixture::{paper_mixture, tek};

    #[test]
    fn jacobian_matches_finite_differences() {
        for scheme in [Scheme::Conservative, Scheme::Paper] {
            let grading = if scheme == Scheme::Paper { 1.0 } else { 3.0 };
            let model = ColumnModel::new(
                paper_mixture(tek(), 2e-14),
                LoadCurve::paper(0.2, 2.5e-3, 10.0),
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
