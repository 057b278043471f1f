//! Where and why an MSH 4.x file is malformed: the checks `gmsh` runs
//! before handing a file to mshio (the format line, the sections and their
//! order, the counts mshio would overflow on) and, when mshio fails, the
//! section, line (or byte) and what was expected there, re-read line by
//! line where mshio reads numbers across lines.
//!
//! DESIGN: kept apart from the reader itself, which stays about building
//! the mesh; everything here only looks at bytes and returns an error.

use super::gmsh::{element_name, find, nodes_of_type, section_error};
use crate::error::{Error, MeshPlace, Result};
use std::path::Path;

/// The 1-based number of the line that byte `offset` is on.
pub(super) fn line_of(bytes: &[u8], offset: usize) -> usize {
    let end = offset.min(bytes.len());
    bytes[..end].iter().filter(|&&c| c == b'\n').count() + 1
}

/// A line or token as a message shows it: short, and readable whatever
/// bytes it holds.
pub(super) fn shown(text: &[u8]) -> String {
    let cut = &text[..text.len().min(60)];
    let s = String::from_utf8_lossy(cut).into_owned();
    if cut.len() < text.len() {
        format!("{s}…")
    } else {
        s
    }
}

/// The section names of the MSH 4.1 format, to tell a section's start
/// from data inside an unknown section.
const SECTIONS: [&str; 14] = [
    "MeshFormat",
    "PhysicalNames",
    "Entities",
    "PartitionedEntities",
    "Nodes",
    "Elements",
    "Periodic",
    "GhostElements",
    "Parametrizations",
    "NodeData",
    "ElementData",
    "ElementNodeData",
    "InterpolationScheme",
    "Comments",
];

/// The sections read here or by mshio; mshio skips any other to its end
/// line, whatever lines it holds, and so does the scan.
const READ: [&str; 5] = [
    "MeshFormat",
    "PhysicalNames",
    "Entities",
    "Nodes",
    "Elements",
];

/// `Name` if the (trimmed) line is `$Name`.
fn section_name(line: &[u8]) -> Option<&str> {
    let name = std::str::from_utf8(line.strip_prefix(b"$")?).ok()?;
    (!name.is_empty() && name.bytes().all(|c| c.is_ascii_alphabetic())).then_some(name)
}

/// The offset just after the line `$name` (the first one from `from`).
fn section_body(bytes: &[u8], from: usize, name: &str) -> Option<usize> {
    let tag = format!("${name}");
    let mut at = from;
    while let Some(k) = find(bytes.get(at..)?, tag.as_bytes()) {
        let p = at + k;
        let line_start = p == 0 || bytes[p - 1] == b'\n';
        let rest = &bytes[p + tag.len()..];
        let eol = if rest.starts_with(b"\n") {
            Some(1)
        } else if rest.starts_with(b"\r\n") {
            Some(2)
        } else {
            None
        };
        if let (true, Some(n)) = (line_start, eol) {
            return Some(p + tag.len() + n);
        }
        at = p + 1;
    }
    None
}

/// What `$MeshFormat` says, as far as the checks around mshio need it.
pub(super) struct Format {
    pub(super) binary: bool,
    /// Bytes of a binary `size_t`.
    size_t: usize,
    little_endian: bool,
    /// The format line ends in CRLF, a sign that a binary file went through
    /// a text conversion (gmsh writes binary files with bare LF).
    crlf: bool,
}

/// The header line, checked here because mshio panics on some malformed
/// ones (a data size it has no parser for, one that overflows) and calls
/// MSH 4.0 only "unsupported".
pub(super) fn v4_format(bytes: &[u8], start: usize, path: &Path) -> Result<Format> {
    let line = line_of(bytes, start) + 1;
    let bad = |m: String| section_error(path, "$MeshFormat", Some(MeshPlace::Line(line)), m);
    let rest = &bytes[start + "$MeshFormat".len()..];
    let rest = rest
        .strip_prefix(b"\n")
        .or_else(|| rest.strip_prefix(b"\r\n"))
        .ok_or_else(|| bad("expected a line break after $MeshFormat".into()))?;
    let eol = rest
        .iter()
        .position(|&c| c == b'\n')
        .ok_or_else(|| bad("the file ends in the format line: is it truncated?".into()))?;
    let text = &rest[..eol];
    let crlf = text.ends_with(b"\r");
    let text = text.strip_suffix(b"\r").unwrap_or(text);
    let fields: Vec<&[u8]> = text.split(|&c| c == b' ').collect();
    if fields.len() != 3 || fields.iter().any(|f| f.is_empty()) {
        return Err(bad(format!(
            "expected: version file-type data-size, one space apart (gmsh writes \"4.1 0 8\"), found {:?}",
            shown(text)
        )));
    }
    let version = String::from_utf8_lossy(fields[0]);
    match version.parse::<f64>() {
        Ok(v) if v == 4.1 => {}
        Ok(v) if v == 4.0 => {
            return Err(bad(
                "MSH 4.0 is not read: save as 4.1 or 2.2 (gmsh: Mesh.MshFileVersion = 4.1)".into(),
            ))
        }
        _ => {
            return Err(bad(format!(
                "MSH version {version} is not read: save as 4.1 or 2.2 (gmsh: Mesh.MshFileVersion = 4.1)"
            )))
        }
    }
    let binary = match fields[1] {
        b"0" => false,
        b"1" => true,
        f => {
            return Err(bad(format!(
                "file type {:?}: expected 0 (text) or 1 (binary)",
                shown(f)
            )))
        }
    };
    let size_t = std::str::from_utf8(fields[2])
        .ok()
        .filter(|f| f.bytes().all(|c| c.is_ascii_digit()))
        .and_then(|f| f.parse::<usize>().ok())
        .ok_or_else(|| {
            bad(format!(
                "data size {:?}: expected the bytes of a size_t, 8",
                shown(fields[2])
            ))
        })?;
    if binary && size_t != 4 && size_t != 8 {
        return Err(bad(format!(
            "data size {size_t}: a binary file's size_t must be 4 or 8 bytes (gmsh writes 8)"
        )));
    }
    let mut little_endian = true;
    if binary {
        // A file sent through a text transfer or a line-ending conversion
        // loses this check value first.
        let one = rest
            .get(eol + 1..eol + 5)
            .and_then(|b| <[u8; 4]>::try_from(b).ok());
        match one {
            Some(b) if i32::from_le_bytes(b) == 1 => {}
            Some(b) if i32::from_be_bytes(b) == 1 => little_endian = false,
            _ => {
                return Err(bad("a binary file, but the integer 1 that must follow this line is not there: the file is damaged (was it converted as text?)".into()))
            }
        }
    }
    if find(rest, b"$EndMeshFormat").is_none() {
        return Err(bad("no $EndMeshFormat after the format line".into()));
    }
    Ok(Format {
        binary,
        size_t,
        little_endian,
        crlf,
    })
}

/// A text file's sections: every `$Name` line closed by its `$EndName`
/// before the next section starts, and one each of the three sections
/// mshio reads. On a truncated file or a lost end line mshio names only
/// the number it failed to read, often in another section.
pub(super) fn scan_sections(bytes: &[u8], start: usize, path: &Path) -> Result<()> {
    let first = line_of(bytes, start);
    let mut open: Option<(&str, usize)> = None;
    let mut seen: Vec<(&str, usize)> = Vec::new();
    let mut last = first;
    let mut previous = "$MeshFormat".to_string();
    for (k, raw) in bytes[start..].split(|&c| c == b'\n').enumerate() {
        let n = first + k;
        let line = raw.trim_ascii();
        if line.is_empty() {
            continue;
        }
        last = n;
        let name = section_name(line);
        match (open, name) {
            (None, None) => {
                return Err(section_error(
                    path,
                    &format!("after ${previous}"),
                    Some(MeshPlace::Line(n)),
                    format!(
                        "expected a section's first line ($Nodes, $Elements, …) or the end of the file, found {:?}",
                        shown(line)
                    ),
                ))
            }
            (None, Some(name)) => {
                if let Some(opened) = name.strip_prefix("End") {
                    return Err(section_error(
                        path,
                        &format!("${opened}"),
                        Some(MeshPlace::Line(n)),
                        format!("${name} with no ${opened} before it"),
                    ));
                }
                if ["Entities", "Nodes", "Elements"].contains(&name) {
                    if let Some((_, a)) = seen.iter().find(|(s, _)| *s == name) {
                        return Err(section_error(
                            path,
                            &format!("${name}"),
                            Some(MeshPlace::Line(n)),
                            format!("a second ${name} section (the first starts at line {a}): a file with one is read"),
                        ));
                    }
                    seen.push((name, n));
                }
                open = Some((name, n));
            }
            (Some((opened, a)), Some(name)) => {
                if name.strip_prefix("End") == Some(opened) {
                    previous = name.to_string();
                    open = None;
                } else if READ.contains(&opened)
                    && (name.starts_with("End") || SECTIONS.contains(&name))
                {
                    return Err(section_error(
                        path,
                        &format!("${opened}"),
                        Some(MeshPlace::Line(n)),
                        format!("${opened} (from line {a}) has no $End{opened}: this line is ${name}"),
                    ));
                }
            }
            (Some(_), None) => {}
        }
    }
    match open {
        Some((opened, a)) => Err(section_error(
            path,
            &format!("${opened}"),
            Some(MeshPlace::Line(last)),
            format!("the file ends inside ${opened} (from line {a}), with no $End{opened}: is it truncated?"),
        )),
        None => Ok(()),
    }
}

/// mshio computes a section's count minus one, which overflows (a panic in
/// a build with overflow checks) when `$Nodes` or `$Elements` announces
/// none; such a file has no mesh anyway.
pub(super) fn check_counts(bytes: &[u8], format: &Format, path: &Path) -> Result<()> {
    for (name, what) in [("Nodes", "nodes"), ("Elements", "elements")] {
        let Some(body) = section_body(bytes, 0, name) else {
            continue;
        };
        let count = if format.binary {
            let z = format.size_t;
            bytes.get(body + z..body + 2 * z).map(|b| {
                let mut v = [0u8; 8];
                if format.little_endian {
                    v[..z].copy_from_slice(b);
                    u64::from_le_bytes(v)
                } else {
                    v[8 - z..].copy_from_slice(b);
                    u64::from_be_bytes(v)
                }
            })
        } else {
            let line = bytes[body..].split(|&c| c == b'\n').next().unwrap_or(b"");
            String::from_utf8_lossy(line)
                .split_whitespace()
                .nth(1)
                .and_then(|v| v.parse::<u64>().ok())
        };
        if count == Some(0) {
            let at = if format.binary {
                MeshPlace::Byte(body)
            } else {
                MeshPlace::Line(line_of(bytes, body))
            };
            return Err(section_error(
                path,
                &format!("${name}"),
                Some(at),
                format!("the section announces no {what}: is the mesh empty (was it generated, gmsh -3)?"),
            ));
        }
    }
    Ok(())
}

/// The node tags of every block of an MSH 4.1 `$Nodes` section, in file
/// order, read from the file itself; `None` if the section cannot be
/// walked (mshio's own errors then speak).
///
/// DESIGN: mshio drops a block's tags whenever the file's tags as a whole
/// are dense (max − min = count − 1), as if they then ran in file order.
/// gmsh does not promise that: with `Mesh.SaveAll = 1` and physical groups
/// on surfaces only, the volume's nodes came before the surfaces' in tag
/// but not in file order, every node was misplaced, and the mesh was
/// refused as "element 621 is inverted" (the user trial of 2026-12-20; a
/// less lucky file would have run on scrambled nodes).
pub(super) fn node_tags_v4(bytes: &[u8], format: &Format) -> Option<Vec<Vec<u64>>> {
    let body = section_body(bytes, 0, "Nodes")?;
    if format.binary {
        let z = format.size_t;
        let uint = |at: &mut usize, width: usize| -> Option<u64> {
            let b = bytes.get(*at..*at + width)?;
            *at += width;
            let mut v = [0u8; 8];
            Some(if format.little_endian {
                v[..width].copy_from_slice(b);
                u64::from_le_bytes(v)
            } else {
                v[8 - width..].copy_from_slice(b);
                u64::from_be_bytes(v)
            })
        };
        let mut at = body;
        let blocks = uint(&mut at, z)?;
        at += 3 * z; // nodes, min and max tag
        let mut out = Vec::with_capacity(blocks as usize);
        for _ in 0..blocks {
            at += 8; // entity dimension and tag (ints)
            if uint(&mut at, 4)? != 0 {
                return None; // parametric nodes: refused elsewhere
            }
            let n = uint(&mut at, z)? as usize;
            let tags: Vec<u64> = (0..n).map(|_| uint(&mut at, z)).collect::<Option<_>>()?;
            at += 24 * n; // three doubles a node
            out.push(tags);
        }
        return Some(out);
    }
    let end = find(&bytes[body..], b"$EndNodes").map(|k| body + k)?;
    let text = std::str::from_utf8(&bytes[body..end]).ok()?;
    let mut words = text.split_ascii_whitespace();
    let int = |words: &mut std::str::SplitAsciiWhitespace| words.next()?.parse::<u64>().ok();
    let blocks = int(&mut words)?;
    for _ in 0..3 {
        int(&mut words)?;
    }
    let mut out = Vec::with_capacity(blocks as usize);
    for _ in 0..blocks {
        int(&mut words)?;
        int(&mut words)?;
        if int(&mut words)? != 0 {
            return None;
        }
        let n = int(&mut words)? as usize;
        let tags: Vec<u64> = (0..n).map(|_| int(&mut words)).collect::<Option<_>>()?;
        // the coordinates, three a node
        for _ in 0..3 * n {
            words.next()?;
        }
        out.push(tags);
    }
    Some(out)
}

/// mshio's contexts that name a block or an entry, as the message says them.
fn block_name(context: &str) -> Option<String> {
    for (prefix, name) in [
        ("node entity block (", "node block "),
        ("element entity block (", "element block "),
        ("element definition (", "element "),
        ("point entity (", "point "),
        ("curve entity (", "curve "),
        ("surface entity (", "surface "),
        ("volume entity (", "volume "),
    ] {
        if let Some(rest) = context.strip_prefix(prefix) {
            return Some(format!("{name}{}", rest.trim_end_matches(')')));
        }
    }
    None
}

/// mshio's error as a section, a place and what was expected there. The
/// backtrace's slices point into `bytes`, which gives the offset; its
/// contexts give the section and the block.
pub(super) fn explain(
    e: &mshio::MshParserError<&[u8]>,
    bytes: &[u8],
    format: &Format,
    path: &Path,
) -> (String, Error) {
    use mshio::error::MshParserErrorKind as Kind;
    let base = bytes.as_ptr() as usize;
    let offset = |s: &[u8]| {
        (s.as_ptr() as usize)
            .checked_sub(base)
            .filter(|&o| o <= bytes.len())
    };
    let contexts: Vec<&str> = e
        .backtrace
        .iter()
        .filter_map(|(_, k)| k.context())
        .collect();
    let mut off = e
        .backtrace
        .first()
        .and_then(|(s, _)| offset(s))
        .unwrap_or(bytes.len());
    if !format.binary {
        while off < bytes.len() && bytes[off].is_ascii_whitespace() {
            off += 1;
        }
    }
    let named = contexts.iter().rev().find_map(|c| match *c {
        "MSH file header section" | "MSH format header content" => Some("$MeshFormat"),
        "entity section" => Some("$Entities"),
        "node section" => Some("$Nodes"),
        "element section" => Some("$Elements"),
        _ => None,
    });
    // Without a context (a missing end line, an unknown section) the
    // section is the last one started before the error.
    let section = named.map(str::to_string).unwrap_or_else(|| {
        SECTIONS
            .iter()
            .filter_map(|name| {
                let mut best = None;
                let mut from = 0;
                while let Some(b) = section_body(&bytes[..off], from, name) {
                    best = Some(b);
                    from = b;
                }
                best.map(|b| (b, *name))
            })
            .max()
            .map(|(_, name)| format!("${name}"))
            .unwrap_or_else(|| "$MeshFormat".to_string())
    });
    // `$MeshFormat` and `$PhysicalNames` are text even in a binary file.
    let at = if format.binary && section != "$MeshFormat" && section != "$PhysicalNames" {
        MeshPlace::Byte(off)
    } else {
        MeshPlace::Line(line_of(bytes, off))
    };
    let token = {
        let rest = &bytes[off.min(bytes.len())..];
        let end = rest
            .iter()
            .position(|c| c.is_ascii_whitespace())
            .unwrap_or(rest.len());
        shown(&rest[..end])
    };
    let found = if format.binary {
        String::new()
    } else {
        format!(", found {token:?}")
    };
    let end_tag = format!("$End{}", section.trim_start_matches('$'));
    let blocks: Vec<String> = contexts
        .iter()
        .rev()
        .filter_map(|c| block_name(c))
        .collect();
    let within = if blocks.is_empty() {
        String::new()
    } else {
        format!(" (in {})", blocks.join(", "))
    };
    // The innermost context that says what was being read ("y coordinate").
    let reading = contexts
        .iter()
        .find(|c| {
            block_name(c).is_none()
                && !c.starts_with("value ")
                && !c.starts_with(char::is_uppercase)
                && !c.ends_with(" section")
                && !c.starts_with("MSH ")
        })
        .copied();
    // A binary file gives no line to end early on; the lost end line tells.
    let truncated =
        off >= bytes.len() || (format.binary && find(&bytes[off..], end_tag.as_bytes()).is_none());
    let kind = e.first_msh_error();
    let message = match &kind {
        Some(Kind::Unimplemented) if contexts.iter().any(|c| c.contains("parametric")) => format!(
            "parametric node coordinates{within} are not read: save the mesh with Mesh.SaveParametric = 0 (the default)"
        ),
        Some(Kind::Unimplemented) if contexts.iter().any(|c| c.starts_with("Multiple")) => {
            let which = contexts.iter().find(|c| c.starts_with("Multiple")).copied().unwrap_or("");
            let s = if which.contains("entity") {
                "$Entities"
            } else if which.contains("node") {
                "$Nodes"
            } else {
                "$Elements"
            };
            return (
                s.to_string(),
                section_error(path, s, None, format!("more than one {s} section: a file with one is read")),
            );
        }
        Some(Kind::Unimplemented) => {
            format!("an element type whose number of nodes is not known{within}")
        }
        Some(Kind::UnknownElement) => {
            let value = contexts
                .iter()
                .find_map(|c| c.strip_prefix("value "))
                .unwrap_or("?");
            format!("unknown element type {value}{within}: is a count or an element line before it wrong?")
        }
        _ if truncated => match reading {
            Some(r) => format!("the file ends inside {section} while reading the {r}{within}: is it truncated?"),
            None => format!("the file ends inside {section}{within}: is it truncated?"),
        },
        Some(Kind::InvalidSectionHeader) => {
            return (
                section.clone(),
                section_error(
                    path,
                    &format!("after {end_tag}"),
                    Some(at),
                    format!("expected a section's first line ($Nodes, $Elements, …) or the end of the file{found}"),
                ),
            );
        }
        None if contexts.is_empty() => format!(
            "expected {end_tag}, the end of the section, after the entries it announces{found}: is a count right, or does a line have a field too many?"
        ),
        Some(Kind::InvalidTag)
        | Some(Kind::InvalidParameter)
        | Some(Kind::ValueOutOfRange(_))
        | Some(Kind::TooManyEntities)
        | Some(Kind::InvalidFileHeader) => {
            // mshio's own sentence where it has one ("Node tag 0 is reserved…").
            let why = contexts
                .iter()
                .find(|c| c.contains(' ') && c.chars().next().is_some_and(char::is_uppercase))
                .map(|c| c.to_string())
                .unwrap_or_else(|| kind.as_ref().map(|k| k.to_string()).unwrap_or_default());
            match reading {
                Some(r) if !format.binary => format!("the {r} is {token:?}: {why}{within}"),
                Some(r) => format!("the {r}: {why}{within}"),
                None => format!("{why}{found}{within}"),
            }
        }
        _ => match reading {
            Some(r) => format!("expected the {r}, a number{found}{within}"),
            None => format!("cannot be read here{found}{within}"),
        },
    };
    let hint = if format.binary && format.crlf {
        " (its line ends are CRLF: was the file converted as text?)"
    } else {
        ""
    };
    (
        section.clone(),
        section_error(path, &section, Some(at), format!("{message}{hint}")),
    )
}

/// A text `$Nodes` or `$Elements` line by line, once mshio has failed in
/// it. mshio reads numbers across line breaks, so a line with a field too
/// many or too few shifts everything after it and the error comes blocks
/// later (an "unknown element type", a missing end line); the first line
/// that does not fit is what the user needs. `None`: nothing found here
/// (mshio's own account stands).
pub(super) fn check_lines(bytes: &[u8], start: usize, section: &str, path: &Path) -> Option<Error> {
    let name = match section {
        "$Nodes" => "Nodes",
        "$Elements" => "Elements",
        _ => return None,
    };
    let body = section_body(bytes, start, name)?;
    let first = line_of(bytes, body);
    let mut lines = bytes[body..]
        .split(|&c| c == b'\n')
        .enumerate()
        .map(|(k, l)| (first + k, l.trim_ascii()));
    let err = |n: usize, m: String| Some(section_error(path, section, Some(MeshPlace::Line(n)), m));
    let fields = |l: &[u8]| -> Vec<String> {
        String::from_utf8_lossy(l)
            .split_ascii_whitespace()
            .map(str::to_string)
            .collect()
    };
    let ints = |f: &[String]| -> Option<Vec<i64>> { f.iter().map(|v| v.parse().ok()).collect() };
    let end = format!("$End{name}");
    let (n, l) = lines.next()?;
    let Some(head) = ints(&fields(l)).filter(|h| h.len() == 4 && h[0] >= 0) else {
        return err(
            n,
            format!(
                "expected: blocks {} min-tag max-tag, four integers, found {:?}",
                name.to_lowercase(),
                shown(l)
            ),
        );
    };
    let blocks = head[0];
    for b in 1..=blocks {
        let (n, l) = lines.next()?;
        if l == end.as_bytes() {
            return err(n, format!("{end} after {} of the {blocks} blocks the section announces: is the count right?", b - 1));
        }
        let Some(h) = ints(&fields(l)).filter(|h| h.len() == 4 && h[3] >= 0) else {
            let what = if name == "Nodes" {
                "parametric nodes"
            } else {
                "element-type elements"
            };
            return err(n, format!("expected block {b} of {blocks}: dimension entity {what}, four integers, found {:?}", shown(l)));
        };
        let count = h[3];
        if name == "Nodes" {
            if h[2] != 0 {
                return None; // parametric: mshio's message says so
            }
            for j in 1..=count {
                let (n, l) = lines.next()?;
                let f = fields(l);
                if f.len() != 1 || f[0].parse::<u64>().is_err() {
                    return err(n, format!("node block {b} of {blocks}: expected the tag of node {j} of {count}, found {:?}", shown(l)));
                }
            }
            for j in 1..=count {
                let (n, l) = lines.next()?;
                let f = fields(l);
                if f.len() != 3 || f.iter().any(|v| v.parse::<f64>().is_err()) {
                    return err(n, format!("node block {b} of {blocks}: expected the x y z of node {j} of {count}, three numbers, found {:?}", shown(l)));
                }
            }
        } else {
            let t = h[2];
            let k = nodes_of_type(t)?;
            for j in 1..=count {
                let (n, l) = lines.next()?;
                let f = fields(l);
                if f.len() != 1 + k || f.iter().any(|v| v.parse::<u64>().is_err()) {
                    return err(n, format!(
                        "element block {b} of {blocks} ({}s, gmsh type {t}): expected element {j} of {count} as a tag and {k} node tags, {} integers, found {} fields {:?}",
                        element_name(t), 1 + k, f.len(), shown(l)
                    ));
                }
            }
        }
    }
    let (n, l) = lines.next()?;
    if l != end.as_bytes() {
        return err(n, format!("expected {end} after the {blocks} blocks the section announces, found {:?}: is a count right?", shown(l)));
    }
    None
}
