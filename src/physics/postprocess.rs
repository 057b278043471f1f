//! Quantities derived from a converged state: the history row, element
//! fields for VTK, volume means.
#![allow(non_snake_case)]

use super::element::{deformation_gradient, point_state};
use super::problem::Problem3d;
use crate::fe::basis::{p2_nodes, tri_p2};
use crate::fe::geometry::gradients_at;
use crate::fe::quadrature::tri_degree4;
use crate::material::mixture::FluxDerivatives;
use nalgebra::{Matrix3x2, Vector3};

/// Fixed facts about the groups the history reports on.
pub struct Probes {
    /// ∫ N_a dA / A over group "top", per node
    top_weights: Vec<(usize, f64)>,
    pub top_area: f64,
    /// the p unknowns that drain "top", with the share of their residual
    /// that leaves through its faces (`observe::drained_shares`: 0 under
    /// an impermeable top, whose rim vertices the drained lateral face
    /// holds; counting them whole reported its outflow as the top's)
    top_p: Vec<(usize, f64)>,
    /// the corner nearest the centroid of "bottom", and an element holding it
    bottom: Option<(usize, usize, usize)>,
    /// the degree-4 points of the faces of "bottom": (the tet behind the
    /// face, the point's tet coordinates ξ, its reference dA / A)
    bottom_points: Vec<(usize, Vector3<f64>, f64)>,
}

impl Probes {
    pub fn new(pb: &Problem3d) -> Self {
        let mesh = &pb.setup.mesh;
        let mut top_weights = std::collections::BTreeMap::new();
        let mut top_area = 0.0;
        let mut top_p = Vec::new();
        if let Some(top) = mesh.group("top", 2) {
            let (tq, tw) = tri_degree4();
            for f in mesh.faces.iter().filter(|f| f.group == top) {
                let x: [Vector3<f64>; 6] = std::array::from_fn(|a| mesh.nodes[f.nodes[a]]);
                for (s, w) in tq.iter().zip(&tw) {
                    let (n, d) = tri_p2(s);
                    let mut jac = Matrix3x2::zeros();
                    for a in 0..6 {
                        jac += x[a] * d[a].transpose();
                    }
                    let da = jac.column(0).cross(&jac.column(1)).norm() * w;
                    top_area += da;
                    for a in 0..6 {
                        *top_weights.entry(f.nodes[a]).or_insert(0.0) += n[a] * da;
                    }
                }
            }
            top_p = super::observe::drained_shares(pb, top);
        }
        let top_weights = top_weights
            .into_iter()
            .map(|(k, v)| (k, v / top_area.max(1e-300)))
            .collect();
        let bottom = mesh.group("bottom", 2).and_then(|g| {
            let nodes: Vec<usize> = mesh
                .group_nodes(g)
                .into_iter()
                .filter(|&n| pb.vertex_of[n].is_some())
                .collect();
            if nodes.is_empty() {
                return None;
            }
            let c = nodes
                .iter()
                .fold(Vector3::zeros(), |s, &n| s + mesh.nodes[n])
                / nodes.len() as f64;
            let &node = nodes.iter().min_by(|&&a, &&b| {
                (mesh.nodes[a] - c)
                    .norm()
                    .total_cmp(&(mesh.nodes[b] - c).norm())
            })?;
            let (e, local) = mesh
                .tets
                .iter()
                .enumerate()
                .find_map(|(e, t)| t[..4].iter().position(|&x| x == node).map(|l| (e, l)))?;
            Some((node, e, local))
        });
        let mut bottom_points = Vec::new();
        if let Some(g) = mesh.group("bottom", 2) {
            let mut tets_of: std::collections::HashMap<usize, Vec<usize>> = Default::default();
            for (e, t) in mesh.tets.iter().enumerate() {
                for &c in &t[..4] {
                    tets_of.entry(c).or_default().push(e);
                }
            }
            let (tq, tw) = tri_degree4();
            let mut area = 0.0;
            for f in mesh.faces.iter().filter(|f| f.group == g) {
                let Some(&e) = tets_of.get(&f.nodes[0]).and_then(|es| {
                    es.iter()
                        .find(|&&e| f.nodes[..3].iter().all(|c| mesh.tets[e][..4].contains(c)))
                }) else {
                    continue;
                };
                let local: [usize; 3] = std::array::from_fn(|i| {
                    mesh.tets[e][..4]
                        .iter()
                        .position(|&c| c == f.nodes[i])
                        .expect("corner")
                });
                let x: [Vector3<f64>; 6] = std::array::from_fn(|a| mesh.nodes[f.nodes[a]]);
                for (s, w) in tq.iter().zip(&tw) {
                    let (_, d) = tri_p2(s);
                    let mut jac = Matrix3x2::zeros();
                    for a in 0..6 {
                        jac += x[a] * d[a].transpose();
                    }
                    let da = jac.column(0).cross(&jac.column(1)).norm() * w;
                    area += da;
                    let mut l = [0.0; 4];
                    l[local[0]] = 1.0 - s.x - s.y;
                    l[local[1]] = s.x;
                    l[local[2]] = s.y;
                    bottom_points.push((e, Vector3::new(l[1], l[2], l[3]), da));
                }
            }
            for b in &mut bottom_points {
                b.2 /= area;
            }
        }
        Self {
            top_weights,
            top_area,
            top_p,
            bottom,
            bottom_points,
        }
    }

    /// Area-mean u_z over "top" (m); NaN (an empty field) without a
    /// "top" group: it read 0 on every row, a displacement that was none.
    pub fn top_displacement(&self, x: &[f64]) -> f64 {
        if self.top_area == 0.0 {
            return f64::NAN;
        }
        self.top_weights
            .iter()
            .map(|&(n, w)| w * x[3 * n + 2])
            .sum()
    }

    /// Area-mean outflow velocity through "top" (m/s): the fluid leaving
    /// through the drained nodes, −Σ R_p / Δt_eff, over the area.
    /// NaN without a "top" group; 0 before any step (no fluid has moved).
    pub fn top_outflow(&self, r: &[f64], dt_eff: f64) -> f64 {
        if self.top_area == 0.0 {
            return f64::NAN;
        }
        if dt_eff <= 0.0 {
            return 0.0;
        }
        -self.top_p.iter().map(|&(i, w)| w * r[i]).sum::<f64>() / dt_eff / self.top_area
    }

    /// `(Psc_zZ, J, p)` on "bottom": means over the face (reference area),
    /// or at the corner nearest its centre if the group has no faces.
    ///
    /// DESIGN: why a mean and not the centre node. In confined compression
    /// the exact fields are uniform across the section, but the discrete
    /// ones are not: on the extruded meshes every prism is cut into three
    /// tets, so a corner's P1 test function ψ_a carries a storage weight
    /// ∫ψ_a (J − J_hist) dV [36a] that depends on whether it lies in one,
    /// two or three of those tets (at the bottom face: 1/12, 2/12 or 3/12
    /// of the prism's volume, against 2/12 in 1D), while its flux weight is
    /// the 2D area of its hat function. The pressure answers with a lateral
    /// ripple: on the default mesh p(Z = 0, 20 s) ranged over 2.2% of
    /// itself across the bottom (Darcy, γ = 0.2 kg), and the centre node
    /// was 0.47% off, converging only at first order in the layer thickness
    /// (12/24/48 layers: 1.10/0.54/0.26% at 50 s). The ripple sums to zero
    /// over a level (the weights of a prism's corners add up to the 1D
    /// ones), so the face means converge at second order and are 5–7×
    /// closer to the converged 1D column (README, *3D verification*).
    /// `top_displacement` is an area mean for the same reason.
    pub fn bottom(&self, pb: &Problem3d, x: &[f64]) -> (f64, f64, f64) {
        if self.bottom_points.is_empty() {
            return self.bottom_corner(pb, x);
        }
        let mesh = &pb.setup.mesh;
        let (mut psc, mut jm, mut pm) = (0.0, 0.0, 0.0);
        for (e, xi, w) in &self.bottom_points {
            let t = &mesh.tets[*e];
            let xs: Vec<Vector3<f64>> = t.iter().map(|&i| mesh.nodes[i]).collect();
            let Some((_, _, _, g)) = gradients_at(&xs, xi) else {
                return (f64::NAN, f64::NAN, f64::NAN);
            };
            // p is P1: the corners' barycentric weights
            let l = [1.0 - xi.x - xi.y - xi.z, xi.x, xi.y, xi.z];
            pm += w
                * (0..4)
                    .map(|b| l[b] * x[pb.n_u + pb.vertex_of[t[b]].expect("corner")])
                    .sum::<f64>();
            let u = crate::fe::dofs::element_u(x, t);
            let F = deformation_gradient(&u, &g);
            match crate::material::kinematics::Kinematics::new(F) {
                Some(k) => {
                    let S = pb.setup.mixture_of(*e).solid.evaluate(&k).S;
                    psc += w * (F * S)[(2, 2)];
                    jm += w * k.J;
                }
                None => return (f64::NAN, F.determinant(), f64::NAN),
            }
        }
        (psc, jm, pm)
    }

    /// `(Psc_zZ, J, p)` at the corner nearest the centre of "bottom".
    fn bottom_corner(&self, pb: &Problem3d, x: &[f64]) -> (f64, f64, f64) {
        let Some((node, e, local)) = self.bottom else {
            return (f64::NAN, f64::NAN, f64::NAN);
        };
        let mesh = &pb.setup.mesh;
        let t = &mesh.tets[e];
        let xs: Vec<Vector3<f64>> = t.iter().map(|&i| mesh.nodes[i]).collect();
        let p = x[pb.n_u + pb.vertex_of[node].expect("corner")];
        let Some((_, _, _, g)) = gradients_at(&xs, &p2_nodes()[local]) else {
            return (f64::NAN, f64::NAN, p);
        };
        let u: [Vector3<f64>; 10] = crate::fe::dofs::element_u(x, t);
        let F = deformation_gradient(&u, &g);
        let k = crate::material::kinematics::Kinematics::new(F);
        match k {
            Some(k) => {
                let S = pb.setup.mixture_of(e).solid.evaluate(&k).S;
                ((F * S)[(2, 2)], k.J, p)
            }
            None => (f64::NAN, F.determinant(), p),
        }
    }
}

/// Element means (over quadrature points) of the fields written to VTK.
#[derive(Default)]
pub struct CellFields {
    pub J: Vec<f64>,
    pub porosity: Vec<f64>,
    pub f: Vec<f64>,
    pub beta: Vec<f64>,
    pub k0: Vec<f64>,
    /// spatial filtration velocity q = J⁻¹ F Q (m/s), 3 per cell
    pub q: Vec<f64>,
    /// Cauchy stress σ = J⁻¹ P Fᵀ (Pa), 9 per cell, row-major
    pub cauchy: Vec<f64>,
    pub psc_zz: Vec<f64>,
    /// reference-volume means of f and β
    pub mean_f: f64,
    pub mean_beta: Option<f64>,
}

/// The fields of the elements this process assembles (all of them in one
/// process; its own in an MPI run, whose VTK piece holds just those: the
/// others' entries are NaN) at state `x`, and the volume means over the
/// whole mesh. Computed at every accepted step (⟨f⟩ and ⟨β⟩ enter the
/// history), so the elements go in parallel; the volume sums are then
/// added in element and point order, the same on every run (in an MPI
/// run each rank's, then added up over the ranks).
pub fn cell_fields(pb: &Problem3d, x: &[f64]) -> crate::error::Result<CellFields> {
    use rayon::prelude::*;
    let mesh = &pb.setup.mesh;
    let ne = mesh.tets.len();
    let mut out = CellFields {
        J: vec![f64::NAN; ne],
        porosity: vec![f64::NAN; ne],
        f: vec![f64::NAN; ne],
        beta: vec![f64::NAN; ne],
        k0: vec![f64::NAN; ne],
        q: vec![f64::NAN; 3 * ne],
        cauchy: vec![f64::NAN; 9 * ne],
        psc_zz: vec![f64::NAN; ne],
        ..CellFields::default()
    };
    // Per element: the 18 cell means, then per point (dv·f, dv·β or
    // NaN for Darcy, dv) for the volume means, or nothing if a point failed.
    let per_element: Vec<([f64; 18], Vec<[f64; 3]>)> = pb
        .own_elements
        .par_iter()
        .map_init(crate::fe::ElementGeometry::empty, |g, &e| {
            let t = &mesh.tets[e];
            let u: [Vector3<f64>; 10] = crate::fe::dofs::element_u(x, t);
            let p = crate::fe::dofs::element_p(x, pb.n_u, &pb.vertex_of, t);
            let g = pb.geometry.element(mesh, e, g);
            let ve = pb.geometry.volumes()[e];
            let m = pb.setup.mixture_of(e);
            let mut acc = [0.0f64; 18];
            let mut sums = Vec::with_capacity(g.points.len());
            for qp in &g.points {
                let F = deformation_gradient(&u, &qp.grad_u);
                let H = (0..4).fold(Vector3::zeros(), |s, b| s + qp.grad_p[b] * p[b]);
                let pq: f64 = (0..4).map(|b| qp.n_p[b] * p[b]).sum();
                let w = qp.dv / ve;
                let k0R = m.conductivity.k0R.at_element(e, &qp.x);
                match point_state(m, F, &H, pq, k0R, FluxDerivatives::None) {
                    Ok(s) => {
                        let J = s.kin.J;
                        let c = m.conductivity.scalars(J, s.k0R);
                        let q = s.kin.F * s.flux.Q / J;
                        let sigma = s.P * s.kin.F.transpose() / J;
                        let vals = [
                            J,
                            m.porosity(J),
                            s.flux.f,
                            s.flux.beta.unwrap_or(0.0),
                            c.k0,
                            q[0],
                            q[1],
                            q[2],
                            (s.kin.F * s.solid.S)[(2, 2)],
                        ];
                        for (k, v) in vals.iter().enumerate() {
                            acc[k] += w * v;
                        }
                        for k in 0..9 {
                            acc[9 + k] += w * sigma[(k / 3, k % 3)];
                        }
                        let b = s.flux.beta.map_or(f64::NAN, |b| qp.dv * b);
                        sums.push([qp.dv * s.flux.f, b, qp.dv]);
                    }
                    Err(_) => acc.iter_mut().for_each(|a| *a = f64::NAN),
                }
            }
            (acc, sums)
        })
        .collect();
    // ⟨β⟩ is the mean over the Forchheimer regions' volume: a Darcy
    // region has no β, and counting it as β = 0 diluted the mean by its
    // share of the volume. ⟨f⟩ is over the whole (f = 1 under Darcy).
    let (mut vol, mut sf, mut sb, mut vol_beta) = (0.0, 0.0, 0.0, 0.0);
    for (&e, (acc, sums)) in pb.own_elements.iter().zip(&per_element) {
        for [f, b, dv] in sums {
            sf += f;
            if !b.is_nan() {
                sb += b;
                vol_beta += dv;
            }
            vol += dv;
        }
        out.J[e] = acc[0];
        out.porosity[e] = acc[1];
        out.f[e] = acc[2];
        out.beta[e] = acc[3];
        out.k0[e] = acc[4];
        out.q[3 * e..3 * e + 3].copy_from_slice(&acc[5..8]);
        out.psc_zz[e] = acc[8];
        out.cauchy[9 * e..9 * e + 9].copy_from_slice(&acc[9..18]);
    }
    if pb.world.size > 1 {
        let mut sums = [vol, sf, sb, vol_beta];
        crate::parallel::sum(&mut sums)?;
        [vol, sf, sb, vol_beta] = sums;
    }
    out.mean_f = sf / vol;
    out.mean_beta = (vol_beta > 0.0).then(|| sb / vol_beta);
    Ok(out)
}

/// The state at one reference point: u (m), p (Pa), J, Psc_zZ (Pa).
#[derive(Clone, Copy, Debug)]
pub struct PointValues {
    pub u: Vector3<f64>,
    pub p: f64,
    pub J: f64,
    pub psc_zz: f64,
}

/// Evaluate the state `x` at reference position `point`: find the element
/// that contains it (bounding box, then Newton on X(ξ) = point for the
/// isoparametric map), interpolate u (P2) and p (P1), and take F there.
/// `None` if no element contains the point.
pub fn point_values(pb: &Problem3d, x: &[f64], point: &Vector3<f64>) -> Option<PointValues> {
    let mesh = &pb.setup.mesh;
    for (e, t) in mesh.tets.iter().enumerate() {
        let xs: Vec<Vector3<f64>> = t.iter().map(|&i| mesh.nodes[i]).collect();
        let (lo, hi) = xs.iter().fold(
            (
                Vector3::repeat(f64::INFINITY),
                Vector3::repeat(f64::NEG_INFINITY),
            ),
            |(l, h), v| (l.inf(v), h.sup(v)),
        );
        let pad = (hi - lo).norm() * 1e-9;
        if (0..3).any(|k| point[k] < lo[k] - pad || point[k] > hi[k] + pad) {
            continue;
        }
        let mut xi = Vector3::repeat(0.25);
        let mut found = false;
        for _ in 0..20 {
            let (n, d) = crate::fe::basis::p2(&xi);
            let mut pos = Vector3::zeros();
            let mut jac = nalgebra::Matrix3::zeros();
            for a in 0..10 {
                pos += xs[a] * n[a];
                jac += xs[a] * d[a].transpose();
            }
            let Some(inv) = jac.try_inverse() else { break };
            let dxi = inv * (point - pos);
            xi += dxi;
            if dxi.norm() < 1e-13 {
                found = true;
                break;
            }
        }
        let l = [1.0 - xi.x - xi.y - xi.z, xi.x, xi.y, xi.z];
        if !found || l.iter().any(|&v| v < -1e-9) {
            continue;
        }
        let (_, _, n, g) = gradients_at(&xs, &xi)?;
        let u: [Vector3<f64>; 10] = crate::fe::dofs::element_u(x, t);
        let F = deformation_gradient(&u, &g);
        let p: f64 = (0..4)
            .map(|b| l[b] * x[pb.n_u + pb.vertex_of[t[b]].expect("corner")])
            .sum();
        let k = crate::material::kinematics::Kinematics::new(F)?;
        let S = pb.setup.mixture_of(e).solid.evaluate(&k).S;
        return Some(PointValues {
            u: (0..10).fold(Vector3::zeros(), |s, a| s + u[a] * n[a]),
            p,
            J: k.J,
            psc_zz: (F * S)[(2, 2)],
        });
    }
    None
}
