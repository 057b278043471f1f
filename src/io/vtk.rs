//! VTK XML output: one `.vtu` per output time (quadratic tetrahedra,
//! zlib-compressed, which meshio, pyvista and ParaView read) and a `.pvd`
//! collection that lists them (vtkio has no PVD writer; it is a few lines).
//! In an MPI run each rank writes the piece of its elements and rank 0 a
//! `.pvtu` that names the pieces (vtkio writes no parallel files either).

use super::write_atomic;
use crate::error::{Error, Result};
use crate::mesh::Mesh;
use std::path::Path;
use vtkio::model::{
    Attribute, Attributes, ByteOrder, CellType, Cells, DataArray, DataSet, ElementType, IOBuffer,
    UnstructuredGridPiece, Version, VertexNumbers, Vtk,
};
use vtkio::xml::Compressor;

/// gmsh → VTK order of the 10-node tetrahedron: VTK puts edge (1,3) at
/// local 8 and (2,3) at 9; gmsh the other way round.
pub const GMSH_TO_VTK_TET10: [usize; 10] = [0, 1, 2, 3, 4, 5, 6, 7, 9, 8];

/// A named field with `components` values per point or cell.
pub struct Field<'a> {
    pub name: &'a str,
    pub components: u32,
    pub values: &'a [f64],
}

fn attribute(f: &Field, values: Vec<f64>) -> Attribute {
    let elem = match f.components {
        3 => ElementType::Vectors,
        9 => ElementType::Tensors,
        n => ElementType::Scalars {
            num_comp: n,
            lookup_table: None,
        },
    };
    Attribute::DataArray(DataArray {
        name: f.name.to_string(),
        elem,
        data: IOBuffer::F64(values),
    })
}

/// Write `mesh` (reference configuration) with point and cell fields, or
/// only the `elements` given (one rank's piece: the nodes they use,
/// renumbered, and their fields; the fields are given on the whole mesh).
pub fn write_vtu(
    path: &Path,
    mesh: &Mesh,
    elements: Option<&[usize]>,
    point: &[Field],
    cell: &[Field],
) -> Result<()> {
    let all: Vec<usize>;
    // The piece's nodes in mesh order (all of them for the whole mesh);
    // `local` numbers them from 0.
    let mut local = vec![u64::MAX; mesh.nodes.len()];
    let elements = match elements {
        Some(e) => {
            for &t in e {
                for &v in &mesh.tets[t] {
                    local[v] = 0;
                }
            }
            e
        }
        None => {
            local.fill(0);
            all = (0..mesh.tets.len()).collect();
            &all
        }
    };
    let mut nodes = Vec::new();
    for (v, l) in local.iter_mut().enumerate() {
        if *l == 0 {
            *l = nodes.len() as u64;
            nodes.push(v);
        }
    }
    let points: Vec<f64> = nodes
        .iter()
        .flat_map(|&v| [mesh.nodes[v].x, mesh.nodes[v].y, mesh.nodes[v].z])
        .collect();
    let connectivity: Vec<u64> = elements
        .iter()
        .flat_map(|&e| GMSH_TO_VTK_TET10.iter().map(move |&k| mesh.tets[e][k]))
        .map(|v| local[v])
        .collect();
    let offsets: Vec<u64> = (1..=elements.len() as u64).map(|i| 10 * i).collect();
    let pick = |f: &Field, items: &[usize]| -> Vec<f64> {
        let c = f.components as usize;
        items
            .iter()
            .flat_map(|&i| f.values[c * i..c * (i + 1)].iter().copied())
            .collect()
    };
    let point: Vec<Attribute> = point
        .iter()
        .map(|f| attribute(f, pick(f, &nodes)))
        .collect();
    let cell: Vec<Attribute> = cell
        .iter()
        .map(|f| attribute(f, pick(f, elements)))
        .collect();
    let piece = UnstructuredGridPiece {
        points: IOBuffer::F64(points),
        cells: Cells {
            cell_verts: VertexNumbers::XML {
                connectivity,
                offsets,
            },
            types: vec![CellType::QuadraticTetra; elements.len()],
        },
        data: Attributes { point, cell },
    };
    let vtk = Vtk {
        version: Version::new(),
        title: String::from("biphasic"),
        byte_order: ByteOrder::LittleEndian,
        data: DataSet::inline(piece),
        file_path: None,
    };
    // zlib at level 1: meshio cannot read LZ4, and higher levels cost seconds.
    let xml = vtk
        .try_into_xml_format(Compressor::ZLib, 1)
        .map_err(|e| Error::io(path, std::io::Error::other(e.to_string())))?;
    let mut bytes = Vec::new();
    xml.write(&mut bytes)
        .map_err(|e| Error::io(path, std::io::Error::other(e.to_string())))?;
    write_atomic(path, &bytes)
}

/// The `.pvtu` that joins the `pieces` (file names relative to it), which
/// hold the fields `point` and `cell` (only their names and sizes are used).
pub fn write_pvtu(path: &Path, pieces: &[String], point: &[Field], cell: &[Field]) -> Result<()> {
    let arrays = |fields: &[Field]| -> String {
        fields
            .iter()
            .map(|f| {
                format!(
                    "      <PDataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"{}\"/>\n",
                    f.name, f.components
                )
            })
            .collect()
    };
    let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <PUnstructuredGrid GhostLevel=\"0\">\n");
    s.push_str("    <PPointData>\n");
    s.push_str(&arrays(point));
    s.push_str("    </PPointData>\n    <PCellData>\n");
    s.push_str(&arrays(cell));
    s.push_str("    </PCellData>\n    <PPoints>\n      <PDataArray type=\"Float64\" NumberOfComponents=\"3\"/>\n    </PPoints>\n");
    for p in pieces {
        s.push_str(&format!("    <Piece Source=\"{p}\"/>\n"));
    }
    s.push_str("  </PUnstructuredGrid>\n</VTKFile>\n");
    write_atomic(path, s.as_bytes())
}

/// The `.pvd` collection of `(time, file name relative to the .pvd)`.
pub fn write_pvd(path: &Path, entries: &[(f64, String)]) -> Result<()> {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n");
    for (t, file) in entries {
        s.push_str(&format!(
            "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{file}\"/>\n"
        ));
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    write_atomic(path, s.as_bytes())
}
