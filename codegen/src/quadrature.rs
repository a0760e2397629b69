//! Gauss–Legendre quadrature: the rule on [-1, 1] of any order, and composite rules on [a, b].
//!
//! Everything in `body` is integrated with these rules, so their accuracy bounds the accuracy of
//! every body integral.

use std::f64::consts::PI;

/// A Gauss–Legendre rule on [-1, 1]: `Σ w_k f(t_k)` is exact for polynomials of degree
/// ≤ 2·order − 1. Nodes ascend; weights are positive and sum to 2.
#[derive(Clone, Debug, PartialEq)]
pub struct GaussLegendre {
    pub nodes: Vec<f64>,
    pub weights: Vec<f64>,
}

/// P_n(t) and P_n'(t) by the three-term recurrence (stable for |t| ≤ 1).
fn legendre(n: usize, t: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, t);
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=n {
        let kf = k as f64;
        let p2 = ((2.0 * kf - 1.0) * t * p1 - (kf - 1.0) * p0) / kf;
        p0 = p1;
        p1 = p2;
    }
    // Nodes are interior, so 1 - t² > 0 here.
    let dp = n as f64 * (p0 - t * p1) / (1.0 - t * t);
    (p1, dp)
}

impl GaussLegendre {
    /// The `order`-point rule, nodes found by Newton's method on P_order from the
    /// Tricomi-type first guess cos(π(k + 3/4)/(order + 1/2)), iterated to machine precision;
    /// weights w = 2 / ((1 − t²) P'(t)²). Nodes are symmetrised so t_k = −t_{order−1−k} exactly.
    pub fn new(order: usize) -> Self {
        let mut nodes = vec![0.0; order];
        let mut weights = vec![0.0; order];
        let nf = order as f64;
        for k in 0..order.div_ceil(2) {
            let mut t = (PI * (k as f64 + 0.75) / (nf + 0.5)).cos();
            for _ in 0..100 {
                let (p, dp) = legendre(order, t);
                let dt = p / dp;
                t -= dt;
                if dt.abs() <= 4.0 * f64::EPSILON {
                    break;
                }
            }
            // The middle node of an odd rule is exactly 0.
            if order % 2 == 1 && k == order / 2 {
                t = 0.0;
            }
            let (_, dp) = legendre(order, t);
            let w = 2.0 / ((1.0 - t * t) * dp * dp);
            // k counts from the largest node downwards.
            nodes[order - 1 - k] = t;
            nodes[k] = -t;
            weights[order - 1 - k] = w;
            weights[k] = w;
        }
        GaussLegendre { nodes, weights }
    }

    /// Composite rule on [a, b] with `panels` equal panels: points (x, w) with
    /// `Σ w f(x) ≈ ∫_a^b f dx`, exact for piecewise polynomials of degree ≤ 2·order − 1 on the
    /// panels. Points ascend in x.
    pub fn composite(&self, a: f64, b: f64, panels: usize) -> Vec<(f64, f64)> {
        let h = (b - a) / panels as f64;
        let mut out = Vec::with_capacity(panels * self.nodes.len());
        for p in 0..panels {
            let lo = a + p as f64 * h;
            let hi = if p + 1 == panels { b } else { lo + h };
            let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
            for (t, w) in self.nodes.iter().zip(&self.weights) {
                out.push((mid + half * t, half * w));
            }
        }
        out
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)] // index loops read like the formulas
mod tests {
    use super::*;

    #[test]
    fn five_point_rule_matches_published_values() {
        // Abramowitz & Stegun, Table 25.4.
        let g = GaussLegendre::new(5);
        let nodes = [
            -0.906_179_845_938_664,
            -0.538_469_310_105_683_1,
            0.0,
            0.538_469_310_105_683_1,
            0.906_179_845_938_664,
        ];
        let weights = [
            0.236_926_885_056_189_1,
            0.478_628_670_499_366_5,
            128.0 / 225.0,
            0.478_628_670_499_366_5,
            0.236_926_885_056_189_1,
        ];
        for k in 0..5 {
            assert!((g.nodes[k] - nodes[k]).abs() < 1e-15, "node {k}");
            assert!((g.weights[k] - weights[k]).abs() < 1e-15, "weight {k}");
        }
    }

    #[test]
    fn exact_for_degree_two_k_minus_one() {
        for order in 1..=40 {
            let g = GaussLegendre::new(order);
            let wsum: f64 = g.weights.iter().sum();
            assert!((wsum - 2.0).abs() < 1e-14, "order {order}: Σw = {wsum}");
            for deg in 0..2 * order {
                let num: f64 = g
                    .nodes
                    .iter()
                    .zip(&g.weights)
                    .map(|(t, w)| w * t.powi(deg as i32))
                    .sum();
                let exact = if deg % 2 == 1 {
                    0.0
                } else {
                    2.0 / (deg as f64 + 1.0)
                };
                assert!(
                    (num - exact).abs() < 1e-14,
                    "order {order}, degree {deg}: {num} vs {exact}"
                );
            }
            // Degree 2k is not integrated exactly: the rule really has order k (the error
            // shrinks fast with k, so only low orders show it above rounding).
            if order > 8 {
                continue;
            }
            let deg = 2 * order as i32;
            let num: f64 = g
                .nodes
                .iter()
                .zip(&g.weights)
                .map(|(t, w)| w * t.powi(deg))
                .sum();
            assert!((num - 2.0 / (deg as f64 + 1.0)).abs() > 1e-15);
        }
    }

    #[test]
    fn composite_rule_integrates_on_an_interval() {
        let g = GaussLegendre::new(4);
        let pts = g.composite(-0.5, 2.0, 7);
        assert_eq!(pts.len(), 28);
        // ∫ x^7 on [-0.5, 2] = (2^8 - 0.5^8)/8, degree 7 = 2·4 − 1: exact.
        let num: f64 = pts.iter().map(|(x, w)| w * x.powi(7)).sum();
        let exact = (256.0 - 0.5f64.powi(8)) / 8.0;
        assert!((num - exact).abs() < 1e-12 * exact);
        // A smooth non-polynomial: ∫ cos on [-0.5, 2].
        let num: f64 = pts.iter().map(|(x, w)| w * x.cos()).sum();
        let exact = 2.0f64.sin() + 0.5f64.sin();
        // Error bound of the 4-point rule: 7·h⁹(4!)⁴/(9·(8!)³) ≈ 4e-13.
        assert!((num - exact).abs() < 5e-13, "{num} vs {exact}");
    }
}
