"""Regenerate the committed .msh files from the .geo sources, and make the
larger meshes of the scaling benchmarks (issue 10) on demand.

    python -m venv .venv && .venv/bin/pip install gmsh
    .venv/bin/python meshes/generate.py                      # all committed ones
    .venv/bin/python meshes/generate.py indentation_fine.msh # only these
    .venv/bin/python meshes/generate.py cylinder_100k.msh    # a scaling mesh

The scaling meshes (`SCALING`) are graded cylinders of the paper's sample
sized for about 30k, 100k, 300k and 10⁶ unknowns (P2 u, P1 p). They are
written only when named, and not committed (.gitignore): the largest is
some 200 MB.

Each entry: (source, output, parameters, binary?). The parameters are
prepended to a copy of the .geo (each .geo gives defaults with
`If (!Exists(...))`), the same as `gmsh -setnumber NAME VALUE`.
"""
import pathlib
import sys
import tempfile

import gmsh

HERE = pathlib.Path(__file__).resolve().parent
MESHES = [
    # h: lateral element size (m); n: layers along z; q: thickness ratio of
    # neighbouring layers (thinnest at the drained top).
    ("cylinder.geo", "cylinder_coarse.msh", {"h": 1.5e-3, "n": 6, "q": 1.5}, False),
    ("cylinder.geo", "cylinder_medium.msh", {"h": 1.5e-3, "n": 12, "q": 1.2}, True),
    # the shipped case's default (issue 7): 50 gently graded layers, because
    # the hold's accuracy needs the bottom resolved as well as the top
    # (6 → 16 layers cut the Darcy γ = 1 kg p(0, 100 s) error 9.4% → 1.3%,
    # quadratically), and the early top displacement the top (24 layers at
    # q = 1.08, 0.030 mm on top: u_top(1 s) 1.2% / 1.5% off at γ = 2 / 4 kg,
    # Tek; 32 at q = 1.06, 0.021 mm: 0.63% / 0.82%). psc(0) at 10 s, a tail
    # of ~1% of the load, set the bottom layer: its error went with the
    # bottom layer's thickness squared (0.134 mm: 1.58%, 0.097 mm: 0.76%,
    # 0.062 mm, these: 0.27%, Darcy). A coarse lateral size pays for them
    # (README, *Large strain in 3D*).
    ("cylinder.geo", "cylinder_graded.msh", {"h": 2e-3, "n": 50, "q": 1.02}, True),
    ("cylinder.geo", "cylinder_fine.msh", {"h": 0.8e-3, "n": 16, "q": 1.15}, True),
    ("square_column.geo", "square_column.msh", {"h": 0.5e-3}, False),
    # two regions (issue 9): cartilage bonded to bone
    ("bilayer_column.geo", "bilayer_column.msh", {"h": 0.25e-3}, False),
    # the whole cylinder for unconfined compression, one layer along z,
    # graded toward the drained rim (issue 9, cases/protocols/)
    ("unconfined_disc.geo", "unconfined_disc.msh", {"h_rim": 0.12e-3, "h_core": 0.6e-3}, True),
    # a physical point and curve to hold a free sample (issue 9)
    ("held_column.geo", "held_column.msh", {"h": 0.4e-3}, False),
    # indentation (issue 9, cases/protocols/indentation.toml): a quarter of
    # a cartilage layer on bone, graded toward the punch's edge; s scales
    # every element size (2, 1, 1/2: a refinement study). The case ships
    # on the medium one; tests/indentation_3d.rs uses all three.
    ("indentation.geo", "indentation_coarse.msh", {"s": 2.0}, True),
    ("indentation.geo", "indentation_medium.msh", {"s": 1.0}, True),
    ("indentation.geo", "indentation_fine.msh", {"s": 0.5}, True),
]

# The scaling benchmarks' graded cylinders (issue 10): the unknowns grow
# with n·(Rc/h)²; the 30k one is the 29,108-unknown mesh. The layers
# are graded toward the drained top as the default mesh's, less gently as
# they get thinner.
SCALING = [
    ("cylinder.geo", "cylinder_30k.msh", {"h": 0.8e-3, "n": 24, "q": 1.08}, True),
    ("cylinder.geo", "cylinder_100k.msh", {"h": 0.5e-3, "n": 32, "q": 1.06}, True),
    ("cylinder.geo", "cylinder_300k.msh", {"h": 0.33e-3, "n": 42, "q": 1.05}, True),
    ("cylinder.geo", "cylinder_1m.msh", {"h": 0.19e-3, "n": 58, "q": 1.04}, True),
]


def main(only=()):
    scaling = {out for _, out, _, _ in SCALING}
    unknown = set(only) - {out for _, out, _, _ in MESHES} - scaling
    if unknown:
        raise SystemExit(f"generate.py: no mesh named {', '.join(sorted(unknown))}")
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    for geo, out, params, binary in MESHES + SCALING:
        if (only and out not in only) or (not only and out in scaling):
            continue
        gmsh.clear()
        header = "".join(f"{k} = {v!r};\n" for k, v in params.items())
        with tempfile.TemporaryDirectory() as tmp:
            src = pathlib.Path(tmp) / geo
            src.write_text(header + (HERE / geo).read_text())
            gmsh.open(str(src))
        gmsh.model.mesh.generate(3)
        gmsh.model.mesh.setOrder(2)
        gmsh.option.setNumber("Mesh.Binary", 1 if binary else 0)
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.write(str(HERE / out))
        nodes = len(gmsh.model.mesh.getNodes()[0])
        print(f"{out}: {params}, {nodes} nodes")
    gmsh.finalize()


if __name__ == "__main__":
    main(sys.argv[1:])
