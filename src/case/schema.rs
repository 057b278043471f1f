//! The case-file schema: plain data, one struct per TOML table. Units are
//! SI and stated on every field; the README's case-file reference lists the
//! same keys with their defaults and ranges.

use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub model: Model,
    pub solid: Solid,
    #[serde(default)]
    pub fluid: Fluid,
    pub mixture: MixtureInput,
    pub conductivity: ConductivityInput,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forchheimer: Option<Forchheimer>,
    /// optional in 3D, where the mesh is the geometry
    #[serde(default)]
    pub geometry: Geometry,
    /// 3D only: the mesh file
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<MeshInput>,
    /// 3D only: boundary conditions by physical-group name
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub boundary: Vec<BoundaryInput>,
    /// 3D only: one material per physical volume group, `[[region]]`
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub region: Vec<RegionInput>,
    /// 3D only: named curves for boundary values, `[curves.NAME]`
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub curves: std::collections::BTreeMap<String, CurveInput>,
    /// 3D only: Newton and step controls
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solver: Option<SolverInput>,
    /// the traction on the 1D column's top, or the 3D cases' `[load]` curve;
    /// optional in 3D, where the boundaries may load the sample by
    /// themselves (then it is a zero traction)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load: Option<Load>,
    pub time: Time,
    #[serde(default)]
    pub output: Output,
    /// 1D only: the column's grid
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub discretisation: Option<Discretisation>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    /// The 1D confined-compression column (MODEL §7.1).
    #[serde(rename = "confined-1d")]
    Confined1d,
    /// The 3D Taylor–Hood solver on a gmsh mesh (MODEL §6).
    #[serde(rename = "3d")]
    ThreeD,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Flow {
    Darcy,
    Forchheimer,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    pub kind: ModelKind,
    pub flow: Flow,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SolidLaw {
    HolmesMow,
}

/// Holmes–Mow solid, either `(Hm, nu, b)` or FEBio's `(E, v, beta)`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Solid {
    pub law: SolidLaw,
    /// aggregate modulus Hm (Pa)
    #[serde(rename = "Hm", default, skip_serializing_if = "Option::is_none")]
    pub hm: Option<f64>,
    /// Poisson's ratio with `Hm` (−1 < nu < 0.5; default 0)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nu: Option<f64>,
    /// exponential stiffening coefficient b (> 0)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b: Option<f64>,
    /// FEBio: Young's modulus E (Pa)
    #[serde(rename = "E", default, skip_serializing_if = "Option::is_none")]
    pub e: Option<f64>,
    /// FEBio: Poisson's ratio v
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v: Option<f64>,
    /// FEBio: beta (= b)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beta: Option<f64>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    /// true density of the fluid ρf (kg/m³); the README's default holds
    /// for a `[fluid]` that sets only `mu` (it was "missing field `rho`")
    #[serde(default = "default_rho")]
    pub rho: f64,
    /// dynamic viscosity μf (Pa·s)
    #[serde(default = "default_mu")]
    pub mu: f64,
}

fn default_rho() -> f64 {
    Fluid::default().rho
}

fn default_mu() -> f64 {
    Fluid::default().mu
}

impl Default for Fluid {
    /// The paper's Table 2 values (a water-like fluid at 2 mPa·s).
    fn default() -> Self {
        Fluid {
            rho: 1000.0,
            mu: 2e-3,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MixtureInput {
    /// referential solid volume fraction φsR (0 < φsR < 1)
    #[serde(rename = "phi_sR")]
    pub phi_sr: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ConductivityLaw {
    /// k0 = k0R · ((J − φsR)/(1 − φsR))^m0 · exp(m1/2 (J² − 1)) [31]
    HolmesMow,
    /// k0 = k0R
    Constant,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ConductivityInput {
    pub law: ConductivityLaw,
    /// k0R (m⁴/(N·s)): a number, or a depth profile
    /// `{ profile = "linear" | "exponential" | "table", axis = "z", z = [..], values = [..] }`
    #[serde(rename = "k0R")]
    pub k0r: toml::Value,
    #[serde(default)]
    pub m0: f64,
    #[serde(default)]
    pub m1: f64,
    /// k1R (m⁴/(N·s)), default 0
    #[serde(rename = "k1R", default)]
    pub k1r: f64,
    #[serde(default)]
    pub m0_1: f64,
    #[serde(default)]
    pub m1_1: f64,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Forchheimer {
    /// a law name (`biphasic laws`), `{ c0, c1, c2, c3, tau }`, or a constant β (1/m)
    pub beta: toml::Value,
    /// tortuosity τ for the named laws (default 1; Table 1 has c3 = 0, so it only matters for custom laws)
    #[serde(default = "one")]
    pub tau: f64,
}

fn one() -> f64 {
    1.0
}

#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Geometry {
    /// sample height L (m); required by the 1D column
    #[serde(rename = "L", default, skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    /// sample radius Rc (m); needed by the ramp-hold load (force → traction)
    #[serde(rename = "Rc", default, skip_serializing_if = "Option::is_none")]
    pub rc: Option<f64>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LoadKind {
    RampHold,
    Table,
    Step,
    /// 1D `[load]` only: the top platen's displacement u_top(t) (m), a
    /// ramp-hold (`displacement`, `t_ramp`) or a table (`points`); the
    /// traction is then the platen's reaction
    Displacement,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Load {
    pub kind: LoadKind,
    /// ramp-hold: load mass γ (kg), Fmax = γ g0 [49]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma: Option<f64>,
    /// ramp-hold or step: nominal traction at full load (Pa, negative in compression), instead of gamma
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub traction: Option<f64>,
    /// displacement: the top's displacement at the end of the ramp
    /// (m, negative in compression), with `t_ramp`, instead of `points`
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub displacement: Option<f64>,
    /// ramp-hold, displacement: ramp duration Tramp (s)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t_ramp: Option<f64>,
    /// table: `[[t (s), traction (Pa)], …]`, starting at t = 0;
    /// displacement: `[[t (s), u_top (m)], …]` from `[0, 0]`
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<Vec<[f64; 2]>>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Time {
    /// end time (s)
    pub t_end: f64,
    /// relative local error tolerance of the time integrator; the default
    /// depends on the model ([`DEFAULT_RTOL_1D`], [`DEFAULT_RTOL_3D`])
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rtol: Option<f64>,
    /// absolute local error tolerance (units of J, dimensionless)
    #[serde(default = "default_atol")]
    pub atol: f64,
}

/// The 1D column's default, chosen by measurement (`biphasic bench`, and
/// `tests/defaults_converged.rs`): with the strain-and-pressure error test
/// of the column, every history column of the paper's case at γ = 0.2 to
/// 4 kg, Darcy and Tek, is within 2.2e-3 of a 641-node, rtol = 1e-8 run at
/// every output time (the outflow, worst, just after the ramp at γ = 2),
/// and u_top, p_bottom within 6e-4; at 1e-4 the outflow was 3.7% off at
/// γ = 2 and at 3e-5 1.3% at γ = 4. It costs ~95 steps for the paper's case.
pub const DEFAULT_RTOL_1D: f64 = 1e-5;
/// The 3D solver's default (BDF2; see `physics::stepping`).
pub const DEFAULT_RTOL_3D: f64 = 1e-3;
pub fn default_atol() -> f64 {
    1e-8
}

#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// times (s) at which profiles are written; each one is stepped onto
    #[serde(default)]
    pub times: Vec<f64>,
    /// 3D: the surface groups whose `<group>.*` columns history.csv gets
    /// (default: every surface group)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub groups: Option<Vec<String>>,
    /// 3D: points whose p, J and u history.csv records, `[[output.probe]]`
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub probe: Vec<ProbeInput>,
}

/// A point of the reference configuration to record (3D).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeInput {
    /// the column prefix (default `probe<i>`)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// reference position (m)
    pub at: [f64; 3],
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Discretisation {
    #[serde(default = "default_scheme")]
    pub scheme: SchemeName,
    /// number of nodes on [0, L], both ends included; unset, the default
    /// grid of [`DEFAULT_NODES`], which a run may refine at its top (a
    /// `nodes = 161` the case gives fixes the grid)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nodes: Option<usize>,
    /// bottom/top cell size ratio (≥ 1; default 100 for `conservative`, must be 1 for `paper`)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grading: Option<f64>,
}

fn default_scheme() -> SchemeName {
    SchemeName::Conservative
}

/// `discretisation.scheme`: the 1D column's spatial scheme.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SchemeName {
    /// cell-centred finite volumes on a graded grid (the default)
    Conservative,
    /// the paper's [57]–[59], on uniform nodes
    Paper,
}

/// `solver.newton`: how the 3D Newton iteration uses its tangent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NewtonName {
    Full,
    Modified,
}

/// `solver.linear`: the 3D linear solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LinearName {
    Lu,
    Ldlt,
    Petsc,
}
pub const DEFAULT_NODES: usize = 161;
/// Default grading of the conservative scheme: the largest cells are 1000
/// times the top one (161 nodes: cells growing by at most 10% downward from
/// the top cell, the rest uniform; see `confined1d::graded_nodes`). Chosen
/// by `biphasic bench` at dense output times (0.1, 0.2 and every 0.5 s):
/// at 500 the front of Coles–Hartman at k0R = 1e-15, a few µm thick at
/// 0.1 s, left u_top 8.8e-3 off there (the converged columns agree to 1e-4
/// from 2401 to 8001 nodes); at 1000 every column of the study is within
/// 2.5e-3 at every one of those times. (Before the last-stage Newton
/// tolerance and the outflow's error test, 1000 left the outflow at the
/// end of the ramp 0.8% off and 500 was chosen; 300 left u_top 1.4% off at
/// 1 s.) The plain geometric grid used before (ratio 1000 spread over every
/// cell) had 88 µm bottom cells, where strong Forchheimer flow changes f by
/// 40% within a cell. With more nodes than [`DEFAULT_NODES`] the default
/// eases off so that the top cell stays at its 161-node size (see
/// `confined1d::default_grading`).
pub const DEFAULT_GRADING: f64 = 1000.0;

impl Default for Discretisation {
    fn default() -> Self {
        Self {
            scheme: default_scheme(),
            nodes: None,
            grading: None,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MeshInput {
    /// gmsh .msh file (MSH 4.1 or 2.2), relative to the case file
    pub file: String,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BoundaryKind {
    /// components of u fixed at `value` (m)
    Displacement,
    /// p fixed at `value` (Pa); 0 is a drained face
    Pressure,
    /// nominal traction T̄(t) · direction, T̄ from [load] or `value` (Pa)
    Traction,
    /// a total force `value` (N) · direction, times `curve`, spread evenly
    /// over the group's reference area as a nominal traction
    Force,
    /// outward normal fluid flux Q·N = value (m/s)
    NormalFlux,
    /// a pressure on the current surface (Pa): `value`, or −T̄(t) from [load]
    FollowerPressure,
    /// zero displacement normal to a planar, axis-aligned group
    NormalDisplacement,
    /// a rigid platen: the group moves as one body along `axis`, driven by
    /// its `displacement` (m) or its total `force` (N), times `curve`
    Platen,
}

/// How a rigid platen holds the surface across its axis.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum PlatenContact {
    /// free to slide (the default)
    #[default]
    Frictionless,
    /// no slip: the other two components held at 0
    Bonded,
}

/// The material of one physical volume group. Each table given replaces
/// the case's top-level table of the same name for this region; the ones
/// left out are the top-level ones.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RegionInput {
    /// physical volume group name in the mesh
    pub group: String,
    /// "darcy" or "forchheimer" in this region (default: model.flow)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flow: Option<Flow>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solid: Option<Solid>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mixture: Option<MixtureInput>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conductivity: Option<ConductivityInput>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forchheimer: Option<Forchheimer>,
}

/// A named curve: a dimensionless factor of time.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CurveInput {
    pub kind: LoadKind,
    /// ramp-hold: time to reach 1 (s)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t_ramp: Option<f64>,
    /// table: `[[t (s), factor], …]` from t = 0, held after the last point
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<Vec<[f64; 2]>>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BoundaryInput {
    /// physical surface group name in the mesh
    pub group: String,
    pub kind: BoundaryKind,
    /// displacement: which of "x", "y", "z"
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub components: Option<Vec<String>>,
    /// displacement (m, one per listed component, or one for all), pressure (Pa), traction (Pa), force (N), normal-flux (m/s)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<toml::Value>,
    /// traction, force: direction of T̄ or F (normalised; default [0, 0, 1]: a negative value pushes along −z)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<[f64; 3]>,
    /// a `[curves.NAME]` that scales `value` (or a platen's displacement or force) in time
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub curve: Option<String>,
    /// platen: the axis it moves along, "x", "y" or "z"
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis: Option<String>,
    /// platen: "frictionless" (default) or "bonded"
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact: Option<PlatenContact>,
    /// platen: porous (p = 0 on the group) or impermeable (default false)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drained: Option<bool>,
    /// platen: its displacement along `axis` (m), times `curve`
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub displacement: Option<f64>,
    /// platen: the total force it applies along `axis` (N), times `curve`
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force: Option<f64>,
}

#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SolverInput {
    /// first step (s); default t_end/1000
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt_initial: Option<f64>,
    /// largest step (s); default t_end/10
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt_max: Option<f64>,
    /// Newton iterations per step before the step is retried smaller; default 12
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_newton: Option<usize>,
    /// "full" (refactor every iteration) or "modified" (reuse the factorization)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub newton: Option<NewtonName>,
    /// "lu" (the consistent tangent), "ldlt" (a symmetric approximation:
    /// quasi-Newton) or "petsc" (PETSc's Krylov solver, a `--features petsc` build)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linear: Option<LinearName>,
    /// PETSc options for `linear = "petsc"`, e.g. "-fieldsplit_u_pc_type hypre"
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub petsc_options: Option<String>,
    /// exact degree of the tetrahedron quadrature: 5 (default, 14 points) or 7 (125 points)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quadrature_degree: Option<usize>,
    /// keep each element's quadrature geometry and matrix positions
    /// between assemblies (default: where they take at most 1 GB, about
    /// 97,800 elements with the degree-5 rule)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub keep_element_data: Option<bool>,
}
