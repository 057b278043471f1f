//! Node placement on [0, L].

/// `nodes` points on [0, L], finest at the drained top: from the top cell
/// down, each cell is at most [`MAX_GROWTH`] times the one above it, until
/// the cells are `grading` times the top cell; below that they are uniform.
/// Too few cells for that growth give a plain geometric progression with
/// the bottom cell `grading` times the top one (`grading = 1`: uniform).
///
/// DESIGN: refining toward the drained top is what the boundary layer of
/// the consolidation front asks for. A plain progression over every cell
/// (the grid before) left the bottom cells coarsest, 88 µm of 2 mm with 161
/// nodes, where under strong Forchheimer flow f falls from 1 at the
/// impermeable bottom to 0.6 within one cell: ⟨f⟩(t) of Coles–Hartman at
/// k0R = 1e-13 was 5e-3 to 7e-3 off at 100 s, all from the bottom cells.
pub fn graded_nodes(length: f64, nodes: usize, grading: f64) -> Vec<f64> {
    let cells = nodes - 1;
    let growth = if cells > 1 {
        grading.powf(1.0 / (cells as f64 - 1.0)).max(MAX_GROWTH)
    } else {
        1.0
    };
    // Sizes from the top down, in units of the top cell.
    let mut sizes: Vec<f64> = Vec::with_capacity(cells);
    let mut s = 1.0f64;
    for _ in 0..cells {
        sizes.push(s.min(grading));
        s *= growth;
    }
    sizes.reverse();
    let total: f64 = sizes.iter().sum();
    let mut z = Vec::with_capacity(nodes);
    z.push(0.0);
    let mut acc = 0.0;
    for s in &sizes {
        acc += s / total * length;
        z.push(acc);
    }
    z[cells] = length; // exact end point
    z
}

/// How deep the drained top's boundary layer reaches, in top cells: going
/// down from the top cell, the depth at which the strain's gradient first
/// falls to half its value in the top cell (cell midpoints, linear
/// between them). `j(i)` is J at node `i` of `z`. Infinite when the top
/// cell has no gradient (at rest, or drained): then there is no layer.
///
/// DESIGN: this is the measure the 1D grid is refined by (see
/// `confined1d::run`). A gradient, not the strain's departure from the
/// top, because a load that changes again starts a new layer on top of
/// the old one: a jump at 50 s left the outflow 63% off at 50.001 s while
/// the departure's half-depth, the old layer's, was deep. Measured
/// against converged columns (4801 nodes, top cell 42 pm, rtol 1e-8), the
/// error of u_top and of the outflow at an output time follows it
/// whatever the law (see [`crate::confined1d::FRONT_CELLS_MIN`]). Under
/// strong Forchheimer flow the layer is far thinner than the
/// consolidation front, since f ≈ 0.01 at the top slows the flow there
/// (Coles–Hartman at k0R = 1e-15: u_top was 19% off at 1e-4 s on the
/// default 21 nm top cell).
pub fn front_cells(z: &[f64], j: impl Fn(usize) -> f64) -> f64 {
    let n = z.len() - 1;
    let top_cell = z[n] - z[n - 1];
    let gradient = |i: usize| ((j(i + 1) - j(i)) / (z[i + 1] - z[i])).abs();
    let depth = |i: usize| z[n] - 0.5 * (z[i] + z[i + 1]);
    let g_top = gradient(n - 1);
    // A change of J over the top cell within rounding of the state is no
    // layer: at k0R = 1e-3 the column drains as it is loaded, J varied by
    // 1e-13 across the top cells at J = 0.8 and the noise asked for a
    // refinement. A real layer changes J by a fair part of the top's
    // strain over its top cells.
    let noise = 1e-12f64.max(1e-7 * (j(n) - 1.0).abs());
    if !(g_top * top_cell > noise) {
        return f64::INFINITY;
    }
    let half = 0.5 * g_top;
    let mut above = g_top; // the gradient of cell i + 1
    for i in (0..n - 1).rev() {
        let g = gradient(i);
        if g <= half {
            let (d1, d0) = (depth(i + 1), depth(i));
            return (d1 + (d0 - d1) * (above - half) / (above - g)) / top_cell;
        }
        above = g;
    }
    // The gradient holds to the bottom: the layer is the column.
    z[n] / top_cell
}

/// Weights `w` with `Σ w_i y(x_i) ≈ y'(at)`, exact for polynomials of degree
/// below `x.len()`, on any distinct points: Fornberg's recursion (Math.
/// Comp. 51, 1988) for the first derivative.
pub fn derivative_weights(x: &[f64], at: f64) -> Vec<f64> {
    let m = x.len();
    // c[i] = (weight of the value, weight of the derivative) for point i
    let mut c = vec![[0.0f64; 2]; m];
    c[0][0] = 1.0;
    let mut c1 = 1.0;
    let mut c4 = x[0] - at;
    for i in 1..m {
        let mut c2 = 1.0;
        let c5 = c4;
        c4 = x[i] - at;
        for j in 0..i {
            let c3 = x[i] - x[j];
            c2 *= c3;
            if j == i - 1 {
                c[i][1] = c1 * (c[i - 1][0] - c5 * c[i - 1][1]) / c2;
                c[i][0] = -c1 * c5 * c[i - 1][0] / c2;
            }
            c[j][1] = (c4 * c[j][1] - c[j][0]) / c3;
            c[j][0] = c4 * c[j][0] / c3;
        }
        c1 = c2;
    }
    c.iter().map(|w| w[1]).collect()
}

/// The largest ratio of neighbouring cells of [`graded_nodes`] (when the
/// cells are enough). Chosen with `bench` at dense output times: 1.08 and
/// 1.1 did equally well; 1.15 left the consolidation front at 10 s on too
/// few cells (outflow 2% off).
pub const MAX_GROWTH: f64 = 1.1;

/// The top cell of [`graded_nodes`] as a fraction of the length.
pub fn top_cell_fraction(nodes: usize, grading: f64) -> f64 {
    let z = graded_nodes(1.0, nodes, grading);
    z[nodes - 1] - z[nodes - 2]
}

/// The default grading for `nodes` nodes: `grading` (the default for the
/// shipped 161 nodes), but never a top cell finer than that default gives
/// at `reference_nodes`.
///
/// DESIGN: a fixed ratio makes the top cell shrink as nodes are added
/// (1.4 nm of 2 mm at 10⁴ nodes and ratio 1000), and the outflow, a flux
/// over that cell, then needs the state there to ~1e-14; at the default
/// rtol it was 34% off at the end of the ramp. Extra nodes are better
/// spent in the interior, so past `reference_nodes` the grading eases off
/// to keep the top cell, and reaches uniform when uniform cells are finer.
pub fn default_grading(nodes: usize, grading: f64, reference_nodes: usize) -> f64 {
    if nodes <= reference_nodes {
        return grading;
    }
    let target = top_cell_fraction(reference_nodes, grading);
    if top_cell_fraction(nodes, 1.0) <= target {
        return 1.0;
    }
    // The top cell shrinks monotonically with the grading: bisect on log g.
    let (mut lo, mut hi) = (0.0f64, grading.ln());
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if top_cell_fraction(nodes, mid.exp()) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo.exp()
}

#[cfg(test)]
mod tests {
    #[test]
    fn derivative_weights_are_exact_to_degree_four() {
        // Graded, uneven points, the derivative taken inside and at an end.
        let x = [0.0, 0.1, 0.25, 0.45, 0.7];
        let y = |t: f64| 3.0 - 2.0 * t + 0.5 * t * t - 4.0 * t.powi(3) + 1.5 * t.powi(4);
        let dy = |t: f64| -2.0 + t - 12.0 * t * t + 6.0 * t.powi(3);
        for at in [0.25, 0.7, 0.0] {
            let w = derivative_weights(&x, at);
            let d: f64 = w.iter().zip(&x).map(|(w, &t)| w * y(t)).sum();
            // exact in exact arithmetic; the weights are O(1/h) = O(10)
            assert!((d - dy(at)).abs() < 1e-12, "at {at}: {d} vs {}", dy(at));
        }
    }

    use super::*;

    #[test]
    fn default_grading_keeps_the_top_cell() {
        assert_eq!(default_grading(81, 1000.0, 161), 1000.0);
        let target = top_cell_fraction(161, 1000.0);
        for n in [641, 2401] {
            let g = default_grading(n, 1000.0, 161);
            assert!(g > 1.0 && g < 1000.0);
            // The top cell is the difference of two coordinates near L,
            // each a sum of hundreds of rounded terms: 1e-7 of its size is
            // far above that rounding and far below any effect on a run.
            assert!((top_cell_fraction(n, g) / target - 1.0).abs() < 1e-7, "{n}");
        }
        assert_eq!(default_grading(100_001, 1000.0, 161), 1.0);
    }

    #[test]
    fn front_cells_measures_the_top_layer() {
        // A uniform grid of 10 cells; J falls toward the top with a
        // gradient of 4, 4, 2, 0, … (cells from the top): half the top
        // cell's is reached at the third cell's midpoint, 2 cells below
        // the top cell's.
        let z: Vec<f64> = (0..=10).map(|i| i as f64 * 0.1).collect();
        let drop = [0.4, 0.4, 0.4, 0.4, 0.4, 0.4, 0.4, 0.4, 0.6, 1.0];
        let j = |i: usize| 1.0 - 1e-3 * if i == 10 { 1.4 } else { drop[i] };
        // gradients (per cell 0.1): top 4e-3, then 4e-3, 2e-3, 0, …
        let c = front_cells(&z, j);
        assert!((c - 2.5).abs() < 1e-9, "{c}");
        assert!(front_cells(&z, |_| 0.9).is_infinite());
        // Rounding-level changes at a large strain are no layer.
        assert!(front_cells(&z, |i| 0.8 + 1e-13 * i as f64).is_infinite());
        // A jump on the top cell alone: the layer is half a cell deep, less
        // than the next midpoint (1.5 cells) interpolated to 1 cell.
        let step = |i: usize| if i == 10 { 0.99 } else { 1.0 };
        assert!((front_cells(&z, step) - 1.0).abs() < 1e-9);
        // A new layer on an old one: a steep top cell over a gentle slope.
        let layered = |i: usize| 1.0 - 1e-4 * i as f64 - if i == 10 { 1e-2 } else { 0.0 };
        assert!(front_cells(&z, layered) < 1.01);
    }

    #[test]
    fn uniform_and_graded() {
        let z = graded_nodes(2.0, 5, 1.0);
        assert_eq!(z.len(), 5);
        for (i, zi) in z.iter().enumerate() {
            assert!((zi - 0.5 * i as f64).abs() < 1e-15);
        }
        let g = graded_nodes(1.0, 11, 8.0);
        let first = g[1] - g[0];
        let last = g[10] - g[9];
        assert!((first / last - 8.0).abs() < 1e-12);
        assert_eq!(g[10], 1.0);
        assert!(g.windows(2).all(|w| w[1] > w[0]));
    }
}
