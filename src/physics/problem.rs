//! The 3D problem: unknowns, boundary conditions, assembly, and the
//! time-stepping loop (Newton on each step, adaptive BDF2).
//!
//! Global unknowns in blocks `[u | p]`: u of node a, component i at
//! `3a + i`; p of corner (vertex) v at `3·nodes + v`. Prescribed unknowns
//! are removed from the linear system (the tangent is assembled on the free
//! unknowns only), but the residual is assembled for all of them: at
//! prescribed p it is the fluid that leaves through that node (the
//! consistent boundary flux), and at prescribed u it is the reaction.
#![allow(non_snake_case)]

use super::element::{deformation_gradient, kernel, History, LocalMatrix, Tangent, LOCAL_DOFS};
use super::surface::follower_pressure;
use crate::error::{Error, Result};
use crate::fe::basis::tri_p2;
use crate::fe::quadrature::tri_degree4;
use crate::fe::ElementGeometry;
use crate::load::LoadCurve;
use crate::material::Mixture;
use crate::mesh::Mesh;
use crate::solver::linear::LinearSolver;
use crate::solver::sparse::LinearKind;
use crate::solver::sparse::SparseMatrix;
use nalgebra::{Matrix3x2, Vector3};
use rayon::prelude::*;

/// How a boundary value varies in time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Magnitude {
    /// the case's `[load]` curve: T̄(t) for a traction, −T̄(t) (compression
    /// positive) for a follower pressure
    Load,
    /// `value`, times the named curve at t when there is one
    Value { value: f64, curve: Option<usize> },
}

/// A boundary condition on a surface group (resolved from the case).
#[derive(Clone, Debug)]
pub enum Boundary {
    /// Components (x, y, z) of u held at `value` (m), times `curve(t)` if given.
    Displacement {
        group: usize,
        components: [bool; 3],
        value: [f64; 3],
        curve: Option<usize>,
    },
    /// p = value (Pa), times `curve(t)` if given: a drained face when 0.
    Pressure {
        group: usize,
        value: f64,
        curve: Option<usize>,
    },
    /// Nominal traction `magnitude(t) · direction` per reference area [50b].
    Traction {
        group: usize,
        direction: Vector3<f64>,
        magnitude: Magnitude,
    },
    /// A pressure on the current surface: force −p_f n da.
    FollowerPressure { group: usize, magnitude: Magnitude },
    /// Prescribed outward material flux Q·N (m/s).
    NormalFlux { group: usize, magnitude: Magnitude },
    /// Zero displacement along the unit `normal` of an inclined planar
    /// group, by a penalty (axis-aligned planes fix the component instead).
    NormalPenalty { group: usize, normal: Vector3<f64> },
    /// A rigid platen on a surface group: it moves as one body along the
    /// coordinate axis `axis` (0, 1, 2), so the group's nodes share one
    /// displacement along it. `bonded` holds the other two components at 0
    /// (no slip); otherwise they are free (frictionless). A drained platen
    /// is a `Pressure` condition on the same group besides this one.
    Platen {
        group: usize,
        axis: usize,
        bonded: bool,
        control: PlatenControl,
        /// the displacement (m) or force (N, along +axis), times `curve(t)`
        value: f64,
        curve: Option<usize>,
    },
}

/// What drives a rigid platen along its axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlatenControl {
    /// its displacement: stress relaxation
    Displacement,
    /// the total force it applies: creep
    Force,
}

/// The external loads, assembled once into vectors per unit magnitude.
#[derive(Clone, Debug, Default)]
pub struct Loads {
    /// ∫ N_a direction dA per unit traction (global, u part), with its
    /// magnitude and group
    traction: Vec<(Vec<f64>, Magnitude, usize)>,
    /// ∫ ψ dA per unit outflux (global, p part), to be multiplied by Δt_eff
    flux: Vec<(Vec<f64>, Magnitude)>,
    /// faces under a follower pressure: nodes, orientation sign, magnitude, group
    follower: Vec<([usize; 6], f64, Magnitude, usize)>,
    /// the curve that scales each prescribed unknown's value, if any
    fixed_curve: Vec<Option<usize>>,
    /// nodes held on an inclined plane: (node, unit normal, group)
    penalty: Vec<(usize, Vector3<f64>, usize)>,
    /// force-driven platens: one of their shared unknowns, the force, the group
    platen_force: Vec<(usize, Magnitude, usize)>,
}

/// Newton and time-step controls.
#[derive(Clone, Debug)]
pub struct Controls {
    pub t_end: f64,
    pub rtol: f64,
    pub atol: f64,
    pub dt_initial: f64,
    pub dt_max: f64,
    pub max_newton: usize,
    pub newton: NewtonKind,
    /// LU of the consistent tangent, or LDLᵀ of a symmetric approximation,
    /// or PETSc's Krylov solver on the consistent tangent
    pub linear: LinearKind,
    /// PETSc options for `LinearKind::Petsc` (`solver.petsc_options`)
    pub petsc_options: String,
    /// exact degree of the tet quadrature: 5 (14 points) or 7 (125)
    pub quadrature_degree: usize,
    pub output_times: Vec<f64>,
    /// surface groups with `<group>.*` history columns; `None`: all
    pub output_groups: Option<Vec<usize>>,
    /// points whose p, J and u the history records
    pub probes: Vec<super::observe::Probe>,
}

/// Everything the 3D solver needs, validated.
#[derive(Clone, Debug)]
pub struct Setup3d {
    /// the material of a single-region case, and of the first region
    /// otherwise (its Hm and φsR scale the error norms and messages)
    pub mixture: Mixture,
    /// one material per physical volume group; empty: `mixture` everywhere
    pub regions: Vec<Region>,
    /// each tet's index into `regions` (empty with `regions`)
    pub tet_region: Vec<usize>,
    pub load: LoadCurve,
    /// named curves for boundary values (dimensionless factors)
    pub curves: Vec<LoadCurve>,
    pub mesh: Mesh,
    pub boundaries: Vec<Boundary>,
    pub controls: Controls,
}

/// A physical volume group and its material.
#[derive(Clone, Debug)]
pub struct Region {
    pub name: String,
    pub mixture: Mixture,
}

impl Setup3d {
    /// The material of element `e`.
    pub fn mixture_of(&self, e: usize) -> &Mixture {
        match self.tet_region.get(e) {
            Some(&r) => &self.regions[r].mixture,
            None => &self.mixture,
        }
    }

    /// Every material of the case (one for a single-region case).
    pub fn mixtures(&self) -> Vec<&Mixture> {
        if self.regions.is_empty() {
            vec![&self.mixture]
        } else {
            self.regions.iter().map(|r| &r.mixture).collect()
        }
    }
}

/// Why a Newton solve failed (the step is retried smaller).
#[derive(Debug)]
pub enum SolveFailure {
    /// J ≤ φsR at quadrature point `qp` of element `element` (gmsh id),
    /// whose corners' centroid (reference configuration, m) is `at`
    Compaction {
        element: u64,
        qp: usize,
        j: f64,
        at: [f64; 3],
    },
    Linear(String),
    NoConvergence {
        history: Vec<(f64, f64)>,
    },
}

impl std::fmt::Display for SolveFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SolveFailure::Compaction { element, qp, j, at } => write!(
                f,
                "compaction in element {element} at {}, quadrature point {qp}: J = {j:.5}",
                format_mm(at)
            ),
            SolveFailure::Linear(s) => f.write_str(s),
            SolveFailure::NoConvergence { history } => {
                let h: Vec<String> = history
                    .iter()
                    .map(|(u, p)| format!("({u:.1e}, {p:.1e})"))
                    .collect();
                write!(
                    f,
                    "Newton did not converge; normalised residuals (u, p) per iteration: {}",
                    h.join(" ")
                )
            }
        }
    }
}

/// `(x, y, z) = (…, …, …) mm` of a point given in m.
pub fn format_mm(at: &[f64; 3]) -> String {
    format!(
        "(x, y, z) = ({:.3}, {:.3}, {:.3}) mm",
        1e3 * at[0],
        1e3 * at[1],
        1e3 * at[2]
    )
}

/// The smallest J over all quadrature points, where it is.
#[derive(Clone, Debug)]
pub struct SmallestJ {
    pub element: u64,
    pub qp: usize,
    pub j: f64,
    /// centroid of the element's corners (reference configuration, m)
    pub at: [f64; 3],
}

/// The discrete problem on a mesh.
pub struct Problem3d {
    pub setup: Setup3d,
    pub geometry: Vec<ElementGeometry>,
    /// vertex (P1) index of each node, if it is a corner
    pub vertex_of: Vec<Option<usize>>,
    pub vertex_nodes: Vec<usize>,
    pub n_u: usize,
    pub n: usize,
    /// prescribed value of each global unknown
    pub fixed: Vec<Option<f64>>,
    /// free index of each global unknown (usize::MAX if prescribed);
    /// the unknowns of a force-driven platen share one
    free: Vec<usize>,
    pub n_free: usize,
    /// the first global unknown of each free index (it tells u from p)
    free_first: Vec<usize>,
    /// sets of global unknowns that move together (force-driven platens)
    links: Vec<Vec<usize>>,
    /// the 34 global unknowns of each element
    dofs: Vec<[usize; LOCAL_DOFS]>,
    /// value positions of each element's 34×34 block (u32::MAX: not free)
    positions: Vec<Vec<u32>>,
    pub matrix: SparseMatrix,
    /// external loads and the curves of prescribed values
    loads: Loads,
    /// the linear solver of Newton's systems (faer's LDLᵀ or LU)
    pub linear: Box<dyn LinearSolver>,
    /// residual scales: force (N) and volume (m³)
    pub scale_u: f64,
    pub scale_p: f64,
    pub length_scale: f64,
    pub assembly_seconds: f64,
    /// normalised residuals (u, p) of the last Newton solve, per iteration
    pub newton_log: Vec<(f64, f64)>,
    /// Δt_eff of the factorization held by `lu`, if it may be reused
    factor_dt: Option<f64>,
    /// the time integrator's error weights (u in m, p in Pa): when set,
    /// Newton also requires its last correction to be below
    /// `NEWTON_CORRECTION` of them (see [`Problem3d::newton`])
    pub newton_weights: Option<(f64, f64)>,
    /// why LDLᵀ was replaced by LU during the run, if it was
    pub linear_fallback: Option<String>,
}

/// Largest accepted Newton correction, in units of the time integrator's
/// error weights: the algebraic error stays a tenth of the local time error.
pub const NEWTON_CORRECTION: f64 = 0.1;

/// How Newton's method uses the tangent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NewtonKind {
    /// refactor the consistent tangent at every iteration
    Full,
    /// keep a factorization while the residual contracts fast enough
    Modified,
}

/// Map `(s,t)` on a 6-node face to position, `dA` vector (area-weighted normal).
fn face_point(x: &[Vector3<f64>; 6], s: &nalgebra::Vector2<f64>) -> ([f64; 6], Vector3<f64>) {
    let (n, d) = tri_p2(s);
    let mut jac = Matrix3x2::zeros();
    for a in 0..6 {
        jac += x[a] * d[a].transpose();
    }
    let da = jac.column(0).cross(&jac.column(1));
    (n, da)
}

impl Problem3d {
    pub fn new(setup: Setup3d) -> Result<Self> {
        let mesh = &setup.mesh;
        let nn = mesh.nodes.len();
        let mut geometry = Vec::with_capacity(mesh.tets.len());
        // Degree 5 by default; a degree-7 collapsed rule checks it (tests/quadrature_3d.rs).
        let rule = match setup.controls.quadrature_degree {
            7 => crate::fe::quadrature::tet_collapsed(5),
            _ => crate::fe::quadrature::tet_degree5(),
        };
        for (e, t) in mesh.tets.iter().enumerate() {
            let x: Vec<Vector3<f64>> = t.iter().map(|&i| mesh.nodes[i]).collect();
            geometry.push(ElementGeometry::with_rule(&x, &rule).ok_or_else(|| Error::Mesh { path: "mesh".into(), message: format!("element {} has an inverted curved geometry (negative Jacobian at a quadrature point)", mesh.tet_ids[e]) })?);
        }
        let mut vertex_of = vec![None; nn];
        let mut vertex_nodes = Vec::new();
        for t in &mesh.tets {
            for &c in &t[..4] {
                if vertex_of[c].is_none() {
                    vertex_of[c] = Some(vertex_nodes.len());
                    vertex_nodes.push(c);
                }
            }
        }
        let n_u = 3 * nn;
        let n = n_u + vertex_nodes.len();
        let mut fixed = vec![None; n];
        let mut loads = Loads {
            fixed_curve: vec![None; n],
            ..Default::default()
        };
        let mut links = Vec::new();
        let (tq, tw) = tri_degree4();
        // The tet that owns each boundary face, to orient follower pressures outward.
        let mut owner: std::collections::HashMap<[usize; 3], usize> =
            std::collections::HashMap::new();
        for (e, t) in mesh.tets.iter().enumerate() {
            for face in [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]] {
                let mut key = [t[face[0]], t[face[1]], t[face[2]]];
                key.sort_unstable();
                owner.insert(key, e);
            }
        }
        for b in &setup.boundaries {
            match *b {
                Boundary::Displacement {
                    group,
                    components,
                    value,
                    curve,
                } => {
                    for node in mesh.group_nodes(group) {
                        for i in 0..3 {
                            if components[i] {
                                fixed[3 * node + i] = Some(value[i]);
                                loads.fixed_curve[3 * node + i] = curve;
                            }
                        }
                    }
                }
                Boundary::Pressure {
                    group,
                    value,
                    curve,
                } => {
                    for node in mesh.group_nodes(group) {
                        if let Some(v) = vertex_of[node] {
                            fixed[n_u + v] = Some(value);
                            loads.fixed_curve[n_u + v] = curve;
                        }
                    }
                }
                Boundary::Traction {
                    group,
                    direction,
                    magnitude,
                } => {
                    let mut unit = vec![0.0; n];
                    for f in mesh.faces.iter().filter(|f| f.group == group) {
                        let x: [Vector3<f64>; 6] = std::array::from_fn(|a| mesh.nodes[f.nodes[a]]);
                        for (s, w) in tq.iter().zip(&tw) {
                            let (nv, da) = face_point(&x, s);
                            for a in 0..6 {
                                for i in 0..3 {
                                    unit[3 * f.nodes[a] + i] +=
                                        w * nv[a] * da.norm() * direction[i];
                                }
                            }
                        }
                    }
                    loads.traction.push((unit, magnitude, group));
                }
                Boundary::FollowerPressure { group, magnitude } => {
                    for f in mesh.faces.iter().filter(|f| f.group == group) {
                        let mut key = [f.nodes[0], f.nodes[1], f.nodes[2]];
                        key.sort_unstable();
                        let e = *owner.get(&key).ok_or_else(|| Error::Mesh {
                            path: "mesh".into(),
                            message: format!(
                                "a face of group {:?} is not a face of any tetrahedron",
                                mesh.groups[group].name
                            ),
                        })?;
                        let x: [Vector3<f64>; 6] = std::array::from_fn(|a| mesh.nodes[f.nodes[a]]);
                        let (_, da) = face_point(&x, &nalgebra::Vector2::new(1.0 / 3.0, 1.0 / 3.0));
                        let centre = (x[0] + x[1] + x[2]) / 3.0;
                        let inside = mesh.tets[e][..4]
                            .iter()
                            .fold(Vector3::zeros(), |s, &c| s + mesh.nodes[c])
                            / 4.0;
                        let sign = if da.dot(&(centre - inside)) >= 0.0 {
                            1.0
                        } else {
                            -1.0
                        };
                        loads.follower.push((f.nodes, sign, magnitude, group));
                    }
                }
                Boundary::NormalFlux { group, magnitude } => {
                    let mut unit = vec![0.0; n];
                    for f in mesh.faces.iter().filter(|f| f.group == group) {
                        let x: [Vector3<f64>; 6] = std::array::from_fn(|a| mesh.nodes[f.nodes[a]]);
                        for (s, w) in tq.iter().zip(&tw) {
                            let (_, da) = face_point(&x, s);
                            let l = [1.0 - s.x - s.y, s.x, s.y]; // P1 on the face corners
                            for c in 0..3 {
                                if let Some(v) = vertex_of[f.nodes[c]] {
                                    unit[n_u + v] += w * l[c] * da.norm();
                                }
                            }
                        }
                    }
                    loads.flux.push((unit, magnitude));
                }
                Boundary::NormalPenalty { group, normal } => {
                    for node in mesh.group_nodes(group) {
                        loads.penalty.push((node, normal, group));
                    }
                }
                Boundary::Platen {
                    group,
                    axis,
                    bonded,
                    control,
                    value,
                    curve,
                } => {
                    let nodes = mesh.group_nodes(group);
                    for &node in &nodes {
                        for i in (0..3).filter(|&i| bonded && i != axis) {
                            fixed[3 * node + i] = Some(0.0);
                        }
                    }
                    match control {
                        PlatenControl::Displacement => {
                            for &node in &nodes {
                                fixed[3 * node + axis] = Some(value);
                                loads.fixed_curve[3 * node + axis] = curve;
                            }
                        }
                        PlatenControl::Force => {
                            let dofs: Vec<usize> = nodes.iter().map(|&a| 3 * a + axis).collect();
                            if let Some(&first) = dofs.first() {
                                loads.platen_force.push((
                                    first,
                                    Magnitude::Value { value, curve },
                                    group,
                                ));
                                links.push(dofs);
                            }
                        }
                    }
                }
            }
        }
        // A shared unknown cannot also be held: the platen would be both
        // driven by its force and pinned (validation names the boundaries).
        if let Some(i) = links.iter().flatten().find(|&&i| fixed[i].is_some()) {
            let x = mesh.nodes[i / 3];
            return Err(Error::Mesh {
                path: "mesh".into(),
                message: format!(
                    "the node at {} of a force-driven platen is also held along its axis by another boundary",
                    format_mm(&[x.x, x.y, x.z])
                ),
            });
        }
        Self::with_constraints(
            setup,
            geometry,
            vertex_of,
            vertex_nodes,
            fixed,
            links,
            loads,
        )
    }

    /// A problem whose prescribed unknowns are given explicitly (the
    /// boundary conditions still supply the loads): for patch tests and
    /// manufactured solutions that constrain interior nodes.
    pub fn new_with_constraints(
        setup: Setup3d,
        fixed: impl Fn(usize, &Self) -> Option<f64>,
    ) -> Result<Self> {
        let base = Self::new(setup)?;
        let fixed: Vec<Option<f64>> = (0..base.n).map(|i| fixed(i, &base)).collect();
        let Self {
            setup,
            geometry,
            vertex_of,
            vertex_nodes,
            links,
            loads,
            ..
        } = base;
        Self::with_constraints(
            setup,
            geometry,
            vertex_of,
            vertex_nodes,
            fixed,
            links,
            loads,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn with_constraints(
        setup: Setup3d,
        geometry: Vec<ElementGeometry>,
        vertex_of: Vec<Option<usize>>,
        vertex_nodes: Vec<usize>,
        fixed: Vec<Option<f64>>,
        links: Vec<Vec<usize>>,
        loads: Loads,
    ) -> Result<Self> {
        let mesh = &setup.mesh;
        let nn = mesh.nodes.len();
        let n_u = 3 * nn;
        let n = fixed.len();
        let mut link_of = vec![usize::MAX; n];
        for (l, dofs) in links.iter().enumerate() {
            for &i in dofs {
                link_of[i] = l;
            }
        }
        let mut link_free = vec![usize::MAX; links.len()];
        let mut free = vec![usize::MAX; n];
        let mut free_first = Vec::new();
        for i in 0..n {
            if fixed[i].is_some() {
                continue;
            }
            match link_of.get(i).copied().filter(|&l| l != usize::MAX) {
                Some(l) if link_free[l] != usize::MAX => free[i] = link_free[l],
                link => {
                    free[i] = free_first.len();
                    if let Some(l) = link {
                        link_free[l] = free[i];
                    }
                    free_first.push(i);
                }
            }
        }
        let n_free = free_first.len();
        let dofs: Vec<[usize; LOCAL_DOFS]> = mesh
            .tets
            .iter()
            .map(|t| {
                let mut d = [0; LOCAL_DOFS];
                for a in 0..10 {
                    for i in 0..3 {
                        d[3 * a + i] = 3 * t[a] + i;
                    }
                }
                for b in 0..4 {
                    d[30 + b] = n_u + vertex_of[t[b]].expect("corner");
                }
                d
            })
            .collect();
        let cliques: Vec<Vec<usize>> = dofs
            .iter()
            .map(|d| {
                d.iter()
                    .map(|&g| free[g])
                    .filter(|&f| f != usize::MAX)
                    .collect()
            })
            .collect();
        let matrix = SparseMatrix::from_cliques(n_free, &cliques);
        let positions: Vec<Vec<u32>> = dofs
            .par_iter()
            .map(|d| {
                let mut pos = vec![u32::MAX; LOCAL_DOFS * LOCAL_DOFS];
                for (lc, &gc) in d.iter().enumerate() {
                    let c = free[gc];
                    if c == usize::MAX {
                        continue;
                    }
                    for (lr, &gr) in d.iter().enumerate() {
                        let r = free[gr];
                        if r != usize::MAX {
                            pos[lc * LOCAL_DOFS + lr] =
                                matrix.position(r, c).expect("in pattern") as u32;
                        }
                    }
                }
                pos
            })
            .collect();
        let volume: f64 = geometry.iter().map(|g| g.volume()).sum();
        let length_scale = volume.cbrt();
        let hm = setup.mixture.solid.hm();
        // Expected pivot signs of the quasi-definite matrix: + for u, − for p.
        let signs = free_first
            .iter()
            .map(|&i| if i < n_u { 1 } else { -1 })
            .collect();
        let layout = crate::solver::linear::Layout {
            free_first: free_first.clone(),
            n_u,
            coordinates: mesh.nodes.iter().map(|x| [x.x, x.y, x.z]).collect(),
            p_cells: dofs.iter().map(|d| [d[30], d[31], d[32], d[33]]).collect(),
            p_cell_volumes: geometry.iter().map(|g| g.volume()).collect(),
        };
        let linear = crate::solver::linear::build(
            setup.controls.linear,
            signs,
            layout,
            &setup.controls.petsc_options,
        )?;
        Ok(Self {
            scale_u: hm * length_scale * length_scale,
            scale_p: volume,
            length_scale,
            setup,
            geometry,
            vertex_of,
            vertex_nodes,
            n_u,
            n,
            fixed,
            free,
            n_free,
            free_first,
            links,
            dofs,
            positions,
            matrix,
            loads,
            linear,
            assembly_seconds: 0.0,
            newton_log: Vec::new(),
            factor_dt: None,
            newton_weights: None,
            linear_fallback: None,
        })
    }

    fn gather(&self, x: &[f64], t: &[usize; 10]) -> [Vector3<f64>; 10] {
        std::array::from_fn(|a| Vector3::new(x[3 * t[a]], x[3 * t[a] + 1], x[3 * t[a] + 2]))
    }

    /// Assemble the full residual at `x` (and the free tangent when asked)
    /// for the step from `x_n` (and `x_nm1`) with `history`, at time `t`.
    pub fn assemble(
        &mut self,
        x: &[f64],
        x_n: &[f64],
        x_nm1: &[f64],
        history: &History,
        t: f64,
        tangent: bool,
    ) -> std::result::Result<Vec<f64>, SolveFailure> {
        let clock = std::time::Instant::now();
        let kind = match (tangent, self.setup.controls.linear) {
            (false, _) => Tangent::None,
            (true, LinearKind::Lu | LinearKind::Petsc) => Tangent::Consistent,
            (true, LinearKind::Ldlt) => Tangent::Symmetric,
        };
        let mesh = &self.setup.mesh;
        let mut r = vec![0.0; self.n];
        if tangent {
            self.matrix.values.iter_mut().for_each(|v| *v = 0.0);
        }
        // Fixed-size chunks computed in parallel, scattered in element
        // order: the same sums in the same order on every run.
        const CHUNK: usize = 512;
        let ne = mesh.tets.len();
        let mut start = 0;
        while start < ne {
            let end = (start + CHUNK).min(ne);
            let results: Vec<_> = (start..end)
                .into_par_iter()
                .map(|e| {
                    let t = &mesh.tets[e];
                    let u = self.gather(x, t);
                    let un = self.gather(x_n, t);
                    let unm1 = self.gather(x_nm1, t);
                    let p: [f64; 4] = std::array::from_fn(|b| x[self.dofs[e][30 + b]]);
                    kernel(
                        self.setup.mixture_of(e),
                        &self.geometry[e],
                        &u,
                        &p,
                        &un,
                        &unm1,
                        history,
                        kind,
                    )
                    .map_err(|(qp, j)| SolveFailure::Compaction {
                        element: mesh.tet_ids[e],
                        qp,
                        j,
                        at: corner_centroid(mesh, t),
                    })
                })
                .collect();
            for (k, res) in results.into_iter().enumerate() {
                let e = start + k;
                let (re, ke) = res?;
                for (l, &g) in self.dofs[e].iter().enumerate() {
                    r[g] += re[l];
                }
                if let Some(ke) = ke {
                    scatter(&mut self.matrix.values, &self.positions[e], &ke);
                }
            }
            start = end;
        }
        // External loads: R_u −= T(t) ∫ N direction dA; R_p += Δt ∫ ψ Q̄(t) dA.
        for (unit, m, _) in &self.loads.traction {
            let s = self.magnitude(*m, t, 1.0);
            r.iter_mut().zip(unit).for_each(|(ri, ui)| *ri -= s * ui);
        }
        for (unit, m) in &self.loads.flux {
            let s = self.magnitude(*m, t, 1.0) * history.dt_eff;
            r.iter_mut().zip(unit).for_each(|(ri, ui)| *ri += s * ui);
        }
        // A platen's force acts on its one shared unknown (`free_residual`
        // sums the rows that share it).
        for &(i, m, _) in &self.loads.platen_force {
            r[i] -= self.magnitude(m, t, 1.0);
        }
        // Follower pressure on the current surface (see physics::surface).
        let symmetric = self.setup.controls.linear == LinearKind::Ldlt;
        for &(nodes, sign, m, _) in &self.loads.follower {
            let p = self.magnitude(m, t, -1.0);
            let xf: [Vector3<f64>; 6] = std::array::from_fn(|a| {
                mesh.nodes[nodes[a]]
                    + Vector3::new(x[3 * nodes[a]], x[3 * nodes[a] + 1], x[3 * nodes[a] + 2])
            });
            let (rf, kf) = follower_pressure(&xf, p, sign);
            for a in 0..6 {
                for i in 0..3 {
                    r[3 * nodes[a] + i] += rf[3 * a + i];
                }
            }
            if tangent {
                // LDLᵀ needs a symmetric matrix: keep the symmetric part.
                let kf = if symmetric {
                    (kf + kf.transpose()) * 0.5
                } else {
                    kf
                };
                for a in 0..6 {
                    for i in 0..3 {
                        let row = self.free[3 * nodes[a] + i];
                        if row == usize::MAX {
                            continue;
                        }
                        for c in 0..6 {
                            for k in 0..3 {
                                let col = self.free[3 * nodes[c] + k];
                                if col != usize::MAX {
                                    let pos = self
                                        .matrix
                                        .position(row, col)
                                        .expect("face nodes share a tet");
                                    self.matrix.values[pos] += kf[(3 * a + i, 3 * c + k)];
                                }
                            }
                        }
                    }
                }
            }
        }
        // Inclined planes: R += k (n·u) n, K += k n⊗n (the term is positive
        // definite: LU and the quasi-definite LDLᵀ are both unaffected).
        let kp = self.penalty_stiffness();
        for &(node, n, _) in &self.loads.penalty {
            let u = Vector3::new(x[3 * node], x[3 * node + 1], x[3 * node + 2]);
            let un = n.dot(&u);
            for i in 0..3 {
                r[3 * node + i] += kp * un * n[i];
            }
            if tangent {
                for i in 0..3 {
                    for k in 0..3 {
                        let (row, col) = (self.free[3 * node + i], self.free[3 * node + k]);
                        if row != usize::MAX && col != usize::MAX {
                            let pos = self.matrix.position(row, col).expect("one node");
                            self.matrix.values[pos] += kp * n[i] * n[k];
                        }
                    }
                }
            }
        }
        self.assembly_seconds += clock.elapsed().as_secs_f64();
        Ok(r)
    }

    /// The inclined-plane penalty k = 1e6 Hm L (N/m): n·u stays ~1e-6 of
    /// the displacement scale.
    fn penalty_stiffness(&self) -> f64 {
        1e6 * self.scale_u / self.length_scale
    }

    /// The total force (N) the loads of the conditions on `group` apply to
    /// the body at state `x`, time `t`: tractions, follower pressures, a
    /// force-driven platen's force, and an inclined plane's constraint
    /// force (the penalty's). Reactions of held components are not in it:
    /// they are the residual of those rows.
    pub fn applied_force(&self, group: usize, x: &[f64], t: f64) -> Vector3<f64> {
        let mut f = Vector3::zeros();
        for (unit, m, _) in self.loads.traction.iter().filter(|l| l.2 == group) {
            let s = self.magnitude(*m, t, 1.0);
            for (k, v) in unit[..self.n_u].iter().enumerate() {
                f[k % 3] += s * v;
            }
        }
        let mesh = &self.setup.mesh;
        for &(nodes, sign, m, _) in self.loads.follower.iter().filter(|l| l.3 == group) {
            let xf: [Vector3<f64>; 6] = std::array::from_fn(|a| {
                mesh.nodes[nodes[a]]
                    + Vector3::new(x[3 * nodes[a]], x[3 * nodes[a] + 1], x[3 * nodes[a] + 2])
            });
            // the residual carries +rf: the force on the body is −rf
            let (rf, _) = follower_pressure(&xf, self.magnitude(m, t, -1.0), sign);
            for k in 0..18 {
                f[k % 3] -= rf[k];
            }
        }
        for &(i, m, _) in self.loads.platen_force.iter().filter(|l| l.2 == group) {
            f[i % 3] += self.magnitude(m, t, 1.0);
        }
        let kp = self.penalty_stiffness();
        for &(node, n, _) in self.loads.penalty.iter().filter(|l| l.2 == group) {
            let u = Vector3::new(x[3 * node], x[3 * node + 1], x[3 * node + 2]);
            f -= n * (kp * n.dot(&u));
        }
        f
    }

    /// The value of a boundary magnitude at `t`; `load_sign` turns the
    /// `[load]` traction into the quantity (−1 for a follower pressure).
    fn magnitude(&self, m: Magnitude, t: f64, load_sign: f64) -> f64 {
        match m {
            Magnitude::Load => load_sign * self.setup.load.traction(t),
            Magnitude::Value { value, curve: None } => value,
            Magnitude::Value {
                value,
                curve: Some(c),
            } => value * self.setup.curves[c].traction(t),
        }
    }

    /// The residual of each free unknown: the rows of the global unknowns
    /// that share it, summed.
    pub fn free_residual(&self, r: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.n_free];
        for (i, &f) in self.free.iter().enumerate() {
            if f != usize::MAX {
                out[f] += r[i];
            }
        }
        out
    }

    /// Whether free unknown `f` is a pressure.
    fn is_pressure(&self, f: usize) -> bool {
        self.free_first[f] >= self.n_u
    }

    /// Max-norms of the free residual, normalised by the force and volume scales.
    pub fn residual_norms(&self, r: &[f64]) -> (f64, f64) {
        let (mut ru, mut rp) = (0.0f64, 0.0f64);
        for (f, v) in self.free_residual(r).into_iter().enumerate() {
            if self.is_pressure(f) {
                rp = rp.max(v.abs());
            } else {
                ru = ru.max(v.abs());
            }
        }
        (ru / self.scale_u, rp / self.scale_p)
    }

    /// Newton's method for one step, from the initial guess in `x`
    /// (prescribed values already set). Returns the iteration count and
    /// the full residual at the solution (reactions and boundary outflow).
    ///
    /// `NewtonKind::Full` factors the consistent tangent at every
    /// iteration (quadratic convergence). `NewtonKind::Modified` keeps a
    /// factorization, within the step and across steps of the same
    /// Δt_eff, as long as the residual contracts by at least 2× per
    /// iteration, and assembles the tangent only when it refactors.
    ///
    /// Convergence: the normalised residuals below 1e-10 and, when the
    /// time integrator has set `newton_weights`, the last correction below
    /// [`NEWTON_CORRECTION`] of them. The residual test alone is not enough
    /// for p: R_p is a volume per step, and the p that a residual δR_p
    /// leaves undetermined grows like δR_p·h²/(Δt k). In stiff, compacted
    /// states (k0 down 10×) it exceeded the error weight of p, the error
    /// estimator saw Newton noise, and steps shrank to the minimum (Darcy,
    /// γ = 4 kg, at t = 59 s). A residual at round-off (1e-14) also ends
    /// the iteration, so the test can always be met.
    ///
    /// When LDLᵀ or the PETSc Krylov solver fails (a pivot lost, an
    /// inaccurate solve, no convergence), the run goes on
    /// with LU of the consistent tangent from the same iterate: the symmetric
    /// approximation is what failed, not necessarily the step.
    pub fn newton(
        &mut self,
        x: &mut [f64],
        x_n: &[f64],
        x_nm1: &[f64],
        history: &History,
        t: f64,
    ) -> std::result::Result<(usize, Vec<f64>), SolveFailure> {
        let tol = 1e-10;
        let modified = self.setup.controls.newton == NewtonKind::Modified;
        let max = if modified {
            2 * self.setup.controls.max_newton
        } else {
            self.setup.controls.max_newton
        };
        let mut log = Vec::new();
        // The p-block of the tangent scales with Δt_eff: a factorization from
        // a step of very different size is too poor to keep (the contraction
        // test below catches the rest).
        if self
            .factor_dt
            .is_some_and(|dt| !(0.7..=1.4).contains(&(history.dt_eff / dt)))
        {
            self.factor_dt = None;
        }
        if !modified {
            self.factor_dt = None;
        }
        let mut need_tangent = self.factor_dt.is_none();
        let mut r = self.assemble(x, x_n, x_nm1, history, t, need_tangent)?;
        // weighted size of the last correction (none yet)
        let mut correction = if self.newton_weights.is_some() {
            f64::INFINITY
        } else {
            0.0
        };
        for it in 0..=max {
            let (nu, np) = self.residual_norms(&r);
            log.push((nu, np));
            self.newton_log = log.clone();
            if (nu < tol && np < tol && correction <= NEWTON_CORRECTION)
                || (nu < 1e-14 && np < 1e-14)
            {
                return Ok((it, r));
            }
            if it == max {
                break;
            }
            if need_tangent {
                if let Err(e) = self.linear.factor(&self.matrix) {
                    self.fall_back_to_lu(&e.to_string())?;
                    r = self.assemble(x, x_n, x_nm1, history, t, true)?;
                    continue;
                }
                self.factor_dt = Some(history.dt_eff);
            }
            // The symmetric tangent has its p rows negated: so is their right-hand side.
            let p_sign = if self.setup.controls.linear == LinearKind::Ldlt {
                -1.0
            } else {
                1.0
            };
            let rhs: Vec<f64> = self
                .free_residual(&r)
                .into_iter()
                .enumerate()
                .map(|(f, v)| if self.is_pressure(f) { -p_sign * v } else { -v })
                .collect();
            let dx = match self.linear.solve(&self.matrix, &rhs) {
                Ok(dx) => dx,
                Err(e) => {
                    self.fall_back_to_lu(&e.to_string())?;
                    r = self.assemble(x, x_n, x_nm1, history, t, true)?;
                    need_tangent = true;
                    continue;
                }
            };
            // Backtracking line search on the normalised residual.
            let merit = nu.max(np);
            let mut alpha = 1.0;
            let base = x.to_vec();
            let mut accepted = None;
            for _ in 0..5 {
                for i in 0..self.n {
                    let f = self.free[i];
                    if f != usize::MAX {
                        x[i] = base[i] + alpha * dx[f];
                    }
                }
                // Full Newton assembles the next tangent with each trial (the
                // accepted one is the one it factors next).
                match self.assemble(x, x_n, x_nm1, history, t, !modified) {
                    Ok(rn) => {
                        let (a, b) = self.residual_norms(&rn);
                        if a.max(b) < merit || alpha < 0.1 {
                            accepted = Some((rn, a.max(b)));
                            break;
                        }
                    }
                    Err(SolveFailure::Compaction { .. }) if alpha > 0.1 => {}
                    Err(e) => return Err(e),
                }
                alpha *= 0.5;
            }
            let Some((rn, new_merit)) = accepted else {
                return Err(SolveFailure::NoConvergence { history: log });
            };
            if let Some((wu, wp)) = self.newton_weights {
                correction = (0..self.n_free)
                    .map(|f| {
                        let w = if self.is_pressure(f) { wp } else { wu };
                        (alpha * dx[f]).abs() / w
                    })
                    .fold(0.0, f64::max);
            }
            r = rn;
            if modified {
                // A slow contraction means the kept tangent is stale.
                need_tangent = new_merit > 0.5 * merit;
                if need_tangent {
                    r = self.assemble(x, x_n, x_nm1, history, t, true)?;
                }
            }
        }
        self.factor_dt = None;
        Err(SolveFailure::NoConvergence { history: log })
    }

    /// LDLᵀ or the PETSc Krylov solver failed: switch to LU of the
    /// consistent tangent for the rest of the run (an error if the run
    /// already uses LU).
    fn fall_back_to_lu(&mut self, why: &str) -> std::result::Result<(), SolveFailure> {
        if self.setup.controls.linear == LinearKind::Lu {
            return Err(SolveFailure::Linear(why.to_string()));
        }
        self.setup.controls.linear = LinearKind::Lu;
        let stats = self.linear.stats().clone();
        self.linear = crate::solver::linear::faer(LinearKind::Lu, Vec::new());
        *self.linear.stats_mut() = stats;
        self.factor_dt = None;
        self.linear_fallback = Some(why.to_string());
        Ok(())
    }

    /// The smallest J at any quadrature point of the state `x` (J ≤ 0
    /// included), for the diagnosis of a failed run.
    pub fn smallest_j(&self, x: &[f64]) -> SmallestJ {
        let mesh = &self.setup.mesh;
        (0..mesh.tets.len())
            .into_par_iter()
            .map(|e| {
                let t = &mesh.tets[e];
                let u = self.gather(x, t);
                let (qp, j) = self.geometry[e]
                    .points
                    .iter()
                    .enumerate()
                    .map(|(q, g)| (q, deformation_gradient(&u, &g.grad_u).determinant()))
                    .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
                SmallestJ {
                    element: mesh.tet_ids[e],
                    qp,
                    j,
                    at: corner_centroid(mesh, t),
                }
            })
            .reduce_with(|a, b| if b.j < a.j { b } else { a })
            .expect("a mesh has elements")
    }

    /// Set prescribed unknowns to their values at time `t`.
    pub fn apply_prescribed(&self, x: &mut [f64], t: f64) {
        for (i, f) in self.fixed.iter().enumerate() {
            if let Some(v) = f {
                x[i] = match self.loads.fixed_curve.get(i).copied().flatten() {
                    Some(c) => v * self.setup.curves[c].traction(t),
                    None => *v,
                };
            }
        }
    }
}

/// Centroid of a tetrahedron's corners (m).
fn corner_centroid(mesh: &Mesh, t: &[usize; 10]) -> [f64; 3] {
    let c = t[..4]
        .iter()
        .fold(Vector3::zeros(), |s, &i| s + mesh.nodes[i])
        / 4.0;
    [c.x, c.y, c.z]
}

fn scatter(values: &mut [f64], pos: &[u32], ke: &LocalMatrix) {
    for c in 0..LOCAL_DOFS {
        for r in 0..LOCAL_DOFS {
            let p = pos[c * LOCAL_DOFS + r];
            if p != u32::MAX {
                values[p as usize] += ke[(r, c)];
            }
        }
    }
}
