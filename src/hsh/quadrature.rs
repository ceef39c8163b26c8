//! Gauss–Legendre rules and product quadratures over the hemisphere.
//!
//! - [`gauss_legendre`]: N nodes and weights on [−1, 1], exact for
//!   polynomials of degree ≤ 2N − 1; nodes by Newton's method on P_N from
//!   the asymptotic guess cos(π(k − ¼)/(N + ½)) (Press et al., "Numerical
//!   Recipes", 3rd ed., §4.6), weights 2 / ((1 − x²) P_N'(x)²).
//! - [`HemisphereQuadrature`]: Gauss–Legendre in cos θ (or in √cos θ) ×
//!   uniform φ (the trapezoidal rule, exact for trigonometric polynomials of
//!   degree < N_φ).
//!
//! The √cos θ variant substitutes cos θ = s²: the odd-m HSH carry a factor
//! (cos θ)^{m/2} (see [`basis`](super::basis)), a square-root singularity at
//! the horizon in cos θ that limits Gauss–Legendre in cos θ to algebraic
//! convergence for integrands that do not vanish there; in s it is a
//! polynomial factor and convergence is exponential again. Both rules are
//! exact for the Gram matrix of n bands when N_θ ≥ 2n and N_φ > 2(n − 1).

use glam::DVec3;
use std::f64::consts::PI;

/// Gauss–Legendre nodes and weights on [−1, 1], nodes increasing.
///
/// # Panics
/// If `count` is 0.
pub fn gauss_legendre(count: usize) -> Vec<(f64, f64)> {
    assert!(count > 0, "Gauss–Legendre rule with no nodes");
    let n = count;
    let mut rule = vec![(0.0, 0.0); n];
    for k in 0..n.div_ceil(2) {
        // Root k of P_N, counted from x = 1.
        let mut x = (PI * (k as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut derivative = 0.0;
        for _ in 0..100 {
            // P_N(x) and P_N'(x) by the three-term recurrence.
            let (mut p0, mut p1) = (1.0f64, x);
            for j in 2..=n {
                let jf = j as f64;
                let p2 = ((2.0 * jf - 1.0) * x * p1 - (jf - 1.0) * p0) / jf;
                p0 = p1;
                p1 = p2;
            }
            // p1 = P_N, p0 = P_{N−1}.
            derivative = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / derivative;
            x -= dx;
            if dx.abs() <= 1e-15 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * derivative * derivative);
        rule[k] = (-x, w);
        rule[n - 1 - k] = (x, w);
    }
    if n % 2 == 1 {
        // The middle node is exactly 0.
        rule[n / 2].0 = 0.0;
    }
    rule
}

/// Which variable the Gauss–Legendre rule of a [`HemisphereQuadrature`] runs in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PolarVariable {
    /// Nodes uniform in the Gauss–Legendre sense in z = cos θ ∈ [0, 1].
    CosTheta,
    /// Nodes in s = √cos θ ∈ [0, 1] (dω = 2s ds dφ): exponential convergence
    /// for integrands with the (cos θ)^{m/2} factor of odd-m HSH.
    SqrtCosTheta,
}

/// A product quadrature over the upper hemisphere: `Σ_k w_k f(ω_k) ≈ ∫_{Ω+} f dω`.
#[derive(Clone, Debug)]
pub struct HemisphereQuadrature {
    /// Unit directions (local frame, z ≥ 0) and solid-angle weights (sum 2π).
    pub nodes: Vec<(DVec3, f64)>,
    /// Gauss–Legendre node count in the polar variable.
    pub polar_count: usize,
    /// Uniform node count in φ.
    pub azimuth_count: usize,
    /// The polar variable.
    pub polar: PolarVariable,
}

impl HemisphereQuadrature {
    /// Gauss–Legendre with `polar_count` nodes in `polar` × `azimuth_count`
    /// uniform φ nodes at φ_j = 2π (j + ½) / N_φ.
    pub fn new(polar: PolarVariable, polar_count: usize, azimuth_count: usize) -> Self {
        let rule = gauss_legendre(polar_count);
        let dphi = 2.0 * PI / azimuth_count as f64;
        let mut nodes = Vec::with_capacity(polar_count * azimuth_count);
        for &(x, w) in &rule {
            let u = 0.5 * (x + 1.0);
            let (z, wz) = match polar {
                PolarVariable::CosTheta => (u, 0.5 * w),
                PolarVariable::SqrtCosTheta => (u * u, 0.5 * w * 2.0 * u),
            };
            let r = (1.0 - z * z).max(0.0).sqrt();
            for j in 0..azimuth_count {
                let phi = dphi * (j as f64 + 0.5);
                let (s, c) = phi.sin_cos();
                nodes.push((DVec3::new(r * c, r * s, z), wz * dphi));
            }
        }
        HemisphereQuadrature {
            nodes,
            polar_count,
            azimuth_count,
            polar,
        }
    }

    /// Gauss–Legendre in cos θ × uniform φ (the rule).
    pub fn gauss_legendre_cos(polar_count: usize, azimuth_count: usize) -> Self {
        Self::new(PolarVariable::CosTheta, polar_count, azimuth_count)
    }

    /// Gauss–Legendre in √cos θ × uniform φ (the default for projections).
    pub fn gauss_legendre_sqrt_cos(polar_count: usize, azimuth_count: usize) -> Self {
        Self::new(PolarVariable::SqrtCosTheta, polar_count, azimuth_count)
    }

    /// `Σ_k w_k f(ω_k)`.
    pub fn integrate(&self, mut f: impl FnMut(DVec3) -> f64) -> f64 {
        self.nodes.iter().map(|&(d, w)| w * f(d)).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hsh_gauss_legendre_known_rule() {
        // N = 3: nodes 0, ±√(3/5), weights 8/9, 5/9 (Abramowitz & Stegun 25.4.29);
        // weights from P_N' carry a few ulps of round-off.
        let r = gauss_legendre(3);
        assert!((r[0].0 + (0.6f64).sqrt()).abs() < 1e-15);
        assert_eq!(r[1].0, 0.0);
        assert!((r[1].1 - 8.0 / 9.0).abs() < 1e-14);
        assert!((r[2].1 - 5.0 / 9.0).abs() < 1e-14);
        assert_eq!(gauss_legendre(1), vec![(0.0, 2.0)]);
    }

    #[test]
    fn hsh_gauss_legendre_exact_degree() {
        for n in [2usize, 7, 16, 64, 200] {
            let r = gauss_legendre(n);
            for k in [0usize, 1, 2 * n - 2, 2 * n - 1] {
                let q: f64 = r.iter().map(|&(x, w)| w * x.powi(k as i32)).sum();
                let exact = if k % 2 == 1 {
                    0.0
                } else {
                    2.0 / (k as f64 + 1.0)
                };
                // Round-off of N terms of size ≤ 2: ~N ε.
                assert!((q - exact).abs() < 1e-13, "N={n} k={k}: {q} vs {exact}");
            }
        }
    }

    #[test]
    fn hsh_hemisphere_quadrature_solid_angle() {
        for polar in [PolarVariable::CosTheta, PolarVariable::SqrtCosTheta] {
            let q = HemisphereQuadrature::new(polar, 12, 16);
            assert!((q.integrate(|_| 1.0) - 2.0 * PI).abs() < 1e-13);
            // ∫ cos θ dω = π.
            assert!((q.integrate(|d| d.z) - PI).abs() < 1e-13);
        }
    }
}
