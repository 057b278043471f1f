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

use super::element::{
    deformation_gradient, history_volumes, kernel_into, History, LocalMatrix, Tangent, LOCAL_DOFS,
};
use crate::error::{Error, Result};
use crate::fe::dofs::{element_u, P_NODES, U_DOFS};
use crate::fe::geometry::MeshGeometry;
use crate::fe::ElementGeometry;
use crate::load::LoadCurve;
use crate::material::Mixture;
use crate::mesh::Mesh;
use crate::solver::linear::LinearSolver;
use crate::solver::sparse::LinearKind;
use crate::solver::sparse::SparseMatrix;
use nalgebra::Vector3;
use rayon::prelude::*;

pub use crate::bc::{Boundary, Magnitude, PlatenControl};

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
    /// keep each element's quadrature geometry and matrix positions
    /// (`None`: if they take at most [`KEEP_ELEMENT_DATA_BYTES`]); the
    /// tests set it both ways to see the same results
    pub keep_element_data: Option<bool>,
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

/// The slowest drained element of a mesh ([`Setup3d::drained_layer`]).
#[derive(Clone, Debug)]
pub struct DrainedLayer {
    /// h²/(k0R Hm) (s)
    pub tau: f64,
    /// its thickness across the drained face (m)
    pub h: f64,
    /// the drained group it is on
    pub group: String,
    /// the centre of that element (m)
    pub at: Vector3<f64>,
}

impl DrainedLayer {
    /// From when the rows are the tissue's, not the mesh's (s).
    pub fn resolved_from(&self) -> f64 {
        10.0 * self.tau
    }

    /// The sentence `check` and `run` print for a run to `t_end`.
    ///
    /// DESIGN: the bound is the slowest element's, where it is: on the
    /// indentation mesh the far rim's coarse elements (1 mm) put it at
    /// 2,619 s, past t_end, while the reaction under the punch, which the
    /// bound does not concern, matches Hayes's limits (the user trial of
    /// 2026-12-20 read the sentence as voiding the verified case).
    pub fn describe(&self, t_end: f64) -> String {
        use crate::app::units::sig4;
        let when = if self.resolved_from() >= t_end {
            format!(
                "only from t ≈ {} s, after t_end = {} s: through the whole run the flow through \
                 it",
                sig4(self.resolved_from()),
                sig4(t_end)
            )
        } else {
            format!(
                "from t ≈ {} s; earlier, the flow through it",
                sig4(self.resolved_from())
            )
        };
        format!(
            "u_top and the outflow through \"{}\" {when} is the mesh's, not the tissue's \
             (10 h²/(k0R Hm), h = {} µm: its thickest element, at ({}, {}, {}) m; other \
             quantities, such as a platen's reaction, are not bound by this): refine there to \
             see earlier",
            self.group,
            sig4(1e6 * self.h),
            sig4(self.at.x),
            sig4(self.at.y),
            sig4(self.at.z)
        )
    }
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

    /// The time `t` with the case's curves, for the boundary magnitudes.
    pub fn clock(&self, t: f64) -> crate::bc::Clock<'_> {
        crate::bc::Clock {
            t,
            load: &self.load,
            curves: &self.curves,
        }
    }

    /// What loads the sample at time `t`, for a failure's message: the
    /// `[load]` if a boundary follows it, and every other nonzero
    /// prescribed traction, pressure, displacement and platen (a
    /// compaction driven by a platen was said to happen "under the load
    /// T = 0", the user trial of 2026-12-20).
    pub fn drive_at(&self, t: f64) -> String {
        let clock = self.clock(t);
        let name = |g: usize| &self.mesh.groups[g].name;
        let axis = ["x", "y", "z"];
        let mut parts = Vec::new();
        if self.boundaries.iter().any(Boundary::follows_load) {
            parts.push(format!("the load T = {:.4e} Pa", self.load.traction(t)));
        }
        for b in &self.boundaries {
            match *b {
                Boundary::Traction {
                    group,
                    magnitude: m @ Magnitude::Value { .. },
                    ..
                } => parts.push(format!(
                    "a traction of {:.4e} Pa on \"{}\"",
                    clock.magnitude(m, 1.0),
                    name(group)
                )),
                Boundary::FollowerPressure {
                    group,
                    magnitude: m @ Magnitude::Value { .. },
                } => parts.push(format!(
                    "a pressure of {:.4e} Pa on \"{}\"",
                    clock.magnitude(m, 1.0),
                    name(group)
                )),
                Boundary::Displacement {
                    group,
                    components,
                    value,
                    curve,
                } => {
                    for a in (0..3).filter(|&a| components[a] && value[a] != 0.0) {
                        parts.push(format!(
                            "u_{} = {:.4e} m on \"{}\"",
                            axis[a],
                            clock.scaled(value[a], curve),
                            name(group)
                        ));
                    }
                }
                Boundary::Platen {
                    group,
                    axis: a,
                    control,
                    value,
                    curve,
                    ..
                } => parts.push(match control {
                    PlatenControl::Displacement => format!(
                        "the platen on \"{}\" at u_{} = {:.4e} m",
                        name(group),
                        axis[a],
                        clock.scaled(value, curve)
                    ),
                    PlatenControl::Force => format!(
                        "the platen on \"{}\" with force_{} = {:.4e} N",
                        name(group),
                        axis[a],
                        clock.scaled(value, curve)
                    ),
                }),
                _ => {}
            }
        }
        if parts.is_empty() {
            "with no load or displacement applied".to_string()
        } else {
            format!("under {}", parts.join(", "))
        }
    }

    /// How early the mesh resolves consolidation at its drained faces.
    ///
    /// DESIGN: a drained face starts a boundary layer √(k0R Hm t) thick;
    /// until it spans a few elements the discrete pressure cannot follow
    /// it, whatever the time step. On the shipped cylinder (24 µm top
    /// elements, τ = h²/(k0R Hm) = 0.014 s) u_top was 22% above the
    /// converged column at 0.02 s, 0.6% at 0.2 s and 0.15% at 1 s, and
    /// smaller first steps made the early rows worse, not better (400% at
    /// 8e-5 s): the error is the mesh's. This is for the drained group
    /// `top`, whose flow the 1D-comparable columns (u_top, the outflow)
    /// integrate: 10 τ of its slowest element (the thickest across its
    /// face, for its k0R and Hm). Elsewhere a boundary layer weighs less
    /// (the unconfined disc's force is within 0.3% of Armstrong's from 1 s,
    /// at 0.14 τ of its drained rim), so no general bound is claimed.
    pub fn drained_layer(&self) -> Option<DrainedLayer> {
        let mesh = &self.mesh;
        let top = mesh.group("top", 2)?;
        let drained: Vec<usize> = self
            .boundaries
            .iter()
            .filter_map(|b| match *b {
                Boundary::Pressure { group, .. } if group == top => Some(group),
                _ => None,
            })
            .collect();
        if drained.is_empty() {
            return None;
        }
        let tet_of = mesh.face_owners();
        let mut slowest: Option<DrainedLayer> = None;
        for face in mesh.faces.iter().filter(|f| drained.contains(&f.group)) {
            let Some(&e) = tet_of.get(&face.key()) else {
                continue;
            };
            let x = |i: usize| mesh.nodes[face.nodes[i]];
            let area = 0.5 * (x(1) - x(0)).cross(&(x(2) - x(0))).norm();
            let volume = crate::mesh::corner_volume(mesh, &mesh.tets[e]).abs();
            if area <= 0.0 {
                continue;
            }
            let h = 3.0 * volume / area;
            let centre = (0..4)
                .map(|a| mesh.nodes[mesh.tets[e][a]])
                .sum::<Vector3<f64>>()
                / 4.0;
            let m = self.mixture_of(e);
            let k0 = m.conductivity.k0R.at_element(e, &centre);
            let tau = h * h / (k0 * m.solid.hm());
            if slowest.as_ref().map_or(true, |s| tau > s.tau) {
                slowest = Some(DrainedLayer {
                    tau,
                    h,
                    group: mesh.groups[face.group].name.clone(),
                    at: centre,
                });
            }
        }
        slowest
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
    /// the linear solver cannot get the memory it needs (no smaller step
    /// or other solver will mend it)
    Resources(String),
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
            SolveFailure::Linear(s) | SolveFailure::Resources(s) => f.write_str(s),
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
    /// the element's index in the mesh (`element` is its gmsh id)
    pub index: usize,
    pub qp: usize,
    pub j: f64,
    /// the deformation gradient there
    pub f: nalgebra::Matrix3<f64>,
    /// centroid of the element's corners (reference configuration, m)
    pub at: [f64; 3],
}

/// The discrete problem on a mesh.
pub struct Problem3d {
    pub setup: Setup3d,
    pub geometry: MeshGeometry,
    /// vertex (P1) index of each node, if it is a corner
    pub vertex_of: Vec<Option<usize>>,
    pub vertex_nodes: Vec<usize>,
    pub n_u: usize,
    pub n: usize,
    /// free index of each global unknown (usize::MAX if prescribed);
    /// the unknowns of a force-driven platen share one
    free: Vec<usize>,
    pub n_free: usize,
    /// the first global unknown of each free index (it tells u from p)
    free_first: Vec<usize>,
    /// the 34 global unknowns of each element
    dofs: Vec<[usize; LOCAL_DOFS]>,
    /// value positions of each own element's 34×34 block (u32::MAX: not
    /// free), if kept (see [`KEEP_ELEMENT_DATA_BYTES`])
    positions: Vec<Vec<u32>>,
    /// an assembly chunk's positions, where they are not kept
    chunk_positions: Vec<u32>,
    /// one element matrix per element of an assembly chunk, kept across
    /// assemblies (see [`Problem3d::assemble`])
    element_matrices: Vec<LocalMatrix>,
    /// The step's `J_hist` at every quadrature point of the own elements
    /// (`history_stride` each, in `own_elements` order), worked out once
    /// per step by `newton` for the assemblies of its iterations.
    history_volumes: Vec<f64>,
    history_stride: usize,
    pub matrix: SparseMatrix,
    /// what the boundary conditions hold (values, curves, shared unknowns)
    constraints: crate::bc::Constraints,
    /// what they add to the system (loads, follower pressures, penalties)
    operators: crate::bc::Operators,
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
    /// the contraction rate the held factorization showed in Newton
    /// (`solver::newton::Converged::rate`), once measured
    factor_rate: Option<f64>,
    /// the time integrator's error weights (u in m, p in Pa): when set,
    /// Newton also requires its last correction to be below
    /// `NEWTON_CORRECTION` of them (see [`Problem3d::newton`])
    pub newton_weights: Option<(f64, f64)>,
    /// why LDLᵀ was replaced by LU during the run, if it was
    pub linear_fallback: Option<String>,
    /// the processes of the run, and the elements this one assembles
    /// (all of them in a serial run; see `crate::parallel`)
    pub world: crate::parallel::World,
    pub own_elements: Vec<usize>,
    /// how the elements were split in an MPI run (`None` in one process)
    pub partition: Option<crate::parallel::Partition>,
    /// the tangent values this rank exchanges with the others in an MPI
    /// run (`None` in one process), and the rank owning each free
    /// unknown's row (PETSc's split, `Layout::node_owner`)
    pub interface: Option<crate::parallel::Interface>,
    row_owner: Vec<u32>,
    /// the nonzeros of the whole matrix (`matrix` holds this rank's share
    /// in an MPI run)
    pub nonzeros: usize,
}

/// Elements assembled in parallel between two in-order scatters.
const CHUNK: usize = 512;

/// Each element's quadrature geometry and the positions of its matrix
/// entries are kept when they take at most this (bytes; 10.2 KB an element
/// with the degree-5 rule, so up to about 97,800 elements; 54.6 KB with
/// the degree-7 check, about 18,300); otherwise they are worked out again at each assembly,
/// so that the 10⁶-unknown cylinder (226,722 elements: 2.3 GB kept) fits
/// its 11.3 GB factor within 16 GiB. Keeping them saves a fifth of the
/// assembly's time (the 29k cylinder's 100 s run, two alternated pairs:
/// assembly 15.8–16.2 s kept, 20.0–21.2 s worked out, on a slow day), and
/// the 300k cylinder (57,204 elements) keeps them; the results are the same
/// either way, bit for bit (`MeshGeometry`, `tests/determinism_3d.rs`).
const KEEP_ELEMENT_DATA_BYTES: usize = 1_000_000_000;

/// The tetrahedron rule of `controls`: degree 5 by default; a degree-7
/// collapsed rule checks it (tests/quadrature_3d.rs).
fn quadrature_rule(controls: &Controls) -> crate::fe::geometry::Rule {
    match controls.quadrature_degree {
        7 => crate::fe::quadrature::tet_collapsed(5),
        _ => crate::fe::quadrature::tet_degree5(),
    }
}

/// Whether a run keeps its elements' quadrature geometry and matrix
/// positions (`Controls::keep_element_data`, else by their size against
/// [`KEEP_ELEMENT_DATA_BYTES`]), and the bytes they take if kept, for
/// `elements` elements.
pub fn element_data(controls: &Controls, elements: usize) -> (bool, usize) {
    let points = quadrature_rule(controls).1.len();
    let per_element = points * std::mem::size_of::<crate::fe::QuadPoint>()
        + LOCAL_DOFS * LOCAL_DOFS * std::mem::size_of::<u32>();
    let bytes = elements * per_element;
    let keep = controls
        .keep_element_data
        .unwrap_or(bytes <= KEEP_ELEMENT_DATA_BYTES);
    (keep, bytes)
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

impl Problem3d {
    pub fn new(setup: Setup3d) -> Result<Self> {
        let mesh = &setup.mesh;
        let nn = mesh.nodes.len();
        let rule = quadrature_rule(&setup.controls);
        let geometry = MeshGeometry::new(mesh, rule).map_err(|e| Error::Mesh {
            path: "mesh".into(),
            message: format!(
                "element {} has an inverted curved geometry (negative Jacobian at a quadrature point)",
                mesh.tet_ids[e]
            ),
        })?;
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
        let numbering = crate::bc::Numbering {
            n_u,
            n,
            vertex_of: &vertex_of,
        };
        let (constraints, operators) = crate::bc::resolve(mesh, &setup.boundaries, numbering)?;
        Self::with_constraints(
            setup,
            geometry,
            vertex_of,
            vertex_nodes,
            constraints,
            operators,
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
            mut constraints,
            operators,
            ..
        } = base;
        constraints.fixed = fixed;
        Self::with_constraints(
            setup,
            geometry,
            vertex_of,
            vertex_nodes,
            constraints,
            operators,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn with_constraints(
        setup: Setup3d,
        geometry: MeshGeometry,
        vertex_of: Vec<Option<usize>>,
        vertex_nodes: Vec<usize>,
        constraints: crate::bc::Constraints,
        mut operators: crate::bc::Operators,
    ) -> Result<Self> {
        let fixed = &constraints.fixed;
        let links = &constraints.links;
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
                for a in 0..crate::fe::dofs::U_NODES {
                    for i in 0..3 {
                        d[3 * a + i] = 3 * t[a] + i;
                    }
                }
                for b in 0..P_NODES {
                    d[U_DOFS + b] = n_u + vertex_of[t[b]].expect("corner");
                }
                d
            })
            .collect();
        let world = crate::parallel::world();
        let (own_elements, node_owner, partition) = if world.size > 1 {
            let partition = crate::parallel::partition(mesh)?;
            let part = &partition.parts;
            let owner = crate::mesh::partition::node_owners(mesh, part);
            let own: Vec<usize> = (0..mesh.tets.len())
                .filter(|&e| part[e] as usize == world.rank)
                .collect();
            (own, owner, Some(partition))
        } else {
            ((0..mesh.tets.len()).collect(), Vec::new(), None)
        };
        // A row belongs to the rank of its node, as PETSc's rows do
        // (`solver::petsc`, Map::new): a u row to its node's, a pressure
        // row to its vertex's.
        let row_owner: Vec<u32> = if world.size > 1 {
            free_first
                .iter()
                .map(|&g| {
                    let node = if g < n_u {
                        g / 3
                    } else {
                        vertex_nodes[g - n_u]
                    };
                    node_owner[node]
                })
                .collect()
        } else {
            Vec::new()
        };
        // The pattern this rank holds: every element's in one process; in
        // an MPI run the elements that add to its own rows (its own and the
        // others' along its interface), so that each rank keeps its share
        // of the matrix and the whole sums of its rows fit in it.
        let me = world.rank as u32;
        let held: Vec<usize> = match &partition {
            None => (0..mesh.tets.len()).collect(),
            Some(p) => (0..mesh.tets.len())
                .filter(|&e| {
                    p.parts[e] == me
                        || dofs[e]
                            .iter()
                            .any(|&g| free[g] != usize::MAX && row_owner[free[g]] == me)
                })
                .collect(),
        };
        // Each rank keeps the data of the elements it assembles.
        let mut geometry = geometry;
        let (keep, _) = element_data(&setup.controls, mesh.tets.len());
        if keep {
            geometry.keep(mesh, &own_elements);
        }
        let (matrix, positions) = element_pattern(n_free, &dofs, &free, &held, &own_elements, keep);
        let interface = partition
            .as_ref()
            .map(|p| {
                let cliques: Vec<Vec<usize>> = dofs.iter().map(|d| free_clique(d, &free)).collect();
                crate::parallel::Interface::new(world, &p.parts, &cliques, &matrix, &row_owner)
            })
            .transpose()?;
        // Each row is whole on the rank that owns it: the whole matrix's
        // count is the sum of the ranks' own rows'.
        let nonzeros = if world.size > 1 {
            let own = (0..matrix.nnz())
                .filter(|&k| row_owner[matrix.row_idx()[k]] == me)
                .count();
            crate::parallel::sum_one(own as f64)? as usize
        } else {
            matrix.nnz()
        };
        let volume: f64 = geometry.volumes().iter().sum();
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
            p_cells: dofs
                .iter()
                .map(|d| std::array::from_fn(|b| d[U_DOFS + b]))
                .collect(),
            p_cell_volumes: geometry.volumes().to_vec(),
            pressure_nodes: vertex_nodes.clone(),
            node_owner,
        };
        let linear = crate::solver::linear::build(
            setup.controls.linear,
            signs,
            layout,
            &setup.controls.petsc_options,
        )?;
        let scale_u = hm * length_scale * length_scale;
        // The inclined-plane penalty k = 1e6 Hm L (N/m): n·u stays ~1e-6 of
        // the displacement scale.
        operators.penalty.stiffness = 1e6 * scale_u / length_scale;
        Ok(Self {
            scale_u,
            scale_p: volume,
            length_scale,
            setup,
            geometry,
            vertex_of,
            vertex_nodes,
            n_u,
            n,
            free,
            n_free,
            free_first,
            dofs,
            positions,
            chunk_positions: Vec::new(),
            element_matrices: Vec::new(),
            history_volumes: Vec::new(),
            history_stride: 0,
            matrix,
            constraints,
            operators,
            linear,
            assembly_seconds: 0.0,
            newton_log: Vec::new(),
            factor_dt: None,
            factor_rate: None,
            newton_weights: None,
            linear_fallback: None,
            world,
            own_elements,
            partition,
            interface,
            row_owner,
            nonzeros,
        })
    }

    /// Assemble the full residual at `x` (and the free tangent when asked)
    /// for the step with `history` at time `t`, whose past states went into
    /// `fill_history_volumes` (`newton` calls it once per step).
    fn assemble(
        &mut self,
        x: &[f64],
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
        // order: the same sums in the same order on every run. Each element
        // of a chunk writes its matrix into the problem's chunk buffer, so
        // assembly allocates nothing per element. In an MPI run this rank
        // assembles its own elements, and the sums are added up below.
        let own = std::mem::take(&mut self.own_elements);
        let ne = own.len();
        let mut buffer = std::mem::take(&mut self.element_matrices);
        let mut chunk_positions = std::mem::take(&mut self.chunk_positions);
        if tangent && buffer.len() < CHUNK.min(ne) {
            buffer.resize(CHUNK.min(ne), LocalMatrix::zeros());
        }
        let mut start = 0;
        let mut outcome = Ok(());
        while start < ne && outcome.is_ok() {
            let end = (start + CHUNK).min(ne);
            let this = &*self;
            let element = |g: &mut ElementGeometry, i: usize, k: Option<&mut LocalMatrix>| {
                let e = own[i];
                let t = &mesh.tets[e];
                let u = element_u(x, t);
                let p: [f64; P_NODES] = std::array::from_fn(|b| x[this.dofs[e][U_DOFS + b]]);
                let nq = this.history_stride;
                kernel_into(
                    this.setup.mixture_of(e),
                    e,
                    this.geometry.element(mesh, e, g),
                    &u,
                    &p,
                    &this.history_volumes[i * nq..(i + 1) * nq],
                    history.dt_eff,
                    kind,
                    k,
                )
                .map_err(|(qp, j)| SolveFailure::Compaction {
                    element: mesh.tet_ids[e],
                    qp,
                    j,
                    at: corner_centroid(mesh, t),
                })
            };
            let residuals: Vec<_> = if tangent {
                (start..end)
                    .into_par_iter()
                    .zip(buffer[..end - start].par_iter_mut())
                    .map_init(ElementGeometry::empty, |g, (i, k)| element(g, i, Some(k)))
                    .collect()
            } else {
                (start..end)
                    .into_par_iter()
                    .map_init(ElementGeometry::empty, |g, i| element(g, i, None))
                    .collect()
            };
            for (k, res) in residuals.into_iter().enumerate() {
                let e = own[start + k];
                let re = match res {
                    Ok(re) => re,
                    Err(f) => {
                        outcome = Err(f);
                        break;
                    }
                };
                for (l, &g) in self.dofs[e].iter().enumerate() {
                    r[g] += re[l];
                }
            }
            if tangent && outcome.is_ok() {
                let block = LOCAL_DOFS * LOCAL_DOFS;
                if self.positions.is_empty() {
                    chunk_positions.resize(CHUNK * block, u32::MAX);
                    let (matrix, free, dofs) = (&self.matrix, &self.free, &self.dofs);
                    chunk_positions
                        .par_chunks_mut(block)
                        .zip(&own[start..end])
                        .for_each(|(out, &e)| element_positions(matrix, free, &dofs[e], out));
                    scatter(
                        &mut self.matrix.values,
                        |k| &chunk_positions[k * block..(k + 1) * block],
                        &buffer[..end - start],
                    );
                } else {
                    let (positions, elements) = (&self.positions, &own[start..end]);
                    scatter(
                        &mut self.matrix.values,
                        |k| &positions[elements[k]],
                        &buffer[..end - start],
                    );
                }
            }
            start = end;
        }
        self.element_matrices = buffer;
        self.chunk_positions = chunk_positions;
        self.own_elements = own;
        if self.world.size > 1 {
            agree_on_elements(&mut outcome, self.world)?;
        }
        outcome?;
        // The boundary operators (bc/): loads, fluxes, a platen's force on
        // its shared unknown (`free_residual` sums the rows that share it),
        // follower pressures and inclined planes. Rank 0 adds them once.
        let time = self.setup.clock(t);
        let root = self.world.is_root();
        if root {
            self.operators
                .residual(mesh, x, &time, history.dt_eff, &mut r);
        }
        // In an MPI run PETSc's solver needs each rank's own rows only:
        // the interface values are exchanged and each rank adds the
        // boundary operators' entries of its own rows. A direct solver
        // (the LU an MPI run falls back to) needs the whole matrix on every
        // rank: the element sums are added up everywhere and rank 0 adds
        // the operators once.
        let exchange = self
            .interface
            .as_ref()
            .filter(|_| self.setup.controls.linear == LinearKind::Petsc);
        if tangent && (root || exchange.is_some()) {
            let symmetric = self.setup.controls.linear == LinearKind::Ldlt;
            let mut sink = FreeTangent {
                free: &self.free,
                matrix: &mut self.matrix,
                rows_of: exchange.map(|_| (self.row_owner.as_slice(), self.world.rank as u32)),
            };
            self.operators.tangent(mesh, x, &time, symmetric, &mut sink);
        }
        if self.world.size > 1 {
            let lost = |e: Error| SolveFailure::Linear(e.to_string());
            crate::parallel::sum(&mut r).map_err(lost)?;
            if tangent {
                match exchange {
                    Some(interface) => interface.exchange(&mut self.matrix.values),
                    None => crate::parallel::sum(&mut self.matrix.values),
                }
                .map_err(lost)?;
            }
        }
        self.assembly_seconds += clock.elapsed().as_secs_f64();
        Ok(r)
    }

    /// The step's `J_hist` at the quadrature points of the own elements
    /// (`element::history_volumes`), for every assembly of its Newton
    /// iterations.
    fn fill_history_volumes(&mut self, x_n: &[f64], x_nm1: &[f64], history: &History) {
        let nq = self.geometry.points_per_element();
        let mut out = std::mem::take(&mut self.history_volumes);
        out.resize(self.own_elements.len() * nq, 0.0);
        let (mesh, geometry) = (&self.setup.mesh, &self.geometry);
        out.par_chunks_mut(nq)
            .zip(self.own_elements.par_iter())
            .for_each_init(ElementGeometry::empty, |g, (o, &e)| {
                let t = &mesh.tets[e];
                let (un, unm1) = (element_u(x_n, t), element_u(x_nm1, t));
                history_volumes(geometry.element(mesh, e, g), &un, &unm1, history, o);
            });
        self.history_volumes = out;
        self.history_stride = nq;
    }

    /// The time `t` with the case's curves, for the boundary operators.
    fn clock(&self, t: f64) -> crate::bc::Clock<'_> {
        self.setup.clock(t)
    }

    /// The total force (N) the loads of the conditions on `group` apply to
    /// the body at state `x`, time `t`: tractions, follower pressures, a
    /// force-driven platen's force, and an inclined plane's constraint
    /// force (the penalty's). Reactions of held components are not in it:
    /// they are the residual of those rows.
    pub fn applied_force(&self, group: usize, x: &[f64], t: f64) -> Vector3<f64> {
        self.operators
            .applied_force(&self.setup.mesh, group, x, &self.clock(t))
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
        let modified = self.setup.controls.newton == NewtonKind::Modified;
        let controls = crate::solver::newton::NewtonControls {
            tol: 1e-10,
            max_iterations: if modified {
                2 * self.setup.controls.max_newton
            } else {
                self.setup.controls.max_newton
            },
            modified,
            correction_limit: NEWTON_CORRECTION,
            forcing: Default::default(),
            rate: None,
        };
        // The p-block of the tangent scales with Δt_eff: a factorization from
        // a step of very different size is too poor to keep (the contraction
        // test catches the rest). Within a factor 3 either way: on the
        // 29k cylinder the run took 23 factorizations instead of 44 and
        // 14% less time (three alternated pairs, 34.4–39.7 s against
        // 40.6–45.6 s), the same on the default mesh, for the same errors
        // against 1D. It needed the kept factor's solves to be checked
        // against the matrix it factored (`ScaledLu::solve`): checked
        // against a newer tangent, they failed and sent LDLᵀ runs to LU.
        // PETSc's preconditioner keeps the window of 1.4 its defaults were
        // measured with: its setup costs little beside its solves (4 s
        // against 54 s on the 29k mesh), so keeping it buys less.
        let window = match self.setup.controls.linear {
            LinearKind::Petsc => 1.4,
            LinearKind::Lu | LinearKind::Ldlt => 3.0,
        };
        if self
            .factor_dt
            .is_some_and(|dt| !(1.0 / window..=window).contains(&(history.dt_eff / dt)))
        {
            self.factor_dt = None;
        }
        if !modified {
            self.factor_dt = None;
        }
        let kept = self.factor_dt.is_some();
        self.fill_history_volumes(x_n, x_nm1, history);
        let controls = crate::solver::newton::NewtonControls {
            rate: self.factor_rate.filter(|_| kept),
            ..controls
        };
        let mut log = Vec::new();
        let mut step = ImplicitStep {
            pb: self,
            history,
            t,
        };
        let result = crate::solver::newton::solve(&mut step, x, &controls, kept, &mut log);
        self.newton_log = log;
        result.map(|c| {
            if c.rate.is_some() {
                self.factor_rate = c.rate;
            }
            (c.iterations, c.residual)
        })
    }

    /// LDLᵀ or the PETSc Krylov solver failed: switch to LU of the
    /// consistent tangent for the rest of the run (an error if the run
    /// already uses LU).
    fn fall_back_to_lu(&mut self, why: &str) -> std::result::Result<(), SolveFailure> {
        if self.setup.controls.linear == LinearKind::Lu {
            return Err(SolveFailure::Linear(why.to_string()));
        }
        // LU of the same matrix needs more memory than the factor that
        // could not be had.
        if self.linear.out_of_memory() {
            return Err(SolveFailure::Resources(why.to_string()));
        }
        self.setup.controls.linear = LinearKind::Lu;
        if self.world.size > 1 {
            // LU needs every row on every rank: the whole pattern (the
            // tangent is then added up over the ranks, `assemble`).
            let all: Vec<usize> = (0..self.dofs.len()).collect();
            let (matrix, positions) = element_pattern(
                self.n_free,
                &self.dofs,
                &self.free,
                &all,
                &self.own_elements,
                element_data(&self.setup.controls, self.setup.mesh.tets.len()).0,
            );
            self.matrix = matrix;
            self.positions = positions;
        }
        let stats = self.linear.stats().clone();
        self.linear = crate::solver::linear::faer(LinearKind::Lu, Vec::new(), Vec::new());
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
            .map_init(ElementGeometry::empty, |g, e| {
                let t = &mesh.tets[e];
                let u = element_u(x, t);
                let (qp, j, f) = self
                    .geometry
                    .element(mesh, e, g)
                    .points
                    .iter()
                    .enumerate()
                    .map(|(q, g)| {
                        let f = deformation_gradient(&u, &g.grad_u);
                        (q, f.determinant(), f)
                    })
                    .fold((0, f64::INFINITY, nalgebra::Matrix3::identity()), |a, b| {
                        if b.1 < a.1 {
                            b
                        } else {
                            a
                        }
                    });
                SmallestJ {
                    element: mesh.tet_ids[e],
                    index: e,
                    qp,
                    j,
                    f,
                    at: corner_centroid(mesh, t),
                }
            })
            .reduce_with(|a, b| if b.j < a.j { b } else { a })
            .expect("a mesh has elements")
    }

    /// The prescribed value of each global unknown (before its curve), if
    /// it is prescribed.
    pub fn fixed(&self) -> &[Option<f64>] {
        &self.constraints.fixed
    }

    /// Set prescribed unknowns to their values at time `t`.
    pub fn apply_prescribed(&self, x: &mut [f64], t: f64) {
        self.constraints.apply(x, &self.clock(t));
    }
}

/// One implicit step of the problem, as Newton sees it: the state at the
/// new time is the unknown; the past is in the problem's history volumes
/// (`Problem3d::fill_history_volumes`).
struct ImplicitStep<'a> {
    pb: &'a mut Problem3d,
    history: &'a History,
    t: f64,
}

impl crate::solver::newton::NewtonSystem for ImplicitStep<'_> {
    type Error = SolveFailure;

    fn assemble(
        &mut self,
        x: &[f64],
        tangent: bool,
    ) -> std::result::Result<Vec<f64>, SolveFailure> {
        self.pb.assemble(x, self.history, self.t, tangent)
    }

    fn norms(&self, r: &[f64]) -> (f64, f64) {
        self.pb.residual_norms(r)
    }

    fn inexact(&self) -> bool {
        self.pb.linear.inexact()
    }

    fn set_forcing(&mut self, eta: f64) {
        self.pb.linear.set_forcing(eta);
    }

    fn factor(&mut self) -> std::result::Result<(), String> {
        let pb = &mut *self.pb;
        pb.factor_rate = None;
        pb.linear.factor(&pb.matrix).map_err(|e| e.to_string())?;
        pb.factor_dt = Some(self.history.dt_eff);
        Ok(())
    }

    fn solve(&mut self, r: &[f64]) -> std::result::Result<Vec<f64>, String> {
        let pb = &mut *self.pb;
        // The symmetric tangent has its p rows negated: so is their right-hand side.
        let p_sign = if pb.setup.controls.linear == LinearKind::Ldlt {
            -1.0
        } else {
            1.0
        };
        let rhs: Vec<f64> = pb
            .free_residual(r)
            .into_iter()
            .enumerate()
            .map(|(f, v)| if pb.is_pressure(f) { -p_sign * v } else { -v })
            .collect();
        pb.linear.solve(&pb.matrix, &rhs).map_err(|e| e.to_string())
    }

    fn fall_back(&mut self, why: &str) -> std::result::Result<(), SolveFailure> {
        self.pb.fall_back_to_lu(why)
    }

    fn step(&self, x: &mut [f64], base: &[f64], dx: &[f64], alpha: f64) {
        for (i, &f) in self.pb.free.iter().enumerate() {
            if f != usize::MAX {
                x[i] = base[i] + alpha * dx[f];
            }
        }
    }

    fn weighted(&self, dx: &[f64]) -> Option<f64> {
        let (wu, wp) = self.pb.newton_weights?;
        Some(
            (0..self.pb.n_free)
                .map(|f| {
                    let w = if self.pb.is_pressure(f) { wp } else { wu };
                    dx[f].abs() / w
                })
                .fold(0.0, f64::max),
        )
    }

    fn has_weights(&self) -> bool {
        self.pb.newton_weights.is_some()
    }

    fn discard_factorization(&mut self) {
        self.pb.factor_dt = None;
    }

    fn shorter_may_help(&self, e: &SolveFailure) -> bool {
        matches!(e, SolveFailure::Compaction { .. })
    }

    fn no_convergence(&self, log: Vec<(f64, f64)>) -> SolveFailure {
        SolveFailure::NoConvergence { history: log }
    }
}

/// The boundary operators' tangent into the free matrix: rows and columns
/// of prescribed unknowns are dropped, shared ones land on their one entry.
struct FreeTangent<'a> {
    free: &'a [usize],
    matrix: &'a mut SparseMatrix,
    /// in an MPI run that exchanges interface values: each free row's
    /// rank and this one (only its own rows are added)
    rows_of: Option<(&'a [u32], u32)>,
}

impl crate::bc::TangentSink for FreeTangent<'_> {
    fn add(&mut self, row: usize, col: usize, value: f64) {
        let (r, c) = (self.free[row], self.free[col]);
        let mine = |r: usize| self.rows_of.map_or(true, |(owner, me)| owner[r] == me);
        if r != usize::MAX && c != usize::MAX && mine(r) {
            let pos = self
                .matrix
                .position(r, c)
                .expect("a boundary operator couples unknowns of one element");
            self.matrix.values[pos] += value;
        }
    }
}

/// The free unknowns of an element's 34 (its prescribed ones left out).
fn free_clique(dofs: &[usize; LOCAL_DOFS], free: &[usize]) -> Vec<usize> {
    dofs.iter()
        .map(|&g| free[g])
        .filter(|&f| f != usize::MAX)
        .collect()
}

/// The matrix pattern of the `held` elements, and the value positions of
/// each of the `own` ones' 34×34 blocks (the others' stay empty:
/// `u32::MAX` marks an entry that is not free).
fn element_pattern(
    n_free: usize,
    dofs: &[[usize; LOCAL_DOFS]],
    free: &[usize],
    held: &[usize],
    own: &[usize],
    keep: bool,
) -> (SparseMatrix, Vec<Vec<u32>>) {
    let cliques: Vec<Vec<usize>> = held.iter().map(|&e| free_clique(&dofs[e], free)).collect();
    let matrix = SparseMatrix::from_cliques(n_free, &cliques);
    drop(cliques);
    if !keep {
        return (matrix, Vec::new());
    }
    let mut positions = vec![Vec::new(); dofs.len()];
    let blocks: Vec<Vec<u32>> = own
        .par_iter()
        .map(|&e| {
            let mut pos = vec![u32::MAX; LOCAL_DOFS * LOCAL_DOFS];
            element_positions(&matrix, free, &dofs[e], &mut pos);
            pos
        })
        .collect();
    for (&e, pos) in own.iter().zip(blocks) {
        positions[e] = pos;
    }
    (matrix, positions)
}

/// The positions in `matrix`'s values of the 34×34 block of the element
/// with global unknowns `d`, column-major, into `pos` (u32::MAX where the
/// row or the column is not free).
fn element_positions(
    matrix: &SparseMatrix,
    free: &[usize],
    d: &[usize; LOCAL_DOFS],
    pos: &mut [u32],
) {
    pos.fill(u32::MAX);
    for (lc, &gc) in d.iter().enumerate() {
        let c = free[gc];
        if c == usize::MAX {
            continue;
        }
        for (lr, &gr) in d.iter().enumerate() {
            let r = free[gr];
            if r != usize::MAX {
                pos[lc * LOCAL_DOFS + lr] = matrix.position(r, c).expect("in pattern") as u32;
            }
        }
    }
}

/// Centroid of a tetrahedron's corners (m).
/// Agree between the ranks on an assembly's outcome: if an element failed
/// on any rank, every rank fails with the failure of the lowest such rank.
fn agree_on_elements(
    outcome: &mut std::result::Result<(), SolveFailure>,
    world: crate::parallel::World,
) -> std::result::Result<(), SolveFailure> {
    let lost = |e: Error| SolveFailure::Linear(e.to_string());
    let failed = if outcome.is_err() {
        world.rank
    } else {
        world.size
    };
    let first = crate::parallel::min(failed as f64).map_err(lost)? as usize;
    if first == world.size {
        return Ok(());
    }
    // The failing rank sends its element, the others zeros: the sum is it.
    let mut record = [0.0; 6];
    if first == world.rank {
        if let Err(SolveFailure::Compaction { element, qp, j, at }) = outcome {
            record = [*element as f64, *qp as f64, *j, at[0], at[1], at[2]];
        }
    }
    crate::parallel::sum(&mut record).map_err(lost)?;
    *outcome = Err(SolveFailure::Compaction {
        element: record[0] as u64,
        qp: record[1] as usize,
        j: record[2],
        at: [record[3], record[4], record[5]],
    });
    Ok(())
}

fn corner_centroid(mesh: &Mesh, t: &[usize; 10]) -> [f64; 3] {
    let c = t[..4]
        .iter()
        .fold(Vector3::zeros(), |s, &i| s + mesh.nodes[i])
        / 4.0;
    [c.x, c.y, c.z]
}

/// Add a chunk's element matrices into the tangent's values, in element
/// order. The values are split between the threads by index, and each
/// thread walks the whole chunk adding the entries that fall in its part:
/// every value still receives its terms in element order, so the sums do
/// not depend on the thread count. (On the 29k cylinder's first 3 s the
/// scatter was 0.22–0.24 s of a 5–6 s assembly on one thread; in two,
/// 0.16–0.19 s instead of running alone while the other thread waits.)
fn scatter<'p>(
    values: &mut [f64],
    positions: impl Fn(usize) -> &'p [u32] + Sync,
    ke: &[LocalMatrix],
) {
    let part = values
        .len()
        .div_ceil(rayon::current_num_threads().max(1))
        .max(1);
    values
        .par_chunks_mut(part)
        .enumerate()
        .for_each(|(j, slice)| {
            let lo = (j * part) as u32;
            let hi = lo + slice.len() as u32;
            for (e, k) in ke.iter().enumerate() {
                // `positions` and the column-major 34×34 block share one
                // index, column · 34 + row; u32::MAX (not free) is never
                // inside a part
                for (&p, &v) in positions(e).iter().zip(k.as_slice()) {
                    if p >= lo && p < hi {
                        slice[(p - lo) as usize] += v;
                    }
                }
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn controls(quadrature_degree: usize, keep: Option<bool>) -> Controls {
        Controls {
            t_end: 1.0,
            rtol: 1e-4,
            atol: 0.0,
            dt_initial: 1e-3,
            dt_max: 0.1,
            max_newton: 12,
            newton: NewtonKind::Modified,
            linear: LinearKind::Ldlt,
            petsc_options: String::new(),
            quadrature_degree,
            output_times: Vec::new(),
            output_groups: None,
            probes: Vec::new(),
            keep_element_data: keep,
        }
    }

    #[test]
    fn element_data_is_kept_below_a_gigabyte_unless_the_case_says() {
        // 14 points of 400 bytes and 34² u32 positions: 10,224 bytes.
        let c = controls(5, None);
        assert_eq!(element_data(&c, 1), (true, 10_224));
        // the 300k cylinder keeps them, the 10⁶ one does not
        assert!(element_data(&c, 57_204).0);
        assert_eq!(element_data(&c, 226_722), (false, 226_722 * 10_224));
        // the degree-7 check's 125 points: 54,624 bytes an element
        assert_eq!(
            element_data(&controls(7, None), 20_000),
            (false, 20_000 * 54_624)
        );
        assert!(element_data(&controls(5, Some(true)), 226_722).0);
        assert!(!element_data(&controls(5, Some(false)), 1).0);
    }
}
