//! Lambertian (ideal diffuse) reflection.
//!
//! f_r = albedo / π, sampled by the cosine-weighted hemisphere (pdf = cos θi / π),
//! so that f·cos/pdf = albedo exactly. One-sided like Mitsuba 3's `diffuse`.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `albedo` | `Rgb` | — | directional-hemispherical reflectance, each channel in [0, 1] |
//!
//! Reference: J. H. Lambert, *Photometria*, 1760; pbrt-v4 §9.2 (`DiffuseBxDF`).

use glam::{Vec2, Vec3};

use super::BrdfSample;
use crate::color::Rgb;
use crate::math::sampling::{cosine_hemisphere_pdf, sample_cosine_hemisphere};
use crate::math::INV_PI;

/// Ideal diffuse reflector; see the [module documentation](self).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lambertian {
    /// Reflectance ρ; f_r = ρ/π.
    pub albedo: Rgb,
}

impl Lambertian {
    /// Lambertian reflector of reflectance `albedo`.
    #[inline]
    pub fn new(albedo: Rgb) -> Lambertian {
        debug_assert!(
            albedo.is_finite() && albedo.min_element() >= 0.0,
            "albedo {albedo}"
        );
        Lambertian { albedo }
    }

    /// The Lambertian part of f_r for `wo` above the surface ([`AnyBrdf::lambertian_part`](super::AnyBrdf::lambertian_part)):
    /// albedo/π, all of f_r.
    #[inline]
    pub fn lambertian_part(&self, _wo: Vec3) -> Option<(Rgb, bool)> {
        Some((self.albedo * INV_PI, true))
    }

    /// Isotropy ([`AnyBrdf::is_isotropic`](super::AnyBrdf::is_isotropic)): f_r is constant,
    /// so isotropic.
    #[inline]
    pub fn is_isotropic(&self) -> bool {
        true
    }

    /// Mirror symmetry y → −y ([`AnyBrdf::is_mirror_symmetric`](super::AnyBrdf::is_mirror_symmetric)): f_r is constant,
    /// so symmetric.
    #[inline]
    pub fn is_mirror_symmetric(&self) -> bool {
        true
    }

    /// f_r(wo, wi) = albedo/π for wo, wi above the surface, else 0 (no cosine).
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Rgb::ZERO;
        }
        self.albedo * INV_PI
    }

    /// Cosine-hemisphere density cos θi / π per steradian (0 when one-sided cut).
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        cosine_hemisphere_pdf(wi)
    }

    /// `(eval, pdf)` in one call.
    #[inline]
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        (self.eval(wo, wi), self.pdf(wo, wi))
    }

    /// Cosine-weighted direction from `u`; `_u_lobe` is unused (one lobe).
    #[inline]
    pub fn sample(&self, wo: Vec3, _u_lobe: f32, u: Vec2) -> Option<BrdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let wi = sample_cosine_hemisphere(u);
        // The disk boundary maps to z = 0: outside the (open) support.
        if wi.z <= 0.0 {
            return None;
        }
        let (f, pdf) = self.eval_pdf(wo, wi);
        debug_assert!(pdf > 0.0);
        Some(BrdfSample { wi, f, pdf })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_pdf_and_one_sidedness() {
        let b = Lambertian::new(Rgb::new(0.2, 0.5, 0.9));
        let wo = Vec3::new(0.3, 0.1, 0.9).normalize();
        let wi = Vec3::new(-0.5, 0.2, 0.4).normalize();
        assert_eq!(b.eval(wo, wi), b.albedo * INV_PI);
        assert_eq!(b.pdf(wo, wi), wi.z * INV_PI);
        let below = Vec3::new(wi.x, wi.y, -wi.z);
        assert_eq!(b.eval(wo, below), Rgb::ZERO);
        assert_eq!(b.eval(below, wi), Rgb::ZERO);
        assert_eq!(b.pdf(wo, below), 0.0);
        assert!(b.sample(below, 0.5, Vec2::new(0.3, 0.3)).is_none());
        // Cosine sampling: the sample weight f·cos/pdf is the albedo (f32 rounding).
        let s = b.sample(wo, 0.5, Vec2::new(0.3, 0.7)).unwrap();
        let weight = s.f * s.wi.z / s.pdf;
        assert!((weight - b.albedo).abs().max_element() < 1e-6);
    }
}
