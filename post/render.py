"""Off-screen rendering of a 3D result: the deformed sample coloured by a field.

    python post/render.py results/cylinder/result.pvd --field pressure --time 10 --warp 5 -o p.png

Point fields: displacement (magnitude), pressure. Cell fields: J, porosity,
f, beta, k0, q (magnitude), psc_zZ, cauchy_stress (zz component).
Works headless through EGL (set VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow,
done here if unset).
"""
from __future__ import annotations

import argparse
import os
import pathlib
import sys

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
import numpy as np  # noqa: E402
import pyvista as pv  # noqa: E402

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import results  # noqa: E402

UNITS = {
    "displacement": "|u| (m)",
    "pressure": "p (Pa)",
    "J": "J",
    "porosity": "porosity φf",
    "f": "friction factor f",
    "beta": "β (1/m)",
    "k0": "k0 (m⁴/(N·s))",
    "q": "|q| (m/s)",
    "psc_zZ": "Psc_zZ (Pa)",
    "cauchy_stress": "σ_zz (Pa)",
}


def render(pvd: pathlib.Path, field: str, time: float, warp: float, out: pathlib.Path, size=(900, 700), clip: bool = True) -> pathlib.Path:
    t, vtu = results.nearest(results.pvd_entries(pvd), time)
    # The nearest output time is used, but a time far from every one (a
    # typo, 1e9 or -5) is said, not silently drawn as another.
    if np.isfinite(time) and abs(t - time) > 1e-6 * max(abs(time), 1.0):
        print(f"note: {pvd} has no output at t = {time:g} s; drawing the nearest, t = {t:g} s", file=sys.stderr)
    mesh = pv.read(vtu)
    if field not in mesh.point_data and field not in mesh.cell_data:
        raise SystemExit(f"{vtu}: no field {field!r}; it has {list(mesh.point_data) + list(mesh.cell_data)}")
    data = mesh.point_data.get(field, mesh.cell_data.get(field))
    values = np.asarray(data)
    if field == "cauchy_stress":
        values = values[:, 8]
    elif values.ndim == 2:
        values = np.linalg.norm(values, axis=1)
    name = f"{field}_shown"
    if field in mesh.point_data:
        mesh.point_data[name] = values
    else:
        mesh.cell_data[name] = values
    shown = mesh.warp_by_vector("displacement", factor=warp) if warp else mesh
    if clip:
        # Cut away the half y > 0 to show the field inside the sample.
        shown = shown.clip(normal="y", origin=shown.center, invert=True)
    plotter = pv.Plotter(off_screen=True, window_size=list(size))
    bar = {"title": UNITS.get(field, field), "vertical": True, "fmt": "%.3g", "position_x": 0.8, "position_y": 0.15, "width": 0.06, "height": 0.7}
    plotter.add_mesh(shown, scalars=name, cmap="viridis", show_edges=False, scalar_bar_args=bar)
    plotter.add_mesh(mesh.extract_feature_edges(), color="grey", opacity=0.3)
    plotter.add_text(f"{field} at t = {t:g} s, displacement ×{warp:g}", font_size=10)
    plotter.view_isometric()
    out.parent.mkdir(parents=True, exist_ok=True)
    if not out.suffix:
        # The screenshot gets .png appended: say the name it is written to.
        out = out.with_suffix(".png")
    plotter.screenshot(str(out))
    plotter.close()
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("pvd", type=pathlib.Path, help="result.pvd written by `biphasic run` on a 3D case")
    p.add_argument("--field", default="pressure", choices=sorted(UNITS))
    p.add_argument("--time", type=float, default=float("inf"), help="output time (s); the nearest is used (default: the last)")
    p.add_argument("--warp", type=float, default=1.0, help="displacement magnification (0: undeformed)")
    p.add_argument("--no-clip", action="store_true", help="show the whole sample instead of cutting away half")
    p.add_argument("-o", "--out", type=pathlib.Path, required=True)
    a = p.parse_args(argv)
    print(render(a.pvd, a.field, a.time, a.warp, a.out, clip=not a.no_clip))
    return 0


if __name__ == "__main__":
    sys.exit(results.run_main(main))
