//! Projection onto the HSH basis: `λ_i = ∫_{Ω+} f(ω) H_i(ω) dω` (Gautron et
//! al. 2004, §3), by deterministic quadrature or from a stratified gather.
//!
//! - [`project_f64`] / [`project`]: quadrature ([`HemisphereQuadrature`]).
//! - [`project_strata`] / [`StrataProjector`]: one sample per stratum of a
//!   partition of the hemisphere into cells of equal solid angle, each sample
//!   weighted by 2π / N. [`stratum_direction`] makes such a partition (M
//!   rings uniform in cos θ × N sectors uniform in φ). Cosine-weighted samples
//!   would need the weight π / cos θ, which blows up at the horizon where the
//!   H_i do not vanish (ARCHITECTURE.md): use equal-solid-angle strata.
//!
//! Projection of one sample allocates nothing.

use glam::{DVec3, Vec2, Vec3};
use std::f32::consts::PI;

use super::basis::{eval_basis, eval_basis_f64};
use super::quadrature::HemisphereQuadrature;
use super::{Coefficients, RgbCoefficients, MAX_BANDS, MAX_COEFFICIENTS};
use crate::color::Rgb;

/// Project `f` onto `bands` bands by the quadrature rule; writes
/// `out[..bands²]` (f64 throughout).
///
/// # Panics
/// If `bands` > [`MAX_BANDS`] or `out` is shorter than bands².
pub fn project_f64(
    bands: usize,
    quadrature: &HemisphereQuadrature,
    mut f: impl FnMut(DVec3) -> f64,
    out: &mut [f64],
) {
    assert!(bands <= MAX_BANDS && out.len() >= bands * bands);
    let n2 = bands * bands;
    out[..n2].fill(0.0);
    for &(direction, weight) in &quadrature.nodes {
        let value = weight * f(direction);
        if value == 0.0 {
            continue;
        }
        let h = eval_basis_f64::<MAX_COEFFICIENTS>(direction);
        for (o, b) in out[..n2].iter_mut().zip(h.iter()) {
            *o += value * b;
        }
    }
}

/// Project an f32 function of local directions onto `N2 = n²` coefficients
/// by the quadrature rule (sums in f64).
pub fn project<const N2: usize>(
    quadrature: &HemisphereQuadrature,
    mut f: impl FnMut(Vec3) -> f32,
) -> Coefficients<N2> {
    let mut sums = [0.0f64; N2];
    for &(direction, weight) in &quadrature.nodes {
        let value = weight * f(direction.as_vec3()) as f64;
        let h = eval_basis_f64::<N2>(direction);
        for (s, b) in sums.iter_mut().zip(h.iter()) {
            *s += value * b;
        }
    }
    Coefficients(sums.map(|s| s as f32))
}

/// Direction in stratum (`i_theta`, `i_phi`) of an `n_theta` × `n_phi`
/// partition of the upper hemisphere into cells of equal solid angle
/// 2π / (n_theta · n_phi): cos θ = 1 − (i_theta + u.x) / n_theta (uniform in
/// cos θ is uniform in solid angle), φ = 2π (i_phi + u.y) / n_phi, with the
/// jitter `u` ∈ [0, 1)².
#[inline]
pub fn stratum_direction(
    i_theta: usize,
    i_phi: usize,
    n_theta: usize,
    n_phi: usize,
    u: Vec2,
) -> Vec3 {
    debug_assert!(i_theta < n_theta && i_phi < n_phi);
    let z = 1.0 - (i_theta as f32 + u.x) / n_theta as f32;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * (i_phi as f32 + u.y) / n_phi as f32;
    let (s, c) = phi.sin_cos();
    Vec3::new(r * c, r * s, z)
}

/// Accumulates `Σ_k L_k H_i(ω_k)` over the samples of a stratified gather;
/// [`StrataProjector::finish`] scales by the stratum solid angle.
#[derive(Clone, Copy, Debug)]
pub struct StrataProjector<const N2: usize> {
    sums: RgbCoefficients<N2>,
}

impl<const N2: usize> Default for StrataProjector<N2> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N2: usize> StrataProjector<N2> {
    /// An empty accumulator.
    #[inline]
    pub fn new() -> Self {
        StrataProjector {
            sums: RgbCoefficients::default(),
        }
    }

    /// Add one sample: incident radiance `value` from the unit local
    /// direction `direction` (z ≥ 0).
    #[inline]
    pub fn add(&mut self, direction: Vec3, value: Rgb) {
        let h = eval_basis::<N2>(direction);
        let [r, g, b] = &mut self.sums.channels;
        for (((r, g), b), h) in
            r.0.iter_mut()
                .zip(g.0.iter_mut())
                .zip(b.0.iter_mut())
                .zip(h)
        {
            *r += value.x * h;
            *g += value.y * h;
            *b += value.z * h;
        }
    }

    /// The coefficients, each sample standing for the solid angle
    /// 2π / `sample_count` (one sample per equal-solid-angle stratum:
    /// `sample_count` = number of strata).
    #[inline]
    pub fn finish(&self, sample_count: usize) -> RgbCoefficients<N2> {
        let weight = 2.0 * PI / sample_count.max(1) as f32;
        let mut out = self.sums;
        for channel in &mut out.channels {
            for c in &mut channel.0 {
                *c *= weight;
            }
        }
        out
    }
}

/// Project a stratified gather: `samples` yields (unit local direction,
/// radiance), one per stratum of `strata` equal-solid-angle strata (e.g.
/// from [`stratum_direction`]); weight 2π / `strata` per sample.
pub fn project_strata<const N2: usize>(
    samples: impl IntoIterator<Item = (Vec3, Rgb)>,
    strata: usize,
) -> RgbCoefficients<N2> {
    let mut projector = StrataProjector::<N2>::new();
    for (direction, value) in samples {
        projector.add(direction, value);
    }
    projector.finish(strata)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hsh_strata_cover_hemisphere_uniformly() {
        // Centre directions of a 16 × 32 partition integrate cos θ to ≈ π.
        let (m, n) = (16, 32);
        let mut sum = 0.0f32;
        for i in 0..m {
            for j in 0..n {
                sum += stratum_direction(i, j, m, n, Vec2::splat(0.5)).z;
            }
        }
        let estimate = sum * 2.0 * PI / (m * n) as f32;
        // Midpoint rule in cos θ is exact for the linear cos θ (up to f32).
        assert!((estimate - PI).abs() < 1e-4, "{estimate}");
    }

    #[test]
    fn hsh_project_constant() {
        // A constant c projects onto H_0^0 = 1/√(2π) only: λ_0 = c √(2π).
        let q = HemisphereQuadrature::gauss_legendre_sqrt_cos(8, 8);
        let c: Coefficients<9> = project(&q, |_| 2.0);
        assert!((c.0[0] - 2.0 * (2.0 * PI).sqrt()).abs() < 1e-5);
        assert!(c.0[1..].iter().all(|v| v.abs() < 1e-5));
    }
}
