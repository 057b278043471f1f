"""Readers for biphasic's result folders (the formats the README documents)."""
from __future__ import annotations

import csv
import json
import pathlib
import xml.etree.ElementTree as ET

import numpy as np


def run_main(main) -> int:
    """Run a script's `main`, turning a missing or malformed input into one
    line on stderr and exit code 1 (a traceback tells a user nothing)."""
    import sys

    try:
        return main()
    except OSError as e:
        name = f"{e.filename}: " if e.filename else ""
        print(f"error: {name}{e.strerror or e}", file=sys.stderr)
    except KeyError as e:
        # A bare KeyError prints only the key ('indenter.force_z').
        print(f"error: no {e} in the results given: is this the kind of run the option expects?", file=sys.stderr)
    except (ValueError, ET.ParseError) as e:
        print(f"error: {e}", file=sys.stderr)
    return 1


def save_figure(fig, out: pathlib.Path, name: str, pdf: bool) -> list[pathlib.Path]:
    """Write `fig` as out/name.png (and .pdf), close it, return the paths."""
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{name}.png"]
    fig.savefig(paths[0], dpi=150, bbox_inches="tight")
    if pdf:
        paths.append(out / f"{name}.pdf")
        fig.savefig(paths[1], bbox_inches="tight")
    plt.close(fig)
    return paths


def read_csv(path: pathlib.Path) -> dict[str, np.ndarray]:
    """A CSV file as columns of floats (empty cells become NaN; text columns stay text)."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError(f"{path}: no rows")
    out: dict[str, np.ndarray] = {}
    for key in rows[0]:
        values = [r[key] for r in rows]
        try:
            out[key] = np.array([float(v) if v != "" else np.nan for v in values])
        except ValueError:
            out[key] = np.array(values)
    return out


def history(run_dir: pathlib.Path) -> dict[str, np.ndarray]:
    return read_csv(pathlib.Path(run_dir) / "history.csv")


def profiles(run_dir: pathlib.Path) -> dict[float, dict[str, np.ndarray]]:
    """profiles.csv split by output time."""
    path = pathlib.Path(run_dir) / "profiles.csv"
    if not path.exists() and (pathlib.Path(run_dir) / "result.pvd").exists():
        raise ValueError(f"{run_dir}: a 3D run has no profiles.csv (its fields are in result.pvd): "
                         "the profile figures need a 1D run or sweep")
    cols = read_csv(path)
    out = {}
    for t in np.unique(cols["t"]):
        mask = cols["t"] == t
        out[float(t)] = {k: v[mask] for k, v in cols.items()}
    return out


def summary(run_dir: pathlib.Path) -> dict:
    return json.loads((pathlib.Path(run_dir) / "summary.json").read_text())


def _note(message: str) -> None:
    import sys

    print(f"note: {message}", file=sys.stderr)


def note_if_unfinished(run_dir: pathlib.Path) -> bool:
    """Say so when a run did not complete (its figures are of the time it
    reached, and an indentation interrupted at 0.55 s was compared with
    the drained limit as if finished: the user trial of 2026-12-20).
    True when it did not."""
    try:
        info = summary(run_dir)
    except (OSError, ValueError):
        return False
    status = info.get("status", "completed")
    if status == "completed":
        return False
    _note(f"{run_dir}: the run is {status} at t = {info.get('t_reached', 0):g} s of "
          f"t_end = {info.get('t_end', float('nan')):g} s: what follows is of the time it reached")
    return True


def sweep_runs(sweep_dir: pathlib.Path) -> dict[tuple[str, float | None], pathlib.Path]:
    """The per-run folders of a sweep that completed, keyed by (law, k0R);
    k0R is None for a case whose k0R is a depth profile (folders
    `<law>_k0r-profile`). A failed or interrupted run is left out, with a
    note: its history stops where it did, and was drawn as a result (the
    user trial of 2026-12-20)."""
    out = {}
    for d in sorted((pathlib.Path(sweep_dir) / "runs").iterdir()):
        law, _, k = d.name.rpartition("_k0r")
        status = "completed"
        if (d / "summary.json").exists():
            info = summary(d)
            status = info.get("status", "completed")
        if status != "completed":
            _note(f"{d}: left out, the run is {status} (t_reached = {info.get('t_reached')})")
            continue
        out[(law, None if k == "-profile" else float(k))] = d
    return out


def sweep_table(sweep_dir: pathlib.Path) -> dict[str, np.ndarray]:
    """sweep.csv's rows of runs that completed (the others with a note)."""
    s = read_csv(pathlib.Path(sweep_dir) / "sweep.csv")
    if "status" not in s:
        return s
    done = s["status"] == "completed"
    for i in np.nonzero(~done)[0]:
        _note(f"{sweep_dir}/sweep.csv: {s['beta_law'][i]} at k0R = {s['k0r'][i]:g} left out, "
              f"the run is {s['status'][i]} (t_reached = {s['t_reached'][i]:g} s)")
    return {k: v[done] for k, v in s.items()}


def pvd_entries(pvd: pathlib.Path) -> list[tuple[float, pathlib.Path]]:
    """(time, .vtu path) of a .pvd collection."""
    pvd = pathlib.Path(pvd)
    if not pvd.exists():
        # An interrupted run before its first output, or a 1D folder.
        hint = " (a 1D run writes no VTK)" if (pvd.parent / "profiles.csv").exists() else ""
        if (pvd.parent / "summary.json").exists() and note_if_unfinished(pvd.parent):
            hint = " (the run stopped before its first output was written)"
        raise ValueError(f"{pvd}: no such file{hint}")
    try:
        root = ET.parse(pvd).getroot()
    except ET.ParseError as e:
        # ElementTree's message names the line, not the file.
        raise ValueError(f"{pvd}: not a .pvd collection (XML: {e})") from None
    out = []
    for ds in root.iter("DataSet"):
        out.append((float(ds.get("timestep")), pathlib.Path(pvd).parent / ds.get("file")))
    if not out:
        raise ValueError(f"{pvd}: no datasets")
    return out


def nearest(entries, t: float):
    """The entry whose time is closest to t."""
    return min(entries, key=lambda e: abs(e[0] - t))
