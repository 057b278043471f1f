//! The mesh split between the processes of an MPI run (issue 10, item 5).
//!
//! DESIGN: recursive coordinate bisection of the elements' centroids: the
//! element set is cut by a plane normal to its longest extent, at the
//! element count that gives each side its share of the parts, and each
//! side is cut again. It is deterministic (every process computes the same
//! partition from the same mesh, so no partition has to be sent), needs no
//! graph library, and on the meshes we ship (cylinders, columns, discs,
//! graded in one direction) it gives compact slabs whose interface is a
//! plane section. An MPI run partitions the elements' dual graph
//! ([`dual_graph`]) with PETSc's MatPartitioning instead (PT-Scotch,
//! `parallel::partition`), which cuts fewer couplings on irregular
//! geometry; this bisection is its fallback and the reference it is
//! measured against ([`interface_nodes`]). The rest of the code only sees
//! the part of each element. A node belongs to the lowest part among the
//! elements that hold it.

use super::Mesh;

/// The part (0..parts) of each element.
pub fn elements(mesh: &Mesh, parts: usize) -> Vec<u32> {
    let centroids: Vec<[f64; 3]> = mesh
        .tets
        .iter()
        .map(|t| {
            let mut c = [0.0; 3];
            for &v in &t[..4] {
                for (k, ck) in c.iter_mut().enumerate() {
                    *ck += 0.25 * mesh.nodes[v][k];
                }
            }
            c
        })
        .collect();
    let mut part = vec![0u32; mesh.tets.len()];
    let mut all: Vec<usize> = (0..mesh.tets.len()).collect();
    bisect(&centroids, &mut all, 0, parts.max(1), &mut part);
    part
}

/// Give `items` the parts `first .. first + parts`, by halving recursively.
fn bisect(c: &[[f64; 3]], items: &mut [usize], first: usize, parts: usize, part: &mut [u32]) {
    if parts <= 1 || items.len() <= 1 {
        for &e in items.iter() {
            part[e] = first as u32;
        }
        return;
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for &e in items.iter() {
        for k in 0..3 {
            lo[k] = lo[k].min(c[e][k]);
            hi[k] = hi[k].max(c[e][k]);
        }
    }
    let axis = (0..3)
        .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
        .expect("three axes");
    // The left side gets parts/2 of the parts and the same share of elements.
    let left_parts = parts / 2;
    let cut = items.len() * left_parts / parts;
    // Ties broken by element index, so the split is the same on every process.
    items.select_nth_unstable_by(cut, |&a, &b| {
        c[a][axis].total_cmp(&c[b][axis]).then(a.cmp(&b))
    });
    let (left, right) = items.split_at_mut(cut);
    bisect(c, left, first, left_parts, part);
    bisect(c, right, first + left_parts, parts - left_parts, part);
}

/// The elements' dual graph in CSR form, `(xadj, adjncy)`: element `e`'s
/// neighbours, the elements it shares a face with (three corners), are
/// `adjncy[xadj[e]..xadj[e + 1]]`, ascending. A graph partitioner cuts it
/// (`parallel::partition`); each cut edge is a face on a rank interface.
pub fn dual_graph(mesh: &Mesh) -> (Vec<usize>, Vec<usize>) {
    let ne = mesh.tets.len();
    // Every face as its sorted corners, with its element; equal faces end
    // up side by side once sorted.
    let mut faces: Vec<([usize; 3], usize)> = Vec::with_capacity(4 * ne);
    for (e, t) in mesh.tets.iter().enumerate() {
        for skip in 0..4 {
            let mut f = [0usize; 3];
            let mut k = 0;
            for (i, &v) in t[..4].iter().enumerate() {
                if i != skip {
                    f[k] = v;
                    k += 1;
                }
            }
            f.sort_unstable();
            faces.push((f, e));
        }
    }
    faces.sort_unstable();
    let mut pairs: Vec<(usize, usize)> = Vec::new();
    for w in faces.windows(2) {
        if w[0].0 == w[1].0 && w[0].1 != w[1].1 {
            pairs.push((w[0].1, w[1].1));
            pairs.push((w[1].1, w[0].1));
        }
    }
    pairs.sort_unstable();
    pairs.dedup();
    let mut xadj = vec![0usize; ne + 1];
    for &(a, _) in &pairs {
        xadj[a + 1] += 1;
    }
    for e in 0..ne {
        xadj[e + 1] += xadj[e];
    }
    let adjncy = pairs.into_iter().map(|(_, b)| b).collect();
    (xadj, adjncy)
}

/// The number of nodes held by elements of more than one part: the rows a
/// rank shares with another, and what a partition should keep small.
pub fn interface_nodes(mesh: &Mesh, element_part: &[u32]) -> usize {
    let mut first = vec![u32::MAX; mesh.nodes.len()];
    let mut shared = vec![false; mesh.nodes.len()];
    for (t, &p) in mesh.tets.iter().zip(element_part) {
        for &v in t {
            if first[v] == u32::MAX {
                first[v] = p;
            } else if first[v] != p {
                shared[v] = true;
            }
        }
    }
    shared.iter().filter(|&&s| s).count()
}

/// The part of each node: the lowest part among its elements.
pub fn node_owners(mesh: &Mesh, element_part: &[u32]) -> Vec<u32> {
    let mut owner = vec![u32::MAX; mesh.nodes.len()];
    for (t, &p) in mesh.tets.iter().zip(element_part) {
        for &v in t {
            owner[v] = owner[v].min(p);
        }
    }
    // A node in no element (none in a valid mesh) goes to part 0.
    owner
        .iter_mut()
        .filter(|o| **o == u32::MAX)
        .for_each(|o| *o = 0);
    owner
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    /// A column of `n` unit cubes along z, 6 tetrahedra each (P1 nodes
    /// repeated as the "P2" ones: the partition looks at corners only).
    fn column(n: usize) -> Mesh {
        let mut mesh = Mesh::default();
        for k in 0..=n {
            for (x, y) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
                mesh.nodes.push(Vector3::new(x, y, k as f64));
            }
        }
        for k in 0..n {
            let b = 4 * k;
            let (p, q) = (b, b + 4);
            for tet in [
                [p, p + 1, p + 2, q],
                [p, p + 2, p + 3, q],
                [p + 1, p + 2, q, q + 1],
                [p + 2, q, q + 1, q + 2],
                [p + 2, p + 3, q, q + 3],
                [p + 2, q, q + 2, q + 3],
            ] {
                let mut t = [0; 10];
                t[..4].copy_from_slice(&tet);
                for i in 4..10 {
                    t[i] = tet[0];
                }
                mesh.tets.push(t);
            }
        }
        mesh
    }

    #[test]
    fn parts_are_balanced_slabs() {
        let mesh = column(30);
        for parts in [1, 2, 3, 4] {
            let part = elements(&mesh, parts);
            let mut count = vec![0; parts];
            for &p in &part {
                count[p as usize] += 1;
            }
            // 180 elements: each part within one element of 180 / parts.
            for c in &count {
                assert!((*c as i64 - (180 / parts) as i64).abs() <= 1, "{count:?}");
            }
            // Slabs along z: ordered by centroid height (ties by index, as
            // the cut orders them), the parts never go back.
            let z = |e: usize| {
                mesh.tets[e][..4]
                    .iter()
                    .map(|&v| mesh.nodes[v].z)
                    .sum::<f64>()
            };
            let mut order: Vec<usize> = (0..part.len()).collect();
            order.sort_by(|&a, &b| z(a).total_cmp(&z(b)).then(a.cmp(&b)));
            for w in order.windows(2) {
                assert!(part[w[0]] <= part[w[1]], "parts interleave in z");
            }
        }
    }

    #[test]
    fn the_dual_graph_joins_elements_that_share_a_face() {
        let mesh = column(2);
        let (xadj, adjncy) = dual_graph(&mesh);
        assert_eq!(xadj.len(), 13);
        // Symmetric, no self loops, and every tet has 1..=4 face neighbours.
        for e in 0..12 {
            let n = &adjncy[xadj[e]..xadj[e + 1]];
            assert!((1..=4).contains(&n.len()), "element {e}: {n:?}");
            for &f in n {
                assert_ne!(f, e);
                assert!(adjncy[xadj[f]..xadj[f + 1]].contains(&e));
            }
        }
        // The two cubes meet in the square z = 1, two triangles: cubes'
        // elements are joined across it by exactly two edges.
        let across = (0..6)
            .flat_map(|e| adjncy[xadj[e]..xadj[e + 1]].iter())
            .filter(|&&f| f >= 6)
            .count();
        assert_eq!(across, 2);
    }

    #[test]
    fn interface_nodes_are_the_ones_two_parts_hold() {
        let mesh = column(4);
        let part = elements(&mesh, 2);
        // The plane z = 2: its four corners (the "P2" nodes repeat them).
        assert_eq!(interface_nodes(&mesh, &part), 4);
        assert_eq!(interface_nodes(&mesh, &vec![0; mesh.tets.len()]), 0);
    }

    #[test]
    fn a_node_belongs_to_the_lowest_part_that_holds_it() {
        let mesh = column(4);
        let part = elements(&mesh, 2);
        let owner = node_owners(&mesh, &part);
        // The interface plane z = 2 holds nodes 8..12, shared by both parts.
        for v in 8..12 {
            assert_eq!(owner[v], 0);
        }
        for v in 16..20 {
            assert_eq!(owner[v], 1);
        }
    }
}
