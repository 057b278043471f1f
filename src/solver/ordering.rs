//! A fill-reducing ordering for the sparse LDLᵀ: geometric nested dissection.
//!
//! DESIGN: faer orders a symmetric matrix by approximate minimum degree,
//! which on 3D P2/P1 meshes leaves far more fill than nested dissection
//! (George 1973): cut the unknowns in two by a plane, number the two halves
//! first and the unknowns on the cut last, and recurse. Every unknown here
//! sits at a mesh point, so the cut is a coordinate plane and no graph
//! partitioner (METIS, a C library) is needed: of planes normal to the three
//! axes near the median, the one with the smallest separator is taken. The
//! separator is a vertex cover of the couplings the plane cuts, built by
//! König's construction from a matching of the two sides' boundaries, so
//! it is near the smallest possible and the two halves left are not
//! coupled: their factors fill nothing across. Measured on the graded
//! cylinders (factor values stored): 29k unknowns 13.4M against AMD's
//! 19.2M, 93k 85M against 143M; one side's boundary as the separator
//! gave 15.4M at 29k.
//! Rows much denser than the rest (a platen's shared unknown couples its
//! whole face) are numbered after everything, as minimum degree would.
//! `solver::sparse` keeps whichever of this and AMD gives the smaller
//! factor, so the ordering can only help.

/// Subsets this small are numbered as they are (sorted along their longest
/// axis): their factor block is nearly dense whatever the order.
const LEAF: usize = 32;

/// Where the cutting planes are tried along the best axis, as fractions
/// of the subset's unknowns below them. Measured on the graded cylinders
/// (factor nonzeros against the median alone): 3–5% fewer with these
/// five; a wider sweep gains nothing more.
const CUT_FRACTIONS: [f64; 5] = [0.4, 0.45, 0.5, 0.55, 0.6];

const NONE: usize = usize::MAX;

/// Right vertices an augmenting-path search may visit from one root.
const SEARCH_BUDGET: usize = 256;

/// The nested-dissection order of the symmetric pattern `(col_ptr,
/// row_idx)` (CSC, both triangles) of `points.len()` unknowns at `points`:
/// `order[k]` is the unknown numbered `k`.
pub fn nested_dissection(col_ptr: &[usize], row_idx: &[usize], points: &[[f64; 3]]) -> Vec<usize> {
    let n = points.len();
    assert_eq!(col_ptr.len(), n + 1, "pattern and points disagree");
    let degree = |j: usize| col_ptr[j + 1] - col_ptr[j];
    let mut degrees: Vec<usize> = (0..n).map(degree).collect();
    let median = if n == 0 {
        0
    } else {
        *degrees.select_nth_unstable(n / 2).1
    };
    let dense = |j: usize| degree(j) > 200.max(10 * median);
    let (last, rest): (Vec<usize>, Vec<usize>) = (0..n).partition(|&j| dense(j));
    // How far along each axis an unknown's couplings reach (dense rows
    // left out): only unknowns that close to a cutting plane can touch
    // the other side, and only they are searched.
    let reach: Vec<[f64; 3]> = (0..n)
        .map(|j| {
            let mut r = [0.0f64; 3];
            for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
                if !dense(i) {
                    for (a, r) in r.iter_mut().enumerate() {
                        *r = r.max((points[i][a] - points[j][a]).abs());
                    }
                }
            }
            r
        })
        .collect();
    let mut state = Dissection {
        col_ptr,
        row_idx,
        points,
        reach,
        tag: vec![0; n],
        mate: vec![NONE; n],
        seen: vec![0; n],
        visit: 0,
        order: Vec::with_capacity(n),
    };
    state.dissect(rest);
    state.order.extend(last);
    debug_assert_eq!(state.order.len(), n);
    state.order
}

struct Dissection<'a> {
    col_ptr: &'a [usize],
    row_idx: &'a [usize],
    points: &'a [[f64; 3]],
    reach: Vec<[f64; 3]>,
    /// 1 or 2: the side of an unknown of the subset being cut; 0 otherwise
    tag: Vec<u8>,
    /// the matching and search marks of [`Dissection::cover`]
    mate: Vec<usize>,
    seen: Vec<usize>,
    visit: usize,
    order: Vec<usize>,
}

/// A cut of a subset: the two sides without the separator, and the separator.
struct Cut {
    left: Vec<usize>,
    right: Vec<usize>,
    separator: Vec<usize>,
}

impl Dissection<'_> {
    fn dissect(&mut self, set: Vec<usize>) {
        if set.len() <= LEAF {
            self.leaf(set);
            return;
        }
        // The separator's size, inflated by the imbalance of what is left:
        // an uneven cut leaves a big half to pay for later.
        let n = set.len() as f64;
        let score = |c: &Cut| {
            let smaller = c.left.len().min(c.right.len()) as f64 / n;
            c.separator.len() as f64 * 0.5 / smaller.max(1e-3)
        };
        // The median cut along each axis, then other fractions along the
        // best axis.
        let mut best: Option<(usize, Cut)> = None;
        let consider = |axis: usize, c: Option<Cut>, best: &mut Option<(usize, Cut)>| {
            if let Some(c) = c {
                if best.as_ref().map_or(true, |(_, b)| score(&c) < score(b)) {
                    *best = Some((axis, c));
                }
            }
        };
        for axis in 0..3 {
            let c = self.cut(&set, axis, 0.5);
            consider(axis, c, &mut best);
        }
        if let Some(axis) = best.as_ref().map(|(a, _)| *a) {
            for &fraction in CUT_FRACTIONS.iter().filter(|&&f| f != 0.5) {
                let c = self.cut(&set, axis, fraction);
                consider(axis, c, &mut best);
            }
        }
        let best = best.map(|(_, c)| c);
        match best {
            // A cut that separates nothing (a clique) cannot help.
            Some(cut) if cut.separator.len() < set.len() / 2 => {
                self.dissect(cut.left);
                self.dissect(cut.right);
                self.order.extend(cut.separator);
            }
            _ => self.leaf(set),
        }
    }

    fn leaf(&mut self, mut set: Vec<usize>) {
        let axis = longest_axis(self.points, &set);
        set.sort_by(|&a, &b| self.points[a][axis].total_cmp(&self.points[b][axis]));
        self.order.extend(set);
    }

    /// The cut of `set` by the plane normal to `axis` with `fraction` of
    /// its unknowns below, or `None` when they all lie on one side of it.
    fn cut(&mut self, set: &[usize], axis: usize, fraction: f64) -> Option<Cut> {
        let mut x: Vec<f64> = set.iter().map(|&j| self.points[j][axis]).collect();
        let mid = ((x.len() as f64 * fraction) as usize).min(x.len() - 1);
        let median = *x.select_nth_unstable_by(mid, f64::total_cmp).1;
        // Unknowns of one node share a point: a side is `< median` or `≥`,
        // and if that value is the smallest, `≤` and `>`.
        let below = set.iter().any(|&j| self.points[j][axis] < median);
        let left_of = |p: f64| if below { p < median } else { p <= median };
        let (left, right): (Vec<usize>, Vec<usize>) =
            set.iter().partition(|&&j| left_of(self.points[j][axis]));
        if left.is_empty() || right.is_empty() {
            return None;
        }
        for &j in &left {
            self.tag[j] = 1;
        }
        for &j in &right {
            self.tag[j] = 2;
        }
        let near: Vec<usize> = left
            .iter()
            .copied()
            .filter(|&j| self.points[j][axis] + self.reach[j][axis] >= median)
            .collect();
        let separator = self.cover(&near);
        for &j in &separator {
            self.tag[j] = 3;
        }
        let keep = |tag: &[u8], side: &[usize]| -> Vec<usize> {
            side.iter().copied().filter(|&j| tag[j] != 3).collect()
        };
        let cut = Cut {
            left: keep(&self.tag, &left),
            right: keep(&self.tag, &right),
            separator,
        };
        for &j in set {
            self.tag[j] = 0;
        }
        Some(cut)
    }

    /// A vertex cover of the edges between the sides tagged 1 and 2, all of
    /// whose left ends are in `left`: nearly the smallest separator this cut
    /// allows (König's theorem, from a matching by augmenting paths).
    fn cover(&mut self, left: &[usize]) -> Vec<usize> {
        let (col_ptr, row_idx) = (self.col_ptr, self.row_idx);
        let tag = &self.tag;
        let right_of = |j: usize| {
            row_idx[col_ptr[j]..col_ptr[j + 1]]
                .iter()
                .copied()
                .filter(move |&i| tag[i] == 2)
        };
        let boundary: Vec<usize> = left
            .iter()
            .copied()
            .filter(|&j| right_of(j).next().is_some())
            .collect();
        // `mate[v]`: the vertex matched to v (either side), NONE if free;
        // `seen[v] == visit`: v was met in the current search.
        let (mate, seen) = (&mut self.mate, &mut self.seen);
        let mut frames: Vec<(usize, usize)> = Vec::new(); // (left vertex, next edge)
                                                          // A greedy matching first, then augmenting paths of bounded search:
                                                          // the exhaustive search was quadratic on P2 cliques (1–2 s at 10⁴
                                                          // unknowns), and König's construction below gives a vertex cover
                                                          // from any matching (a smaller one the closer it is to maximum).
        for &l in &boundary {
            if let Some(r) = right_of(l).find(|&r| mate[r] == NONE) {
                mate[l] = r;
                mate[r] = l;
            }
        }
        let unmatched: Vec<usize> = boundary
            .iter()
            .copied()
            .filter(|&l| mate[l] == NONE)
            .collect();
        for root in unmatched {
            self.visit += 1;
            let visit = self.visit;
            let mut budget = SEARCH_BUDGET;
            frames.clear();
            frames.push((root, col_ptr[root]));
            // Depth first along alternating paths: left → free or matched
            // right → its mate on the left.
            while let Some(&mut (l, ref mut edge)) = frames.last_mut() {
                let next = row_idx[*edge..col_ptr[l + 1]]
                    .iter()
                    .position(|&r| tag[r] == 2 && seen[r] != visit);
                let Some(offset) = next else {
                    frames.pop();
                    continue;
                };
                let r = row_idx[*edge + offset];
                *edge += offset + 1;
                seen[r] = visit;
                budget -= 1;
                if budget == 0 {
                    break;
                }
                if mate[r] == NONE {
                    // Augment: each left vertex on the path takes the
                    // right vertex it reached.
                    let mut r = r;
                    while let Some((l, _)) = frames.pop() {
                        let previous = mate[l];
                        mate[l] = r;
                        mate[r] = l;
                        r = previous;
                    }
                    break;
                }
                frames.push((mate[r], col_ptr[mate[r]]));
            }
        }
        // König: Z is what alternating paths reach from the free left
        // vertices; the cover is (boundary \ Z) ∪ (right ∩ Z).
        self.visit += 1;
        let visit = self.visit;
        let mut queue: Vec<usize> = boundary
            .iter()
            .copied()
            .filter(|&j| mate[j] == NONE)
            .collect();
        for &j in &queue {
            seen[j] = visit;
        }
        let mut reached_right = Vec::new();
        while let Some(l) = queue.pop() {
            for r in right_of(l) {
                if mate[l] == r || seen[r] == visit {
                    continue;
                }
                seen[r] = visit;
                reached_right.push(r);
                let m = mate[r];
                if m != NONE && seen[m] != visit {
                    seen[m] = visit;
                    queue.push(m);
                }
            }
        }
        let mut cover: Vec<usize> = boundary
            .iter()
            .copied()
            .filter(|&j| seen[j] != visit)
            .collect();
        cover.extend(reached_right);
        for &l in &boundary {
            let r = mate[l];
            if r != NONE {
                mate[r] = NONE;
                mate[l] = NONE;
            }
        }
        cover
    }
}

fn longest_axis(points: &[[f64; 3]], set: &[usize]) -> usize {
    let extent = |axis: usize| {
        let (lo, hi) = set
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &j| {
                (lo.min(points[j][axis]), hi.max(points[j][axis]))
            });
        hi - lo
    };
    (0..3)
        .max_by(|&a, &b| extent(a).total_cmp(&extent(b)))
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::sparse::SparseMatrix;

    /// The cliques of Q1 hexahedra on an `m³`-node grid, with its points.
    fn grid(m: usize) -> (Vec<Vec<usize>>, Vec<[f64; 3]>) {
        let id = |i: usize, j: usize, k: usize| i + m * (j + m * k);
        let mut cliques = Vec::new();
        for k in 0..m - 1 {
            for j in 0..m - 1 {
                for i in 0..m - 1 {
                    let mut c = Vec::new();
                    for (a, b, d) in (0..8).map(|v| (v & 1, (v >> 1) & 1, v >> 2)) {
                        c.push(id(i + a, j + b, k + d));
                    }
                    cliques.push(c);
                }
            }
        }
        let points = (0..m * m * m)
            .map(|v| [(v % m) as f64, ((v / m) % m) as f64, (v / (m * m)) as f64])
            .collect();
        (cliques, points)
    }

    /// Nonzeros of the Cholesky factor of the pattern in `order`, by the
    /// elimination tree's row counts (a symbolic elimination, small n only).
    fn factor_nonzeros(a: &SparseMatrix, order: &[usize]) -> usize {
        let n = a.n;
        let mut position = vec![0; n];
        for (k, &j) in order.iter().enumerate() {
            position[j] = k;
        }
        // rows[k]: the pattern of column k of L below the diagonal
        let mut rows: Vec<std::collections::BTreeSet<usize>> = vec![Default::default(); n];
        for j in 0..n {
            for &i in &a.row_idx()[a.col_ptr()[j]..a.col_ptr()[j + 1]] {
                let (r, c) = (position[i], position[j]);
                if r > c {
                    rows[c].insert(r);
                }
            }
        }
        let mut total = 0;
        for k in 0..n {
            let below: Vec<usize> = rows[k].iter().copied().collect();
            total += below.len() + 1;
            if let Some(&parent) = below.first() {
                let rest = below[1..].to_vec();
                rows[parent].extend(rest);
            }
        }
        total
    }

    #[test]
    fn is_a_permutation_with_dense_rows_last() {
        let (mut cliques, mut points) = grid(9);
        // Add an unknown coupled to the four bottom layers, as a platen's is
        // to its face: 325 nonzeros against a median of 27.
        let n = points.len();
        cliques.push((0..4 * 81).chain([n]).collect());
        let a = SparseMatrix::from_cliques(n + 1, &cliques);
        points.push([0.0, 0.0, 0.0]);
        let order = nested_dissection(a.col_ptr(), a.row_idx(), &points);
        let mut seen = order.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..n + 1).collect::<Vec<_>>());
        assert_eq!(*order.last().unwrap(), n, "the dense row is numbered last");
    }

    #[test]
    fn fills_less_than_the_natural_order_on_a_grid() {
        // On a 20³ grid the natural (banded) order fills 3.2e6 (it grows
        // as m⁵), nested dissection 1.3e6 (as m⁴ log m): measured 0.41,
        // so 0.55 has room and fails if the cuts separate nothing (an
        // order that never cuts is the natural one, ratio 1).
        let (cliques, points) = grid(20);
        let a = SparseMatrix::from_cliques(points.len(), &cliques);
        let natural: Vec<usize> = (0..a.n).collect();
        let nd = nested_dissection(a.col_ptr(), a.row_idx(), &points);
        let (f_nat, f_nd) = (factor_nonzeros(&a, &natural), factor_nonzeros(&a, &nd));
        assert!(
            (f_nd as f64) < 0.55 * f_nat as f64,
            "nested dissection {f_nd} against natural {f_nat}"
        );
    }
}
