//! P2 (10-node) and P1 (4-node) Lagrange bases on the reference tetrahedron,
//! and the P2 (6-node) basis on the reference triangle.

use crate::mesh::{TET_EDGES, TRI_EDGES};
use nalgebra::{Vector2, Vector3};

/// Barycentric coordinates and their (constant) reference gradients.
fn barycentric(xi: &Vector3<f64>) -> ([f64; 4], [Vector3<f64>; 4]) {
    let l = [1.0 - xi.x - xi.y - xi.z, xi.x, xi.y, xi.z];
    let g = [
        Vector3::new(-1.0, -1.0, -1.0),
        Vector3::x(),
        Vector3::y(),
        Vector3::z(),
    ];
    (l, g)
}

/// P2 values and reference gradients: corners `L_i(2L_i − 1)`, edges `4 L_a L_b`.
pub fn p2(xi: &Vector3<f64>) -> ([f64; 10], [Vector3<f64>; 10]) {
    let (l, g) = barycentric(xi);
    let mut n = [0.0; 10];
    let mut d = [Vector3::zeros(); 10];
    for i in 0..4 {
        n[i] = l[i] * (2.0 * l[i] - 1.0);
        d[i] = g[i] * (4.0 * l[i] - 1.0);
    }
    for (e, &(a, b)) in TET_EDGES.iter().enumerate() {
        n[4 + e] = 4.0 * l[a] * l[b];
        d[4 + e] = (g[a] * l[b] + g[b] * l[a]) * 4.0;
    }
    (n, d)
}

/// P1 values and reference gradients (the barycentric coordinates).
pub fn p1(xi: &Vector3<f64>) -> ([f64; 4], [Vector3<f64>; 4]) {
    barycentric(xi)
}

/// Reference coordinates of the 10 nodes.
pub fn p2_nodes() -> [Vector3<f64>; 10] {
    let c = [Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::z()];
    let mut out = [Vector3::zeros(); 10];
    out[..4].copy_from_slice(&c);
    for (e, &(a, b)) in TET_EDGES.iter().enumerate() {
        out[4 + e] = (c[a] + c[b]) * 0.5;
    }
    out
}

/// 6-node triangle on (0,0), (1,0), (0,1): values and reference gradients.
pub fn tri_p2(s: &Vector2<f64>) -> ([f64; 6], [Vector2<f64>; 6]) {
    let l = [1.0 - s.x - s.y, s.x, s.y];
    let g = [Vector2::new(-1.0, -1.0), Vector2::x(), Vector2::y()];
    let mut n = [0.0; 6];
    let mut d = [Vector2::zeros(); 6];
    for i in 0..3 {
        n[i] = l[i] * (2.0 * l[i] - 1.0);
        d[i] = g[i] * (4.0 * l[i] - 1.0);
    }
    for (e, &(a, b)) in TRI_EDGES.iter().enumerate() {
        n[3 + e] = 4.0 * l[a] * l[b];
        d[3 + e] = (g[a] * l[b] + g[b] * l[a]) * 4.0;
    }
    (n, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kronecker_and_partition_of_unity() {
        let nodes = p2_nodes();
        for (i, x) in nodes.iter().enumerate() {
            let (n, d) = p2(x);
            for j in 0..10 {
                assert!((n[j] - if i == j { 1.0 } else { 0.0 }).abs() < 1e-14);
            }
            let sum: Vector3<f64> = d.iter().sum();
            assert!(sum.norm() < 1e-13);
        }
        let x = Vector3::new(0.2, 0.3, 0.1);
        let (n, d) = p2(&x);
        assert!((n.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        // Gradients by central differences.
        for k in 0..3 {
            let mut e = Vector3::zeros();
            e[k] = 1e-6;
            let (np, _) = p2(&(x + e));
            let (nm, _) = p2(&(x - e));
            for j in 0..10 {
                assert!(((np[j] - nm[j]) / 2e-6 - d[j][k]).abs() < 1e-9);
            }
        }
        let (m, _) = p1(&x);
        assert!((m.iter().sum::<f64>() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn triangle_basis() {
        let s = Vector2::new(0.25, 0.35);
        let (n, d) = tri_p2(&s);
        assert!((n.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        assert!(d.iter().sum::<Vector2<f64>>().norm() < 1e-13);
        let (n0, _) = tri_p2(&Vector2::new(0.5, 0.0));
        assert!((n0[3] - 1.0).abs() < 1e-15);
    }
}
