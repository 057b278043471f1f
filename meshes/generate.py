"""Regenerate the committed .msh files from the .geo sources.

    python -m venv .venv && .venv/bin/pip install gmsh
    .venv/bin/python meshes/generate.py

Each entry: (source, output, size h in m, binary?).
"""
import pathlib
import gmsh

HERE = pathlib.Path(__file__).resolve().parent
MESHES = [
    ("cylinder.geo", "cylinder_coarse.msh", 0.8e-3, False),
    ("cylinder.geo", "cylinder_medium.msh", 0.32e-3, True),
    ("cylinder.geo", "cylinder_fine.msh", 0.22e-3, True),
    ("square_column.geo", "square_column.msh", 0.5e-3, False),
]


def main():
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    for geo, out, h, binary in MESHES:
        gmsh.clear()
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.open(str(HERE / geo))
        # The .geo's own default h is overridden here (equivalent to
        # `gmsh -3 -clmin h -clmax h`).
        gmsh.option.setNumber("Mesh.CharacteristicLengthMin", h)
        gmsh.option.setNumber("Mesh.CharacteristicLengthMax", h)
        gmsh.model.mesh.generate(3)
        gmsh.model.mesh.setOrder(2)
        gmsh.option.setNumber("Mesh.Binary", 1 if binary else 0)
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.write(str(HERE / out))
        nodes = len(gmsh.model.mesh.getNodes()[0])
        print(f"{out}: h = {h:g} m, {nodes} nodes")
    gmsh.finalize()


if __name__ == "__main__":
    main()
