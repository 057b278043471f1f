//! Node placement on [0, L].

/// `nodes` points on [0, L] with cell sizes in geometric progression so that
/// the bottom cell is `grading` times the top cell (`grading = 1`: uniform).
/// Refining toward the drained top is what the boundary layer of the
/// consolidation front asks for.
pub fn graded_nodes(length: f64, nodes: usize, grading: f64) -> Vec<f64> {
    let cells = nodes - 1;
    let q = if cells > 1 {
        grading.powf(-1.0 / (cells as f64 - 1.0))
    } else {
        1.0
    };
    let sizes: Vec<f64> = (0..cells).map(|e| q.powi(e as i32)).collect();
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

#[cfg(test)]
mod tests {
    use super::*;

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
