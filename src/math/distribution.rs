//! Piecewise-constant 1D and 2D distributions (pbrt-v4 §A.4.2 and §A.5.6): light
//! selection by power and environment-map importance sampling.

/// Discrete / piecewise-constant distribution over `n` cells of [0, 1).
#[derive(Clone, Debug, Default)]
pub struct Distribution1D {
    func: Vec<f32>,
    /// cdf[0] = 0, cdf[n] = 1.
    cdf: Vec<f32>,
    integral: f32,
}

impl Distribution1D {
    /// Build from non-negative weights. Non-finite or negative weights count as 0;
    /// an all-zero input becomes uniform so sampling never fails.
    pub fn new(weights: &[f32]) -> Distribution1D {
        let n = weights.len();
        let func: Vec<f32> = weights
            .iter()
            .map(|&w| if w.is_finite() && w > 0.0 { w } else { 0.0 })
            .collect();
        let mut cdf = vec![0.0f32; n + 1];
        let mut acc = 0.0f64;
        for i in 0..n {
            acc += func[i] as f64 / n as f64;
            cdf[i + 1] = acc as f32;
        }
        let integral = acc as f32;
        if integral > 0.0 {
            for c in cdf.iter_mut().skip(1) {
                *c /= integral;
            }
        } else {
            for (i, c) in cdf.iter_mut().enumerate() {
                *c = i as f32 / n.max(1) as f32;
            }
        }
        if n > 0 {
            cdf[n] = 1.0;
        }
        Distribution1D {
            func,
            cdf,
            integral,
        }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.func.len()
    }

    /// True when there are no cells.
    pub fn is_empty(&self) -> bool {
        self.func.is_empty()
    }

    /// ∫ f over [0, 1) (mean of the weights).
    pub fn integral(&self) -> f32 {
        self.integral
    }

    /// Probability of choosing cell `i` by [`Distribution1D::sample_discrete`].
    #[inline]
    pub fn pmf(&self, i: usize) -> f32 {
        self.cdf[i + 1] - self.cdf[i]
    }

    /// Cell index for `u` ∈ [0, 1): largest i with cdf[i] ≤ u.
    #[inline]
    fn find(&self, u: f32) -> usize {
        let n = self.func.len();
        // partition_point returns the first i with cdf[i] > u.
        let i = self.cdf.partition_point(|&c| c <= u);
        i.saturating_sub(1).min(n - 1)
    }

    /// Choose a cell with probability proportional to its weight.
    /// Returns (index, pmf, u remapped to [0, 1) inside the cell).
    #[inline]
    pub fn sample_discrete(&self, u: f32) -> (usize, f32, f32) {
        let i = self.find(u);
        let pmf = self.pmf(i);
        let u_remapped = if pmf > 0.0 {
            ((u - self.cdf[i]) / pmf).clamp(0.0, 1.0 - f32::EPSILON / 2.0)
        } else {
            0.0
        };
        (i, pmf, u_remapped)
    }

    /// Sample the continuous piecewise-constant density on [0, 1).
    /// Returns (x, pdf(x), cell index).
    #[inline]
    pub fn sample_continuous(&self, u: f32) -> (f32, f32, usize) {
        let (i, pmf, du) = self.sample_discrete(u);
        let n = self.func.len() as f32;
        let x = (i as f32 + du) / n;
        (x.min(1.0 - f32::EPSILON / 2.0), pmf * n, i)
    }

    /// Density of [`Distribution1D::sample_continuous`] at x ∈ [0, 1).
    #[inline]
    pub fn pdf_continuous(&self, x: f32) -> f32 {
        let n = self.func.len();
        let i = ((x * n as f32) as usize).min(n - 1);
        self.pmf(i) * n as f32
    }
}

/// Piecewise-constant 2D distribution on [0,1)²: a marginal in v over rows and a
/// conditional in u per row (pbrt-v4 `PiecewiseConstant2D`).
#[derive(Clone, Debug, Default)]
pub struct Distribution2D {
    conditional: Vec<Distribution1D>,
    marginal: Distribution1D,
}

impl Distribution2D {
    /// `weights` row-major, `nu` columns × `nv` rows.
    pub fn new(weights: &[f32], nu: usize, nv: usize) -> Distribution2D {
        assert_eq!(weights.len(), nu * nv, "Distribution2D: weights size");
        let conditional: Vec<Distribution1D> = (0..nv)
            .map(|v| Distribution1D::new(&weights[v * nu..(v + 1) * nu]))
            .collect();
        let row_integrals: Vec<f32> = conditional.iter().map(|c| c.integral()).collect();
        Distribution2D {
            marginal: Distribution1D::new(&row_integrals),
            conditional,
        }
    }

    /// Returns ((u, v), pdf) with pdf per unit area of [0,1)².
    #[inline]
    pub fn sample(&self, u: glam::Vec2) -> (glam::Vec2, f32) {
        let (v, pdf_v, row) = self.marginal.sample_continuous(u.y);
        let (x, pdf_u, _) = self.conditional[row].sample_continuous(u.x);
        (glam::Vec2::new(x, v), pdf_u * pdf_v)
    }

    /// Density of [`Distribution2D::sample`] at (u, v).
    #[inline]
    pub fn pdf(&self, uv: glam::Vec2) -> f32 {
        let nv = self.conditional.len();
        let row = ((uv.y * nv as f32) as usize).min(nv - 1);
        self.marginal.pdf_continuous(uv.y) * self.conditional[row].pdf_continuous(uv.x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn discrete_matches_weights() {
        let d = Distribution1D::new(&[1.0, 0.0, 3.0, 4.0]);
        // Exact ratios up to f32 rounding.
        assert!((d.pmf(0) - 0.125).abs() < 1e-6);
        assert_eq!(d.pmf(1), 0.0);
        assert!((d.pmf(2) - 0.375).abs() < 1e-6);
        assert_eq!(d.sample_discrete(0.1).0, 0);
        assert_eq!(d.sample_discrete(0.13).0, 2);
        assert_eq!(d.sample_discrete(0.99).0, 3);
    }

    #[test]
    fn continuous_pdf_consistent() {
        let d = Distribution2D::new(&[1.0, 2.0, 3.0, 4.0, 0.0, 5.0], 3, 2);
        for &(a, b) in &[(0.1f32, 0.2f32), (0.7, 0.9), (0.5, 0.5)] {
            let (uv, pdf) = d.sample(glam::Vec2::new(a, b));
            assert!((d.pdf(uv) - pdf).abs() < 1e-4 * pdf.max(1.0));
        }
        // Zero-weight cell is never chosen: total weight 15, cell (1,1) has 0.
        let (uv, _) = d.sample(glam::Vec2::new(0.5, 0.9));
        assert!(!(uv.x > 1.0 / 3.0 && uv.x < 2.0 / 3.0 && uv.y > 0.5));
    }
}
