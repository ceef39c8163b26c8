//! Rough conductor: GGX microfacet reflection with Schlick's Fresnel.
//!
//! f_r(wo, wi) = F(|wi·h|)·D(h)·G1(wo)·G1(wi) / (4 cos θo cos θi), h = (wo + wi)/|wo + wi|,
//! with F = F0 + (1 − F0)(1 − |wi·h|)⁵ (Schlick 1994), D the isotropic GGX
//! distribution and G the separable Smith masking of [`microfacet`](super::microfacet)
//! (Walter et al. 2007, eq. 20). Sampled by the GGX distribution of visible
//! normals (Heitz 2018; Dupuy & Benyoub 2023) and mirror reflection, pdf
//! D_wo(h) / (4 |wo·h|). Single scattering: energy is lost at large α (the
//! white-furnace albedo is < 1), as in the glTF reference model.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `f0` | `Rgb` | — | reflectance at normal incidence (Schlick's F0), each channel in [0, 1] |
//! | `alpha` | `f32` | — | GGX width α (= perceptual roughness²), clamped to ≥ [`MIN_ALPHA`](super::microfacet::MIN_ALPHA) = 1e-4 |
//!
//! This is exactly the `metallic = 1` case of [`GltfPbr`](super::GltfPbr)
//! (then F0 = baseColor). Caveat: Schlick's F0-only Fresnel cannot express
//! the edge tint of measured complex indices of refraction.

use glam::{Vec2, Vec3};

use super::microfacet::{reflect, schlick_weight, GgxDistribution};
use super::BrdfSample;
use crate::color::Rgb;

/// GGX conductor; see the [module documentation](self).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GgxConductor {
    /// Normal-incidence reflectance F0.
    pub f0: Rgb,
    /// GGX α; values below 1e-4 act as 1e-4.
    pub alpha: f32,
}

impl GgxConductor {
    /// Conductor with normal-incidence reflectance `f0` and GGX width `alpha`.
    #[inline]
    pub fn new(f0: Rgb, alpha: f32) -> GgxConductor {
        debug_assert!(f0.is_finite() && f0.min_element() >= 0.0, "f0 {f0}");
        debug_assert!(alpha.is_finite() && alpha >= 0.0, "alpha {alpha}");
        GgxConductor { f0, alpha }
    }

    #[inline]
    fn distribution(&self) -> GgxDistribution {
        GgxDistribution::new(self.alpha)
    }

    /// The Lambertian part of f_r ([`AnyBrdf::lambertian_part`](super::AnyBrdf::lambertian_part)): none, a conductor has no
    /// diffuse term.
    #[inline]
    pub fn lambertian_part(&self, _wo: Vec3) -> Option<(Rgb, bool)> {
        None
    }

    /// Isotropy ([`AnyBrdf::is_isotropic`](super::AnyBrdf::is_isotropic)): f_r depends on the
    /// directions only through z components and dot products (the half
    /// vector's), which rotations about the normal keep: isotropic.
    #[inline]
    pub fn is_isotropic(&self) -> bool {
        true
    }

    /// Mirror symmetry y → −y ([`AnyBrdf::is_mirror_symmetric`](super::AnyBrdf::is_mirror_symmetric)): the same z components
    /// and dot products are unchanged by it: symmetric.
    #[inline]
    pub fn is_mirror_symmetric(&self) -> bool {
        true
    }

    /// f_r without the cosine (0 unless wo.z > 0 and wi.z > 0).
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        self.eval_pdf(wo, wi).0
    }

    /// Density of [`sample`](Self::sample) per steradian of wi.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let h = (wo + wi).normalize();
        self.distribution().reflection_pdf(wo, h)
    }

    /// `(eval, pdf)` sharing the half vector and D.
    #[inline]
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return (Rgb::ZERO, 0.0);
        }
        let ggx = self.distribution();
        let h = (wo + wi).normalize();
        // Schlick: F = F0 + (1 − F0)(1 − |wi·h|)⁵.
        let w = schlick_weight(wi.dot(h));
        let fresnel = self.f0 + (Rgb::ONE - self.f0) * w;
        // D·G/(4 cos θo cos θi) = D·V.
        let d = ggx.d(h);
        let f = fresnel * (d * ggx.visibility(wo, wi));
        (f, ggx.reflection_pdf(wo, h))
    }

    /// Visible-normal sample reflected about h; `_u_lobe` is unused (one lobe).
    /// None when wo is below the surface or the reflection leaves the upper hemisphere.
    #[inline]
    pub fn sample(&self, wo: Vec3, _u_lobe: f32, u: Vec2) -> Option<BrdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let h = self.distribution().sample_visible_normal(wo, u);
        let wi = reflect(wo, h);
        if wi.z <= 0.0 || h == Vec3::ZERO {
            return None;
        }
        // Re-evaluate at the returned wi so that f and pdf equal eval/pdf exactly.
        let (f, pdf) = self.eval_pdf(wo, wi);
        (pdf > 0.0).then_some(BrdfSample { wi, f, pdf })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At the mirror configuration wi = reflect(wo, n), h = n and |wi·h| = cos θo:
    /// F is Schlick at cos θo and f = F·D(n)·V with D(n) = 1/(π α²).
    /// Tolerance: f32 rounding of the product (1e-5 relative).
    #[test]
    fn mirror_configuration_value() {
        let alpha = 0.3;
        let c = GgxConductor::new(Rgb::new(0.9, 0.6, 0.2), alpha);
        let wo = Vec3::new(0.6, 0.0, 0.8);
        let wi = Vec3::new(-0.6, 0.0, 0.8);
        let ggx = GgxDistribution::new(alpha);
        let w = (1.0f32 - 0.8).powi(5);
        let expected = (c.f0 + (Rgb::ONE - c.f0) * w)
            * (1.0 / (std::f32::consts::PI * alpha * alpha))
            * ggx.visibility(wo, wi);
        let f = c.eval(wo, wi);
        assert!(
            ((f - expected).abs() / expected).max_element() < 1e-5,
            "{f} vs {expected}"
        );
        assert_eq!(c.eval(wo, Vec3::new(0.0, 0.6, -0.8)), Rgb::ZERO);
        assert!(c
            .sample(Vec3::new(0.0, 0.6, -0.8), 0.5, Vec2::splat(0.5))
            .is_none());
    }
}
