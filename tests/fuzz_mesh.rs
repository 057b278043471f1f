//! The gmsh readers cannot panic (issue 8, item 1): every malformed input
//! is an error that names the file. A seeded mutator derives 4,000 inputs
//! from the shipped coarse cylinder in both MSH 4.1 (as shipped) and MSH 2.2
//! (written here from the parsed mesh), plus the cases the issue found by
//! hand. Any panic fails the test; so would a hang, since every loop in the
//! readers is bounded by the input.

mod common;
use biphasic::mesh::{parse, Mesh};
use common::Rng;
use std::fmt::Write as _;
use std::path::Path;

const COARSE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/meshes/cylinder_coarse.msh");

/// The mesh as MSH 2.2 ASCII (10-node tets and 6-node triangles in gmsh's
/// node order, physical tags and names).
fn msh22(m: &Mesh) -> String {
    let mut s = String::from("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n");
    let _ = writeln!(s, "{}", m.groups.len());
    for g in &m.groups {
        let _ = writeln!(s, "{} {} \"{}\"", g.dim, g.tag, g.name);
    }
    s.push_str("$EndPhysicalNames\n$Nodes\n");
    let _ = writeln!(s, "{}", m.nodes.len());
    for (i, x) in m.nodes.iter().enumerate() {
        let _ = writeln!(s, "{} {:e} {:e} {:e}", i + 1, x.x, x.y, x.z);
    }
    s.push_str("$EndNodes\n$Elements\n");
    let _ = writeln!(s, "{}", m.tets.len() + m.faces.len());
    let mut id = 1;
    for f in &m.faces {
        let tag = m.groups[f.group].tag;
        let nodes: Vec<String> = f.nodes.iter().map(|n| (n + 1).to_string()).collect();
        let _ = writeln!(s, "{id} 9 2 {tag} {tag} {}", nodes.join(" "));
        id += 1;
    }
    for (t, &g) in m.tets.iter().zip(&m.tet_group) {
        let tag = m.groups[g].tag;
        let nodes: Vec<String> = t.iter().map(|n| (n + 1).to_string()).collect();
        let _ = writeln!(s, "{id} 11 2 {tag} {tag} {}", nodes.join(" "));
        id += 1;
    }
    s.push_str("$EndElements\n");
    s
}

const TOKENS: [&str; 12] = [
    "",
    "-1",
    "0",
    "1",
    "3",
    "11",
    "1e300",
    "nan",
    "inf",
    "18446744073709551615",
    "x",
    "$EndNodes",
];

/// One random edit of `text`: drop, repeat or swap lines, replace a token,
/// truncate, or insert a junk line.
fn mutate(text: &str, rng: &mut Rng) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let n = lines.len();
    let i = rng.below(n);
    match rng.below(6) {
        0 => {
            lines.remove(i);
        }
        1 => {
            let l = lines[i].clone();
            lines.insert(i, l);
        }
        2 => lines.swap(i, rng.below(n)),
        3 => {
            let mut words: Vec<String> = lines[i].split(' ').map(str::to_string).collect();
            let w = rng.below(words.len());
            words[w] = TOKENS[rng.below(TOKENS.len())].to_string();
            lines[i] = words.join(" ");
        }
        4 => {
            let cut = rng.below(text.len());
            let mut t = text.as_bytes()[..cut].to_vec();
            t.retain(|_| true);
            return String::from_utf8_lossy(&t).into_owned();
        }
        _ => lines.insert(i, TOKENS[rng.below(TOKENS.len())].to_string()),
    }
    lines.join("\n") + "\n"
}

fn no_panic(name: &str, text: &str) -> Result<(), String> {
    let path = Path::new(name);
    match std::panic::catch_unwind(|| parse(text.as_bytes(), path)) {
        Err(_) => Err("panicked".into()),
        Ok(Err(e)) if !e.to_string().contains(name) => {
            Err(format!("error without the file name: {e}"))
        }
        Ok(_) => Ok(()),
    }
}

#[test]
fn msh22_round_trip_is_the_same_mesh() {
    let m = biphasic::mesh::read(Path::new(COARSE)).unwrap();
    let back = parse(msh22(&m).as_bytes(), Path::new("coarse.msh")).unwrap();
    assert_eq!(back.tets, m.tets);
    assert_eq!(back.nodes, m.nodes);
    assert_eq!(back.faces.len(), m.faces.len());
}

#[test]
fn mutated_meshes_never_panic() {
    let v41 = std::fs::read_to_string(COARSE).unwrap();
    let v22 = msh22(&biphasic::mesh::read(Path::new(COARSE)).unwrap());
    let mut failures = Vec::new();
    for (name, text) in [("v41.msh", &v41), ("v22.msh", &v22)] {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        for k in 0..2000 {
            // One to three edits at once.
            let mut m = text.clone();
            for _ in 0..=rng.below(3) {
                m = mutate(&m, &mut rng);
            }
            if let Err(why) = no_panic(name, &m) {
                failures.push(format!("{name} mutation {k}: {why}"));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} failures, first: {:?}",
        failures.len(),
        &failures[..failures.len().min(5)]
    );
}

/// The hand-found cases, each an error naming what is wrong.
#[test]
fn malformed_msh22_lines_are_errors() {
    let base = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n5\n10 0 0 0\n20 1 0 0\n30 0 1 0\n40 0 0 1\n50 1 1 1\n$EndNodes\n$Elements\n2\n1 4 2 9 1 10 20 30 40\n2 4 2 9 1 20 30 40 50\n$EndElements\n";
    let error = |text: &str| match parse(text.as_bytes(), Path::new("m.msh")) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    };
    assert!(parse(base.as_bytes(), Path::new("m.msh")).is_ok());
    let cases = [
        (
            "1 4 2 9 1 10 20 30 40\n",
            "1 4 2\n",
            "2 tags announced, the line has 0",
        ),
        (
            "1 4 2 9 1 10 20 30 40\n",
            "1 4\n",
            "expected: id type ntags",
        ),
        (
            "1 4 2 9 1 10 20 30 40\n",
            "1 4 50 9 1\n",
            "50 tags announced",
        ),
        (
            "1 4 2 9 1 10 20 30 40\n",
            "1 11 2 9 1 10 20 30 40 50\n",
            "has 10 nodes, the line gives 5",
        ),
        (
            "2 4 2 9 1 20 30 40 50\n",
            "2 4 2 9 1 20 30 40 50\n3 9 2 7 7 10 20 30 40\n",
            "is its count right",
        ),
        ("$Elements\n2\n", "$Elements\n1\n", "is its count right"),
        ("$Nodes\n5\n", "$Nodes\n4\n", "is its count right"),
        (
            "$Nodes\n5\n10 0 0 0\n20 1 0 0\n",
            "$Nodes\n5\n10 0 0 0\n10 1 0 0\n",
            "node tag 10 appears twice",
        ),
        (
            "30 0 1 0\n",
            "30 0 nan 0\n",
            "node 30 has a coordinate that is not a finite number (y = NaN)",
        ),
    ];
    for (from, to, words) in cases {
        let text = base.replacen(from, to, 1);
        assert_ne!(text, base, "{from:?} not in the base mesh");
        let e = error(&text);
        assert!(e.contains("m.msh") && e.contains(words), "{to:?}: {e}");
    }
    // A 6-node triangle line with 4 nodes.
    let tri = base.replace("$Elements\n2\n", "$Elements\n3\n3 9 2 7 7 10 20 30 40\n");
    assert!(
        error(&tri).contains("has 6 nodes, the line gives 4"),
        "{}",
        error(&tri)
    );
    // Linear tets with quadratic triangles.
    let mixed = base.replace(
        "$Elements\n2\n",
        "$Elements\n3\n3 9 2 7 7 10 20 30 40 50 20\n",
    );
    assert!(
        error(&mixed).contains("4-node tetrahedra with 6-node boundary triangles"),
        "{}",
        error(&mixed)
    );
}

#[test]
fn nan_coordinate_in_msh41_is_an_error() {
    let v41 = std::fs::read_to_string(COARSE).unwrap();
    // The first node line after the first node block header of $Nodes.
    let start = v41.find("$Nodes\n").unwrap();
    let body: Vec<&str> = v41[start..].lines().collect();
    // $Nodes, summary, block header, tags…, coordinates…: find a line of
    // three numbers and break its second.
    let line = body
        .iter()
        .skip(3)
        .find(|l| l.split_whitespace().count() == 3 && l.contains('.'))
        .unwrap();
    let mut words: Vec<&str> = line.split_whitespace().collect();
    words[1] = "nan";
    let text = format!(
        "{}{}",
        &v41[..start],
        v41[start..].replacen(line, &words.join(" "), 1)
    );
    let e = parse(text.as_bytes(), Path::new("c.msh"))
        .err()
        .expect("accepted a NaN");
    assert!(e.to_string().contains("not a finite number"), "{e}");
}

#[test]
fn mutated_binary_msh41_never_panics() {
    // The medium cylinder is shipped as binary MSH 4.1: flip, drop or
    // insert bytes anywhere in it.
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/meshes/cylinder_medium.msh");
    let bytes = std::fs::read(path).unwrap();
    assert!(parse(&bytes, Path::new("medium.msh")).is_ok());
    let mut rng = Rng(0xB1A5_0000_0000_0001);
    let mut failures = Vec::new();
    for k in 0..1000 {
        let mut m = bytes.clone();
        for _ in 0..=rng.below(4) {
            let i = rng.below(m.len());
            match rng.below(3) {
                0 => m[i] = rng.next() as u8,
                1 => {
                    m.remove(i);
                }
                _ => m.insert(i, rng.next() as u8),
            }
        }
        let outcome = std::panic::catch_unwind(|| parse(&m, Path::new("medium.msh")));
        match outcome {
            Err(_) => failures.push(format!("mutation {k}: panicked")),
            Ok(Err(e)) if !e.to_string().contains("medium.msh") => {
                failures.push(format!("mutation {k}: {e}"))
            }
            _ => {}
        }
    }
    assert!(
        failures.is_empty(),
        "{} failures, first: {:?}",
        failures.len(),
        &failures[..failures.len().min(5)]
    );
}
