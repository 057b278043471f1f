"""The post-processing scripts on small results made by the tests."""
import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
import armstrong  # noqa: E402
import compare_1d_3d  # noqa: E402
import figures  # noqa: E402
import hayes  # noqa: E402
import protocols  # noqa: E402
import render  # noqa: E402
import results  # noqa: E402


def assert_not_blank(png: pathlib.Path):
    """An image exists and has content: pixel values vary (a blank or
    single-colour image has variance 0)."""
    import matplotlib.image as mpimg

    assert png.exists(), png
    img = mpimg.imread(png)
    assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100, img.shape
    assert float(np.var(img[..., :3])) > 1e-3, f"{png} looks blank"


def test_sweep_figures(sweep_dir, tmp_path):
    written = figures.main(["--sweep", str(sweep_dir), "-o", str(tmp_path), "--pdf"])
    assert written == 0
    for name in ["mean_f_beta_vs_k0r", "outflow_vs_time", "profiles", "bottom_histories"]:
        assert_not_blank(tmp_path / f"{name}.png")
        assert (tmp_path / f"{name}.pdf").stat().st_size > 1000


def test_an_unfinished_sweep_run_is_left_out_of_the_figures(sweep_dir, tmp_path, capsys):
    """A run marked interrupted (in sweep.csv and its summary.json) must not
    be drawn as a result: its means are those of the time it reached."""
    import json
    import shutil

    sweep = tmp_path / "sweep"
    shutil.copytree(sweep_dir, sweep)
    run = sweep / "runs" / "jones_k0r1e-13"
    info = json.loads((run / "summary.json").read_text())
    info.update(status="interrupted", t_reached=2.5)
    (run / "summary.json").write_text(json.dumps(info))
    table = (sweep / "sweep.csv").read_text().splitlines()
    table = [line.replace(",completed,", ",interrupted,") if line.startswith("jones,1e-13") else line for line in table]
    (sweep / "sweep.csv").write_text("\n".join(table) + "\n")
    s = results.sweep_table(sweep)
    assert not any((s["beta_law"] == "jones") & (s["k0r"] == 1e-13))
    assert ("jones", 1e-13) not in results.sweep_runs(sweep)
    err = capsys.readouterr().err
    assert "jones at k0R = 1e-13 left out, the run is interrupted" in err, err
    assert "jones_k0r1e-13: left out, the run is interrupted" in err, err
    assert figures.main(["--sweep", str(sweep), "-o", str(tmp_path / "fig")]) == 0


def test_depth_figure(depth_dirs, tmp_path):
    homog, depth = depth_dirs
    figures.main(["--homogeneous", str(homog), "--depth", str(depth), "-o", str(tmp_path)])
    assert_not_blank(tmp_path / "depth_dependence.png")


def test_sweep_table_has_the_documented_columns(sweep_dir):
    s = results.read_csv(sweep_dir / "sweep.csv")
    assert list(s) == [
        "beta_law", "k0r", "mean_beta", "mean_f", "top_outflow_peak", "j_bottom_end", "psc_bottom_end",
        "status", "t_reached",
    ]
    assert np.all(s["status"] == "completed")
    darcy = s["beta_law"] == "darcy"
    assert np.all(s["mean_f"][darcy] == 1.0) and np.all(np.isnan(s["mean_beta"][darcy]))


def test_render_pressure(runs_1d_3d, tmp_path):
    d3, _ = runs_1d_3d
    out = render.render(d3 / "result.pvd", "pressure", 10.0, 5.0, tmp_path / "p.png")
    assert_not_blank(out)
    out = render.render(d3 / "result.pvd", "f", 20.0, 0.0, tmp_path / "f.png")
    assert_not_blank(out)


def test_compare_reports_small_differences(runs_1d_3d, tmp_path):
    d3, d1 = runs_1d_3d
    report = compare_1d_3d.compare(d3, d1, tmp_path)
    assert_not_blank(tmp_path / "compare_profiles.png")
    assert_not_blank(tmp_path / "compare_histories.png")
    print(report)
    # The coarse mesh reproduces the 1D solution to ~1% (tests/cylinder_vs_1d.rs);
    # along the axis the element-mean J and the P1 pressure add their own
    # interpolation error. 5% still fails on a wrong field or axis.
    for key, value in report.items():
        assert value < 0.05, f"{key}: {100 * value:.2f}%"
    # The shipped pair is one problem; a 3D run elsewhere in space (its
    # .vtu moved 5 mm) samples its own axis and reports about the same
    # (the axis runs along element faces, and which cell a point on one
    # falls to moves with the round-off: measured 0.0183 against 0.0174).
    assert compare_1d_3d.differences(d3, d1) == []
    import shutil

    import pyvista as pv

    moved = tmp_path / "moved"
    shutil.copytree(d3, moved)
    for vtu in moved.glob("result_*.vtu"):
        pv.read(vtu).translate((5e-3, -5e-3, 1e-3), inplace=False).save(vtu)
    again = compare_1d_3d.compare(moved, d1, tmp_path / "moved_fig")
    # (J, an element mean, jumps between the cells on either side: it is
    # held to the same 5% bar only)
    for key, value in report.items():
        if key.startswith("p("):
            assert again[key] == pytest.approx(value, rel=0.1), key
        elif key.startswith("J("):
            assert again[key] < 0.05, key


def test_compare_names_a_different_problem(runs_1d_3d, sweep_dir, capsys):
    d3, _ = runs_1d_3d
    other = next((sweep_dir / "runs").glob("darcy_k0r1e-15"))
    notes = compare_1d_3d.differences(d3, other)
    assert any(n.startswith("model.flow") for n in notes), notes
    assert any(n.startswith("[conductivity]") for n in notes), notes


def test_every_vtu_reads_in_meshio_and_pyvista(runs_1d_3d):
    import meshio
    import pyvista as pv

    d3, _ = runs_1d_3d
    entries = results.pvd_entries(d3 / "result.pvd")
    assert [round(t, 6) for t, _ in entries] == [10.0, 20.0]
    for _, vtu in entries:
        m = meshio.read(vtu)
        assert "tetra10" in m.cells_dict
        assert {"displacement", "pressure"} <= set(m.point_data)
        assert {"J", "f", "beta", "cauchy_stress", "q", "psc_zZ", "porosity", "k0"} <= set(m.cell_data)
        g = pv.read(vtu)
        assert g.n_points == len(m.points)
        # VTK's quadratic tet has edge (1,3) at local node 8 and (2,3) at 9
        # (gmsh swaps them): each edge node must sit near its edge's midpoint
        # (curved edges on the wall move it by far less than an edge length).
        cells = np.asarray(m.cells_dict["tetra10"]).astype(np.int64)
        p = m.points
        for local, (a, b) in {4: (0, 1), 5: (1, 2), 6: (2, 0), 7: (0, 3), 8: (1, 3), 9: (2, 3)}.items():
            mid = 0.5 * (p[cells[:, a]] + p[cells[:, b]])
            edge = np.linalg.norm(p[cells[:, a]] - p[cells[:, b]], axis=1)
            off = np.linalg.norm(p[cells[:, local]] - mid, axis=1) / edge
            assert off.max() < 0.1, f"VTK node {local} is not on edge {a}-{b}"


@pytest.fixture(scope="module")
def disc():
    """The shipped protocol cases' disc: Hm = 0.407 MPa, ν = 0.2, k0R = 1e-14, a = 2.5 mm."""
    return armstrong.Unconfined.from_hm_nu(0.407e6, 0.2, 1e-14, 2.5e-3)


def test_armstrong_reproduces_the_rust_reference(disc):
    # Values of tests/common/armstrong.rs for the shipped cases: a ramp to
    # ε0 = 1e-3 (relaxation) or to F0 = E_s π a² 1e-3 (creep) in 10 s.
    force, bulge = disc.relaxation(1e-3, 10.0, np.array([10.0, 2000.0, 100.0]))
    np.testing.assert_allclose(force[:2], [8.852206e-3, 7.199549e-3], rtol=1e-6)
    np.testing.assert_allclose(bulge[2], 9.769957e-7, rtol=1e-6)
    f0 = disc.es * disc.area * 1e-3
    strain, _ = disc.creep(f0, 10.0, [10.0, 2000.0])
    np.testing.assert_allclose(strain, [8.124616e-4, 9.979534e-4], rtol=1e-6)
    # The limits: E = 3μ at t = 0+ of a step, E_s long after; the sum rules are 1.
    assert disc.relaxation(1e-3, 0.0, 0.0)[0] == pytest.approx(3 * disc.mu * disc.area * 1e-3, rel=1e-12)
    assert disc.relaxation(1e-3, 10.0, 1e3 * disc.tg)[0] == pytest.approx(f0, rel=1e-12)
    assert disc.creep(f0, 10.0, 1e3 * disc.tg)[1] == pytest.approx(disc.nu * 2.5e-3 * 1e-3, rel=1e-9)
    np.testing.assert_allclose(disc.sum_rules(), [1.0, 1.0], atol=1e-9)


def _fake_protocol_run(folder, case, columns, summary=True):
    """A run folder of a shipped protocol case: history.csv from `columns`,
    and summary.json with the case as the solver reports it."""
    import json
    import tomllib

    folder.mkdir()
    names = list(columns)
    rows = np.column_stack([columns[k] for k in names])
    np.savetxt(folder / "history.csv", rows, delimiter=",", header=",".join(names), comments="", fmt="%.12e")
    if summary:
        text = (protocols.CASES / case).read_text()
        (folder / "summary.json").write_text(json.dumps({"status": "completed", "case": tomllib.loads(text)}))
    return folder


def test_protocol_figures_and_their_errors(disc, tmp_path, capsys):
    """Synthetic histories: Armstrong's solution off by known factors, which
    the script must report as its worst errors (t ≥ 1 s) and draw."""
    L = 2e-3
    t = np.concatenate([[0.0], np.logspace(-2, np.log10(2000.0), 60)])
    force, bulge = disc.relaxation(2e-6 / L, 10.0, t)
    relax = _fake_protocol_run(tmp_path / "relaxation", "unconfined_relaxation.toml", {
        "t": t, "top.force_z": -force * np.where(t >= 1.0, 1.004, 1.05), "top.u_z": -2e-6 * np.minimum(t / 10, 1),
        "lateral.u_n": bulge * (1 - 0.002 * (t > 100))})
    strain, bulge = disc.creep(7.1923e-3, 10.0, t)
    creep = _fake_protocol_run(tmp_path / "creep", "unconfined_creep.toml", {
        "t": t, "top.force_z": -7.1923e-3 * np.minimum(t / 10, 1), "top.u_z": -strain * L * 1.003,
        "lateral.u_n": bulge}, summary=False)  # the parameters from the case file
    out = tmp_path / "fig"
    assert protocols.main(["--relaxation", str(relax), "--creep", str(creep), "-o", str(out), "--pdf"]) == 0
    for name in ["unconfined_relaxation", "unconfined_creep"]:
        assert_not_blank(out / f"{name}.png")
        assert (out / f"{name}.pdf").stat().st_size > 1000
    printed = capsys.readouterr().out
    assert "relaxation force: worst error vs Armstrong for t >= 1 s: +0.400%" in printed, printed
    assert "relaxation u_r(a): worst error vs Armstrong for t >= 1 s: -0.200%" in printed, printed
    assert "creep strain: worst error vs Armstrong for t >= 1 s: +0.300%" in printed, printed
    assert "creep u_r(a): worst error vs Armstrong for t >= 1 s: +0.000%" in printed, printed


def test_a_modified_protocol_is_marked(disc, tmp_path, capsys):
    """A bonded, drained platen and Forchheimer flow are not Armstrong's
    protocol: the script still draws the comparison but says so, once per
    departure; the shipped cases have none."""
    import json
    import tomllib

    t = np.concatenate([[0.0], np.logspace(-2, np.log10(2000.0), 30)])
    force, bulge = disc.relaxation(1e-3, 10.0, t)
    relax = _fake_protocol_run(tmp_path / "relaxation", "unconfined_relaxation.toml", {
        "t": t, "top.force_z": -force, "lateral.u_n": bulge})
    case = tomllib.loads((protocols.CASES / "unconfined_relaxation.toml").read_text())
    assert protocols.departures(case, unconfined=True) == []
    platen = next(b for b in case["boundary"] if b["kind"] == "platen")
    platen.update(contact="bonded", drained=True)
    case["model"]["flow"] = "forchheimer"
    (relax / "summary.json").write_text(json.dumps({"status": "completed", "case": case}))
    assert protocols.main(["--relaxation", str(relax), "-o", str(tmp_path / "fig")]) == 0
    assert_not_blank(tmp_path / "fig" / "unconfined_relaxation.png")
    err = capsys.readouterr().err
    for needle in ['"top" is bonded', '"top" is drained', "Forchheimer"]:
        assert f"note: relaxation: a modified protocol" in err and needle in err, err
    for name in ["unconfined_creep.toml", "indentation.toml"]:
        shipped = tomllib.loads((protocols.CASES / name).read_text())
        assert protocols.departures(shipped, unconfined=name != "indentation.toml") == [], name


def test_hayes_reproduces_the_rust_reference():
    # tests/common/hayes.rs: κ(0.375, ν) for the shipped indentation case,
    # the half-space limit κ = 1, and κ's exponential convergence in the
    # Nyström nodes (8 nodes already within 1e-12 at a/h = 0.375).
    assert hayes.kappa(0.375, 0.5) == pytest.approx(1.626349, abs=1e-6)
    assert hayes.kappa(0.375, 0.2) == pytest.approx(1.401757, abs=1e-6)
    assert hayes.kappa(0.0, 0.3) == 1.0
    assert hayes.kappa(0.375, 0.2, n=8) == pytest.approx(hayes.kappa(0.375, 0.2), abs=1e-12)
    # A thin layer tends to confined compression: κ/λ → (π/2)(1−ν)²/(1−2ν).
    lam = 20.0
    assert hayes.kappa(lam, 0.2) / lam == pytest.approx(np.pi / 2 * 0.64 / 0.6, rel=0.05)
    mu = 0.407e6 * 0.6 / 1.6
    assert hayes.flat_indenter_force(mu, 0.5, 0.75e-3, 2e-3, 20e-6) == pytest.approx(4 * mu * 0.75e-3 * 20e-6 * 1.626349 / 0.5, rel=1e-6)


def test_indentation_figure_and_its_errors(tmp_path, capsys):
    """A synthetic quarter-sample history: the peak 2% under Hayes's
    undrained force at the end of the 0.1 s ramp, relaxing to 1% over the
    drained one, which the script must report and draw."""
    mu = 0.407e6 * 0.6 / 1.6
    undrained = hayes.flat_indenter_force(mu, 0.5, 0.75e-3, 2e-3, 20e-6)
    drained = hayes.flat_indenter_force(mu, 0.2, 0.75e-3, 2e-3, 20e-6)
    t = np.concatenate([[0.0], np.logspace(-3, -1, 10), np.logspace(-1, np.log10(1200.0), 40)[1:]])
    peak, end = 0.98 * undrained, 1.01 * drained
    force = np.where(t <= 0.1, peak * t / 0.1, end + (peak - end) * np.exp(-(t - 0.1) / 270.0))
    force[-1] = end
    run = _fake_protocol_run(tmp_path / "indentation", "indentation.toml", {
        "t": t, "indenter.force_z": -force / 4, "indenter.u_z": -20e-6 * np.minimum(t / 0.1, 1)})
    out = tmp_path / "fig"
    assert protocols.main(["--indentation", str(run), "-o", str(out)]) == 0
    assert_not_blank(out / "indentation.png")
    printed = capsys.readouterr().out
    assert "indentation peak: -2.000% from Hayes's undrained limit at t = 0.1 s" in printed, printed
    assert "indentation end: +1.000% from Hayes's drained limit at t = 1200 s" in printed, printed


@pytest.mark.parametrize("script, args", [
    ("figures.py", ["--sweep", "no/such/sweep", "-o", "out"]),
    ("protocols.py", ["--relaxation", "no/such/relaxation", "-o", "out"]),
    ("protocols.py", ["--indentation", "no/such/indentation", "-o", "out"]),
    ("compare_1d_3d.py", ["--3d", "no/such/3d", "--1d", "no/such/1d", "-o", "out"]),
    ("render.py", ["no/such/result.pvd", "-o", "x.png"]),
])
def test_missing_input_is_one_line(script, args, tmp_path):
    import subprocess

    here = pathlib.Path(__file__).resolve().parents[1]
    p = subprocess.run([sys.executable, str(here / script), *args], cwd=tmp_path, capture_output=True, text=True)
    assert p.returncode == 1, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "no/such" in lines[0], p.stderr


def test_relaxation_figure(relaxation_dirs, tmp_path):
    d3, d1 = relaxation_dirs
    assert figures.main(["--relaxation-3d", str(d3), "--relaxation-1d", str(d1), "-o", str(tmp_path)]) == 0
    assert_not_blank(tmp_path / "confined_relaxation.png")
    # The reaction over the top's area is the 1D reaction at the peak, to
    # the coarse mesh's accuracy; a wrong area or sign would be far off.
    h3, h1 = results.history(d3), results.history(d1)
    area = results.summary(d3)["group_areas"]["top"]
    i3, i1 = int(np.argmin(np.abs(h3["t"] - 10.0))), int(np.argmin(np.abs(h1["t"] - 10.0)))
    assert abs(h3["top.force_z"][i3] / area / h1["load"][i1] - 1) < 0.05


def test_a_traction_1d_run_is_no_relaxation_twin(relaxation_dirs, runs_1d_3d, tmp_path):
    d3, _ = relaxation_dirs
    _, traction_1d = runs_1d_3d
    with pytest.raises(ValueError, match="not a displacement"):
        figures.relaxation(d3, traction_1d, tmp_path)


def test_unfinished_runs_and_missing_outputs_are_said(runs_1d_3d, tmp_path, capsys):
    import json
    import shutil

    d3, d1 = runs_1d_3d
    # A copy of the 3D run marked interrupted at 10 s: compare_1d_3d says so.
    cut = tmp_path / "cut"
    shutil.copytree(d3, cut)
    info = json.loads((cut / "summary.json").read_text())
    info.update(status="interrupted", t_reached=10.0)
    (cut / "summary.json").write_text(json.dumps(info))
    assert compare_1d_3d.main(["--3d", str(cut), "--1d", str(d1), "-o", str(tmp_path / "cmp")]) == 0
    assert "the run is interrupted at t = 10 s of t_end = 20 s" in capsys.readouterr().err
    # Stopped before its first output: render names the cause, not a bare
    # "No such file or directory".
    for f in cut.glob("result*"):
        f.unlink()
    with pytest.raises(ValueError, match="stopped before its first output"):
        render.render(cut / "result.pvd", "pressure", 1.0, 1.0, tmp_path / "x.png")
    # An empty top column (a mesh without a "top" group) is "not compared".
    h = (cut / "history.csv").read_text().splitlines()
    head = h[0].split(",")
    i = head.index("top_displacement")
    rows = [",".join("" if k == i else v for k, v in enumerate(r.split(","))) for r in h[1:]]
    (cut / "history.csv").write_text("\n".join([h[0], *rows]) + "\n")
    shutil.copy(d3 / "result.pvd", cut / "result.pvd")
    for f in d3.glob("result_*"):
        shutil.copy(f, cut / f.name)
    compare_1d_3d.main(["--3d", str(cut), "--1d", str(d1), "-o", str(tmp_path / "cmp2")])
    assert "top_displacement  not compared" in capsys.readouterr().out


def test_relaxation_needs_both_runs(relaxation_dirs, tmp_path):
    d3, _ = relaxation_dirs
    with pytest.raises(SystemExit):
        figures.main(["--relaxation-3d", str(d3), "-o", str(tmp_path)])


def test_an_mpi_run_reads_renders_and_matches_one_process(runs_1d_3d, tmp_path):
    """`mpirun -n 2` of the same 3D run: pyvista reads each .pvtu as one
    mesh with every element, render.py and compare_1d_3d.py take its
    result.pvd unchanged, and the fields are those of one process.
    Skipped where there is no mpirun or the binary was built without the
    petsc feature (then it refuses mpirun with a usage error)."""
    import os
    import shutil
    import subprocess

    import conftest
    import pyvista as pv

    if shutil.which("mpirun") is None:
        pytest.skip("no mpirun")
    d3, d1 = runs_1d_3d
    out = tmp_path / "mpi"
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    args = ["--set", "time.t_end=20.0", "--set", "output.times=[10.0, 20.0]",
            "--set", 'mesh.file="../../meshes/cylinder_coarse.msh"', "--set", "time.rtol=1e-3",
            "--set", 'solver.linear="petsc"']
    p = subprocess.run(["timeout", "300", "mpirun", "-n", "2", "--oversubscribe", str(conftest.binary()),
                        "run", "cases/paper/cylinder_confined.toml", "--out", str(out), "-q", *args],
                       cwd=conftest.ROOT, env=env, capture_output=True, text=True)
    if p.returncode == 2 and "has no MPI" in p.stderr:
        pytest.skip("the binary was built without the petsc feature")
    assert p.returncode == 0, p.stderr
    entries = results.pvd_entries(out / "result.pvd")
    serial = results.pvd_entries(d3 / "result.pvd")
    assert [round(t, 6) for t, _ in entries] == [10.0, 20.0]
    for (_, pvtu), (_, vtu) in zip(entries, serial):
        assert pvtu.suffix == ".pvtu"
        a, b = pv.read(pvtu), pv.read(vtu)
        assert a.n_cells == b.n_cells
        # The pieces repeat the interface nodes; the fields' ranges are the
        # run's. One process ran LDLᵀ, this one PETSc, at rtol 1e-3: each
        # stops Newton within 1e-4 of the values (0.1 error weights), so
        # 1e-3 of the range leaves room for another step sequence; a lost
        # piece shows in the cell count, a wrong field by far more.
        for name in ("displacement", "pressure", "J"):
            va, vb = np.asarray(a[name]), np.asarray(b[name])
            scale = np.abs(vb).max()
            assert abs(np.abs(va).max() - scale) < 1e-3 * scale, name
            assert abs(va.min() - vb.min()) < 1e-3 * scale, name
    assert_not_blank(render.render(out / "result.pvd", "pressure", 10.0, 5.0, tmp_path / "p.png"))
    report = compare_1d_3d.compare(out, d1, tmp_path / "cmp")
    for key, value in report.items():
        assert value < 0.05, f"{key}: {100 * value:.2f}%"
