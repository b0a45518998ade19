//! Gauss–Legendre quadrature (Abramowitz & Stegun 1964, §25.4.29): the n-point rule
//! integrates polynomials of degree 2n − 1 exactly, with nodes the roots of P_n found by
//! Newton's method from Tricomi's guess cos(π(i + 3/4)/(n + 1/2)) and weights
//! 2/((1 − x²) P_n'(x)²).

use std::f64::consts::PI;

/// Gauss–Legendre nodes and weights on [−1, 1], by Newton's method on P_n.
pub struct GaussLegendre {
    /// The nodes x_i on [−1, 1] (descending) and their weights w_i.
    pub nodes: Vec<f64>,
    pub weights: Vec<f64>,
}

impl GaussLegendre {
    /// The `order`-point rule.
    pub fn new(order: usize) -> Self {
        let mut nodes = Vec::with_capacity(order);
        let mut weights = Vec::with_capacity(order);
        let nf = order as f64;
        for i in 0..order {
            // Tricomi's initial guess, then Newton.
            let mut x = (PI * (i as f64 + 0.75) / (nf + 0.5)).cos();
            let mut derivative = 1.0;
            for _ in 0..100 {
                let (p, dp) = legendre_and_derivative(order, x);
                derivative = dp;
                let dx = p / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            let (_, dp) = legendre_and_derivative(order, x);
            derivative = if dp.is_finite() { dp } else { derivative };
            nodes.push(x);
            weights.push(2.0 / ((1.0 - x * x) * derivative * derivative));
        }
        GaussLegendre { nodes, weights }
    }

    /// ∫_a^b f by the rule mapped onto [a, b].
    pub fn integrate(&self, a: f64, b: f64, f: impl Fn(f64) -> f64) -> f64 {
        let half = 0.5 * (b - a);
        let mid = 0.5 * (a + b);
        self.nodes
            .iter()
            .zip(&self.weights)
            .map(|(&x, &w)| w * f(mid + half * x))
            .sum::<f64>()
            * half
    }

    /// ∫_a^b f by the composite rule: the rule on each of `panels` equal panels.
    pub fn integrate_panels(&self, a: f64, b: f64, panels: usize, f: impl Fn(f64) -> f64) -> f64 {
        let h = (b - a) / panels as f64;
        (0..panels)
            .map(|i| {
                let lo = a + h * i as f64;
                self.integrate(lo, lo + h, &f)
            })
            .sum()
    }
}

/// (P_n(x), P_n'(x)) by Bonnet's recurrence, for |x| < 1.
fn legendre_and_derivative(order: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    for k in 2..=order {
        let kf = k as f64;
        let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
        p0 = p1;
        p1 = p2;
    }
    let nf = order as f64;
    (p1, nf * (x * p1 - p0) / (x * x - 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_point_rule_matches_its_closed_form() {
        // P₄ = (35x⁴ − 30x² + 3)/8: x² = (3 ∓ 2√(6/5))/7, w = (18 ± √30)/36.
        let rule = GaussLegendre::new(4);
        let inner = ((3.0 - 2.0 * (6.0f64 / 5.0).sqrt()) / 7.0).sqrt();
        let outer = ((3.0 + 2.0 * (6.0f64 / 5.0).sqrt()) / 7.0).sqrt();
        let (w_inner, w_outer) = ((18.0 + 30f64.sqrt()) / 36.0, (18.0 - 30f64.sqrt()) / 36.0);
        let mut nodes: Vec<(f64, f64)> = rule
            .nodes
            .iter()
            .copied()
            .zip(rule.weights.iter().copied())
            .collect();
        nodes.sort_by(|a, b| a.0.total_cmp(&b.0));
        let expected = [
            (-outer, w_outer),
            (-inner, w_inner),
            (inner, w_inner),
            (outer, w_outer),
        ];
        for ((x, w), (ex, ew)) in nodes.iter().zip(expected) {
            assert!(
                (x - ex).abs() < 1e-15 && (w - ew).abs() < 1e-15,
                "{x}, {w} vs {ex}, {ew}"
            );
        }
    }

    #[test]
    fn n_points_integrate_degree_2n_minus_1_exactly() {
        // ∫₀² x^k dx = 2^{k+1}/(k + 1); the 8-point rule is exact up to k = 15, and not
        // for k = 16.
        let rule = GaussLegendre::new(8);
        for k in 0..=15 {
            let exact = 2f64.powi(k + 1) / (k + 1) as f64;
            let got = rule.integrate(0.0, 2.0, |x| x.powi(k));
            assert!((got / exact - 1.0).abs() < 1e-14, "x^{k}: {got} vs {exact}");
        }
        let exact = 2f64.powi(17) / 17.0;
        assert!((rule.integrate(0.0, 2.0, |x| x.powi(16)) / exact - 1.0).abs() > 1e-10);
    }
}
