//! The Taylor–Hood element kernel: residual and consistent tangent.
//!
//! Local layout (stated once): u of node a, component i at `3a + i`
//! (a = 0..9, gmsh order), then p of corner b at `30 + b`.
//!
//! With the time-discrete rate `J̇ ≈ (J − J_hist)/Δt_eff` (backward Euler:
//! J_hist = J_n, Δt_eff = Δt; BDF2: see [`History::bdf2`]) and R_p
//! multiplied by Δt_eff:
//!
//!   R_u = ∫ P : Grad w dV                                   [36b]
//!   R_p = ∫ ψ (J − J_hist) dV − Δt_eff ∫ Grad ψ · Q dV      [36a], Q = −f K H [28]
//!
//! Tractions and fluxes on the boundary are added by the problem.
#![allow(non_snake_case)]

use crate::fe::ElementGeometry;
use crate::material::holmes_mow::HolmesMowPoint;
use crate::material::kinematics::Kinematics;
use crate::material::mixture::{FluxDerivatives, FluxPoint};
use crate::material::Mixture;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

pub use crate::fe::dofs::LOCAL_DOFS;
pub type LocalVector = SVector<f64, LOCAL_DOFS>;
pub type LocalMatrix = SMatrix<f64, LOCAL_DOFS, LOCAL_DOFS>;

/// The time-discrete history seen by one element (BDF2's coefficients,
/// `solver::bdf2`): `J_hist = c_n J(u_n) + c_nm1 J(u_nm1)`.
pub use crate::solver::bdf2::History;

/// Everything about one quadrature point that the kernel and the
/// post-processing share.
pub struct PointState {
    pub kin: Kinematics,
    pub solid: HolmesMowPoint,
    pub flux: FluxPoint,
    /// total first Piola–Kirchhoff stress [35] (Pa)
    pub P: Matrix3<f64>,
    pub p: f64,
    pub k0R: f64,
}

/// `F = I + Σ u_a ⊗ Grad N_a`
///
/// Written out per entry: nalgebra's `u_a * g_aᵀ` made a temporary per
/// node, and this function was 8% of a 29k run.
#[inline]
pub fn deformation_gradient(u: &[Vector3<f64>; 10], grad: &[Vector3<f64>; 10]) -> Matrix3<f64> {
    // From I, in the order the nalgebra sum took (the same rounding).
    let mut f = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0f64]];
    for a in 0..10 {
        for (i, row) in f.iter_mut().enumerate() {
            let ui = u[a][i];
            for (J, v) in row.iter_mut().enumerate() {
                *v += ui * grad[a][J];
            }
        }
    }
    Matrix3::new(
        f[0][0], f[0][1], f[0][2], f[1][0], f[1][1], f[1][2], f[2][0], f[2][1], f[2][2],
    )
}

/// Evaluate the mixture at a point, with the flux derivatives `which`
/// asks for; `Err(J)` on compaction (J ≤ φsR) or inversion.
#[inline(always)]
pub fn point_state(
    mixture: &Mixture,
    F: Matrix3<f64>,
    H: &Vector3<f64>,
    p: f64,
    k0R: f64,
    which: FluxDerivatives,
) -> Result<PointState, f64> {
    let J = F.determinant();
    if !(J > mixture.phi_sR) || !J.is_finite() {
        return Err(J);
    }
    let kin = Kinematics::new(F).ok_or(J)?;
    let solid = mixture.solid.evaluate(&kin);
    let flux = mixture.flux_with(&kin, H, k0R, which);
    // P = −J p F⁻ᵀ + F S [35]
    let P = kin.F_inv.transpose() * (-J * p) + kin.F * solid.S;
    Ok(PointState {
        kin,
        solid,
        flux,
        P,
        p,
        k0R,
    })
}

/// Which tangent the kernel returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tangent {
    /// residual only
    None,
    /// the consistent tangent (all four blocks)
    Consistent,
    /// a symmetric approximation for LDLᵀ: without ∂(fKH)/∂F in the p–u
    /// block (then K_pu = −K_upᵀ exactly), K_pp symmetrised (it is
    /// asymmetric only for k1 ≠ 0), and the p rows negated, which makes the
    /// matrix quasi-definite [[K_uu, K_up], [K_upᵀ, −K_pp]]
    Symmetric,
}

impl Tangent {
    /// The derivatives of the flux law this tangent uses.
    fn flux_derivatives(self) -> FluxDerivatives {
        match self {
            Tangent::None => FluxDerivatives::None,
            Tangent::Symmetric => FluxDerivatives::ByH,
            Tangent::Consistent => FluxDerivatives::ByHAndF,
        }
    }
}

/// `(R_e, K_e)` of one element; `K_e` unless `tangent` is `Tangent::None`.
/// `Err((qp, J))` when a quadrature point is compacted or inverted. (A
/// per-element k0R is element 0's: the tests' single elements.)
#[allow(clippy::too_many_arguments)]
pub fn kernel(
    mixture: &Mixture,
    geometry: &ElementGeometry,
    u: &[Vector3<f64>; 10],
    p: &[f64; 4],
    u_n: &[Vector3<f64>; 10],
    u_nm1: &[Vector3<f64>; 10],
    history: &History,
    tangent: Tangent,
) -> Result<(LocalVector, Option<Box<LocalMatrix>>), (usize, f64)> {
    let mut k = (tangent != Tangent::None).then(|| Box::new(LocalMatrix::zeros()));
    let mut j_hist = vec![0.0; geometry.points.len()];
    history_volumes(geometry, u_n, u_nm1, history, &mut j_hist);
    let r = kernel_into(
        mixture,
        0,
        geometry,
        u,
        p,
        &j_hist,
        history.dt_eff,
        tangent,
        k.as_deref_mut(),
    )?;
    Ok((r, k))
}

/// `J_hist = c_n J(u_n) + c_nm1 J(u_nm1)` at each quadrature point of the
/// element, into `out` (one per point) [36a]. It is fixed through a step's
/// Newton iterations, so the problem works it out once per step: two of
/// the three deformation gradients a residual-only point needed (10% of
/// a run on the 29k cylinder).
pub fn history_volumes(
    geometry: &ElementGeometry,
    u_n: &[Vector3<f64>; 10],
    u_nm1: &[Vector3<f64>; 10],
    history: &History,
    out: &mut [f64],
) {
    for (g, o) in geometry.points.iter().zip(out.iter_mut()) {
        let Jn = deformation_gradient(u_n, &g.grad_u).determinant();
        *o = if history.c_nm1 != 0.0 {
            history.c_n * Jn + history.c_nm1 * deformation_gradient(u_nm1, &g.grad_u).determinant()
        } else {
            history.c_n * Jn
        };
    }
}

/// [`kernel`] writing `K_e` into `k` (zeroed here), for an assembly that
/// keeps one matrix per element of a chunk instead of allocating one per
/// element, and taking the step's `J_hist` per quadrature point
/// ([`history_volumes`]) and `Δt_eff`: `R_e`, and `K_e` in `k` unless
/// `tangent` is `Tangent::None` (then `k` is not touched and may be `None`).
#[allow(clippy::too_many_arguments)]
pub fn kernel_into(
    mixture: &Mixture,
    element: usize,
    geometry: &ElementGeometry,
    u: &[Vector3<f64>; 10],
    p: &[f64; 4],
    j_hist: &[f64],
    dt_eff: f64,
    tangent: Tangent,
    k: Option<&mut LocalMatrix>,
) -> Result<LocalVector, (usize, f64)> {
    let mut r = LocalVector::zeros();
    let mut k = if tangent != Tangent::None {
        k.map(|k| {
            k.fill(0.0);
            k
        })
    } else {
        None
    };
    let symmetric = tangent == Tangent::Symmetric;
    assert_eq!(j_hist.len(), geometry.points.len(), "J_hist per point");
    let dt = dt_eff;
    for (q, (g, &j_hist)) in geometry.points.iter().zip(j_hist).enumerate() {
        let F = deformation_gradient(u, &g.grad_u);
        let H = (0..4).fold(Vector3::zeros(), |s, b| s + g.grad_p[b] * p[b]);
        let pq = (0..4).map(|b| g.n_p[b] * p[b]).sum::<f64>();
        let k0R = mixture.conductivity.k0R.at_element(element, &g.x);
        let s =
            point_state(mixture, F, &H, pq, k0R, tangent.flux_derivatives()).map_err(|j| (q, j))?;
        let J = s.kin.J;
        let dv = g.dv;

        // Residual.
        for a in 0..10 {
            let f = s.P * g.grad_u[a] * dv;
            for i in 0..3 {
                r[3 * a + i] += f[i];
            }
        }
        for b in 0..4 {
            r[30 + b] += dv * (g.n_p[b] * (J - j_hist) - dt * g.grad_p[b].dot(&s.flux.Q));
        }

        let Some(k) = k.as_mut() else { continue };
        let F_invT = s.kin.F_inv.transpose();
        // ∂P/∂F as a 9×9 matrix, A[(3i+J, 3k+L)] = ∂P_iJ/∂F_kL, from the
        // nine unit directions δF = e_k ⊗ e_L:
        // δP = δF S + F ℂ:sym(Fᵀ δF) − pJ[(F⁻ᵀ:δF) F⁻ᵀ − F⁻ᵀ δFᵀ F⁻ᵀ].
        // Then K_ac,ik = Σ_JL Grad N_a,J A[(3i+J, 3k+L)] Grad N_c,L: nine
        // directions per point instead of thirty (one per column), a third
        // of the u block's work (the 29k cylinder's tangent took 0.22 s).
        let mut A = SMatrix::<f64, 9, 9>::zeros();
        for kk in 0..3 {
            for L in 0..3 {
                let mut dF = Matrix3::zeros();
                dF[(kk, L)] = 1.0;
                let E = (s.kin.F.transpose() * dF + dF.transpose() * s.kin.F) * 0.5;
                let trace = F_invT[(kk, L)];
                let dP = dF * s.solid.S + s.kin.F * s.solid.tangent_contract(&E)
                    - (F_invT * trace - F_invT * dF.transpose() * F_invT) * (s.p * J);
                for i in 0..3 {
                    for Jc in 0..3 {
                        A[(3 * i + Jc, 3 * kk + L)] = dP[(i, Jc)];
                    }
                }
            }
        }
        for c in 0..10 {
            let gc = &g.grad_u[c];
            // M[(3i+J, k)] = Σ_L A[(3i+J, 3k+L)] Grad N_c,L
            let mut M = SMatrix::<f64, 9, 3>::zeros();
            for kk in 0..3 {
                for L in 0..3 {
                    let a_col = A.column(3 * kk + L);
                    M.column_mut(kk).axpy(gc[L], &a_col, 1.0);
                }
            }
            for a in 0..10 {
                let ga = &g.grad_u[a];
                for i in 0..3 {
                    for kk in 0..3 {
                        let v = ga[0] * M[(3 * i, kk)]
                            + ga[1] * M[(3 * i + 1, kk)]
                            + ga[2] * M[(3 * i + 2, kk)];
                        k[(3 * a + i, 3 * c + kk)] += v * dv;
                    }
                }
            }
            for kk in 0..3 {
                let col = 3 * c + kk;
                // p rows: ψ δJ − Δt Grad ψ · (∂Q/∂F : δF), δF = e_k ⊗ Grad N_c,
                // δJ = J F⁻ᵀ:δF
                let dJ = J * F_invT.row(kk).transpose().dot(gc);
                let mut dQ = Vector3::zeros();
                if !symmetric {
                    for I in 0..3 {
                        dQ[I] = s.flux.dQ_dF[I].row(kk).transpose().dot(gc);
                    }
                }
                for b in 0..4 {
                    k[(30 + b, col)] += dv * (g.n_p[b] * dJ - dt * g.grad_p[b].dot(&dQ));
                }
            }
        }
        for d in 0..4 {
            // u rows: ∂P/∂p = −J F⁻ᵀ, times ψ_d
            let dP = F_invT * (-J * g.n_p[d]);
            for a in 0..10 {
                let f = dP * g.grad_u[a] * dv;
                for i in 0..3 {
                    k[(3 * a + i, 30 + d)] += f[i];
                }
            }
            // p rows: −Δt Grad ψ_b · ∂Q/∂H Grad ψ_d
            let dQ = s.flux.dQ_dH * g.grad_p[d];
            for b in 0..4 {
                k[(30 + b, 30 + d)] -= dv * dt * g.grad_p[b].dot(&dQ);
            }
        }
    }
    if let (true, Some(k)) = (symmetric, k.as_mut()) {
        for b in 0..4 {
            for d in b + 1..4 {
                let m = 0.5 * (k[(30 + b, 30 + d)] + k[(30 + d, 30 + b)]);
                k[(30 + b, 30 + d)] = m;
                k[(30 + d, 30 + b)] = m;
            }
        }
        for b in 0..4 {
            for col in 0..LOCAL_DOFS {
                k[(30 + b, col)] = -k[(30 + b, col)];
            }
        }
    }
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::basis::p2_nodes;
    use crate::material::mixture::{paper_mixture, tek};
    use crate::material::FlowLaw;

    /// A distorted, curved 10-node element (edge nodes pushed off the chords).
    fn element() -> Vec<Vector3<f64>> {
        let c = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1.1e-3, 0.1e-3, 0.0),
            Vector3::new(0.2e-3, 0.9e-3, 0.1e-3),
            Vector3::new(0.1e-3, 0.2e-3, 1.0e-3),
        ];
        p2_nodes()
            .iter()
            .enumerate()
            .map(|(i, xi)| {
                let x = c[0] + (c[1] - c[0]) * xi.x + (c[2] - c[0]) * xi.y + (c[3] - c[0]) * xi.z;
                if i >= 4 {
                    x + Vector3::new(0.03e-3, -0.02e-3, 0.04e-3) * ((i as f64) * 0.7).sin()
                } else {
                    x
                }
            })
            .collect()
    }

    fn state() -> ([Vector3<f64>; 10], [f64; 4], [Vector3<f64>; 10]) {
        let mut u = [Vector3::zeros(); 10];
        let mut un = [Vector3::zeros(); 10];
        for a in 0..10 {
            let s = a as f64;
            u[a] = Vector3::new(
                1e-5 * (s * 1.3).sin(),
                -2e-5 * (s * 0.7).cos(),
                -1e-4 * (0.2 + 0.1 * s.sin()),
            );
            un[a] = u[a] * 0.6;
        }
        // ~1e8 Pa/m pressure gradients: where f is well below 1 for Tek.
        let p = [3.0e4, 9.0e4, 5.0e4, 1.5e5];
        (u, p, un)
    }

    #[test]
    fn element_tangent_matches_finite_differences() {
        let geometry = ElementGeometry::new(&element()).unwrap();
        let (u, p, un) = state();
        for (name, m) in [
            ("darcy", paper_mixture(FlowLaw::Darcy, 0.0)),
            ("tek", paper_mixture(tek(), 0.0)),
            ("tek k1", paper_mixture(tek(), 4e-14)),
            ("darcy k1", paper_mixture(FlowLaw::Darcy, 4e-14)),
        ] {
            let hist = History::bdf2(0.5, 0.8);
            let (_, k) =
                kernel(&m, &geometry, &u, &p, &un, &un, &hist, Tangent::Consistent).unwrap();
            let k = k.unwrap();
            let residual = |du: usize, e: f64| {
                let (mut uu, mut pp) = (u, p);
                if du < 30 {
                    uu[du / 3][du % 3] += e;
                } else {
                    pp[du - 30] += e;
                }
                kernel(&m, &geometry, &uu, &pp, &un, &un, &hist, Tangent::None)
                    .unwrap()
                    .0
            };
            // Check each block against its own scale: u columns step 1e-9 m
            // (1e-5 of the displacement), p columns step 1 Pa.
            for col in 0..LOCAL_DOFS {
                let h = if col < 30 { 1e-9 } else { 1.0 };
                let num = (residual(col, h) - residual(col, -h)) / (2.0 * h);
                for (rows, block) in [(0..30, "u"), (30..34, "p")] {
                    let scale = rows
                        .clone()
                        .map(|r| k[(r, col)].abs())
                        .fold(0.0, f64::max)
                        .max(1e-300);
                    for r in rows {
                        let err = (num[r] - k[(r, col)]).abs();
                        // Central differences: relative O(h²) ≈ 1e-10 plus
                        // round-off; 1e-6 of the column block's largest entry.
                        assert!(
                            err <= 1e-6 * scale,
                            "{name}: K[{r}][{col}] ({block} row): {} vs FD {}",
                            k[(r, col)],
                            num[r]
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn symmetric_tangent_is_symmetric_and_differs_only_in_the_dropped_terms() {
        let geometry = ElementGeometry::new(&element()).unwrap();
        let (u, p, un) = state();
        let hist = History::bdf2(0.5, 0.8);
        for m in [paper_mixture(tek(), 0.0), paper_mixture(tek(), 4e-14)] {
            let ks = kernel(&m, &geometry, &u, &p, &un, &un, &hist, Tangent::Symmetric)
                .unwrap()
                .1
                .unwrap();
            let kc = kernel(&m, &geometry, &u, &p, &un, &un, &hist, Tangent::Consistent)
                .unwrap()
                .1
                .unwrap();
            let scale = ks.norm();
            assert!(
                (*ks - ks.transpose()).norm() < 1e-12 * scale,
                "not symmetric"
            );
            // The u rows are the consistent ones.
            for r in 0..30 {
                for c in 0..LOCAL_DOFS {
                    assert_eq!(ks[(r, c)], kc[(r, c)]);
                }
            }
        }
    }

    #[test]
    fn stress_free_state_has_zero_residual() {
        let geometry = ElementGeometry::new(&element()).unwrap();
        let z = [Vector3::zeros(); 10];
        let (r, _) = kernel(
            &paper_mixture(tek(), 0.0),
            &geometry,
            &z,
            &[0.0; 4],
            &z,
            &z,
            &History::backward_euler(1.0),
            Tangent::None,
        )
        .unwrap();
        assert!(r.norm() < 1e-18, "{}", r.norm());
    }

    #[test]
    fn compaction_is_reported() {
        let geometry = ElementGeometry::new(&element()).unwrap();
        let mut u = [Vector3::zeros(); 10];
        for (a, x) in element().iter().enumerate() {
            u[a] = Vector3::new(0.0, 0.0, -0.85 * x.z); // F_zz = 0.15 < φsR
        }
        let z = [Vector3::zeros(); 10];
        let e = kernel(
            &paper_mixture(tek(), 0.0),
            &geometry,
            &u,
            &[0.0; 4],
            &z,
            &z,
            &History::backward_euler(1.0),
            Tangent::None,
        )
        .unwrap_err();
        assert!((e.1 - 0.15).abs() < 1e-9, "{e:?}");
    }
}
