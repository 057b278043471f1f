//! From a case to what the solvers take: every range and combination is
//! checked once, while the case is resolved into the 1D column's
//! [`Setup`] or the 3D problem's [`Setup3d`] (which reads the mesh: the
//! only place a run reads it). Every message names the file, the dotted
//! key, the offending value and what is allowed.
//!
//! DESIGN: `case` is the input format (plain serde data and its parsing);
//! this is the one place that knows both it and the physics types.

use crate::case::case_error;
use crate::case::*;
use crate::confined1d::{Scheme, Setup};
use crate::error::Result;
use crate::load::{LoadCurve, TopLoad};
use crate::material::conductivity::Axis;
use crate::material::{BetaLaw, Conductivity, FlowLaw, HolmesMow, K0Profile, Mixture, NamedBeta};
use crate::physics::problem::{
    Boundary, Controls, Magnitude, NewtonKind, PlatenControl, Region, Setup3d,
};

/// Chosen by `bench-3d` (see the README).
pub const DEFAULT_NEWTON: NewtonKind = NewtonKind::Modified;
/// Chosen by `bench-3d`: 5× faster than LU on the fine mesh, same answers.
pub const DEFAULT_LINEAR: crate::solver::sparse::LinearKind =
    crate::solver::sparse::LinearKind::Ldlt;
use std::path::Path;

struct Checker<'a> {
    path: &'a Path,
    /// put before every key: `region[1].` while a region's material is checked
    prefix: String,
}

impl<'a> Checker<'a> {
    fn new(path: &'a Path) -> Self {
        Checker {
            path,
            prefix: String::new(),
        }
    }

    fn fail<T>(&self, key: &str, message: impl Into<String>) -> Result<T> {
        Err(case_error(
            self.path,
            format!("{}{key}", self.prefix),
            message,
        ))
    }

    /// `value` must be finite and satisfy `ok`; `allowed` says what is.
    fn check(&self, key: &str, value: f64, ok: bool, allowed: &str) -> Result<f64> {
        if !value.is_finite() {
            return self.fail(
                key,
                format!("{} is not a finite number: must be {allowed}", short(value)),
            );
        }
        if !ok {
            return self.fail(
                key,
                format!("{} is out of range: must be {allowed}", short(value)),
            );
        }
        Ok(value)
    }

    fn positive(&self, key: &str, v: f64, unit: &str) -> Result<f64> {
        self.check(key, v, v > 0.0, &format!("> 0 ({unit})"))
    }

    /// A required number: "missing" when absent, else > 0.
    fn required_positive(&self, key: &str, v: Option<f64>, unit: &str) -> Result<f64> {
        match v {
            None => self.fail(key, format!("missing: give it in {unit}")),
            Some(v) => self.positive(key, v, unit),
        }
    }

    fn absent<T>(&self, key: &str, v: &Option<T>, why: &str) -> Result<()> {
        if v.is_some() {
            return self.fail(key, format!("not used {why}; remove it"));
        }
        Ok(())
    }
}

/// A number as a person reads it: plain between 1e-3 and 1e6, scientific
/// outside (1e300 was printed with its 301 digits).
pub fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-3..1e6).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A value of the case as it appears in a message, cut to about 80
/// characters (a 10 MB string made a 10 MB error line).
pub fn shown(v: &impl std::fmt::Display) -> String {
    let text = v.to_string();
    match text.char_indices().nth(80) {
        Some((cut, _)) => format!("{}… ({} characters)", &text[..cut], text.chars().count()),
        None => text,
    }
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn numbers(c: &Checker, key: &str, v: Option<&toml::Value>) -> Result<Vec<f64>> {
    let Some(toml::Value::Array(a)) = v else {
        return c.fail(key, "missing or not an array of numbers");
    };
    a.iter()
        .map(|x| number(x).map_or_else(|| c.fail(key, format!("{} is not a number", shown(x))), Ok))
        .collect()
}

impl Case {
    /// Check every key once.
    pub fn validate(&self, path: &Path) -> Result<()> {
        match self.model.kind {
            ModelKind::Confined1d => self.setup(path).map(|_| ()),
            ModelKind::ThreeD => self.setup_3d(path).map(|_| ()),
        }
    }

    fn solid_law(&self, c: &Checker) -> Result<HolmesMow> {
        let s = &self.solid;
        let hm_given = s.hm.is_some() || s.b.is_some() || s.nu.is_some();
        let febio_given = s.e.is_some() || s.v.is_some() || s.beta.is_some();
        let poisson = "in (−1, 0.5)";
        match (hm_given, febio_given) {
            (true, true) => c.fail(
                "solid",
                "give either (Hm, nu, b) or FEBio's (E, v, beta), not both",
            ),
            (false, false) => c.fail(
                "solid",
                "missing parameters: give (Hm, b) [and nu] or FEBio's (E, v, beta)",
            ),
            (true, false) => {
                let Some(hm) = s.hm else {
                    return c.fail("solid.Hm", "missing (aggregate modulus, Pa)");
                };
                let Some(b) = s.b else {
                    return c.fail("solid.b", "missing (exponential stiffening, > 0)");
                };
                let hm = c.positive("solid.Hm", hm, "Pa")?;
                let b = c.positive("solid.b", b, "dimensionless")?;
                let nu = s.nu.unwrap_or(0.0);
                let nu = c.check("solid.nu", nu, nu > -1.0 && nu < 0.5, poisson)?;
                Ok(HolmesMow::from_hm_nu(hm, nu, b))
            }
            (false, true) => {
                let (Some(e), Some(v), Some(beta)) = (s.e, s.v, s.beta) else {
                    return c.fail("solid", "FEBio parameters need all of E, v and beta");
                };
                let e = c.positive("solid.E", e, "Pa")?;
                let v = c.check("solid.v", v, v > -1.0 && v < 0.5, poisson)?;
                let beta = c.positive("solid.beta", beta, "dimensionless")?;
                Ok(HolmesMow::from_febio(e, v, beta))
            }
        }
    }

    /// `range`: the 1D column's [0, L] along z, or `None` in 3D (any axis,
    /// any coordinates).
    fn k0_profile(&self, c: &Checker, range: Option<f64>) -> Result<K0Profile> {
        let key = "conductivity.k0R";
        let v = &self.conductivity.k0r;
        if let Some(k) = number(v) {
            return Ok(K0Profile::Constant(c.positive(key, k, "m⁴/(N·s)")?));
        }
        let toml::Value::Table(t) = v else {
            return c.fail(
                key,
                format!(
                    "{} must be a number (m⁴/(N·s)) or a profile table",
                    shown(v)
                ),
            );
        };
        if let Some(file) = t.get("file") {
            return self.k0_per_element(c, t, file, range);
        }
        for k in t.keys() {
            if !["profile", "axis", "z", "values"].contains(&k.as_str()) {
                return c.fail(
                    &format!("{key}.{k}"),
                    "unknown key; a profile has profile, axis, z, values (a per-element k0R: \
                     file)",
                );
            }
        }
        // The value as the case wrote it ("x", 3), not as Rust holds it.
        let written = |a: Option<&str>| {
            a.map_or_else(
                || t.get("axis").map_or(String::new(), |v| v.to_string()),
                |s| format!("\"{s}\""),
            )
        };
        let axis = match (t.get("axis").map(|a| a.as_str()), range) {
            (None, _) | (Some(Some("z")), _) => Axis::Z,
            (Some(Some("x")), None) => Axis::X,
            (Some(Some("y")), None) => Axis::Y,
            (Some(other), Some(_)) => {
                return c.fail(
                    &format!("{key}.axis"),
                    format!("{}: the 1D column runs along \"z\"", written(other)),
                );
            }
            (Some(other), None) => {
                return c.fail(
                    &format!("{key}.axis"),
                    format!("{}: expected \"x\", \"y\" or \"z\"", written(other)),
                )
            }
        };
        let z = numbers(c, &format!("{key}.z"), t.get("z"))?;
        let values = numbers(c, &format!("{key}.values"), t.get("values"))?;
        if z.len() != values.len() || z.len() < 2 {
            return c.fail(
                key,
                format!(
                    "z and values need the same length, at least 2 (got {} and {})",
                    z.len(),
                    values.len()
                ),
            );
        }
        if z.windows(2).any(|w| !(w[1] > w[0])) {
            return c.fail(&format!("{key}.z"), "must be strictly increasing (m)");
        }
        if let Some(length) = range {
            if z.iter()
                .any(|&zi| zi < -1e-12 * length || zi > length * (1.0 + 1e-12))
            {
                return c.fail(
                    &format!("{key}.z"),
                    format!("coordinates must lie in [0, L = {length}] m"),
                );
            }
        }
        for (i, &k) in values.iter().enumerate() {
            c.positive(&format!("{key}.values[{i}]"), k, "m⁴/(N·s)")?;
        }
        let two = |name: &str| -> Result<([f64; 2], [f64; 2])> {
            if z.len() != 2 {
                return c.fail(key, format!("a {name} profile takes exactly two points; use profile = \"table\" for more"));
            }
            Ok(([z[0], z[1]], [values[0], values[1]]))
        };
        match t.get("profile").and_then(|p| p.as_str()) {
            Some("linear") => {
                let (z, values) = two("linear")?;
                Ok(K0Profile::Linear { axis, z, values })
            }
            Some("exponential") => {
                let (z, values) = two("exponential")?;
                Ok(K0Profile::Exponential { axis, z, values })
            }
            Some("table") => Ok(K0Profile::Table { axis, z, values }),
            other => c.fail(
                &format!("{key}.profile"),
                format!("{other:?}: expected \"linear\", \"exponential\" or \"table\""),
            ),
        }
    }

    fn beta_law(&self, c: &Checker, mu_f: f64) -> Result<BetaLaw> {
        let Some(fo) = &self.forchheimer else {
            return c.fail(
                "forchheimer.beta",
                "missing: model.flow = \"forchheimer\" needs a β law (see `biphasic laws`)",
            );
        };
        let tau = c.positive("forchheimer.tau", fo.tau, "dimensionless")?;
        let key = "forchheimer.beta";
        match &fo.beta {
            toml::Value::String(name) => match NamedBeta::from_name(name) {
                Some(law) => Ok(BetaLaw::named(law, tau, mu_f)),
                None => {
                    let names: Vec<&str> = NamedBeta::ALL.iter().map(|l| l.name()).collect();
                    c.fail(
                        key,
                        format!(
                            "unknown law {}; expected one of {}",
                            shown(&format!("{name:?}")),
                            names.join(", ")
                        ),
                    )
                }
            },
            toml::Value::Table(t) => {
                let get = |k: &str, default: Option<f64>| -> Result<f64> {
                    match t.get(k) {
                        Some(v) => number(v).map_or_else(
                            || {
                                c.fail(
                                    &format!("{key}.{k}"),
                                    format!("{} is not a number", shown(v)),
                                )
                            },
                            Ok,
                        ),
                        None => {
                            default.map_or_else(|| c.fail(&format!("{key}.{k}"), "missing"), Ok)
                        }
                    }
                };
                for k in t.keys() {
                    if !["c0", "c1", "c2", "c3", "tau"].contains(&k.as_str()) {
                        return c.fail(
                            &format!("{key}.{k}"),
                            "unknown key; a custom law has c0, c1, c2, c3, tau",
                        );
                    }
                }
                let c0 = c.positive(&format!("{key}.c0"), get("c0", None)?, "the law's units")?;
                let c1 = c.check(&format!("{key}.c1"), get("c1", None)?, true, "finite")?;
                let c2 = c.check(&format!("{key}.c2"), get("c2", Some(0.0))?, true, "finite")?;
                let c3 = c.check(&format!("{key}.c3"), get("c3", Some(0.0))?, true, "finite")?;
                let tau = c.positive(
                    &format!("{key}.tau"),
                    get("tau", Some(tau))?,
                    "dimensionless",
                )?;
                Ok(BetaLaw::Power {
                    c0,
                    c1,
                    c2,
                    c3,
                    tau,
                    mu_f,
                })
            }
            v => match number(v) {
                Some(b) => Ok(BetaLaw::Constant(c.check(
                    key,
                    b,
                    b >= 0.0,
                    ">= 0 (1/m)",
                )?)),
                None => c.fail(
                    key,
                    format!(
                        "{}: expected a law name, a custom table or a number",
                        shown(v)
                    ),
                ),
            },
        }
    }

    /// The `[load]` table. `column`: the 1D column's `(L, φsR)`, which a
    /// displacement load needs (it is refused in 3D, where a displacement
    /// is a `[[boundary]]`).
    fn load_curve(&self, c: &Checker, column: Option<(f64, f64)>) -> Result<TopLoad> {
        let Some(l) = &self.load else {
            if column.is_some() {
                return c.fail(
                    "load",
                    "missing: the 1D column needs a [load] table (a traction or a displacement of its top)",
                );
            }
            return Ok(TopLoad::Traction(LoadCurve::Step { value: 0.0 }));
        };
        if l.kind != LoadKind::Displacement {
            c.absent(
                "load.displacement",
                &l.displacement,
                "by a traction load (kind = \"displacement\" prescribes the top's displacement)",
            )?;
        }
        let traction = match l.kind {
            LoadKind::Displacement => {
                return self
                    .displacement_curve(c, l, column)
                    .map(TopLoad::Displacement)
            }
            LoadKind::RampHold => {
                c.absent("load.points", &l.points, "by a ramp-hold load")?;
                let t_ramp = c.required_positive("load.t_ramp", l.t_ramp, "s")?;
                resolvable_ramp(c, "load.t_ramp", t_ramp, self.time.t_end)?;
                match (l.gamma, l.traction) {
                    (Some(gamma), None) => {
                        let gamma = c.check("load.gamma", gamma, gamma >= 0.0, ">= 0 (kg)")?;
                        let Some(rc) = self.geometry.rc else {
                            return c.fail("geometry.Rc", "missing: load.gamma is a force, and the radius turns it into a traction");
                        };
                        Ok(LoadCurve::paper(gamma, rc, t_ramp))
                    }
                    (None, Some(tr)) => Ok(LoadCurve::RampHold {
                        peak: c.check("load.traction", tr, true, "finite (Pa)")?,
                        t_ramp,
                    }),
                    _ => c.fail(
                        "load",
                        "a ramp-hold load needs exactly one of gamma (kg) or traction (Pa)",
                    ),
                }
            }
            LoadKind::Step => {
                c.absent("load.points", &l.points, "by a step load")?;
                c.absent(
                    "load.gamma",
                    &l.gamma,
                    "by a step load (give traction in Pa)",
                )?;
                c.absent("load.t_ramp", &l.t_ramp, "by a step load")?;
                let tr = l.traction.map_or_else(
                    || c.fail("load.traction", "missing (Pa, negative in compression)"),
                    Ok,
                )?;
                Ok(LoadCurve::Step {
                    value: c.check("load.traction", tr, true, "finite (Pa)")?,
                })
            }
            LoadKind::Table => {
                c.absent("load.gamma", &l.gamma, "by a table load")?;
                c.absent("load.traction", &l.traction, "by a table load")?;
                c.absent("load.t_ramp", &l.t_ramp, "by a table load")?;
                table_curve(c, "load.points", &l.points, "traction", self.time.t_end)
            }
        };
        traction.map(TopLoad::Traction)
    }

    /// `[load] kind = "displacement"`: the top platen's u_top(t) (m), a
    /// ramp-hold to `displacement` over `t_ramp` or a table from [0, 0].
    fn displacement_curve(
        &self,
        c: &Checker,
        l: &Load,
        column: Option<(f64, f64)>,
    ) -> Result<LoadCurve> {
        let Some((length, phi)) = column else {
            return c.fail(
                "load.kind",
                "\"displacement\" is the 1D column's platen; in 3D prescribe it on the platen's \
                 group: [[boundary]] kind = \"displacement\", components = [\"z\"], value (m) \
                 and a curve, with [load] kind = \"step\", traction = 0",
            );
        };
        let result = "(the traction is the result)";
        c.absent(
            "load.gamma",
            &l.gamma,
            &format!("by a displacement load {result}"),
        )?;
        c.absent(
            "load.traction",
            &l.traction,
            &format!("by a displacement load {result}"),
        )?;
        // J = 1 + u_top/L is the drained state: it must stay above φsR.
        let floor = -(1.0 - phi) * length;
        let allowed = format!(
            "> −(1 − phi_sR)·L = {} m (negative in compression; at or below it the drained \
             column, J = 1 + u_top/L, is compacted)",
            short(floor)
        );
        let in_range = |key: &str, u: f64| c.check(key, u, u > floor, &allowed);
        match (l.displacement, &l.points) {
            (Some(u), None) => {
                let u = in_range("load.displacement", u)?;
                let t_ramp = c.required_positive("load.t_ramp", l.t_ramp, "s")?;
                resolvable_ramp(c, "load.t_ramp", t_ramp, self.time.t_end)?;
                Ok(LoadCurve::RampHold { peak: u, t_ramp })
            }
            (None, Some(_)) => {
                c.absent("load.t_ramp", &l.t_ramp, "by a displacement table")?;
                let curve = table_curve(c, "load.points", &l.points, "u_top (m)", self.time.t_end)?;
                let points = l.points.as_deref().unwrap_or_default();
                if let Some(&[_, u0]) = points.first().filter(|p| p[1] != 0.0) {
                    return c.fail(
                        "load.points[0]",
                        format!(
                            "must be [0, 0] (starts at u_top = {} m): the column starts \
                             unstrained, and a jump of the platen would need an infinite outflow",
                            short(u0)
                        ),
                    );
                }
                for (i, p) in points.iter().enumerate() {
                    in_range(&format!("load.points[{i}]"), p[1])?;
                }
                Ok(curve)
            }
            (None, None) => c.fail(
                "load.displacement",
                "missing: the top's displacement at the end of the ramp (m, negative in \
                 compression) with load.t_ramp, or load.points = [[t, u_top], …]",
            ),
            (Some(_), Some(_)) => c.fail(
                "load",
                "a displacement load takes either displacement (m) with t_ramp, or points, not both",
            ),
        }
    }

    /// A force-driven platen's nodes share one unknown along its axis: no
    /// other boundary may hold any of them along it, or the platen would be
    /// both driven and pinned. Two platens may not share a node either.
    fn platens_are_free_to_move(
        c: &Checker,
        mesh: &crate::mesh::Mesh,
        boundaries: &[Boundary],
        origin: &[usize],
    ) -> Result<()> {
        for (i, b) in boundaries.iter().enumerate() {
            let Boundary::Platen { group, axis, .. } = *b else {
                continue;
            };
            let mine: std::collections::HashSet<usize> =
                mesh.group_nodes(group).into_iter().collect();
            for (j, other) in boundaries.iter().enumerate() {
                let holds = match *other {
                    _ if j == i => None,
                    Boundary::Displacement {
                        group, components, ..
                    } => components[axis].then_some(group),
                    Boundary::Platen { group, .. } => Some(group),
                    _ => None,
                };
                let Some(g) = holds else { continue };
                let is_force = matches!(
                    b,
                    Boundary::Platen {
                        control: PlatenControl::Force,
                        ..
                    }
                );
                let is_platen = matches!(other, Boundary::Platen { .. });
                if (is_force || is_platen) && mesh.group_nodes(g).iter().any(|n| mine.contains(n)) {
                    let axes = ["x", "y", "z"];
                    return c.fail(
                        &format!("boundary[{}]", origin[i]),
                        format!(
                            "the platen on {:?} shares nodes with boundary[{}] on {:?}, which {} \
                             along {}: a platen must be the only thing that moves its nodes \
                             along its axis (hold the other group away from the platen's edge, \
                             or drive the platen by its displacement)",
                            mesh.groups[group].name,
                            origin[j],
                            mesh.groups[g].name,
                            if is_platen {
                                "is another platen"
                            } else {
                                "holds them"
                            },
                            axes[axis]
                        ),
                    );
                }
            }
        }
        Ok(())
    }

    /// `load.gamma` is a mass on the paper's sample, spread over π Rc²: on
    /// a mesh whose loaded face has another area that traction is not the
    /// force the user meant (a 3 mm plug got 2.83 N instead of 1.96 N).
    fn gamma_matches_the_mesh(
        &self,
        c: &Checker,
        mesh: &crate::mesh::Mesh,
        boundaries: &[Boundary],
    ) -> Result<()> {
        let (Some(gamma), Some(rc)) = (self.load.as_ref().and_then(|l| l.gamma), self.geometry.rc)
        else {
            return Ok(());
        };
        let nominal = std::f64::consts::PI * rc * rc;
        for b in boundaries {
            let group = match b {
                Boundary::Traction {
                    group,
                    magnitude: Magnitude::Load,
                    ..
                }
                | Boundary::FollowerPressure {
                    group,
                    magnitude: Magnitude::Load,
                } => *group,
                _ => continue,
            };
            let area = crate::fe::group_area(mesh, group);
            if (area - nominal).abs() > 0.01 * nominal {
                return c.fail(
                    "load.gamma",
                    format!(
                        "{gamma} kg is spread over π Rc² = {:.4} mm² (geometry.Rc = {rc:e} m), \
                         but the loaded group \"{}\" has an area of {:.4} mm²: the force on \
                         it would be {:.4} N, not γ g0 = {:.4} N. Set geometry.Rc to the \
                         mesh's radius, or give the load as load.traction (Pa)",
                        nominal * 1e6,
                        mesh.groups[group].name,
                        area * 1e6,
                        gamma * crate::load::G0 * area / nominal,
                        gamma * crate::load::G0
                    ),
                );
            }
        }
        Ok(())
    }

    /// `solver.petsc_options`, for `solver.linear = "petsc"` only; and
    /// "petsc" only in a build that has it.
    fn petsc_options(
        &self,
        c: &Checker,
        linear: crate::solver::sparse::LinearKind,
    ) -> Result<String> {
        let petsc = linear == crate::solver::sparse::LinearKind::Petsc;
        if petsc && !crate::solver::linear::HAVE_PETSC {
            return c.fail(
                "solver.linear",
                "\"petsc\" needs the PETSc backend, which this build does not have: \
                 rebuild with `cargo build --release --features petsc` (Debian: \
                 apt-get install libpetsc-real-dev), or use \"ldlt\" or \"lu\"",
            );
        }
        let options = self.solver.as_ref().and_then(|s| s.petsc_options.clone());
        match options {
            Some(_) if !petsc => c.fail(
                "solver.petsc_options",
                "only used with solver.linear = \"petsc\"",
            ),
            Some(o) if o.contains('\0') => c.fail("solver.petsc_options", "contains a NUL byte"),
            Some(o) => Ok(o),
            None => Ok(String::new()),
        }
    }

    /// `output.groups` as group indices (`None`: every surface group).
    fn output_groups(
        &self,
        c: &Checker,
        mesh: &crate::mesh::Mesh,
        mesh_path: &Path,
    ) -> Result<Option<Vec<usize>>> {
        let Some(names) = &self.output.groups else {
            return Ok(None);
        };
        let mut out = Vec::new();
        for (i, n) in names.iter().enumerate() {
            match mesh.group(n, 2) {
                Some(g) => out.push(g),
                None => {
                    return c.fail(
                        &format!("output.groups[{i}]"),
                        format!(
                            "{} is not a surface group of {}; it has: {}",
                            shown(&format!("{n:?}")),
                            mesh_path.display(),
                            mesh.group_names(2).join(", ")
                        ),
                    )
                }
            }
        }
        Ok(Some(out))
    }

    /// `[[output.probe]]`: each point's element and reference coordinates.
    fn probes(
        &self,
        c: &Checker,
        mesh: &crate::mesh::Mesh,
        mesh_path: &Path,
    ) -> Result<Vec<crate::physics::observe::Probe>> {
        let mut out: Vec<crate::physics::observe::Probe> = Vec::new();
        for (i, p) in self.output.probe.iter().enumerate() {
            let key = |k: &str| format!("output.probe[{i}].{k}");
            let name = p.name.clone().unwrap_or_else(|| format!("probe{i}"));
            if name.is_empty() || name.contains([',', '"', '\n', '.']) {
                return c.fail(&key("name"), format!("{name:?}: must be non-empty, without commas, quotes or dots (it names CSV columns <name>.u_x, …)"));
            }
            if out.iter().any(|q| q.name == name) || mesh.groups.iter().any(|g| g.name == name) {
                return c.fail(&key("name"), format!("{name:?} is already the name of a probe or of a mesh group; give each probe its own"));
            }
            let x = nalgebra::Vector3::new(p.at[0], p.at[1], p.at[2]);
            if !x.iter().all(|v| v.is_finite()) {
                return c.fail(&key("at"), "must be three finite numbers (m)");
            }
            let Some((tet, xi)) = crate::physics::observe::locate(mesh, &x) else {
                let (lo, hi) = mesh.bounding_box();
                let mm = crate::physics::problem::format_mm;
                let boxed = (0..3).all(|a| x[a] >= lo[a] && x[a] <= hi[a]);
                // Inside the box but in no element: the point lies between a
                // curved surface and the straight-sided elements' facets, or
                // in a hole (the user trial of 2026-12-20: a point under a
                // dome, next to a box that contains it). Name the nearest node.
                let hint = if boxed {
                    let near = mesh
                        .nodes
                        .iter()
                        .min_by(|a, b| (*a - x).norm().total_cmp(&(*b - x).norm()))
                        .expect("a mesh has nodes");
                    format!(
                        ": it is within the mesh's bounding box but in no element (between a \
                         curved surface and the elements' straight facets, or in a hole); the \
                         nearest node is {} mm away, at {}",
                        crate::app::units::sig4(1e3 * (near - x).norm()),
                        mm(&[near.x, near.y, near.z])
                    )
                } else {
                    "; positions are in m".to_string()
                };
                return c.fail(
                    &key("at"),
                    format!(
                        "{} is not inside {} (it spans {} to {}){hint}",
                        mm(&p.at),
                        mesh_path.display(),
                        mm(&[lo.x, lo.y, lo.z]),
                        mm(&[hi.x, hi.y, hi.z]),
                    ),
                );
            };
            out.push(crate::physics::observe::Probe { name, tet, xi });
        }
        Ok(out)
    }

    /// The parts every model shares: material, load, time, output.
    fn common(&self, c: &Checker, profile_range: Option<f64>) -> Result<Common> {
        let mixture = self.mixture_of(c, profile_range)?;
        if let Some(rc) = self.geometry.rc {
            c.positive("geometry.Rc", rc, "m")?;
        }
        let load = self.load_curve(c, profile_range.map(|l| (l, mixture.phi_sR)))?;
        let t = &self.time;
        let t_end = c.positive("time.t_end", t.t_end, "s")?;
        if let Some(rtol) = t.rtol {
            c.check("time.rtol", rtol, rtol > 0.0 && rtol <= 0.1, "in (0, 0.1]")?;
        }
        c.positive("time.atol", t.atol, "units of J")?;
        for (i, &ot) in self.output.times.iter().enumerate() {
            c.check(
                &format!("output.times[{i}]"),
                ot,
                (0.0..=t_end).contains(&ot),
                &format!("in [0, t_end = {t_end}] s"),
            )?;
        }
        Ok(Common {
            mixture,
            load,
            t_end,
        })
    }

    /// `k0R = { file = "…" }`: one value per tetrahedron, read once the
    /// mesh is (`resolve_per_element_k0`); the file is relative to the
    /// case's folder, as the mesh is.
    fn k0_per_element(
        &self,
        c: &Checker,
        t: &toml::map::Map<String, toml::Value>,
        file: &toml::Value,
        range: Option<f64>,
    ) -> Result<K0Profile> {
        let key = "conductivity.k0R.file";
        if let Some(other) = t.keys().find(|k| *k != "file") {
            return c.fail(
                &format!("conductivity.k0R.{other}"),
                "a per-element k0R takes only file (a profile takes profile, axis, z, values)",
            );
        }
        let Some(name) = file.as_str() else {
            return c.fail(
                key,
                format!("{}: expected a file name in quotes", shown(file)),
            );
        };
        if range.is_some() {
            return c.fail(
                key,
                "a per-element k0R needs a 3D mesh; the 1D column takes a number or a depth \
                 profile",
            );
        }
        Ok(K0Profile::PerElement {
            file: c.path.parent().unwrap_or(Path::new(".")).join(name),
            key: format!("{}{key}", c.prefix),
            values: Default::default(),
        })
    }

    /// The material: solid, fluid, mixture, conductivity and flow law.
    fn mixture_of(&self, c: &Checker, profile_range: Option<f64>) -> Result<Mixture> {
        let solid = self.solid_law(c)?;
        let rho = c.positive("fluid.rho", self.fluid.rho, "kg/m³")?;
        let mu = c.positive("fluid.mu", self.fluid.mu, "Pa·s")?;
        let phi = self.mixture.phi_sr;
        let phi = c.check("mixture.phi_sR", phi, phi > 0.0 && phi < 1.0, "in (0, 1)")?;
        let k = &self.conductivity;
        if k.law == ConductivityLaw::Constant && (k.m0 != 0.0 || k.m1 != 0.0) {
            return c.fail(
                "conductivity.m0",
                "the constant law takes no m0/m1; use law = \"holmes-mow\"",
            );
        }
        for (key, v) in [
            ("conductivity.m0", k.m0),
            ("conductivity.m1", k.m1),
            ("conductivity.m0_1", k.m0_1),
            ("conductivity.m1_1", k.m1_1),
        ] {
            c.check(key, v, v >= 0.0, ">= 0 (dimensionless)")?;
        }
        c.check("conductivity.k1R", k.k1r, k.k1r >= 0.0, ">= 0 (m⁴/(N·s))")?;
        let conductivity = Conductivity {
            k0R: self.k0_profile(c, profile_range)?,
            m0: k.m0,
            m1: k.m1,
            k1R: k.k1r,
            m0_1: k.m0_1,
            m1_1: k.m1_1,
            phi_sR: phi,
        };
        let flow = match self.model.flow {
            Flow::Darcy => FlowLaw::Darcy,
            Flow::Forchheimer => FlowLaw::Forchheimer {
                beta: self.beta_law(c, mu)?,
                rho_f: rho,
            },
        };
        Ok(Mixture {
            solid,
            conductivity,
            flow,
            phi_sR: phi,
        })
    }

    /// The materials of the mesh's volume groups (issue 9, item 2): none
    /// for a single-volume mesh without `[[region]]` (the top-level
    /// material is everywhere), else one per group, each the top-level
    /// tables with the region's own in their place.
    fn regions_of(
        &self,
        c: &Checker,
        mesh: &crate::mesh::Mesh,
        mesh_path: &Path,
    ) -> Result<(Vec<Region>, Vec<usize>)> {
        let volumes: Vec<usize> = (0..mesh.groups.len())
            .filter(|&g| mesh.groups[g].dim == 3)
            .collect();
        let names = || mesh.group_names(3).join(", ");
        if self.region.is_empty() {
            if volumes.len() > 1 {
                return c.fail(
                    "region",
                    format!(
                        "{} has {} volume groups ({}): give each its material with a \
                         [[region]] (group = \"…\"), so that none is given another's silently",
                        mesh_path.display(),
                        volumes.len(),
                        names()
                    ),
                );
            }
            return Ok((Vec::new(), Vec::new()));
        }
        let mut of_group: Vec<Option<usize>> = vec![None; mesh.groups.len()];
        let mut regions = Vec::new();
        for (i, r) in self.region.iter().enumerate() {
            let key = format!("region[{i}].group");
            let Some(g) = mesh.group(&r.group, 3) else {
                return c.fail(
                    &key,
                    format!(
                        "{} is not a volume group of {}; it has: {}",
                        shown(&format!("{:?}", r.group)),
                        mesh_path.display(),
                        names()
                    ),
                );
            };
            if of_group[g].is_some() {
                return c.fail(&key, format!("{:?} has a region already", r.group));
            }
            let mut case = self.clone();
            if let Some(v) = &r.solid {
                case.solid = v.clone();
            }
            if let Some(v) = &r.mixture {
                case.mixture = v.clone();
            }
            if let Some(v) = &r.conductivity {
                case.conductivity = v.clone();
            }
            if let Some(v) = &r.forchheimer {
                case.forchheimer = Some(v.clone());
            }
            if let Some(f) = r.flow {
                case.model.flow = f;
            }
            let rc = Checker {
                path: c.path,
                prefix: format!("region[{i}]."),
            };
            let mixture = case.mixture_of(&rc, None)?;
            of_group[g] = Some(regions.len());
            regions.push(Region {
                name: r.group.clone(),
                mixture,
            });
        }
        if let Some(&g) = volumes.iter().find(|&&g| of_group[g].is_none()) {
            return c.fail(
                "region",
                format!(
                    "the volume group {:?} of {} has no [[region]]: every volume group needs one",
                    mesh.groups[g].name,
                    mesh_path.display()
                ),
            );
        }
        let tet_region = mesh
            .tet_group
            .iter()
            .map(|&g| of_group[g].expect("every volume group has a region"))
            .collect();
        Ok((regions, tet_region))
    }

    /// Validate everything and resolve the case into the 1D solver's inputs.
    pub fn setup(&self, path: &Path) -> Result<Setup> {
        let c = &Checker::new(path);
        if self.model.kind != ModelKind::Confined1d {
            return c.fail("model.kind", "this is a 3D case; use setup_3d");
        }
        let Some(length) = self.geometry.length else {
            return c.fail("geometry.L", "missing: the 1D column needs its height (m)");
        };
        let length = c.positive("geometry.L", length, "m")?;
        self.no_keys_of_the_other_model(c)?;
        let common = self.common(c, Some(length))?;
        let d = &self.discretisation.clone().unwrap_or_default();
        if d.scheme == SchemeName::Paper && matches!(common.load, TopLoad::Displacement(_)) {
            return c.fail(
                "discretisation.scheme",
                "\"paper\" ([57]–[59]) is written for a loaded top; displacement control \
                 (load.kind = \"displacement\") needs the conservative scheme, whose discrete \
                 mass balance keeps ∫(J − 1) dZ = u_top exactly",
            );
        }
        let nodes = d.nodes.unwrap_or(DEFAULT_NODES);
        if !(3..=1_000_000).contains(&nodes) {
            return c.fail(
                "discretisation.nodes",
                format!("{nodes} is out of range: must be in [3, 1000000]"),
            );
        }
        let scheme = match d.scheme {
            SchemeName::Conservative => Scheme::Conservative,
            SchemeName::Paper => Scheme::Paper,
        };
        let grading = match (scheme, d.grading) {
            (Scheme::Paper, Some(g)) if g != 1.0 => {
                return c.fail(
                    "discretisation.grading",
                    format!("{g}: the paper scheme [57]–[59] needs uniform nodes (grading = 1)"),
                );
            }
            (Scheme::Paper, _) => 1.0,
            (Scheme::Conservative, g) => {
                let g = g.unwrap_or_else(|| {
                    crate::confined1d::default_grading(nodes, DEFAULT_GRADING, DEFAULT_NODES)
                });
                // Up to the refined grids a run reports (summary.json's
                // grid.grading, ~1e7 after a few refinements), so that one
                // can be given back to pin it.
                c.check(
                    "discretisation.grading",
                    g,
                    (1.0..=1e8).contains(&g),
                    "in [1, 1e8]",
                )?
            }
        };
        Ok(Setup {
            mixture: common.mixture,
            load: common.load,
            length,
            nodes,
            grading,
            scheme,
            t_end: common.t_end,
            rtol: self.time.rtol.unwrap_or(DEFAULT_RTOL_1D),
            atol: self.time.atol,
            output_times: self.output.times.clone(),
            refine_top: scheme == Scheme::Conservative && d.nodes.is_none() && d.grading.is_none(),
        })
    }

    /// Keys that only the other model reads are errors, so that a case
    /// never runs with part of it silently ignored.
    fn no_keys_of_the_other_model(&self, c: &Checker) -> Result<()> {
        // The key to name: a table's first key where the case set one (a
        // `--set solver.keep_element_data=…` names that, not `solver`).
        fn within<T: serde::Serialize>(table: &str, value: &Option<T>) -> Option<String> {
            let value = value.as_ref()?;
            let first = match toml::Value::try_from(value) {
                Ok(toml::Value::Table(t)) => t.keys().next().cloned(),
                _ => None,
            };
            Some(first.map_or(table.to_string(), |k| format!("{table}.{k}")))
        }
        let named = |key: &str, is_there: bool| is_there.then(|| key.to_string());
        let (kind, other, found) = match self.model.kind {
            ModelKind::Confined1d => (
                "confined-1d",
                "3D solver's",
                within("mesh", &self.mesh)
                    .or_else(|| named("boundary", !self.boundary.is_empty()))
                    .or_else(|| named("curves", !self.curves.is_empty()))
                    .or_else(|| within("solver", &self.solver))
                    .or_else(|| named("region", !self.region.is_empty()))
                    .or_else(|| named("output.groups", self.output.groups.is_some()))
                    .or_else(|| named("output.probe", !self.output.probe.is_empty())),
            ),
            ModelKind::ThreeD => (
                "3d",
                "1D column's",
                within("discretisation", &self.discretisation)
                    .or_else(|| named("geometry.L", self.geometry.length.is_some())),
            ),
        };
        if let Some(key) = found {
            return c.fail(
                &key,
                format!("is a {other} key, and this case has model.kind = \"{kind}\": remove it"),
            );
        }
        Ok(())
    }

    /// Validate a 3D case and read its mesh.
    pub fn setup_3d(&self, path: &Path) -> Result<Setup3d> {
        let c = &Checker::new(path);
        if self.model.kind != ModelKind::ThreeD {
            return c.fail("model.kind", "this is a 1D case; use setup");
        }
        self.no_keys_of_the_other_model(c)?;
        let common = self.common(c, None)?;
        let Some(mesh_input) = &self.mesh else {
            return c.fail("mesh.file", "missing: a 3D case needs a gmsh mesh");
        };
        let mesh_path = path
            .parent()
            .unwrap_or(Path::new("."))
            .join(&mesh_input.file);
        if !mesh_path.is_file() {
            // It said "../../meshes/x.msh: No such file or directory",
            // naming neither the case, the key nor where it looked.
            let tried = std::path::absolute(&mesh_path).unwrap_or(mesh_path.clone());
            return c.fail(
                "mesh.file",
                format!(
                    "{}: no such file (relative to the case file's folder; tried {})",
                    shown(&format!("{:?}", mesh_input.file)),
                    tried.display()
                ),
            );
        }
        let mesh = crate::mesh::read(&mesh_path)?;
        let (regions, tet_region) = self.regions_of(c, &mesh, &mesh_path)?;
        if self.boundary.is_empty() {
            return c.fail(
                "boundary",
                "no boundary conditions: give [[boundary]] entries (see the README)",
            );
        }
        // Named curves: dimensionless factors for boundary values.
        let mut curve_names: Vec<String> = Vec::new();
        let mut curves = Vec::new();
        for (name, input) in &self.curves {
            curves.push(self.curve_of(c, &format!("curves.{name}"), input)?);
            curve_names.push(name.clone());
        }
        let mut boundaries = Vec::new();
        // the [[boundary]] entry each resolved boundary comes from
        let mut origin = Vec::new();
        for (i, b) in self.boundary.iter().enumerate() {
            let key = |k: &str| format!("boundary[{i}].{k}");
            // Displacements may hold physical curves and points too (a
            // point or an edge is how a free body is held without stiffening it).
            let lower = |d| {
                if b.kind == BoundaryKind::Displacement {
                    mesh.group(&b.group, d)
                } else {
                    None
                }
            };
            let Some(group) = mesh
                .group(&b.group, 2)
                .or_else(|| lower(1))
                .or_else(|| lower(0))
            else {
                let mut others = String::new();
                for (d, what) in [(1, "curves"), (0, "points")] {
                    let names = mesh.group_names(d);
                    if !names.is_empty() {
                        others += &format!("; {what}: {}", names.join(", "));
                    }
                }
                return c.fail(
                    &key("group"),
                    format!(
                        "{} is not a surface group of {}; it has: {}{others}",
                        shown(&format!("{:?}", b.group)),
                        mesh_path.display(),
                        mesh.group_names(2).join(", ")
                    ),
                );
            };
            let number = |v: &toml::Value| number(v);
            let scalar = |default: Option<f64>| -> Result<f64> {
                match &b.value {
                    None => default.map_or_else(|| c.fail(&key("value"), "missing"), Ok),
                    Some(v) => number(v).map_or_else(
                        || c.fail(&key("value"), format!("{} is not a number", shown(v))),
                        |x| c.check(&key("value"), x, true, "finite"),
                    ),
                }
            };
            let forbid = |k: &str, present: bool| -> Result<()> {
                if present {
                    c.fail(
                        &key(k),
                        format!("not used by a {:?} condition; remove it", b.kind),
                    )
                } else {
                    Ok(())
                }
            };
            let curve = match &b.curve {
                None => None,
                Some(name) => match curve_names.iter().position(|n| n == name) {
                    Some(i) => Some(i),
                    None => {
                        return c.fail(
                            &key("curve"),
                            format!(
                                "{} is not defined; define it as [curves.{}] (there are: {})",
                                shown(&format!("{name:?}")),
                                shown(name),
                                if curve_names.is_empty() {
                                    "none".to_string()
                                } else {
                                    curve_names.join(", ")
                                }
                            ),
                        )
                    }
                },
            };
            // A traction or follower pressure without a value follows [load];
            // with a value, that value (times its curve, if any).
            let magnitude = |c: &Checker| -> Result<Magnitude> {
                match (&b.value, curve) {
                    (None, None) if self.load.is_none() => c.fail(
                        &key("value"),
                        "missing: without a value this condition follows [load], and the case has no [load] table; give one of them",
                    ),
                    (None, None) => Ok(Magnitude::Load),
                    (None, Some(_)) => c.fail(&key("value"), "missing: a curve scales a value"),
                    (Some(_), _) => Ok(Magnitude::Value {
                        value: scalar(None)?,
                        curve,
                    }),
                }
            };
            if b.kind != BoundaryKind::Platen {
                for (k, present) in [
                    ("axis", b.axis.is_some()),
                    ("contact", b.contact.is_some()),
                    ("drained", b.drained.is_some()),
                    ("displacement", b.displacement.is_some()),
                    ("force", b.force.is_some()),
                ] {
                    if present {
                        return c.fail(
                            &key(k),
                            "only a platen has it (kind = \"platen\"); remove it",
                        );
                    }
                }
            }
            origin.push(i);
            boundaries.push(match b.kind {
                BoundaryKind::Platen => {
                    forbid("components", b.components.is_some())?;
                    forbid("direction", b.direction.is_some())?;
                    forbid("value", b.value.is_some())?;
                    let axis = match b.axis.as_deref() {
                        Some("x") => 0,
                        Some("y") => 1,
                        Some("z") => 2,
                        Some(other) => {
                            return c.fail(
                                &key("axis"),
                                format!("{other:?}: expected \"x\", \"y\" or \"z\""),
                            )
                        }
                        None => return c.fail(&key("axis"), "missing: \"x\", \"y\" or \"z\""),
                    };
                    let (control, value) =
                        match (b.displacement, b.force) {
                            (Some(d), None) => (
                                PlatenControl::Displacement,
                                c.check(&key("displacement"), d, d.is_finite(), "finite (m)")?,
                            ),
                            (None, Some(f)) => (
                                PlatenControl::Force,
                                c.check(&key("force"), f, f.is_finite(), "finite (N)")?,
                            ),
                            (Some(_), Some(_)) => return c.fail(
                                &key("force"),
                                "a platen is driven by its displacement or by its force, not both",
                            ),
                            (None, None) => {
                                return c.fail(
                                    &key("displacement"),
                                    "missing: give displacement (m) or force (N)",
                                )
                            }
                        };
                    Boundary::Platen {
                        group,
                        axis,
                        bonded: b.contact.unwrap_or_default() == PlatenContact::Bonded,
                        control,
                        value,
                        curve,
                    }
                }
                BoundaryKind::NormalDisplacement => {
                    forbid("components", b.components.is_some())?;
                    forbid("direction", b.direction.is_some())?;
                    forbid("value", b.value.is_some())?;
                    forbid("curve", b.curve.is_some())?;
                    match plane_normal(&mesh, group).map_err(|m| {
                        case_error(
                            path,
                            key("group"),
                            format!("{}: {m}", shown(&format!("{:?}", b.group))),
                        )
                    })? {
                        // Normal to x, y or z: fix that component (exact).
                        n if (0..3).any(|k| n[k].abs() > 1.0 - 1e-9) => {
                            let axis = (0..3).find(|&k| n[k].abs() > 1.0 - 1e-9).expect("checked");
                            let mut components = [false; 3];
                            components[axis] = true;
                            Boundary::Displacement {
                                group,
                                components,
                                value: [0.0; 3],
                                curve: None,
                            }
                        }
                        normal => Boundary::NormalPenalty { group, normal },
                    }
                }
                BoundaryKind::Displacement => {
                    forbid("direction", b.direction.is_some())?;
                    let Some(comps) = &b.components else {
                        return c.fail(&key("components"), "missing: e.g. [\"x\", \"y\", \"z\"]");
                    };
                    let mut mask = [false; 3];
                    for s in comps {
                        match s.as_str() {
                            "x" => mask[0] = true,
                            "y" => mask[1] = true,
                            "z" => mask[2] = true,
                            other => {
                                return c.fail(
                                    &key("components"),
                                    format!("{other:?}: expected \"x\", \"y\" or \"z\""),
                                )
                            }
                        }
                    }
                    let value = match &b.value {
                        None => [0.0; 3],
                        Some(toml::Value::Array(a)) => {
                            if a.len() != comps.len() {
                                return c.fail(
                                    &key("value"),
                                    format!("needs one value per component ({})", comps.len()),
                                );
                            }
                            let mut v = [0.0; 3];
                            let mut k = 0;
                            for (j, m) in mask.iter().enumerate() {
                                if *m {
                                    v[j] = number(&a[k]).map_or_else(
                                        || c.fail(&key("value"), "not a number"),
                                        |x| c.check(&key("value"), x, true, "finite (m)"),
                                    )?;
                                    k += 1;
                                }
                            }
                            v
                        }
                        Some(v) => {
                            [scalar(None).map_err(|_| {
                                case_error(
                                    path,
                                    key("value"),
                                    format!("{} is not a number", shown(v)),
                                )
                            })?; 3]
                        }
                    };
                    Boundary::Displacement {
                        group,
                        components: mask,
                        value,
                        curve,
                    }
                }
                BoundaryKind::Pressure => {
                    forbid("components", b.components.is_some())?;
                    forbid("direction", b.direction.is_some())?;
                    Boundary::Pressure {
                        group,
                        value: scalar(Some(0.0))?,
                        curve,
                    }
                }
                BoundaryKind::Traction | BoundaryKind::Force => {
                    forbid("components", b.components.is_some())?;
                    let d = b.direction.unwrap_or([0.0, 0.0, 1.0]);
                    let v = nalgebra::Vector3::new(d[0], d[1], d[2]);
                    // Scale by the largest component before normalising: the
                    // norm of [1e300, 0, 1] overflows, and the "unit" vector
                    // came out zero, so no load was applied.
                    let largest = v.amax();
                    if !(largest > 0.0) || !v.iter().all(|x| x.is_finite()) {
                        return c.fail(&key("direction"), "must be a finite, non-zero vector");
                    }
                    let magnitude = match (b.kind, magnitude(c)?) {
                        (BoundaryKind::Force, Magnitude::Load) => {
                            return c.fail(&key("value"), "missing: the total force (N)");
                        }
                        // F over the reference area: the force the user
                        // named, whatever the mesh's area (issue 9, item 3).
                        (BoundaryKind::Force, Magnitude::Value { value, curve }) => {
                            let area = crate::fe::group_area(&mesh, group);
                            if !(area > 0.0) {
                                return c.fail(&key("group"), "has no area to spread a force over");
                            }
                            Magnitude::Value {
                                value: value / area,
                                curve,
                            }
                        }
                        (_, m) => m,
                    };
                    Boundary::Traction {
                        group,
                        direction: (v / largest).normalize(),
                        magnitude,
                    }
                }
                BoundaryKind::FollowerPressure => {
                    forbid("components", b.components.is_some())?;
                    forbid("direction", b.direction.is_some())?;
                    Boundary::FollowerPressure {
                        group,
                        magnitude: magnitude(c)?,
                    }
                }
                BoundaryKind::NormalFlux => {
                    forbid("components", b.components.is_some())?;
                    forbid("direction", b.direction.is_some())?;
                    Boundary::NormalFlux {
                        group,
                        magnitude: Magnitude::Value {
                            value: scalar(None)?,
                            curve,
                        },
                    }
                }
            });
            // A porous platen drains the face it covers.
            if b.kind == BoundaryKind::Platen && b.drained == Some(true) {
                origin.push(i);
                boundaries.push(Boundary::Pressure {
                    group,
                    value: 0.0,
                    curve: None,
                });
            }
        }
        Self::platens_are_free_to_move(c, &mesh, &boundaries, &origin)?;
        let free = crate::physics::rigid::free_rigid_motions(&mesh, &boundaries);
        if !free.is_empty() {
            return c.fail(
                "boundary",
                format!(
                    "the displacement boundaries leave rigid-body motion free ({}): the \
                     solid could move without deforming, and no solve can fix its position. \
                     Hold it with displacement components: components = [\"x\", \"y\", \"z\"] \
                     on a bonded face, or, for a free sample on a platen, u_x and u_y at a \
                     physical point and u_y along a physical curve through it",
                    free.join(", ")
                ),
            );
        }
        self.gamma_matches_the_mesh(c, &mesh, &boundaries)?;
        let s = self.solver.clone().unwrap_or_default();
        let t_end = common.t_end;
        let dt_initial = c.positive(
            "solver.dt_initial",
            s.dt_initial.unwrap_or(1e-3 * t_end),
            "s",
        )?;
        let dt_max = c.positive("solver.dt_max", s.dt_max.unwrap_or(0.1 * t_end), "s")?;
        // A step cap below the smallest step would never reach t_end.
        let h_min = crate::physics::stepping::min_step(t_end);
        for (key, v) in [("solver.dt_max", dt_max), ("solver.dt_initial", dt_initial)] {
            if v < h_min {
                return c.fail(
                    key,
                    format!("{v:e} s is below the smallest step, 1e-8 × t_end = {h_min:e} s"),
                );
            }
        }
        let max_newton = s.max_newton.unwrap_or(12);
        if !(1..=100).contains(&max_newton) {
            return c.fail(
                "solver.max_newton",
                format!("{max_newton} is out of range: must be in [1, 100]"),
            );
        }
        let linear = match s.linear {
            None => DEFAULT_LINEAR,
            Some(LinearName::Lu) => crate::solver::sparse::LinearKind::Lu,
            Some(LinearName::Ldlt) => crate::solver::sparse::LinearKind::Ldlt,
            Some(LinearName::Petsc) => crate::solver::sparse::LinearKind::Petsc,
        };
        let petsc_options = self.petsc_options(c, linear)?;
        let output_groups = self.output_groups(c, &mesh, &mesh_path)?;
        let probes = self.probes(c, &mesh, &mesh_path)?;
        let mut mixture = common.mixture;
        let mut regions = regions;
        if regions.is_empty() {
            resolve_per_element_k0(c, &mesh, &mut mixture, |_| true)?;
        }
        for (i, r) in regions.iter_mut().enumerate() {
            resolve_per_element_k0(c, &mesh, &mut r.mixture, |e| tet_region[e] == i)?;
        }
        Ok(Setup3d {
            mixture: match regions.first() {
                Some(r) => r.mixture.clone(),
                None => mixture,
            },
            regions,
            tet_region,
            load: common.load.curve().clone(),
            curves,
            mesh,
            boundaries,
            controls: Controls {
                t_end,
                rtol: self.time.rtol.unwrap_or(DEFAULT_RTOL_3D),
                atol: self.time.atol,
                dt_initial,
                dt_max,
                max_newton,
                newton: match s.newton {
                    None => DEFAULT_NEWTON,
                    Some(NewtonName::Full) => NewtonKind::Full,
                    Some(NewtonName::Modified) => NewtonKind::Modified,
                },
                linear,
                petsc_options,
                quadrature_degree: match s.quadrature_degree.unwrap_or(5) {
                    d @ (5 | 7) => d,
                    d => return c.fail("solver.quadrature_degree", format!("{d}: must be 5 or 7")),
                },
                output_times: self.output.times.clone(),
                output_groups,
                probes,
                keep_element_data: s.keep_element_data,
            },
        })
    }
}

/// What 1D and 3D cases share once validated.
struct Common {
    mixture: Mixture,
    /// in 3D always a traction (`load_curve` refuses a displacement there)
    load: TopLoad,
    t_end: f64,
}

impl Case {
    /// A named curve: ramp-hold to 1 (`t_ramp`), a table of `[t, factor]`, or a step to 1.
    fn curve_of(&self, c: &Checker, key: &str, input: &CurveInput) -> Result<LoadCurve> {
        match input.kind {
            LoadKind::Displacement => c.fail(
                &format!("{key}.kind"),
                "\"displacement\" is a [load] kind of the 1D column; a curve is a dimensionless \
                 factor: \"ramp-hold\", \"table\" or \"step\" (the displacement is the \
                 boundary's value)",
            ),
            LoadKind::RampHold => {
                c.absent(
                    &format!("{key}.points"),
                    &input.points,
                    "by a ramp-hold curve",
                )?;
                let t_ramp = c.required_positive(&format!("{key}.t_ramp"), input.t_ramp, "s")?;
                resolvable_ramp(c, &format!("{key}.t_ramp"), t_ramp, self.time.t_end)?;
                Ok(LoadCurve::RampHold { peak: 1.0, t_ramp })
            }
            LoadKind::Step => {
                c.absent(&format!("{key}.points"), &input.points, "by a step curve")?;
                c.absent(&format!("{key}.t_ramp"), &input.t_ramp, "by a step curve")?;
                Ok(LoadCurve::Step { value: 1.0 })
            }
            LoadKind::Table => {
                c.absent(&format!("{key}.t_ramp"), &input.t_ramp, "by a table curve")?;
                table_curve(
                    c,
                    &format!("{key}.points"),
                    &input.points,
                    "factor",
                    self.time.t_end,
                )
            }
        }
    }
}

/// The unit normal of a planar surface group; an error for curved or
/// non-planar groups.
fn plane_normal(
    mesh: &crate::mesh::Mesh,
    group: usize,
) -> std::result::Result<nalgebra::Vector3<f64>, String> {
    let mut normal: Option<nalgebra::Vector3<f64>> = None;
    for f in mesh.faces.iter().filter(|f| f.group == group) {
        let x = |i: usize| mesh.nodes[f.nodes[i]];
        let n = (x(1) - x(0)).cross(&(x(2) - x(0))).normalize();
        // Curved P2 faces are not planar even if their corners are.
        for e in 3..6 {
            let d = (x(e) - x(0)).dot(&n).abs();
            if d > 1e-9 * (x(1) - x(0)).norm() {
                return Err("is not planar (its faces are curved)".into());
            }
        }
        match normal {
            None => normal = Some(n),
            Some(m) if m.dot(&n).abs() < 1.0 - 1e-9 => {
                return Err("is not planar: give each plane its own group".into())
            }
            _ => {}
        }
    }
    normal.ok_or_else(|| "has no faces".to_string())
}

/// The shortest table segment, relative to t_end: a thousand times the
/// smallest step either integrator takes (1e-12 and 1e-10 of t_end), so a
/// segment is always resolved by steps the error test can judge.
pub const MIN_SEGMENT: f64 = 1e-7;

/// A ramp no time step can resolve is refused (see [`MIN_SEGMENT`]).
fn resolvable_ramp(c: &Checker, key: &str, t_ramp: f64, t_end: f64) -> Result<()> {
    if t_ramp < MIN_SEGMENT * t_end {
        return c.fail(
            key,
            format!(
                "{t_ramp:e} s is below {MIN_SEGMENT:e}·t_end = {:.3e} s: no time step resolves a ramp \
                 that fast; use a longer ramp, or kind = \"step\" for a jump at t = 0",
                MIN_SEGMENT * t_end
            ),
        );
    }
    Ok(())
}

/// A piecewise-linear curve from `[[t, value], …]`: at least two points,
/// from t = 0, finite, with strictly increasing times at least
/// [`MIN_SEGMENT`]·t_end apart.
fn table_curve(
    c: &Checker,
    key: &str,
    points: &Option<Vec<[f64; 2]>>,
    what: &str,
    t_end: f64,
) -> Result<LoadCurve> {
    let Some(points) = points else {
        return c.fail(key, format!("missing: [[t, {what}], …]"));
    };
    if points.len() < 2 {
        return c.fail(key, format!("needs at least two [t, {what}] points"));
    }
    if points[0][0] != 0.0 {
        return c.fail(
            key,
            format!("must start at t = 0 (starts at {})", points[0][0]),
        );
    }
    for (i, p) in points.iter().enumerate() {
        if !p[0].is_finite() || !p[1].is_finite() {
            return c.fail(&format!("{key}[{i}]"), "must be finite");
        }
        if i > 0 && !(p[0] > points[i - 1][0]) {
            return c.fail(&format!("{key}[{i}]"), "times must be strictly increasing");
        }
        let gap = p[0] - points.get(i.wrapping_sub(1)).map_or(p[0], |q| q[0]);
        // Within rounding of the bar passes: 30.00001 − 30 is 9.9999e-6
        // in binary, and a gap of exactly 1e-7·t_end was refused at 30 s
        // and taken at 40 s (the user trial of 2026-12-20).
        if i > 0 && gap < MIN_SEGMENT * t_end * (1.0 - 1e-6) {
            return c.fail(
                &format!("{key}[{i}]"),
                format!(
                    "t = {:e} s is only {gap:.3e} s after the previous point, below {MIN_SEGMENT:e}·t_end = {:.3e} s: \
                     no time step resolves a change that fast (the outflow during it is effectively infinite); \
                     spread the change over a longer time, or use kind = \"step\" for a jump at t = 0",
                    p[0],
                    MIN_SEGMENT * t_end
                ),
            );
        }
    }
    Ok(LoadCurve::Table {
        points: points.iter().map(|p| (p[0], p[1])).collect(),
    })
}

/// Fill a per-element k0R's values from its file: rows `tag, k0R` (comma-
/// or blank-separated; a header row and `#` comments are skipped), where
/// `tag` is the gmsh tag of a tetrahedron and k0R > 0 (m⁴/(N·s)). Every
/// element `uses(e)` must have a value; rows for the mesh's other
/// tetrahedra (another region's) are allowed; a tag that is no
/// tetrahedron of the mesh, or a repeated one, is an error naming the line.
fn resolve_per_element_k0(
    c: &Checker,
    mesh: &crate::mesh::Mesh,
    mixture: &mut Mixture,
    uses: impl Fn(usize) -> bool,
) -> Result<()> {
    let K0Profile::PerElement { file, key, values } = &mut mixture.conductivity.k0R else {
        return Ok(());
    };
    let key = key.clone();
    let fail = |message: String| -> Result<()> { Err(case_error(c.path, key.clone(), message)) };
    let text = match std::fs::read(&*file) {
        Ok(bytes) => String::from_utf8_lossy(&bytes).into_owned(),
        Err(e) => {
            let tried = std::path::absolute(&*file).unwrap_or(file.clone());
            return fail(format!(
                "{}: {} (relative to the case file's folder)",
                tried.display(),
                if e.kind() == std::io::ErrorKind::NotFound {
                    "no such file".to_string()
                } else {
                    e.to_string()
                }
            ));
        }
    };
    let index: std::collections::HashMap<u64, usize> = mesh
        .tet_ids
        .iter()
        .enumerate()
        .map(|(e, &id)| (id, e))
        .collect();
    let shown_file = file.display().to_string();
    let mut out = vec![f64::NAN; mesh.tets.len()];
    let mut first_row = true;
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let at = format!("{shown_file}, line {}", n + 1);
        let fields: Vec<&str> = line
            .split(|ch: char| ch == ',' || ch.is_whitespace())
            .filter(|f| !f.is_empty())
            .collect();
        // A first row that does not start with a number is the header.
        let header = first_row && fields.first().is_some_and(|f| f.parse::<f64>().is_err());
        first_row = false;
        if header {
            continue;
        }
        if fields.len() != 2 {
            return fail(format!(
                "{at}: {} fields in {line:?}; a row is: element tag, k0R",
                fields.len()
            ));
        }
        let Ok(tag) = fields[0].parse::<u64>() else {
            return fail(format!(
                "{at}: the element tag {:?} is not a whole number",
                fields[0]
            ));
        };
        let k = match fields[1].parse::<f64>() {
            Ok(k) if k.is_finite() && k > 0.0 => k,
            _ => {
                return fail(format!(
                    "{at}: k0R {:?} of element {tag} must be a number > 0 (m⁴/(N·s))",
                    fields[1]
                ))
            }
        };
        let Some(&e) = index.get(&tag) else {
            return fail(format!(
                "{at}: element {tag} is not a tetrahedron of the mesh (a mesh made again \
                 renumbers its elements: write the file from this one)"
            ));
        };
        if !out[e].is_nan() {
            return fail(format!("{at}: element {tag} has a value already"));
        }
        out[e] = k;
    }
    let used = (0..mesh.tets.len()).filter(|&e| uses(e)).count();
    let missing: Vec<u64> = (0..mesh.tets.len())
        .filter(|&e| uses(e) && out[e].is_nan())
        .map(|e| mesh.tet_ids[e])
        .collect();
    if !missing.is_empty() {
        let first: Vec<String> = missing.iter().take(5).map(|t| t.to_string()).collect();
        let one = missing.len() == 1;
        return fail(format!(
            "{shown_file}: {} of the {used} tetrahedra it is for {} no value ({} {}{})",
            missing.len(),
            if one { "has" } else { "have" },
            if one { "element" } else { "elements" },
            first.join(", "),
            if missing.len() > 5 { ", …" } else { "" }
        ));
    }
    // Another region's values are not this material's.
    for (e, v) in out.iter_mut().enumerate() {
        if !uses(e) {
            *v = f64::NAN;
        }
    }
    *values = std::sync::Arc::new(out);
    Ok(())
}
