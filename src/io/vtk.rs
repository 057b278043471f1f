//! VTK XML output: one `.vtu` per output time (quadratic tetrahedra,
//! zlib-compressed, which meshio, pyvista and ParaView read) and a `.pvd`
//! collection that lists them (vtkio has no PVD writer; it is a few lines).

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

fn attribute(f: &Field) -> Attribute {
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
        data: IOBuffer::F64(f.values.to_vec()),
    })
}

/// Write `mesh` (reference configuration) with point and cell fields.
pub fn write_vtu(path: &Path, mesh: &Mesh, point: &[Field], cell: &[Field]) -> Result<()> {
    let points: Vec<f64> = mesh.nodes.iter().flat_map(|x| [x.x, x.y, x.z]).collect();
    let connectivity: Vec<u64> = mesh
        .tets
        .iter()
        .flat_map(|t| GMSH_TO_VTK_TET10.iter().map(move |&k| t[k] as u64))
        .collect();
    let offsets: Vec<u64> = (1..=mesh.tets.len() as u64).map(|i| 10 * i).collect();
    let piece = UnstructuredGridPiece {
        points: IOBuffer::F64(points),
        cells: Cells {
            cell_verts: VertexNumbers::XML {
                connectivity,
                offsets,
            },
            types: vec![CellType::QuadraticTetra; mesh.tets.len()],
        },
        data: Attributes {
            point: point.iter().map(attribute).collect(),
            cell: cell.iter().map(attribute).collect(),
        },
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
