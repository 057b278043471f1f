"""3D values along the cylinder axis on top of the 1D profiles, and the
two solvers' histories, with their differences reported.

    python post/compare_1d_3d.py --3d results/cylinder --1d results/tek -o docs/figures

Writes compare_profiles.png and compare_histories.png and prints the
largest difference relative to the 1D quantity's scale (u and J: their
values; p: the applied load; outflow: its peak): along the axis at each
output time, and in the histories at the instants both solvers stepped onto
(output times, the end of the ramp, t_end).
"""
from __future__ import annotations

import argparse
import os
import pathlib
import sys

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pyvista as pv  # noqa: E402

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import results  # noqa: E402


def axis_values(vtu: pathlib.Path, length: float, n: int = 101):
    """p and J sampled on the mesh's vertical axis (the centre of its x-y
    bounding box), from its bottom up by the column's L (reference
    configuration); Z measured from the bottom. A mesh off the origin was
    sampled at x = y = 0, outside it, and failed on an empty array."""
    mesh = pv.read(vtu)
    x0, x1, y0, y1, z0, z1 = mesh.bounds
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    if abs((z1 - z0) - length) > 1e-3 * length:
        print(f"note: {vtu}: the mesh is {1e3 * (z1 - z0):.4g} mm high, the 1D column {1e3 * length:.4g} mm: "
              "the axis is sampled over the column's height from the mesh's bottom", file=sys.stderr)
    eps = 1e-9 * length
    s = pv.Line((cx, cy, z0 + eps), (cx, cy, z0 + length - eps), resolution=n - 1).sample(mesh)
    # Points the probe could not place in a cell (on the boundary, within
    # round-off) come back as zeros: keep the valid ones only.
    ok = np.asarray(s.point_data["vtkValidPointMask"]).astype(bool)
    if not ok.any():
        raise ValueError(f"{vtu}: no point of the vertical line x = {cx:.4g}, y = {cy:.4g} m (the mesh's "
                         "centre) lies in the mesh: compare_1d_3d needs a column through its middle")
    return (np.asarray(s.points[ok, 2]) - z0, np.asarray(s.point_data["pressure"])[ok],
            np.asarray(s.point_data["J"])[ok])


# The case keys that make two runs the same problem (the geometry aside).
SAME_PROBLEM = [("model", "flow"), ("solid", None), ("mixture", None), ("conductivity", None),
                ("forchheimer", "beta"), ("fluid", None), ("load", None)]


def differences(d3: pathlib.Path, d1: pathlib.Path) -> list[str]:
    """Where the two runs' cases differ in material or load: the script
    compared an unconfined 3D run with an unrelated 1D one and printed
    the differences as if they were errors (the user trial of 2026-12-20)."""
    try:
        c3 = results.summary(d3).get("case") or {}
        c1 = results.summary(d1).get("case") or {}
    except (OSError, ValueError):
        return []
    out = []
    for section, key in SAME_PROBLEM:
        a, b = c3.get(section), c1.get(section)
        if key is not None:
            a, b = (a or {}).get(key), (b or {}).get(key)
        if a != b:
            name = f"{section}.{key}" if key else f"[{section}]"
            out.append(f"{name}: {a!r} (3D) against {b!r} (1D)")
    if c3.get("region"):
        out.append("the 3D case has [[region]] materials")
    kinds = {b.get("kind") for b in c3.get("boundary", [])}
    if "platen" in kinds or not kinds & {"traction", "follower-pressure"}:
        out.append("the 3D case is not loaded by its [load] (a platen, or no traction or follower pressure)")
    return out


def tilted_top(d3: pathlib.Path) -> str | None:
    """Why the comparison does not apply to a 3D column whose top is not
    normal to z: it samples the vertical line through the mesh's middle and
    compares u_z, and on a column rotated 30°/20° it reported p 42% and
    u_top 13% off while the solver's top.u_n matched the axis-aligned run to
    1e-6 (the user trial of 2026-12-20)."""
    h3 = results.history(d3)
    if "top.u_n" not in h3 or "top.u_z" not in h3:
        return None
    un, uz = h3["top.u_n"][-1], h3["top.u_z"][-1]
    if not (np.isfinite(un) and np.isfinite(uz)) or abs(un) == 0.0:
        return None
    if abs(abs(uz) - abs(un)) <= 1e-3 * abs(un):
        return None
    return (f"{d3}: the top's normal displacement (top.u_n = {un:.4g} m at the end) is not its u_z "
            f"({uz:.4g} m): the mesh's column is not along z, and the axis profiles and top_displacement "
            "compared below are not the column's; compare top.u_n with the 1D top_displacement instead")


def compare(d3: pathlib.Path, d1: pathlib.Path, out: pathlib.Path) -> dict:
    report = {}
    prof1 = results.profiles(d1)
    entries = results.pvd_entries(d3 / "result.pvd")
    fig, (ax_p, ax_j) = plt.subplots(1, 2, figsize=(10, 4))
    load = abs(results.history(d1)["load"]).max()
    for t1, p1 in sorted(prof1.items()):
        t3, vtu = results.nearest(entries, t1)
        if abs(t3 - t1) > 1e-6 * max(1.0, t1):
            continue
        length = p1["Z"][-1]
        z, p, j = axis_values(vtu, length)
        p_ref = np.interp(z, p1["Z"], p1["p"])
        j_ref = np.interp(z, p1["Z"], p1["J"])
        report[f"p(t={t1:g})"] = float(np.nanmax(np.abs(p - p_ref)) / load)
        report[f"J(t={t1:g})"] = float(np.nanmax(np.abs(j - j_ref) / j_ref))
        ax_p.plot(p1["Z"] * 1e3, p1["p"] / 1e3, "-", label=f"1D, t = {t1:g} s")
        ax_p.plot(z * 1e3, p / 1e3, "o", ms=3, label=f"3D axis, t = {t3:g} s")
        ax_j.plot(p1["Z"] * 1e3, p1["J"], "-", label=f"1D, t = {t1:g} s")
        ax_j.plot(z * 1e3, j, "o", ms=3, label=f"3D axis, t = {t3:g} s")
    ax_p.set(xlabel="Z (mm)", ylabel="p (kPa)", title="pore pressure along the axis")
    ax_j.set(xlabel="Z (mm)", ylabel="J", title="volume ratio along the axis (3D: element means)")
    for ax in (ax_p, ax_j):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "compare_profiles.png", dpi=150, bbox_inches="tight")
    plt.close(fig)

    h1, h3 = results.history(d1), results.history(d3)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, key, scale_of, unit, label in (
        (axes[0], "top_displacement", lambda v: np.abs(v).max(), 1e6, "u_Z(L) (µm)"),
        (axes[1], "top_outflow", lambda v: np.nanmax(v), 1e6, "Q_Z(L) (µm/s)"),
    ):
        ax.plot(h1["t"], h1[key] * unit, "-", label="1D")
        ax.plot(h3["t"], h3[key] * unit, "o", ms=3, label="3D")
        # Compare where both solvers stepped onto the same instant (output
        # times, load kinks, t_end): interpolating between the 1D solver's
        # long steps would measure the interpolation, not the solvers.
        common = [(i, j) for i, t in enumerate(h3["t"]) for j in np.nonzero(np.abs(h1["t"] - t) <= 1e-9 * max(1.0, t))[0] if t > 0]
        diffs = [abs(h3[key][i] - h1[key][j]) for i, j in common if np.isfinite(h3[key][i])]
        if diffs:
            report[key] = float(max(diffs) / scale_of(h1[key]))
        else:
            # An empty column (no "top" group in the 3D mesh) printed "nan%".
            report[key] = None
        ax.set(xlabel="t (s)", ylabel=label)
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.savefig(out / "compare_histories.png", dpi=150, bbox_inches="tight")
    plt.close(fig)
    return report


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--3d", dest="d3", type=pathlib.Path, required=True, help="3D run folder (result.pvd, history.csv)")
    p.add_argument("--1d", dest="d1", type=pathlib.Path, required=True, help="1D run folder (profiles.csv, history.csv)")
    p.add_argument("-o", "--out", type=pathlib.Path, required=True)
    a = p.parse_args(argv)
    for d in differences(a.d3, a.d1):
        print(f"note: not the same problem, the differences below are not errors: {d}", file=sys.stderr)
    for d in (a.d3, a.d1):
        results.note_if_unfinished(d)
    tilted = tilted_top(a.d3)
    if tilted:
        print(f"note: {tilted}", file=sys.stderr)
    report = compare(a.d3, a.d1, a.out)
    width = max(len(k) for k in report)
    for k, v in report.items():
        if v is None:
            print(f"{k:<{width}}  not compared: the 3D run's column is empty (its mesh has no "
                  "surface group named \"top\")")
        else:
            print(f"{k:<{width}}  max difference {100 * v:.2f}%")
    return 0


if __name__ == "__main__":
    sys.exit(results.run_main(main))
