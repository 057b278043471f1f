"""The figures a paper on this model shows (Grillo, Carfagna & Federico,
2014, §7), from biphasic result folders.

    python post/figures.py --sweep results/study -o docs/figures
    python post/figures.py --sweep results/study --law tek --outflow results/outflow \\
        --homogeneous results/homog --depth results/depth -o docs/figures --pdf

The outflow is a rate: draw it from runs with a dense output grid
(`--set output.times=[...]`, see the README), given as --outflow; the
history's own rows are the solver's steps, seconds apart late in a run.

Figures (PNG, and PDF with --pdf):
  mean_f_beta_vs_k0r    ⟨f⟩ and ⟨β⟩ versus k0R, one curve per β law (sweep)
  outflow_vs_time       Q_Z(L, t) for Darcy and every β law at one k0R (sweep)
  profiles              Psc_zZ(Z) and J(Z) at the output times for every k0R (sweep, one law)
  bottom_histories      Psc_zZ(0, t) and J(0, t) for every k0R (sweep, one law)
  depth_dependence      space-mean f and outflow: homogeneous vs depth-dependent k0R
  confined_relaxation   the platen's reaction in confined stress relaxation, 3D vs 1D
                        (--relaxation-3d, --relaxation-1d: runs of cases/protocols/)

    python post/figures.py --relaxation-3d results/relaxation --relaxation-1d results/relaxation_1d -o docs/figures
"""
from __future__ import annotations

import argparse
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import results  # noqa: E402


def mean_f_beta_vs_k0r(sweep: pathlib.Path, out: pathlib.Path, pdf=False):
    s = results.sweep_table(sweep)
    fig, (ax_f, ax_b) = plt.subplots(1, 2, figsize=(10, 4))
    for law in dict.fromkeys(s["beta_law"]):
        if law == "darcy":
            continue
        m = s["beta_law"] == law
        order = np.argsort(s["k0r"][m])
        ax_f.semilogx(s["k0r"][m][order], s["mean_f"][m][order], "o-", label=law)
        ax_b.loglog(s["k0r"][m][order], s["mean_beta"][m][order], "o-", label=law)
    ax_f.set(xlabel="k0R (m⁴/(N·s))", ylabel="⟨f⟩", title="time–space mean friction factor")
    ax_b.set(xlabel="k0R (m⁴/(N·s))", ylabel="⟨β⟩ (1/m)", title="time–space mean β")
    ax_f.grid(True, which="both", alpha=0.3)
    ax_b.grid(True, which="both", alpha=0.3)
    ax_b.legend(fontsize=7, ncol=2)
    return results.save_figure(fig, out, "mean_f_beta_vs_k0r", pdf)


def outflow_vs_time(sweep: pathlib.Path, out: pathlib.Path, k0r: float | None = None, pdf=False):
    runs = results.sweep_runs(sweep)
    ks = sorted({k for _, k in runs if k is not None})
    if not ks:
        k0r = None  # the case's own depth profile
    elif k0r is None:
        k0r = ks[-1]
    else:
        k0r = min(ks, key=lambda k: abs(np.log(k / k0r)))
    fig, ax = plt.subplots(figsize=(6, 4))
    for (law, k), d in runs.items():
        if k != k0r:
            continue
        h = results.history(d)
        style = dict(color="k", lw=2.5) if law == "darcy" else dict(lw=1.2)
        ax.plot(h["t"], h["top_outflow"] * 1e6, label=law, **style)
    k_title = "its depth profile" if k0r is None else f"{k0r:.0e} m⁴/(N·s)"
    ax.set(xlabel="t (s)", ylabel="Q_Z(L, t) (µm/s)", title=f"outflow at the top, k0R = {k_title}")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return results.save_figure(fig, out, "outflow_vs_time", pdf)


def _law_runs(sweep: pathlib.Path, law: str):
    runs = {k: d for (l, k), d in results.sweep_runs(sweep).items() if l == law}
    if not runs:
        raise SystemExit(f"{sweep}: no runs for law {law!r}")
    return dict(sorted(runs.items()))


def profiles(sweep: pathlib.Path, out: pathlib.Path, law="tek", pdf=False):
    runs = _law_runs(sweep, law)
    fig, (ax_p, ax_j) = plt.subplots(1, 2, figsize=(10, 4))
    for k, d in runs.items():
        for i, (t, p) in enumerate(sorted(results.profiles(d).items())):
            ls = ["-", "--", ":", "-."][i % 4]
            ax_p.plot(p["Z"] * 1e3, p["psc"] / 1e3, ls, label=f"k0R = {k:.0e}, t = {t:g} s")
            ax_j.plot(p["Z"] * 1e3, p["J"], ls, label=f"k0R = {k:.0e}, t = {t:g} s")
    ax_p.set(xlabel="Z (mm)", ylabel="Psc_zZ (kPa)", title=f"solid stress along the sample ({law})")
    ax_j.set(xlabel="Z (mm)", ylabel="J", title="volume ratio along the sample")
    for ax in (ax_p, ax_j):
        ax.grid(True, alpha=0.3)
    ax_j.legend(fontsize=7)
    return results.save_figure(fig, out, "profiles", pdf)


def bottom_histories(sweep: pathlib.Path, out: pathlib.Path, law="tek", pdf=False):
    runs = _law_runs(sweep, law)
    fig, (ax_p, ax_j) = plt.subplots(1, 2, figsize=(10, 4))
    for k, d in runs.items():
        h = results.history(d)
        ax_p.plot(h["t"], h["psc_bottom"] / 1e3, label=f"k0R = {k:.0e}")
        ax_j.plot(h["t"], h["j_bottom"], label=f"k0R = {k:.0e}")
    ax_p.set(xlabel="t (s)", ylabel="Psc_zZ(0, t) (kPa)", title=f"solid stress at the bottom ({law})")
    ax_j.set(xlabel="t (s)", ylabel="J(0, t)", title="volume ratio at the bottom")
    for ax in (ax_p, ax_j):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    return results.save_figure(fig, out, "bottom_histories", pdf)


def depth_dependence(homogeneous: pathlib.Path, depth: pathlib.Path, out: pathlib.Path, pdf=False):
    # Two runs that differ in more than k0R are no comparison of it (the
    # user trial: two unrelated 3D runs drawn without a word).
    try:
        ch = dict(results.summary(homogeneous).get("case") or {})
        cd = dict(results.summary(depth).get("case") or {})
    except (OSError, ValueError):
        ch = cd = {}
    other = sorted(k for k in set(ch) | set(cd) if k not in ("conductivity", "output") and ch.get(k) != cd.get(k))
    if other:
        results._note(f"{homogeneous} and {depth} differ in more than k0R: [{'], ['.join(other)}]")
    fig, (ax_f, ax_q) = plt.subplots(1, 2, figsize=(10, 4))
    for d, label in ((homogeneous, "homogeneous k0R"), (depth, "depth-dependent k0R")):
        results.note_if_unfinished(d)
        h = results.history(d)
        if not np.isfinite(h["top_outflow"]).any():
            results._note(f"{d}: no top outflow (no surface group named \"top\"): its outflow curve is left out")
        ax_f.plot(h["t"], h["mean_f"], label=label)
        ax_q.plot(h["t"], h["top_outflow"] * 1e6, label=label)
    ax_f.set(xlabel="t (s)", ylabel="space mean of f", title="friction factor")
    ax_q.set(xlabel="t (s)", ylabel="Q_Z(L, t) (µm/s)", title="outflow at the top")
    for ax in (ax_f, ax_q):
        ax.grid(True, alpha=0.3)
        ax.legend()
    return results.save_figure(fig, out, "depth_dependence", pdf)


def _common_times(t3: np.ndarray, t1: np.ndarray):
    """Index pairs (i, j) where both solvers stepped onto the same instant
    (output times, kinks, t_end), after t = 0."""
    return [(i, j) for i, t in enumerate(t3) if t > 0 for j in np.nonzero(np.abs(t1 - t) <= 1e-9 * max(1.0, t))[0]]


def relaxation(d3: pathlib.Path, d1: pathlib.Path, out: pathlib.Path, group="top", pdf=False):
    """Confined stress relaxation: the traction the platen needs, from the
    3D run (the group's force_z, its reaction, over its reference area, summary.json's
    group_areas) and from the 1D twin (its `load` column, the reaction
    under displacement control); and their difference at the instants both
    stepped onto, relative to max(|T|, 1% of the peak)."""
    h3, h1 = results.history(d3), results.history(d1)
    for d in (d3, d1):
        results.note_if_unfinished(d)
    # A traction-loaded 1D run was plotted as the platen's reaction (its
    # load column is the applied traction; the user trial of 2026-12-20).
    kind = ((results.summary(d1).get("case") or {}).get("load") or {}).get("kind")
    if kind is not None and kind != "displacement":
        raise ValueError(f"{d1}: its load is {kind!r}, not a displacement: the relaxation figure compares "
                         "the reaction of a displacement-controlled 1D column (cases/protocols/"
                         "confined_relaxation_1d.toml)")
    column = f"{group}.force_z"
    if column not in h3:
        raise ValueError(f"{d3}: history.csv has no {column} (is {group!r} held in z?)")
    area = results.summary(d3)["group_areas"][group]
    t3, r3 = h3["t"], h3[column] / area
    t1, r1 = h1["t"], h1["load"]
    peak = np.abs(r1).max()
    i_peak = int(np.argmax(np.abs(r1)))
    fig = plt.figure(figsize=(11, 4.8))
    grid = fig.add_gridspec(2, 2, height_ratios=[1, 3], width_ratios=[3, 2], hspace=0.08, wspace=0.28)
    ax_u = fig.add_subplot(grid[0, 0])
    ax = fig.add_subplot(grid[1, 0], sharex=ax_u)
    ax_e = fig.add_subplot(grid[:, 1])
    ax_u.plot(t1, h1["top_displacement"] * 1e6, "-", color="0.4")
    ax_u.set(ylabel="u_top (µm)", title="confined stress relaxation: the platen and its reaction")
    ax_u.tick_params(labelbottom=False)
    ax_u.grid(True, alpha=0.3)
    ax.plot(t1, r1 / 1e3, "-", color="C0", lw=1.8, label="1D column (load)")
    ax.plot(t3, r3 / 1e3, "o", color="C1", ms=2.5, label=f"3D run ({column} / area)")
    ax.axhline(r1[-1] / 1e3, color="0.4", ls=":", lw=1, label=f"{r1[-1] / 1e3:.1f} kPa at t = {t1[-1]:g} s")
    ax.annotate(
        f"peak {r1[i_peak] / 1e3:.0f} kPa at t = {t1[i_peak]:g} s",
        (t1[i_peak], r1[i_peak] / 1e3),
        xytext=(10, 4),
        textcoords="offset points",
        fontsize=8,
    )
    ax.set(xlabel="t (s)", ylabel="nominal traction on the platen (kPa)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="center right")
    pairs = _common_times(t3, t1)
    tc = np.array([t3[i] for i, _ in pairs])
    err = np.array([(r3[i] - r1[j]) / max(abs(r1[j]), 0.01 * peak) for i, j in pairs])
    ax_e.plot(tc, 100 * err, "o-", color="C1", ms=3)
    for bar in (-1, 1):
        ax_e.axhline(bar, color="C3", ls="--", lw=1)
    ax_e.set(
        xlabel="t (s)",
        ylabel="3D − 1D (% of max(|T|, 1% of the peak))",
        title=f"3D − 1D where both stepped (largest {100 * np.abs(err).max():.2f}%)",
        xscale="log",
    )
    ax_e.grid(True, which="both", alpha=0.3)
    return results.save_figure(fig, out, "confined_relaxation", pdf)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sweep", type=pathlib.Path, help="folder written by `biphasic sweep`")
    p.add_argument("--law", default="tek", help="β law for the profile and bottom figures (default tek)")
    p.add_argument("--k0r", type=float, help="k0R of the outflow figure (default: the largest in the sweep)")
    p.add_argument("--outflow", type=pathlib.Path, help="sweep folder for the outflow figure, run on a dense output grid (default: --sweep)")
    p.add_argument("--homogeneous", type=pathlib.Path, help="run folder with homogeneous k0R")
    p.add_argument("--depth", type=pathlib.Path, help="run folder with depth-dependent k0R")
    p.add_argument("--relaxation-3d", type=pathlib.Path, help="3D run of cases/protocols/confined_relaxation.toml")
    p.add_argument("--relaxation-1d", type=pathlib.Path, help="1D run of cases/protocols/confined_relaxation_1d.toml")
    p.add_argument("-o", "--out", type=pathlib.Path, required=True, help="output folder")
    p.add_argument("--pdf", action="store_true", help="also write PDF")
    a = p.parse_args(argv)
    relax = a.relaxation_3d and a.relaxation_1d
    if bool(a.relaxation_3d) != bool(a.relaxation_1d):
        p.error("give both --relaxation-3d and --relaxation-1d")
    if not a.sweep and not (a.homogeneous and a.depth) and not relax:
        p.error("give --sweep, --homogeneous and --depth, or --relaxation-3d and --relaxation-1d")
    written = []
    if a.sweep:
        written += mean_f_beta_vs_k0r(a.sweep, a.out, a.pdf)
        written += outflow_vs_time(a.outflow or a.sweep, a.out, a.k0r, a.pdf)
        written += profiles(a.sweep, a.out, a.law, a.pdf)
        written += bottom_histories(a.sweep, a.out, a.law, a.pdf)
    if a.homogeneous and a.depth:
        written += depth_dependence(a.homogeneous, a.depth, a.out, a.pdf)
    if relax:
        written += relaxation(a.relaxation_3d, a.relaxation_1d, a.out, pdf=a.pdf)
    for w in written:
        print(w)
    return 0


if __name__ == "__main__":
    sys.exit(results.run_main(main))
