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


def _save(fig, out: pathlib.Path, name: str, pdf: bool) -> list[pathlib.Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{name}.png"]
    fig.savefig(paths[0], dpi=150, bbox_inches="tight")
    if pdf:
        paths.append(out / f"{name}.pdf")
        fig.savefig(paths[1], bbox_inches="tight")
    plt.close(fig)
    return paths


def mean_f_beta_vs_k0r(sweep: pathlib.Path, out: pathlib.Path, pdf=False):
    s = results.read_csv(sweep / "sweep.csv")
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
    return _save(fig, out, "mean_f_beta_vs_k0r", pdf)


def outflow_vs_time(sweep: pathlib.Path, out: pathlib.Path, k0r: float | None = None, pdf=False):
    runs = results.sweep_runs(sweep)
    ks = sorted({k for _, k in runs})
    k0r = ks[-1] if k0r is None else min(ks, key=lambda k: abs(np.log(k / k0r)))
    fig, ax = plt.subplots(figsize=(6, 4))
    for (law, k), d in runs.items():
        if k != k0r:
            continue
        h = results.history(d)
        style = dict(color="k", lw=2.5) if law == "darcy" else dict(lw=1.2)
        ax.plot(h["t"], h["top_outflow"] * 1e6, label=law, **style)
    ax.set(xlabel="t (s)", ylabel="Q_Z(L, t) (µm/s)", title=f"outflow at the top, k0R = {k0r:.0e} m⁴/(N·s)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return _save(fig, out, "outflow_vs_time", pdf)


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
    return _save(fig, out, "profiles", pdf)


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
    return _save(fig, out, "bottom_histories", pdf)


def depth_dependence(homogeneous: pathlib.Path, depth: pathlib.Path, out: pathlib.Path, pdf=False):
    fig, (ax_f, ax_q) = plt.subplots(1, 2, figsize=(10, 4))
    for d, label in ((homogeneous, "homogeneous k0R"), (depth, "depth-dependent k0R")):
        h = results.history(d)
        ax_f.plot(h["t"], h["mean_f"], label=label)
        ax_q.plot(h["t"], h["top_outflow"] * 1e6, label=label)
    ax_f.set(xlabel="t (s)", ylabel="space mean of f", title="friction factor")
    ax_q.set(xlabel="t (s)", ylabel="Q_Z(L, t) (µm/s)", title="outflow at the top")
    for ax in (ax_f, ax_q):
        ax.grid(True, alpha=0.3)
        ax.legend()
    return _save(fig, out, "depth_dependence", pdf)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sweep", type=pathlib.Path, help="folder written by `biphasic sweep`")
    p.add_argument("--law", default="tek", help="β law for the profile and bottom figures (default tek)")
    p.add_argument("--k0r", type=float, help="k0R of the outflow figure (default: the largest in the sweep)")
    p.add_argument("--outflow", type=pathlib.Path, help="sweep folder for the outflow figure, run on a dense output grid (default: --sweep)")
    p.add_argument("--homogeneous", type=pathlib.Path, help="run folder with homogeneous k0R")
    p.add_argument("--depth", type=pathlib.Path, help="run folder with depth-dependent k0R")
    p.add_argument("-o", "--out", type=pathlib.Path, required=True, help="output folder")
    p.add_argument("--pdf", action="store_true", help="also write PDF")
    a = p.parse_args(argv)
    if not a.sweep and not (a.homogeneous and a.depth):
        p.error("give --sweep, or --homogeneous and --depth (or all three)")
    written = []
    if a.sweep:
        written += mean_f_beta_vs_k0r(a.sweep, a.out, a.pdf)
        written += outflow_vs_time(a.outflow or a.sweep, a.out, a.k0r, a.pdf)
        written += profiles(a.sweep, a.out, a.law, a.pdf)
        written += bottom_histories(a.sweep, a.out, a.law, a.pdf)
    if a.homogeneous and a.depth:
        written += depth_dependence(a.homogeneous, a.depth, a.out, a.pdf)
    for w in written:
        print(w)
    return 0


if __name__ == "__main__":
    sys.exit(results.run_main(main))
