//! Quadrature rules on the reference tetrahedron and triangle, each with
//! the polynomial degree it integrates exactly (checked by the tests on
//! every monomial up to that degree).
//!
//! DESIGN: the tetrahedron rule is the 14-point, degree-5 rule with
//! positive weights (Walkington; also Grundmann–Möller, Gellert–Harbord).
//! On an affine P2 element the displacement gradient is linear, so the
//! linearised stiffness Grad N_a · Grad N_b is degree 2, the coupling
//! ψ J is degree ≤ 4 in the small-strain limit, and degree 5 leaves room
//! for the nonlinear (non-polynomial) Holmes–Mow and conductivity laws.
//! `tests/quadrature_3d.rs` measures it: the degree-7 rule changes the
//! cylinder's results by ~1e-9.

use nalgebra::{Vector2, Vector3};

/// `(points, weights)` on the reference tet (weights sum to 1/6). Exact to degree 5.
pub fn tet_degree5() -> (Vec<Vector3<f64>>, Vec<f64>) {
    let mut pts = Vec::with_capacity(14);
    let mut w = Vec::with_capacity(14);
    // Barycentric orbits: (b, a, a, a) and its permutations.
    let mut orbit4 = |a: f64, weight: f64| {
        let b = 1.0 - 3.0 * a;
        for i in 0..4 {
            let mut l = [a; 4];
            l[i] = b;
            pts.push(Vector3::new(l[1], l[2], l[3]));
            w.push(weight);
        }
    };
    orbit4(0.310_885_919_263_300_609_80, 0.018_781_320_953_002_641_800);
    orbit4(0.092_735_250_310_891_226_402, 0.012_248_840_519_393_658_257);
    // (b, b, a, a) with b = 1/2 − a: the six edge-type points.
    let a = 0.045_503_704_125_649_649_492;
    let b = 0.5 - a;
    for &(i, j) in &[(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)] {
        let mut l = [a; 4];
        l[i] = b;
        l[j] = b;
        pts.push(Vector3::new(l[1], l[2], l[3]));
        w.push(0.007_091_003_462_846_911_073_0);
    }
    (pts, w)
}

/// Gauss–Legendre points and weights on [0, 1] (Newton on P_n).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = Vec::with_capacity(n);
    let mut w = Vec::with_capacity(n);
    for i in 0..n {
        // Chebyshev-like first guess, then Newton on the Legendre recurrence.
        let mut t = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, t);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * t * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 0 {
                1.0
            } else if n == 1 {
                t
            } else {
                p1
            };
            let pnm1 = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (t * pn - pnm1) / (t * t - 1.0);
            let dt = pn / dp;
            t -= dt;
            if dt.abs() < 1e-16 {
                break;
            }
        }
        x.push(0.5 * (1.0 - t));
        w.push(1.0 / ((1.0 - t * t) * dp * dp));
    }
    (x, w)
}

/// A collapsed (Duffy) tensor rule on the reference tet with `n` Gauss
/// points per direction: (u, v, w) ↦ (u(1−v)(1−w), v(1−w), w), Jacobian
/// (1−v)(1−w)². Exact to degree 2n − 3; used to check that the degree-5
/// rule is enough (`solver.quadrature_degree`).
pub fn tet_collapsed(n: usize) -> (Vec<Vector3<f64>>, Vec<f64>) {
    let (g, gw) = gauss_legendre(n);
    let mut pts = Vec::with_capacity(n * n * n);
    let mut w = Vec::with_capacity(n * n * n);
    for (a, wa) in g.iter().zip(&gw) {
        for (b, wb) in g.iter().zip(&gw) {
            for (c, wc) in g.iter().zip(&gw) {
                pts.push(Vector3::new(a * (1.0 - b) * (1.0 - c), b * (1.0 - c), *c));
                w.push(wa * wb * wc * (1.0 - b) * (1.0 - c) * (1.0 - c));
            }
        }
    }
    (pts, w)
}

/// `(points, weights)` on the reference triangle (weights sum to 1/2).
/// Dunavant's 6-point rule, exact to degree 4.
pub fn tri_degree4() -> (Vec<Vector2<f64>>, Vec<f64>) {
    let mut pts = Vec::with_capacity(6);
    let mut w = Vec::with_capacity(6);
    for &(a, weight) in &[
        (0.445_948_490_915_965, 0.223_381_589_678_011),
        (0.091_576_213_509_771, 0.109_951_743_655_322),
    ] {
        let b = 1.0 - 2.0 * a;
        for l in [[b, a, a], [a, b, a], [a, a, b]] {
            pts.push(Vector2::new(l[1], l[2]));
            w.push(0.5 * weight);
        }
    }
    (pts, w)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn factorial(n: u32) -> f64 {
        (1..=n).map(|k| k as f64).product()
    }

    #[test]
    fn tet_rule_exact_to_degree_5_not_6() {
        let (p, w) = tet_degree5();
        let integrate = |a: u32, b: u32, c: u32| {
            p.iter()
                .zip(&w)
                .map(|(x, w)| w * x.x.powi(a as i32) * x.y.powi(b as i32) * x.z.powi(c as i32))
                .sum::<f64>()
        };
        for a in 0..=5 {
            for b in 0..=5 - a {
                for c in 0..=5 - a - b {
                    // ∫ ξ^a η^b ζ^c = a! b! c! / (a + b + c + 3)!
                    let exact =
                        factorial(a) * factorial(b) * factorial(c) / factorial(a + b + c + 3);
                    assert!(
                        (integrate(a, b, c) - exact).abs() < 1e-15,
                        "ξ^{a} η^{b} ζ^{c}"
                    );
                }
            }
        }
        let exact6 = factorial(6) / factorial(9);
        assert!(
            (integrate(6, 0, 0) - exact6).abs() > 1e-9,
            "degree 6 should not be exact"
        );
        assert!(w.iter().all(|&x| x > 0.0));
    }

    #[test]
    fn collapsed_rule_exact_to_degree_2n_minus_3() {
        let (p, w) = tet_collapsed(5);
        let integrate = |a: i32, b: i32, c: i32| {
            p.iter()
                .zip(&w)
                .map(|(x, w)| w * x.x.powi(a) * x.y.powi(b) * x.z.powi(c))
                .sum::<f64>()
        };
        for a in 0..=7 {
            for b in 0..=7 - a {
                for c in 0..=7 - a - b {
                    let exact = factorial(a as u32) * factorial(b as u32) * factorial(c as u32)
                        / factorial((a + b + c) as u32 + 3);
                    assert!(
                        (integrate(a, b, c) - exact).abs() < 1e-15,
                        "ξ^{a} η^{b} ζ^{c}"
                    );
                }
            }
        }
    }

    #[test]
    fn triangle_rule_exact_to_degree_4() {
        let (p, w) = tri_degree4();
        for a in 0..=4 {
            for b in 0..=4 - a {
                let num: f64 = p
                    .iter()
                    .zip(&w)
                    .map(|(x, w)| w * x.x.powi(a) * x.y.powi(b))
                    .sum();
                // ∫ s^a t^b = a! b! / (a + b + 2)!
                let exact =
                    factorial(a as u32) * factorial(b as u32) / factorial(a as u32 + b as u32 + 2);
                // Dunavant's tabulated digits: 15 significant.
                assert!((num - exact).abs() < 1e-14, "s^{a} t^{b}");
            }
        }
    }
}
