//! Normalised Blinn–Phong reflection (Blinn 1977) with half-vector sampling.
//!
//! ```text
//! f_r(wo, wi) = kd/π + ks·(e + 8)/(8π)·(n·h)^e,   h = (wo + wi)/|wo + wi|
//! ```
//!
//! The normalisation (e + 8)/(8π) is the approximate one of Akenine-Möller,
//! Haines & Hoffman (*Real-Time Rendering*, 3rd ed., 2008, §7.6; Hoffman,
//! "Physically-Based Shading Models in Film and Game Production", SIGGRAPH
//! 2010 course): the specular albedo is ≈ ks near normal incidence. It is
//! **not** an exact bound, and the model is **not energy conserving**: for
//! kd = 0, ks = 1 the albedo at θo = 0 is 1 at e = 0 (f = 1/π) but 1.024 at
//! e = 1, 1.075 at e = 10 and 1.018 at e = 100; it falls below 1 at grazing
//! θo. `tests/brdf.rs` (`white_furnace_analytic_models`) pins it to an
//! independent f64 quadrature instead of demanding ≤ 1.
//! h is symmetric in (wo, wi): the model is **reciprocal**.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `kd` | `Rgb` | (0.5, 0.5, 0.5) | diffuse albedo, each channel clamped to [0, 1] |
//! | `ks` | `Rgb` | (0.2, 0.2, 0.2) | specular weight (≈ albedo at normal incidence), each channel clamped to [0, 1] |
//! | `exponent` | `f32` | 30 | Blinn exponent e, clamped to [0, [`MAX_EXPONENT`]] |
//!
//! **Sampling.** With probability p_s = lum(ks)/(lum(kd) + lum(ks)) a half
//! vector from the density (e + 2)/(2π)·(n·h)^{e+1} per steradian of h (the
//! normalised D(h)·cos θh of the Blinn distribution, Walter et al. 2007, with
//! the reflection Jacobian of their eq. 14), reflected: pdf(wi) = (e + 2)/(2π)·(n·h)^{e+1}/(4 wo·h);
//! otherwise the cosine hemisphere. Half vectors facing away from wo and
//! reflections below the horizon are rejected (`None`).
//!
//! References: J. F. Blinn, "Models of light reflection for computer
//! synthesized pictures", SIGGRAPH 1977; T. Akenine-Möller, E. Haines,
//! N. Hoffman, *Real-Time Rendering*, 3rd ed., 2008, §7.6; B. Walter et al.,
//! "Microfacet Models for Refraction through Rough Surfaces", EGSR 2007.

use glam::{Vec2, Vec3};

use super::microfacet::sample_lobe_or_cosine;
use super::phong::{lobe_probability, positive_power, sample_power_cosine, MAX_EXPONENT};
use super::BrdfSample;
use crate::color::Rgb;
use crate::math::sampling::cosine_hemisphere_pdf;
use crate::math::{INV_2PI, INV_PI};

/// Normalised Blinn–Phong; see the [module documentation](self).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlinnPhong {
    kd: Rgb,
    ks: Rgb,
    exponent: f32,
    /// Probability of sampling the specular lobe.
    specular_probability: f32,
}

impl Default for BlinnPhong {
    /// kd = 0.5, ks = 0.2, e = 30 (the table in the module documentation).
    fn default() -> BlinnPhong {
        BlinnPhong::new(Rgb::splat(0.5), Rgb::splat(0.2), 30.0)
    }
}

impl BlinnPhong {
    /// Blinn–Phong with diffuse albedo `kd`, specular weight `ks` and exponent
    /// `exponent`; see the module's parameter table for the clamps.
    pub fn new(kd: Rgb, ks: Rgb, exponent: f32) -> BlinnPhong {
        debug_assert!(kd.is_finite() && ks.is_finite(), "kd {kd} ks {ks}");
        debug_assert!(!exponent.is_nan(), "exponent {exponent}");
        let kd = kd.clamp(Rgb::ZERO, Rgb::ONE);
        let ks = ks.clamp(Rgb::ZERO, Rgb::ONE);
        BlinnPhong {
            kd,
            ks,
            exponent: exponent.clamp(0.0, MAX_EXPONENT),
            specular_probability: lobe_probability(kd, ks),
        }
    }

    /// Diffuse albedo kd.
    #[inline]
    pub fn kd(&self) -> Rgb {
        self.kd
    }

    /// Specular weight ks.
    #[inline]
    pub fn ks(&self) -> Rgb {
        self.ks
    }

    /// Blinn exponent e.
    #[inline]
    pub fn exponent(&self) -> f32 {
        self.exponent
    }

    /// The Lambertian part of f_r for `wo` above the surface ([`AnyBrdf::lambertian_part`](super::AnyBrdf::lambertian_part)):
    /// f = kd/π + a specular lobe, so kd/π is exactly Lambertian, and all of
    /// f_r when ks = 0; `None` when kd = 0.
    #[inline]
    pub fn lambertian_part(&self, _wo: Vec3) -> Option<(Rgb, bool)> {
        (self.kd().max_element() > 0.0).then_some((self.kd() * INV_PI, self.ks() == Rgb::ZERO))
    }

    /// Isotropy ([`AnyBrdf::is_isotropic`](super::AnyBrdf::is_isotropic)): the lobe is a power of
    /// n·h, which rotations about the normal keep: isotropic.
    #[inline]
    pub fn is_isotropic(&self) -> bool {
        true
    }

    /// Mirror symmetry y → −y ([`AnyBrdf::is_mirror_symmetric`](super::AnyBrdf::is_mirror_symmetric)): n·h is unchanged by it:
    /// symmetric.
    #[inline]
    pub fn is_mirror_symmetric(&self) -> bool {
        true
    }

    /// f_r without the cosine (0 unless wo.z > 0 and wi.z > 0).
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        self.eval_pdf(wo, wi).0
    }

    /// Mixture density of [`sample`](Self::sample) per steradian of wi.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.eval_pdf(wo, wi).1
    }

    /// `(eval, pdf)` sharing the half vector and (n·h)^e.
    #[inline]
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return (Rgb::ZERO, 0.0);
        }
        let e = self.exponent;
        let h = (wo + wi).normalize();
        let lobe = positive_power(h.z, e);
        // RTR3 §7.6: kd/π + ks (e + 8)/(8π) (n·h)^e.
        let f = self.kd * INV_PI + self.ks * ((e + 8.0) * (0.25 * INV_2PI) * lobe);
        // Half-vector density (e + 2)/(2π) (n·h)^{e+1}, over the reflection
        // Jacobian 4 wo·h (Walter et al. 2007, eq. 14); wo·h > 0 here.
        let p = self.specular_probability;
        let specular = (e + 2.0) * INV_2PI * lobe * h.z / (4.0 * wo.dot(h));
        let pdf = p * specular + (1.0 - p) * cosine_hemisphere_pdf(wi);
        (f, pdf)
    }

    /// Half-vector lobe reflected if `u_lobe` < p_s, else the cosine lobe, from
    /// `u`. None when wo or the sampled wi is below the surface.
    #[inline]
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BrdfSample> {
        sample_lobe_or_cosine(
            wo,
            u_lobe,
            u,
            self.specular_probability,
            |u| sample_power_cosine(u, self.exponent + 1.0),
            |wi| self.eval_pdf(wo, wi),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At the mirror configuration h = n: f = kd/π + ks (e + 8)/(8π)
    /// (f32 rounding of h.z ≈ 1 raised to e = 30: 1e-5 relative).
    #[test]
    fn mirror_value_and_clamps() {
        let b = BlinnPhong::default();
        let wo = Vec3::new(0.6, 0.0, 0.8);
        let wi = Vec3::new(-0.6, 0.0, 0.8);
        let expected = b.kd() * INV_PI + b.ks() * (38.0 / (8.0 * std::f32::consts::PI));
        assert!(((b.eval(wo, wi) - expected).abs() / expected).max_element() < 1e-5);
        let c = BlinnPhong::new(Rgb::splat(2.0), Rgb::splat(-1.0), -3.0);
        assert_eq!((c.kd(), c.ks(), c.exponent()), (Rgb::ONE, Rgb::ZERO, 0.0));
        assert_eq!(c.specular_probability, 0.0);
    }
}
