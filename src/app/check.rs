//! `biphasic check`: the case as the solver will take it, in the user's
//! terms (names, units, groups by name), and the magnitudes that usually
//! mean a unit mistake.

use super::units::{mm2, seconds, si, sig4};
use crate::case;
use crate::case::{Case, Flow, LoadedCase};
use crate::confined1d::{self, Setup};
use crate::error::Result;
use crate::load::{LoadCurve, TopLoad, G0};
use crate::material::{BetaLaw, FlowLaw, K0Profile, Mixture, NamedBeta};
use crate::physics::problem::{Boundary, Magnitude, NewtonKind, PlatenControl};
use crate::physics::Setup3d;
use crate::solver::sparse::LinearKind;
use std::path::Path;

/// Labelled lines, printed as two columns.
pub type Lines = Vec<(&'static str, String)>;

/// Print `lines` under a heading, then the warnings (or "none").
pub fn print(heading: &str, lines: &Lines, warnings: &[String]) {
    println!("{heading}");
    for (label, text) in lines {
        for (i, part) in text.lines().enumerate() {
            println!("  {:<14} {part}", if i == 0 { *label } else { "" });
        }
    }
    if warnings.is_empty() {
        println!("  {:<14} none", "warnings");
    }
    for w in warnings {
        println!("  {:<14} {w}", "warning");
    }
}

/// The lines of a 1D case.
pub fn describe_1d(loaded: &LoadedCase, s: &Setup) -> Lines {
    let mut l = material(&loaded.case, &s.mixture);
    l.push(("load", top_load(&loaded.case, &s.load, s.length)));
    l.push(("sample", format!("height L = {}", si(s.length, "m"))));
    l.push((
        "time",
        format!(
            "to {}; rtol {:e}, atol {:e} (strain)",
            si(s.t_end, "s"),
            s.rtol,
            s.atol
        ),
    ));
    l.push(("profiles at", seconds(&s.output_times)));
    let z = confined1d::graded_nodes(s.length, s.nodes, s.grading);
    let cells: Vec<f64> = z.windows(2).map(|w| w[1] - w[0]).collect();
    let largest = cells.iter().cloned().fold(0.0, f64::max);
    l.push((
        "grid",
        format!(
            "{} scheme, {} nodes, grading {} (top cell {}, largest {})",
            match s.scheme {
                confined1d::Scheme::Conservative => "conservative",
                confined1d::Scheme::Paper => "paper",
            },
            s.nodes,
            sig4(s.grading),
            si(cells[cells.len() - 1], "m"),
            si(largest, "m")
        ),
    ));
    if let Some(j) = confined1d::steady_j(s) {
        let under = match &s.load {
            TopLoad::Traction(t) => format!("under {}", si(t.traction(s.t_end), "Pa")),
            TopLoad::Displacement(_) => format!(
                "= 1 + u_top/L, the reaction {}",
                si(s.mixture.solid.uniaxial_stress(j).0, "Pa")
            ),
        };
        l.push((
            "steady state",
            format!("J = {j:.6} {under} (drained, at t_end)"),
        ));
    }
    l
}

/// The lines of a 3D case.
pub fn describe_3d(loaded: &LoadedCase, s: &Setup3d) -> Lines {
    let m = &s.mesh;
    let (lo, hi) = m.bounding_box();
    let d = hi - lo;
    let unknowns = 3 * m.nodes.len() + {
        let mut corners: Vec<usize> = m.tets.iter().flat_map(|t| t[..4].to_vec()).collect();
        corners.sort_unstable();
        corners.dedup();
        corners.len()
    };
    let file = loaded
        .case
        .mesh
        .as_ref()
        .map_or(String::new(), |f| f.file.clone());
    let mut l: Lines = vec![(
        "mesh",
        format!(
            "{file}: {} nodes, {} tetrahedra, about {unknowns} unknowns (P2 u, P1 p)\n\
             extent {} × {} × {} mm",
            m.nodes.len(),
            m.tets.len(),
            sig4(d.x * 1e3),
            sig4(d.y * 1e3),
            sig4(d.z * 1e3)
        ),
    )];
    let mut groups = Vec::new();
    for (gi, g) in m.groups.iter().enumerate() {
        groups.push(match g.dim {
            3 => format!(
                "\"{}\": volume, {} tetrahedra",
                g.name,
                m.tet_group.iter().filter(|&&t| t == gi).count()
            ),
            0 | 1 => format!(
                "\"{}\": {}, {} nodes",
                g.name,
                if g.dim == 0 { "point" } else { "curve" },
                m.group_nodes(gi).len()
            ),
            _ => format!(
                "\"{}\": surface, {} faces, {}",
                g.name,
                m.faces.iter().filter(|f| f.group == gi).count(),
                mm2(crate::fe::group_area(m, gi))
            ),
        });
    }
    l.push(("groups", groups.join("\n")));
    l.push((
        "boundaries",
        s.boundaries
            .iter()
            .map(|b| boundary(s, b))
            .collect::<Vec<_>>()
            .join("\n"),
    ));
    if s.regions.is_empty() {
        l.extend(material(&loaded.case, &s.mixture));
    } else {
        for (r, input) in s.regions.iter().zip(&loaded.case.region) {
            let mut case = loaded.case.clone();
            if let Some(f) = &input.forchheimer {
                case.forchheimer = Some(f.clone());
            }
            let count = s
                .tet_region
                .iter()
                .filter(|&&t| s.regions[t].name == r.name)
                .count();
            l.push(("region", format!("\"{}\" ({count} tetrahedra):", r.name)));
            l.extend(material(&case, &r.mixture));
        }
    }
    l.push(("load", load(&loaded.case, &s.load)));
    let c = &s.controls;
    l.push((
        "time",
        format!(
            "to {}; rtol {:e}; first step {}, at most {}",
            si(c.t_end, "s"),
            c.rtol,
            si(c.dt_initial, "s"),
            si(c.dt_max, "s")
        ),
    ));
    l.push((
        "solver",
        format!(
            "{} Newton (at most {} iterations), {}, tet quadrature of degree {}",
            match c.newton {
                NewtonKind::Full => "full",
                NewtonKind::Modified => "modified",
            },
            c.max_newton,
            match c.linear {
                LinearKind::Lu => "sparse LU of the tangent",
                LinearKind::Ldlt => "sparse LDLᵀ of the symmetric tangent",
                LinearKind::Petsc =>
                    "PETSc FGMRES with a Schur field split and AMG, on the tangent",
            },
            c.quadrature_degree
        ),
    ));
    let (keep, bytes) = crate::physics::problem::element_data(c, s.mesh.tets.len());
    l.push((
        "element data",
        format!(
            "{} ({:.2} GB{}; solver.keep_element_data)",
            if keep {
                "kept between assemblies"
            } else {
                "worked out at each assembly"
            },
            bytes as f64 / 1e9,
            if keep { "" } else { " if kept" }
        ),
    ));
    l.push(("fields at", seconds(&c.output_times)));
    if let Some(layer) = s.drained_layer() {
        l.push(("resolved", layer.describe(c.t_end)));
    }
    l
}

fn material(case: &Case, m: &Mixture) -> Lines {
    let hm = &m.solid;
    let lambda = hm.alpha2 * hm.hm() / hm.b;
    let mu = 0.5 * (hm.hm() - lambda);
    let nu = lambda / (2.0 * (lambda + mu));
    let c = &m.conductivity;
    let k0 = match &c.k0R {
        K0Profile::Constant(k) => format!("k0R = {k:e} m⁴/(N·s)"),
        p @ K0Profile::PerElement { file, values, .. } => {
            let (a, b) = p.range();
            format!(
                "k0R per element from {} ({} elements), from {a:e} to {b:e} m⁴/(N·s)",
                file.display(),
                values.iter().filter(|v| !v.is_nan()).count()
            )
        }
        p => {
            let (a, b) = p.range();
            // The axis: a profile along x ran as one, and check did not say
            // which (the user trial of 2026-12-20).
            let (shape, axis, z) = match p {
                K0Profile::Linear { axis, z, .. } => ("linear", axis, z.to_vec()),
                K0Profile::Exponential { axis, z, .. } => ("exponential", axis, z.to_vec()),
                K0Profile::Table { axis, z, .. } => ("table", axis, z.clone()),
                _ => unreachable!("constant and per-element are matched above"),
            };
            format!(
                "k0R from {a:e} to {b:e} m⁴/(N·s), a {shape} profile along {} from {} to {} m",
                ["x", "y", "z"][axis.index()],
                sig4(z[0]),
                sig4(z[z.len() - 1])
            )
        }
    };
    let law = if c.m0 == 0.0 && c.m1 == 0.0 {
        "constant".to_string()
    } else {
        format!("Holmes–Mow, M (m0) = {}, m1 = {}", sig4(c.m0), sig4(c.m1))
    };
    let k1 = if c.k1R == 0.0 {
        "k1R = 0 (isotropic)".to_string()
    } else {
        format!(
            "k1R = {:e} m⁴/(N·s), m0 = {}, m1 = {}",
            c.k1R, c.m0_1, c.m1_1
        )
    };
    let flow = match m.flow {
        FlowLaw::Darcy => "Darcy (f = 1)".to_string(),
        FlowLaw::Forchheimer { beta, rho_f } => {
            let named = case
                .forchheimer
                .as_ref()
                .and_then(|f| f.beta.as_str())
                .and_then(NamedBeta::from_name);
            let law = match (named, beta) {
                (Some(n), BetaLaw::Power { c0, c1, c2, .. }) => format!(
                    "β law \"{}\" ({}): β = {c0:e} κ^{c1}{} (1/m), κ = μf k_eq",
                    n.name(),
                    n.authors(),
                    if c2 == 0.0 {
                        String::new()
                    } else {
                        format!(" φf^{c2}")
                    }
                ),
                (
                    None,
                    BetaLaw::Power {
                        c0,
                        c1,
                        c2,
                        c3,
                        tau,
                        ..
                    },
                ) => {
                    format!("custom β = {c0:e} κ^{c1} φf^{c2} τ^{c3} (1/m), τ = {tau}, κ = μf k_eq")
                }
                (_, BetaLaw::Constant(b)) => format!("constant β = {b:e} 1/m"),
            };
            format!(
                "Darcy–Forchheimer, {law}\nfluid ρf = {} kg/m³, μf = {}",
                sig4(rho_f),
                si(case.fluid.mu, "Pa·s")
            )
        }
    };
    vec![
        (
            "solid",
            format!(
                "Holmes–Mow: Hm = {}, ν = {}, b = {}",
                si(hm.hm(), "Pa"),
                sig4(nu + 0.0),
                sig4(hm.b)
            ),
        ),
        (
            "mixture",
            // All its digits: 0.99999 printed as 1 looked like an invalid
            // value (φsR < 1), and near 1 each digit matters (J > φsR).
            format!("φsR = {} (solid volume fraction)", m.phi_sR),
        ),
        ("conductivity", format!("{k0}, {law}; {k1}")),
        ("flow", flow),
    ]
}

/// The 1D column's `[load]`: a traction, or the platen's displacement.
fn top_load(case: &Case, top: &TopLoad, length: f64) -> String {
    let u = match top {
        TopLoad::Traction(curve) => return load(case, curve),
        TopLoad::Displacement(u) => u,
    };
    let strain = |v: f64| format!("{} ({}% of L)", si(v, "m"), sig4(100.0 * v / length));
    let shape = match u {
        LoadCurve::RampHold { peak, t_ramp } => format!(
            "ramped to {} over {}, then held",
            strain(*peak),
            si(*t_ramp, "s")
        ),
        LoadCurve::Table { points } => format!(
            "through {} points to {}, held after {}",
            points.len(),
            strain(points[points.len() - 1].1),
            si(points[points.len() - 1].0, "s")
        ),
        LoadCurve::Step { value } => format!("{} from t = 0", si(*value, "m")),
    };
    format!("top displacement {shape}; the traction is the platen's reaction")
}

fn load(case: &Case, curve: &LoadCurve) -> String {
    let how = match (case.load.as_ref().and_then(|l| l.gamma), case.geometry.rc) {
        (Some(g), Some(rc)) => format!(
            " (γ = {} kg: {} N over π Rc² = {})",
            sig4(g),
            sig4(g * G0),
            mm2(std::f64::consts::PI * rc * rc)
        ),
        _ => String::new(),
    };
    match curve {
        LoadCurve::RampHold { peak, t_ramp } => format!(
            "nominal traction ramped to {}{how} over {}, then held",
            si(*peak, "Pa"),
            si(*t_ramp, "s")
        ),
        LoadCurve::Step { value } => format!("nominal traction {} from t = 0", si(*value, "Pa")),
        LoadCurve::Table { points } => format!(
            "nominal traction through {} points, from {} to {}, held after {}",
            points.len(),
            si(points[0].1, "Pa"),
            si(points[points.len() - 1].1, "Pa"),
            si(points[points.len() - 1].0, "s")
        ),
    }
}

fn boundary(s: &Setup3d, b: &Boundary) -> String {
    let name = |g: &usize| format!("\"{}\"", s.mesh.groups[*g].name);
    let magnitude = |m: &Magnitude, unit: &str| match m {
        Magnitude::Load => "the load curve".to_string(),
        Magnitude::Value { value, curve } => format!(
            "{}{}",
            si(*value, unit),
            curve.map_or(String::new(), |_| " × its curve".into())
        ),
    };
    match b {
        Boundary::Displacement {
            group,
            components,
            value,
            curve,
        } => {
            let parts: Vec<String> = ["x", "y", "z"]
                .iter()
                .zip(components)
                .zip(value)
                .filter(|((_, on), _)| **on)
                .map(|((c, _), v)| {
                    if *v == 0.0 {
                        format!("u_{c} = 0")
                    } else {
                        format!("u_{c} = {}", si(*v, "m"))
                    }
                })
                .collect();
            format!(
                "{}: {}{}",
                name(group),
                parts.join(", "),
                curve.map_or(String::new(), |_| " × its curve".into())
            )
        }
        Boundary::Pressure {
            group,
            value,
            curve,
        } if *value == 0.0 && curve.is_none() => {
            format!("{}: drained, p = 0", name(group))
        }
        Boundary::Pressure {
            group,
            value,
            curve,
        } => format!(
            "{}: p = {}{}",
            name(group),
            si(*value, "Pa"),
            curve.map_or(String::new(), |_| " × its curve".into())
        ),
        Boundary::Traction {
            group,
            direction,
            magnitude: m,
        } => format!(
            "{}: nominal traction {} along ({}, {}, {})",
            name(group),
            magnitude(m, "Pa"),
            sig4(direction.x + 0.0),
            sig4(direction.y + 0.0),
            sig4(direction.z + 0.0)
        ),
        Boundary::FollowerPressure {
            group,
            magnitude: m,
        } => format!(
            "{}: pressure on the deformed face, {}",
            name(group),
            magnitude(m, "Pa")
        ),
        Boundary::NormalFlux {
            group,
            magnitude: m,
        } => {
            format!(
                "{}: outward fluid flux {}",
                name(group),
                magnitude(m, "m/s")
            )
        }
        Boundary::NormalPenalty { group, .. } => {
            format!("{}: no normal displacement (inclined plane)", name(group))
        }
        Boundary::Platen {
            group,
            axis,
            bonded,
            control,
            value,
            curve,
        } => {
            let (what, unit) = match control {
                PlatenControl::Displacement => ("displacement", "m"),
                PlatenControl::Force => ("force", "N"),
            };
            format!(
                "{}: rigid {} platen along {}, {what} {}",
                name(group),
                if *bonded { "bonded" } else { "frictionless" },
                ["x", "y", "z"][*axis],
                magnitude(
                    &Magnitude::Value {
                        value: *value,
                        curve: *curve
                    },
                    unit
                )
            )
        }
    }
}

/// Magnitudes that are valid but usually a unit mistake, each naming the
/// likely fix. `size` is the sample's largest extent (m).
pub fn warnings(m: &Mixture, size: f64, size_of: &str, mesh: bool) -> Vec<String> {
    let mut w = Vec::new();
    let hint = if mesh {
        "A mesh drawn in mm needs scaling to m (gmsh: Mesh.ScalingFactor = 0.001)"
    } else {
        "Lengths are in m: 2 mm is 2e-3"
    };
    // 20 cm is more than any cartilage sample or joint surface; a 0.8 mm
    // block drawn in mm (0.8 m) passed the old 1 m bar without a word.
    if size > 0.2 {
        w.push(format!(
            "{size_of} is {}: larger than 20 cm, more than any cartilage sample or joint. {hint}",
            si(size, "m")
        ));
    } else if size < 1e-5 {
        w.push(format!(
            "{size_of} is {}: smaller than 10 µm. {hint}",
            si(size, "m")
        ));
    }
    w.extend(material_warnings(m, ""));
    if mesh {
        w.extend(ellipticity_warning(m, ""));
    }
    w
}

/// A 3D warning: the solid loses strong ellipticity in compression before
/// it compacts (`HolmesMow::acoustic_minimum`). The 1D column is uniaxial
/// strain, whose answer does not depend on ν, and is not affected.
fn ellipticity_warning(m: &Mixture, prefix: &str) -> Option<String> {
    let j = m.solid.uniaxial_ellipticity_limit(m.phi_sR)?;
    Some(format!(
        "{prefix}solid: with ν = {} the Holmes–Mow solid loses strong ellipticity in \
         uniaxial compression below J = {j:.3} (its α1 = b(2μ − λ)/Hm is negative, \
         as for any ν above 1/3): a 3D run that compresses it further has no unique \
         solution there and stops without convergence. ν ≤ 1/3 keeps it elliptic; the \
         1D column is not affected",
        sig4(m.solid.poisson())
    ))
}

/// [`warnings`] of one material; `prefix` names its region's keys.
fn material_warnings(m: &Mixture, prefix: &str) -> Vec<String> {
    let mut w = Vec::new();
    let (lo, hi) = m.conductivity.k0R.range();
    if lo < 1e-20 || hi > 1e-8 {
        let range = if lo == hi {
            format!("{lo:e}")
        } else {
            format!("{lo:e}…{hi:e}")
        };
        w.push(format!(
            "{prefix}conductivity.k0R: {range} m⁴/(N·s) is outside 1e-20…1e-8 (cartilage: \
             ~1e-15…1e-13). A value in mm⁴/(N·s) is 1e12 times the value in m⁴/(N·s)"
        ));
    }
    // How steep the law is: the drained modulus dPsc/dJ at J = 0.9 over
    // its value Hm at rest ([45]); 1.19 at the paper's b = 1.105, 7,256 at
    // b = 300, where the user trial's runs stopped at t = 0 with no warning.
    let steep = m.solid.uniaxial_stress(0.9).1 / m.solid.hm();
    if steep > 100.0 {
        w.push(format!(
            "{prefix}solid.b: {} makes the drained modulus grow {}× between J = 1 and 0.9 \
             (cartilage: b ~ 0.1…3, at most 1.3×): a step may not converge",
            sig4(m.solid.b),
            sig4(steep)
        ));
    }
    let hm = m.solid.hm();
    if !(1e3..=1e9).contains(&hm) {
        w.push(format!(
            "{prefix}solid.Hm: {} is outside 1 kPa…1 GPa (cartilage: ~0.1…2 MPa). Moduli are in \
             Pa: 0.407 MPa is 0.407e6",
            si(hm, "Pa")
        ));
    }
    w
}

/// The warnings of a case, for `check` and at the start of `run`.
pub fn case_warnings_1d(s: &Setup) -> Vec<String> {
    let mut w = warnings(&s.mixture, s.length, "geometry.L", false);
    // A traction the drained column cannot carry: `check` said "valid,
    // warnings none" and left its steady-state line out, and the run then
    // stopped on a compaction (γ = 200 kg at 1.19 s, the user trial of
    // 2026-12-20).
    if let TopLoad::Traction(t) = &s.load {
        let target = t.traction(s.t_end);
        let phi = s.mixture.phi_sR;
        if target < 0.0 && s.mixture.solid.uniaxial_stress(phi).0 >= target {
            w.push(format!(
                "load: the drained column cannot carry the traction at t_end ({}): \
                 it would need J below φsR = {phi} (the solid compacts), and the run \
                 will stop with a compaction. The most a drained column carries is {} \
                 (at J = φsR)",
                si(target, "Pa"),
                si(s.mixture.solid.uniaxial_stress(phi).0, "Pa")
            ));
        }
    }
    // A platen that pulls or withdraws: the column's top stays on it as if
    // bonded, so the reaction turns tensile where a contact platen would
    // lift off (the user trial of 2026-12-20: an unloading table gave
    // +68.6 kPa and p(0) = −84 kPa without a word).
    if let TopLoad::Displacement(u) = &s.load {
        let samples: Vec<(f64, f64)> = (0..=400)
            .map(|i| {
                let t = s.t_end * i as f64 / 400.0;
                (t, u.traction(t))
            })
            .collect();
        let highest = samples
            .iter()
            .map(|p| p.1)
            .fold(f64::NEG_INFINITY, f64::max);
        let mut deepest = 0.0f64;
        let withdraws = samples.iter().find(|&&(_, v)| {
            deepest = deepest.min(v);
            v > deepest + 1e-9 * deepest.abs().max(f64::MIN_POSITIVE)
        });
        if highest > 0.0 {
            w.push(format!(
                "load: the platen pulls the column (u_top up to +{}): its top is held to the \
                 platen as if bonded, so the reaction is a tension a contact platen could not \
                 give (compression is a negative displacement)",
                si(highest, "m")
            ));
        } else if let Some(&(t, _)) = withdraws {
            w.push(format!(
                "load: the platen withdraws from t ≈ {} s: the column's top stays on it as if \
                 bonded, so the reaction may turn tensile where a contact platen would lift off",
                sig4(t)
            ));
        }
    }
    w
}

/// Prescribed displacements that compact the sample even drained: at
/// their largest, (1 − φsR) of the mesh's extent along their axis or more
/// (1D refuses u_top ≤ −(1 − φsR)·L; 3D said nothing and then stopped on a
/// compaction "under the load T = 0", the user trial of 2026-12-20). The
/// magnitude is tested, not its sign: pulling by as much is no sample
/// either.
fn compacting_displacements(s: &Setup3d) -> Vec<String> {
    let (lo, hi) = s.mesh.bounding_box();
    let phi = s.mixtures().iter().map(|m| m.phi_sR).fold(0.0, f64::max);
    let t_end = s.controls.t_end;
    let peak = |value: f64, curve: Option<usize>| {
        (0..=200)
            .map(|i| {
                let t = t_end * i as f64 / 200.0;
                (value * curve.map_or(1.0, |c| s.curves[c].value(t))).abs()
            })
            .fold(0.0, f64::max)
    };
    let mut w = Vec::new();
    let mut test = |group: usize, axis: usize, d: f64| {
        let extent = hi[axis] - lo[axis];
        if extent > 0.0 && d >= (1.0 - phi) * extent {
            w.push(format!(
                "boundary on \"{}\": a displacement of {} along {} is {}% of the mesh's {} \
                 there; compressing by it needs J ≤ {} < φsR = {phi} (the solid compacts even \
                 drained). Displacements are in m: 20 µm is 20e-6",
                s.mesh.groups[group].name,
                si(d, "m"),
                ["x", "y", "z"][axis],
                sig4(100.0 * d / extent),
                si(extent, "m"),
                sig4((1.0 - d / extent).max(0.0))
            ));
        }
    };
    for b in &s.boundaries {
        match b {
            Boundary::Displacement {
                group,
                components,
                value,
                curve,
            } => {
                for a in (0..3).filter(|&a| components[a]) {
                    test(*group, a, peak(value[a], *curve));
                }
            }
            Boundary::Platen {
                group,
                axis,
                control: PlatenControl::Displacement,
                value,
                curve,
                ..
            } => test(*group, *axis, peak(*value, *curve)),
            _ => {}
        }
    }
    w
}

/// Frictionless platens that pull the sample: a contact can only push,
/// but the model holds the face to the platen along its axis whatever the
/// sign, so a pulling frictionless platen is a glued face that slides
/// sideways (the user trial of 2026-12-20 ran one without a word). Away
/// from the sample is the side of the mesh's middle the group lies on.
fn pulling_platens(s: &Setup3d) -> Vec<String> {
    let (lo, hi) = s.mesh.bounding_box();
    let t_end = s.controls.t_end;
    let mut w = Vec::new();
    for b in &s.boundaries {
        let Boundary::Platen {
            group,
            axis,
            bonded: false,
            control,
            value,
            curve,
        } = *b
        else {
            continue;
        };
        let nodes = s.mesh.group_nodes(group);
        if nodes.is_empty() {
            continue;
        }
        let at = nodes.iter().map(|&n| s.mesh.nodes[n][axis]).sum::<f64>() / nodes.len() as f64;
        let middle = 0.5 * (lo[axis] + hi[axis]);
        if (at - middle).abs() <= 1e-6 * (hi[axis] - lo[axis]) {
            continue;
        }
        let outward = (at - middle).signum();
        let pull = (0..=200)
            .map(|i| {
                let t = t_end * i as f64 / 200.0;
                outward * value * curve.map_or(1.0, |c| s.curves[c].value(t))
            })
            .fold(0.0, f64::max);
        if pull > 0.0 {
            let (what, unit) = match control {
                PlatenControl::Displacement => ("displacement", "m"),
                PlatenControl::Force => ("force", "N"),
            };
            let name = ["x", "y", "z"][axis];
            w.push(format!(
                "boundary on \"{}\": the frictionless platen pulls the sample ({what} {} along \
                 {name}, away from it): a contact platen can only push, but the face is held to \
                 it along {name} as if glued, while it slides freely sideways. Compression is \
                 {}{name} here; for a glued platen say contact = \"bonded\"",
                s.mesh.groups[group].name,
                si(outward * pull, unit),
                if outward > 0.0 { "−" } else { "+" }
            ));
        }
    }
    w
}

/// Dead (nominal) tractions above Hm/2: a dead load has no restoring
/// moment when the face tilts, and beyond the drained top layer's shear
/// stiffness (≈ Hm/2) a non-1D mode grows until an element compacts
/// (README, *Large strain in 3D*). The run then stopped on a compaction
/// that named the load and the parameters, with nothing said before (the
/// user trial of 2026-12-20, 9.81e5 Pa on Hm = 0.4 MPa).
fn tilting_dead_loads(s: &Setup3d) -> Vec<String> {
    let hm = s.mixture.solid.hm();
    let t_end = s.controls.t_end;
    let clock = |t: f64| s.clock(t);
    let mut w = Vec::new();
    for b in &s.boundaries {
        let Boundary::Traction {
            group, magnitude, ..
        } = b
        else {
            continue;
        };
        let peak = (0..=200)
            .map(|i| {
                clock(t_end * i as f64 / 200.0)
                    .magnitude(*magnitude, 1.0)
                    .abs()
            })
            .fold(0.0, f64::max);
        if peak > 0.5 * hm {
            w.push(format!(
                "boundary on \"{}\": a dead traction of {} is above Hm/2 = {}: a dead load has \
                 no restoring moment when the face tilts, and beyond the drained layer's shear \
                 stiffness the run can stop on a compaction (README, Large strain in 3D); a \
                 \"follower-pressure\" boundary has the same 1D solution and does not",
                s.mesh.groups[*group].name,
                si(peak, "Pa"),
                si(0.5 * hm, "Pa")
            ));
        }
    }
    w
}

pub fn case_warnings_3d(s: &Setup3d) -> Vec<String> {
    let (lo, hi) = s.mesh.bounding_box();
    let mut unused_load = Vec::new();
    // A `[load]` no boundary applies: check described it as applied, and
    // the history's `load` column showed it while every force was 0 (the
    // user trial of 2026-12-20, the follower-pressure boundary deleted).
    let t_end = s.controls.t_end;
    let loaded = (0..=200).any(|i| s.load.traction(t_end * i as f64 / 200.0) != 0.0);
    if loaded && !s.boundaries.iter().any(Boundary::follows_load) {
        unused_load.push(
            "load: no boundary applies it (a \"traction\" or \"follower-pressure\" boundary \
             without a value does): the sample is not loaded by it, and history.csv's load \
             column is only the curve"
                .to_string(),
        );
    }
    let mut w = warnings(
        &s.mixture,
        (hi - lo).amax(),
        "the mesh's largest extent",
        true,
    );
    if !s.regions.is_empty() {
        // The first region's material is `s.mixture`, warned on above
        // without its region's name.
        w.retain(|x| !x.starts_with("solid: with ν"));
        w.truncate(w.len() - material_warnings(&s.mixture, "").len());
        for (i, r) in s.regions.iter().enumerate() {
            let prefix = format!("region[{i}].");
            w.extend(material_warnings(&r.mixture, &prefix));
            w.extend(ellipticity_warning(&r.mixture, &prefix));
        }
    }
    w.extend(unused_load);
    w.extend(coarse_k0_profile(s));
    w.extend(compacting_displacements(s));
    w.extend(pulling_platens(s));
    w.extend(tilting_dead_loads(s));
    // The 1D-comparable columns need groups of these names (the user
    // trial of 2026-12-20: "cap" and "base" gave a top_displacement of 0).
    let missing: Vec<&str> = ["top", "bottom"]
        .into_iter()
        .filter(|g| s.mesh.group(g, 2).is_none())
        .collect();
    if !missing.is_empty() {
        w.push(format!(
            "mesh: no surface group named {}: history.csv's 1D columns ({}) report on groups \
             named \"top\" and \"bottom\" and stay empty; the <group>.* columns report on every \
             group",
            missing
                .iter()
                .map(|g| format!("\"{g}\""))
                .collect::<Vec<_>>()
                .join(" or "),
            if missing.len() == 2 {
                "top_displacement, top_outflow, psc_bottom, j_bottom, p_bottom"
            } else if missing[0] == "top" {
                "top_displacement, top_outflow"
            } else {
                "psc_bottom, j_bottom, p_bottom"
            }
        ));
    }
    // A depth profile of k0R outside the mesh: 1D refuses one outside [0, L],
    // 3D held it constant at its end value everywhere, without a word (the
    // user trial: z = [0, 2], the depths typed in mm).
    let mut materials = vec![("".to_string(), &s.mixture)];
    materials.extend(
        s.regions
            .iter()
            .enumerate()
            .map(|(i, r)| (format!("region[{i}]."), &r.mixture)),
    );
    // Once per profile: regions that inherit the top-level one were warned
    // of again under region[i] keys the file does not have.
    let mut seen: Vec<&K0Profile> = Vec::new();
    for (prefix, m) in materials {
        if seen.contains(&&m.conductivity.k0R) {
            continue;
        }
        seen.push(&m.conductivity.k0R);
        let (axis, z) = match &m.conductivity.k0R {
            K0Profile::Linear { axis, z, .. } | K0Profile::Exponential { axis, z, .. } => {
                (*axis, z.to_vec())
            }
            K0Profile::Table { axis, z, .. } => (*axis, z.clone()),
            K0Profile::Constant(_) | K0Profile::PerElement { .. } => continue,
        };
        let a = match axis {
            crate::material::conductivity::Axis::X => 0,
            crate::material::conductivity::Axis::Y => 1,
            crate::material::conductivity::Axis::Z => 2,
        };
        let (first, last) = (z[0], z[z.len() - 1]);
        let (mlo, mhi) = (lo[a], hi[a]);
        let slack = 1e-6 * (mhi - mlo);
        if first < mlo - slack || last > mhi + slack {
            let name = ["x", "y", "z"][a];
            w.push(format!(
                "{prefix}conductivity.k0R: the profile's {name} from {} to {} m is not within the \
                 mesh's {name} from {} to {} m, so the sample sees only part of it (or, outside \
                 it, its end value). Coordinates are in m: 2 mm is 2e-3",
                sig4(first),
                sig4(last),
                sig4(mlo),
                sig4(mhi)
            ));
        }
    }
    w
}

/// The most a k0R profile changes within one element, if more than
/// [`K0_RATIO_PER_ELEMENT`]: the mesh then resolves the profile coarsely.
///
/// DESIGN: the pressure is linear in an element (P1) and k0R enters its
/// flow at the quadrature points; where k0R changes several-fold across
/// an element the pressure there cannot follow. Under the 100×
/// exponential depth profile of `confined_1d_depth.toml`, the coarse
/// cylinder (up to 5.4× within an element) had J(0) = 1.012 at 100 s
/// under compression, psc(0) in tension and p(0) 5% above the load, and
/// the medium one (2.4×) J(0) = 1.0012, while u_top and the outflow
/// agreed with the 1D column to 0.1% on both; the default graded mesh
/// (below 1.22×) has J(0) = 0.9980 against 1D's 0.9979.
fn coarse_k0_profile(s: &Setup3d) -> Vec<String> {
    let mut worst: Option<(f64, usize)> = None;
    for (e, tet) in s.mesh.tets.iter().enumerate() {
        let k0 = &s.mixture_of(e).conductivity.k0R;
        if matches!(k0, K0Profile::Constant(_) | K0Profile::PerElement { .. }) {
            continue;
        }
        let (lo, hi) = tet[..4]
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), &v| {
                let k = k0.at(&s.mesh.nodes[v]);
                (lo.min(k), hi.max(k))
            });
        let ratio = hi / lo;
        if ratio > worst.map_or(K0_RATIO_PER_ELEMENT, |w| w.0) {
            worst = Some((ratio, e));
        }
    }
    let Some((ratio, e)) = worst else {
        return Vec::new();
    };
    let centre = s.mesh.tets[e][..4]
        .iter()
        .fold(nalgebra::Vector3::zeros(), |c, &v| {
            c + s.mesh.nodes[v] * 0.25
        });
    vec![format!(
        "conductivity.k0R: the profile changes k0R up to {}× within one element (gmsh element \
         {} at ({}, {}, {}) m): the mesh resolves it coarsely, and the pressure and strain \
         where it changes fastest can be off (the coarse cylinder at 5.4× per element: J(0) \
         = 1.012 under compression, against 0.998 in 1D; u_top and the outflow were right); \
         refine the mesh along the profile, to below {K0_RATIO_PER_ELEMENT}× per element",
        sig4(ratio),
        s.mesh.tet_ids[e],
        sig4(centre.x),
        sig4(centre.y),
        sig4(centre.z)
    )]
}

/// The largest change of k0R within one element a profile is resolved
/// by: the default cylinder takes the shipped 100× depth profile at below
/// 1.22× per element and agrees with 1D; the medium one at 2.4× does not.
const K0_RATIO_PER_ELEMENT: f64 = 1.5;

/// The case's flow law, for the heading: its regions' own if they
/// differ (a Darcy bone under Forchheimer cartilage was headed by the
/// case's one law).
pub fn flow_name(case: &Case) -> &'static str {
    let name = |f: &Flow| match f {
        Flow::Darcy => "Darcy",
        Flow::Forchheimer => "Darcy–Forchheimer",
    };
    let top = &case.model.flow;
    let mut flows = case.region.iter().map(|r| r.flow.as_ref().unwrap_or(top));
    match flows.next() {
        Some(first) if flows.any(|f| name(f) != name(first)) => {
            "Darcy and Darcy–Forchheimer by region"
        }
        Some(first) => name(first),
        None => name(top),
    }
}

/// `biphasic check`: validate a case and print its resolved parameters.
pub fn command(path: &Path, set: &[(String, String)]) -> Result<()> {
    use crate::app::check;
    let loaded = case::load(path, set)?;
    let flow = check::flow_name(&loaded.case);
    let (model, lines, warnings) = if loaded.case.model.kind == case::ModelKind::ThreeD {
        let s = loaded.case.setup_3d(path)?;
        let lines = check::describe_3d(&loaded, &s);
        let mut warnings = loaded.unused_overrides();
        warnings.extend(check::case_warnings_3d(&s));
        (format!("3D {flow} case"), lines, warnings)
    } else {
        let s = crate::app::run::setup_of(&loaded)?;
        let lines = check::describe_1d(&loaded, &s);
        let mut warnings = loaded.unused_overrides();
        warnings.extend(check::case_warnings_1d(&s));
        (format!("1D confined compression, {flow}"), lines, warnings)
    };
    check::print(
        &format!("{}: valid, {model}", path.display()),
        &lines,
        &warnings,
    );
    Ok(())
}
