"""The protocols of cases/protocols/ against their reference solutions: the
unconfined ones (unconfined_*.toml) against the linear biphasic solution of
Armstrong, Lai & Mow (1984), post/armstrong.py; indentation.toml against
the elastic layer solution of Hayes et al. (1972) in its undrained and
drained limits, post/hayes.py.

    python post/protocols.py --relaxation results/relaxation --creep results/creep -o docs/figures [--pdf]
    python post/protocols.py --indentation results/indentation -o docs/figures [--pdf]

Each folder is a `biphasic run` of the shipped case. The material (Hm, ν
or FEBio's E, v), k0R, the platen's displacement or force and its ramp are
read from the run's summary.json (its `case`), or, without one, from the
case file (--relaxation-case, --creep-case; default the shipped ones). The
disc's radius and height are the mesh's (--radius, --height; default the
shipped meshes/unconfined_disc.msh: 2.5 mm, 2 mm).

The history has a row at every accepted step (at the shipped defaults
12 to 57 per decade of t from 0.1 s), enough for smooth curves on a log
time axis; dense output times (`--set output.times=[...]`) add a few more.

The indentation case's material and its indenter's displacement and ramp
come from the run's summary.json the same way (--indentation-case without
one); the indenter's radius and the layer's thickness are the mesh's
(--indenter-radius, --thickness; default the shipped
meshes/indentation_*.msh: 0.75 mm, 2 mm), and the mesh is a quarter of the
sample (--symmetry 4: the force is 4 × indenter.force_z).

Figures (PNG, and PDF with --pdf):
  unconfined_relaxation   platen force and u_r(a) vs t, 3D and Armstrong
  unconfined_creep        axial strain −top.u_z/L and u_r(a) vs t, 3D and Armstrong
  indentation             indenter force vs t, 3D and Hayes's undrained (ν = 1/2)
                          and drained limits

Printed: the worst relative error against Armstrong over the history rows
at t ≥ 1 s, per quantity (the measure of tests/unconfined_3d.rs); for
indentation, the force at the end of the ramp against the undrained limit
and at the last row against the drained one (tests/indentation_3d.rs).
"""
from __future__ import annotations

import argparse
import pathlib
import sys
import tomllib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import armstrong  # noqa: E402
import hayes  # noqa: E402
import results  # noqa: E402

CASES = HERE.parent / "cases" / "protocols"
RADIUS, HEIGHT = 2.5e-3, 2e-3  # m, meshes/unconfined_disc.msh
T_MIN = 1.0  # s: errors are measured from here on
INDENTER_RADIUS, THICKNESS = 0.75e-3, 2e-3  # m, meshes/indentation_*.msh
SYMMETRY = 4  # the shipped indentation meshes are a quarter of the sample


def departures(case: dict, unconfined: bool) -> list[str]:
    """Where the run's case leaves the reference solution's assumptions:
    Armstrong's (`unconfined`) has a frictionless, impermeable platen, a
    free, drained lateral face, Darcy flow with a constant k and a small
    strain; Hayes's a frictionless, impermeable indenter. A modified
    protocol was drawn against them without a word (the user trial of
    2026-12-20, a bonded and drained platen)."""
    out = []
    boundaries = case.get("boundary", [])
    for b in boundaries:
        if b.get("kind") != "platen":
            continue
        if b.get("contact") == "bonded":
            out.append(f"the platen on \"{b.get('group')}\" is bonded (the solution's is frictionless)")
        if b.get("drained") is True:
            out.append(f"the platen on \"{b.get('group')}\" is drained (the solution's is impermeable)")
    if unconfined:
        if case.get("model", {}).get("flow", "forchheimer") != "darcy":
            out.append("the flow is Forchheimer's (the solution's is Darcy's)")
        if case.get("conductivity", {}).get("law", "holmes-mow") != "constant":
            out.append("the conductivity depends on the strain (the solution's is constant)")
        lateral = [b for b in boundaries if b.get("group") == "lateral"]
        if not any(b.get("kind") == "pressure" for b in lateral):
            out.append("the lateral face is not drained (the solution's is)")
        if any(b.get("kind") not in ("pressure", None) for b in lateral):
            out.append("the lateral face is held or loaded (the solution's is free)")
    return out


def _case(run_dir, case_file):
    """The run's case, from run_dir/summary.json, else case_file; and where it came from."""
    summary = pathlib.Path(run_dir) / "summary.json"
    if summary.exists():
        case, source = results.summary(run_dir).get("case"), summary
        if case is None:
            raise ValueError(f"{summary}: no `case`")
        return case, source
    return tomllib.loads(pathlib.Path(case_file).read_text()), pathlib.Path(case_file)


def parameters(run_dir: pathlib.Path, case_file: pathlib.Path, unconfined: bool = True) -> dict:
    """Hm, nu, k0R, the platen's `displacement` or `force` and the ramp time
    t0, from run_dir/summary.json's case, else from case_file, and where the
    case leaves the reference's assumptions (`departures`). Armstrong's
    solution (`unconfined`) needs a constant k0R; Hayes's limits need none
    (k0R is then None unless constant)."""
    case, source = _case(run_dir, case_file)
    solid = case["solid"]
    if "Hm" in solid:
        hm, nu = float(solid["Hm"]), float(solid.get("nu", 0.0))
    else:  # FEBio's Holmes-Mow E, v
        e, nu = float(solid["E"]), float(solid["v"])
        hm = e * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    k0r = case["conductivity"]["k0R"]
    if not isinstance(k0r, (int, float)):
        if unconfined:
            raise ValueError(f"{source}: conductivity.k0R: Armstrong's solution needs a constant k0R")
        k0r = None
    platens = [b for b in case.get("boundary", []) if b.get("kind") == "platen"]
    if len(platens) != 1:
        raise ValueError(f"{source}: expected one platen boundary, found {len(platens)}")
    platen = platens[0]
    t0 = 0.0
    if platen.get("curve"):
        curve = case.get("curves", {}).get(platen["curve"], {})
        if curve.get("kind") == "ramp-hold":
            t0 = float(curve["t_ramp"])
        elif curve.get("kind") != "step":
            raise ValueError(f"{source}: curves.{platen['curve']}: the reference solutions here need a ramp-hold or a step")
    out = {"Hm": hm, "nu": nu, "k0R": None if k0r is None else float(k0r), "t0": t0, "source": str(source),
           "departures": departures(case, unconfined)}
    for key in ("displacement", "force"):
        if platen.get(key) is not None:
            out[key] = float(platen[key])
    return out


def _mark_departures(fig, p):
    """A modified protocol says so under its figure."""
    if p["departures"]:
        fig.text(0.01, 0.005, "modified protocol: " + "; ".join(p["departures"]),
                 fontsize=7, color="C3", va="bottom", wrap=True)
        fig.subplots_adjust(bottom=0.2)


def worst(t, value, exact):
    """(signed worst relative error, at t) of value against exact over t ≥ T_MIN."""
    m = t >= T_MIN
    err = (value[m] - exact[m]) / np.abs(exact[m])
    i = int(np.argmax(np.abs(err)))
    return float(err[i]), float(t[m][i])


def _dense(t):
    return np.logspace(-1, np.log10(t.max()), 400)


def _axes_style(ax, t):
    ax.set_xscale("log")
    ax.set_xlim(0.1, t.max() * 1.05)
    ax.grid(True, which="both", alpha=0.3)


def relaxation(run_dir, out, radius=RADIUS, height=HEIGHT, case_file=CASES / "unconfined_relaxation.toml", pdf=False):
    """The relaxation figure; returns (paths, errors {name: (err, t)}, departures)."""
    h = results.history(run_dir)
    p = parameters(run_dir, case_file)
    if "displacement" not in p:
        raise ValueError(f"{p['source']}: the relaxation case's platen has no displacement")
    eps0 = -p["displacement"] / height
    d = armstrong.Unconfined.from_hm_nu(p["Hm"], p["nu"], p["k0R"], radius)
    t, force, bulge = h["t"], -h["top.force_z"], h["lateral.u_n"]
    f_ex, u_ex = d.relaxation(eps0, p["t0"], t)
    errors = {"force": worst(t, force, f_ex), "u_r(a)": worst(t, bulge, u_ex)}
    td = _dense(t)
    fd, ud = d.relaxation(eps0, p["t0"], td)
    drained = d.es * d.area * eps0

    fig, (ax_f, ax_u) = plt.subplots(1, 2, figsize=(11, 4.2))
    ax_f.plot(t, force * 1e3, "o", ms=3, mfc="none", color="C0", label="3D (history rows)")
    ax_f.plot(td, fd * 1e3, "-", color="k", lw=1.2, label="Armstrong et al. (1984)")
    ax_f.axhline(drained * 1e3, color="C2", ls="--", lw=1)
    ax_f.text(0.12, drained * 1e3, f"drained  $E_s\\pi a^2\\varepsilon_0$ = {drained * 1e3:.3f} mN",
              color="C2", va="bottom", fontsize=8)
    if p["t0"] > 0:
        f_peak = d.relaxation(eps0, p["t0"], p["t0"])[0]
        ax_f.annotate(f"peak at t = {p['t0']:g} s: {f_peak * 1e3:.3f} mN",
                      xy=(p["t0"], f_peak * 1e3), xytext=(40, f_peak * 1e3 * 1.04),
                      arrowprops=dict(arrowstyle="->", lw=0.8), fontsize=8)
        ax_f.set_ylim(0, f_peak * 1e3 * 1.12)
    e, te = errors["force"]
    ax_f.set(xlabel="t (s)", ylabel="platen force, compressive (mN)",
             title=f"stress relaxation, ε0 = {eps0:.2g}: force (worst {100 * e:+.2f}% at {te:.3g} s)")
    ax_u.plot(t, bulge * 1e6, "o", ms=3, mfc="none", color="C1", label="3D (history rows)")
    ax_u.plot(td, ud * 1e6, "-", color="k", lw=1.2, label="Armstrong et al. (1984)")
    ax_u.axhline(d.nu * radius * eps0 * 1e6, color="C2", ls="--", lw=1)
    ax_u.text(0.12, d.nu * radius * eps0 * 1e6, "drained  $\\nu a \\varepsilon_0$", color="C2", va="bottom", fontsize=8)
    e, te = errors["u_r(a)"]
    ax_u.set(xlabel="t (s)", ylabel="$u_r(a)$ (µm)", title=f"lateral bulge (worst {100 * e:+.2f}% at {te:.3g} s)")
    for ax in (ax_f, ax_u):
        _axes_style(ax, t)
        ax.legend(fontsize=8, loc="lower right")
    ax_f.title.set_fontsize(9)
    ax_u.title.set_fontsize(9)
    _mark_departures(fig, p)
    return results.save_figure(fig, out, "unconfined_relaxation", pdf), errors, p["departures"]


def creep(run_dir, out, radius=RADIUS, height=HEIGHT, case_file=CASES / "unconfined_creep.toml", pdf=False):
    """The creep figure; returns (paths, errors {name: (err, t)}, departures)."""
    h = results.history(run_dir)
    p = parameters(run_dir, case_file)
    if "force" not in p:
        raise ValueError(f"{p['source']}: the creep case's platen has no force")
    f0 = -p["force"]
    d = armstrong.Unconfined.from_hm_nu(p["Hm"], p["nu"], p["k0R"], radius)
    t, strain, bulge = h["t"], -h["top.u_z"] / height, h["lateral.u_n"]
    e_ex, u_ex = d.creep(f0, p["t0"], t)
    errors = {"strain": worst(t, strain, e_ex), "u_r(a)": worst(t, bulge, u_ex)}
    td = _dense(t)
    ed, ud = d.creep(f0, p["t0"], td)
    inst, drained = f0 / (3 * d.mu * d.area), f0 / (d.es * d.area)

    fig, (ax_e, ax_u) = plt.subplots(1, 2, figsize=(11, 4.2))
    ax_e.plot(t, strain * 1e3, "o", ms=3, mfc="none", color="C0", label="3D (history rows)")
    ax_e.plot(td, ed * 1e3, "-", color="k", lw=1.2, label="Armstrong et al. (1984)")
    # Labels where the curve is not: the instantaneous one under its line
    # at late times (the strain is above it then), the drained one over it.
    ax_e.axhline(inst * 1e3, color="C3", ls="--", lw=1)
    ax_e.text(td[-1], inst * 1e3 * 0.985, f"instantaneous  $F_0/(3\\mu\\pi a^2)$ = {inst * 1e3:.3f}‰",
              color="C3", va="top", ha="right", fontsize=8)
    ax_e.axhline(drained * 1e3, color="C2", ls="--", lw=1)
    ax_e.text(0.12, drained * 1e3, f"drained  $F_0/(E_s\\pi a^2)$ = {drained * 1e3:.3f}‰",
              color="C2", va="bottom", fontsize=8)
    e, te = errors["strain"]
    ax_e.set(xlabel="t (s)", ylabel="axial strain $-u_z(L)/L$ (‰)", ylim=(0, drained * 1e3 * 1.12),
             title=f"creep, F0 = {f0 * 1e3:.4g} mN: strain (worst {100 * e:+.2f}% at {te:.3g} s)")
    ax_u.plot(t, bulge * 1e6, "o", ms=3, mfc="none", color="C1", label="3D (history rows)")
    ax_u.plot(td, ud * 1e6, "-", color="k", lw=1.2, label="Armstrong et al. (1984)")
    for value, text, color in ((radius * inst / 2, "instantaneous  $a\\varepsilon/2$", "C3"),
                               (d.nu * radius * drained, "drained  $\\nu a\\varepsilon$", "C2")):
        ax_u.axhline(value * 1e6, color=color, ls="--", lw=1)
        ax_u.text(0.12, value * 1e6, text, color=color, va="bottom", fontsize=8)
    e, te = errors["u_r(a)"]
    ax_u.set(xlabel="t (s)", ylabel="$u_r(a)$ (µm)", ylim=(0, radius * inst / 2 * 1e6 * 1.25),
             title=f"lateral bulge (worst {100 * e:+.2f}% at {te:.3g} s)")
    for ax in (ax_e, ax_u):
        _axes_style(ax, t)
        ax.legend(fontsize=8, loc="lower right")
        ax.title.set_fontsize(9)
    _mark_departures(fig, p)
    return results.save_figure(fig, out, "unconfined_creep", pdf), errors, p["departures"]


def indentation(run_dir, out, radius=INDENTER_RADIUS, thickness=THICKNESS, symmetry=SYMMETRY,
                case_file=CASES / "indentation.toml", pdf=False):
    """The indentation figure; returns (paths, errors {name: (err, t)}, departures):
    the force at the end of the ramp against Hayes's undrained limit, and
    at the last row against the drained one."""
    h = results.history(run_dir)
    p = parameters(run_dir, case_file, unconfined=False)
    if "displacement" not in p:
        raise ValueError(f"{p['source']}: the indentation case's indenter has no displacement")
    w = -p["displacement"]
    mu = p["Hm"] * (1 - 2 * p["nu"]) / (2 * (1 - p["nu"]))
    undrained = hayes.flat_indenter_force(mu, 0.5, radius, thickness, w)
    drained = hayes.flat_indenter_force(mu, p["nu"], radius, thickness, w)
    t, force = h["t"], -symmetry * h["indenter.force_z"]
    i_peak = int(np.argmin(np.abs(t - p["t0"]))) if p["t0"] > 0 else int(np.argmax(force))
    errors = {"peak": (float(force[i_peak] / undrained - 1), float(t[i_peak])),
              "end": (float(force[-1] / drained - 1), float(t[-1]))}

    fig, ax = plt.subplots(figsize=(7, 4.4))
    m = t > 0
    t_lo = p["t0"] / 10 if p["t0"] > 0 else t[m][0]
    ax.plot(t[m], force[m] * 1e3, "o-", ms=3, mfc="none", lw=0.8, color="C0",
            label=f"3D ({symmetry:g} × indenter.force_z, history rows)")
    # Labels at the right, where the relaxed curve is below the undrained
    # line and above the drained one.
    for value, text, color, va in ((undrained, "undrained (ν = 1/2)", "C3", "bottom"),
                                   (drained, f"drained (ν = {p['nu']:g})", "C2", "top")):
        ax.axhline(value * 1e3, color=color, ls="--", lw=1)
        ax.text(t.max(), value * 1e3, f"Hayes et al. (1972), {text}: {value * 1e3:.2f} mN ",
                color=color, va=va, ha="right", fontsize=8)
    (ep, tp), (ee, te) = errors["peak"], errors["end"]
    ax.annotate(f"end of ramp, t = {tp:.3g} s: {force[i_peak] * 1e3:.2f} mN ({100 * ep:+.2f}%)",
                xy=(tp, force[i_peak] * 1e3), xytext=(tp * 0.2, undrained * 1e3 * 0.72),
                arrowprops=dict(arrowstyle="->", lw=0.8), fontsize=8)
    ax.set(xlabel="t (s)", ylabel="indenter force, compressive (mN)", xscale="log",
           ylim=(0, undrained * 1e3 * 1.12),
           title=f"indentation, a = {radius * 1e3:g} mm, h = {thickness * 1e3:g} mm, w = {w * 1e6:g} µm: "
                 f"end of ramp {100 * ep:+.2f}%, t = {te:.4g} s {100 * ee:+.2f}% from Hayes")
    ax.title.set_fontsize(9)
    ax.set_xlim(t_lo, t.max() * 1.1)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    _mark_departures(fig, p)
    return results.save_figure(fig, out, "indentation", pdf), errors, p["departures"]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--relaxation", type=pathlib.Path, help="run folder of cases/protocols/unconfined_relaxation.toml")
    p.add_argument("--creep", type=pathlib.Path, help="run folder of cases/protocols/unconfined_creep.toml")
    p.add_argument("--relaxation-case", type=pathlib.Path, default=CASES / "unconfined_relaxation.toml",
                   help="case file for the parameters when the folder has no summary.json")
    p.add_argument("--creep-case", type=pathlib.Path, default=CASES / "unconfined_creep.toml",
                   help="case file for the parameters when the folder has no summary.json")
    p.add_argument("--indentation", type=pathlib.Path, help="run folder of cases/protocols/indentation.toml")
    p.add_argument("--indentation-case", type=pathlib.Path, default=CASES / "indentation.toml",
                   help="case file for the parameters when the folder has no summary.json")
    p.add_argument("--indenter-radius", type=float, default=INDENTER_RADIUS,
                   help="indenter radius a (m; default 0.75e-3, the shipped mesh)")
    p.add_argument("--thickness", type=float, default=THICKNESS,
                   help="cartilage thickness h (m; default 2e-3, the shipped mesh)")
    p.add_argument("--symmetry", type=float, default=SYMMETRY,
                   help="the sample's force over the mesh's (default 4: the shipped mesh is a quarter)")
    p.add_argument("--radius", type=float, default=RADIUS, help="disc radius a (m; default 2.5e-3, the shipped mesh)")
    p.add_argument("--height", type=float, default=HEIGHT, help="disc height L (m; default 2e-3, the shipped mesh)")
    p.add_argument("-o", "--out", type=pathlib.Path, required=True, help="output folder")
    p.add_argument("--pdf", action="store_true", help="also write PDF")
    a = p.parse_args(argv)
    if not (a.relaxation or a.creep or a.indentation):
        p.error("give --relaxation, --creep, --indentation or several")
    for d in (a.relaxation, a.creep, a.indentation):
        if d is not None:
            results.note_if_unfinished(d)
    written, report, notes = [], [], []
    if a.relaxation:
        paths, errors, dep = relaxation(a.relaxation, a.out, a.radius, a.height, a.relaxation_case, a.pdf)
        written += paths
        report += [("relaxation", k, *v) for k, v in errors.items()]
        notes += [("relaxation", "Armstrong's", d) for d in dep]
    if a.creep:
        paths, errors, dep = creep(a.creep, a.out, a.radius, a.height, a.creep_case, a.pdf)
        written += paths
        report += [("creep", k, *v) for k, v in errors.items()]
        notes += [("creep", "Armstrong's", d) for d in dep]
    if a.indentation:
        paths, errors, dep = indentation(a.indentation, a.out, a.indenter_radius, a.thickness, a.symmetry,
                                         a.indentation_case, a.pdf)
        written += paths
        notes += [("indentation", "Hayes's", d) for d in dep]
    for case, ref, d in notes:
        print(f"note: {case}: a modified protocol, compared with {ref} solution all the same: {d}",
              file=sys.stderr)
    for w in written:
        print(w)
    for case, key, err, t in report:
        print(f"{case} {key}: worst error vs Armstrong for t >= {T_MIN:g} s: {100 * err:+.3f}% at t = {t:.4g} s")
    if a.indentation:
        (ep, tp), (ee, te) = errors["peak"], errors["end"]
        print(f"indentation peak: {100 * ep:+.3f}% from Hayes's undrained limit at t = {tp:.4g} s")
        print(f"indentation end: {100 * ee:+.3f}% from Hayes's drained limit at t = {te:.4g} s")
    return 0


if __name__ == "__main__":
    sys.exit(results.run_main(main))
