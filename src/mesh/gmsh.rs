//! gmsh MSH 4.1 (ASCII or binary, through mshio) and MSH 2.2 (ASCII, our
//! own small reader). mshio ignores `$PhysicalNames`, which is text even in
//! binary files, so we read that section ourselves for both versions.

use super::msh_check::{check_counts, check_lines, explain, line_of, scan_sections, v4_format};
use super::{upgrade_to_p2, Face, Group, Mesh};
use crate::error::{Error, MeshPlace, Result};
use nalgebra::Vector3;
use std::collections::HashMap;
use std::path::Path;

pub(super) fn mesh_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Mesh {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

pub(super) fn section_error(
    path: &Path,
    section: &str,
    at: Option<MeshPlace>,
    message: impl Into<String>,
) -> Error {
    Error::MeshSection {
        path: path.to_path_buf(),
        section: section.to_string(),
        at,
        message: message.into(),
    }
}

/// gmsh element types that may appear and what we do with them.
pub(super) fn element_name(t: i64) -> &'static str {
    match t {
        1 => "2-node line",
        2 => "3-node triangle",
        3 => "4-node quadrangle",
        4 => "4-node tetrahedron",
        5 => "8-node hexahedron",
        6 => "6-node prism",
        7 => "5-node pyramid",
        8 => "3-node line",
        9 => "6-node triangle",
        10 => "9-node quadrangle",
        11 => "10-node tetrahedron",
        12 => "27-node hexahedron",
        13 => "18-node prism",
        14 => "14-node pyramid",
        15 => "point",
        16 => "8-node quadrangle",
        17 => "20-node hexahedron",
        _ => "element",
    }
}

/// What the reader collects before building the mesh.
#[derive(Default)]
struct Raw {
    nodes: Vec<Vector3<f64>>,
    tag_to_index: HashMap<u64, usize>,
    /// (gmsh id, node tags, physical tag, order)
    tets: Vec<(u64, Vec<u64>, i64)>,
    tris: Vec<(Vec<u64>, i64)>,
    /// points and line segments of physical points and curves: (dim, node tags, physical tag)
    low: Vec<(usize, Vec<u64>, i64)>,
    names: HashMap<(usize, i64), String>,
}

impl Raw {
    /// Add node `tag`; `place` says where it was read, for the message. A
    /// repeated tag or a coordinate that is not finite is an error here, at
    /// read time: later it surfaces as a wrong geometry or a failed solve.
    fn add_node(&mut self, tag: u64, c: [f64; 3], path: &Path, place: &str) -> Result<()> {
        if let Some(k) = c.iter().position(|v| !v.is_finite()) {
            return Err(mesh_error(
                path,
                format!(
                    "{place}: node {tag} has a coordinate that is not a finite number ({} = {})",
                    ["x", "y", "z"][k],
                    c[k]
                ),
            ));
        }
        if self.tag_to_index.insert(tag, self.nodes.len()).is_some() {
            return Err(mesh_error(
                path,
                format!("{place}: node tag {tag} appears twice"),
            ));
        }
        self.nodes.push(Vector3::new(c[0], c[1], c[2]));
        Ok(())
    }
}

/// The number of nodes of a gmsh element type, where the reader knows it.
pub(super) fn nodes_of_type(t: i64) -> Option<usize> {
    Some(match t {
        1 => 2,
        2 => 3,
        3 => 4,
        4 => 4,
        5 => 8,
        6 => 6,
        7 => 5,
        8 => 3,
        9 => 6,
        10 => 9,
        11 => 10,
        12 => 27,
        13 => 18,
        14 => 14,
        15 => 1,
        16 => 8,
        17 => 20,
        _ => return None,
    })
}

/// `$PhysicalNames`: `dim tag "name"` lines. Text even in a binary file,
/// so its errors give a line.
fn physical_names(bytes: &[u8], path: &Path) -> Result<HashMap<(usize, i64), String>> {
    let mut out = HashMap::new();
    let start = match find(bytes, b"$PhysicalNames") {
        Some(s) => s,
        None => return Ok(out),
    };
    let first = line_of(bytes, start);
    let end = find(&bytes[start..], b"$EndPhysicalNames")
        .map(|e| start + e)
        .ok_or_else(|| {
            section_error(
                path,
                "$PhysicalNames",
                Some(MeshPlace::Line(first)),
                "no $EndPhysicalNames after it",
            )
        })?;
    let text = String::from_utf8_lossy(&bytes[start..end]);
    for (k, line) in text.lines().enumerate().skip(2) {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let bad = || {
            section_error(
                path,
                "$PhysicalNames",
                Some(MeshPlace::Line(first + k)),
                format!("expected: dimension tag \"name\", found {line:?}"),
            )
        };
        let mut it = line.splitn(3, char::is_whitespace);
        let (Some(d), Some(t), Some(n)) = (it.next(), it.next(), it.next()) else {
            return Err(bad());
        };
        let dim: usize = d.parse().map_err(|_| bad())?;
        let tag: i64 = t.parse().map_err(|_| bad())?;
        out.insert((dim, tag), n.trim().trim_matches('"').to_string());
    }
    Ok(out)
}

pub(super) fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

/// Read a gmsh mesh; 4-node tets are upgraded to 10-node ones.
pub fn read(path: &Path) -> Result<Mesh> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse(&bytes, path)
}

/// A gmsh file's bytes as a mesh; `path` names it in messages. Never
/// panics: every malformed input is an error (tests/fuzz_mesh.rs).
pub fn parse(bytes: &[u8], path: &Path) -> Result<Mesh> {
    let header = find(&bytes, b"$MeshFormat")
        .ok_or_else(|| mesh_error(path, "not a gmsh file: no $MeshFormat"))?;
    let version_text =
        String::from_utf8_lossy(&bytes[header..(header + 64).min(bytes.len())]).into_owned();
    let version: f64 = version_text
        .lines()
        .nth(1)
        .and_then(|l| l.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| mesh_error(path, "unreadable $MeshFormat"))?;
    let mut raw = if (4.0..5.0).contains(&version) {
        read_v4(bytes, header, path)?
    } else if (2.0..3.0).contains(&version) {
        read_v2(bytes, path)?
    } else {
        return Err(mesh_error(
            path,
            format!("MSH version {version} is not supported (use 4.1 or 2.2)"),
        ));
    };
    raw.names = physical_names(bytes, path)?;
    build(raw, path)
}

/// MSH 4.1 through mshio. Its errors say only which number parser stopped
/// where ("During parsing..."), so the file is checked around it: the
/// header and, for text, the sections' start and end lines before; the
/// failing section line by line, or mshio's backtrace, after.
fn read_v4(bytes: &[u8], start: usize, path: &Path) -> Result<Raw> {
    let format = v4_format(bytes, start, path)?;
    if !format.binary {
        scan_sections(bytes, start, path)?;
    }
    check_counts(bytes, &format, path)?;
    // mshio wants `$MeshFormat` as the first bytes; its errors point into
    // this slice of `bytes`, so offsets stay those of the file.
    let msh = mshio::parse_msh_bytes(&bytes[start..]).map_err(|e| {
        let (section, error) = explain(&e, bytes, &format, path);
        if format.binary {
            return error;
        }
        check_lines(bytes, start, &section, path).unwrap_or(error)
    })?;
    let mut raw = Raw::default();
    let nodes = msh.data.nodes.ok_or_else(|| {
        section_error(
            path,
            "$Nodes",
            None,
            "the file has no $Nodes section: is it truncated?",
        )
    })?;
    // mshio drops the tags of a file whose tags are dense, as if they ran
    // in file order; they need not (see `node_tags_v4`): the file's own.
    let own_tags = super::msh_check::node_tags_v4(bytes, &format)
        .filter(|t| t.len() == nodes.node_blocks.len());
    let mut next_tag = nodes.min_node_tag;
    for (b, block) in nodes.node_blocks.iter().enumerate() {
        let mut by_index: Vec<u64> = vec![0; block.nodes.len()];
        match (&block.node_tags, own_tags.as_ref().map(|t| &t[b])) {
            (Some(map), _) => {
                for (&tag, &i) in map {
                    by_index[i] = tag;
                }
            }
            (None, Some(tags)) if tags.len() == by_index.len() => by_index.copy_from_slice(tags),
            (None, _) => {
                for t in by_index.iter_mut() {
                    *t = next_tag;
                    next_tag += 1;
                }
            }
        }
        for (i, n) in block.nodes.iter().enumerate() {
            raw.add_node(by_index[i], [n.x, n.y, n.z], path, "$Nodes")?;
        }
    }
    let entities = msh
        .data
        .entities
        .ok_or_else(|| {
            section_error(
                path,
                "$Entities",
                None,
                "the file has no $Entities section (the physical groups are read from it): is it truncated?",
            )
        })?;
    // Every physical group of each entity: a surface may be in several
    // (gmsh's MSH 2.2 writes its triangles once per group, and so do we).
    // Only the first was kept, and a second group of the same faces was
    // silently missing (the user trial of 2026-12-20: "lateral").
    let mut physical: HashMap<(i32, i32), Vec<i64>> = HashMap::new();
    let tags = |t: &[i32]| t.iter().map(|&t| t as i64).collect::<Vec<_>>();
    for p in &entities.points {
        physical.insert((0, p.tag), tags(&p.physical_tags));
    }
    for c in &entities.curves {
        physical.insert((1, c.tag), tags(&c.physical_tags));
    }
    for s in &entities.surfaces {
        physical.insert((2, s.tag), tags(&s.physical_tags));
    }
    for v in &entities.volumes {
        let t = tags(&v.physical_tags);
        if t.len() > 1 {
            let known = physical_names(bytes, path).unwrap_or_default();
            let names: Vec<String> = t
                .iter()
                .map(|g| {
                    known
                        .get(&(3, *g))
                        .cloned()
                        .unwrap_or_else(|| g.to_string())
                })
                .collect();
            return Err(section_error(
                path,
                "$Entities",
                None,
                format!(
                    "volume {} is in {} physical volumes ({}): a tetrahedron has one material, \
                     so give each volume one physical group",
                    v.tag,
                    t.len(),
                    names.join(", ")
                ),
            ));
        }
        physical.insert((3, v.tag), t);
    }
    let elements = msh.data.elements.ok_or_else(|| {
        section_error(
            path,
            "$Elements",
            None,
            "the file has no $Elements section: is it truncated?",
        )
    })?;
    for block in &elements.element_blocks {
        let dim = block.entity_dim;
        let t = block.element_type as i64;
        let groups = match physical.get(&(dim, block.entity_tag)) {
            Some(g) if !g.is_empty() => g.clone(),
            // a point or curve of no physical group
            _ if dim < 2 => continue,
            _ => vec![0],
        };
        for phys in groups {
            for e in &block.elements {
                push_element(
                    &mut raw,
                    path,
                    dim as usize,
                    t,
                    e.element_tag,
                    e.nodes.clone(),
                    phys,
                )?;
            }
        }
    }
    Ok(raw)
}

fn push_element(
    raw: &mut Raw,
    path: &Path,
    dim: usize,
    t: i64,
    id: u64,
    nodes: Vec<u64>,
    phys: i64,
) -> Result<()> {
    match (dim, t) {
        (3, 4) | (3, 11) => raw.tets.push((id, nodes, phys)),
        (2, 2) | (2, 9) => raw.tris.push((nodes, phys)),
        (3, _) | (2, _) => {
            return Err(mesh_error(path, format!("element {id} is a {} (gmsh type {t}); only 4- and 10-node tetrahedra and 3- and 6-node triangles are supported", element_name(t))));
        }
        // Physical points and curves, for displacement constraints.
        (0, 15) | (1, 1) | (1, 8) if phys != 0 => raw.low.push((dim, nodes, phys)),
        _ => {}
    }
    Ok(())
}

/// After `count` entries the section must end: a count smaller than the
/// data silently dropped elements (450 tets read as 418).
fn end_of_section<'a>(
    lines: &mut impl Iterator<Item = (usize, &'a str)>,
    end: &str,
    count: usize,
    last: usize,
    bad: &impl Fn(usize, &str) -> Error,
) -> Result<()> {
    match lines.next() {
        Some((_, l)) if l.trim() == end => Ok(()),
        Some((n, _)) => Err(bad(
            n,
            &format!("expected {end} after the {count} entries the section announces: is its count right?"),
        )),
        None => Err(bad(last, &format!("missing {end}"))),
    }
}

/// A minimal MSH 2.2 ASCII reader: `$Nodes` and `$Elements`.
fn read_v2(bytes: &[u8], path: &Path) -> Result<Raw> {
    let text = std::str::from_utf8(bytes).map_err(|_| {
        mesh_error(
            path,
            "MSH 2.2 binary files are not supported; save as ASCII or MSH 4.1",
        )
    })?;
    if text
        .lines()
        .nth(1)
        .map(|l| l.split_whitespace().nth(1) == Some("1"))
        .unwrap_or(false)
    {
        return Err(mesh_error(
            path,
            "MSH 2.2 binary files are not supported; save as ASCII or MSH 4.1",
        ));
    }
    let mut raw = Raw::default();
    let mut lines = text.lines().enumerate();
    let bad = |n: usize, what: &str| mesh_error(path, format!("line {}: {what}", n + 1));
    while let Some((_, line)) = lines.next() {
        match line.trim() {
            "$Nodes" => {
                let (n, count) = lines.next().ok_or_else(|| bad(0, "truncated $Nodes"))?;
                let count: usize = count.trim().parse().map_err(|_| bad(n, "bad node count"))?;
                let mut last = n;
                for _ in 0..count {
                    let (n, l) = lines.next().ok_or_else(|| bad(last, "truncated $Nodes"))?;
                    last = n;
                    let v: Vec<&str> = l.split_whitespace().collect();
                    if v.len() != 4 {
                        return Err(bad(n, "expected: tag x y z (is the $Nodes count right?)"));
                    }
                    let tag: u64 = v[0].parse().map_err(|_| bad(n, "bad node tag"))?;
                    let c: Vec<f64> = v[1..4]
                        .iter()
                        .map(|s| s.parse::<f64>())
                        .collect::<std::result::Result<_, _>>()
                        .map_err(|_| bad(n, "bad coordinate"))?;
                    raw.add_node(tag, [c[0], c[1], c[2]], path, &format!("line {}", n + 1))?;
                }
                end_of_section(&mut lines, "$EndNodes", count, last, &bad)?;
            }
            "$Elements" => {
                let (n, count) = lines.next().ok_or_else(|| bad(0, "truncated $Elements"))?;
                let count: usize = count
                    .trim()
                    .parse()
                    .map_err(|_| bad(n, "bad element count"))?;
                let mut last = n;
                for _ in 0..count {
                    let (n, l) = lines
                        .next()
                        .ok_or_else(|| bad(last, "truncated $Elements"))?;
                    last = n;
                    let v: Vec<i64> = l
                        .split_whitespace()
                        .map(|s| s.parse::<i64>())
                        .collect::<std::result::Result<_, _>>()
                        .map_err(|_| bad(n, "bad element line (is the $Elements count right?)"))?;
                    if v.len() < 3 || v[0] < 0 || v[2] < 0 {
                        return Err(bad(n, "expected: id type ntags tags… nodes…"));
                    }
                    let (id, t, ntags) = (v[0] as u64, v[1], v[2] as usize);
                    let Some(node_tags) = v.get(3 + ntags..) else {
                        return Err(bad(
                            n,
                            &format!(
                                "element {id}: {ntags} tags announced, the line has {}",
                                v.len() - 3
                            ),
                        ));
                    };
                    if let Some(k) = nodes_of_type(t) {
                        if node_tags.len() != k {
                            return Err(bad(
                                n,
                                &format!(
                                    "element {id}: a {} has {k} nodes, the line gives {}",
                                    element_name(t),
                                    node_tags.len()
                                ),
                            ));
                        }
                    }
                    if node_tags.iter().any(|&x| x < 0) {
                        return Err(bad(n, &format!("element {id}: a negative node tag")));
                    }
                    let phys = if ntags > 0 { v[3] } else { 0 };
                    let nodes: Vec<u64> = node_tags.iter().map(|&x| x as u64).collect();
                    let dim = match t {
                        4 | 5 | 6 | 7 | 11 | 12 | 13 | 14 | 17 => 3,
                        2 | 3 | 9 | 10 | 16 => 2,
                        1 | 8 => 1,
                        _ => 0,
                    };
                    push_element(&mut raw, path, dim, t, id, nodes, phys)?;
                }
                end_of_section(&mut lines, "$EndElements", count, last, &bad)?;
            }
            _ => {}
        }
    }
    Ok(raw)
}

fn build(raw: Raw, path: &Path) -> Result<Mesh> {
    if raw.tets.is_empty() {
        return Err(mesh_error(
            path,
            "no tetrahedra: the mesh has no volume elements (once a model has physical \
             groups, gmsh saves only their elements: add a Physical Volume for the sample, \
             or set Mesh.SaveAll = 1)",
        ));
    }
    let mut groups: Vec<Group> = Vec::new();
    let mut group_of = |dim: usize, tag: i64| -> usize {
        if let Some(i) = groups.iter().position(|g| g.dim == dim && g.tag == tag) {
            return i;
        }
        // Elements outside every physical group come with tag 0: named so,
        // a message listing the groups said "it has: 0".
        let name = raw.names.get(&(dim, tag)).cloned().unwrap_or_else(|| {
            if tag == 0 {
                "(no physical group)".to_string()
            } else {
                format!("{tag}")
            }
        });
        groups.push(Group { name, dim, tag });
        groups.len() - 1
    };
    let index = |tag: u64, what: &str| -> Result<usize> {
        raw.tag_to_index.get(&tag).copied().ok_or_else(|| {
            mesh_error(
                path,
                format!("{what} refers to node {tag}, which is not in $Nodes"),
            )
        })
    };
    let linear = raw.tets[0].1.len() == 4;
    let mut mesh = Mesh {
        nodes: raw.nodes.clone(),
        ..Default::default()
    };
    let mut corner_tets: Vec<[usize; 4]> = Vec::new();
    // MSH 2.2 lists a tetrahedron once per physical volume it is in (under
    // a new id): twice would double its volume. Found by its corners.
    let mut seen: HashMap<[u64; 4], i64> = HashMap::new();
    for (id, nodes, phys) in &raw.tets {
        let Some(corners) = nodes.get(..4) else {
            continue;
        };
        let mut key = [corners[0], corners[1], corners[2], corners[3]];
        key.sort_unstable();
        if let Some(first) = seen.insert(key, *phys) {
            let name = |g: i64| {
                raw.names
                    .get(&(3, g))
                    .cloned()
                    .unwrap_or_else(|| g.to_string())
            };
            return Err(mesh_error(
                path,
                format!(
                    "element {id} is in two physical volumes ({} and {}): a tetrahedron has \
                     one material, so give each volume one physical group",
                    name(first),
                    name(*phys)
                ),
            ));
        }
    }
    for (id, nodes, phys) in &raw.tets {
        if (nodes.len() == 4) != linear {
            return Err(mesh_error(
                path,
                format!("element {id}: the mesh mixes 4- and 10-node tetrahedra"),
            ));
        }
        let idx: Vec<usize> = nodes
            .iter()
            .map(|&t| index(t, &format!("element {id}")))
            .collect::<Result<_>>()?;
        if linear {
            corner_tets.push([idx[0], idx[1], idx[2], idx[3]]);
        } else {
            let a: [usize; 10] = idx.as_slice().try_into().map_err(|_| {
                mesh_error(
                    path,
                    format!("element {id}: a tetrahedron with {} nodes", idx.len()),
                )
            })?;
            mesh.tets.push(a);
        }
        mesh.tet_ids.push(*id);
        mesh.tet_group.push(group_of(3, *phys));
    }
    let mut corner_tris: Vec<([usize; 3], usize)> = Vec::new();
    for (nodes, phys) in &raw.tris {
        let idx: Vec<usize> = nodes
            .iter()
            .map(|&t| index(t, "a boundary triangle"))
            .collect::<Result<_>>()?;
        let g = group_of(2, *phys);
        match (idx.len(), linear) {
            (3, _) => corner_tris.push(([idx[0], idx[1], idx[2]], g)),
            (6, false) => {
                let a: [usize; 6] = idx.as_slice().try_into().expect("six");
                mesh.faces.push(Face { nodes: a, group: g });
            }
            (6, true) => {
                return Err(mesh_error(path, "4-node tetrahedra with 6-node boundary triangles: save the mesh with one element order throughout (Mesh.ElementOrder)"));
            }
            (k, _) => {
                return Err(mesh_error(
                    path,
                    format!("a boundary triangle with {k} nodes"),
                ));
            }
        }
    }
    let mut low: Vec<(usize, Vec<usize>)> = Vec::new();
    for (dim, nodes, phys) in &raw.low {
        let idx: Vec<usize> = nodes
            .iter()
            .map(|&t| index(t, "a physical point or curve"))
            .collect::<Result<_>>()?;
        low.push((group_of(*dim, *phys), idx));
    }
    mesh.groups = groups;
    if linear {
        upgrade_to_p2(&mut mesh, &corner_tets, &corner_tris);
    } else if !corner_tris.is_empty() {
        return Err(mesh_error(path, "10-node tetrahedra with 3-node boundary triangles: save the mesh with Mesh.ElementOrder = 2 throughout"));
    }
    // A 2-node segment of an upgraded mesh takes its edge's new midpoint,
    // so a constrained curve holds every node along it.
    let mut mid: HashMap<(usize, usize), usize> = HashMap::new();
    for t in &mesh.tets {
        for (e, &(a, b)) in crate::mesh::TET_EDGES.iter().enumerate() {
            mid.insert((t[a].min(t[b]), t[a].max(t[b])), t[4 + e]);
        }
    }
    for (g, mut idx) in low {
        if idx.len() == 2 {
            if let Some(&m) = mid.get(&(idx[0].min(idx[1]), idx[0].max(idx[1]))) {
                idx.push(m);
            }
        }
        for n in idx {
            mesh.low.push((g, n));
        }
    }
    mesh.low.sort_unstable();
    mesh.low.dedup();
    super::topology::check_elements(&mesh).map_err(|m| mesh_error(path, m))?;
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two tets sharing a face, in MSH 2.2, with a named top face.
    const V22: &str = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n2\n2 7 \"top\"\n3 9 \"volume\"\n$EndPhysicalNames\n$Nodes\n5\n10 0 0 0\n20 1 0 0\n30 0 1 0\n40 0 0 1\n50 1 1 1\n$EndNodes\n$Elements\n3\n1 4 2 9 1 10 20 30 40\n2 4 2 9 1 20 30 40 50\n3 2 2 7 3 20 30 50\n$EndElements\n";

    /// Read `text` as the mesh file `name` (written to the temp dir and
    /// removed after reading, so runs of the suite leave nothing behind).
    fn read_text(name: &str, text: &str) -> Result<Mesh> {
        read_bytes(name, text.as_bytes())
    }

    fn read_bytes(name: &str, bytes: &[u8]) -> Result<Mesh> {
        let p = std::env::temp_dir().join(format!("biphasic-{}-{name}", std::process::id()));
        std::fs::write(&p, bytes).unwrap();
        let mesh = read(&p);
        let _ = std::fs::remove_file(&p);
        mesh
    }

    fn shipped(name: &str) -> Vec<u8> {
        let p = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("meshes")
            .join(name);
        std::fs::read(p).unwrap()
    }

    /// The shipped coarse cylinder (MSH 4.1 text) with line `n` (1-based)
    /// replaced by `f` of it.
    fn coarse_with_line(n: usize, f: impl Fn(&str) -> String) -> String {
        let text = String::from_utf8(shipped("cylinder_coarse.msh")).unwrap();
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        lines[n - 1] = f(&lines[n - 1]);
        lines.join("\n") + "\n"
    }

    /// An MSH 4 read error's section, place and full text; panics on a mesh
    /// or on another kind of error, since these tests are about both.
    fn v4_error(name: &str, bytes: &[u8]) -> (String, Option<MeshPlace>, String) {
        match read_bytes(name, bytes) {
            Ok(_) => panic!("{name} was read"),
            Err(e) => {
                let text = e.to_string();
                assert!(text.contains(name), "{text}");
                match e {
                    Error::MeshSection { section, at, .. } => (section, at, text),
                    other => panic!("not a section error: {other}"),
                }
            }
        }
    }

    /// 1-based line of the first line equal to `line` in the coarse cylinder.
    fn coarse_line(line: &str) -> usize {
        let text = String::from_utf8(shipped("cylinder_coarse.msh")).unwrap();
        text.lines().position(|l| l == line).unwrap() + 1
    }

    #[test]
    fn truncated_text_v41_says_where_it_ends() {
        let bytes = shipped("cylinder_coarse.msh");
        let (section, at, e) = v4_error("cut.msh", &bytes[..30000]);
        assert_eq!(section, "$Nodes", "{e}");
        assert_eq!(at, Some(MeshPlace::Line(1285)), "{e}");
        assert!(e.contains("no $EndNodes") && e.contains("truncated"), "{e}");
    }

    #[test]
    fn missing_end_elements_is_named() {
        let text = String::from_utf8(shipped("cylinder_coarse.msh")).unwrap();
        let (section, at, e) = v4_error("noend.msh", text.replace("$EndElements\n", "").as_bytes());
        assert_eq!(section, "$Elements", "{e}");
        assert!(matches!(at, Some(MeshPlace::Line(_))), "{e}");
        assert!(e.contains("no $EndElements"), "{e}");
        // The same with a section after it: the line that should have ended it.
        let text = text.replace("$EndElements\n", "$Comments\nx\n$EndComments\n");
        let (section, at, e) = v4_error("noend2.msh", text.as_bytes());
        assert_eq!(section, "$Elements", "{e}");
        assert_eq!(
            at,
            Some(MeshPlace::Line(coarse_line("$EndElements"))),
            "{e}"
        );
        assert!(
            e.contains("has no $EndElements: this line is $Comments"),
            "{e}"
        );
    }

    #[test]
    fn non_numeric_coordinate_gives_its_line() {
        // The fourth line after $Nodes: the first node's coordinates.
        let n = coarse_line("$Nodes") + 4;
        let text = coarse_with_line(n, |l| l.replacen(" 0 ", " abc ", 1));
        let (section, at, e) = v4_error("abc.msh", text.as_bytes());
        assert_eq!(section, "$Nodes", "{e}");
        assert_eq!(at, Some(MeshPlace::Line(n)), "{e}");
        assert!(
            e.contains("expected the x y z of node 1") && e.contains("abc"),
            "{e}"
        );
    }

    #[test]
    fn extra_field_on_an_element_line_gives_its_line() {
        // mshio reads on across the line break and fails far from here.
        let n = coarse_line("$Elements") + 3;
        let text = coarse_with_line(n, |l| format!("{l} 7"));
        let (section, at, e) = v4_error("extra.msh", text.as_bytes());
        assert_eq!(section, "$Elements", "{e}");
        assert_eq!(at, Some(MeshPlace::Line(n)), "{e}");
        assert!(
            e.contains("as a tag and 6 node tags, 7 integers, found 8 fields"),
            "{e}"
        );
    }

    #[test]
    fn msh40_is_refused_by_name() {
        let text = String::from_utf8(shipped("cylinder_coarse.msh")).unwrap();
        let (section, at, e) = v4_error("v40.msh", text.replacen("4.1 0 8", "4 0 8", 1).as_bytes());
        assert_eq!(section, "$MeshFormat", "{e}");
        assert_eq!(at, Some(MeshPlace::Line(2)), "{e}");
        assert!(
            e.contains("MSH 4.0 is not read") && e.contains("Mesh.MshFileVersion = 4.1"),
            "{e}"
        );
    }

    #[test]
    fn truncated_binary_v41_says_where_it_ends() {
        let bytes = shipped("cylinder_medium.msh");
        let nodes = find(&bytes, b"$Nodes\n").unwrap();
        let (section, at, e) = v4_error("cutb.msh", &bytes[..nodes + 2000]);
        assert_eq!(section, "$Nodes", "{e}");
        assert!(matches!(at, Some(MeshPlace::Byte(b)) if b > nodes), "{e}");
        assert!(
            e.contains("ends inside $Nodes") && e.contains("truncated"),
            "{e}"
        );
        // Cut in the elements, the message names them and the block.
        let elements = find(&bytes, b"$Elements\n").unwrap();
        let (section, _, e) = v4_error("cutb2.msh", &bytes[..elements + 3000]);
        assert_eq!(section, "$Elements", "{e}");
        assert!(
            e.contains("element block") && e.contains("truncated"),
            "{e}"
        );
    }

    #[test]
    fn parametric_nodes_name_the_gmsh_option() {
        // The first block (a point) marked parametric.
        let n = coarse_line("$Nodes") + 2;
        let text = coarse_with_line(n, |_| "0 1 1 1".to_string());
        let (section, at, e) = v4_error("param.msh", text.as_bytes());
        assert_eq!(section, "$Nodes", "{e}");
        assert!(matches!(at, Some(MeshPlace::Line(_))), "{e}");
        assert!(
            e.contains("parametric") && e.contains("Mesh.SaveParametric = 0"),
            "{e}"
        );
    }

    #[test]
    fn unreadable_binary_headers_are_errors_not_panics() {
        let bytes = shipped("cylinder_medium.msh");
        // mshio has no parser for a 3-byte size_t and would panic.
        let (section, _, e) = v4_error("size3.msh", &swap(&bytes, b"4.1 1 8", b"4.1 1 3"));
        assert_eq!(section, "$MeshFormat", "{e}");
        assert!(e.contains("data size 3"), "{e}");
        let (_, _, e) = v4_error("crlf.msh", &swap(&bytes, b"\n", b"\r\n"));
        assert!(e.contains("CRLF"), "{e}");
    }

    fn swap(bytes: &[u8], from: &[u8], to: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        let mut rest = bytes;
        while let Some(k) = find(rest, from) {
            out.extend_from_slice(&rest[..k]);
            out.extend_from_slice(to);
            rest = &rest[k + from.len()..];
            if from == b"4.1 1 8" {
                break;
            }
        }
        out.extend_from_slice(rest);
        out
    }

    #[test]
    fn reads_msh22_with_gappy_tags_and_upgrades() {
        let m = read_text("two.msh", V22).unwrap();
        assert_eq!(m.tets.len(), 2);
        // 5 corners + 9 distinct edges.
        assert_eq!(m.nodes.len(), 14);
        assert!(m.upgraded);
        let top = m.group("top", 2).unwrap();
        assert_eq!(m.faces.iter().filter(|f| f.group == top).count(), 1);
        assert_eq!(m.group_nodes(top).len(), 6);
        assert_eq!(m.group_names(3), vec!["volume".to_string()]);
        // Edge node 4 of tet 0 is the midpoint of corners 0 and 1.
        let t = m.tets[0];
        assert!((m.nodes[t[4]] - (m.nodes[t[0]] + m.nodes[t[1]]) * 0.5).norm() < 1e-15);
    }

    #[test]
    fn rejects_other_volume_elements_by_name() {
        let text = V22.replace("2 4 2 9 1 20 30 40 50", "2 5 2 9 1 20 30 40 50 10 20 30 40");
        let e = read_text("hex.msh", &text).unwrap_err().to_string();
        assert!(
            e.contains("element 2 is a 8-node hexahedron (gmsh type 5)"),
            "{e}"
        );
    }

    #[test]
    fn dense_node_tags_out_of_file_order_are_placed_by_their_tags() {
        // Tags 1–4 are dense, but the block of tags 3, 4 comes first (gmsh
        // with Mesh.SaveAll and surface-only physical groups). Placed in
        // file order, tag 1 took (0, 1, 0): the user's mesh was refused
        // as inverted, and another could have run scrambled.
        let text = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n\
            $Entities\n0 0 0 1\n1 0 0 0 1 1 1 0 0\n$EndEntities\n\
            $Nodes\n2 4 1 4\n\
            3 1 0 2\n3\n4\n0 1 0\n0 0 1\n\
            3 1 0 2\n1\n2\n0 0 0\n1 0 0\n\
            $EndNodes\n\
            $Elements\n1 1 7 7\n3 1 4 1\n7 1 2 3 4\n$EndElements\n";
        let m = read_text("order.msh", text).unwrap();
        let t = m.tets[0];
        let corners: Vec<[f64; 3]> = (0..4).map(|i| m.nodes[t[i]].into()).collect();
        assert_eq!(
            corners,
            [
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0]
            ]
        );
    }

    #[test]
    fn reports_inverted_elements_by_id() {
        let text = V22.replace("1 4 2 9 1 10 20 30 40", "1 4 2 9 1 20 10 30 40");
        let e = read_text("inv.msh", &text).unwrap_err().to_string();
        assert!(e.contains("element 1") && e.contains("inverted"), "{e}");
    }

    #[test]
    fn a_surface_in_two_groups_is_in_both_and_a_volume_in_two_is_refused() {
        // The user trial of 2026-12-20: MSH 4.1 kept only an entity's first
        // physical group ("lateral" beside "sides" was missing), and a
        // tetrahedron of two physical volumes (MSH 2.2) was read twice.
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/meshes/square_column.msh"
        ))
        .unwrap();
        let two = text
            .replace("$PhysicalNames\n4\n", "$PhysicalNames\n5\n2 5 \"loaded\"\n")
            .replace(
                " 0.0020001 1 2 4 -2 10 6 -12",
                " 0.0020001 2 2 5 4 -2 10 6 -12",
            );
        let m = read_text("two-groups.msh", &two).unwrap();
        let count = |name: &str| {
            let g = m.group(name, 2).unwrap();
            m.faces.iter().filter(|f| f.group == g).count()
        };
        assert!(count("top") > 0);
        assert_eq!(count("loaded"), count("top"));
        let vol = text
            .replace("$PhysicalNames\n4\n", "$PhysicalNames\n5\n3 7 \"other\"\n")
            .replace(
                " 0.0020001 1 1 6 -1 2 -3 4 -5 6",
                " 0.0020001 2 1 7 6 -1 2 -3 4 -5 6",
            );
        let e = read_text("two-volumes.msh", &vol).unwrap_err().to_string();
        assert!(
            e.contains("volume 1 is in 2 physical volumes (volume, other)"),
            "{e}"
        );
        // MSH 2.2 writes such a tetrahedron twice, under a new id.
        let v22 = V22
            .replace("$PhysicalNames\n2\n", "$PhysicalNames\n3\n3 8 \"other\"\n")
            .replace("$Elements\n3\n", "$Elements\n4\n4 4 2 8 1 10 20 30 40\n");
        let e = read_text("two-volumes-22.msh", &v22)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("is in two physical volumes (other and volume)"),
            "{e}"
        );
    }

    #[test]
    fn reads_shipped_meshes_v41() {
        for (name, n_groups) in [
            ("square_column.msh", 4),
            ("cylinder_coarse.msh", 4),
            ("cylinder_medium.msh", 4),
        ] {
            let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("meshes")
                .join(name);
            let m = read(&p).unwrap();
            assert_eq!(m.groups.len(), n_groups, "{name}");
            assert!(!m.upgraded);
            assert!(m.group("top", 2).is_some() && m.group("bottom", 2).is_some());
        }
    }
}
